"""The one stepping core: every driver (fast time, wall clock, replay) advances a `Simulation`.

A frame is `steps_per_frame` RK4 steps; frame k's sim time comes from integers (docs/design.md
2). Commands are applied only at frame boundaries and are held for every RK4
stage of the steps that follow (docs/model/reentry.md 10, command timing). The core owns no
clock, no I/O and no network: drivers call `apply_command` and `step_frame`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from sim_server import kernel, schema
from sim_server.command_queue import CommandQueue
from sim_server.commands import AXES, AppliedCommand, CommandState, PendingCommand
from sim_server.dynamics import initial, production, report12, rigid_body
from sim_server.guidance import gamma_hold_bank
from sim_server.outputs import (N_OBSERVED, OBSERVED_FIELDS, OBSERVED_OFFSET, derived_outputs,
                                observe_constants, outputs_dict)

# a Monte Carlo run's look at each sample (Simulation.peak_sample)
PEAK_FIELDS = ("t_s", "alt_ft", "v_rel_ft_s", "heat_btu_ft2_s", "qbar_psf", "load_factor_g")
_PEAK_INDEX = tuple(OBSERVED_OFFSET[k] for k in PEAK_FIELDS)
from sim_server.plain import plain
from sim_server.planet.planets import Planet
from sim_server.scenario.model import GenericVehicle, Scenario
from sim_server.stepgrid import StepGrid


@dataclass
class Event:
    kind: str
    frame: int
    t_s: float
    data: dict = field(default_factory=dict)

    def to_record(self) -> dict:
        return {"kind": self.kind, "frame": self.frame, "t_s": self.t_s, "data": self.data}

    @classmethod
    def from_record(cls, e: dict) -> "Event":
        return cls(e["kind"], e["frame"], e["t_s"], e["data"])


def _mach_floor_speed_bound_ft_s(floor: float) -> float:
    """An inertial speed above which Mach cannot be below `floor`: the speed of sound is under
    1,200 ft/s in every shipped atmosphere (1,116 at sea level) and the air moves with the
    earth at under 1,600 ft/s."""
    return floor * 1200.0 + 1600.0


def steps_per_frame(scenario: Scenario) -> int:
    integ = scenario.integration
    if integ.fine_dt_s is not None or scenario.model.formulation == "report_12state":
        return 1
    spf = 1.0 / (integ.frame_rate_hz * integ.dt_s)
    n = round(spf)
    if n < 1 or abs(spf - n) > 1e-9 * max(1.0, spf):
        raise ValueError(f"frame rate {integ.frame_rate_hz} Hz with dt {integ.dt_s} s gives "
                         f"{spf:g} steps per frame; expected a whole number")
    return n


class Simulation(CommandQueue):
    """A scenario being flown. Deterministic: the same inputs give the same bits."""

    GUIDANCE_MODES = schema.GUIDANCE_MODES
    # the compiled kernel's frames leave y in its state vector; the list is made on first read
    _y_stale = False
    # the published quantities' declared order (sim_server.outputs), for a core whose
    # `observe` gives them as one vector: the production glider; None for the others
    observed_fields = None
    _obs_fn = None
    # the served frame (sim_server/kernel/served_frame.py), compiled kernel only: one direct
    # call per frame; _kclean: nothing in Python (state, commands, ramps) changed since that
    # call, so the next frame needs no sync; _obs_ready: its observation is this boundary's
    _kone = None
    _kobs = None
    _kclean = False
    _obs_ready = False
    _observing = False

    @property
    def y(self) -> list:
        """The state (STATE_NAMES order), a list. After a kernel frame it is copied out of the
        kernel's vector only when someone reads it: a served frame that is not observed (or
        replay between recorded states) then costs no copy."""
        if self._y_stale:
            self._y_stale = False
            self._y = self._y_synced = self._y_view.tolist()
        return self._y

    @y.setter
    def y(self, value: list) -> None:
        self._y = value
        self._y_stale = False
        self._kclean = self._obs_ready = False

    def __init__(self, scenario: Scenario, kernel_name: str | None = None,
                 planet: Planet | None = None):
        """`kernel_name`: "python" or "numba" (default: the process's, sim_server.kernel).
        Every formulation steps in its frame kernel (sim_server.kernel: glider_frame,
        rigid_frame, report12_frame; the python kernel is the same source run by CPython);
        `self.kernel` names the kernel that runs.
        `planet`: the production glider's planet (default: the scenario model's,
        production.glider_planet)."""
        self.scenario = scenario
        m = scenario.model
        self.planet = None             # the glider's planet (production and report_12state)
        self._prm = None               # the production glider's parameter vector
        if planet is not None and (m.formulation != "production"
                                   or isinstance(scenario.vehicle, GenericVehicle)):
            raise ValueError("a planet object is for the production glider only")
        if isinstance(scenario.vehicle, GenericVehicle):
            # the NESC rigid body: same state layout as production (ECI, quaternion)
            self._f = rigid_body.make_derivative(m, scenario.vehicle, scenario.controller)
            self._y0 = rigid_body.initial_state(scenario.initial, m)
        elif m.formulation == "production":
            self._bind_glider(scenario, planet)
        elif m.formulation == "report_12state":
            self.planet = production.glider_planet(m)       # the sphere
            self._f = report12.make_derivative(m, scenario.vehicle, scenario.controller)
            self._y0 = initial.report12_state(scenario.initial, m)
        else:
            raise ValueError(f"unknown formulation {m.formulation!r}")
        self._bind_grid(scenario)
        if isinstance(scenario.vehicle, GenericVehicle):
            self._setup_rigid_kernel(kernel_name or kernel.active())
        elif m.formulation == "production":
            self._setup_glider_kernel(kernel_name or kernel.active())
        else:
            self._setup_report12_kernel(kernel_name or kernel.active())
        self.epoch = 0
        self._schedule = self._build_schedule()
        self.reset(new_epoch=False)

    # ----- set-up --------------------------------------------------------------------------
    def _bind_glider(self, scenario: Scenario, planet: Planet | None) -> None:
        """The production glider's numbers of `scenario`: planet, derivative, initial state."""
        m = scenario.model
        self.planet = production.glider_planet(m) if planet is None else planet
        self._f = production.make_derivative(m, scenario.vehicle, scenario.controller,
                                             self.planet)
        self._y0 = initial.production_state(scenario.initial, m, self.planet)

    def _bind_grid(self, scenario: Scenario) -> None:
        self.grid = StepGrid.from_integration(scenario.integration)
        self.steps_per_frame = steps_per_frame(scenario)

    def _glider_vectors(self) -> tuple:
        """(prm, kc): the glider's parameter vector and observe constants (the published
        quantities as one vector, sim_server/kernel/glider_observe.py)."""
        sc = self.scenario
        prm = production.production_params(sc.model, sc.vehicle, sc.controller, self.planet)
        kc = observe_constants(sc, sc.initial.latitude_rad, sc.initial.longitude_rad,
                               self.planet.a_ft)
        return prm, kc

    def rebind(self, scenario: Scenario) -> bool:
        """Make this core `Simulation(scenario, kernel_name=self.kernel)` at its start, the same
        bits, keeping what does not depend on the scenario's numbers: the compiled kernels'
        specialisations and the vectors they are called with, refilled in place. For a
        production glider core without a frame buffer, and a production glider `scenario`
        whose vectors have this core's sizes; returns False, changing nothing, otherwise
        (build a new core then). A Monte Carlo worker flies each run of a campaign on one core
        this way (sim_server/montecarlo/flight.py)."""
        m = scenario.model
        if (self._prm is None or self._observing or m.formulation != "production"
                or isinstance(scenario.vehicle, GenericVehicle)):
            return False
        old = (self.scenario, self.planet, self._f, self._y0, self.grid, self.steps_per_frame)
        self.scenario = scenario
        self._bind_glider(scenario, None)
        self._bind_grid(scenario)
        prm, kc = self._glider_vectors()
        fp = self._frame_params(self._gf, scenario.vehicle.mach_floor, self.planet.a_ft)
        if self.kernel == "numba":
            from sim_server.kernel import served_frame as sf

            c = sf.constants(fp, self.steps_per_frame, N_OBSERVED, kc, prm)
            if len(c) != len(self._c) or c[sf.C_PRM_AT] != self._c[sf.C_PRM_AT]:
                (self.scenario, self.planet, self._f, self._y0, self.grid,
                 self.steps_per_frame) = old
                return False
            self._c[:] = c          # the kernel's fp, kc and prm are views of it
            self._w[:] = 0.0
        else:
            self._st[:] = [0.0] * len(self._st)
            self._kprm, self._kc, self._kfp = prm, kc, tuple(fp)
        self._prm = prm
        self._kfn = self._kfn_frame       # step_with's kernel was the last run's
        self._y_synced = None
        self._cmd_pushed = None
        self.epoch = 0
        self._schedule = self._build_schedule()
        self.reset(new_epoch=False)
        return True

    def _setup_glider_kernel(self, name: str) -> None:
        from sim_server.kernel import frame_parts, glider_frame

        sc = self.scenario
        prm, kc = self._glider_vectors()
        self._prm = prm
        from sim_server.kernel import glider_observe, served_frame

        self._setup_kernel(name, frame_parts.layout(glider_frame.N_Y), glider_frame.glider_frame,
                           served_frame.glider_served_frame, prm, sc.vehicle.mach_floor,
                           self.planet.a_ft, kc, N_OBSERVED)
        self._obs_py = glider_observe.glider_observe
        if self.kernel == "numba":
            self._obs_fn = kernel.compile(glider_observe.observe_state)
            self._kobs = kernel.entry_point(
                kernel.compile(served_frame.glider_served_observe), self._kargs)
        self.observed_fields = OBSERVED_FIELDS

    def _setup_rigid_kernel(self, name: str) -> None:
        from sim_server.kernel import frame_parts, rigid_frame, served_frame

        sc = self.scenario
        self._setup_kernel(name, frame_parts.layout(rigid_frame.N_Y), rigid_frame.rigid_frame,
                           served_frame.rigid_served_frame,
                           rigid_body.rigid_params(sc.model, sc.vehicle), None,
                           sc.model.radius_ft)

    def _setup_report12_kernel(self, name: str) -> None:
        from sim_server.kernel import frame_parts, report12_frame, served_frame

        sc = self.scenario
        self._setup_kernel(name, frame_parts.layout(report12_frame.N_Y),
                           report12_frame.report12_frame, served_frame.report12_served_frame,
                           report12.report12_params(sc.model, sc.vehicle, sc.controller),
                           sc.vehicle.mach_floor, self.planet.a_ft)

    def _frame_params(self, gf, mach_floor, radius_ft) -> list:
        """The frame parameter vector (gf's F_* layout) of the grid and the stop."""
        fp = [0.0] * gf.N_FP
        (fp[gf.F_DT], fp[gf.F_HAS_FINE], fp[gf.F_FINE_DT], fp[gf.F_K_FINE],
         fp[gf.F_N_FINE]) = self.grid.as_vector()
        fp[gf.F_RADIUS] = radius_ft
        stop = self.scenario.stop
        if stop.altitude_below_ft is not None:
            fp[gf.F_HAS_ALT_BELOW], fp[gf.F_ALT_BELOW] = 1.0, stop.altitude_below_ft
        if stop.time_s is not None:
            fp[gf.F_HAS_TIME], fp[gf.F_TIME] = 1.0, stop.time_s
        fp[gf.F_MAX_TIME] = stop.max_time_s
        if mach_floor is not None:
            fp[gf.F_MACH_FLOOR] = mach_floor
            fp[gf.F_MACH_BOUND] = _mach_floor_speed_bound_ft_s(mach_floor)
        return fp

    def _setup_kernel(self, name: str, gf, frame_fn, served_fn, prm, mach_floor, radius_ft,
                      kc=(), n_obs: int = 0) -> None:
        """Step in the frame kernel `frame_fn` (gf: its state layout and flags), compiled with
        numba when `name` is "numba", one frame at a time through `served_fn`
        (sim_server/kernel/served_frame.py); mach_floor: the Mach floor event's, None for
        none; radius_ft: the glider kernel's sphere radius; kc: the observe constants of
        a core that observes n_obs values in its kernel."""
        fp = self._frame_params(gf, mach_floor, radius_ft)
        if name == "numba":
            import numpy as np

            from sim_server.kernel import served_frame as sf

            self._kfn = kernel.compile(frame_fn)
            # the served frame's arrays: the state vector and the kernel's constants are views
            # of them, so every kernel call sees the same numbers
            self._w = np.zeros(sf.work_size(n_obs))
            self._c = np.array(sf.constants(fp, self.steps_per_frame, n_obs, kc, prm),
                               dtype=np.float64)
            self._b = np.zeros(0, dtype=np.uint8)       # the frame buffer (attach_frame_buffer)
            self._st = self._w[:gf.N_ST]
            self._kfp = self._c[:gf.N_FP]
            kc_at, prm_at = int(self._c[sf.C_KC_AT]), int(self._c[sf.C_PRM_AT])
            self._kc = self._c[kc_at:prm_at]
            self._kprm = self._c[prm_at:]
            self._obs = self._w[sf.W_OBS:]
            self._w_tail = sf.W_TAIL
            # the same floats as Python floats, read and written without a numpy scalar
            # (served_state, wall_time_slot: per served frame, right after the pacer's wait)
            self._w_mv = memoryview(self._w)
            self._kargs = (self._w, self._c, self._b)
            self._kone = kernel.entry_point(kernel.compile(served_fn), self._kargs)
            self._to_list = np.ndarray.tolist
            self._y_view = self._st[gf.Y:gf.Y + gf.N_Y]
        else:
            self._kfn = frame_fn
            self._st = [0.0] * gf.N_ST
            self._kprm = prm
            self._kc = kc
            self._kfp = tuple(fp)
            self._to_list = list
            self._y_view = _ListView(self._st, gf.Y, gf.N_Y)
        self._gf = gf
        self._kfn_frame = self._kfn
        self.kernel = name
        self._y_synced = None          # the list last copied out of the kernel's state
        self._cmd_pushed = None

    def _build_schedule(self):
        timed, by_event = [], []
        for i, c in enumerate(self.scenario.commands):
            pc = PendingCommand(c.kind, c.op, c.value_rad, c.rate_rad_s, c.mode,
                                f"scenario-{i}", c.origin)
            if c.at_event is not None:
                by_event.append((c.at_event, i, pc))
            else:
                frame = self.frame_at_or_after(c.at_sim_time_s)
                timed.append((frame, i, pc))
        timed.sort(key=lambda e: (e[0], e[1]))
        return timed, by_event

    def frame_at_or_after(self, t_s: float) -> int:
        """The first frame whose time is >= t_s."""
        k = self.grid.first_step_at_or_after(t_s)
        spf = self.steps_per_frame
        return -(-k // spf)

    def reset(self, new_epoch: bool = True) -> None:
        ic = self.scenario.initial
        self.y = list(self._y0)
        self.step_index = 0
        self.frame = 0
        if new_epoch:
            self.epoch += 1
        self.cmd = CommandState(ic.alpha_rad, ic.beta_rad, ic.bank_rad)
        timed, by_event = self._schedule
        # pending: (frame, order, command) still to apply; event-triggered ones wait for events
        self.pending = [(fr, i, c) for fr, i, c in timed]
        self.event_pending = list(by_event)
        self.ended = False
        self.end_reason = ""
        self.events: list[Event] = []
        self.last_command: dict | None = None
        self.applied: list[AppliedCommand] = []
        # altitude-extremum detector: (h two samples ago, previous sample (t, y, cmd), flags)
        self._prev = None
        self._prev2_alt = None
        self._found_min = False
        self._found_max = False
        self.lat0_rad = ic.latitude_rad
        self.lon0_rad = ic.longitude_rad
        self.end_last_above: dict | None = None
        self.end_crossing: dict | None = None
        self._seq = len(self.scenario.commands)
        self._kernel_push()
        self._apply_due()                  # commands due at frame 0 are in force from frame 0

    def start_at(self, y, step_index: int, cmd: CommandState) -> None:
        """Continue from a state another core hands over (a mission's phase change,
        sim_server/mission): state `y` at step `step_index` of this core's grid, with the
        commands `cmd` in force; the event detector starts afresh."""
        self.y = list(y)
        self.step_index = step_index
        self.frame = self._frame_of_step(step_index)
        self.cmd = cmd
        self._kernel_push()

    # ----- time ----------------------------------------------------------------------------
    def end_time_s(self) -> float:
        """The scenario's last sim time: its stop time, else its safety net."""
        stop = self.scenario.stop
        return stop.max_time_s if stop.time_s is None else min(stop.time_s, stop.max_time_s)

    def scenario_command_count(self) -> int:
        return len(self.scenario.commands)

    @property
    def t_s(self) -> float:
        return self.grid.time(self.step_index)

    def frame_time(self, frame: int) -> float:
        return self.grid.time(frame * self.steps_per_frame)

    def _frame_of_step(self, k: int) -> int:
        """The event-frame rule (sim_server/core.py): the first frame boundary at or after
        step point k."""
        return -(-k // self.steps_per_frame)

    # ----- commands ------------------------------------------------------------------------
    def apply_command(self, kind: str, op: str = "set", value_rad: float = 0.0,
                      rate_rad_s: float = 0.0, mode: str = "", id: str = "",
                      origin: str = "") -> AppliedCommand:
        """Apply a command now, at the current frame boundary."""
        if kind == "burn":
            raise ValueError("burn: a re-entry glider has no retro-rockets (a mission's glider "
                             "phases do)")
        if kind == "mode" and mode not in self.GUIDANCE_MODES:
            raise ValueError(f"unknown re-entry guidance mode {mode!r} (expected "
                             f"{', '.join(self.GUIDANCE_MODES)})")
        rec = AppliedCommand(self.frame, kind, op, value_rad, rate_rad_s, mode, id, origin)
        self._kclean = self._obs_ready = False
        if kind == "abort":
            self._end("abort", {"origin": origin, "id": id})
        else:
            self.cmd.apply(kind, op, value_rad, rate_rad_s, mode)
        self.applied.append(rec)
        self.last_command = {"id": id, "origin": origin, "frame": self.frame, "kind": kind}
        self.events.append(Event("command_applied", self.frame, self.t_s, rec.to_record()))
        return rec

    def _after_due(self) -> None:
        if self.cmd.guidance_mode == "gamma_hold" and not self.ended:
            self._gamma_hold()

    def _gamma_hold(self) -> None:
        """Guidance at the frame boundary: the bank command from the state (sim_server.guidance);
        a pure function of the state and the commands in force, so it needs no snapshot.
        The production glider reads its inputs from `observe()` (compiled under the numba
        kernel, the same bits as `outputs_at`: tests/test_observe_kernel.py) with no dict: this
        runs at every frame of gamma_hold, and the dict was most of a fast-time re-entry."""
        if self._prm is not None:
            out = _GammaHoldInputs(self.observe())
        else:
            out = self.outputs_at(self.t_s, self.y, self.cmd.as_tuple())
        m = self.scenario.model
        if self.planet.flattening != 0.0:       # geodetic latitude: r from the position
            p = out["pos_ecef_ft"]
            r = math.sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2])
        else:
            r = self.planet.a_ft + out["alt_ft"]
        rad = math.radians
        bank = gamma_hold_bank(v_rel_ft_s=out["v_rel_ft_s"], gamma_rad=rad(out["gamma_deg"]),
                               r_ft=r, lift_per_weight=out["lift_per_weight"],
                               pitch_rad=rad(out["pitch_deg"]), lat_rad=rad(out["lat_deg"]),
                               heading_rad=rad(out["heading_deg"]), g0_ft_s2=m.g0_ft_s2,
                               mu_ft3_s2=self.planet.mu_ft3_s2,
                               omega_rad_s=self.planet.omega_rad_s,
                               bank_now_rad=self.cmd.bank_rad)
        self.cmd.ramps.pop("bank", None)
        self.cmd.bank_rad = bank
        self._kclean = self._obs_ready = False

    def schedule_on_event(self, event: str, command: PendingCommand) -> None:
        """Queue a command for the frame boundary after `event` is detected, exactly as a
        scenario's at_event command (a script's `at first altitude minimum ...` line, from
        `run --script` or from a console through the server)."""
        found = {"first_altitude_minimum": self._found_min,
                 "first_altitude_maximum": self._found_max}
        if event not in found:
            raise ValueError(f"unknown event {event!r} (expected {', '.join(found)})")
        if found[event]:
            raise ValueError(f"{event} has already happened")
        self._seq += 1
        self.event_pending.append((event, self._seq, command))

    def _event_fired(self, name: str) -> None:
        still = []
        for ev_name, i, c in self.event_pending:
            if ev_name == name:
                # due at the next frame boundary after the detection
                self.pending.append((self.frame + 1, i, c))
            else:
                still.append((ev_name, i, c))
        self.event_pending = still
        self.pending.sort(key=lambda e: (e[0], e[1]))

    # ----- stepping ------------------------------------------------------------------------
    def step_frame(self) -> bool:
        """Advance one frame. Returns False once the run has ended (nothing more steps)."""
        if self.ended:
            return False
        if self._kclean:
            # the common case: one direct call of the compiled served frame (nothing changed
            # in Python since the last frame, no ramp moving), which also observes the
            # boundary when a frame buffer is attached
            flags = self._kone(*self._kargs)
            if flags == 0:
                self.step_index += self.steps_per_frame
                self._y_stale = True          # y stays in the kernel's vector until read
                self._obs_ready = self._observing
            else:
                self._kernel_after(flags, self.step_index + self.steps_per_frame, False)
        else:
            self._kernel_frame()
        self.frame = frame = -(-self.step_index // self.steps_per_frame)
        # the new boundary: commands due at this frame take effect before the next step, so
        # state frame k already shows the commands in force from k on (the test first: this
        # runs every frame, and most frames have nothing due)
        pending = self.pending
        if (pending and pending[0][0] <= frame) or self.cmd.guidance_mode != "manual":
            self._apply_due()
        return not self.ended

    def step_frames(self, n: int) -> int:
        """Advance up to n frames, the same bits as n step_frame() calls; fewer when a frame
        boundary needs Python (a command due, gamma_hold guidance, an event, the end). Returns
        the frames advanced. In the compiled kernel the frames between go in one call."""
        start = self.frame
        if n <= 1:
            for _ in range(n):
                if not self.step_frame():
                    break
            return self.frame - start
        if self.ended:
            return 0
        last = start + n
        if self.pending and self.pending[0][0] < last:
            last = max(self.pending[0][0], start + 1)
        if self.cmd.guidance_mode == "gamma_hold":
            last = start + 1
        spf = self.steps_per_frame
        k_end = self.step_index + (last - start) * spf
        ramps = self._kernel_sync_in()
        flags = self._kfn(self._st, self._kprm, self._kfp, k_end)
        self._kernel_pull(ramps)
        if flags != 0:
            # the frame the flagged step belongs to, as step_frame numbers it; finish that frame
            self.frame = (self.step_index - 1) // spf
            self._kernel_flags(flags)
            if not self.ended and self.step_index % spf != 0:
                self._kernel_frame_rest(-(-self.step_index // spf) * spf, ramps)
        self.frame = -(-self.step_index // spf)
        self._apply_due()
        return self.frame - start

    def altitude_ft(self, y=None) -> float:
        y = self.y if y is None else y
        if self.scenario.model.formulation == "report_12state":
            return y[9]
        if self._prm is not None:
            # the glider's surface, as its kernel measures it (one function)
            return production.glider_altitude_ft(y[0], y[1], y[2], self._prm)
        if self.scenario.model.shape == "wgs84":
            return rigid_body.geodetic_altitude_ft(self.scenario.model, y)
        return math.sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2]) - self.scenario.model.radius_ft

    def _extremum(self, kind: str, p_t: float, p_y: list, p_cmd: tuple) -> None:
        """The first altitude minimum / maximum, found at the sample (p_t, p_y, p_cmd)."""
        if kind == "first_altitude_minimum":
            self._found_min = True
        else:
            self._found_max = True
        out = self.outputs_at(p_t, p_y, p_cmd)
        # the event-frame rule (sim_server/core.py): the first boundary at or after the sample
        self.events.append(Event(kind, self.frame_at_or_after(p_t), p_t, out))
        self._event_fired(kind)

    def _stop(self, reason: str, t_prev: float = 0.0, y_prev=None, cmd_prev=None) -> None:
        """A stop condition met after the step from (t_prev, y_prev, cmd_prev) to now."""
        now = self.outputs_at(self.t_s, self.y, self.cmd.as_tuple())
        if reason == "altitude_below":
            above = self.outputs_at(t_prev, y_prev, cmd_prev)
            self.end_last_above = above
            self.end_crossing = _interpolate_crossing(above, now,
                                                      self.scenario.stop.altitude_below_ft)
            self._end("altitude_below", {"last_above": above, "crossing": self.end_crossing})
        else:
            self._end(reason, now)

    # ----- the frame kernel (every formulation) ----------------------------------------------
    def _kernel_frame(self) -> None:
        """One frame in the kernel after Python changed the state or the commands (or with a
        ramp moving, or under the reference kernel): sync them in, step, and turn the flags
        into events (`_kernel_flags`)."""
        kone = self._kone
        ramps = self._kernel_sync_in()
        k_end = self.step_index + self.steps_per_frame
        if kone is not None:
            flags = kone(*self._kargs)        # steps to the same k_end
        else:
            flags = self._kfn(self._st, self._kprm, self._kfp, k_end)
        if flags == 0 and not ramps:
            self.step_index = k_end
            self._y_stale = True
            self._kclean = kone is not None
            self._obs_ready = self._observing
            return
        self._kernel_after(flags, k_end, ramps)

    def _kernel_after(self, flags: int, k_end: int, ramps: bool) -> None:
        """After a frame call that raised flags or moved a ramp: the state and the commands
        back into Python, the events, and the rest of the frame."""
        self._kernel_pull(ramps)
        if flags == 0:
            # a ramp moved: the kernel observed with the commands just pulled
            self._obs_ready = self._observing
            return
        self._kernel_flags(flags)
        if not self.ended and self.step_index < k_end:
            self._kernel_frame_rest(k_end, ramps)

    def _kernel_sync_in(self) -> bool:
        """Copy what Python changed since the last call (state, commands) into the kernel's
        vector; returns whether ramps are active (then the commands come back out)."""
        st, gf = self._st, self._gf
        if not self._y_stale and self._y is not self._y_synced:
            st[gf.Y:gf.Y + gf.N_Y] = self._y
        c = self.cmd
        ramps = bool(c.ramps)
        if ramps or (c.alpha_rad, c.beta_rad, c.bank_rad) != self._cmd_pushed:
            self._kernel_push_cmd()
        return ramps

    def _kernel_frame_rest(self, k_end: int, ramps: bool) -> None:
        st, fn, prm, fp = self._st, self._kfn, self._kprm, self._kfp
        while True:
            flags = fn(st, prm, fp, k_end)
            self._kernel_pull(ramps)
            if flags == 0:
                return
            self._kernel_flags(flags)
            if self.ended or self.step_index >= k_end:
                return

    def _kernel_pull(self, ramps: bool) -> None:
        st, gf = self._st, self._gf
        self.step_index = int(st[gf.K])
        y = self._to_list(st[gf.Y:gf.Y + gf.N_Y])
        self.y = self._y_synced = y
        if ramps:
            c = self.cmd
            c.alpha_rad, c.beta_rad, c.bank_rad = (float(st[gf.CMD]), float(st[gf.CMD + 1]),
                                                   float(st[gf.CMD + 2]))
            for axis in list(c.ramps):
                if st[gf.RAMP_ON + AXES.index(axis)] == 0.0:
                    del c.ramps[axis]
            self._cmd_pushed = (c.alpha_rad, c.beta_rad, c.bank_rad)

    def _kernel_flags(self, flags: int) -> None:
        st, gf, vec = self._st, self._gf, self._to_list
        if flags & (gf.EV_MIN | gf.EV_MAX):
            kind = "first_altitude_minimum" if flags & gf.EV_MIN else "first_altitude_maximum"
            self._extremum(kind, float(st[gf.EV_T]), vec(st[gf.EV_Y:gf.EV_Y + gf.N_Y]),
                           tuple(vec(st[gf.EV_CMD:gf.EV_CMD + 3])))
        if flags & gf.EV_MACH_FLOOR:
            self._mach_floor_event(self.grid.time(self.step_index), float(st[gf.EV_MACH]))
        if flags & gf.END_ALTITUDE_BELOW:
            self._stop("altitude_below", float(st[gf.T_START]),
                       vec(st[gf.Y_START:gf.Y_START + gf.N_Y]),
                       tuple(vec(st[gf.CMD_START:gf.CMD_START + 3])))
        elif flags & gf.END_GROUND:
            self._stop("ground_contact")
        elif flags & gf.END_TIME:
            self._stop("time")
        elif flags & gf.END_MAX_TIME:
            self._stop("max_time")

    def _kernel_push_cmd(self) -> None:
        st, gf, c = self._st, self._gf, self.cmd
        st[gf.CMD], st[gf.CMD + 1], st[gf.CMD + 2] = c.alpha_rad, c.beta_rad, c.bank_rad
        for i, axis in enumerate(AXES):
            r = c.ramps.get(axis)
            st[gf.RAMP_ON + i] = 0.0 if r is None else 1.0
            st[gf.RAMP_TARGET + i] = 0.0 if r is None else r.target_rad
            st[gf.RAMP_RATE + i] = 0.0 if r is None else r.rate_rad_s
        self._cmd_pushed = (c.alpha_rad, c.beta_rad, c.bank_rad)

    def _kernel_push(self) -> None:
        """Copy the whole stepping state (after reset / restore) into the kernel's vector."""
        self._kclean = self._obs_ready = False
        st, gf = self._st, self._gf
        st[gf.Y:gf.Y + gf.N_Y] = self.y
        self._y_synced = None
        self._kernel_push_cmd()
        prev = self._prev
        if prev is None:
            st[gf.DET_HAS] = 0.0
        else:
            st[gf.DET_T] = prev[0]
            st[gf.DET_Y:gf.DET_Y + gf.N_Y] = list(prev[1])
            st[gf.DET_CMD:gf.DET_CMD + 3] = list(prev[2])
            st[gf.DET_ALT] = prev[3]
            st[gf.DET_HAS] = 1.0
        st[gf.PREV2_HAS] = 0.0 if self._prev2_alt is None else 1.0
        st[gf.PREV2_ALT] = 0.0 if self._prev2_alt is None else self._prev2_alt
        st[gf.FOUND_MIN] = 1.0 if self._found_min else 0.0
        st[gf.FOUND_MAX] = 1.0 if self._found_max else 0.0
        st[gf.MACH_SEEN] = 0.0 if self.event("mach_floor") is None else 1.0
        st[gf.K] = float(self.step_index)

    def _kernel_pull_detector(self) -> None:
        """The detector's previous samples back into Python (snapshots keep them)."""
        st, gf, vec = self._st, self._gf, self._to_list
        self._prev = None if st[gf.DET_HAS] == 0.0 else (
            float(st[gf.DET_T]), vec(st[gf.DET_Y:gf.DET_Y + gf.N_Y]),
            tuple(vec(st[gf.DET_CMD:gf.DET_CMD + 3])), float(st[gf.DET_ALT]))
        self._prev2_alt = None if st[gf.PREV2_HAS] == 0.0 else float(st[gf.PREV2_ALT])

    def _mach_floor_event(self, t: float, mach: float) -> None:
        self.events.append(Event("mach_floor", self.frame_at_or_after(t), t,
                                 {"mach": mach, "floor": self.scenario.vehicle.mach_floor,
                                  "alt_ft": self.altitude_ft()}))

    def _end(self, reason: str, data: dict) -> None:
        if self.ended:
            return
        self.ended = True
        self.end_reason = reason
        self.events.append(Event("end", self._frame_of_step(self.step_index), self.t_s,
                                 {"reason": reason, **data}))

    # ----- outputs -------------------------------------------------------------------------
    def outputs_at(self, t: float, y, cmd) -> dict:
        raw: dict = {}
        self._f(t, y, cmd, raw)
        return derived_outputs(raw, y, self.scenario, cmd, self.lat0_rad, self.lon0_rad,
                               None if self.planet is None else self.planet.a_ft)

    def observe(self) -> list:
        """The published quantities of this frame boundary as one list of floats in
        `observed_fields` order (the production glider; compiled under the numba kernel)."""
        if self._obs_fn is None:
            return self._obs_py(self.t_s, self.y, self.cmd.as_tuple(), self._kprm, self._kc)
        if self._obs_ready:
            return self._obs.tolist()           # the served frame observed this boundary
        if not self._y_stale and self._y is not self._y_synced:
            self._st[self._gf.Y:self._gf.Y + self._gf.N_Y] = self._y     # y set by Python
            self._y_synced = self._y
        return self._obs_fn(self._st, self._kprm, self._kc, self.t_s,
                            self.cmd.as_tuple()).tolist()

    def attach_frame_buffer(self, template: bytes, offsets, limits=None) -> bool:
        """Have every served frame also observe its boundary and write the observed floats
        into a copy of `template` at `offsets` (sim_server.server.frame_codec's float_layout),
        and, once `set_frame_tail` has given the tail's stored bytes, the tail and the h-V
        `limits` ((indices into the observed values, limits), compared as value > limit):
        the production glider under the compiled kernel; False (nothing attached) for the
        other cores and kernels."""
        if self._kobs is None:
            return False
        import numpy as np

        from sim_server.kernel import served_frame

        if len(offsets) != len(self._obs):
            raise ValueError(f"{len(offsets)} float offsets for {len(self._obs)} observed values")
        self._b = np.frombuffer(bytearray(template), dtype=np.uint8)
        self._b_view = memoryview(self._b)    # the section, read without a copy of its own
        self._b_tail_at = len(template)
        served_frame.set_byte_offsets(self._c, offsets)
        if limits is not None:
            served_frame.set_limits(self._c, *limits)
        self._kargs = (self._w, self._c, self._b)
        self._w[served_frame.W_OBSERVE] = 1.0
        self._observing = True
        self._obs_ready = False
        return True

    def set_frame_tail(self, mid: bytes, rest: bytes) -> None:
        """The tail's bytes that change only at a command or a control (frame_codec: between
        the frame number and the wall time, and after it), stored at the frame buffer's end:
        every served frame writes its tail from them (sim_server/kernel/served_frame.py)."""
        import numpy as np

        from sim_server.kernel import served_frame

        at = self._b_tail_at
        out_n = 9 + len(mid) + 8 + len(rest)        # the longest tail: a uint64 frame number
        b = np.zeros(at + out_n + len(mid) + len(rest), dtype=np.uint8)
        b[:at] = self._b[:at]                       # the head and this boundary's floats
        mid_at = at + out_n
        b[mid_at:mid_at + len(mid)] = np.frombuffer(mid, dtype=np.uint8)
        b[mid_at + len(mid):] = np.frombuffer(rest, dtype=np.uint8)
        served_frame.set_tail(self._c, at, mid_at, len(mid), mid_at + len(mid), len(rest))
        self._b, self._b_view = b, memoryview(b)
        self._kargs = (self._w, self._c, self._b)
        self._tail_stale = True

    def wall_time_slot(self):
        """The one-float view the served frame's tail takes its wall time from: the driver
        writes the time there before the frame it serves."""
        from sim_server.kernel import served_frame

        return self._w_mv[served_frame.W_WALL:served_frame.W_WALL + 1]

    _tail_stale = True

    def served_state(self, wall_time_s: float | None = None) -> tuple:
        """(bytes, limit bits) of this boundary's state frame, from the frame buffer
        (attach_frame_buffer, set_frame_tail): as the served frame that stepped here wrote it
        (its wall time the one in wall_time_slot), or observed and written now when Python
        changed something since, when the tail's stored bytes changed, or with `wall_time_s`
        (a frame published outside the paced path). Bit i of the limit bits: limit i above."""
        if wall_time_s is not None:
            self.wall_time_slot()[0] = wall_time_s
            self._tail_stale = True
        if self._tail_stale or not self._obs_ready:
            self._kernel_sync_in()            # the state and the commands into the kernel
            self._kobs(*self._kargs)
            self._obs_ready = True
            self._tail_stale = False
        x = int(self._w_mv[self._w_tail])
        return self._b_view[:x >> 3].tobytes(), x & 7

    def observed_values(self):
        """This boundary's observed values (a numpy view, valid until the next frame), observed
        now if the last served frame did not."""
        if not self._obs_ready:
            self._kernel_sync_in()
            self._kobs(*self._kargs)
            self._obs_ready = True
        return self._obs

    def peak_sample(self) -> tuple:
        """(t_s, alt_ft, v_rel_ft_s, heat_btu_ft2_s, qbar_psf, load_factor_g) of the current
        state, the values outputs() gives, bit for bit: for the production glider from
        observe() (compiled under the numba kernel), without building the outputs' dict."""
        if self._prm is None:                    # not the production glider
            o = self.outputs()
            return tuple(o[k] for k in PEAK_FIELDS)
        v = self.observe()
        return tuple(v[i] for i in _PEAK_INDEX)

    def step_with(self, frames_fn, *args) -> None:
        """Step the production glider with `frames_fn(st, prm, fp, k_end, kc, *args)` in place
        of its frame kernel: the same contract (step to k_end or to a flagged step, return the
        flags), with the observe constants kc, for a kernel that also looks at the frame
        boundaries on the way (a Monte Carlo run's, sim_server/kernel/glider_campaign.py)."""
        if self._prm is None or self._kfn is None:
            raise ValueError("step_with: the production glider's frame kernel only")
        kc = self._kc
        self._kfn = lambda st, prm, fp, k_end: frames_fn(st, prm, fp, k_end, kc, *args)

    def outputs(self) -> dict:
        if self._obs_fn is not None:
            out = outputs_dict(self.observe())
        else:
            out = self.outputs_at(self.t_s, self.y, self.cmd.as_tuple())
        out["frame"] = self.frame
        out["epoch"] = self.epoch
        out["guidance_mode"] = self.cmd.guidance_mode
        return out

    # ----- snapshots -----------------------------------------------------------------------
    def snapshot(self) -> dict:
        """The core's whole mutable state as a flat record of dicts, lists, floats, ints and
        strings (msgpack carries it bit for bit): an instructor's snapshot, a session's
        archive record (sim_server.session.archive) and a resumed session's start."""
        self._kernel_pull_detector()
        prev = self._prev
        return {
            "core": "glider", "y": list(self.y), "step_index": self.step_index,
            "frame": self.frame, "epoch": self.epoch, "seq": self._seq,
            "cmd": self.cmd.to_record(),
            "pending": [[f, q, c.to_list()] for f, q, c in self.pending],
            "event_pending": [[n, i, c.to_list()] for n, i, c in self.event_pending],
            "detector": {"prev": None if prev is None else [prev[0], list(prev[1]),
                                                             list(prev[2]), prev[3]],
                         "prev2_alt": self._prev2_alt, "found_min": self._found_min,
                         "found_max": self._found_max},
            "ended": self.ended, "end_reason": self.end_reason,
            "events": [plain(e.to_record()) for e in self.events],
            "last_command": dict(self.last_command) if self.last_command else None,
            "end_last_above": plain(self.end_last_above),
            "end_crossing": plain(self.end_crossing),
        }

    def restore(self, d: dict, new_epoch: bool = True) -> None:
        """Continue from a `snapshot()` record (or a version-1 session's start_snapshot,
        which kept event_pending inside the detector and had no seq or end records)."""
        self.y = list(d["y"])
        self.step_index = d["step_index"]
        self.frame = d["frame"]
        self.epoch = self.epoch + 1 if new_epoch else d["epoch"]
        # sequence numbers only order commands due at one frame: never move them backwards
        self._seq = max(self._seq, d.get("seq", 0))
        self.cmd = CommandState.from_record(d["cmd"])
        self.pending = [(f, q, PendingCommand(*c)) for f, q, c in d["pending"]]
        det = d["detector"]
        prev = det["prev"]
        self._prev = None if prev is None else (prev[0], list(prev[1]), tuple(prev[2]), prev[3])
        self._prev2_alt, self._found_min, self._found_max = (det["prev2_alt"], det["found_min"],
                                                             det["found_max"])
        evp = d["event_pending"] if "event_pending" in d else det["event_pending"]
        self.event_pending = [(n, i, PendingCommand(*c)) for n, i, c in evp]
        self.ended, self.end_reason = d["ended"], d["end_reason"]
        self.events = [Event.from_record(e) for e in d["events"]]
        self.last_command = dict(d["last_command"]) if d["last_command"] else None
        self.end_last_above = plain(d.get("end_last_above"))
        self.end_crossing = plain(d.get("end_crossing"))
        self._kernel_push()


class _GammaHoldInputs:
    """The observed values gamma_hold reads, by name, from an OBSERVED_FIELDS vector."""
    __slots__ = ("_v",)

    def __init__(self, v):
        self._v = v

    def __getitem__(self, name: str):
        i = OBSERVED_OFFSET[name]
        return self._v[i:i + 3] if name == "pos_ecef_ft" else self._v[i]


class _ListView:
    """`tolist()` of a slice of the reference kernel's list state (the ndarray view's API)."""
    __slots__ = ("_v", "_a", "_b")

    def __init__(self, v: list, start: int, n: int):
        self._v, self._a, self._b = v, start, start + n

    def tolist(self) -> list:
        return self._v[self._a:self._b]


def _interpolate_crossing(above: dict, below: dict, alt_ft: float) -> dict:
    """Linear interpolation of every numeric output to the altitude crossing."""
    h0, h1 = above["alt_ft"], below["alt_ft"]
    w = (h0 - alt_ft) / (h0 - h1) if h0 != h1 else 0.0
    out = {}
    for k, a in above.items():
        b = below.get(k)
        if isinstance(a, float) and isinstance(b, float):
            if k in ("heading_deg", "yaw_deg", "lon_deg", "bank_deg", "roll_deg"):
                d = (b - a + 180.0) % 360.0 - 180.0
                v = a + w * d
                out[k] = v % 360.0 if k in ("heading_deg", "yaw_deg") else v
            else:
                out[k] = a + w * (b - a)
        else:
            out[k] = a
    out["alt_ft"] = alt_ft
    return out


def fly(scenario: Scenario, sample_every_s: float | None = None):
    """Fly a scenario as fast as possible. Returns (simulation, samples)."""
    sim = Simulation(scenario)
    samples = []
    next_sample = 0.0
    if sample_every_s is not None:
        samples.append(sim.outputs())
        next_sample = sample_every_s
    while sim.step_frame():
        if sample_every_s is not None and sim.t_s >= next_sample - 1e-9:
            samples.append(sim.outputs())
            next_sample += sample_every_s
    if sample_every_s is not None:
        samples.append(sim.outputs())
    return sim, samples
