"""The orbit view of a mission's coast and burn phases (docs/panel.md, "Missions").

Between the boost's injection and the entry interface the glider coasts in vacuum (and burns
its retro-rockets): the panel draws the ground track on the boost's map (the flown track, the
osculating orbit's predicted track and where it meets the earth), the altitude and the
perigee / apogee heights, the time to the entry interface, the burn's state, and the de-orbit
planner (instruments/deorbit.py): where the glider lands "if burning now" and, for a target,
the burn time and delta-V that land nearest it.

The planner is off the hot path, as the glider's predictor: from a session it runs inline at
the first frame of every `predict_every_s` of sim time (a deterministic .rrd); live in a
background process (instruments.prediction.Worker) at most every `predict_every_s` wall seconds.
Live, the planner predicts with the mission's own 6-DOF core (instruments/deorbit_core.py);
inline from a session with its point mass (a recording made in seconds); the map's label and
the readout name the model.
"""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np
import rerun as rr

from instruments import blueprint as bp
from instruments import boost_views as bv
from instruments import conic, groundtrack, live_rate, prediction, views
from instruments.panel import SERIES_FIELDS
from instruments.ticks import tick_index
from sim_server.boost import orbital
from sim_server.planet import wgs84

C_PLAN_NOW = (255, 60, 200)           # landing if burning now
C_PLAN_BEST = (0, 230, 120)           # landing of the best burn time for the target
C_TARGET = (160, 0, 255)
DEFAULT_PREDICT_EVERY_SESSION_S = 30.0    # sim seconds
DEFAULT_PREDICT_EVERY_LIVE_S = 3.0        # wall seconds
# burn times searched for the target: the next ten minutes of coast (a period costs ~10x the
# scan; the planner's ten-minute look-ahead is what a pilot waiting to burn needs)
PLANNER_WINDOW_S = 600.0


def inertial_state(s: dict, omega_rad_s: float):
    """(r_eci_ft, v_eci_ft_s) of a frame (the boost's carry both, a glider's its position)."""
    from instruments.deorbit import eci_of_frame
    r, v, _t = eci_of_frame(s, omega_rad_s)
    return r, v


@dataclass
class PlannerJob:
    """The de-orbit planner for one state (picklable: it runs in a Worker's process): the
    mission's instruments.deorbit.MissionPlanner, "if burning now" with the mission's burn
    (`burning`; after the burn, the landing of the orbit flown, no burn) and, for a target
    (lat, lon rad), the burn time that lands nearest it. `six_dof`: predict with the mission's
    6-DOF core where it can (the live panel's background process: seconds a call), else with
    the point mass only (a session's inline ticks: milliseconds a call, so that a recording is
    made in seconds); each plan names its model on the map and in the readout. A process's
    first answer is the point mass's (within a second of the panel finding the server), the
    6-DOF's from the next call on."""
    planner: object
    burning: bool
    target: tuple | None = None
    six_dof: bool = False
    calls: int = dataclasses.field(default=0, compare=False)

    def __call__(self, s: dict, events_seen=()):
        pl = self.planner
        six = self.six_dof and self.calls > 0
        self.calls += 1
        if pl.six_dof != six:
            pl = dataclasses.replace(pl, six_dof=six)
        seen = tuple(events_seen)
        now = pl.landing_if_burn_now(s, None if self.burning else 0.0, events_seen=seen)
        best = None
        if self.target is not None and self.burning:
            best = pl.burn_for_target(s, *self.target, window_s=PLANNER_WINDOW_S,
                                      events_seen=seen)
        return {"t_s": float(s["t_s"]), "now": _plan_summary(now), "best": _plan_summary(best),
                "delta_v_ft_s": pl.delta_v_ft_s, "burning": self.burning}


def _plan_summary(plan) -> dict | None:
    """What the panel draws of a deorbit.Plan (small, for the pipe)."""
    if plan is None or not plan.landed:
        return None
    return {"burn_start_s": plan.burn_start_s, "lat_deg": math.degrees(plan.lat_rad),
            "lon_deg": math.degrees(plan.lon_rad), "miss_nmi": plan.miss_nmi,
            "t_end_s": plan.t_land_s, "model": plan.model}


class OrbitPanel:
    """The coast / burn phases of a mission; `burn_phase`: the index of the mission's burn
    phase (the planner's "burn now" uses its delta-V and acceleration until it has flown)."""

    def __init__(self, ms, planner, *, predict: str = "inline",
                 predict_every_s: float | None = None, display_every_s: float = 0.5,
                 entry_alt_ft: float = 400_000.0, target=None, log=print):
        from sim_server.planet.planets import PLANETS
        self.ms = ms
        self.log = log
        self.predict = predict
        self.predict_every_s = predict_every_s or (
            DEFAULT_PREDICT_EVERY_LIVE_S if predict == "worker" else DEFAULT_PREDICT_EVERY_SESSION_S)
        self.display_every_s = display_every_s
        self.entry_alt_ft = entry_alt_ft
        pl = PLANETS.get(ms.planet.name)
        self.mu = pl.mu_ft3_s2 if pl else orbital.MU
        self.omega = pl.omega_rad_s if pl else orbital.OMEGA_E
        self.a_e_ft = pl.a_ft if pl else orbital.A_E
        self.burn_phase = next((i for i, p in enumerate(ms.phases) if p.burn is not None), None)
        b = ms.phases[self.burn_phase].burn if self.burn_phase is not None else None
        self.burn = (b.delta_v_ft_s, b.accel_ft_s2) if b is not None else None
        self.target = target
        self.planner = planner
        self.events_seen: set = set()             # the mission's, for the planner's schedule
        self.worker = self.worker_job = None
        self.counts = {"states": 0, "series": 0, "displays": 0, "predictions": 0, "events": 0}
        self.rate = live_rate.LiveRate()
        self.deadband = live_rate.Deadband()
        self.live_rows: list[dict] = []
        self.burn_started: dict | None = None     # burn_start event data (+ t_s)
        self.burn_ended: dict | None = None
        self.reset()

    def reset(self) -> None:
        self.prev_display: dict | None = None
        self.last: dict | None = None
        self.last_display_tick = self.last_predict_tick = -1
        self.last_predict_wall = self.last_track_wall = -math.inf
        self.track = None
        self.plan: dict | None = None

    # ----- the planner --------------------------------------------------------------------
    def job(self, phase_index: int) -> PlannerJob:
        burning = self.burn is not None and (self.burn_phase is None or phase_index <= self.burn_phase)
        burning = burning and self.burn_ended is None and self.burn_started is None
        return PlannerJob(self.planner, burning, self.target, six_dof=self.predict == "worker")

    def start_worker(self) -> None:
        if self.predict == "worker" and self.worker is None:
            self.worker_job = self.job(0)
            self.worker = prediction.Worker(None, job=self.worker_job)

    def _use_plan(self, res: dict | None) -> None:
        if res is None:
            return
        self.plan = res
        rr.set_time(bp.TIMELINE, duration=float(res["t_s"]))
        ui = rr.Radius.ui_points
        for ent, key, col, label in ((bp.GT_PLAN_NOW, "now", C_PLAN_NOW,
                                      "lands if burning now" if res["burning"] else "lands"),
                                     (bp.GT_PLAN_BEST, "best", C_PLAN_BEST, "best burn")):
            p = res.get(key)
            if p is None:
                rr.log(ent, rr.Clear(recursive=False))
            else:
                # the map's label names the model that predicted (6-DOF or point mass)
                rr.log(ent, rr.GeoPoints(lat_lon=[[p["lat_deg"], p["lon_deg"]]], colors=[col],
                                         radii=ui(7.0)),
                       rr.AnyValues(label=[f"{label} ({p.get('model', '')})"]))
        self.counts["predictions"] += 1

    def _plan_inline(self, s: dict) -> None:
        if self.predict == "off":
            return
        try:
            self._use_plan(self.job(int(s.get("phase_index", 0)))(s, self.events_seen))
        except Exception as e:            # noqa: BLE001 - the planner must not stop the panel
            self.log(f"panel: de-orbit planner failed at t {s['t_s']:.1f} s: {e}")

    # ----- static and events ---------------------------------------------------------------
    def log_static(self) -> None:
        if self.target is not None:
            lat, lon = (math.degrees(x) for x in self.target)
            rr.log(bp.GT_TARGET, rr.GeoPoints(lat_lon=[[lat, lon]], colors=[C_TARGET],
                                              radii=rr.Radius.ui_points(6.0)), static=True)
        # the perigee / apogee series are the boost's entity, with its styles

    def on_event(self, e: dict) -> None:
        kind = e.get("kind")
        if kind == "burn_start":
            self.burn_started = dict(e.get("data") or {}, t_s=float(e.get("t_s", 0.0)))
        elif kind == "burn_end":
            self.burn_ended = dict(e.get("data") or {}, t_s=float(e.get("t_s", 0.0)))
            rr.set_time(bp.TIMELINE, duration=float(e.get("t_s", 0.0)))
            rr.log(bp.GT_ORBIT, rr.Clear(recursive=False))      # the orbit before the burn
        elif kind in ("reset", "restored"):
            self.burn_started = self.burn_ended = None

    # ----- readout ---------------------------------------------------------------------------
    def _elements(self, r, v):
        a, e, inc = orbital.elements_from_state(*r, *v, mu=self.mu)[:3]
        bound = a > 0.0 and e < 1.0
        per = a * (1.0 - e) - self.a_e_ft if bound else math.nan
        apo = a * (1.0 + e) - self.a_e_ft if bound else math.nan
        return a, e, inc, per, apo

    def _time_to_entry(self, tr, t_s: float) -> float:
        below = np.nonzero(tr.alt_ft <= self.entry_alt_ft)[0]
        if not len(below) or below[0] == 0:
            return math.nan
        k = int(below[0])
        h0, h1 = tr.alt_ft[k - 1], tr.alt_ft[k]
        f = (h0 - self.entry_alt_ft) / (h0 - h1) if h0 != h1 else 0.0
        return float(tr.t_s[k - 1] + f * (tr.t_s[k] - tr.t_s[k - 1]) - t_s)

    def _readout(self, s: dict, r, v) -> str:
        t = float(s["t_s"])
        _a, e, inc, per, apo = self._elements(r, v)
        lines = [f"**sim t** {t:,.1f} s &nbsp; **phase** {s.get('phase', '?')} (coast in vacuum)",
                 f"**h** {s['alt_ft']:,.0f} ft &nbsp; **V** {float(np.linalg.norm(v)):,.0f} ft/s "
                 f"inertial &nbsp; **gamma** {s['gamma_deg']:+.2f} deg",
                 f"**orbit** perigee {per:,.0f} ft, apogee {apo:,.0f} ft, e {e:.4f}, "
                 f"i {math.degrees(inc):.2f} deg"]
        tr = self.track
        if tr is not None:
            tte = self._time_to_entry(tr, t)
            lines.append(f"**entry interface** ({self.entry_alt_ft:,.0f} ft) " +
                         (f"in {tte:,.0f} s (t {t + tte:,.0f} s)" if math.isfinite(tte)
                          else "not on this orbit"))
        lines.append(self._burn_text(s, t))
        p = self.plan
        if p is not None:
            now = p.get("now")
            head = "**if burning now**" if p["burning"] else "**lands**"
            lines.append(head + (f" {now['lat_deg']:+.2f} / {now['lon_deg']:+.2f} deg at t "
                                 f"{now['t_end_s']:,.0f} s ({now['model']})" if now
                                 else " (no landing found)") +
                         f" *(planned at t {p['t_s']:,.0f} s)*")
            best = p.get("best")
            if best is not None:
                lines.append(f"**for the target** {self.ms.target_name or ''} burn at t "
                             f"{best['burn_start_s']:,.1f} s "
                             f"(in {best['burn_start_s'] - t:,.0f} s), delta-V "
                             f"{p['delta_v_ft_s']:,.0f} ft/s: lands {best['miss_nmi']:,.1f} n.mi. "
                             f"from it ({best['model']})")
        return "\n\n".join(lines)

    def _burn_text(self, s: dict, t: float) -> str:
        b, end = self.burn_started, self.burn_ended
        if end is not None:
            return (f"**burn** done at t {end['t_s']:,.1f} s: {end.get('delta_v_ft_s', 0):,.0f} "
                    "ft/s delivered")
        if b is not None and s.get("burn_active"):
            done = min(b["accel_ft_s2"] * (t - b["t_s"]), b["delta_v_ft_s"])
            left = (b["delta_v_ft_s"] - done) / b["accel_ft_s2"]
            return (f"**burning** {b.get('direction', '')}: {done:,.0f} of "
                    f"{b['delta_v_ft_s']:,.0f} ft/s, {left:,.0f} s to go")
        if self.burn is not None:
            return (f"**burn** planned: {self.burn[0]:,.0f} ft/s at "
                    f"{self.burn[1] / 32.174:.2f} g (phase {self.ms.phases[self.burn_phase].name})")
        return "**burn** none planned"

    # ----- states ----------------------------------------------------------------------------
    def _predict_track(self, s: dict) -> None:
        """The osculating orbit's ground track (~40 ms: on the planner's ticks, not each
        display); the readout's time to the entry interface comes from it."""
        t = float(s["t_s"])
        r, v = inertial_state(s, self.omega)
        self.track = groundtrack.predict(r, v, t)
        rr.set_time(bp.TIMELINE, duration=t)
        bv.log_predicted_track(self.track)

    def _display(self, s: dict) -> None:
        t = float(s["t_s"])
        r, v = inertial_state(s, self.omega)
        rr.set_time(bp.TIMELINE, duration=t)
        bv.log_ground_position(s, self.prev_display)
        views.log_attitude(s)
        rr.log(bp.READOUT, rr.TextDocument(self._readout(s, r, v),
                                           media_type=rr.MediaType.MARKDOWN))
        self.prev_display = s
        self.counts["displays"] += 1

    def _rows(self, states) -> tuple:
        """(times, {field: column}) of the glider's series and the orbit's perigee / apogee."""
        times = [float(s["t_s"]) for s in states]
        cols = {k: [s.get(k, math.nan) for s in states] for k in SERIES_FIELDS}
        el = [self._elements(*inertial_state(s, self.omega))[3:] for s in states]
        cols["perigee_alt_ft"] = [x[0] for x in el]
        cols["apogee_alt_ft"] = [x[1] for x in el]
        return times, cols

    def _flush(self, states, deadband=None, final: bool = False) -> int:
        if not states:
            return 0
        times, cols = self._rows(states)
        return views.log_series(times, cols, deadband, final) + live_rate.send_series(
            [(bp.ORBIT_SERIES, ["perigee_alt_ft", "apogee_alt_ft"])], times, cols, deadband, final)

    def ingest_session(self, records) -> None:
        states = [r for r in records if r.get("type") == "state"]
        last = states[-1] if states else None
        for r in records:
            if r.get("type") == "event":
                self.on_event(r)
                continue
            if r.get("type") != "state":
                continue
            t = float(r["t_s"])
            k = tick_index(t, self.predict_every_s)
            if k > self.last_predict_tick:
                self.last_predict_tick = k
                self._predict_track(r)
                self._plan_inline(r)
            k = tick_index(t, self.display_every_s)
            if k > self.last_display_tick or r is last:
                self.last_display_tick = k
                self._display(r)
            self.counts["states"] += 1
        self._flush(states)
        self.last = last

    def ingest_live(self, states, events, now: float | None = None) -> None:
        now = time.monotonic() if now is None else now
        for e in events:
            self.on_event(e)
        if self.worker is not None:
            done = self.worker.poll()
            if done is not None:
                _st, res, err = done
                if err:
                    self.log(f"panel: de-orbit planner failed: {err}")
                self._use_plan(res)
        if states:
            self.live_rows += self.rate.series_frames(states)
            self.counts["states"] += len(states)
            self.last = states[-1]
        s = self.last
        if s is None:
            return
        ended = s.get("run_state") == "ended"
        if self.live_rows and (ended or self.rate.flush_due(now)):
            self.counts["series"] += self._flush(self.live_rows, self.deadband, ended)
            self.live_rows = []
        if states and (self.track is None or now - self.last_track_wall >= self.predict_every_s):
            self.last_track_wall = now
            self._predict_track(s)
        fresh = self.prev_display is None or s.get("frame") != self.prev_display.get("frame")
        if fresh and (ended or self.rate.display_due(now)):
            self._display(s)
        if (self.worker is not None and states and not ended
                and now - self.last_predict_wall >= self.predict_every_s and not self.worker.busy):
            # the job changes once the burn has started (the planner then predicts the orbit
            # flown): a new worker is cheaper than a protocol for it, and happens once
            job = self.job(int(s.get("phase_index", 0)))
            if job != self.worker_job:
                self.worker.close()
                self.worker, self.worker_job = prediction.Worker(None, job=job), job
            if self.worker.submit(s, self.events_seen):
                self.last_predict_wall = now

    def close(self) -> None:
        """Log what the live rate held back; stop the planner's process."""
        if self.live_rows:
            self.counts["series"] += self._flush(self.live_rows, self.deadband, True)
            self.live_rows = []
        s = self.last
        if s is not None and (self.prev_display is None
                              or s.get("frame") != self.prev_display.get("frame")):
            self._display(s)
        if self.worker is not None:
            self.worker.close()
            self.worker = None
