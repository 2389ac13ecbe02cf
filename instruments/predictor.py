"""Fast-time batch prediction: many point-mass trajectories at once, in the compiled kernel.

Fidelity (issue 6 lets the panel choose; this is the choice): a **3-DOF point mass** on the
scenario's rotating spherical earth, with the scenario's gravity (inverse square or constant),
atmosphere and trimmed glider aerodynamics (instruments.models), the atmosphere rotating with
the earth (V_a = V - Omega x r), flown with **alpha, beta and the Euler bank held** at their
commands (the ideal controller's steady state; its 21 s short-period transients are ignored).
The report commands the Euler bank phi while the lift vector turns with the wind-axis bank mu;
with beta = 0, phi = atan2(cos(gamma) sin(mu), cos(alpha) cos(gamma) cos(mu) - sin(alpha)
sin(gamma)), which the kernel's `wind_bank_cos_sin` (and `mu_from_euler_bank` here) inverts, so a
held phi flies the same lift direction as the 6-DOF vehicle holding phi. Integration: classical RK4 at a fixed step (default 5 s, the
report's own step; 0.5 s and 8 s land within 0.1 n.mi. of it) in an inertial frame that
coincides with the earth-fixed frame at the prediction's start; each
trajectory ends at the altitude crossing (interpolated within the step), at ground contact or
after `t_max_s`. Its error against the full 6-DOF model is measured in tests/test_predictor.py
(and quoted in docs/panel.md).

A command schedule (the rest of the scenario's commands: set / step / ramp at a sim time, or
at the first altitude minimum / maximum) is applied at step boundaries, as the core applies
commands at frame boundaries. Guidance mode `gamma_hold` (a `mode` command, or the mode in force
at the start) is flown as the glider's core flies it: at each step's start the glider's law
(sim_server.guidance) sets the bank from the point mass's state.

The stepping is sim_server/kernel/point_mass.py: one plain-Python source, run by CPython (the
reference) or compiled by numba (the default, the same bits; docs/kernel.md), whichever kernel
the process selected (`sim_server.kernel.active()`, or `kernel_name`). This module turns start
states, commands and the schedule into its flat vectors and its results into a `Prediction`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from instruments.models import FlightModel
from sim_server import kernel
from sim_server.commands import AXES
from sim_server.dynamics.production import atmosphere_code
from sim_server.kernel import point_mass

NMI_FT = 6076.1


@dataclass(frozen=True)
class StartState:
    """Where a prediction starts: position, earth-relative velocity and the commands in force."""
    t_s: float
    lat_rad: float
    lon_rad: float               # earth-fixed
    alt_ft: float
    v_ned_ft_s: tuple[float, float, float]   # earth-relative
    alpha_cmd_rad: float
    beta_cmd_rad: float
    bank_cmd_rad: float

    @classmethod
    def from_frame(cls, s: dict) -> "StartState":
        """From a state frame (sim_server.schema.STATE_FIELDS) or a session state record."""
        r = math.radians
        return cls(float(s["t_s"]), r(s["lat_deg"]), r(s["lon_deg"]), float(s["alt_ft"]),
                   (float(s["v_north_ft_s"]), float(s["v_east_ft_s"]), float(s["v_down_ft_s"])),
                   r(s["alpha_cmd_deg"]), r(s["beta_cmd_deg"]), r(s["bank_cmd_deg"]))


@dataclass(frozen=True)
class Command:
    """One scheduled command (radians): at a sim time, or at an event of the predicted path."""
    kind: str                    # alpha | beta | bank | mode
    op: str = "set"              # set | step | ramp
    value_rad: float = 0.0
    rate_rad_s: float = 0.0
    at_s: float | None = None
    at_event: str | None = None  # first_altitude_minimum | first_altitude_maximum | burn_end
    mode: str = ""               # kind mode: manual | gamma_hold


def schedule_after(scenario, t_s: float, events_seen=()) -> list[Command]:
    """The scenario's commands still to come after sim time t_s (those due at t_s are already
    in force in the state frame at t_s), and the event-relative ones whose event has not been
    seen yet."""
    out = []
    for c in scenario.commands:
        if c.kind not in AXES:
            continue
        if c.at_event is not None:
            if c.at_event not in events_seen:
                out.append(Command(c.kind, c.op, c.value_rad, c.rate_rad_s, None, c.at_event))
        elif c.at_sim_time_s is not None and c.at_sim_time_s > t_s + 1e-9:
            out.append(Command(c.kind, c.op, c.value_rad, c.rate_rad_s, c.at_sim_time_s))
    out.sort(key=lambda c: (c.at_s if c.at_s is not None else math.inf))
    return out


@dataclass
class Prediction:
    """End points and histories of a batch (arrays over the batch, N trajectories)."""
    t0_s: float
    lat0_rad: float
    lon0_rad: float
    alpha_rad: np.ndarray            # the held commands each trajectory started with
    bank_rad: np.ndarray
    t_end_s: np.ndarray
    lat_end_rad: np.ndarray
    lon_end_rad: np.ndarray
    v_end_ft_s: np.ndarray
    gamma_end_rad: np.ndarray
    alt_end_ft: np.ndarray
    reason: np.ndarray               # 0 running, 1 altitude, 2 ground, 3 time, 4 pull-out
    peak_heat: np.ndarray
    peak_qbar: np.ndarray
    peak_load_g: np.ndarray
    hist_t: np.ndarray = field(default_factory=lambda: np.zeros(0))     # (K,)
    hist_alt: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))  # (K, N), NaN after the end
    hist_v: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    hist_lat: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    hist_lon: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    steps: int = 0

    @property
    def n(self) -> int:
        return self.t_end_s.shape[0]

    def track(self, i: int):
        """(t, alt, v, lat, lon) of trajectory i up to its end (the end point appended)."""
        ok = ~np.isnan(self.hist_alt[:, i])
        t = np.append(self.hist_t[ok], self.t_end_s[i])
        return (t, np.append(self.hist_alt[ok, i], self.alt_end_ft[i]),
                np.append(self.hist_v[ok, i], self.v_end_ft_s[i]),
                np.append(self.hist_lat[ok, i], self.lat_end_rad[i]),
                np.append(self.hist_lon[ok, i], self.lon_end_rad[i]))

    def subset(self, sel) -> "Prediction":
        """The trajectories `sel` (a slice or index array) of the batch."""
        return Prediction(self.t0_s, self.lat0_rad, self.lon0_rad, self.alpha_rad[sel],
                          self.bank_rad[sel], self.t_end_s[sel], self.lat_end_rad[sel],
                          self.lon_end_rad[sel], self.v_end_ft_s[sel], self.gamma_end_rad[sel],
                          self.alt_end_ft[sel], self.reason[sel], self.peak_heat[sel],
                          self.peak_qbar[sel], self.peak_load_g[sel], self.hist_t,
                          self.hist_alt[:, sel], self.hist_v[:, sel], self.hist_lat[:, sel],
                          self.hist_lon[:, sel], self.steps)

    def range_nmi(self, radius_ft: float) -> np.ndarray:
        """Great-circle range from the prediction's start point to each end point."""
        from instruments.geo import central_angle
        return central_angle(self.lat0_rad, self.lon0_rad, self.lat_end_rad,
                             self.lon_end_rad) * radius_ft / NMI_FT


def mu_from_euler_bank(phi, alpha, gamma):
    """Wind-axis bank mu, rad, for Euler bank phi (the kernel's wind_bank_cos_sin); floats or
    arrays."""
    def one(p, a, g):
        cm, sm = point_mass.wind_bank_cos_sin(math.cos(g), math.sin(g), math.cos(a), math.sin(a),
                                              math.cos(p), math.sin(p))
        return math.atan2(sm, cm)
    return np.vectorize(one, otypes=[float])(phi, alpha, gamma)


def start_vectors(model: FlightModel, s: StartState):
    """Inertial position and velocity (frame = earth-fixed at the start) of a start state."""
    r = model.radius_ft + s.alt_ft
    cl, sl, co, so = math.cos(s.lat_rad), math.sin(s.lat_rad), math.cos(s.lon_rad), math.sin(s.lon_rad)
    pos = np.array([r * cl * co, r * cl * so, r * sl])
    n = np.array([-sl * co, -sl * so, cl])
    e = np.array([-so, co, 0.0])
    d = np.array([-cl * co, -cl * so, -sl])
    vn, ve, vd = s.v_ned_ft_s
    vel = vn * n + ve * e + vd * d
    om = model.omega_rad_s
    vel = vel + np.array([-om * pos[1], om * pos[0], 0.0])
    return pos, vel


def kernel_params(model: FlightModel) -> list:
    """The planet-and-vehicle part of the kernel's parameter vector (point_mass.PM_*)."""
    v = model.vehicle
    prm = [0.0] * point_mass.N_PM
    prm[point_mass.PM_OMEGA] = model.omega_rad_s
    prm[point_mass.PM_MU] = model.mu_ft3_s2
    prm[point_mass.PM_RADIUS] = model.radius_ft
    prm[point_mass.PM_CONST_GRAVITY] = 1.0 if model.gravity == "constant" else 0.0
    prm[point_mass.PM_G_CONST] = model.g_constant_ft_s2
    prm[point_mass.PM_ATM] = float(atmosphere_code(model.atmosphere))
    prm[point_mass.PM_AERO_SCALE] = model.aero_scale
    (prm[point_mass.PM_CX], prm[point_mass.PM_CZ0], prm[point_mass.PM_CZ1],
     prm[point_mass.PM_CZ1M], prm[point_mass.PM_CZ2],
     prm[point_mass.PM_CZ2M]) = v.aero_coefficients()     # with the scenario's cx/cz scales
    prm[point_mass.PM_MACH_FLOOR] = v.mach_floor
    prm[point_mass.PM_HEAT_K] = v.heating_k / math.sqrt(v.nose_radius_ft)
    prm[point_mass.PM_WING_LOADING] = v.wing_loading_psf
    prm[point_mass.PM_G0] = model.g0_ft_s2
    prm[point_mass.PM_FLATTENING] = model.flattening
    prm[point_mass.PM_BANK_K_ANG], prm[point_mass.PM_BANK_K_RATE] = model.bank_gains
    prm[point_mass.PM_J2], prm[point_mass.PM_J2_A] = model.j2, model.j2_radius_ft
    return prm


_OPS = {"set": point_mass.OP_SET, "step": point_mass.OP_STEP, "ramp": point_mass.OP_RAMP}
_EVENTS = {"first_altitude_minimum": point_mass.EVENT_MIN,
           "first_altitude_maximum": point_mass.EVENT_MAX, "burn_end": point_mass.EVENT_BURN_END}
_MODES = {"manual": point_mass.MODE_MANUAL, "gamma_hold": point_mass.MODE_GAMMA_HOLD}


def _schedule_vector(schedule):
    """(flat S_* vector, timed count, event count): the timed commands first in time order."""
    timed = sorted([c for c in schedule if c.at_s is not None], key=lambda c: c.at_s)
    by_event = [c for c in schedule if c.at_event is not None]
    out = []
    for c in timed + by_event:
        if c.kind == "mode":
            axis, value = float(point_mass.AXIS_MODE), _MODES[c.mode]
        else:
            axis, value = float(AXES.index(c.kind)), float(c.value_rad)
        out += [axis, _OPS[c.op], value, float(c.rate_rad_s),
                float(c.at_s) if c.at_s is not None else math.nan,
                _EVENTS[c.at_event] if c.at_event is not None else 0.0]
    return out, len(timed), len(by_event)


def _kernel_fn(name: str):
    if name == "numba":
        return kernel.compile(point_mass.fly_batch)
    return point_mass.fly_batch


def propagate(model: FlightModel, start: StartState, alpha_rad, bank_rad, beta_rad=None, *,
              schedule=(), events_seen=(), end_alt_ft: float = 100_000.0, dt_s: float = 5.0,
              t_max_s: float = 8_000.0, record_every: int = 1, stop_on_pullout: bool = False,
              starts=None, schedule_mask=None, burns=None, burn_accel_ft_s2: float = 0.0,
              guidance_mode: str = "manual", dt_vacuum_s: float = 0.0,
              kernel_name: str | None = None) -> Prediction:
    """Fly N trajectories from `start` (or from per-trajectory `starts` = (pos (3,N), vel (3,N))
    in the start's frame), each holding its alpha / beta / Euler bank, to `end_alt_ft`, in the
    kernel sim_server.kernel.point_mass (`kernel_name` python or numba; default the process's
    kernel, sim_server.kernel.active()).

    `stop_on_pullout` ends a trajectory when its flight-path angle, having been negative,
    comes back to zero (used for the recovery ceiling). `schedule_mask` (bool per trajectory)
    says which trajectories follow the schedule (default: all); the others hold their commands.
    `burns` = (start sim times s (N,), delta-Vs ft/s (N,)): a retro-burn per trajectory along
    minus the inertial velocity at `burn_accel_ft_s2` (instruments.deorbit); a command at event
    `burn_end` waits for each trajectory's own burn to end. `guidance_mode` is the mode in force
    at the start (gamma_hold: the bank from the glider's law, for every trajectory).
    `dt_vacuum_s` (> dt_s) is the step above point_mass.VACUUM_ALT_FT, where the air does
    nothing (a de-orbit coast); 0: dt_s everywhere."""
    alpha = np.array(alpha_rad, dtype=float).ravel()
    bank = np.array(bank_rad, dtype=float).ravel()
    n = max(alpha.size, bank.size)
    alpha = np.broadcast_to(alpha, (n,)).copy()
    bank = np.broadcast_to(bank, (n,)).copy()
    beta = np.zeros(n) if beta_rad is None else np.broadcast_to(
        np.array(beta_rad, dtype=float).ravel(), (n,)).copy()
    if starts is None:
        pos, vel = start_vectors(model, start)
        y = np.repeat(np.concatenate([pos, vel])[:, None], n, axis=1)
    else:
        y = np.concatenate([np.asarray(starts[0], float), np.asarray(starts[1], float)])
    follows = np.ones(n) if schedule_mask is None else np.asarray(schedule_mask, bool).astype(float)
    burn = np.zeros((n, point_mass.B_LEN))
    if burns is not None:
        burn[:, point_mass.B_START] = np.asarray(burns[0], float) - start.t_s
        burn[:, point_mass.B_DV] = burns[1]
    burns_v = burn.ravel()
    sched, n_timed, n_event = _schedule_vector(schedule)
    prm = kernel_params(model)
    prm[point_mass.PM_T0] = start.t_s
    prm[point_mass.PM_END_ALT] = end_alt_ft
    prm[point_mass.PM_DT] = dt_s
    prm[point_mass.PM_T_MAX] = t_max_s
    prm[point_mass.PM_RECORD_EVERY] = float(record_every)
    prm[point_mass.PM_STOP_ON_PULLOUT] = 1.0 if stop_on_pullout else 0.0
    prm[point_mass.PM_N_TIMED], prm[point_mass.PM_N_EVENT] = float(n_timed), float(n_event)
    prm[point_mass.PM_FOUND_MIN] = 1.0 if "first_altitude_minimum" in events_seen else 0.0
    prm[point_mass.PM_FOUND_MAX] = 1.0 if "first_altitude_maximum" in events_seen else 0.0
    prm[point_mass.PM_BURN_ACCEL] = burn_accel_ft_s2
    prm[point_mass.PM_MODE] = _MODES[guidance_mode]
    prm[point_mass.PM_DT_VACUUM] = dt_vacuum_s
    # steps: at most one per dt_s of t_max_s plus one more per timed command (a shortened step)
    rows = (int(math.ceil(t_max_s / dt_s)) + n_timed + 1) // record_every + 1
    ys = y.T.ravel()
    cmds = np.column_stack([alpha, beta, bank]).ravel()
    name = kernel_name or kernel.active()
    fn = _kernel_fn(name)
    if name == "numba":
        ends = np.full(n * point_mass.E_LEN, np.nan)
        hist = np.full(n * rows * point_mass.H_LEN, np.nan)
        steps = fn(ys, cmds, follows, burns_v, np.array(sched + [0.0]), np.array(prm), ends, hist,
                   rows)
    else:
        ends = [math.nan] * (n * point_mass.E_LEN)
        hist = [math.nan] * (n * rows * point_mass.H_LEN)
        steps = fn(ys.tolist(), cmds.tolist(), follows.tolist(), burns_v.tolist(), sched, prm,
                   ends, hist, rows)
        ends, hist = np.array(ends), np.array(hist)
    e = ends.reshape(n, point_mass.E_LEN).T
    hh = hist.reshape(n, rows, point_mass.H_LEN)
    # the batch's time grid is common (a timed command shortens every trajectory's step alike):
    # the rows any trajectory flew
    flown = ~np.isnan(hh[:, :, 0])
    k_rows = int(flown.any(axis=0).nonzero()[0].max()) + 1 if flown.any() else 0
    i_long = int(np.argmax(flown.sum(axis=1))) if n else 0
    ht = hh[i_long, :k_rows, 0].copy()
    hist_of = lambda j: hh[:, :k_rows, j].T.copy()       # noqa: E731  (K, N)
    return Prediction(start.t_s, start.lat_rad, start.lon_rad, alpha, bank, e[point_mass.E_T],
                      e[point_mass.E_LAT], e[point_mass.E_LON], e[point_mass.E_V],
                      e[point_mass.E_GAMMA], e[point_mass.E_ALT],
                      e[point_mass.E_REASON].astype(np.int8), e[point_mass.E_PEAK_HEAT],
                      e[point_mass.E_PEAK_QBAR], e[point_mass.E_PEAK_LOAD], ht,
                      hist_of(1), hist_of(2), hist_of(3), hist_of(4), int(steps))


def predict_landing(model: FlightModel, scenario, start: StartState, events_seen=(), *,
                    end_alt_ft: float | None = None, dt_s: float = 5.0) -> Prediction:
    """The predicted landing point: the commands in force and the rest of the schedule."""
    if end_alt_ft is None:
        end_alt_ft = end_altitude(scenario)
    return propagate(model, start, start.alpha_cmd_rad, start.bank_cmd_rad, start.beta_cmd_rad,
                     schedule=schedule_after(scenario, start.t_s, events_seen),
                     events_seen=events_seen, end_alt_ft=end_alt_ft, dt_s=dt_s)


def end_altitude(scenario) -> float:
    a = scenario.stop.altitude_below_ft
    return 100_000.0 if a is None else float(a)
