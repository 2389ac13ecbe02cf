"""How much of a live server's stream the panel logs, and how often.

A server publishes every frame (100 Hz of sim time; 500 frames a wall second at 5x). Logging all
of them made a 5x Case II recording grow to 290 MB in 173,856 chunks and left the web viewer
minutes behind. Live, the panel therefore logs:

- the time series from one frame per `series_every_s` of sim time (default 0.1 s, the rate a
  session records), then per series entity only the samples that leave a dead band
  (`Deadband`: a value that moved more than its field's tolerance, about 0.1-0.2 % of a
  plot's full scale, from the last sample kept, the sample just before such a move so that a
  step stays a step, and one every MAX_GAP_S): a line drawn through them stays within twice
  the tolerance of the 10 Hz one, and peaks are kept (tests/test_live_rate.py); a held command costs a row every 5 s;
  sent with `send_columns` once per `flush_every_s` wall seconds (default 2 s), so each series
  entity gets one chunk every two seconds instead of one per render tick (the series are
  about half of the chunks; the readout, which shows the sim time, stays at `display_hz`);
- the heavy displays (h-V point, map position, 3-D vehicle, ADI, readout) at most
  `display_hz` times a wall second (default 2), always the newest frame, and always the last
  frame of a run. Each display entity is a chunk of its own: at 5 Hz, with a nine-entity ADI,
  the panel sent about 80 chunks a wall second and rerun's web viewer on a software renderer
  fell minutes behind; at 1 Hz it sends about 25, at 2 Hz about 30. The web viewer draws back
  to back while a live recording grows, whatever the rate, so the rate sets how old the
  newest display is: at 2 Hz the live Case II panel was 0.9-1.0 s behind the server (median)
  and at most 1.4-1.5 s, against 1.3 and 2.1 s at 1 Hz (docs/panel.md, "Watching live in a
  browser").

rerun's batcher (`flush_tick`, see `recording`) then gathers the display rows of a tenth of a
second into one chunk per entity. On close the saved .rrd is compacted (instruments.logging_sinks).
"""
from __future__ import annotations

import math

import numpy as np

SERIES_EVERY_S = 0.1      # sim seconds between series samples (a session's 10 Hz)
FLUSH_EVERY_S = 2.0       # wall seconds between series batches (one chunk per series entity each)
DISPLAY_HZ = 2.0          # display updates per wall second (see the docstring)
BATCH_FLUSH_TICK_S = 0.1  # rerun batcher: wall seconds of rows gathered into one chunk


def recording(application_id: str, recording_id: str):
    """The live recording, made the global default; its batcher gathers rows for
    BATCH_FLUSH_TICK_S (rerun's default is 0.2 s; a display tick's rows are one chunk per
    entity either way, and a shorter tick sends them sooner)."""
    import rerun as rr

    return rr.RecordingStream(application_id, recording_id=recording_id, make_default=True,
                              batcher_config=rr.ChunkBatcherConfig(flush_tick=BATCH_FLUSH_TICK_S))


class LiveRate:
    """Which live frames go to the series and when the series and the displays are due."""

    def __init__(self, series_every_s: float = SERIES_EVERY_S,
                 flush_every_s: float = FLUSH_EVERY_S, display_hz: float = DISPLAY_HZ):
        self.series_every_s = series_every_s
        self.flush_every_s = flush_every_s
        self.display_period_s = 1.0 / display_hz
        self.last_series_tick = None
        self.last_t_s = -math.inf
        self.last_flush_wall = -math.inf
        self.last_display_wall = -math.inf

    def series_frames(self, states) -> list:
        """The frames that start a new `series_every_s` interval of sim time (sim time going
        back, after a reset or a restore, starts again)."""
        keep = []
        for s in states:
            t = float(s["t_s"])
            if t < self.last_t_s:
                self.last_series_tick = None
            self.last_t_s = t
            k = math.floor(t / self.series_every_s + 1e-9)
            if self.last_series_tick is None or k > self.last_series_tick:
                self.last_series_tick = k
                keep.append(s)
        return keep

    def flush_due(self, now: float) -> bool:
        if now - self.last_flush_wall >= self.flush_every_s - 1e-6:
            self.last_flush_wall = now
            return True
        return False

    def display_due(self, now: float) -> bool:
        if now - self.last_display_wall >= self.display_period_s - 1e-6:
            self.last_display_wall = now
            return True
        return False


MAX_GAP_S = 5.0           # sim seconds: a series sample at least this often
# dead band per state field (units in the names); fields not named: DEFAULT_REL of the value
TOLERANCE = {
    "alt_ft": 300.0, "v_rel_ft_s": 20.0, "v_inertial_ft_s": 20.0, "gamma_deg": 0.02,
    "qbar_psf": 1.0, "heat_btu_ft2_s": 0.5, "load_factor_g": 0.01, "mach": 0.05,
    "range_nmi": 5.0, "range_to_go_nmi": 5.0,
    "alpha_deg": 0.05, "alpha_cmd_deg": 0.05, "beta_deg": 0.01, "beta_cmd_deg": 0.01,
    "bank_deg": 0.2, "bank_cmd_deg": 0.2, "alpha_total_deg": 0.05,
    "thrust_lb": 500.0, "weight_lb": 200.0, "vgo_ft_s": 20.0,
    "delta_theta_deg": 0.05, "delta_psi_deg": 0.05, "delta_phi_deg": 0.05,
    "perigee_alt_ft": 2_000.0, "apogee_alt_ft": 2_000.0, "target_perigee_alt_ft": 1.0,
}
DEFAULT_REL = 1e-3


class Deadband:
    """Per series entity, the samples worth sending (see the module's docstring)."""

    def __init__(self, max_gap_s: float = MAX_GAP_S):
        self.max_gap_s = max_gap_s
        self.kept: dict = {}        # entity -> (t, values) of the last sample kept
        self.held: dict = {}        # entity -> (t, values) of the last sample not kept

    @staticmethod
    def _moved(a, b, tol) -> bool:
        """A NaN on one side only, or a value more than its tolerance away (plain floats: a
        row has a handful of fields, where numpy's per-call cost dominated the panel's CPU)."""
        for x, y, d in zip(a, b, tol):
            xn, yn = x != x, y != y
            if xn or yn:
                if xn != yn:
                    return True
            elif abs(x - y) > d:
                return True
        return False

    def thin(self, entity: str, fields, t, data, final: bool = False):
        """(t, data) of the rows of `data` (one column per field) to send; `final`: also the
        last one (the end of a run)."""
        tol_abs = [TOLERANCE.get(k, 0.0) for k in fields]
        out_t, out_v = [], []
        kept, held = self.kept.get(entity), self.held.get(entity)
        moved, max_gap = self._moved, self.max_gap_s
        for ti, row in zip(np.asarray(t, float).tolist(), np.asarray(data, float).tolist()):
            if kept is not None and ti < kept[0]:          # a reset or a restore
                kept, held = None, None
            if kept is None:
                take, tol = True, None
            else:
                tol = [ta if ta > 0.0 else DEFAULT_REL * abs(kv) + 1e-12
                       for ta, kv in zip(tol_abs, kept[1])]
                take = ti - kept[0] >= max_gap or moved(row, kept[1], tol)
            if take:
                if held is not None and moved(row, held[1], tol):   # a step
                    out_t.append(held[0])
                    out_v.append(held[1])
                out_t.append(ti)
                out_v.append(row)
                kept, held = (ti, row), None
            else:
                held = (ti, row)
        if final and held is not None:
            out_t.append(held[0])
            out_v.append(held[1])
            kept, held = held, None
        self.kept[entity], self.held[entity] = kept, held
        if not out_t:
            return np.empty(0), np.empty((0, np.shape(data)[1]))
        return np.asarray(out_t, float), np.asarray(out_v, float)


def send_series(entities, times_s, columns: dict, deadband: Deadband | None = None,
                final: bool = False) -> int:
    """One send_columns per entity for a batch of frames: `entities` is [(entity, [field,
    ...])], `columns` maps field -> values. With a dead band only the samples it keeps.
    Returns the rows sent."""
    import rerun as rr

    from instruments import blueprint as bp

    t = np.asarray(times_s, float)
    sent = 0
    for ent, fields in entities:
        data = np.column_stack([np.asarray(columns[k], float) for k in fields])
        tt = t
        if deadband is not None:
            tt, data = deadband.thin(ent, fields, t, data, final=final)
        if len(tt):
            rr.send_columns(ent, indexes=[rr.TimeColumn(bp.TIMELINE, duration=tt)],
                            columns=rr.Scalars.columns(scalars=data))
            sent += len(tt)
    return sent
