"""The de-orbit planner's 6-DOF prediction: the mission's own core flown in fast time
(docs/model/missions.md 7).

What a simulator's fast-time predictor does: from a live state frame of a coast phase, a
`MissionSimulation` of the same mission is placed in that phase at that state
(`MissionSimulation.start_in_phase`), the burn is scheduled (now: the mission's burn phase
starts at the frame; at a later sim time: the coast before it ends then) and the mission flies
to its end (100,000 ft) with its own commands and events: the entry attitude at the burn's end,
gamma_hold from the first altitude minimum, the glider's rotational dynamics, its ideal
controller and its guidance law, as the flown mission has them. The point mass
(instruments/deorbit.py) stays the quick scan of burn times; this flies the chosen one.

A state frame carries the glider's whole state at double precision: ECI position, the NED
velocity (the ECI velocity is recovered to 1e-8 ft/s, `deorbit.eci_of_frame`), the attitude
(`quat_body_from_ned`), the inertial body rates and the heat load; and the commands in force.
"""
from __future__ import annotations

import math
from dataclasses import replace

from sim_server.commands import CommandState, Ramp
from sim_server.dynamics.frames import C_from_quat, mat_mul, ned_rows_eci, quat_from_C


class NotPredictable(ValueError):
    """The frame is where the 6-DOF prediction cannot start (the boost, mid-burn): the caller
    uses the point mass."""


def glider_state_of_frame(state: dict, omega_rad_s: float) -> list:
    """The glider's production state (sim_server.dynamics.production.STATE_NAMES) of a state
    frame: C_body_from_eci = C_body_from_ned C_ned_from_eci, the NED axes at the frame's
    latitude (geodetic on the ellipsoid, as the glider's own) and the position's inertial
    longitude."""
    from instruments.deorbit import eci_of_frame

    r, v, _t = eci_of_frame(state, omega_rad_s)
    lat = math.radians(state["lat_deg"])
    x, y = float(r[0]), float(r[1])
    _cl, _sl, n0, n1, n2, e0, e1, d0, d1, d2 = ned_rows_eci(x, y, math.hypot(x, y),
                                                             math.sin(lat), math.cos(lat))
    c_ned_from_eci = (n0, n1, n2, e0, e1, 0.0, d0, d1, d2)
    q = quat_from_C(mat_mul(C_from_quat(tuple(state["quat_body_from_ned"])), c_ned_from_eci))
    rates = [math.radians(state[k]) for k in ("p_deg_s", "q_deg_s", "r_deg_s")]
    return [*map(float, r), *map(float, v), *q, *rates, float(state.get("heat_load_btu_ft2", 0.0))]


def commands_of_frame(ms, state: dict, events_seen=()) -> CommandState:
    """The commands in force at the frame: its alpha, beta and bank commands and guidance mode,
    and a ramp still moving (the frame shows the value, not the target): the mission's last
    command on that axis already applied (timed at or before the frame, or at an event seen),
    when it is a ramp whose target is not reached."""
    rad = math.radians
    cmd = CommandState(rad(state["alpha_cmd_deg"]), rad(state.get("beta_cmd_deg", 0.0)),
                       rad(state["bank_cmd_deg"]), state.get("guidance_mode") or "manual")
    t_s = float(state["t_s"])
    last = {}
    for c in ms.commands:
        due = (c.at_event in events_seen if c.at_event is not None
               else c.at_sim_time_s <= t_s + 1e-9)
        if due and c.kind in ("alpha", "beta", "bank"):
            last[c.kind] = c
    for axis, c in last.items():
        if c.op == "ramp" and abs(cmd.get(axis) - c.value_rad) > 1e-9:
            cmd.ramps[axis] = Ramp(c.value_rad, c.rate_rad_s)
    return cmd


def burn_phase_index(ms) -> int:
    return next(i for i, ph in enumerate(ms.phases) if ph.burn is not None)


def landing(ms, state: dict, *, burn_start_s: float | None = None,
            delta_v_ft_s: float | None = None, events_seen=(), kernel_name: str | None = None):
    """Fly mission `ms` from state frame `state` with its burn starting at `burn_start_s`
    (default: the frame's time; a later time rounds to the frame at or after it) and
    `delta_v_ft_s` (default the mission's; 0: no burn); `events_seen`: the mission's events
    before the frame (they do not fire again); returns the mission's `end` crossing
    (its outputs at the end altitude: lat_deg geodetic, lon_deg, t_s, heading_deg ...) and the
    burn's start time, or raises NotPredictable."""
    from sim_server.mission.core import MissionSimulation, mission_planet

    seen = tuple(events_seen)
    i_burn = burn_phase_index(ms)
    i, frame = int(state.get("phase_index", -1)), int(state["frame"])
    if i < 0 or ms.phases[i].core != "glider":
        raise NotPredictable("the 6-DOF prediction starts in a glider phase")
    phases = list(ms.phases)
    burn = phases[i_burn].burn
    dv = burn.delta_v_ft_s if delta_v_ft_s is None else float(delta_v_ft_s)
    # a frame of the burn phase whose burn_start is not among the events before it is the
    # burn's first frame (the burn has flown no step): "burn now" from there is the mission's
    burned = i > i_burn or "burn_start" in seen
    if burned or dv <= 0.0:
        if i == i_burn and state.get("burn_active"):
            raise NotPredictable("mid-burn: the frame does not say how much of it has flown")
        start_phase, t_burn = i, math.nan
        if i == i_burn:
            phases[i] = replace(phases[i], burn=None)
    else:
        phases[i_burn] = replace(phases[i_burn], burn=replace(burn, delta_v_ft_s=dv))
        t_frame = float(state["t_s"])
        f_burn = frame if burn_start_s is None else max(
            frame, math.ceil(burn_start_s / ms.dt_s - 1e-9))
        t_burn = f_burn * ms.dt_s
        coast = i_burn - 1
        if f_burn == frame:
            start_phase = i_burn
        elif i in (coast, i_burn) and coast >= 0 and phases[coast].core == "glider" \
                and phases[coast].atmosphere == "vacuum":
            # the coast before the burn flies on (from the burn phase's first frame too: its
            # burn has flown no step) and ends at the burn's start, to the frame
            start_phase = coast
            phases[coast] = replace(phases[coast], end_event="time", end_time_s=t_burn)
        else:
            raise NotPredictable(f"a later burn from a frame at {t_frame:g} s needs the coast "
                                 "phase before the burn")
    sim = MissionSimulation(replace(ms, phases=tuple(phases)), kernel_name=kernel_name)
    omega = mission_planet(ms).rotation_rate_rad_s
    sim.start_in_phase(start_phase, glider_state_of_frame(state, omega), frame,
                       commands_of_frame(ms, state, seen), fired=seen)
    while not sim.ended:
        sim.step_frames(1 << 30)
    end = sim.events[-1]
    if sim.end_reason != "altitude_below":
        raise NotPredictable(f"the flight ended by {sim.end_reason}, not at the end altitude")
    return end.data["crossing"], t_burn
