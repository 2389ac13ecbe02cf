"""Compile every kernel ahead of its first use: `python -m sim_server.kernel.warm [--only WORDS]`.

A first start compiles the kernel it uses, 15-60 s per kernel on a 2-core machine
(docs/kernel.md, "Start-up"); the compiled code lands in the on-disk cache, so every later
start of that kind is quick. The Dockerfile runs this once at build time, so a container
starts every vehicle, the demo's panel predictor included, on compiled code. Each kernel is
warmed in its own process (two at a time by default), the way a user's first start would
compile it; bench/bench_startup.py times the same warmers.
"""
from __future__ import annotations

import argparse
import concurrent.futures
import multiprocessing
import os
import sys
import time


def _glider(name: str) -> None:
    from sim_server.scenario.loader import load_scenario
    from sim_server.simulation import Simulation
    sim = Simulation(load_scenario(name), kernel_name="numba")
    if sim.kernel != "numba":
        raise RuntimeError(f"{name}: the core runs the {sim.kernel} kernel, not numba")
    # what serving a frame runs: the step, then the observed quantities (the production
    # glider's observe is a kernel of its own)
    sim.step_frame()
    sim.outputs()


def glider_production() -> None:
    _glider("case3")


def rigid_body() -> None:
    _glider("nesc01")


def report12() -> None:
    _glider("s5")


def boost() -> None:
    from sim_server.boost.scenario import load
    from sim_server.boost.simulation import BoostSimulation
    BoostSimulation(load("boost01"), kernel_name="numba").step_frame()


def point_mass_predictor() -> None:
    from instruments.models import FlightModel
    from instruments.predictor import StartState, propagate
    from sim_server.scenario.loader import load_scenario
    from sim_server.simulation import Simulation
    sc = load_scenario("fig42")
    start = StartState.from_frame(Simulation(sc, kernel_name="python").outputs())
    propagate(FlightModel.from_scenario(sc), start, 0.3, 0.0, kernel_name="numba")


def glider_campaign() -> None:
    # a Monte Carlo run: the glider's frames with the run's samples taken in the kernel
    from sim_server.montecarlo.flight import fly_run
    run = fly_run("case3", ['stop.time="2 s"'], 0, kernel="numba")
    if "error" in run:
        raise RuntimeError(f"glider campaign: {run['error']}")


# name -> what a first start of that kind runs (bench/bench_startup.py uses the same names)
WARMERS = {
    "glider production (case3)": glider_production,
    "rigid body (nesc01)": rigid_body,
    "report12 (s5)": report12,
    "boost (boost01)": boost,
    "point-mass predictor (fig42)": point_mass_predictor,
    "glider campaign run (case3)": glider_campaign,
}


def warm(name: str) -> float:
    """Compile (or load from the cache) one kernel in this process; the wall seconds it took."""
    from sim_server import kernel
    if kernel.select("numba") != "numba":
        raise RuntimeError("numba is not installed: nothing to compile")
    t0 = time.perf_counter()
    WARMERS[name]()
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sim_server.kernel.warm",
                                 description="Compile every kernel into the on-disk cache.")
    ap.add_argument("--only", default="", help="comma-separated words: warm the kernels whose "
                                               "name contains one of them")
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1),
                    help="kernels compiled at the same time, each in its own process")
    a = ap.parse_args(argv)
    words = [w for w in a.only.split(",") if w]
    names = [n for n in WARMERS if not words or any(w in n for w in words)]
    if not names:
        print(f"warm: no kernel's name contains any of {words!r}; the kernels are: "
              + ", ".join(WARMERS), file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    # a fresh interpreter per kernel (spawn): each compiles what its own first start would
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max(1, a.jobs), mp_context=ctx,
                                                max_tasks_per_child=1) as pool:
        for name, s in zip(names, pool.map(warm, names)):
            print(f"warm: {name}: {s:.1f} s", flush=True)
    print(f"warm: {len(names)} kernels in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
