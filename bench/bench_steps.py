"""Fast-time steps per second against JSBSim's `ball` script, in the same run, and the kernel's
start-up costs.

    python bench/bench_steps.py [--repeats 5] [--seconds 400] [--boost-seconds 300]
                                [--nesc nesc08] [--no-jsbsim] [--no-startup]

Each repeat measures, alternating so machine noise hits all alike: Case III at dt 0.01 s
(one step per frame) under the compiled kernel frame by frame (`step_frame`, what the server
and replay do), frame by frame with each frame observed and its state frame packed (`served`:
what serve does at 1x with the state published every frame, without the Zenoh put), under
the compiled kernel in fast-time batches (`step_frames`, what `udoftt run`
does between samples), under the Python reference kernel (a shorter run); boost01 (one step
per frame, lift-off to cut-off) the same three ways (the reference: `BoostFlight.step`, the
first 20 s); a NESC case (the rigid body; nesc08 by default: WGS-84, J2, US 1976, the wind
shear; 6,000 steps, flown again until 0.5 s of wall time has passed) and S5 (report_12state, to
--seconds) the same three ways; and JSBSim's `ball`. Medians of the repeats and the ratios to JSBSim are printed. A
"step" is one RK4 step of the 6-DOF (four derivative evaluations) for us and one
`FGFDMExec.run()` for JSBSim (its default integrators). Then the first start with an empty
compile cache and a cached start, each in a fresh process (`udoftt run case3` to 1 s).
Needs the optional bench dependency: pip install -e '.[bench]'.
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace

os.environ.setdefault("JSBSIM_DEBUG", "0")


def _case3(sim_seconds: float):
    from sim_server.scenario.loader import load_scenario
    from sim_server.scenario.model import StopConditions

    sc = load_scenario("case3")                       # dt 0.01 s, one step per frame
    return replace(sc, stop=StopConditions(altitude_below_ft=100_000.0, time_s=sim_seconds))


def bench_case3(sim_seconds: float, kernel_name: str, batch: bool) -> float:
    return _steps_per_s(_case3(sim_seconds), kernel_name, batch, 0.0)


def bench_core(name: str, kernel_name: str, batch: bool, sim_seconds: float | None = None,
               min_wall_s: float = 0.5) -> float:
    """Steps/s of scenario `name` (to sim_seconds, else to its own stop), flown again in fresh
    Simulations until min_wall_s of stepping has passed (a NESC case is only 6,000 steps)."""
    from sim_server.scenario.loader import load_scenario

    sc = load_scenario(name)
    if sim_seconds is not None:
        sc = replace(sc, stop=replace(sc.stop, time_s=sim_seconds))
    return _steps_per_s(sc, kernel_name, batch, min_wall_s)


def _steps_per_s(sc, kernel_name: str, batch: bool, min_wall_s: float) -> float:
    """Fly sc frame by frame (step_frame, as serve and replay) or in batches (step_frames, as
    fast time), at least once and until min_wall_s of stepping; steps per second of it."""
    from sim_server.simulation import Simulation

    steps, wall = 0, 0.0
    while steps == 0 or wall < min_wall_s:
        sim = Simulation(sc, kernel_name)
        assert sim.kernel == kernel_name
        t0 = time.perf_counter()
        if batch:
            while not sim.ended:
                sim.step_frames(1 << 30)
        else:
            while sim.step_frame():
                pass
        wall += time.perf_counter() - t0
        steps += sim.step_index
    return steps / wall


def bench_served(sim_seconds: float) -> float:
    """Case III as `udoftt serve` serves a frame at 1x with the state published every frame
    (numba): step the frame, observe it and pack the state frame's bytes (the compiled served
    frame, docs/kernel.md), no Zenoh; frames (= steps) per second."""
    from sim_server.server.loop import Server
    from sim_server.simulation import Simulation

    sc = _case3(sim_seconds)
    srv = Server(sc, None, sim=Simulation(sc, "numba"), record=False, log=lambda *a: None)
    sim, step, pack = srv.sim, srv._step_paced_frame, srv._observe_and_pack
    t0 = time.perf_counter()
    # the paced loop's frame (Server._step_paced_frame): stamped before the step, so the served
    # frame's own bytes are taken (unstamped, each frame would be observed a second time: 0.6x)
    while not sim.ended:
        pack(step())
    return sim.step_index / (time.perf_counter() - t0)


def bench_boost(sim_seconds: float, kernel_name: str, batch: bool) -> float:
    """boost01 at one step per frame (as case3) for sim_seconds, or to cut-off if sooner."""
    from sim_server.boost.scenario import load
    from sim_server.boost.simulation import BoostSimulation

    scn = load("boost01")
    sim = BoostSimulation(scn, frame_rate_hz=1.0 / scn.dt, kernel_name=kernel_name)
    assert sim.kernel == kernel_name
    n_frames = int(round(sim_seconds / scn.dt))
    t0 = time.perf_counter()
    if batch:
        while not sim.ended and sim.frame < n_frames:
            sim.step_frames(n_frames - sim.frame)
    else:
        while sim.frame < n_frames and sim.step_frame():
            pass
    return sim.flight.k / (time.perf_counter() - t0)


def bench_jsbsim() -> float:
    return jsbsim_rates()[0]


def jsbsim_rates() -> tuple[float, float]:
    """JSBSim's ball script: (steps per wall second, steps per CPU second of this process)."""
    import jsbsim

    os.chdir(tempfile.mkdtemp(prefix="jsbsim-bench-"))   # the ball script writes BallOut.csv here
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    fdm.load_script("scripts/ball.xml")
    fdm.run_ic()
    n, t0, c0 = 0, time.perf_counter(), time.process_time()
    while fdm.run():
        n += 1
    return n / (time.perf_counter() - t0), n / (time.process_time() - c0)


def startup_s(cache_home: str) -> float:
    """Wall time of `udoftt run case3` to 1 s in a fresh process with XDG_CACHE_HOME set."""
    env = dict(os.environ, XDG_CACHE_HOME=cache_home)
    env.pop("NUMBA_CACHE_DIR", None)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "sim_server", "run", "case3", "--kernel", "numba",
                    "--set", 'stop.time="1 s"'], check=True, env=env, capture_output=True)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--seconds", type=float, default=400.0, help="sim seconds of Case III per run")
    ap.add_argument("--boost-seconds", type=float, default=300.0,
                    help="sim seconds of boost01 per run (it ends at cut-off, 215.8 s)")
    ap.add_argument("--nesc", default="nesc08", help="the NESC case (rigid body) to time")
    ap.add_argument("--no-jsbsim", action="store_true")
    ap.add_argument("--no-startup", action="store_true")
    a = ap.parse_args()
    from sim_server import kernel

    kernel.select("numba")
    bench_case3(1.0, "numba", False)                  # compile / load the cache first
    bench_boost(1.0, "numba", False)
    bench_core(a.nesc, "numba", False, 0.1, 0.0)
    bench_core("s5", "numba", False, 0.1, 0.0)
    bench_served(1.0)
    rows: dict[str, list[float]] = {"case3 numba per frame": [], "case3 numba served": [],
                                    "case3 numba batched": [],
                                    "case3 python reference": [], "boost01 numba per frame": [],
                                    "boost01 numba batched": [], "boost01 python reference": [],
                                    f"{a.nesc} numba per frame": [], f"{a.nesc} numba batched": [],
                                    f"{a.nesc} python reference": [], "s5 numba per frame": [],
                                    "s5 numba batched": [], "s5 python reference": []}
    if not a.no_jsbsim:
        rows["jsbsim ball"] = []
    for i in range(a.repeats):
        rows["case3 numba per frame"].append(bench_case3(a.seconds, "numba", False))
        rows["case3 numba served"].append(bench_served(a.seconds))
        rows["case3 numba batched"].append(bench_case3(a.seconds, "numba", True))
        rows["case3 python reference"].append(bench_case3(min(a.seconds, 40.0), "python", False))
        rows["boost01 numba per frame"].append(bench_boost(a.boost_seconds, "numba", False))
        rows["boost01 numba batched"].append(bench_boost(a.boost_seconds, "numba", True))
        rows["boost01 python reference"].append(bench_boost(min(a.boost_seconds, 20.0),
                                                            "python", False))
        for batch, how in ((False, "numba per frame"), (True, "numba batched")):
            rows[f"{a.nesc} {how}"].append(bench_core(a.nesc, "numba", batch))
            rows[f"s5 {how}"].append(bench_core("s5", "numba", batch, a.seconds))
        rows[f"{a.nesc} python reference"].append(bench_core(a.nesc, "python", False))
        rows["s5 python reference"].append(bench_core("s5", "python", False, min(a.seconds, 40.0)))
        if not a.no_jsbsim:
            rows["jsbsim ball"].append(bench_jsbsim())
        print(f"run {i + 1}: " + " | ".join(f"{k} {v[-1]:,.0f}" for k, v in rows.items()),
              flush=True)
    med = {k: statistics.median(v) for k, v in rows.items()}
    print("\nsteps/s, medians of", a.repeats, "(the machine is shared: compare ratios, not rates)")
    for k, v in rows.items():
        line = f"  {k:27s} {med[k]:>12,.0f}  (min {min(v):,.0f}, max {max(v):,.0f})"
        if "jsbsim ball" in med and k != "jsbsim ball":
            per_run = ", ".join(f"{x / y:.2f}" for x, y in zip(v, rows["jsbsim ball"]))
            line += f"  ratio to jsbsim {med[k] / med['jsbsim ball']:.2f} (per run {per_run})"
        print(line)
    if not a.no_startup:
        cold_home = tempfile.mkdtemp(prefix="udoftt-cold-cache-")
        cold = startup_s(cold_home)
        warm = statistics.median(startup_s(cold_home) for _ in range(3))
        print(f"\nstart-up (udoftt run case3 to 1 s, fresh process): empty cache {cold:.1f} s "
              f"(compiles), cached {warm:.2f} s")


if __name__ == "__main__":
    main()
