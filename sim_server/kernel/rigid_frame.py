"""The NESC rigid body's frame stepper: RK4 steps of `rigid_terms`
(sim_server/dynamics/rigid_body.py), the quaternion renormalised, the ramps moved, the
detector and the stop conditions (sim_server/kernel/frame_parts.py).

One plain-Python source on a flat state vector: CPython runs it as the reference kernel
(`st` a list), `sim_server.kernel.compile` compiles it with numba (`st` a numpy array); the
same bits either way (docs/kernel.md). The layout and the flags are frame_parts'.
"""
from __future__ import annotations

import math

from sim_server.dynamics.rigid_body import P_A_FT, P_FLAT, rigid_terms
from sim_server.kernel.frame_parts import (DET_HAS, K, Y, Y_START, begin_step, detect,
                                           end_step, renormalise_quaternion, rk4_finish,
                                           rk4_stage, step_time, stop_flags)
from sim_server.kernel.mathfns import new_vector
from sim_server.planet.wgs84 import ecef_to_geodetic

N_Y = 14


def rigid_altitude_ft(st, base, prm):
    """Altitude above the reference surface (geodetic on WGS-84) of the state at st[base]."""
    x, y, z = st[base], st[base + 1], st[base + 2]
    if prm[P_FLAT] == 0.0:
        return math.sqrt(x * x + y * y + z * z) - prm[P_A_FT]
    return ecef_to_geodetic(x, y, z, prm[P_A_FT], prm[P_FLAT])[2]


def rigid_step(st, prm, fp):
    """One RK4 step of the rigid body and the detector after it; returns flags."""
    t, h = step_time(st, fp)
    y = new_vector(N_Y)
    begin_step(st, N_Y, t, y)
    ys = new_vector(N_Y)
    hh = 0.5 * h
    k1, _aux = rigid_terms(t, y, prm)
    rk4_stage(ys, y, hh, k1, N_Y)
    k2, _aux = rigid_terms(t + hh, ys, prm)
    rk4_stage(ys, y, hh, k2, N_Y)
    k3, _aux = rigid_terms(t + hh, ys, prm)
    rk4_stage(ys, y, h, k3, N_Y)
    k4, _aux = rigid_terms(t + h, ys, prm)
    rk4_finish(st, y, h, k1, k2, k3, k4, N_Y)
    renormalise_quaternion(st)
    t1 = end_step(st, fp, h)
    alt = rigid_altitude_ft(st, Y, prm)
    alt_start = rigid_altitude_ft(st, Y_START, prm) if st[DET_HAS] == 0.0 else 0.0
    flags = detect(st, N_Y, alt, alt_start, t1)
    return flags | stop_flags(fp, alt, t1)


def rigid_frame(st, prm, fp, k_end):
    """Step until step index k_end or until a step raises a flag (returned; 0: k_end reached)."""
    while int(st[K]) < k_end:
        flags = rigid_step(st, prm, fp)
        if flags != 0:
            return flags
    return 0
