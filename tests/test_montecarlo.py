"""`udoftt montecarlo`: dispersion campaigns through the real CLI in subprocesses, on the local
process pool and on a real dask scheduler with two worker processes on loopback.

The campaigns are Case I at dt 1 s (about 2,200 steps a run) so that a few dozen runs take
seconds; their bits are the core's, whatever the step."""
from __future__ import annotations

import csv
import json
import os
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import REPO, udoftt

SMALL = """
[initial.flight_path_angle]
distribution = "normal"
sigma = "0.02 deg"

[initial.heading]
distribution = "uniform"
half_width = "0.05 deg"

[initial.speed]
distribution = "truncated_normal"
sigma = "10 ft/s"
low = "23990 ft/s"
high = "24010 ft/s"

[controller.wn]
distribution = "normal"
sigma = "0.01 rad/s"

[[correlation]]
keys = ["initial.speed", "initial.flight_path_angle"]
rho = 0.5
"""


def _write(tmp_path, text, name="disp.toml"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def _campaign(tmp_path, out, disp, runs, *extra, seed=7, scenario="case1", timeout=900):
    p = udoftt("montecarlo", scenario, "--runs", str(runs), "--dispersions", disp,
               "--seed", str(seed), "--dt", "1", "--out", str(tmp_path / out), *extra,
               timeout=timeout)
    return p


def _records(folder) -> dict[int, dict]:
    recs = {}
    for line in open(os.path.join(folder, "runs.jsonl")):
        r = json.loads(line)
        assert r["index"] not in recs, f"run {r['index']} flown twice"
        recs[r["index"]] = r
    return recs


def runs_are_the_nominal(folder, runs: int) -> dict:
    """Assert every run's outcome record equals the nominal's; return the nominal's."""
    recs = _records(folder)
    nominal = {k: v for k, v in recs[-1].items() if k not in ("index", "values", "set")}
    for i in range(runs):
        run = {k: v for k, v in recs[i].items() if k not in ("index", "values", "set")}
        assert run == nominal, i
    return nominal


def _rows(folder) -> list[dict]:
    return list(csv.DictReader(open(os.path.join(folder, "runs.csv"))))


# ----------------------------------------------------------------------------- bad input

BAD = [
    ('[initial.flight_path_angel]\ndistribution = "normal"\nsigma = "1 deg"\n',
     "initial.flight_path_angel", "unknown key"),
    ('[initial.flight_path_angle]\ndistribution = "normal"\nsigma = "1 ft"\n',
     "initial.flight_path_angle.sigma", "ft is a unit of length"),
    ('[initial.flight_path_angle]\ndistribution = "normal"\nsigma = 0.1\n',
     "initial.flight_path_angle.sigma", "bare number"),
    ('[initial.flight_path_angle]\ndistribution = "gaussian"\nsigma = "1 deg"\n',
     "initial.flight_path_angle.distribution", "gaussian"),
    ('[initial.flight_path_angle]\ndistribution = "normal"\nsigma = "-1 deg"\n',
     "initial.flight_path_angle.sigma", "at least 0"),
    ('[initial.flight_path_angle]\ndistribution = "uniform"\nsigma = "1 deg"\n',
     "initial.flight_path_angle.sigma", "takes low, high, half_width, mean"),
    ('[initial.speed]\ndistribution = "uniform"\nlow = "24100 ft/s"\nhigh = "24000 ft/s"\n',
     "initial.speed", "low 24100 is above high 24000"),
    ('[initial.alpha]\ndistribution = "uniform"\nlow = "10 deg"\nhigh = "70 deg"\n',
     "initial.alpha", "high 70 deg"),
    ('[model.rotation]\ndistribution = "normal"\nsigma = 0.1\n',
     "model.rotation", "cannot be dispersed"),
    ('[initial.speed]\ndistribution = "normal"\nsigma = "1 ft/s"\n'
     '[initial.altitude]\ndistribution = "normal"\nsigma = "1 ft"\n'
     '[[correlation]]\nkeys = ["initial.speed", "initial.heading"]\nrho = 0.3\n',
     "correlation[0].keys", "not dispersed"),
    ('[initial.speed]\ndistribution = "normal"\nsigma = "1 ft/s"\n'
     '[initial.altitude]\ndistribution = "normal"\nsigma = "1 ft"\n'
     '[[correlation]]\nkeys = ["initial.speed", "initial.altitude"]\nrho = 1.5\n',
     "correlation[0].rho", "between -1 and 1"),
    ('[initial.speed\ndistribution = "normal"\n', "", "not valid TOML"),
]


@pytest.mark.parametrize("text,key,problem", BAD)
def test_bad_dispersion_file_one_line_exit_2(tmp_path, text, key, problem):
    disp = _write(tmp_path, text)
    bad_file_one_line(_campaign(tmp_path, "out", disp, 4), disp, key, problem, tmp_path / "out")


def bad_file_one_line(p, disp, key, problem, out) -> None:
    """Assert a campaign refused its dispersion file in one line naming file, key and problem,
    exit 2, with nothing written."""
    assert p.returncode == 2, p.stdout + p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    assert "Traceback" not in p.stderr
    assert lines[0].startswith(f"udoftt: {disp}: {key}"), lines[0]
    assert problem in lines[0], lines[0]
    assert not out.exists()          # nothing ran, nothing written


def test_missing_dispersion_file_exit_2(tmp_path):
    p = _campaign(tmp_path, "out", str(tmp_path / "nope.toml"), 4)
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, p.stderr


# ------------------------------------------------------------------- reproducible to the bit

def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _dask_cli() -> str:
    return os.path.join(os.path.dirname(sys.executable), "dask")


def _wait_workers(address, n, timeout=120):
    from dask.distributed import Client

    with Client(address, timeout="30s") as c:
        c.wait_for_workers(n, timeout=timeout)


@pytest.mark.slow
def test_same_bits_on_1_and_2_workers_and_a_dask_cluster(tmp_path):
    pytest.importorskip("dask.distributed")
    disp = _write(tmp_path, SMALL)
    runs = 20
    p1 = _campaign(tmp_path, "w1", disp, runs, "--workers", "1", "--no-pictures")
    assert p1.returncode == 0, p1.stderr
    p2 = _campaign(tmp_path, "w2", disp, runs, "--workers", "2", "--no-pictures")
    assert p2.returncode == 0, p2.stderr

    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    procs = []
    logs = open(tmp_path / "dask.log", "w")
    try:
        procs.append(subprocess.Popen([_dask_cli(), "scheduler", "--host", "127.0.0.1",
                                       "--port", str(port), "--no-dashboard"],
                                      stdout=logs, stderr=subprocess.STDOUT, cwd=tmp_path))
        for _ in range(2):
            procs.append(subprocess.Popen([_dask_cli(), "worker", address, "--nworkers", "1",
                                           "--nthreads", "1", "--no-dashboard",
                                           "--host", "127.0.0.1"],
                                          stdout=logs, stderr=subprocess.STDOUT, cwd=tmp_path))
        deadline = time.monotonic() + 60
        while True:
            try:
                _wait_workers(address, 2)
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(1)
        pd = _campaign(tmp_path, "dask", disp, runs, "--cluster", address, "--no-pictures")
        assert pd.returncode == 0, pd.stderr + open(tmp_path / "dask.log").read()[-3000:]
        assert f"on dask scheduler {address}" in pd.stdout
    finally:
        for p in procs[::-1]:
            p.terminate()
        for p in procs[::-1]:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        logs.close()

    r1, r2, rd = (_records(tmp_path / d) for d in ("w1", "w2", "dask"))
    assert sorted(r1) == list(range(-1, runs))
    assert len({json.dumps(r1[i]["values"]) for i in range(runs)}) == runs   # really dispersed
    for i in r1:
        assert json.dumps(r1[i], sort_keys=True) == json.dumps(r2[i], sort_keys=True), i
        assert json.dumps(r1[i], sort_keys=True) == json.dumps(rd[i], sort_keys=True), i
    assert open(tmp_path / "w1" / "runs.csv").read() == open(tmp_path / "dask" / "runs.csv").read()
    assert open(tmp_path / "w1" / "summary.json").read() == \
        open(tmp_path / "w2" / "summary.json").read()


def test_run_reflown_alone_equals_its_row(tmp_path):
    disp = _write(tmp_path, SMALL)
    p = _campaign(tmp_path, "c", disp, 6, "--workers", "2", "--no-pictures")
    assert p.returncode == 0, p.stderr
    row = _rows(tmp_path / "c")[4]
    assert row["run"] == "4"
    # the campaign prints the line that re-flies run 0; every row carries its own --set values
    assert "re-fly run 0 alone: udoftt run case1 --set " in p.stdout
    hist = tmp_path / "run4.csv"
    q = udoftt("run", "case1", *shlex.split(row["set"]), "--out", str(hist), "--every", "1")
    assert q.returncode == 0, q.stderr
    samples = list(csv.DictReader(open(hist)))
    for col, key in (("max_heat_btu_ft2_s", "heat_btu_ft2_s"), ("max_qbar_psf", "qbar_psf"),
                     ("max_load_g", "load_factor_g")):
        assert max(float(s[key]) for s in samples) == float(row[col]), col
    crossing = [l for l in q.stdout.splitlines() if l.startswith("end (crossing)")][0].split()
    # the printed end (crossing): ..., lat (2 decimals), lon (2 decimals), psi, t (1 decimal)
    assert crossing[-5] == f"{float(row['end_lat_deg']):+.2f}"
    assert crossing[-4] == f"{float(row['end_lon_deg']):+.2f}"
    assert crossing[-2] == f"{float(row['flight_time_s']):,.1f}"
    # and the dispersed values in its columns are the ones in its --set items
    assert f'initial.flight_path_angle="{row["initial.flight_path_angle [deg]"]} deg"' \
        in row["set"]


def test_zero_sigma_campaign_is_the_nominal_run(tmp_path):
    disp = _write(tmp_path, """
[initial.flight_path_angle]
distribution = "normal"
sigma = "0 deg"
[initial.speed]
distribution = "uniform"
half_width = "0 ft/s"
[initial.heading]
distribution = "truncated_normal"
sigma = "0 deg"
low = "89 deg"
""")
    p = _campaign(tmp_path, "z", disp, 3, "--workers", "2", "--no-pictures")
    assert p.returncode == 0, p.stderr
    nominal = runs_are_the_nominal(tmp_path / "z", 3)
    # the nominal is `udoftt run case1 --dt 1`, bit for bit (its samples' peaks, its end)
    hist = tmp_path / "nominal.csv"
    q = udoftt("run", "case1", "--dt", "1", "--out", str(hist), "--every", "1")
    assert q.returncode == 0, q.stderr
    samples = list(csv.DictReader(open(hist)))
    assert max(float(s["heat_btu_ft2_s"]) for s in samples) == nominal["max_heat_btu_ft2_s"]
    assert max(float(s["qbar_psf"]) for s in samples) == nominal["max_qbar_psf"]
    assert int(samples[-1]["frame"]) == nominal["steps"]        # dt 1 s: one step a frame
    for r in _rows(tmp_path / "z"):
        assert float(r["downrange_nmi"]) == 0.0 and float(r["crossrange_nmi"]) == 0.0


@pytest.mark.slow
def test_small_symmetric_dispersions_mean_and_linear_sigma(tmp_path):
    """The mean footprint of small symmetric dispersions is the nominal within the sampling
    error, and its sigma doubles when the input sigmas double (the same seed: the same normal
    scores, so only the response's linearity is tested)."""
    runs = 30
    text = """
[initial.flight_path_angle]
distribution = "normal"
sigma = "{g} deg"
[initial.heading]
distribution = "normal"
sigma = "{h} deg"
"""
    out = {}
    for name, scale in (("s1", 1.0), ("s2", 2.0)):
        disp = _write(tmp_path, text.format(g=0.005 * scale, h=0.01 * scale), name + ".toml")
        p = _campaign(tmp_path, name, disp, runs, "--workers", "2", "--no-pictures")
        assert p.returncode == 0, p.stderr
        out[name] = json.load(open(tmp_path / name / "summary.json"))["statistics"]
    for col in ("downrange_nmi", "crossrange_nmi"):
        s1, s2 = out["s1"][col], out["s2"][col]
        assert s1["sigma"] > 0.05, (col, s1)              # a real footprint, not a point
        for s in (s1, s2):
            assert abs(s["mean"]) < 3.0 * s["sigma"] / runs ** 0.5, (col, s)
        assert abs(s2["sigma"] / s1["sigma"] - 2.0) < 0.05, (col, s1, s2)


def test_failed_runs_are_recorded_and_the_campaign_goes_on(tmp_path):
    disp = _write(tmp_path, """
[controller.zeta]
distribution = "normal"
sigma = 0.6
""")
    p = _campaign(tmp_path, "f", disp, 12, "--workers", "2", seed=3)
    assert p.returncode == 0, p.stderr
    rows = _rows(tmp_path / "f")
    assert len(rows) == 12
    failed = [r for r in rows if r["end_reason"] == "error"]
    flown = [r for r in rows if r["end_reason"] == "altitude_below"]
    assert failed and flown and len(failed) + len(flown) == 12
    for r in failed:
        assert float(r["controller.zeta"]) <= 0.0
        assert "controller.zeta: expected a damping ratio greater than 0" in r["error"]
    summary = json.load(open(tmp_path / "f" / "summary.json"))
    assert summary["runs_failed"] == len(failed)
    assert f"{len(failed)} failed" in p.stdout
    for name in ("footprint.png", "histograms.png", "hv.png", "campaign.rrd"):
        assert (tmp_path / "f" / name).stat().st_size > 1000, name


@pytest.mark.slow
def test_interrupted_campaign_resumes_without_redoing_runs(tmp_path):
    disp = _write(tmp_path, SMALL)
    out = tmp_path / "i"
    runs = 40
    # dt 0.1 s: the runs left after the first chunk take seconds, so the campaign cannot end
    # between the test seeing 4 lines and its SIGINT arriving (at dt 1 s the whole campaign
    # is a fraction of a second with the compiled kernel: seen finishing first under load)
    proc = subprocess.Popen([sys.executable, "-m", "sim_server", "montecarlo", "case1",
                             "--runs", str(runs), "--dispersions", disp, "--seed", "7",
                             "--dt", "0.1", "--workers", "1", "--no-pictures", "--out", str(out)],
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    jl = out / "runs.jsonl"
    deadline = time.monotonic() + 300
    while not (jl.exists() and len(jl.read_text().splitlines()) >= 4):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert "interrupted" in stderr and f"--resume {out}" in stderr
    before = jl.read_text().splitlines()
    kept = {json.loads(l)["index"] for l in before}
    assert 4 <= len(kept) < runs + 1, len(kept)
    assert len(_rows(out)) == len(kept - {-1})          # the finished runs are in the table

    p = udoftt("montecarlo", "--resume", str(out), timeout=900)
    assert p.returncode == 0, p.stderr
    assert f"({len(kept - {-1})} already done)" in p.stdout
    after = jl.read_text().splitlines()
    assert after[:len(before)] == before                 # finished runs kept as they were
    recs = _records(out)                                 # and none flown twice
    assert sorted(recs) == list(range(-1, runs))
    # the resumed campaign is the uninterrupted one: compare a few runs flown afresh
    from sim_server.montecarlo.flight import fly_run
    for i in (0, runs - 1):
        fresh = fly_run("case1", recs[i]["set"], i)
        assert {k: v for k, v in recs[i].items() if k not in ("values", "set")} == \
            json.loads(json.dumps(fresh))


def test_shipped_dispersions_draw_from_seed_and_index_only():
    """Run i's draw is SeedSequence(seed).spawn(n)[i]'s, whatever else is drawn; the
    correlation of the normal scores is the file's."""
    import numpy as np

    from sim_server.montecarlo.dispersions import load_dispersions

    d = load_dispersions(os.path.join(REPO, "scenarios", "dispersions", "case3.toml"), "case3")
    assert [x.key for x in d.items] == ["initial.flight_path_angle", "initial.speed",
                                        "initial.heading", "vehicle.wing_loading",
                                        "commands[0].at"]
    child = np.random.SeedSequence(11).spawn(40)[37]
    z = np.random.default_rng(child).standard_normal(5)
    assert d.draw(11, 37)[0] == -1.0 + 0.02 * z[0]                # first: no correlation term
    assert d.draw(11, 37) == d.draw(11, 37) != d.draw(11, 36)
    draws = np.array([d.draw(5, i) for i in range(2000)])
    for k, lo, hi in ((2, 120 - 0.1, 120 + 0.1), (3, 22.6, 24.6)):   # uniform, truncated
        assert lo <= draws[:, k].min() and draws[:, k].max() <= hi
    r = np.corrcoef(draws[:, 0], draws[:, 1])[0, 1]
    assert abs(r - 0.3) < 0.06, r                                 # 3 sigma of 2,000 pairs
    items = d.set_items(d.draw(11, 37))
    assert items[0] == f'initial.flight_path_angle="{d.draw(11, 37)[0]!r} deg"'


@pytest.mark.parametrize("n,workers", [(1, 1), (3, 2), (41, 1), (41, 2), (201, 2), (1001, 2),
                                       (50, 64)])
def test_chunks_cover_every_run_once_and_shrink_to_one(n, workers):
    """The campaign's chunks (guided self-scheduling): every run in exactly one chunk, none
    above MAX_CHUNK, never growing, the last one a single run (so the workers end together)."""
    from sim_server.montecarlo.campaign import MAX_CHUNK, chunk_sizes

    sizes = chunk_sizes(n, workers)
    assert sum(sizes) == n and min(sizes) >= 1 and max(sizes) <= MAX_CHUNK
    assert sizes == sorted(sizes, reverse=True) and sizes[-1] == 1
    assert len(sizes) < n or n <= 4 * workers     # fewer tasks than runs once there are many


def test_a_chunk_returns_each_runs_line_as_fly_run_flies_it():
    """A worker's chunk (flight.fly_runs) is each run's fly_run outcome with its values and
    items, as the runs.jsonl line; a failing run is its error line and the chunk goes on."""
    from sim_server.montecarlo.flight import fly_run, fly_runs

    items = ['integration.dt="1.0 s"', 'integration.frame_rate="1.0 Hz"', 'stop.time="40 s"']
    bad = items + ["controller.zeta=-1"]
    lines = fly_runs("case1", [(3, [0.5], items), (-1, [], bad), (7, [1.5], items)])
    assert [i for i, _ in lines] == [3, -1, 7]
    recs = [json.loads(line) for _, line in lines]
    assert recs[0] == json.loads(json.dumps({**fly_run("case1", items, 3), "values": [0.5],
                                             "set": items}))
    assert "controller.zeta" in recs[1]["error"] and recs[1]["set"] == bad
    assert {k: v for k, v in recs[2].items() if k not in ("index", "values")} == \
        {k: v for k, v in recs[0].items() if k not in ("index", "values")}


@pytest.mark.parametrize("kernel", ["python", "numba"])
@pytest.mark.parametrize("formulation", ["production", "report_12state"])
def test_peak_sample_is_the_outputs_values_bit_for_bit(kernel, formulation):
    """The campaign's lean per-sample look (Simulation.peak_sample) gives outputs()'s values,
    at every frame of a flight, under both kernels (and the outputs themselves for the
    formulation the frame kernel does not step)."""
    if kernel == "numba":
        pytest.importorskip("numba")
    from sim_server.scenario.loader import load_scenario
    from sim_server.simulation import Simulation

    sc = load_scenario("case1", ['integration.dt="1 s"', 'integration.frame_rate="1 Hz"',
                                 f'model.formulation="{formulation}"', "vehicle.cz_scale=1.01",
                                 "model.density_scale=0.98"])
    sim = Simulation(sc, kernel)
    n = 0
    while True:
        o = sim.outputs()
        want = tuple(o[k] for k in ("t_s", "alt_ft", "v_rel_ft_s", "heat_btu_ft2_s", "qbar_psf",
                                    "load_factor_g"))
        assert sim.peak_sample() == want, sim.frame
        n += 1
        if not sim.step_frame():
            break
    assert n > 1000


@pytest.mark.parametrize("kernel", ["python", "numba"])
def test_campaign_peak_values_are_the_observed_values_bit_for_bit(kernel):
    """The campaign kernel's lean sample (glider_campaign.peak_values: one evaluation of the
    dynamics, no outputs vector) is observe_state's t, alt, v_rel, heating rate, qbar and
    load factor at every frame of a flight with a dispersed vehicle, on the sphere and on the
    ellipsoid, under both kernels."""
    import numpy as np

    from sim_server import kernel as kernels
    from sim_server.kernel import glider_campaign as gc
    from sim_server.kernel.glider_observe import observe_state
    from sim_server.outputs import OBSERVED_OFFSET
    from sim_server.scenario.loader import load_scenario
    from sim_server.simulation import Simulation

    idx = [OBSERVED_OFFSET[k] for k in ("t_s", "alt_ft", "v_rel_ft_s", "heat_btu_ft2_s",
                                        "qbar_psf", "load_factor_g")]
    peak, obs = gc.peak_values, observe_state
    if kernel == "numba":
        peak, obs = kernels.compile(gc.peak_values), kernels.compile(observe_state)
    for shape in ("sphere", "wgs84"):
        sc = load_scenario("case3", ['integration.dt="0.5 s"', 'integration.frame_rate="2 Hz"',
                                     f'model.shape="{shape}"', 'vehicle.wing_loading="24 psf"',
                                     'stop.time="900 s"'])
        sim = Simulation(sc, kernel)
        n = 0
        while sim.step_frame():
            st = np.array(sim._st, dtype=np.float64)
            kc, prm = np.asarray(sim._kc, dtype=np.float64), np.asarray(sim._kprm, np.float64)
            t = sim.t_s
            cmd = (st[gc.CMD], st[gc.CMD + 1], st[gc.CMD + 2])
            v = obs(st, prm, kc, t, cmd)
            assert tuple(peak(st, prm, kc, t)) == tuple(v[i] for i in idx), (shape, sim.frame)
            n += 1
        assert n > 1000, n


SAMPLED = """
[scenario]
name = "sampled"
extends = "case3"

[[commands]]
at = "60 s"
kind = "alpha"
op = "ramp"
value = "25 deg"
rate = "0.5 deg/s"

[[commands]]
at_event = "first_altitude_maximum"
kind = "bank"
op = "set"
value = "-30 deg"
"""


@pytest.mark.parametrize("kernel", ["python", "numba"])
def test_samples_in_the_kernel_are_the_samples_from_python(tmp_path, kernel):
    """A run's peaks and h-V trace taken inside the compiled frame loop
    (sim_server/kernel/glider_campaign.py) equal, bit for bit, those of sampling every
    boundary from Python through fast_time.fly, under both kernels, through a timed bank step,
    an alpha ramp over many samples, an event-triggered command, the Mach floor and the end;
    at frame rates of one and of several steps a frame, with sample and trace periods that are
    not whole frames."""
    if kernel == "numba":
        pytest.importorskip("numba")
    from sim_server.montecarlo import flight

    path = tmp_path / "sampled.toml"
    path.write_text(SAMPLED)
    cases = [(['integration.dt="1 s"', 'integration.frame_rate="1 Hz"'], 1.0, 10.0),
             (['integration.dt="0.5 s"', 'integration.frame_rate="1 Hz"',
               "initial.flight_path_angle=\"-1.1 deg\""], 3.3, 7.7)]
    for items, every, trace_every in cases:
        new = flight._fly(str(path), items, every, trace_every, kernel)
        old = flight._fly(str(path), items, every, trace_every, kernel, sample_in_kernel=False)
        assert json.dumps(new, sort_keys=True) == json.dumps(old, sort_keys=True), items
        assert new["end_reason"] == "altitude_below" and len(new["trace"][0]) > 20
        assert new["max_load_g"] > 0.0 and new["first_min_alt_ft"] is not None


@pytest.mark.parametrize("kernel", ["python", "numba"])
def test_a_workers_core_rebound_per_run_flies_each_run_as_a_new_core(tmp_path, kernel):
    """A worker flies every run on one core, rebound to the run's Scenario
    (Simulation.rebind): each run's outcome equals, bit for bit, the one of a core built for
    that run alone, whatever flew before on it (another dt and frame rate, another vehicle
    and entry, a run that failed, a ramp and an event-triggered command in the last run)."""
    if kernel == "numba":
        pytest.importorskip("numba")
    from sim_server.montecarlo import flight

    path = tmp_path / "sampled.toml"
    path.write_text(SAMPLED)
    base = ['integration.dt="1 s"', 'integration.frame_rate="1 Hz"']
    runs = [base,
            ['integration.dt="0.5 s"', 'integration.frame_rate="1 Hz"',
             'vehicle.wing_loading="26.1 psf"', 'initial.speed="23500 ft/s"'],
            base + ["controller.zeta=-1"],                      # refused: its error
            base + ['initial.flight_path_angle="-1.3 deg"', 'commands[0].at="75 s"'],
            base]
    alone = []
    for items in runs:
        flight._cores.clear()
        alone.append(json.dumps(flight.fly_run(str(path), items, 0, 3.3, 7.7, kernel)))
    flight._cores.clear()
    shared = [json.dumps(flight.fly_run(str(path), runs[0], 0, 3.3, 7.7, kernel))]
    core = next(iter(flight._cores.values()))
    shared += [json.dumps(flight.fly_run(str(path), items, 0, 3.3, 7.7, kernel))
               for items in runs[1:]]
    assert list(flight._cores.values()) == [core]   # one core flew them all
    assert shared == alone
    assert "controller.zeta" in json.loads(shared[2])["error"]
    assert len({shared[i] for i in (0, 1, 3)}) == 3 and shared[4] == shared[0]


def test_scenario_source_loads_as_load_scenario(tmp_path):
    """A worker parses its scenario once (loader.ScenarioSource): each run's Scenario equals
    load_scenario's with the same --set items, no run's items leak into the next, and an
    edited file is read again."""
    from sim_server.montecarlo import flight
    from sim_server.scenario.loader import ScenarioSource, load_scenario

    path = tmp_path / "sampled.toml"
    path.write_text(SAMPLED)
    src = ScenarioSource(str(path))
    a = ['initial.speed="23000 ft/s"', 'commands[0].at="180 s"']
    assert src.load(a) == load_scenario(str(path), a)
    assert src.load([]) == load_scenario(str(path))
    assert src.load([]) != src.load(a)
    assert flight._scenario(str(path), a) == load_scenario(str(path), a)
    path.write_text(SAMPLED.replace("-30 deg", "-20 deg") + "\n")
    os.utime(path, ns=(0, 0))     # a changed stamp, however fast the edit
    assert not src.unchanged()
    assert flight._scenario(str(path), []) == load_scenario(str(path))


@pytest.mark.parametrize("planet", ["navtradevcen_1962", "wgs84_j2"])
def test_footprint_ellipse_maps_back_on_the_planet(planet):
    """down_cross_nmi (the table's downrange / crossrange) inverts ellipse_lat_lon (the
    pictures' ellipses) on either planet: both measure on the planet's surface."""
    from instruments.montecarlo_pictures import ellipse_lat_lon
    from sim_server.montecarlo.summary import down_cross_nmi
    from sim_server.planet.planets import PLANETS

    p = PLANETS[planet]
    nominal = {"end_lat_deg": 41.0, "end_lon_deg": -60.0, "end_heading_deg": 70.0}
    ell = {"cov_nmi2": [[25.0, 3.0], [3.0, 4.0]], "centre_downrange_nmi": 1.5,
           "centre_crossrange_nmi": -0.5}
    la, lo = ellipse_lat_lon(nominal, p, ell, 2, n=9)
    dr, cr = down_cross_nmi(nominal, p, la, lo)
    assert abs(np.mean(dr[:-1]) - 1.5) < 1e-6 and abs(np.mean(cr[:-1]) + 0.5) < 1e-6
    # the ellipse's points are 2 sigma away: the quadratic form of the covariance is 4
    d = np.stack([dr - 1.5, cr + 0.5])
    q = np.einsum("in,ij,jn->n", d, np.linalg.inv(ell["cov_nmi2"]), d)
    assert np.allclose(q, 4.0, rtol=1e-6)


def test_wgs84_campaign_measures_its_footprint_on_the_ellipsoid(tmp_path):
    """A campaign on a `planet = "wgs84_j2"` scenario gives downrange / crossrange on the
    WGS-84 ellipsoid (its radii of curvature at the nominal end), not on the 1962 sphere."""
    from sim_server.montecarlo.summary import down_cross_nmi
    from sim_server.planet.planets import NAVTRADEVCEN_1962, WGS84_J2

    # Case I with its [model] planet keys replaced by the named modern planet
    text = open(os.path.join(REPO, "scenarios", "case1.toml")).read()
    fixed = ("shape", "radius", "rotation_rate", "gravity", "g0", "atmosphere")
    lines = [ln for ln in text.splitlines() if ln.split("=")[0].strip() not in fixed]
    lines.insert(lines.index("[model]") + 1, 'planet = "wgs84_j2"')
    scen = tmp_path / "c1_wgs84.toml"
    scen.write_text("\n".join(lines) + "\n")
    disp = _write(tmp_path, SMALL)
    p = _campaign(tmp_path, "w", disp, 3, "--workers", "1", "--no-pictures",
                  scenario=str(scen))
    assert p.returncode == 0, p.stderr
    recs = _records(tmp_path / "w")
    rows = _rows(tmp_path / "w")
    for r in rows:
        rec = recs[int(r["run"])]
        want = down_cross_nmi(recs[-1], WGS84_J2, rec["end_lat_deg"], rec["end_lon_deg"])
        sphere = down_cross_nmi(recs[-1], NAVTRADEVCEN_1962, rec["end_lat_deg"],
                                rec["end_lon_deg"])
        assert (float(r["downrange_nmi"]), float(r["crossrange_nmi"])) == \
            (float(want[0]), float(want[1]))
        assert float(r["downrange_nmi"]) != float(sphere[0])
