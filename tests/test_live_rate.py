"""The live panel's thinning (instruments/live_rate.py): what it keeps of a 100 Hz stream."""
from __future__ import annotations

import numpy as np

from instruments import live_rate


def _frames(t, **cols):
    return [{"t_s": float(ti), **{k: float(v[i]) for k, v in cols.items()}}
            for i, ti in enumerate(t)]


def test_series_frames_are_one_per_tenth_of_a_sim_second_and_restart_after_a_reset():
    rate = live_rate.LiveRate()
    t = np.arange(0, 1000) * 0.01                   # 10 s at 100 Hz
    kept = []
    for k in range(0, 1000, 25):                    # render ticks of 25 frames
        kept += rate.series_frames(_frames(t[k:k + 25]))
    kt = np.array([f["t_s"] for f in kept])
    assert len(kt) == 100 and np.allclose(np.diff(kt), 0.1)
    again = rate.series_frames(_frames([2.0, 2.01, 2.1]))   # sim time went back: a reset
    assert [f["t_s"] for f in again] == [2.0, 2.1]


def test_deadband_line_stays_within_twice_the_tolerance_keeps_peaks_and_steps():
    """A line through the kept samples (as the viewer draws it) is within 2 x the field's
    tolerance of every 10 Hz sample; the peak is kept within the tolerance; a command step
    stays a step (the sample before it is kept); a held value costs a row every MAX_GAP_S."""
    t = np.arange(0, 3000) * 0.1
    q = 400.0 * np.exp(-((t - 150.0) / 120.0) ** 2) + 2.0 * np.sin(t / 10.0)
    bank = np.where(t < 185.0, 0.0, 45.0)
    db = live_rate.Deadband()
    kept_t, kept = [], []
    for k in range(0, len(t), 7):                   # batches as the panel sends them
        sl = slice(k, k + 7)
        tt, vv = db.thin("e", ["qbar_psf", "bank_cmd_deg"], t[sl],
                         np.column_stack([q[sl], bank[sl]]), final=k + 7 >= len(t))
        kept_t.append(tt)
        kept.append(vv)
    kt, kv = np.concatenate(kept_t), np.vstack(kept)
    assert kt[-1] == t[-1] and np.all(np.diff(kt) > 0)
    assert len(kt) < len(t) / 5
    tol_q = live_rate.TOLERANCE["qbar_psf"]
    assert np.abs(np.interp(t, kt, kv[:, 0]) - q).max() <= 2 * tol_q + 1e-9
    assert kv[:, 0].max() >= q.max() - tol_q
    line = np.interp(t, kt, kv[:, 1])
    assert line[t < 185.0].max() == 0.0
    assert np.array_equal(line[t >= 185.0], bank[t >= 185.0])
    held = db.thin("h", ["bank_cmd_deg"], t, np.zeros((len(t), 1)))[0]
    assert np.diff(held).max() <= live_rate.MAX_GAP_S + 1e-9 and len(held) <= 300 / 5 + 1


def test_deadband_nan_edges_are_kept_and_sim_time_going_back_restarts():
    db = live_rate.Deadband()
    v = np.array([[np.nan], [np.nan], [1.0], [1.0], [np.nan]])
    tt, vv = db.thin("e", ["range_to_go_nmi"], np.arange(5.0), v)
    assert list(tt) == [0.0, 1.0, 2.0, 3.0, 4.0] and np.isnan(vv[-1, 0])
    tt, _ = db.thin("e", ["range_to_go_nmi"], np.array([1.0]), np.array([[1.0]]))
    assert list(tt) == [1.0]


def test_display_and_flush_are_rate_limited():
    rate = live_rate.LiveRate()
    shown = sum(rate.display_due(k * 0.05) for k in range(200))        # 20 Hz ticks for 10 s
    flushed = sum(rate.flush_due(k * 0.05) for k in range(200))
    assert shown == 10 * live_rate.DISPLAY_HZ and flushed == 10 / live_rate.FLUSH_EVERY_S
