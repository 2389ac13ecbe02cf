"""A mission's panel: one recording that follows the phase (docs/panel.md, "Missions").

A mission (docs/model/missions.md) flies the boost, then coasts and burns in vacuum, then
re-enters. Each kind of phase has its panel, and they log into the one recording on the one
`sim_time` timeline: the boost panel (instruments.boost_panel) during the boost, the orbit view
(instruments.orbit_panel: the ground track, the orbit, the burn, the de-orbit planner) during
the coasts and the burn, and the glider's panel (instruments.panel: h-V corridor, footprint with
the predicted landing, ADI) during the re-entry. At each change of kind the layout of the new
phase is sent as the active blueprint; the entities the panels share (the attitude, the ADI,
the series, the readout, the events) continue on the timeline, and the vehicle's mesh is logged
at its time (the rocket in the boost, the glider after it).

The glider's panel is built at the first re-entry frame: its map starts there, and its
predictor (a background process live) only then.
"""
from __future__ import annotations

import math
from dataclasses import replace

import rerun as rr

from instruments import attitude, views
from instruments import blueprint as bp
from instruments.boost_panel import BoostPanel
from instruments.deorbit import MissionPlanner
from instruments.orbit_panel import OrbitPanel, inertial_state
from instruments.panel import Panel

BOOST, ORBIT, REENTRY = "boost", "orbit", "reentry"


def phase_kind(ph) -> str:
    """Which panel a phase gets: the boost core's, a glider phase in vacuum the orbit view's,
    a glider phase in air the re-entry's."""
    if ph.core == "boost":
        return BOOST
    return ORBIT if ph.atmosphere == "vacuum" else REENTRY


def entry_alpha_rad(ms, fallback_rad: float = 0.0) -> float:
    """The entry attitude the planner holds: the mission's first alpha command due at the
    burn's end or the entry interface (mission01: 30 deg), else `fallback_rad`."""
    for c in ms.commands:
        if c.kind == "alpha" and c.at_event in ("burn_end", "entry_interface"):
            return c.value_rad
    return fallback_rad


class MissionPanel:
    def __init__(self, ms, *, predict: str = "inline", predict_every_s: float | None = None,
                 display_every_s: float = 0.5, h_max_flown_ft: float | None = None, log=print):
        from sim_server.mission.core import boost_phase_scenario, glider_phase_scenario

        self.ms = ms
        self.predict = predict
        self.predict_every_s = predict_every_s
        self.display_every_s = display_every_s
        self.log = log
        self.kinds = [phase_kind(p) for p in ms.phases]
        first_boost = next((p for p in ms.phases if p.core == "boost"), None)
        self.boost = BoostPanel(boost_phase_scenario(ms, first_boost), predict=predict,
                                predict_every_s=predict_every_s, display_every_s=display_every_s,
                                h_max_flown_ft=h_max_flown_ft, log=log) if first_boost else None
        glider_phases = [p for p in ms.phases if p.core == "glider"]
        air = next((p for p in glider_phases if p.atmosphere != "vacuum"), None)
        ph = air or glider_phases[-1]
        # the mission's commands (the entry attitude, gamma_hold) for the glider's predictor
        self.glider_scenario = replace(glider_phase_scenario(ms, ph), commands=ms.commands)
        # the de-orbit planner's point mass over the mission's ellipsoid is the predictor's too
        self.planner = MissionPlanner.from_mission(ms)
        self.model = self.planner.model
        entry = next((p.end_alt_ft for p in ms.phases if p.end_event == "entry_interface"),
                     None)
        self.orbit = OrbitPanel(ms, self.planner, predict=predict,
                                predict_every_s=predict_every_s, display_every_s=display_every_s,
                                entry_alt_ft=entry or 400_000.0, target=getattr(ms, "target", None),
                                log=log)
        self.glider: Panel | None = None
        self.active: str | None = None
        self.mesh: str | None = None
        self.epoch = None
        self.events_seen: set = set()
        self.pending_boost = None       # the boost's events awaiting a later state

    # ----- the registry's face ---------------------------------------------------------------
    @property
    def worker(self):
        """run_live waits for a busy predictor before it exits at the end."""
        p = self._panel(self.active)
        return getattr(p, "worker", None)

    @property
    def counts(self) -> dict:
        total: dict = {}
        for p in (self.boost, self.orbit, self.glider):
            if p is not None:
                for k, v in p.counts.items():
                    total[k] = total.get(k, 0) + v
        return total

    def _panel(self, kind):
        return {BOOST: self.boost, ORBIT: self.orbit, REENTRY: self.glider}.get(kind)

    def _blueprint_of(self, kind):
        if kind == BOOST and self.boost is not None:
            return self.boost.blueprint()
        if kind == REENTRY and self.glider is not None:
            return self.glider.blueprint()
        sc = self.boost.scenario if self.boost is not None else None
        apo = sc.a_ft * (1.0 + sc.e) - self.orbit.a_e_ft if sc is not None else 2.0e6
        return bp.orbit_blueprint((-0.25 * apo, 1.15 * apo))

    def blueprint(self):
        return self._blueprint_of(self.active or self.kinds[0])

    def log_static(self) -> None:
        if self.boost is not None:
            self.boost.log_static(with_mesh=False)
        self.orbit.log_static()

    # ----- phases ----------------------------------------------------------------------------
    def _kind_of(self, s: dict) -> str:
        i = s.get("phase_index")
        return self.kinds[i] if isinstance(i, int) and 0 <= i < len(self.kinds) else self.kinds[0]

    def _switch(self, kind: str, s: dict, live: bool) -> None:
        """Enter the panel of `kind` at state `s`: its layout, its vehicle's mesh."""
        t = float(s["t_s"])
        rr.set_time(bp.TIMELINE, duration=t)
        mesh = "rocket" if kind == BOOST else "glider"
        if mesh != self.mesh:
            views.log_vehicle_mesh(attitude.rocket_mesh() if kind == BOOST
                                   else attitude.glider_mesh(), static=False)
            self.mesh = mesh
        if kind == REENTRY and self.glider is None:
            self.glider = Panel(self.glider_scenario, predict=self.predict if not live else
                                ("worker" if self.predict != "off" else "off"),
                                predict_every_s=self.predict_every_s or (3.0 if live else 60.0),
                                display_every_s=self.display_every_s, log=self.log,
                                model=self.model, origin_deg=(s["lat_deg"], s["lon_deg"]),
                                alpha_ref_deg=math.degrees(entry_alpha_rad(
                                    self.ms, math.radians(s.get("alpha_cmd_deg", 0.0)))))
            self.glider.events_seen |= self.events_seen
            self.glider.log_static(with_mesh=False)
        if live and kind == ORBIT and self.predict != "off":
            self.orbit.start_worker()
        if live and self.active == ORBIT and kind != ORBIT and self.orbit.worker is not None:
            self.orbit.worker.close()          # the planner's job is done: free its CPU
            self.orbit.worker = None
        if self.active == BOOST and kind != BOOST and self.boost is not None and self.boost.pending:
            # the boost's last events (orbit_achieved) resolve at the first state after them,
            # which is the next core's: give the boost panel that state in its own terms
            self.boost.last_state = self._as_boost_state(s)
            self.boost._resolve_pending(final=True)
        self.active = kind
        rr.set_time(bp.TIMELINE, duration=t)
        rr.send_blueprint(self._blueprint_of(kind), make_active=True, make_default=True)

    def _as_boost_state(self, s: dict) -> dict:
        if "vel_eci_ft_s" in s:
            return s
        r, v = inertial_state(s, self.orbit.omega)
        a, e, inc, per, apo = self.orbit._elements(r, v)
        return dict(s, vel_eci_ft_s=list(v), orbit_a_ft=a, orbit_e=e,
                    orbit_i_deg=math.degrees(inc), perigee_alt_ft=per, apogee_alt_ft=apo)

    def _check_epoch(self, s: dict) -> None:
        ep = s.get("epoch")
        if ep != self.epoch:
            if self.epoch is not None:          # reset / restore: the phase may go back
                self.orbit.reset()
                self.mesh = None
                self.active = None
            self.epoch = ep

    def _note_events(self, events) -> None:
        for e in events:
            kind = e.get("kind", "")
            if kind in ("reset", "restored"):
                self.events_seen.clear()
            else:
                self.events_seen.add(kind)
        self.orbit.events_seen = self.events_seen

    # ----- a session -------------------------------------------------------------------------
    def ingest_session(self, records) -> None:
        """The records in file order, in runs of one kind of phase, each to its panel."""
        run: list = []
        for r in records:
            if r.get("type") == "state":
                self._check_epoch(r)
                kind = self._kind_of(r)
                if kind != self.active:
                    self._flush_run(run)
                    run = []
                    self._switch(kind, r, live=False)
            elif r.get("type") == "event":
                self._note_events([r])
            run.append(r)
        self._flush_run(run)

    def _flush_run(self, run) -> None:
        p = self._panel(self.active)
        if p is None:                        # events before the first state
            if self.boost is not None and run:
                self.boost.on_events([r for r in run if r.get("type") == "event"])
            return
        if run:
            p.ingest_session(run)

    # ----- live ------------------------------------------------------------------------------
    def ingest_live(self, states, events, now: float | None = None) -> None:
        """One render tick: the states in runs of one kind of phase, each with the events up
        to its last frame, to its panel."""
        self._note_events(events)
        runs: list = []
        for s in states:
            self._check_epoch(s)
            kind = self._kind_of(s)
            if runs and runs[-1][0] == kind:
                runs[-1][1].append(s)
            else:
                runs.append((kind, [s]))
        if not runs:
            p = self._panel(self.active)
            if p is not None:
                p.ingest_live([], events, now)
            return
        events = list(events)
        for i, (kind, run) in enumerate(runs):
            last_frame = run[-1].get("frame", -1)
            mine = events if i == len(runs) - 1 else [e for e in events
                                                      if e.get("frame", -1) <= last_frame]
            events = [e for e in events if e not in mine]
            if kind != self.active:
                self._switch(kind, run[0], live=True)
            self._panel(kind).ingest_live(run, mine, now)

    def close(self) -> None:
        for p in (self.boost, self.orbit, self.glider):
            if p is not None:
                p.close()


# ----- the vehicle registry's entries (sim_server/vehicles.py) ---------------------------------
def for_session(source, records=None, *, predict, predict_every_s, display_every_s,
                log=print) -> MissionPanel:
    """From a session: the boost's altitude axis also covers the highest altitude flown in it."""
    alts = [float(r["alt_ft"]) for r in records or () if r.get("type") == "state"
            and r.get("phase_core") == "boost"]
    return MissionPanel(source.scenario, predict=predict, predict_every_s=predict_every_s,
                        display_every_s=display_every_s, h_max_flown_ft=max(alts) if alts else None,
                        log=log)


def live(source, *, predict, predict_every_s, log=print) -> MissionPanel:
    return MissionPanel(source.scenario, predict=predict, predict_every_s=predict_every_s, log=log)


def scenario_from_header(header: dict, origin: str):
    """The mission a session flew: its header's document (with any --set), else its file."""
    from sim_server.cli.errors import UserError
    from sim_server.mission.scenario import MissionScenarioError, from_dict, load

    doc = header.get("scenario_doc")
    try:
        if doc is not None:
            if not isinstance(doc, dict):
                raise MissionScenarioError("scenario_doc is not a table")
            return from_dict(doc, origin, source_text=header.get("scenario_text", ""),
                             source_path=header.get("scenario_path", ""))
        return load(header.get("scenario_path") or header.get("scenario_name") or "")
    except (MissionScenarioError, TypeError, AttributeError, ValueError, OSError) as e:
        raise UserError(f"{origin}: cannot rebuild the mission: {e}") from None


def scenario_for_status(status: dict, scenario_arg: str | None = None):
    """A live mission: --scenario, else the shipped mission of the status's name (a path
    heard on the network is never opened)."""
    from sim_server.cli.errors import UserError
    from sim_server.mission.scenario import MissionScenarioError, load

    name = scenario_arg or status.get("scenario", "")
    if not scenario_arg and (not isinstance(name, str) or "/" in name or "\\" in name
                             or name.endswith(".toml")):
        raise UserError(f"server scenario {str(name)[:60]!r} is not a shipped scenario name; "
                        "give --scenario")
    try:
        return load(name)
    except (MissionScenarioError, OSError) as e:
        where = "--scenario" if scenario_arg else "server scenario"
        raise UserError(f"{where} {name!r}: {e}" + ("" if scenario_arg else "; give --scenario")) \
            from None
