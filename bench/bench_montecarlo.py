"""Monte Carlo campaign throughput (issue 15), in one run:

    python bench/bench_montecarlo.py [--runs 1000] [--subset 40] [--no-dask] [--no-jsbsim]

- the campaign: `--runs` dispersed Case III runs to 100,000 ft at dt 0.1 s (flight-path angle,
  speed, heading, wing loading and the bank step's time dispersed) on 2 local workers, wall
  time (goal <= 120 s on a 2-core machine). With `--runs` smaller than 1,000 the 1,000-run
  figure is extrapolated from the measured wall per run and printed as such;
- vehicle-steps/s per core: the same campaign's integration steps over its wall time on one
  worker, against JSBSim's `ball` script stepped in this process (goal >= 5x);
- parallel efficiency: wall on 1 worker / (2 x wall on 2 workers), the same `--subset` runs
  (goal >= 0.9);
- dask overhead per run: the same subset through a dask LocalCluster (2 worker processes, one
  thread each, loopback) minus the local pool, per run.

Every campaign goes through sim_server.montecarlo.campaign.fly_campaign, the code path of
`udoftt montecarlo`. Timing on a shared machine is noisy: read the ratios, measured in one run.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))
sys.path.insert(0, HERE)

DISPERSIONS = """
[initial.flight_path_angle]
distribution = "normal"
sigma = "0.02 deg"
[initial.speed]
distribution = "normal"
sigma = "10 ft/s"
[initial.heading]
distribution = "normal"
sigma = "0.05 deg"
[vehicle.wing_loading]
distribution = "truncated_normal"
mean = "23.6 psf"
sigma = "0.3 psf"
low = "22.6 psf"
high = "24.6 psf"
["commands[0].at"]
distribution = "normal"
sigma = "1 s"
"""


def campaign(runs: int, executor, folder: str):
    """(wall s, total steps, done records) of `runs` runs plus the nominal on `executor`."""
    from sim_server.cli.run_cmd import dt_overrides
    from sim_server.montecarlo import campaign as mc
    from sim_server.montecarlo.dispersions import load_dispersions

    path = os.path.join(folder, "disp.toml")
    with open(path, "w") as fh:
        fh.write(DISPERSIONS)
    disp = load_dispersions(path, "case3")
    camp = mc.Campaign("case3", runs, 2026, path, DISPERSIONS,
                       tuple(dt_overrides("case3", (), 0.1)))
    out = tempfile.mkdtemp(dir=folder)
    done = mc.prepare_folder(out, camp, resume=False)
    t0 = time.perf_counter()
    mc.fly_campaign(camp, disp, executor, out, done)
    wall = time.perf_counter() - t0
    failed = [r for r in done.values() if "error" in r]
    if failed:
        raise SystemExit(f"bench: {len(failed)} runs failed: {failed[0]['error']}")
    return wall, sum(r["steps"] for r in done.values()), done


def warm(executor, n: int) -> None:
    """Start every worker and load (compile) its kernel before the clock runs."""
    from sim_server.montecarlo.flight import fly_run

    items = ['integration.dt="1.0 s"', 'integration.frame_rate="1.0 Hz"', 'stop.time="20 s"']
    for f in [executor.submit(fly_run, "case1", items, i) for i in range(2 * n)]:
        f.result()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--subset", type=int, default=40, help="runs for the 1-worker, 2-worker "
                    "and dask comparisons")
    ap.add_argument("--no-dask", action="store_true")
    ap.add_argument("--no-jsbsim", action="store_true")
    a = ap.parse_args()
    from sim_server.montecarlo import campaign as mc

    folder = tempfile.mkdtemp(prefix="bench-mc-")
    print(f"bench_montecarlo: Case III, dt 0.1 s, to 100,000 ft; {os.cpu_count()} CPUs "
          "(a shared machine: figures are noisy, ratios are from this one run)")
    res = {}
    for k in (1, 2):
        with mc.local_executor(k) as ex:
            warm(ex, k)
            res[k] = campaign(a.subset, ex, folder)
        w, steps, _ = res[k]
        print(f"  {k} local worker(s): {a.subset + 1} runs in {w:.1f} s "
              f"({w / (a.subset + 1) * 1000:.0f} ms a run, {steps / w:,.0f} steps/s)")
    assert all(res[1][2][i] == res[2][2][i] for i in res[1][2]), "1 and 2 workers differ"
    eff = res[1][0] / (2.0 * res[2][0])
    print(f"  parallel efficiency, 2 workers: {eff:.3f} (goal >= 0.9)")
    per_core = res[1][1] / res[1][0]
    if not a.no_jsbsim:
        from bench_steps import bench_jsbsim

        cwd = os.getcwd()
        try:
            ball = bench_jsbsim()
        finally:
            os.chdir(cwd)
        print(f"  vehicle-steps/s per core: campaign {per_core:,.0f}, JSBSim ball {ball:,.0f}: "
              f"{per_core / ball:.2f}x (goal >= 5x)")
    if not a.no_dask:
        from dask.distributed import Client, LocalCluster

        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            ex = client.get_executor()
            warm(ex, 2)
            wd, _, dd = campaign(a.subset, ex, folder)
        assert all(dd[i] == res[2][2][i] for i in dd), "dask and the local pool differ"
        print(f"  dask LocalCluster, 2 workers: {wd:.1f} s; overhead per run against the local "
              f"pool {(wd - res[2][0]) / (a.subset + 1) * 1000:+.1f} ms (goal <= 20 ms); "
              "same bits")
    with mc.local_executor(2) as ex:
        warm(ex, 2)
        wall, steps, _ = campaign(a.runs, ex, folder)
    label = f"{a.runs} runs"
    print(f"  campaign, 2 local workers: {label} + nominal in {wall:.1f} s, "
          f"{steps / wall:,.0f} steps/s")
    if a.runs != 1000:
        print(f"  extrapolated to 1,000 runs: {wall / (a.runs + 1) * 1001:.0f} s "
              "(goal <= 120 s; EXTRAPOLATED from the run above)")
    else:
        print("  goal <= 120 s")


if __name__ == "__main__":
    main()
