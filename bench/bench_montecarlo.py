"""Monte Carlo campaign throughput (issue 15), in one run:

    python bench/bench_montecarlo.py [--runs 1000] [--subset 40] [--eff-runs 200] [--no-dask]
                                     [--no-jsbsim]

- the campaign: `--runs` dispersed Case III runs to 100,000 ft at dt 0.1 s (flight-path angle,
  speed, heading, wing loading and the bank step's time dispersed) on 2 local workers, wall
  time (goal <= 120 s on a 2-core machine). With `--runs` smaller than 1,000 the 1,000-run
  figure is extrapolated from the measured wall per run and printed as such;
- vehicle-steps/s per core: a campaign's integration steps over its wall time on one worker,
  against JSBSim's `ball` script stepped in this process (goal >= 5x), for the `--eff-runs`
  campaign (the figure) and the `--subset` one beside it; and beside it the same per CPU
  second (the worker's CPU time for the campaign, ball's process's for ball), which the
  machine's other load moves less;
- parallel efficiency: wall on 1 worker / (2 x wall on 2 workers), the same runs on both, for
  `--eff-runs` runs (200: about 5 s on one worker, so the pool's start and the last chunk's
  tail are not what is measured; the figure) and for the `--subset` runs beside it (1 s
  campaigns, where they weigh) (goal >= 0.9);
- the cost of sampling: CPU ms a run in this process with the samples taken inside the
  compiled loop (the campaign's path) against taken from Python (the earlier path);
- where a run's CPU goes (`--eff-runs` runs, one worker's work in this process): the
  scenario's build, the core's rebinding, the compiled flight, the event and end records, the
  runs.jsonl line, and the compiled flight's own steps/s;
- dask overhead per run: the same subset through a dask LocalCluster (2 worker processes, one
  thread each, loopback) minus the local pool, per run; the cluster's start-up and warm-up
  (import and kernel load in each worker) are printed apart, once, and the round trip of an
  empty task on either engine.

Each subset campaign is repeated `--repeats` times (default 3): medians, and the ratios per
repeat. The 1-worker and 2-worker pools are up together and their campaigns interleaved (1
worker, 2 workers, then JSBSim's ball after each `--eff-runs` pair), so a drift in the load of
a shared machine moves both sides of a repeat's ratio alike.

Every campaign goes through sim_server.montecarlo.campaign.fly_campaign, the code path of
`udoftt montecarlo`. Timing on a shared machine is noisy: read the ratios, measured in one run.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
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


def campaign(runs: int, executor, folder: str, workers: int):
    """(wall s, total steps, done records) of `runs` runs plus the nominal on `executor`
    (`workers`: its workers, for the chunk sizes)."""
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
    mc.fly_campaign(camp, disp, executor, out, done, workers=workers)
    wall = time.perf_counter() - t0
    failed = [r for r in done.values() if "error" in r]
    if failed:
        raise SystemExit(f"bench: {len(failed)} runs failed: {failed[0]['error']}")
    return wall, sum(r["steps"] for r in done.values()), done


def sampling_cost(folder: str, n: int = 8) -> tuple[float, float]:
    """CPU ms a run, in this process, of the same n dispersed Case III runs with the samples
    taken inside the compiled frame loop (the campaign's path) and taken from Python at every
    sample boundary (fast_time.fly, the reference): CPU time, so less at the mercy of load."""
    from sim_server.cli.run_cmd import dt_overrides
    from sim_server.montecarlo import flight
    from sim_server.montecarlo.dispersions import load_dispersions

    path = os.path.join(folder, "disp_cost.toml")
    with open(path, "w") as fh:
        fh.write(DISPERSIONS)
    disp = load_dispersions(path, "case3")
    base = list(dt_overrides("case3", (), 0.1))
    items = [base + disp.set_items(disp.draw(2026, i)) for i in range(n)]
    flight._fly("case3", items[0], 1.0, 10.0, None)          # load the kernels first
    cost = []
    for in_kernel in (True, False):
        t0 = time.process_time()
        for it in items:
            flight._fly("case3", it, 1.0, 10.0, None, sample_in_kernel=in_kernel)
        cost.append((time.process_time() - t0) / n * 1000.0)
    return cost[0], cost[1]


def phase_split(folder: str, n: int = 200) -> None:
    """Where a run's CPU goes, on one worker: the campaign's worker function (flight.fly_runs)
    flies the nominal and n dispersed runs in this process with each phase's functions wrapped
    in CPU-time counters (restored afterwards); printed per run and as shares. The parent's
    work (draws, collecting lines) and the pool's IPC are the 1-worker campaign's wall less
    this, printed with the campaigns."""
    from sim_server import simulation
    from sim_server.cli.run_cmd import dt_overrides
    from sim_server.montecarlo import campaign as mc
    from sim_server.montecarlo import flight
    from sim_server.montecarlo.dispersions import load_dispersions

    path = os.path.join(folder, "disp_phases.toml")
    with open(path, "w") as fh:
        fh.write(DISPERSIONS)
    disp = load_dispersions(path, "case3")
    camp = mc.Campaign("case3", n, 2026, path, DISPERSIONS,
                       tuple(dt_overrides("case3", (), 0.1)))
    t0 = time.process_time()
    runs = [(i, *mc.run_items(camp, disp, i)) for i in [mc.NOMINAL] + list(range(n))]
    t_draw = time.process_time() - t0
    flight.fly_runs("case3", runs[:2])            # kernels loaded, the worker's core built
    acc: dict = {}
    wrapped = [(flight, "_vehicle", "vehicle kind (cached per worker)"),
               (flight, "_scenario", "scenario: --set items applied, validated, built"),
               (simulation.Simulation, "rebind", "core rebound to the run's scenario"),
               (simulation.Simulation, "step_frames", "compiled flight (with its samples)"),
               (simulation.Simulation, "_kernel_flags", "  of which: event and end records"),
               (simulation.Simulation, "peak_sample", "samples at Python's boundaries"),
               (json, "dumps", "the runs.jsonl line")]
    saved = [(owner, name, getattr(owner, name)) for owner, name, _ in wrapped]

    def timed(label, fn):
        def w(*a, **k):
            c0 = time.process_time()
            try:
                return fn(*a, **k)
            finally:
                acc[label] = acc.get(label, 0.0) + time.process_time() - c0
        return w

    try:
        for (owner, name, label), (_o, _n, fn) in zip(wrapped, saved):
            setattr(owner, name, timed(label, fn))
        c0 = time.process_time()
        lines = flight.fly_runs("case3", runs)
        total = time.process_time() - c0
    finally:
        for owner, name, fn in saved:
            setattr(owner, name, fn)
    steps = sum(json.loads(line)["steps"] for _i, line in lines)
    k = n + 1
    print(f"  where a run's CPU goes, {k} runs in this process (one worker's work, CPU time):")
    print(f"    {'draws (the parent)':52s} {t_draw / k * 1000:6.3f} ms a run")
    for _o, _n, label in wrapped:
        v = acc.get(label, 0.0)
        print(f"    {label:52s} {v / k * 1000:6.3f} ms a run  {v / total * 100:5.1f} %")
    kern = acc[wrapped[3][2]] - acc[wrapped[4][2]]
    print(f"    {'all (fly_runs)':52s} {total / k * 1000:6.3f} ms a run; "
          f"{steps / kern:,.0f} steps/s CPU inside the compiled flight, {steps / total:,.0f} "
          "overall")


def _cpu_s() -> float:
    """This process's CPU seconds so far (run in a pool's worker)."""
    return time.process_time()


def _tiny_task(i: int) -> int:
    return i


def _warm_here(hold_s: float = 0.0) -> int:
    """Load this process's kernels (numba: compile or load from the on-disk cache) with a
    short flight; hold the worker a moment so that a pool hands the next one to another."""
    from sim_server.montecarlo.flight import fly_run

    items = ['integration.dt="1.0 s"', 'integration.frame_rate="1.0 Hz"', 'stop.time="20 s"']
    fly_run("case1", items, 0)
    time.sleep(hold_s)
    return os.getpid()


def warm(executor, n: int, client=None) -> None:
    """Start every worker and load its kernels before the clock runs. A dask cluster runs the
    warm-up on each worker (client.run); a local pool gets 2 n held tasks, so each of its n
    workers takes some. (A worker that first compiles during a timed campaign was the +5.4 s
    a run of an earlier, loaded measurement: start-up, not per-run cost.)"""
    if client is not None:
        client.run(_warm_here)
        return
    pids = {f.result() for f in [executor.submit(_warm_here, 0.5) for _ in range(2 * n)]}
    if len(pids) < n:
        raise SystemExit(f"bench: only {len(pids)} of {n} workers warmed")


def task_round_trip_ms(executor, n: int = 60) -> float:
    """Median ms from submit to result of an empty task, one at a time: the engine's own cost
    per task (no flight in it)."""
    times = []
    for i in range(n):
        t0 = time.perf_counter()
        executor.submit(_tiny_task, i).result()
        times.append((time.perf_counter() - t0) * 1000.0)
    return statistics.median(times)


def _median(xs):
    return statistics.median(xs)


def _spread(xs) -> str:
    return f"median of {len(xs)}: " + ", ".join(f"{x:.2f}" for x in sorted(xs))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--subset", type=int, default=40, help="runs for the short 1-worker and "
                    "2-worker comparison and the dask one")
    ap.add_argument("--eff-runs", type=int, default=200, help="runs for the parallel "
                    "efficiency and per-core figures")
    ap.add_argument("--repeats", type=int, default=3, help="repeats of each subset campaign "
                    "(medians are printed)")
    ap.add_argument("--no-dask", action="store_true")
    ap.add_argument("--no-jsbsim", action="store_true")
    a = ap.parse_args()
    from sim_server.montecarlo import campaign as mc

    folder = tempfile.mkdtemp(prefix="bench-mc-")
    load = os.getloadavg()
    print(f"bench_montecarlo: Case III, dt 0.1 s, to 100,000 ft; {os.cpu_count()} CPUs, load "
          f"average {load[0]:.1f} at the start (a shared machine: figures are noisy, the ratios "
          "are from this one run)")
    c_in, c_py = sampling_cost(folder)
    print(f"  CPU a run, one process: samples in the compiled loop {c_in:.1f} ms, from Python "
          f"{c_py:.1f} ms ({c_py / c_in:.2f}x)")
    phase_split(folder, a.eff_runs)
    walls, res, rtt, cpus = {}, {}, {}, {}
    balls, balls_cpu = [], []
    if not a.no_jsbsim:
        from bench_steps import jsbsim_rates

    def ball() -> float:
        cwd = os.getcwd()
        try:
            wall_rate, cpu_rate = jsbsim_rates()
        finally:
            os.chdir(cwd)
        balls_cpu.append(cpu_rate)
        return wall_rate

    # both pools at once, their campaigns interleaved (1 worker, 2 workers, JSBSim, again):
    # a drift of the machine's load moves both sides of each repeat's ratio alike
    with mc.local_executor(1) as ex1, mc.local_executor(2) as ex2:
        pools = {1: ex1, 2: ex2}
        for k, ex in pools.items():
            warm(ex, k)
            rtt[k] = task_round_trip_ms(ex)
        for n in (a.subset, a.eff_runs):
            for _ in range(a.repeats):
                for k, ex in pools.items():
                    c0 = ex.submit(_cpu_s).result() if k == 1 else 0.0
                    w, steps, done = campaign(n, ex, folder, k)
                    walls.setdefault((k, n), []).append(w)
                    if k == 1:          # the one worker's CPU time for the campaign
                        cpus.setdefault(n, []).append(ex.submit(_cpu_s).result() - c0)
                    res[k, n] = (steps, done)
                if not a.no_jsbsim and n == a.eff_runs:
                    balls.append(ball())
    for k in (1, 2):
        for n in (a.subset, a.eff_runs):
            w = _median(walls[k, n])
            print(f"  {k} local worker(s): {n + 1} runs in {w:.2f} s ({_spread(walls[k, n])}), "
                  f"{w / (n + 1) * 1000:.1f} ms a run, {res[k, n][0] / w:,.0f} steps/s")
        print(f"  {k} local worker(s): empty task {rtt[k]:.2f} ms")
    for n in (a.subset, a.eff_runs):
        assert all(res[1, n][1][i] == res[2, n][1][i] for i in res[1, n][1]), \
            "1 and 2 workers differ"
        effs = [w1 / (2.0 * w2) for w1, w2 in zip(walls[1, n], walls[2, n])]
        print(f"  parallel efficiency, 2 workers, {n + 1} runs: "
              f"{_median(walls[1, n]) / (2 * _median(walls[2, n])):.3f} of the medians; per "
              f"repeat {', '.join(f'{e:.3f}' for e in effs)} (goal >= 0.9)")
    if balls:
        for n in (a.eff_runs, a.subset):
            per_core = [res[1, n][0] / w for w in walls[1, n]]
            ratios = [c / b for c, b in zip(per_core, balls)]
            print(f"  vehicle-steps/s per core, {n + 1}-run campaign on 1 worker: "
                  f"{_median(per_core):,.0f}, JSBSim ball {_median(balls):,.0f} (medians, ball "
                  f"run after each {a.eff_runs + 1}-run pair): "
                  f"{_median(per_core) / _median(balls):.2f}x; per repeat "
                  f"{', '.join(f'{r:.2f}' for r in ratios)}x (goal >= 5x)")
            # the same per CPU second (the worker's, ball's process's): what the shared
            # machine's other load takes from the wall figures is not in these
            per_cpu = [res[1, n][0] / c for c in cpus[n]]
            r_cpu = [c / b for c, b in zip(per_cpu, balls_cpu)]
            print(f"    per CPU second instead of wall: {_median(per_cpu):,.0f}, ball "
                  f"{_median(balls_cpu):,.0f}: {_median(per_cpu) / _median(balls_cpu):.2f}x; "
                  f"per repeat {', '.join(f'{r:.2f}' for r in r_cpu)}x")
    n_sub = a.subset + 1
    if not a.no_dask:
        from dask.distributed import Client, LocalCluster

        t0 = time.perf_counter()
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            t_up = time.perf_counter() - t0
            ex = client.get_executor()
            t1 = time.perf_counter()
            warm(ex, 2, client)
            t_warm = time.perf_counter() - t1
            rtt_d = task_round_trip_ms(ex)
            wd = []
            for _ in range(a.repeats):
                w, _, dd = campaign(a.subset, ex, folder, 2)
                wd.append(w)
        assert all(dd[i] == res[2, a.subset][1][i] for i in dd), \
            "dask and the local pool differ"
        over = [(x - y) / n_sub * 1000 for x, y in zip(wd, walls[2, a.subset])]
        print(f"  dask LocalCluster, 2 workers: start-up {t_up:.1f} s and warm-up {t_warm:.1f} "
              f"s (once, not per run); {n_sub} runs in {_median(wd):.2f} s ({_spread(wd)}); "
              f"empty task {rtt_d:.2f} ms against the pool's {rtt[2]:.2f} ms")
        print(f"  dask overhead per run against the local pool: "
              f"{(_median(wd) - _median(walls[2, a.subset])) / n_sub * 1000:+.1f} ms of the "
              f"medians; per "
              f"repeat {', '.join(f'{o:+.1f}' for o in over)} ms (goal <= 20 ms); same bits")
    with mc.local_executor(2) as ex:
        warm(ex, 2)
        wall, steps, _ = campaign(a.runs, ex, folder, 2)
    print(f"  campaign, 2 local workers: {a.runs} runs + nominal in {wall:.1f} s (once), "
          f"{steps / wall:,.0f} steps/s, {wall / (a.runs + 1) * 1000:.0f} ms a run")
    if a.runs != 1000:
        print(f"  extrapolated to 1,000 runs: {wall / (a.runs + 1) * 1001:.0f} s "
              "(goal <= 120 s; EXTRAPOLATED from the run above)")
    else:
        print("  goal <= 120 s")
    print(f"  load average at the end {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
