"""The de-orbit planner's wall time on a live mission state: mission01 flown to the first frame
of its deorbit phase (300 s), then `deorbit.MissionPlanner`'s two panel calls from that state
frame (docs/model/missions.md 7):

- the point mass: `landing_if_burn_now` (one trajectory: coast, 3,500 ft/s burn, entry with
  gamma_hold, at the planner's 0.1 s step), the same at a 1 s step for the ratio, and
  `burn_for_target` over one orbital period for a target where a burn at 1,200 s lands;
- the 6-DOF (the mission's own core in fast time, instruments/deorbit_core.py):
  `landing_if_burn_now`, and `burn_for_target` over 600 s for the point where it lands a burn
  at 450 s (the point mass's scan, then the 6-DOF refinement's flights).

    python bench/bench_planner.py [--repeats 5] [--kernel numba|python]

Prints each figure's median and the same-run ratios; the first call in a fresh process pays
the kernel compile (reported apart). The machine may be shared: the load average is printed.
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--kernel", default=None, help="python or numba (default: the process's)")
    args = ap.parse_args()
    if args.kernel:
        os.environ["UDOFTT_KERNEL"] = args.kernel
    from instruments import deorbit
    from sim_server import kernel
    from sim_server.mission.core import MissionSimulation
    from sim_server.mission.scenario import load

    ms = load("mission01")
    sim = MissionSimulation(ms)
    while sim.phase.name != "deorbit":
        sim.step_frames(1 << 30)
    st = sim.outputs()
    seen = tuple(sorted({e.kind for e in sim.events if e.frame < st["frame"]}))
    six = deorbit.MissionPlanner.from_mission(ms)
    pl = dataclasses.replace(six, six_dof=False)
    coarse = dataclasses.replace(pl, dt_s=1.0)
    t0 = time.perf_counter()
    pl.landing_if_burn_now(st)
    first = time.perf_counter() - t0
    r, v, t = deorbit.eci_of_frame(st, pl.model.omega_rad_s)
    aim = deorbit.landing(pl.model, r, v, t, 1200.0, pl.delta_v_ft_s, pl.accel_ft_s2,
                          **pl._kw(st, ()))

    def timed(fn, n):
        out = []
        for _ in range(n):
            t0 = time.perf_counter()
            fn()
            out.append(time.perf_counter() - t0)
        return statistics.median(out)

    now = timed(lambda: pl.landing_if_burn_now(st), args.repeats)
    now_1s = timed(lambda: coarse.landing_if_burn_now(st), args.repeats)
    plan = pl.burn_for_target(st, aim.lat_rad, aim.lon_rad)
    target = timed(lambda: pl.burn_for_target(st, aim.lat_rad, aim.lon_rad),
                   max(1, args.repeats // 2))
    six_now = timed(lambda: six.landing_if_burn_now(st, events_seen=seen),
                    max(1, args.repeats // 2))
    aim6 = six._six_dof(st, 450.0, six.delta_v_ft_s, seen)
    t0 = time.perf_counter()
    plan6 = six.burn_for_target(st, aim6.lat_rad, aim6.lon_rad, window_s=600.0,
                                events_seen=seen)
    six_target = time.perf_counter() - t0
    print(f"kernel {kernel.active()}; load average {os.getloadavg()[0]:.1f} (machine may be shared)")
    print(f"first call (compile included): {first:.2f} s")
    print(f"landing_if_burn_now, 0.1 s step: median {now:.3f} s; 1 s step {now_1s:.3f} s "
          f"(ratio {now / now_1s:.1f})")
    print(f"burn_for_target, one period: median {target:.2f} s ({target / now:.0f}x burn-now); "
          f"answer {plan.burn_start_s:.1f} s for the 1,200 s target, "
          f"{plan.miss_nmi:.2f} nmi predicted miss")
    print(f"6-DOF landing_if_burn_now: median {six_now:.2f} s ({six_now / now:.0f}x the point "
          f"mass's)")
    print(f"6-DOF burn_for_target over 600 s (one run): {six_target:.1f} s; answer "
          f"{plan6.burn_start_s:.2f} s for the 450 s target, {plan6.miss_nmi:.2f} nmi predicted "
          f"miss ({plan6.model})")


if __name__ == "__main__":
    main()
