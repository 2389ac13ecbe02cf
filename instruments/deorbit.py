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
Where it can, MissionPlanner predicts with the mission's own 6-DOF core in fast time
(instruments/deorbit_core.py): the point mass cannot fly the glider's roll into gamma_hold at
the bottom of the skip, and missed mission01's landing by 17.6 % of the entry range; the point
mass stays the quick scan of burn times, whose best the 6-DOF refines. Each Plan names its model.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from instruments import geo
from instruments.models import FlightModel
from instruments.predictor import NMI_FT, Prediction, StartState, propagate


# burn_for_target's burn-time step for the point mass's tangent of the landing's curve
SLOPE_STEP_S = 10.0
# the planner's two models, as the panel names them
POINT_MASS = "point mass"
SIX_DOF = "6-DOF"


@dataclass(frozen=True)
class Plan:
    burn_start_s: float          # sim time
    lat_rad: float               # predicted landing (the end-altitude crossing)
    lon_rad: float
    miss_nmi: float              # from the target (nan without one)
    prediction: Prediction | None    # the point mass's batch (None: the 6-DOF's)
    delta_v_ft_s: float = math.nan   # the burn's delta-V (MissionPlanner fills it in)
    t_land_s: float = math.nan       # sim time of the predicted landing (MissionPlanner)
    model: str = POINT_MASS          # which model predicted: POINT_MASS or SIX_DOF

    @property
    def landed(self) -> bool:
        """The prediction reached the end altitude (the 6-DOF's always does: it raises
        otherwise)."""
        if self.prediction is None:
            return math.isfinite(self.lat_rad)
        return bool(self.prediction.reason[0] == 1)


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
    """The de-orbit planner of one mission (docs/model/missions.md 7). Built once from a
    mission file (`from_mission`); its methods take a live state frame of a coast phase (the
    server's `state` or a session's state record) and return a `Plan` whose landing point is
    geodetic latitude / longitude (rad), as the state frames' lat_deg / lon_deg, whose
    `t_land_s` is the sim time of the end-altitude crossing and whose `model` says which model
    predicted it:

    - SIX_DOF: the mission's own core (instruments/deorbit_core.py) placed at the frame's state
      and flown in fast time with the mission's burn, commands and events (gamma_hold at the
      first altitude minimum included), when `six_dof` and the frame is in a glider phase
      before the burn or after it;
    - POINT_MASS otherwise (the boost, mid-burn, or `six_dof` False): the point mass of the
      mission's planet (altitude and latitude geodetic over the WGS-84 ellipsoid, J2) with its
      re-entry glider's roll model, the burn and the pilot's commands. It is also the quick
      scan of burn times in `burn_for_target`, whose answer the 6-DOF then refines."""
    model: FlightModel           # the point mass over the mission's ellipsoid
    delta_v_ft_s: float          # the mission's planned burn
    accel_ft_s2: float
    schedule: tuple = ()         # instruments.predictor.Command: the pilot's commands
    end_alt_ft: float = 100_000.0
    dt_s: float = 0.1            # the point mass's RK4 step (gamma_hold's bank is set per step)
    dt_vacuum_s: float = 1.0     # its step above the air (above 400,000 ft)
    scan_step_s: float = 60.0    # burn_for_target's scan over burn times
    record_every: int = 20       # the predicted track's samples: every 20th step
    mission: object = field(default=None, compare=False, repr=False)  # MissionScenario
    six_dof: bool = True         # predict with the mission's core where it can
    refine_tol_nmi: float = 0.5  # the 6-DOF refinement's miss goal
    refine_max_flights: int = 5  # its 6-DOF flights at most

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
                   float(last.end_alt_ft or 100_000.0), mission=ms)

    def landing_if_burn_now(self, state: dict, delta_v_ft_s: float | None = None,
                            events_seen=()) -> Plan:
        """Where the glider lands (crosses the mission's end altitude) if the burn starts at
        the state frame's time; `delta_v_ft_s` defaults to the mission's burn (0: no burn, the
        orbit as flown); `events_seen`: the mission's events before the frame (e.g.
        first_altitude_minimum), not looked for again."""
        dv = self._dv(delta_v_ft_s)
        six = self._six_dof(state, None, dv, events_seen)
        if six is not None:
            return six
        r, v, t_s = eci_of_frame(state, self.model.omega_rad_s)
        p = landing(self.model, r, v, t_s, t_s, dv, self.accel_ft_s2,
                    **self._kw(state, events_seen))
        return self._done(p, dv)

    def burn_for_target(self, state: dict, target_lat_rad: float, target_lon_rad: float,
                        delta_v_ft_s: float | None = None, *, window_s: float | None = None,
                        events_seen=()) -> Plan:
        """The burn start time (sim time, from the state frame's time over `window_s`, default
        one orbital period) whose landing is nearest the target (geodetic latitude, longitude
        rad), with the delta-V `delta_v_ft_s` (default the mission's burn); `Plan.miss_nmi`
        says how near (the great circle on the sphere of the equatorial radius). The point
        mass scans the window; the 6-DOF (where it can fly) then moves the burn time by
        Gauss-Newton steps on its own landing's offset from the target (the first tangent of
        the landing's curve the point mass's, then the secant of two 6-DOF landings), at most
        `refine_max_flights` flights, to `refine_tol_nmi`."""
        r, v, t_s = eci_of_frame(state, self.model.omega_rad_s)
        dv = self._dv(delta_v_ft_s)
        target = (target_lat_rad, target_lon_rad)
        kw = self._kw(state, events_seen)
        p = self._done(best_burn_time(self.model, r, v, t_s, target, dv, self.accel_ft_s2,
                                      window_s=window_s, scan_step_s=self.scan_step_s, **kw), dv)
        if not p.landed:
            return p
        first = self._six_dof(state, p.burn_start_s, dv, events_seen, target)
        if first is None:
            return p
        # Gauss-Newton in one unknown on the landing point's offset from the target (x east,
        # y north): the landing moves along a curve as the burn time changes (not only along
        # the track: on an eccentric orbit a later burn enters steeper), its first tangent the
        # point mass's, then the secant of the last two 6-DOF landings
        pm_later = landing(self.model, r, v, t_s, p.burn_start_s + SLOPE_STEP_S, dv,
                           self.accel_ft_s2, **kw)
        if not pm_later.landed:
            return first
        tangent = (_offset(pm_later, target) - _offset(p, target)) / SLOPE_STEP_S
        flights = [first]
        while len(flights) < self.refine_max_flights:
            q = flights[-1]
            if q.miss_nmi <= self.refine_tol_nmi:
                break
            if len(flights) > 1:
                q0 = flights[-2]
                if q.burn_start_s != q0.burn_start_s:
                    tangent = (_offset(q, target) - _offset(q0, target)) \
                        / (q.burn_start_s - q0.burn_start_s)
            tt = float(tangent @ tangent)
            if tt == 0.0:
                break
            t_next = q.burn_start_s - float(_offset(q, target) @ tangent) / tt
            if abs(t_next - q.burn_start_s) < 0.5 * self.mission.dt_s or t_next < t_s:
                break
            nxt = self._six_dof(state, t_next, dv, events_seen, target)
            if nxt is None:
                break
            flights.append(nxt)
        return min(flights, key=lambda q: q.miss_nmi)

    # -- internals
    def _dv(self, dv):
        return self.delta_v_ft_s if dv is None else float(dv)

    def _six_dof(self, state, burn_start_s, dv, events_seen, target=None) -> Plan | None:
        """The 6-DOF landing (None where it cannot start: the caller uses the point mass)."""
        from instruments import deorbit_core

        if not self.six_dof or self.mission is None:
            return None
        try:
            end, t_burn = deorbit_core.landing(self.mission, state, burn_start_s=burn_start_s,
                                               delta_v_ft_s=dv, events_seen=events_seen)
        except deorbit_core.NotPredictable:
            return None
        lat, lon = math.radians(end["lat_deg"]), math.radians(end["lon_deg"])
        miss = math.nan
        if target is not None:
            miss = float(geo.central_angle(target[0], target[1], lat, lon)) \
                * self.model.radius_ft / NMI_FT
        return Plan(t_burn, lat, lon, miss, None, dv, float(end["t_s"]), SIX_DOF)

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
        return replace(p, delta_v_ft_s=dv, t_land_s=float(p.prediction.t_end_s[0]))


def _offset(plan: Plan, target) -> np.ndarray:
    """The landing's offset from the target (x east, y north, rad; azimuthal-equidistant)."""
    return np.array(geo.local_xy(target[0], target[1], plan.lat_rad, plan.lon_rad), float)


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
