"""The instrument panel process: state frames in, rerun views out (docs/model/reentry.md 12).

`Panel` turns state frames and events into the views of instruments.blueprint on the `sim_time`
timeline:

- time series (h, V, gamma, q, heating, load factor, Mach, range flown / to go, alpha / beta /
  bank and their commands) for every state frame received, batched with `send_columns`;
- the heavy displays (h-V point and trail, map position and track, 3-D vehicle, ADI, readout)
  once per display tick: live, the newest frame of each render tick; from a session, the first
  frame of every `display_every_s` of sim time (and the last frame);
- predictions (predicted path, landing point, footprint, maximum-cross-range points) every
  `predict_every_s`: live in a background process (wall seconds), from a session inline at the
  first frame of every `predict_every_s` of sim time;
- events as a text log at their sim time.
"""
from __future__ import annotations

import math
import signal
import threading
import time

import numpy as np
import rerun as rr

from instruments import blueprint as bp
from instruments import corridor, geo, live_rate, map_frame, prediction, views
from instruments.models import FlightModel
from instruments.predictor import NMI_FT
from instruments.ticks import tick_index

SERIES_FIELDS = sorted({k for _t, items in bp.SERIES.values() for _n, k, _c in items} |
                       {k for items in bp.ANGLES.values() for _n, k, _c in items})


class Panel:
    def __init__(self, scenario, *, predict: str = "inline", predict_every_s: float = 60.0,
                 display_every_s: float = 0.5, cfg: prediction.Config = prediction.Config(),
                 with_recovery: bool = True, log=print, model: FlightModel | None = None,
                 origin_deg: tuple | None = None, alpha_ref_deg: float | None = None):
        """model, origin_deg (lat, lon) and alpha_ref_deg replace what the scenario's own
        model and initial state give (a mission's re-entry starts where the coast ends)."""
        self.scenario = scenario
        self.model = model or FlightModel.from_scenario(scenario)
        self.predict = predict
        self.predict_every_s = predict_every_s
        self.display_every_s = display_every_s
        self.cfg = cfg
        self.log = log
        ic = scenario.initial
        self.alpha_ref_deg = math.degrees(ic.alpha_rad) if alpha_ref_deg is None else alpha_ref_deg
        self.corridor = corridor.compute(self.model, self.alpha_ref_deg, with_recovery=with_recovery)
        self.lat0, self.lon0 = origin_deg or (math.degrees(ic.latitude_rad),
                                              math.degrees(ic.longitude_rad))
        self.events_seen: set = set()
        self.prev_display: dict | None = None
        self.last_display_tick = -1
        self.last_predict_tick = -1
        self.last_predict_wall = -math.inf
        self.landing = None            # (lat_rad, lon_rad) of the latest predicted landing
        self.footprint = None
        self.footprint_t = None
        self.epoch = None
        self.worker = prediction.Worker(scenario, cfg, model) if predict == "worker" else None
        self.counts = {"states": 0, "series": 0, "displays": 0, "predictions": 0, "events": 0}
        self.rate = live_rate.LiveRate()
        self.clock = views.ClockSlips()
        self.live_rows: list[dict] = []
        self.deadband = live_rate.Deadband()
        self.unchanged = views.Unchanged()   # live: ADI parts that did not move are not re-logged
        self.newest: dict | None = None
        self.map_frame = map_frame.MapFrame(bp.MAP_GRATICULE, bp.MAP_COASTLINES, bp.MAP_LABELS,
                                            (self.lat0, self.lon0))

    def blueprint(self):
        return bp.blueprint(map_zoom=self.map_frame.zoom())

    def _frame_map(self, t_s: float) -> None:
        """Re-frame the map when its points call for it (instruments.map_frame): the earth in
        the new box, and the blueprint again with the zoom that shows it."""
        if self.map_frame.refresh(t_s):
            rr.send_blueprint(self.blueprint(), make_active=True, make_default=True)

    # ----- static ------------------------------------------------------------------------
    def log_static(self, with_mesh: bool = True) -> None:
        views.log_static(self.corridor, self.lat0, self.lon0, with_mesh)

    # ----- events ------------------------------------------------------------------------
    def on_events(self, events) -> None:
        for e in events:
            if self.clock.note(e):
                continue
            kind = e.get("kind", "")
            if kind in ("reset", "restored"):
                self.events_seen.clear()
            else:
                self.events_seen.add(kind)
            rr.set_time(bp.TIMELINE, duration=float(e.get("t_s", 0.0)))
            views.log_event(e)
            self.counts["events"] += 1

    # ----- states ------------------------------------------------------------------------
    def _range_to_go(self, s: dict) -> float:
        if self.landing is None:
            return float("nan")
        return float(geo.central_angle(math.radians(s["lat_deg"]), math.radians(s["lon_deg"]),
                                       self.landing[0], self.landing[1])
                     * self.model.radius_ft / NMI_FT)

    def _readout(self, s: dict) -> str:
        lines = [f"**sim t** {s['t_s']:,.1f} s &nbsp; **h** {s['alt_ft']:,.0f} ft &nbsp; "
                 f"**V** {s['v_rel_ft_s']:,.0f} ft/s &nbsp; **gamma** {s['gamma_deg']:+.2f} deg",
                 f"**range flown** {s['range_nmi']:,.0f} n.mi. &nbsp; **to go** " +
                 (f"{self._range_to_go(s):,.0f} n.mi." if self.landing else "(no prediction yet)"),
                 f"**alpha** {s['alpha_deg']:.1f} ({s['alpha_cmd_deg']:.1f}) &nbsp; **beta** "
                 f"{s['beta_deg']:+.2f} ({s['beta_cmd_deg']:+.1f}) &nbsp; **bank** "
                 f"{s['bank_deg']:+.1f} ({s['bank_cmd_deg']:+.1f}) deg"]
        fp = self.footprint
        if fp is not None:
            lat, lon = np.degrees(self.landing)
            lines.append(f"**landing** {lat:+.2f} / {lon:+.2f} deg (predicted at t "
                         f"{self.footprint_t:,.0f} s)")
            lines.append(f"**footprint** max bank {fp.max_bank_deg:.0f} deg, max cross range "
                         f"R {fp.cross_range_nmi[fp.max_right]:,.0f} / L "
                         f"{-fp.cross_range_nmi[fp.max_left]:,.0f} n.mi.")
        clock = self.clock.summary()
        if clock:
            lines.append(clock)
        return "\n\n".join(lines)

    def _display(self, s: dict, live: bool = False) -> None:
        t = float(s["t_s"])
        if self.prev_display is None or t < float(self.prev_display["t_s"]):
            self.unchanged.clear()          # a new timeline (or a reset): log every part
        rr.set_time(bp.TIMELINE, duration=t)
        views.log_display(s, self.prev_display, self._readout(s),
                          self.unchanged if live else None)
        self.map_frame.note_position(s["lat_deg"], s["lon_deg"])
        self._frame_map(t)
        self.prev_display = s
        self.counts["displays"] += 1

    def _use_prediction(self, t_s: float, fp) -> None:
        if fp is None:
            return
        self.footprint, self.footprint_t = fp, t_s
        nom = fp.nominal
        self.landing = (float(nom.lat_end_rad[0]), float(nom.lon_end_rad[0]))
        rr.set_time(bp.TIMELINE, duration=t_s)
        views.log_prediction(fp)
        self.map_frame.note_predicted(views.prediction_map_points(fp))
        self._frame_map(t_s)
        self.counts["predictions"] += 1

    def _flush_series(self, rows: list[dict], deadband=None, final: bool = False) -> int:
        if not rows:
            return 0
        cols = {k: [r.get(k, float("nan")) for r in rows] for k in SERIES_FIELDS}
        return views.log_series([r["t_s"] for r in rows], cols, deadband, final)

    def _check_epoch(self, s: dict) -> None:
        ep = s.get("epoch")
        if ep != self.epoch:
            if self.epoch is not None:
                self.prev_display = None
                self.map_frame.reset()
                self.last_display_tick = self.last_predict_tick = -1
            self.epoch = ep

    def ingest_session(self, records, flush_every: int = 2_000) -> None:
        """Every record of a session (state and event records in file order)."""
        states = [r for r in records if r.get("type") == "state"]
        last = states[-1] if states else None
        rows: list[dict] = []
        for r in records:
            if r.get("type") == "event":
                self.on_events([r])
                continue
            if r.get("type") != "state":
                continue
            self._check_epoch(r)
            t = float(r["t_s"])
            if self.predict == "inline":
                k = tick_index(t, self.predict_every_s)
                if k > self.last_predict_tick:
                    self.last_predict_tick = k
                    self._use_prediction(t, prediction.refresh(self.model, self.scenario, r,
                                                               self.events_seen, self.cfg))
            row = dict(r)
            row["range_to_go_nmi"] = self._range_to_go(r)
            rows.append(row)
            k = tick_index(t, self.display_every_s)
            if k > self.last_display_tick or r is last:
                self.last_display_tick = k
                self._display(r)
            self.counts["states"] += 1
            if len(rows) >= flush_every:
                self._flush_series(rows)
                rows = []
        self._flush_series(rows)

    def ingest_live(self, states, events, now: float | None = None) -> None:
        """One render tick: frames thinned to the series (instruments.live_rate), sent every
        FLUSH_EVERY_S (2 s); the newest frame to the displays at most DISPLAY_HZ a
        second; the predictor fed / read."""
        now = time.monotonic() if now is None else now
        self.on_events(events)
        if self.worker is not None:
            done = self.worker.poll()
            if done is not None:
                st, fp, err = done
                if err:
                    self.log(f"panel: predictor failed: {err}")
                self._use_prediction(float(st["t_s"]), fp)
        if states:
            for s in states:
                self._check_epoch(s)
            for s in self.rate.series_frames(states):
                row = dict(s)
                row["range_to_go_nmi"] = self._range_to_go(s)
                self.live_rows.append(row)
            self.counts["states"] += len(states)
            self.newest = states[-1]
        newest = self.newest
        if newest is None:
            return
        ended = newest.get("run_state") == "ended"
        if self.live_rows and (ended or self.rate.flush_due(now)):
            self._flush_live_series(final=ended)
        fresh = self.prev_display is None or newest.get("frame") != self.prev_display.get("frame")
        if fresh and (ended or self.rate.display_due(now)):
            self._display(newest, live=True)
        if (self.worker is not None and states and not ended
                and now - self.last_predict_wall >= self.predict_every_s):
            if self.worker.submit(newest, self.events_seen):
                self.last_predict_wall = now

    def _flush_live_series(self, final: bool = False) -> None:
        self.counts["series"] += self._flush_series(self.live_rows, self.deadband, final)
        self.live_rows = []

    def close(self) -> None:
        """Log what the live rate held back (the last series rows, the newest frame)."""
        if self.live_rows:
            self._flush_live_series(final=True)
        newest = self.newest
        if newest is not None and (self.prev_display is None
                                   or newest.get("frame") != self.prev_display.get("frame")):
            self._display(newest)
        if self.worker is not None:
            self.worker.close()


def vehicle_of(source):
    """The vehicle (sim_server/vehicles.py) a source flies; it names the panel."""
    from sim_server import vehicles
    return vehicles.by_id(getattr(source, "vehicle", None)) or vehicles.GLIDER


def glider_panel_for_session(source, records=None, *, predict, predict_every_s, display_every_s,
                             log=print) -> "Panel":
    return Panel(source.scenario, predict=predict, predict_every_s=predict_every_s or 60.0,
                 display_every_s=display_every_s, log=log)


def glider_panel_live(source, *, predict, predict_every_s, log=print) -> "Panel":
    return Panel(source.scenario, predict=predict, predict_every_s=predict_every_s or 3.0, log=log)


def run_session(source, sinks, *, predict_every_s: float | None, display_every_s: float,
                predict: bool = True, recording_id: str | None = None,
                until_s: float | None = None, log=print):
    """predict_every_s None: the vehicle's default (glider 60 s, boost 5 s of sim time)."""
    rr.init(bp.APP_ID, recording_id=recording_id or f"session-{source.session.header.get('sim_id', 'x')}")
    records = source.records
    if until_s is not None:
        records = [r for r in records if float(r.get("t_s", 0.0)) <= until_s + 1e-9]
    panel = vehicle_of(source).call("panel_for_session", source, records,
                                  predict="inline" if predict else "off",
                                  predict_every_s=predict_every_s,
                                  display_every_s=display_every_s, log=log)
    sinks.attach(panel.blueprint())
    panel.log_static()
    panel.ingest_session(records)
    return panel


class StopFlag:
    """SIGINT / SIGTERM set the flag, so the loop ends and the .rrd gets its footer."""

    def __init__(self):
        self.event = threading.Event()
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                signal.signal(sig, lambda *_a: self.event.set())
            except ValueError:          # not the main thread
                pass

    def is_set(self) -> bool:
        return self.event.is_set()


def run_live(source, sinks, *, predict_every_s: float | None, tick_hz: float = 20.0,
             predict: bool = True, exit_at_end: bool = False, duration_s: float | None = None,
             log=print):
    """predict_every_s None: the vehicle's default (glider 3 s, boost 1 s of wall time)."""
    recording = live_rate.recording(bp.APP_ID, f"live-{source.sim_id}-{int(time.time())}")
    panel = vehicle_of(source).call("panel_live", source, predict="worker" if predict else "off",
                                  predict_every_s=predict_every_s, log=log)
    sinks.attach(panel.blueprint())
    panel.log_static()
    stop = StopFlag()
    period = 1.0 / tick_hz
    log("panel: drawing")          # set up: from here it drains what it hears tick_hz a second
    t_start = time.monotonic()
    nxt = t_start
    ended_at = None
    try:
        while not stop.is_set():
            states, events = source.drain()
            panel.ingest_live(states, events)
            if states and states[-1].get("run_state") == "ended" and ended_at is None:
                ended_at = time.monotonic()
            if exit_at_end and ended_at is not None and time.monotonic() - ended_at > 1.0 \
                    and not (panel.worker and panel.worker.busy):
                break
            if duration_s is not None and time.monotonic() - t_start >= duration_s:
                break
            nxt += period
            delay = nxt - time.monotonic()
            if delay > 0:
                stop.event.wait(delay)
            else:
                nxt = time.monotonic()
    finally:
        panel.close()
    panel.recording = recording          # the stream lives as long as the caller's panel
    return panel
