"""The parts of a frame kernel that do not depend on the formulation: the flat state vector's
layout and the flags a kernel returns, the step's bookkeeping, the classical RK4 stages
(App. D.2.2), the quaternion's renormalisation, the ramps, the first-altitude-minimum /
maximum detector and the stop conditions.

The production glider's, the rigid body's and the report_12state kernels
(sim_server/kernel/glider_frame.py, rigid_frame.py, report12_frame.py) are built from them;
each supplies its derivative, its altitude and (the gliders) its Mach floor test. Plain
scalar Python on a flat vector, so CPython runs it as the reference and
`sim_server.kernel.compile` compiles the same functions (docs/kernel.md). Every kernel shares
this layout, so `sim_server.simulation.Simulation` drives them all the same way; a state block
holds up to 14 floats (the report's 13-state leaves its last slot unused).
"""
from __future__ import annotations

import math
import sys
from types import SimpleNamespace

from sim_server.commands import ramp_step
from sim_server.stepgrid import grid_step, grid_time

N_BLOCK = 14       # the floats a state block holds (the largest state: the 14-state)
# --- the state vector st
Y = 0              # the state
Y_START = 14       # the state at the start of the last step
CMD_START = 28     # the commands in force during the last step
T_START = 31       # its start time
CMD = 32           # alpha, beta, bank commands in force (rad)
RAMP_ON = 35       # per axis: 1.0 while a ramp is active
RAMP_TARGET = 38
RAMP_RATE = 41
DET_Y = 44         # the detector's previous sample: state, commands, time, altitude
DET_CMD = 58
DET_T = 61
DET_ALT = 62
DET_HAS = 63       # 1.0 once there is a previous sample
PREV2_ALT = 64     # the altitude two samples ago
PREV2_HAS = 65
FOUND_MIN = 66
FOUND_MAX = 67
EV_Y = 68          # the sample an extremum event reports (the previous one at detection)
EV_CMD = 82
EV_T = 85
K = 86             # step index (exact as a float below 2**53)
MACH_SEEN = 87     # 1.0 once the Mach floor's event has been raised
EV_MACH = 88       # the Mach it reports
N_ST = 89

# --- the frame parameter vector fp
(F_DT, F_HAS_FINE, F_FINE_DT, F_K_FINE, F_N_FINE, F_RADIUS, F_HAS_ALT_BELOW, F_ALT_BELOW,
 F_HAS_TIME, F_TIME, F_MAX_TIME, F_MACH_FLOOR, F_MACH_BOUND) = range(13)
N_FP = 13

# --- flags returned
EV_MIN = 1
EV_MAX = 2
END_ALTITUDE_BELOW = 4
END_GROUND = 8
END_TIME = 16
END_MAX_TIME = 32
END_ANY = END_ALTITUDE_BELOW | END_GROUND | END_TIME | END_MAX_TIME
EV_MACH_FLOOR = 64



def step_time(st, fp):
    """(t, h) of the step about to be taken from st, on the step grid."""
    k = int(st[K])
    dt, has_fine, fine_dt = fp[F_DT], fp[F_HAS_FINE] != 0.0, fp[F_FINE_DT]
    k_fine, n_fine = int(fp[F_K_FINE]), int(fp[F_N_FINE])
    return (grid_time(k, dt, has_fine, fine_dt, k_fine, n_fine),
            grid_step(k, dt, has_fine, fine_dt, k_fine, n_fine))


def begin_step(st, n, t, y):
    """Keep the step's start (state, commands, time) and copy the state into y."""
    for i in range(n):
        st[Y_START + i] = st[Y + i]
        y[i] = st[Y + i]
    for i in range(3):
        st[CMD_START + i] = st[CMD + i]
    st[T_START] = t


def rk4_stage(ys, y, c, kv, n):
    """ys = y + c kv: the state an RK4 stage evaluates."""
    for i in range(n):
        ys[i] = y[i] + c * kv[i]


def rk4_finish(st, y, h, k1, k2, k3, k4, n):
    """The RK4 step's end into st's state: y + h/6 (k1 + 2 (k2 + k3) + k4)."""
    h6 = h / 6.0
    for i in range(n):
        st[Y + i] = y[i] + h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])


def renormalise_quaternion(st):
    """Keep the quaternion (state slots 6-9) on the unit sphere: RK4 does not keep its norm."""
    q0, q1, q2, q3 = st[Y + 6], st[Y + 7], st[Y + 8], st[Y + 9]
    n = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    st[Y + 6] = q0 / n
    st[Y + 7] = q1 / n
    st[Y + 8] = q2 / n
    st[Y + 9] = q3 / n


def end_step(st, fp, h):
    """Count the step, move the active ramps by it; returns the new time."""
    k = int(st[K]) + 1
    st[K] = k
    for i in range(3):
        if st[RAMP_ON + i] != 0.0:
            value, done = ramp_step(i, st[CMD + i], st[RAMP_TARGET + i], st[RAMP_RATE + i], h)
            st[CMD + i] = value
            if done:
                st[RAMP_ON + i] = 0.0
    return grid_time(k, fp[F_DT], fp[F_HAS_FINE] != 0.0, fp[F_FINE_DT], int(fp[F_K_FINE]),
                     int(fp[F_N_FINE]))


def detect(st, n, alt, alt_start, t1):
    """The detector on the step grid (first altitude minimum, then maximum) after a step that
    ended at altitude alt (alt_start: the step's start, used before there is a sample)."""
    flags = 0
    if st[DET_HAS] != 0.0 and st[PREV2_HAS] != 0.0:
        p_alt = st[DET_ALT]
        found = 0
        if st[FOUND_MIN] == 0.0 and p_alt < st[PREV2_ALT] and alt >= p_alt:
            st[FOUND_MIN] = 1.0
            found = EV_MIN
        elif (st[FOUND_MIN] != 0.0 and st[FOUND_MAX] == 0.0 and p_alt > st[PREV2_ALT]
              and alt <= p_alt):
            st[FOUND_MAX] = 1.0
            found = EV_MAX
        if found != 0:
            flags |= found
            for i in range(n):
                st[EV_Y + i] = st[DET_Y + i]
            for i in range(3):
                st[EV_CMD + i] = st[DET_CMD + i]
            st[EV_T] = st[DET_T]
    st[PREV2_ALT] = st[DET_ALT] if st[DET_HAS] != 0.0 else alt_start
    st[PREV2_HAS] = 1.0
    for i in range(n):
        st[DET_Y + i] = st[Y + i]
    for i in range(3):
        st[DET_CMD + i] = st[CMD + i]
    st[DET_T] = t1
    st[DET_ALT] = alt
    st[DET_HAS] = 1.0
    return flags


def stop_flags(fp, alt, t1):
    """The stop conditions, in the reference's order."""
    if fp[F_HAS_ALT_BELOW] != 0.0 and alt < fp[F_ALT_BELOW]:
        return END_ALTITUDE_BELOW
    if alt < 0.0:
        return END_GROUND
    if fp[F_HAS_TIME] != 0.0 and t1 >= fp[F_TIME] - 1e-9:
        return END_TIME
    if t1 >= fp[F_MAX_TIME] - 1e-9:
        return END_MAX_TIME
    return 0


def layout(n_y: int) -> SimpleNamespace:
    """What a driver needs to read and write a kernel's vectors: this module's offsets, sizes
    and flags with the state's length n_y."""
    names = {k: v for k, v in vars(sys.modules[__name__]).items() if k.isupper()}
    return SimpleNamespace(N_Y=n_y, **names)
