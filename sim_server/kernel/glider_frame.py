"""The glider's frame stepper (production formulation): RK4 steps of `production_terms` with
the commands in force, ramps held constant within a step, quaternion renormalisation, the
first altitude minimum / maximum and the stop conditions.

Built from the shared parts of sim_server/kernel/frame_parts.py (the vector layout, the step's
bookkeeping, RK4 stages, ramps, detector, stop conditions); the Mach floor test is the
glider's own. Plain Python on a flat state vector `st` so that one source is both the
reference kernel (CPython, `st` a list) and the compiled one (`sim_server.kernel.compile`,
`st` a numpy array). It returns flags; `sim_server.simulation.Simulation` builds the events
from them (docs/model/reentry.md 10: commands are applied at frame boundaries only; the
detector works on the step grid).
"""
from __future__ import annotations

from sim_server.dynamics.production import glider_altitude_ft, production_terms
from sim_server.kernel.frame_parts import (CMD, DET_HAS, EV_MACH, EV_MACH_FLOOR, F_MACH_BOUND,
                                           F_MACH_FLOOR, K, MACH_SEEN, Y, Y_START, begin_step,
                                           detect, end_step, renormalise_quaternion,
                                           rk4_finish, rk4_stage, step_time, stop_flags)
from sim_server.kernel.mathfns import new_vector

N_Y = 14
AUX_MACH = 20      # Mach's place in production_terms' aux tuple


def state_altitude_ft(st, base, prm):
    """The altitude of the state at st[base:] (above the sphere or the ellipsoid of prm)."""
    return glider_altitude_ft(st[base], st[base + 1], st[base + 2], prm)


def mach_floor_flag(st, prm, fp, t1, y):
    """The Mach floor of the trimmed aerodynamics (docs/model/reentry.md 13.4.12), raised once:
    a cheap bound on the inertial ECI speed first, then Mach at the step's end (one derivative
    call, y its scratch vector). Returns EV_MACH_FLOOR or 0."""
    if st[MACH_SEEN] != 0.0 or fp[F_MACH_BOUND] <= 0.0:
        return 0
    v2 = st[Y + 3] * st[Y + 3] + st[Y + 4] * st[Y + 4] + st[Y + 5] * st[Y + 5]
    if v2 > fp[F_MACH_BOUND] * fp[F_MACH_BOUND]:
        return 0
    for i in range(N_Y):
        y[i] = st[Y + i]
    _r, aux = production_terms(t1, y, (st[CMD], st[CMD + 1], st[CMD + 2]), prm, False)
    if aux[AUX_MACH] < fp[F_MACH_FLOOR]:
        st[MACH_SEEN] = 1.0
        st[EV_MACH] = aux[AUX_MACH]
        return EV_MACH_FLOOR
    return 0


def glider_step(st, prm, fp, y, ys):
    """One RK4 step of the production glider and the detector after it; returns flags.
    y, ys: scratch vectors of N_Y floats (the step's start and its stages' states), allocated
    once per kernel call by the caller (glider_frame): two allocations a step were a few per
    cent of a compiled step."""
    t, h = step_time(st, fp)
    begin_step(st, N_Y, t, y)
    # classical RK4 (App. D.2.2), the command held over the step (docs/model/reentry.md 10)
    cmd = (st[CMD], st[CMD + 1], st[CMD + 2])
    hh = 0.5 * h
    k1, _aux = production_terms(t, y, cmd, prm, False)
    rk4_stage(ys, y, hh, k1, N_Y)
    k2, _aux = production_terms(t + hh, ys, cmd, prm, False)
    rk4_stage(ys, y, hh, k2, N_Y)
    k3, _aux = production_terms(t + hh, ys, cmd, prm, False)
    rk4_stage(ys, y, h, k3, N_Y)
    k4, _aux = production_terms(t + h, ys, cmd, prm, False)
    rk4_finish(st, y, h, k1, k2, k3, k4, N_Y)
    renormalise_quaternion(st)
    t1 = end_step(st, fp, h)
    alt = state_altitude_ft(st, Y, prm)
    alt_start = state_altitude_ft(st, Y_START, prm) if st[DET_HAS] == 0.0 else 0.0
    flags = detect(st, N_Y, alt, alt_start, t1)
    flags |= mach_floor_flag(st, prm, fp, t1, y)
    return flags | stop_flags(fp, alt, t1)


def glider_frame(st, prm, fp, k_end):
    """Step until step index k_end or until a step raises a flag (returned; 0: k_end reached)."""
    y, ys = new_vector(N_Y), new_vector(N_Y)
    while int(st[K]) < k_end:
        flags = glider_step(st, prm, fp, y, ys)
        if flags != 0:
            return flags
    return 0
