"""A Monte Carlo run's frames: the production glider's steps (sim_server.kernel.glider_frame's
`glider_step`) with the run's samples taken inside the same loop, so a whole run is a handful
of kernel calls (one per command, event and the end) instead of one per sample.

A sample is what `udoftt run --out x.csv --every S` writes a row for: the start, the first frame
boundary at or after every S seconds of sim time, and the end (sim_server/fast_time.py). Each
one updates the run's peaks (heating rate, dynamic pressure, load factor: the published values,
sim_server/kernel/glider_observe.py's, from one evaluation of the dynamics: `peak_values`)
and, every `trace_every` seconds, the h-V trace.

The kernel samples only the frame boundaries strictly between its start and `k_end`: those are
the boundaries where nothing happens in Python (no command due; Simulation.step_frames stops the
kernel at those). The boundary it returns at is sampled by its caller, after the commands due
there are applied, with the same `take_sample`: the same samples, the same bits, as sampling
every boundary from Python (tests/test_montecarlo.py).

Plain Python on flat vectors, the reference under CPython and compiled by
`sim_server.kernel.compile` (docs/kernel.md).
"""
from __future__ import annotations

from sim_server.dynamics.production import (AUX_ALT, AUX_CX, AUX_CZ, AUX_QBAR, AUX_V_D,
                                            AUX_V_E, AUX_V_N, RATE_HEAT, production_terms,
                                            relative_speed_ft_s)
from sim_server.kernel.frame_parts import (CMD, F_DT, F_FINE_DT, F_HAS_FINE, F_K_FINE,
                                           F_N_FINE, K, Y)
from sim_server.kernel.glider_frame import N_Y, glider_step
from sim_server.kernel.mathfns import new_vector
from sim_server.outputs import K_WS, load_factor_g
from sim_server.stepgrid import grid_time

# --- the sampler vector smp
S_NEXT = 0          # the next sample time (s): sampled at the first boundary >= it
S_EVERY = 1         # the sample period (s)
S_NEXT_TRACE = 2    # the next trace time (s)
S_TRACE_EVERY = 3   # the trace period (s)
S_N_TRACE = 4       # trace points so far
N_SMP = 5

# the peaks: heating rate, dynamic pressure, load factor (Simulation.peak_sample's order)
N_PEAKS = 3


def take_sample(t, alt, v_rel, heat, qbar, g, ended, smp, peaks, trace_v, trace_h):
    """One sample's values into the peaks and, when due (or at the end), the trace."""
    if heat > peaks[0]:
        peaks[0] = heat
    if qbar > peaks[1]:
        peaks[1] = qbar
    if g > peaks[2]:
        peaks[2] = g
    if t >= smp[S_NEXT_TRACE] - 1e-9 or ended:
        n = int(smp[S_N_TRACE])
        if n >= len(trace_v):
            return          # never, for the caller's capacity; compiled code checks no bounds
        trace_v[n] = v_rel
        trace_h[n] = alt
        smp[S_N_TRACE] = n + 1
        smp[S_NEXT_TRACE] += smp[S_TRACE_EVERY]


def peak_values(st, prm, kc, t):
    """(t, alt_ft, v_rel_ft_s, heat_btu_ft2_s, qbar_psf, load_factor_g) of the kernel state st
    at time t, its commands in force: glider_observe's values, bit for bit, from one
    evaluation of the dynamics and the outputs' two formulas for them, without the rest of
    the outputs (a run takes a sample every few steps)."""
    rates, aux = production_terms(t, st[Y:Y + N_Y], (st[CMD], st[CMD + 1], st[CMD + 2]), prm,
                                  False)
    qbar = aux[AUX_QBAR]
    v_rel = relative_speed_ft_s(aux[AUX_V_N], aux[AUX_V_E], aux[AUX_V_D])
    # the outputs' side force coefficient is 0 (production_raw)
    g = load_factor_g(qbar, aux[AUX_CX], 0.0, aux[AUX_CZ], kc[K_WS])
    return t, aux[AUX_ALT], v_rel, rates[RATE_HEAT], qbar, g


def sample_state(st, prm, kc, t, ended, smp, peaks, trace_v, trace_h):
    """take_sample of the kernel state st at time t (its commands in force)."""
    t, alt, v_rel, heat, qbar, g = peak_values(st, prm, kc, t)
    take_sample(t, alt, v_rel, heat, qbar, g, ended, smp, peaks, trace_v, trace_h)


def next_sample_after(smp, t):
    """Move the next sample time past t (sim_server/fast_time.fly's rule)."""
    while smp[S_NEXT] <= t + 1e-9:
        smp[S_NEXT] += smp[S_EVERY]


def campaign_frames(st, prm, fp, k_end, kc, spf, smp, peaks, trace_v, trace_h):
    """glider_frame's contract (step to k_end or to a flagged step, return the flags) with the
    samples due at the frame boundaries strictly before k_end taken on the way."""
    y, ys = new_vector(N_Y), new_vector(N_Y)
    while int(st[K]) < k_end:
        flags = glider_step(st, prm, fp, y, ys)
        if flags != 0:
            return flags
        k = int(st[K])
        if k < k_end and k % spf == 0:
            t = grid_time(k, fp[F_DT], fp[F_HAS_FINE] != 0.0, fp[F_FINE_DT], int(fp[F_K_FINE]),
                          int(fp[F_N_FINE]))
            if t >= smp[S_NEXT] - 1e-9:
                sample_state(st, prm, kc, t, False, smp, peaks, trace_v, trace_h)
                next_sample_after(smp, t)
    return 0
