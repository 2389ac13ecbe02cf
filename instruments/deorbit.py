"""The de-orbit planner: where a retro-burn lands the glider, and when to burn to land nearest a
target (docs/panel.md, "De-orbit planner").

From an orbital state (ECI position and inertial velocity at sim time t; the ECI frame
coincides with the earth-fixed frame at t = 0, as the production glider's) the point mass of
instruments.predictor coasts, burns (the delta-V along minus the inertial velocity, over
delta_v / acceleration seconds from the burn's start; the RK4 steps land on its start and end)
and flies the re-entry with its commands and schedule (e.g. the entry attitude at the burn's
end, gamma_hold at the first altitude minimum) to the end altitude, all in the point-mass
kernel (sim_server/kernel/point_mass.py), on the model's planet (a sphere, or a mission's
ellipsoid with J2: docs/model/missions.md 7).

`landing` is "burn at t_burn"; `best_burn_time` scans burn times over a window in one batch and
refines the nearest by golden-section search on the miss distance.

For a live mission (the panel's map), `MissionPlanner.from_mission` reads a mission file's
planet, burn and entry commands once; then, from any state frame of a coast phase,
`landing_if_burn_now` is the landing point of that burn started at the frame's time and
`burn_for_target` the burn start time (and the delta-V it assumes) that lands nearest a target.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from instruments import geo
from instruments.models import FlightModel
from instruments.predictor import NMI_FT, Prediction, StartState, propagate


@dataclass(frozen=True)
class Plan:
    burn_start_s: float          # sim time
    lat_rad: float               # predicted landing (the end-altitude crossing)
    lon_rad: float
    miss_nmi: float              # from the target (nan without one)
    prediction: Prediction
    delta_v_ft_s: float = math.nan   # the burn's delta-V (MissionPlanner fills it in)
    t_land_s: float = math.nan       # sim time of the predicted landing (MissionPlanner)


def _start(model: FlightModel, r_eci_ft, v_eci_ft_s, t_s: float):
    """The kernel's start vectors: ECI turned into the earth-fixed axes of time t_s."""
    a = -model.omega_rad_s * t_s
    c, s = math.cos(a), math.sin(a)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return rot @ np.asarray(r_eci_ft, float), rot @ np.asarray(v_eci_ft_s, float)


def landings(model: FlightModel, r_eci_ft, v_eci_ft_s, t_s: float, burn_starts_s,
             delta_v_ft_s: float, accel_ft_s2: float, *, alpha_rad: float, bank_rad: float = 0.0,
             schedule=(), end_alt_ft: float = 100_000.0, dt_s: float = 5.0,
             t_max_s: float = 20_000.0, events_seen=(), guidance_mode: str = "manual",
             dt_vacuum_s: float = 0.0, record_every: int = 1,
             kernel_name: str | None = None) -> Prediction:
    """One trajectory per burn start time (sim times >= t_s), in one batch; a command of the
    schedule at event `burn_end` waits for each trajectory's own burn to end."""
    starts_s = np.atleast_1d(np.asarray(burn_starts_s, float))
    n = starts_s.size
    pos, vel = _start(model, r_eci_ft, v_eci_ft_s, t_s)
    st = StartState(t_s, 0.0, 0.0, 0.0, (0.0, 0.0, 0.0), alpha_rad, 0.0, bank_rad)
    return propagate(model, st, np.full(n, alpha_rad), np.full(n, bank_rad),
                     starts=(np.repeat(pos[:, None], n, 1), np.repeat(vel[:, None], n, 1)),
                     schedule=schedule, end_alt_ft=end_alt_ft, dt_s=dt_s, t_max_s=t_max_s,
                     events_seen=events_seen, guidance_mode=guidance_mode,
                     dt_vacuum_s=dt_vacuum_s, record_every=record_every, burns=(starts_s, np.full(n, float(delta_v_ft_s))),
                     burn_accel_ft_s2=accel_ft_s2, kernel_name=kernel_name)


def landing(model: FlightModel, r_eci_ft, v_eci_ft_s, t_s: float, burn_start_s: float,
            delta_v_ft_s: float, accel_ft_s2: float, target=None, **kw) -> Plan:
    """The predicted landing point for a burn starting at sim time `burn_start_s` (`t_s`:
    burn now); `target` (lat, lon rad) gives the miss distance."""
    p = landings(model, r_eci_ft, v_eci_ft_s, t_s, [burn_start_s], delta_v_ft_s, accel_ft_s2,
                 **kw)
    return _plan(model, p, 0, burn_start_s, target)


def _plan(model, p: Prediction, i: int, t_burn: float, target) -> Plan:
    lat, lon = float(p.lat_end_rad[i]), float(p.lon_end_rad[i])
    miss = math.nan
    if target is not None and p.reason[i] == 1:
        miss = float(geo.central_angle(target[0], target[1], lat, lon)) * model.radius_ft / NMI_FT
    return Plan(t_burn, lat, lon, miss, p.subset(slice(i, i + 1)))


def best_burn_time(model: FlightModel, r_eci_ft, v_eci_ft_s, t_s: float, target,
                   delta_v_ft_s: float, accel_ft_s2: float, *, window_s: float | None = None,
                   scan_step_s: float = 30.0, tol_s: float = 0.5, **kw) -> Plan:
    """The burn start time in [t_s, t_s + window_s] (default one orbital period) whose landing
    is nearest `target` (lat, lon rad): a scan every `scan_step_s`, then golden-section search
    between the best scan point's neighbours to `tol_s`."""
    if window_s is None:
        r = float(np.linalg.norm(r_eci_ft))
        v2 = float(np.dot(v_eci_ft_s, v_eci_ft_s))
        a = 1.0 / (2.0 / r - v2 / model.mu_ft3_s2)             # vis-viva
        window_s = 2.0 * math.pi * math.sqrt(a ** 3 / model.mu_ft3_s2) if a > 0 else 6_000.0
    grid = t_s + np.arange(0.0, window_s + 1e-9, scan_step_s)
    p = landings(model, r_eci_ft, v_eci_ft_s, t_s, grid, delta_v_ft_s, accel_ft_s2, **kw)
    miss = np.where(p.reason == 1, geo.central_angle(target[0], target[1], p.lat_end_rad,
                                                     p.lon_end_rad), np.inf)
    j = int(np.argmin(miss))
    lo, hi = grid[max(j - 1, 0)], grid[min(j + 1, len(grid) - 1)]

    def f(tb):
        q = landing(model, r_eci_ft, v_eci_ft_s, t_s, tb, delta_v_ft_s, accel_ft_s2, target,
                    **kw)
        return (q.miss_nmi if math.isfinite(q.miss_nmi) else math.inf), q

    g = (math.sqrt(5.0) - 1.0) / 2.0
    c, d = hi - g * (hi - lo), lo + g * (hi - lo)
    fc, fd = f(c), f(d)
    while hi - lo > tol_s:
        if fc[0] < fd[0]:
            hi, d, fd = d, c, fc
            c = hi - g * (hi - lo)
            fc = f(c)
        else:
            lo, c, fc = c, d, fd
            d = lo + g * (hi - lo)
            fd = f(d)
    best = min((fc, fd, (miss[j] * model.radius_ft / NMI_FT, None)), key=lambda x: x[0])
    if best[1] is None:
        return _plan(model, p, j, float(grid[j]), target)
    return best[1]


# ----- the planner for a live mission (the panel's map) --------------------------------------
def eci_of_frame(state: dict, omega_rad_s: float):
    """(ECI position ft, ECI inertial velocity ft/s, sim time s) of a state frame (a server's
    or a session's; sim_server.schema.STATE_FIELDS). The ECI frame coincides with the
    earth-fixed one at sim time 0 and turns at `omega_rad_s`; the earth-relative NED velocity is
    taken at the frame's latitude (geodetic on an ellipsoid, geocentric on a sphere: the
    frame's own), so v_ECI = R_z(omega t) C_ecef_from_ned v_NED + Omega x r_ECI."""
    from sim_server.planet.wgs84 import C_ned_from_ecef

    t_s = float(state["t_s"])
    r = np.asarray(state["pos_eci_ft"], float)
    if state.get("vel_eci_ft_s") is not None:
        return r, np.asarray(state["vel_eci_ft_s"], float), t_s
    c = np.array(C_ned_from_ecef(math.radians(state["lat_deg"]),
                                 math.radians(state["lon_deg"]))).reshape(3, 3)
    v_ecef = c.T @ np.array([state["v_north_ft_s"], state["v_east_ft_s"],
                             state["v_down_ft_s"]], float)
    a = omega_rad_s * t_s
    ca, sa = math.cos(a), math.sin(a)
    v = np.array([ca * v_ecef[0] - sa * v_ecef[1], sa * v_ecef[0] + ca * v_ecef[1], v_ecef[2]])
    return r, v + np.array([-omega_rad_s * r[1], omega_rad_s * r[0], 0.0]), t_s


@dataclass(frozen=True)
class MissionPlanner:
    """The de-orbit planner of one mission (docs/model/missions.md 7): the mission's planet as
    the point mass sees it (altitude and latitude geodetic over the WGS-84 ellipsoid, gravity
    inverse-square), its re-entry glider (the bank rolled by the glider's ideal controller),
    its burn and the commands its pilot gives (the entry attitude at the burn's end, gamma_hold
    at the first altitude minimum), flown by the point-mass kernel for any burn start time.

    Built once from a mission file (`from_mission`); its methods take a live state frame of a
    coast phase (the server's `state` or a session's state record) and return a `Plan` whose
    landing point is geodetic latitude / longitude (rad), as the state frames' lat_deg /
    lon_deg, and whose `t_land_s` is the sim time of the end-altitude crossing."""
    model: FlightModel           # the point mass over the mission's ellipsoid
    delta_v_ft_s: float          # the mission's planned burn
    accel_ft_s2: float
    schedule: tuple = ()         # instruments.predictor.Command: the pilot's commands
    end_alt_ft: float = 100_000.0
    dt_s: float = 0.1            # the point mass's RK4 step (gamma_hold's bank is set per step)
    dt_vacuum_s: float = 1.0     # its step above the air (above 400,000 ft)
    scan_step_s: float = 60.0    # burn_for_target's scan over burn times
    record_every: int = 20       # the predicted track's samples: every 20th step

    @classmethod
    def from_mission(cls, ms) -> "MissionPlanner":
        """From a loaded mission (sim_server.mission.scenario.load)."""
        from sim_server.dynamics.production import controller_gains, glider_planet
        from sim_server.mission.core import glider_phase_scenario

        last = ms.phases[-1]
        g = glider_phase_scenario(ms, last)           # the re-entry phase's glider
        m = g.model
        pl = glider_planet(m)
        burn = next(ph.burn for ph in ms.phases if ph.burn is not None)
        fm = FlightModel(pl.a_ft, pl.mu_ft3_s2, m.g0_ft_s2, pl.omega_rad_s, "inverse_square",
                         m.g_constant_ft_s2, m.atmosphere, g.vehicle, flattening=pl.flattening,
                         bank_gains=controller_gains(g.controller), j2=pl.j2,
                         j2_radius_ft=pl.j_radius_ft)
        return cls(fm, burn.delta_v_ft_s, burn.accel_ft_s2, mission_schedule(ms),
                   float(last.end_alt_ft or 100_000.0))

    def landing_if_burn_now(self, state: dict, delta_v_ft_s: float | None = None,
                            events_seen=()) -> Plan:
        """Where the glider lands (crosses the mission's end altitude) if the burn starts at
        the state frame's time; `delta_v_ft_s` defaults to the mission's burn; `events_seen`
        (e.g. first_altitude_minimum) are not looked for again."""
        r, v, t_s = eci_of_frame(state, self.model.omega_rad_s)
        dv = self._dv(delta_v_ft_s)
        p = landing(self.model, r, v, t_s, t_s, dv, self.accel_ft_s2,
                    **self._kw(state, events_seen))
        return self._done(p, dv)

    def burn_for_target(self, state: dict, target_lat_rad: float, target_lon_rad: float,
                        delta_v_ft_s: float | None = None, *, window_s: float | None = None,
                        events_seen=()) -> Plan:
        """The burn start time (sim time, from the state frame's time over `window_s`, default
        one orbital period) whose landing is nearest the target (geodetic latitude, longitude
        rad), with the delta-V `delta_v_ft_s` (default the mission's burn); `Plan.miss_nmi`
        says how near (the great circle on the sphere of the equatorial radius)."""
        r, v, t_s = eci_of_frame(state, self.model.omega_rad_s)
        dv = self._dv(delta_v_ft_s)
        p = best_burn_time(self.model, r, v, t_s, (target_lat_rad, target_lon_rad), dv,
                           self.accel_ft_s2, window_s=window_s, scan_step_s=self.scan_step_s,
                           **self._kw(state, events_seen))
        return self._done(p, dv)

    # -- internals
    def _dv(self, dv):
        return self.delta_v_ft_s if dv is None else float(dv)

    def _kw(self, state, events_seen):
        """The point mass's commands: those in force in the frame, the mission's still to come
        (the timed ones after the frame's time; events already seen do not fire again)."""
        t_s = float(state["t_s"])
        sched = tuple(c for c in self.schedule
                      if (c.at_s is None and c.at_event not in events_seen)
                      or (c.at_s is not None and c.at_s > t_s + 1e-9))
        return dict(alpha_rad=math.radians(state["alpha_cmd_deg"]),
                    bank_rad=math.radians(state["bank_cmd_deg"]), schedule=sched,
                    end_alt_ft=self.end_alt_ft, dt_s=self.dt_s, dt_vacuum_s=self.dt_vacuum_s,
                    record_every=self.record_every, events_seen=tuple(events_seen),
                    guidance_mode=state.get("guidance_mode") or "manual")

    @staticmethod
    def _done(p: Plan, dv: float) -> Plan:
        from dataclasses import replace

        return replace(p, delta_v_ft_s=dv, t_land_s=float(p.prediction.t_end_s[0]))


def mission_schedule(ms) -> tuple:
    """The mission's commands the point mass flies, as instruments.predictor Commands: the
    attitude commands and the guidance mode, at a sim time, at the burn's end or at the first
    altitude minimum / maximum of the predicted path. Commands at the mission's other events
    (cut-off, entry interface, ...) and aborts are not flown by the planner."""
    from instruments.predictor import Command

    out = []
    for c in ms.commands:
        if c.kind not in ("alpha", "beta", "bank", "mode"):
            continue
        if c.at_event is not None:
            if c.at_event in PLANNED_EVENTS:
                out.append(Command(c.kind, c.op, c.value_rad, c.rate_rad_s, None, c.at_event,
                                   c.mode))
        elif c.at_sim_time_s is not None:
            out.append(Command(c.kind, c.op, c.value_rad, c.rate_rad_s, c.at_sim_time_s,
                               None, c.mode))
    return tuple(out)


PLANNED_EVENTS = ("first_altitude_minimum", "first_altitude_maximum", "burn_end")
