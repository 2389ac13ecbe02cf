"""The instrument panel for the boost to orbit (Martinsen 1968): state frames in, rerun out.

`BoostPanel` has the interface of instruments.panel.Panel (log_static, on_events,
ingest_session, ingest_live, close, counts, worker), so panel.run_session / run_live drive
either. On the `sim_time` timeline it logs:

- time series (instruments.blueprint.BOOST_SERIES / BOOST_ANGLES) for every state frame;
- once per display tick (as the glider panel: live the newest frame of a render tick, from a
  session the first frame of every `display_every_s` and the last one): the altitude-velocity
  point and trails, the map position and track, the rocket in 3-D, the ADI and the readout;
- the predicted ground track of the osculating orbit and its impact point
  (instruments.groundtrack) every `predict_every_s` (sim seconds from a session, wall seconds
  live; the two-body conic costs ~10 ms, so it runs inline, no worker process) and at the last
  frame; after `orbit_achieved` one period of the achieved orbit instead;
- staging and perigee-radius markers on the altitude-velocity display at the first frame at or
  after their event;
- events as a text log.
"""
from __future__ import annotations

import math
import time

from instruments import blueprint as bp
from instruments import boost_views as bv
from instruments import groundtrack, live_rate, views
from instruments.ticks import tick_index
from sim_server.boost import orbital

MARKER_EVENTS = ("staging", "perigee_radius_reached")
DEFAULT_PREDICT_EVERY_SESSION_S = 5.0     # sim seconds: ~45 refreshes over a 216 s boost
DEFAULT_PREDICT_EVERY_LIVE_S = 1.0        # wall seconds


def _num(x) -> float:
    """A state field as a float for the series (None before |V_go| exists -> a gap)."""
    return float("nan") if x is None else float(x)


class BoostPanel:
    worker = None                 # run_live asks; the conic needs no background process

    def __init__(self, scenario, *, predict: str = "inline", predict_every_s: float | None = None,
                 display_every_s: float = 0.5, h_max_flown_ft: float | None = None, log=print):
        self.scenario = scenario
        self.geom = bv.AVGeometry.from_scenario(scenario, h_max_flown_ft)
        self.predict = predict
        self.predict_every_s = predict_every_s or (
            DEFAULT_PREDICT_EVERY_LIVE_S if predict == "worker" else DEFAULT_PREDICT_EVERY_SESSION_S)
        self.display_every_s = display_every_s
        self.log = log
        self.target_perigee_alt_ft = scenario.a_ft * (1.0 - scenario.e) - orbital.A_E
        self.epoch = None
        self.counts = {"states": 0, "series": 0, "displays": 0, "predictions": 0, "events": 0,
                       "markers": 0}
        self.rate = live_rate.LiveRate()
        self.clock = views.ClockSlips()
        self.live_times: list[float] = []
        self.live_rows: list[dict] = []
        self.deadband = live_rate.Deadband()
        self._reset_run_state()

    def _reset_run_state(self) -> None:
        self.prev_display: dict | None = None
        self.last_state: dict | None = None
        self.last_display_tick = -1
        self.last_predict_tick = -1
        self.last_predict_wall = -math.inf
        self.pending: list[tuple[int, str]] = []      # (event frame, kind) awaiting a state
        self.track = None                             # latest predicted coast track
        self.track_t = None
        self.achieved: dict | None = None             # the state at orbit_achieved
        self.end: dict | None = None                  # data of the end event
        self.ended_refreshed = False
        self.redisplay = False                        # the readout has news (orbit achieved)

    def blueprint(self):
        sc = self.scenario
        apogee_alt_ft = sc.a_ft * (1.0 + sc.e) - orbital.A_E
        # launch azimuth of a prograde target, sin(Az) = cos(i) / cos(lat) (clipped where the
        # site is above the inclination, which the server refuses anyway); eye to its right
        lat_rad, inc_rad = math.radians(sc.lat_deg), math.radians(sc.inc_deg)
        az_rad = math.asin(max(-1.0, min(1.0, math.cos(inc_rad) / max(math.cos(lat_rad), 1e-9))))
        side_rad = az_rad + 0.5 * math.pi
        eye_ned = (17.0 * math.cos(side_rad), 17.0 * math.sin(side_rad), -6.0)
        return bp.boost_blueprint(self.geom.x_range, self.geom.y_range,
                                  (-0.25 * apogee_alt_ft, 1.15 * apogee_alt_ft), eye_ned)

    # ----- static ------------------------------------------------------------------------
    def log_static(self, with_mesh: bool = True) -> None:
        s = self.scenario
        bv.log_static(self.geom, s.lat_deg, s.lon_deg, s.site, with_mesh)

    # ----- events ------------------------------------------------------------------------
    def on_events(self, events) -> None:
        import rerun as rr
        for e in events:
            if self.clock.note(e):
                continue
            kind = e.get("kind", "")
            rr.set_time(bp.TIMELINE, duration=float(e.get("t_s", 0.0)))
            bv.log_event(e)
            self.counts["events"] += 1
            if kind in ("reset", "restored"):
                continue                               # the epoch change clears the rest
            if kind == "end":
                self.end = dict(e.get("data") or {})
            if kind in MARKER_EVENTS or kind == "orbit_achieved":
                self.pending.append((int(e.get("frame", -1)), kind))
        self._resolve_pending()

    def _resolve_pending(self, final: bool = False) -> None:
        """Markers and the achieved orbit at the first state frame at or after their event
        (events and state frames arrive in either order; a session's last state closes all)."""
        s = self.last_state
        if s is None:
            return
        keep = []
        for frame, kind in self.pending:
            if s.get("frame", -1) >= frame or final:
                self._at_event_state(kind, s)
            else:
                keep.append((frame, kind))
        self.pending = keep

    def _at_event_state(self, kind: str, s: dict) -> None:
        import rerun as rr
        rr.set_time(bp.TIMELINE, duration=float(s["t_s"]))
        if kind == "orbit_achieved":
            self.achieved = dict(s)
            per = self._period(s)
            tr = groundtrack.predict(s["pos_eci_ft"], s["vel_eci_ft_s"], float(s["t_s"]),
                                     span_s=per if math.isfinite(per) else None)
            bv.log_achieved_orbit(tr)
            self.track, self.track_t = None, None
            self.redisplay = True
            return
        label = f"stage {s.get('stage', '?')}" if kind == "staging" else "r_p reached"
        bv.log_marker(self.geom, s, label)
        self.counts["markers"] += 1

    @staticmethod
    def _period(s: dict) -> float:
        from instruments import conic
        return conic.period_s(s["pos_eci_ft"], s["vel_eci_ft_s"], orbital.MU)

    # ----- readout -----------------------------------------------------------------------
    def _readout(self, s: dict) -> str:
        sc = self.scenario
        vgo = s.get("vgo_ft_s")
        lines = [
            f"**sim t** {s['t_s']:,.1f} s &nbsp; **phase** {s.get('phase', '?')} &nbsp; **stage** "
            f"{s.get('stage', '?')} &nbsp; **guidance** {s.get('guidance_mode', '?')}",
            f"**h** {s['alt_ft']:,.0f} ft &nbsp; **V** {s['v_inertial_ft_s']:,.0f} ft/s inertial, "
            f"{s['v_rel_ft_s']:,.0f} rel &nbsp; **gamma** {s['gamma_deg']:+.2f} deg",
            "**\\|V_go\\|** " + (f"{vgo:,.1f} ft/s" if vgo is not None else "(before the perigee "
                                  "radius)") +
            f" &nbsp; **thrust** {s['thrust_lb']:,.0f} lb &nbsp; **weight** {s['weight_lb']:,.0f} lb",
            f"**osculating** a {s['orbit_a_ft']:,.0f} ft ({sc.a_ft:,.0f}), e {s['orbit_e']:.4f} "
            f"({sc.e:.4f}), i {s['orbit_i_deg']:.2f} deg ({sc.inc_deg:.2f}); perigee "
            f"{s['perigee_alt_ft']:,.0f} ft ({self.target_perigee_alt_ft:,.0f}) &nbsp; "
            f"*(target in brackets)*"]
        a = self.achieved
        if a is not None:
            lines.append(
                f"**orbit achieved** at t {a['t_s']:,.1f} s: a {a['orbit_a_ft']:,.0f} ft "
                f"(error {a['orbit_a_ft'] - sc.a_ft:+,.0f} ft, "
                f"{100.0 * (a['orbit_a_ft'] / sc.a_ft - 1.0):+.3f} %), e {a['orbit_e']:.5f} "
                f"({a['orbit_e'] - sc.e:+.5f}), i {a['orbit_i_deg']:.4f} deg "
                f"({a['orbit_i_deg'] - sc.inc_deg:+.4f}); perigee {a['perigee_alt_ft']:,.0f} ft "
                f"({a['perigee_alt_ft'] - self.target_perigee_alt_ft:+,.0f}), apogee "
                f"{a['apogee_alt_ft']:,.0f} ft; period {self._period(a) / 60.0:,.1f} min")
        elif self.end is not None:
            lines.append(f"**ended**: {self.end.get('reason', '?')} "
                         f"{self.end.get('detail', '')}".rstrip())
        tr = self.track
        if a is None and tr is not None:
            if tr.impact is not None:
                t_hit, lat, lon = tr.impact
                lines.append(f"**coast impact** {lat:+.2f} / {lon:+.2f} deg, "
                             f"{t_hit - self.track_t:,.0f} s after t {self.track_t:,.1f} s "
                             f"(two-body, no drag)")
            else:
                lines.append(f"**coast** orbit clears the earth (period "
                             f"{tr.period_s / 60.0:,.1f} min)")
        clock = self.clock.summary()
        if clock:
            lines.append(clock)
        return "\n\n".join(lines)

    # ----- states ------------------------------------------------------------------------
    def _display(self, s: dict) -> None:
        import rerun as rr
        rr.set_time(bp.TIMELINE, duration=float(s["t_s"]))
        bv.log_display(self.geom, s, self.prev_display, self._readout(s))
        self.prev_display = s
        self.redisplay = False
        self.counts["displays"] += 1

    def _predict(self, s: dict) -> None:
        import rerun as rr
        if self.achieved is not None or self.predict == "off":
            return
        t = float(s["t_s"])
        self.track = groundtrack.predict(s["pos_eci_ft"], s["vel_eci_ft_s"], t)
        self.track_t = t
        rr.set_time(bp.TIMELINE, duration=t)
        bv.log_predicted_track(self.track)
        self.counts["predictions"] += 1

    def _row(self, s: dict) -> dict:
        row = {k: _num(s.get(k)) for k in bv.SERIES_FIELDS if k in s}
        row["target_perigee_alt_ft"] = self.target_perigee_alt_ft
        return row

    def _flush_series(self, times, rows, deadband=None, final: bool = False) -> int:
        if not rows:
            return 0
        cols = {k: [r.get(k, float("nan")) for r in rows] for k in bv.SERIES_FIELDS}
        return bv.log_series(times, cols, deadband, final)

    def _check_epoch(self, s: dict) -> None:
        import rerun as rr
        ep = s.get("epoch")
        if ep != self.epoch:
            if self.epoch is not None:              # reset / restore: a new flight
                if self.achieved is not None:
                    rr.set_time(bp.TIMELINE, duration=float(s["t_s"]))
                    rr.log(bp.GT_ORBIT, rr.Clear(recursive=False))
                self._reset_run_state()
            self.epoch = ep

    def ingest_session(self, records, flush_every: int = 2_000) -> None:
        states = [r for r in records if r.get("type") == "state"]
        last = states[-1] if states else None
        times, rows = [], []
        for r in records:
            if r.get("type") == "event":
                self.on_events([r])
                continue
            if r.get("type") != "state":
                continue
            self._check_epoch(r)
            self.last_state = r
            t = float(r["t_s"])
            if self.predict != "off":
                k = tick_index(t, self.predict_every_s)
                if k > self.last_predict_tick or r is last:
                    self.last_predict_tick = k
                    self._predict(r)
            self._resolve_pending()
            times.append(t)
            rows.append(self._row(r))
            k = tick_index(t, self.display_every_s)
            if k > self.last_display_tick or r is last:
                self.last_display_tick = k
                self._display(r)
            self.counts["states"] += 1
            if len(rows) >= flush_every:
                self._flush_series(times, rows)
                times, rows = [], []
        self._flush_series(times, rows)
        if self.pending and last is not None:        # an event after the last state frame
            self._resolve_pending(final=True)
        if self.redisplay and last is not None:      # the readout names the achieved orbit
            self._display(last)

    def ingest_live(self, states, events, now: float | None = None) -> None:
        """One render tick: frames thinned to the series (instruments.live_rate), sent every
        FLUSH_EVERY_S (2 s); the newest frame to the displays at most DISPLAY_HZ a
        second; the prediction refreshed every predict_every_s wall seconds and once at the
        end."""
        now = time.monotonic() if now is None else now
        for s in states:
            self._check_epoch(s)
        if states:
            self.last_state = states[-1]
        self.on_events(events)
        if states:
            for s in self.rate.series_frames(states):
                self.live_times.append(float(s["t_s"]))
                self.live_rows.append(self._row(s))
            self.counts["states"] += len(states)
        newest = self.last_state
        if newest is None:
            return
        ended = newest.get("run_state") == "ended"
        if self.live_rows and (ended or self.rate.flush_due(now)):
            self._flush_live_series(final=ended)
        if states and self.predict != "off" and (now - self.last_predict_wall >= self.predict_every_s
                                                 or (ended and not self.ended_refreshed)):
            self.last_predict_wall = now
            self.ended_refreshed = ended
            self._predict(newest)
        fresh = self.prev_display is None or newest.get("frame") != self.prev_display.get("frame")
        if (fresh or self.redisplay) and (ended or self.rate.display_due(now)):
            self._display(newest)

    def _flush_live_series(self, final: bool = False) -> None:
        self.counts["series"] += self._flush_series(self.live_times, self.live_rows,
                                                    self.deadband, final)
        self.live_times, self.live_rows = [], []

    def close(self) -> None:
        """Log what the live rate held back (the last series rows, the newest frame)."""
        if self.live_rows:
            self._flush_live_series(final=True)
        s = self.last_state
        if self.rate.last_series_tick is not None and s is not None and (
                self.prev_display is None or s.get("frame") != self.prev_display.get("frame")
                or self.redisplay):
            self._display(s)


def from_source(source, records=None, **kw) -> BoostPanel:
    """A BoostPanel for a source; from a session the altitude axis also covers the highest
    altitude flown."""
    h_max = None
    if records:
        alts = [float(r["alt_ft"]) for r in records if r.get("type") == "state"
                and r.get("alt_ft") is not None]
        h_max = max(alts) if alts else None
    return BoostPanel(source.scenario, h_max_flown_ft=h_max, **kw)


def live(source, **kw) -> BoostPanel:
    """A BoostPanel for a live server's source."""
    return BoostPanel(source.scenario, **kw)
