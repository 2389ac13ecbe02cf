"""One compiled call per served frame: step the frame, observe its boundary and write the
observed floats' bytes into the state frame's buffer.

Serve and replay advance one frame per call, so a frame's cost there is mostly the Python
round trips around the compiled step (numba's dispatcher types every argument of every call;
the observe call and the codec are two more). This module folds them into one call on three
arrays whose layout is fixed for the flight: the work vector `w` (the frame kernel's state
vector, sim_server/kernel/frame_parts.py, then an observe switch and the observed values), the
constants `c` (the frame parameters, the steps per frame, where the rest starts, the floats'
byte offsets in the frame, the observe constants, the derivative's parameters) and the frame
buffer `b` (uint8: the state frame's head and keys, sim_server/server/frame_codec.py, with the
floats written in place, big-endian as msgpack's float64).

The glider's buffer also carries the frame's tail (sim_server/server/frame_codec.py,
TAIL_KEYS): the served call writes the frame number (from the step index), the wall time the
driver put in `w` before the frame, and the tail's other fields, which the driver packs once
per change into a store at the buffer's end; and it compares the h-V limits (docs/model/
reentry.md 11.1), so that per frame Python only takes the frame's bytes and one number (the
length and the limits' bits).

The step is the glider's kernel (sim_server/kernel/glider_frame.py) and the values are
glider_observe's, the reference's own functions on views of `w` and `c` (no copy, the same
bits: tests/test_observe_kernel.py). Plain Python on numpy arrays: CPython runs it as it is,
`sim_server.kernel.compile` compiles it; `sim_server.simulation.Simulation` calls the compiled
form directly (docs/kernel.md, the served frame).
"""
from __future__ import annotations

import numpy as np

from sim_server.kernel.frame_parts import (CMD, F_DT, F_FINE_DT, F_HAS_FINE, F_K_FINE,
                                           F_N_FINE, K, N_FP, N_ST, Y)
from sim_server.kernel.glider_frame import N_Y, glider_frame
from sim_server.kernel.glider_observe import glider_observe
from sim_server.kernel.report12_frame import report12_frame
from sim_server.kernel.rigid_frame import rigid_frame
from sim_server.stepgrid import grid_time

# --- the work vector w
W_OBSERVE = N_ST   # 1.0: observe the boundary a served frame steps to
W_WALL = N_ST + 1  # in: the wall time (UNIX s) the frame's tail carries
W_TAIL = N_ST + 2  # out: the frame's length in bytes * 8 + the limits' bits (LIMIT_BITS)
W_OBS = N_ST + 3   # the observed values (sim_server.outputs.OBSERVED_FIELDS order)

# --- the constants c: the frame parameters first (the frame kernel's fp), then
C_SPF = N_FP       # steps per frame
C_N_OBS = N_FP + 1
C_KC_AT = N_FP + 2     # where the observe constants start
C_PRM_AT = N_FP + 3    # where the derivative's parameters start (to the end of c)
C_TAIL_AT = N_FP + 4   # where the frame number's bytes go in b (0: no tail is written)
C_MID_AT = N_FP + 5    # the tail's stored bytes between the frame number and the wall time
C_MID_N = N_FP + 6
C_REST_AT = N_FP + 7   # ... and after the wall time
C_REST_N = N_FP + 8
C_LIM_IDX = N_FP + 9   # the limits' observed values: 3 indices into w[W_OBS:]
C_LIM_VAL = N_FP + 12  # and the 3 limits
C_BYTES = N_FP + 15    # the observed floats' byte offsets in b (C_N_OBS of them)
N_LIMITS = 3
LIMIT_BITS = 8         # W_TAIL's low part: bit i set while limit i's value is above it


def work_size(n_obs: int) -> int:
    return W_OBS + n_obs


def constants(fp, spf: int, n_obs: int, kc, prm) -> list:
    """c for the frame parameters fp, spf steps per frame, n_obs observed values, observe
    constants kc and parameters prm; the byte offsets are 0 until a frame buffer is set
    (set_byte_offsets)."""
    kc_at = C_BYTES + n_obs
    head = list(fp) + [float(spf), float(n_obs), float(kc_at), float(kc_at + len(kc))]
    head += [0.0] * (C_BYTES - len(head))        # no tail and no limits until set_tail
    return head + [0.0] * n_obs + list(kc) + list(prm)


def set_byte_offsets(c, offsets) -> None:
    for i, o in enumerate(offsets):
        c[C_BYTES + i] = float(o)


def set_limits(c, indices, limits) -> None:
    """The h-V limits the served frame compares: observed value indices[i] above limits[i]."""
    for i in range(N_LIMITS):
        c[C_LIM_IDX + i], c[C_LIM_VAL + i] = float(indices[i]), float(limits[i])


def set_tail(c, tail_at: int, mid_at: int, mid_n: int, rest_at: int, rest_n: int) -> None:
    """Where the tail goes in b and where its stored bytes are (frame_codec's layout)."""
    c[C_TAIL_AT], c[C_MID_AT], c[C_MID_N] = float(tail_at), float(mid_at), float(mid_n)
    c[C_REST_AT], c[C_REST_N] = float(rest_at), float(rest_n)


def _put_be(b, o, x, n):
    """The n low bytes of the integer x at b[o:], big-endian (msgpack's order)."""
    for j in range(n):
        b[o + j] = (x >> (8 * (n - 1 - j))) & 0xFF


def _pack_uint(b, o, x):
    """x >= 0 as msgpack packs it (the smallest form: fixint, uint 8/16/32/64) at b[o:];
    returns the bytes written."""
    if x < 128:
        b[o] = x
        return 1
    if x < 256:
        marker, n = 0xCC, 1
    elif x < 65536:
        marker, n = 0xCD, 2
    elif x < 4294967296:
        marker, n = 0xCE, 4
    else:
        marker, n = 0xCF, 8
    b[o] = marker
    _put_be(b, o + 1, x, n)
    return n + 1


def glider_served_tail(w, c, b):
    """The tail after the observed floats (frame_codec.TAIL_KEYS): the frame number, the
    stored bytes to the wall time's marker, the wall time w[W_WALL], the rest; then
    w[W_TAIL] = the frame's length * LIMIT_BITS + the limits' bits."""
    at = int(c[C_TAIL_AT])
    if at == 0:
        return
    st = w[0:N_ST]
    o = at + _pack_uint(b, at, -(-int(st[K]) // int(c[C_SPF])))
    m, n = int(c[C_MID_AT]), int(c[C_MID_N])
    for i in range(n):
        b[o + i] = b[m + i]
    o += n
    _put_be(b, o, w[W_WALL:W_WALL + 1].view(np.int64)[0], 8)
    o += 8
    m, n = int(c[C_REST_AT]), int(c[C_REST_N])
    for i in range(n):
        b[o + i] = b[m + i]
    o += n
    bits = 0
    for i in range(N_LIMITS):
        if w[W_OBS + int(c[C_LIM_IDX + i])] > c[C_LIM_VAL + i]:
            bits += 1 << i
    w[W_TAIL] = float(o * LIMIT_BITS + bits)


def _k_end(st, c):
    return int(st[K]) + int(c[C_SPF])


def pack_float64_be(b, c, vals, start, n):
    """The n floats vals[start:] as msgpack's float64 bytes (big-endian) at b's offsets."""
    bits = vals[start:start + n].view(np.int64)
    for i in range(n):
        o = int(c[C_BYTES + i])
        x = bits[i]
        for j in range(8):
            b[o + j] = (x >> (56 - 8 * j)) & 0xFF


def glider_served_observe(w, c, b):
    """Observe the boundary w's state is at into w[W_OBS:] and write the bytes into b."""
    fp = c[0:N_FP]
    kc = c[int(c[C_KC_AT]):int(c[C_PRM_AT])]
    prm = c[int(c[C_PRM_AT]):]
    st = w[0:N_ST]
    t = grid_time(int(st[K]), fp[F_DT], fp[F_HAS_FINE] != 0.0, fp[F_FINE_DT],
                  int(fp[F_K_FINE]), int(fp[F_N_FINE]))
    v = glider_observe(t, st[Y:Y + N_Y], (st[CMD], st[CMD + 1], st[CMD + 2]), prm, kc)
    n = int(c[C_N_OBS])
    for i in range(n):
        w[W_OBS + i] = v[i]
    pack_float64_be(b, c, w, W_OBS, n)
    glider_served_tail(w, c, b)


def glider_served_frame(w, c, b):
    """One frame of the production glider (glider_frame to the next frame boundary); when it
    raised no flag and w[W_OBSERVE] is set, the boundary observed and packed. Returns the
    frame kernel's flags."""
    st = w[0:N_ST]
    flags = glider_frame(st, c[int(c[C_PRM_AT]):], c[0:N_FP], _k_end(st, c))
    if flags == 0 and w[W_OBSERVE] != 0.0:
        glider_served_observe(w, c, b)
    return flags


def rigid_served_frame(w, c, b):
    """One frame of the NESC rigid body (rigid_frame); it observes in Python."""
    st = w[0:N_ST]
    return rigid_frame(st, c[int(c[C_PRM_AT]):], c[0:N_FP], _k_end(st, c))


def report12_served_frame(w, c, b):
    """One frame of the report's 12-state form (report12_frame); it observes in Python."""
    st = w[0:N_ST]
    return report12_frame(st, c[int(c[C_PRM_AT]):], c[0:N_FP], _k_end(st, c))
