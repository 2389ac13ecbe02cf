"""The mission core: a phase machine over the existing cores (docs/model/missions.md 2).

`MissionSimulation` implements the core contract (sim_server/core.py) for a mission scenario
(sim_server.mission.scenario): it holds one phase's core at a time (the boost's
BoostSimulation, then the glider's production Simulation), steps it, and when the phase's end
event happens hands the state over at that frame boundary to the next phase's core (ECI
position and velocity the same bits, attitude, body rates, sim time and the frame counter
carry on; sim_server.mission.handover). A frame is one integration step, so every event a core
raises on its step grid is also a frame boundary.

There is one schedule of commands, one event list and one clock: commands wait here and are
applied to the phase flying at their frame; the cores' events (and `command_applied`) are
copied into the mission's list as they happen, with the mission's own `phase`, `burn_start`,
`burn_end`, `entry_interface`, `handover` and `end`.
"""
from __future__ import annotations

import math
from dataclasses import replace

from sim_server.command_queue import CommandQueue
from sim_server.commands import AppliedCommand, CommandState, PendingCommand, burn_params
from sim_server.mission import burn as burn_math
from sim_server.mission import handover
from sim_server.mission.scenario import COMMAND_EVENTS
from sim_server.plain import plain
from sim_server.schema import BURN_DIRECTIONS
from sim_server.simulation import Event

END_NOTE = ("below 100,000 ft the sources have no aerodynamic data for the glider "
            "(NAVTRADEVCEN 801A): the mission ends here")
# events a script or console may schedule a command on (`at EVENT ...`)
SCHEDULABLE_EVENTS = COMMAND_EVENTS


def mission_planet(ms):
    """The glider's model options for every glider phase of mission `ms` (docs/model/missions.md
    1): `wgs84_j2` (sim_server.planet.planets: the WGS-84 ellipsoid, GM, J2 and rotation rate,
    US76), or `martinsen_sphere` (a sphere of Martinsen's equatorial radius with his GM and
    earth rate, inverse-square gravity, US76). A phase may fly in vacuum instead."""
    from sim_server.planet.planets import MARTINSEN_1968, PLANETS
    from sim_server.scenario.model import ModelOptions

    if ms.planet.name == "martinsen_sphere":
        pl = MARTINSEN_1968
        return ModelOptions(formulation="production", shape="sphere", radius_ft=pl.a_ft,
                            rotation=True, rotation_rate_rad_s=pl.omega_rad_s,
                            gravity="inverse_square", gm_ft3_s2=pl.mu_ft3_s2,
                            atmosphere=ms.planet.atmosphere)
    pl = PLANETS[ms.planet.name]
    # as the scenario loader expands `[model] planet` for an ellipsoid (docs/model/planet.md 1)
    return ModelOptions(formulation="production", shape="wgs84", rotation=True,
                        rotation_rate_rad_s=pl.omega_rad_s, gravity="j2",
                        gm_ft3_s2=pl.mu_ft3_s2, atmosphere=pl.atmosphere, planet=pl.name)


def glider_phase_scenario(ms, ph):
    """The glider Scenario a phase flies: the mission's planet, its atmosphere, its stop."""
    from sim_server.scenario.model import Integration, Scenario, StopConditions

    model = replace(mission_planet(ms), atmosphere=ph.atmosphere)
    alt = ph.end_alt_ft if ph.end_event in ("entry_interface", "altitude_below") else None
    stop = StopConditions(altitude_below_ft=alt, time_s=ph.end_time_s,
                          max_time_s=ms.max_time_s)
    return Scenario(name=f"{ms.name}.{ph.name}", title=f"{ms.title}: {ph.name}", model=model,
                    stop=stop, integration=Integration(dt_s=ms.dt_s, frame_rate_hz=ms.frame_rate_hz))


# the boost's planet under each mission planet (docs/model/missions.md 1): on `wgs84_j2` the
# boost flies the same WGS-84 planet (docs/model/planet.md 5); the interim Martinsen sphere
# keeps his own oblate earth, whose GM and rotation it borrows
BOOST_PLANET_OF_MISSION = {"wgs84_j2": "wgs84_j2", "martinsen_sphere": "martinsen_1968"}


def boost_phase_scenario(ms, ph):
    """The boost scenario the first phase flies, on the mission's planet (whatever planet the
    boost file names: one planet for the whole mission), at the mission's step."""
    from sim_server.boost import scenario as bs

    return replace(bs.load(ph.scenario), dt=ms.dt_s, max_time_s=min(ms.max_time_s, 3600.0),
                   planet=BOOST_PLANET_OF_MISSION[ms.planet.name])


class MissionSimulation(CommandQueue):
    def __init__(self, ms, kernel_name: str | None = None):
        self.scenario = ms
        self.kernel_name = kernel_name
        self.steps_per_frame = 1
        self.epoch = 0
        self._boost_scn = boost_phase_scenario(ms, ms.phases[0])
        self._glider_scn = {i: glider_phase_scenario(ms, ph)
                            for i, ph in enumerate(ms.phases) if ph.core == "glider"}
        self.reset(new_epoch=False)

    # ----- the phases -------------------------------------------------------------------------
    @property
    def phase(self):
        return self.scenario.phases[self.phase_index]

    @property
    def GUIDANCE_MODES(self):
        return self.sub.GUIDANCE_MODES

    @property
    def kernel(self):
        return getattr(self.sub, "kernel", "python")

    def _new_core(self, i: int):
        if self.scenario.phases[i].core == "boost":
            from sim_server.boost.simulation import BoostSimulation
            return BoostSimulation(self._boost_scn, frame_rate_hz=self.scenario.frame_rate_hz)
        from sim_server.simulation import Simulation
        return Simulation(self._glider_scn[i], kernel_name=self.kernel_name)

    def _enter(self, i: int) -> None:
        """Start phase i (its core already built and placed) with its `phase` event."""
        self.phase_index = i
        ph = self.phase
        self._add(Event("phase", self.frame, self.t_s,
                        {"phase": ph.name, "index": i, "core": ph.core,
                         "ends_on": ph.end_event}))
        if ph.burn is not None:
            b = ph.burn
            self._start_burn(b.delta_v_ft_s, b.accel_ft_s2, b.direction, "scenario")

    def _handover(self, reason: str, extra: dict | None = None) -> None:
        """Hand the state to the next phase's core at this frame boundary."""
        old, i = self.sub, self.phase_index
        if self.phase.core == "boost":
            y = handover.glider_state_from_boost(old.flight.y)
            cmd = None
        else:
            y = handover.glider_state_from_glider(old.y)
            cmd = old.cmd.copy()
        new = self._new_core(i + 1)
        if cmd is None:
            # the payload holds the attitude it has at injection (alpha, beta, bank over the
            # rotating atmosphere) until commanded otherwise
            _rates, aux = _glider_terms(new, y)
            cmd = CommandState(aux[11], aux[12], aux[13], "manual")
        new.start_at(y, self._step_index(), cmd)
        lat, lon = _position_lat_lon(new)
        new.lat0_rad, new.lon0_rad = lat, lon
        self.phase_origin = [lat, lon]
        pos, vel = handover.eci_of("glider", y)
        self._add(Event("handover", self.frame, self.t_s,
                        {"from": self.phase.name, "to": self.scenario.phases[i + 1].name,
                         "reason": reason, "pos_eci_ft": list(pos), "vel_eci_ft_s": list(vel),
                         **(extra or {})}))
        self.handovers.append({"frame": self.frame, "from": self.phase.name,
                               "out_y": list(_eci_state(old)), "in_y": list(y)})
        self.sub = new
        self._n_sub_events = 0
        self._enter(i + 1)

    def _step_index(self) -> int:
        return self.frame                 # one step a frame

    # ----- time -------------------------------------------------------------------------------
    @property
    def t_s(self) -> float:
        return self.sub.t_s

    def frame_time(self, frame: int) -> float:
        return frame * self.scenario.dt_s

    def frame_at_or_after(self, t_s: float) -> int:
        return max(0, math.ceil(t_s / self.scenario.dt_s - 1e-9))

    def end_time_s(self) -> float:
        return self.scenario.max_time_s

    def scenario_command_count(self) -> int:
        return len(self.scenario.commands)

    def altitude_ft(self) -> float:
        return self.sub.altitude_ft()

    # ----- commands ---------------------------------------------------------------------------
    def apply_command(self, kind, op="set", value_rad=0.0, rate_rad_s=0.0, mode="", id="",
                      origin=""):
        if self.ended:
            raise ValueError("the run has ended")
        if kind == "burn":
            return self._burn_command(op, mode, id, origin)
        rec = self.sub.apply_command(kind, op, value_rad, rate_rad_s, mode, id=id, origin=origin)
        self.applied.append(rec)
        self.last_command = self.sub.last_command
        self._after_sub()
        return rec

    @property
    def glider_limits_now(self) -> bool:
        """The server's heating, dynamic-pressure and load-factor limit events (the glider's
        h-V limits, docs/model/reentry.md 11.1) apply while a glider phase flies."""
        return self.phase.core == "glider"

    # the server asks before it accepts a burn for the current frame
    TAKES_BURNS = True

    def burn_refusal(self) -> str | None:
        """Why a burn cannot start now (None: it can)."""
        if self.phase.core != "glider":
            return (f"burn: the {self.phase.name} phase flies the boost (its own engines); "
                    "a burn starts in a glider phase")
        if self.burn is not None:
            return "burn: a burn is already under way"
        if self.phase.atmosphere != "vacuum":
            # a retro-burn is a coast phase's manoeuvre (docs/model/missions.md 4): in the air
            # the glider's drag, not a rocket, is the model's only decelerator
            return (f"burn: the {self.phase.name} phase flies in the atmosphere; a burn "
                    "starts in a coast phase (a glider phase in vacuum)")
        return None

    def _burn_command(self, op, mode, id, origin):
        """A retro-burn command (docs/model/missions.md 4): acked as applied at its frame; it
        starts here, or a `burn_refused` event says why not."""
        dv, acc = burn_params(mode)
        if op not in BURN_DIRECTIONS:
            raise ValueError(f"burn: unknown direction {op!r}")
        rec = AppliedCommand(self.frame, "burn", op, 0.0, 0.0, mode, id, origin)
        self.applied.append(rec)
        self.last_command = {"id": id, "origin": origin, "frame": self.frame, "kind": "burn"}
        self._add(Event("command_applied", self.frame, self.t_s, rec.to_record()))
        why = self.burn_refusal()
        if why is not None:
            self._add(Event("burn_refused", self.frame, self.t_s,
                            {"reason": why, "id": id, "origin": origin}))
        else:
            self._start_burn(dv, acc, op, origin)
        return rec

    def _start_burn(self, dv: float, acc: float, direction: str, origin: str) -> None:
        self.burn = {"steps": 0, "delta_v_ft_s": dv, "accel_ft_s2": acc, "direction": direction}
        self._add(Event("burn_start", self.frame, self.t_s,
                        {"delta_v_ft_s": dv, "accel_ft_s2": acc, "direction": direction,
                         "duration_s": dv / acc, "origin": origin}))

    def schedule_on_event(self, event: str, command: PendingCommand) -> None:
        if event not in SCHEDULABLE_EVENTS:
            raise ValueError(f"unknown event {event!r} for a mission (expected "
                             f"{', '.join(SCHEDULABLE_EVENTS)})")
        if event in self._fired:
            raise ValueError(f"{event} has already happened")
        self._seq += 1
        self.event_pending.append((event, self._seq, command))

    def _add(self, ev: Event) -> None:
        self.events.append(ev)
        if ev.kind in SCHEDULABLE_EVENTS and ev.kind not in self._fired:
            self._fired.append(ev.kind)
            still = []
            for name, i, c in self.event_pending:
                if name == ev.kind:
                    self.pending.append((self.frame + 1, i, c))  # the boundary after it
                else:
                    still.append((name, i, c))
            self.event_pending = still
            self.pending.sort(key=lambda e: (e[0], e[1]))

    # ----- stepping ---------------------------------------------------------------------------
    def step_frame(self) -> bool:
        if self.ended:
            return False
        frame = self.frame
        self._step_once()
        if self.frame == frame and not self.ended:
            # the boost's last call detects its cut-off without a step and the handover
            # happens in this frame: the next phase flies the frame, so that one call is one
            # frame (a server's `step N`, its pacing and frame counts)
            self._step_once()
        return not self.ended

    def _step_once(self) -> None:
        b = self.burn
        if b is None:
            self.sub.step_frame()
        else:
            dv = self._burn_share(b)
            self.sub.y = burn_math.kick(self.sub.y, b["direction"], 0.5 * dv)
            self.sub.step_frame()
            self.sub.y = burn_math.kick(self.sub.y, b["direction"], 0.5 * dv)
            b["steps"] += 1
        self._after_sub()
        self._apply_due()

    def step_frames(self, n: int) -> int:
        """Up to n frames, the same bits as n step_frame() calls; the glider's compiled kernel
        flies the frames between commands, burns and events in one call. Returns at a
        handover (the first frame of the next phase), so a driver sees each phase begin."""
        start, phase = self.frame, self.phase_index
        while self.frame - start < n and not self.ended and self.phase_index == phase:
            if self.burn is not None or not hasattr(self.sub, "step_frames"):
                self.step_frame()
                continue
            m = n - (self.frame - start)
            if self.pending:
                m = min(m, max(1, self.pending[0][0] - self.frame))
            self.sub.step_frames(m)
            self._after_sub()
            self._apply_due()
        return self.frame - start

    def _burn_share(self, b) -> float:
        """The burn's delta-V in its step number b["steps"] (from integers: whole steps of
        a dt, then the rest)."""
        per = b["accel_ft_s2"] * self.scenario.dt_s
        n_full = math.floor(b["delta_v_ft_s"] / per)
        if b["steps"] < n_full:
            return per
        return b["delta_v_ft_s"] - n_full * per

    def _burn_done(self, b) -> bool:
        per = b["accel_ft_s2"] * self.scenario.dt_s
        n_full = math.floor(b["delta_v_ft_s"] / per)
        rest = b["delta_v_ft_s"] - n_full * per
        return b["steps"] >= n_full + (1 if rest > 1e-9 * b["delta_v_ft_s"] else 0)

    def _after_sub(self) -> None:
        """Copy the phase core's new events, then end the phase or the mission if due."""
        sub = self.sub
        self.frame = sub.frame
        evs = sub.events
        end_ev = None
        for ev in evs[self._n_sub_events:]:
            if ev.kind == "end":
                end_ev = ev
            else:
                self._add(ev)
        self._n_sub_events = len(evs)
        ph = self.phase
        if self.burn is not None and self._burn_done(self.burn) and not sub.ended:
            b, self.burn = self.burn, None
            self._add(Event("burn_end", self.frame, self.t_s,
                            {"delta_v_ft_s": b["delta_v_ft_s"], "steps": b["steps"]}))
            if ph.end_event == "burn_end":
                self._handover("burn_end")
            return
        if end_ev is None:
            return
        reason = end_ev.data.get("reason")
        if ph.core == "boost" and reason == "orbit":
            self._handover(ph.end_event, {k: end_ev.data[k] for k in ("a_ft", "e", "i_deg")})
        elif ph.core == "glider" and reason == "time" and ph.end_event == "time":
            self._handover("time")
        elif ph.core == "glider" and reason == "altitude_below" and ph.end_event == "entry_interface":
            self._add(Event("entry_interface", end_ev.frame, end_ev.t_s,
                            {"alt_ft": ph.end_alt_ft, **end_ev.data.get("crossing", {})}))
            self._handover("entry_interface")
        else:
            self._end(end_ev, reason)

    def _end(self, end_ev: Event, reason: str) -> None:
        self.ended = True
        self.end_reason = reason
        data = dict(end_ev.data)
        data["phase"] = self.phase.name
        if reason == "altitude_below" and self.phase.end_event == "altitude_below":
            data["note"] = END_NOTE
        self.events.append(Event("end", end_ev.frame, end_ev.t_s, data))

    # ----- outputs ----------------------------------------------------------------------------
    def outputs(self) -> dict:
        out = self.sub.outputs()
        out["frame"] = self.frame
        out["epoch"] = self.epoch
        out["phase"] = self.phase.name
        out["phase_index"] = self.phase_index
        out["phase_core"] = self.phase.core
        out["burn_active"] = self.burn is not None
        return out

    # ----- reset, snapshots -------------------------------------------------------------------
    def reset(self, new_epoch: bool = True) -> None:
        if new_epoch:
            self.epoch += 1
        self.frame = 0
        self.sub = self._new_core(0)
        self.pending = []
        self.event_pending = []
        for i, c in enumerate(self.scenario.commands):
            pc = PendingCommand(c.kind, c.op, c.value_rad, c.rate_rad_s, c.mode,
                                f"scenario-{i}", c.origin)
            if c.at_event is not None:
                self.event_pending.append((c.at_event, i, pc))
            else:
                self.pending.append((self.frame_at_or_after(c.at_sim_time_s), i, pc))
        self.pending.sort(key=lambda e: (e[0], e[1]))
        self._seq = len(self.scenario.commands)
        self._fired = []
        self.events = []
        self.applied = []
        self.last_command = None
        self.ended = False
        self.end_reason = ""
        self.burn = None
        self.handovers = []
        self.phase_origin = None
        self._n_sub_events = 0
        self._enter(0)
        self._after_sub()
        self._apply_due()

    def snapshot(self) -> dict:
        """Flat: the mission's own state, the phase, and the phase core's own snapshot."""
        return {
            "core": "mission", "phase_index": self.phase_index, "frame": self.frame,
            "epoch": self.epoch, "seq": self._seq,
            "pending": [[f, q, c.to_list()] for f, q, c in self.pending],
            "event_pending": [[n, i, c.to_list()] for n, i, c in self.event_pending],
            "fired": list(self._fired),
            "events": [plain(e.to_record()) for e in self.events],
            "ended": self.ended, "end_reason": self.end_reason,
            "last_command": dict(self.last_command) if self.last_command else None,
            "n_sub_events": self._n_sub_events,
            "burn": dict(self.burn) if self.burn else None,
            "phase_origin": self.phase_origin,
            "handovers": plain(self.handovers),
            "sub": self.sub.snapshot(),
        }

    def start_in_phase(self, i: int, y, frame: int, cmd: CommandState, fired=()) -> None:
        """Fly on from glider state `y` at frame `frame` in phase i with the commands `cmd` in
        force, the mission's events `fired` already seen (a fast-time prediction from a live
        state frame: instruments/deorbit_core.py). Phase i starts as a handover starts it
        (its `phase` event, its burn if it has one); the mission's commands still to come
        are those timed after `frame` and those waiting for an event not yet seen."""
        if self.scenario.phases[i].core != "glider":
            raise ValueError(f"phase {self.scenario.phases[i].name}: a prediction starts in a "
                             "glider phase")
        self.reset(new_epoch=False)          # the mission's schedule, from its own commands
        self.events = []
        self.applied = []
        self._fired = [e for e in fired if e in SCHEDULABLE_EVENTS]
        self.pending = [p for p in self.pending if p[0] > frame]
        self.event_pending = [p for p in self.event_pending if p[0] not in self._fired]
        self.frame = frame
        sub = self._new_core(i)
        sub.start_at(list(y), self._step_index(), cmd)
        self.sub = sub
        self.phase_index = i
        sub.lat0_rad, sub.lon0_rad = self.phase_origin = list(_position_lat_lon(sub))
        self._n_sub_events = 0
        self._enter(i)

    def restore(self, d: dict, new_epoch: bool = True) -> None:
        i = d["phase_index"]
        sub = self._new_core(i)
        sub.restore(d["sub"], new_epoch=False)
        if d["phase_origin"] is not None and self.scenario.phases[i].core == "glider":
            sub.lat0_rad, sub.lon0_rad = d["phase_origin"]
        self.sub = sub
        self.phase_index = i
        self.frame = d["frame"]
        self.epoch = self.epoch + 1 if new_epoch else d["epoch"]
        self._seq = max(self._seq, d["seq"])
        self.pending = [(f, q, PendingCommand(*c)) for f, q, c in d["pending"]]
        self.event_pending = [(n, q, PendingCommand(*c)) for n, q, c in d["event_pending"]]
        self._fired = list(d["fired"])
        self.events = [Event.from_record(e) for e in d["events"]]
        self.ended, self.end_reason = d["ended"], d["end_reason"]
        self.last_command = dict(d["last_command"]) if d["last_command"] else None
        self._n_sub_events = d["n_sub_events"]
        self.burn = dict(d["burn"]) if d["burn"] else None
        self.phase_origin = d["phase_origin"]
        self.handovers = plain(d["handovers"])


def _glider_terms(sim, y):
    """The glider's derivative and aux at state y (alpha, beta and phi are aux[11:14])."""
    from sim_server.dynamics.production import production_params, production_terms

    sc = sim.scenario
    return production_terms(sim.t_s, y, (0.0, 0.0, 0.0),
                            production_params(sc.model, sc.vehicle, sc.controller))


def _position_lat_lon(sim):
    o = sim.outputs()
    return math.radians(o["lat_deg"]), math.radians(o["lon_deg"])


def _eci_state(core) -> list:
    """The ECI position and velocity of a core's state (both layouts start with them)."""
    y = core.flight.y if hasattr(core, "flight") else core.y
    return list(y[0:6])
