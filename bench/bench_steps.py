"""Fast-time steps per second: Case III at dt = 0.01 s against JSBSim's `ball` script.

    python bench/bench_steps.py [--repeats 3] [--seconds 400]

Both are measured in the same run, alternating, so machine noise hits both alike; medians of
the repeats are reported with the ratio. A "step" is one RK4 step of the 6-DOF (four
derivative evaluations) for us and one `FGFDMExec.run()` for JSBSim (its default integrators).
Needs the optional bench dependency: pip install -e '.[bench]'.
"""
from __future__ import annotations

import argparse
import os
import statistics
import time
from dataclasses import replace

os.environ.setdefault("JSBSIM_DEBUG", "0")


def bench_udoftt(sim_seconds: float) -> tuple[float, int]:
    from sim_server.scenario.loader import load_scenario
    from sim_server.scenario.model import StopConditions
    from sim_server.simulation import Simulation

    sc = load_scenario("case3")                       # dt 0.01 s, one step per frame
    sc = replace(sc, stop=StopConditions(altitude_below_ft=100_000.0, time_s=sim_seconds))
    sim = Simulation(sc)
    t0 = time.perf_counter()
    while sim.step_frame():
        pass
    el = time.perf_counter() - t0
    return sim.step_index / el, sim.step_index


def bench_jsbsim() -> tuple[float, int]:
    import tempfile

    import jsbsim

    os.chdir(tempfile.mkdtemp(prefix="jsbsim-bench-"))   # the ball script writes BallOut.csv here
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    fdm.load_script("scripts/ball.xml")
    fdm.run_ic()
    n, t0 = 0, time.perf_counter()
    while fdm.run():
        n += 1
    return n / (time.perf_counter() - t0), n


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=400.0, help="sim seconds of Case III per run")
    ap.add_argument("--no-jsbsim", action="store_true")
    a = ap.parse_args()
    ours, theirs = [], []
    for i in range(a.repeats):
        r, n = bench_udoftt(a.seconds)
        ours.append(r)
        line = f"run {i + 1}: udoftt case3 {n:,} steps {r:,.0f} steps/s"
        if not a.no_jsbsim:
            rj, nj = bench_jsbsim()
            theirs.append(rj)
            line += f" | jsbsim ball {nj:,} steps {rj:,.0f} steps/s"
        print(line, flush=True)
    mo = statistics.median(ours)
    print(f"udoftt case3 dt=0.01: median {mo:,.0f} steps/s (min {min(ours):,.0f}, max {max(ours):,.0f})")
    if theirs:
        mj = statistics.median(theirs)
        print(f"jsbsim ball dt=0.01:  median {mj:,.0f} steps/s (min {min(theirs):,.0f}, max {max(theirs):,.0f})")
        print(f"ratio udoftt/jsbsim: {mo / mj:.3f} (medians; per run: "
              + ", ".join(f"{o / t:.3f}" for o, t in zip(ours, theirs)) + ")")


if __name__ == "__main__":
    main()
