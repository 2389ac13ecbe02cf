"""Fast-time batch prediction: many point-mass trajectories at once, numpy arrays over the batch.

Fidelity (issue 6 lets the panel choose; this is the choice): a **3-DOF point mass** on the
scenario's rotating spherical earth, with the scenario's gravity (inverse square or constant),
atmosphere and trimmed glider aerodynamics (instruments.models), the atmosphere rotating with
the earth (V_a = V - Omega x r), flown with **alpha, beta and the Euler bank held** at their
commands (the ideal controller's steady state; its 21 s short-period transients are ignored).
The report commands the Euler bank phi while the lift vector turns with the wind-axis bank mu;
with beta = 0, phi = atan2(cos(gamma) sin(mu), cos(alpha) cos(gamma) cos(mu) - sin(alpha)
sin(gamma)), which `mu_from_euler_bank` inverts, so a held phi flies the same lift direction
as the 6-DOF vehicle holding phi. Integration: classical RK4 at a fixed step (default 5 s, the
report's own step; 0.5 s and 8 s land within 0.1 n.mi. of it) in an inertial frame that
coincides with the earth-fixed frame at the prediction's start; each
trajectory ends at the altitude crossing (interpolated within the step), at ground contact or
after `t_max_s`. Its error against the full 6-DOF model is measured in tests/test_predictor.py
(and quoted in docs/panel.md).

A command schedule (the rest of the scenario's commands: set / step / ramp at a sim time, or
at the first altitude minimum / maximum) is applied at step boundaries, as the core applies
commands at frame boundaries. Guidance mode `gamma_hold` is not modelled: the bank in force is
held.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from instruments.models import FlightModel

NMI_FT = 6076.1
_RANGES = {"alpha": (math.radians(-10.0), math.radians(50.0)),
           "beta": (math.radians(-20.0), math.radians(20.0))}
AXES = ("alpha", "beta", "bank")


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
    kind: str                    # alpha | beta | bank
    op: str = "set"              # set | step | ramp
    value_rad: float = 0.0
    rate_rad_s: float = 0.0
    at_s: float | None = None
    at_event: str | None = None  # first_altitude_minimum | first_altitude_maximum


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


def wind_bank_cos_sin(cos_gamma, sin_gamma, cos_alpha, sin_alpha, cos_phi, sin_phi):
    """(cos mu, sin mu) of the wind-axis bank mu that gives Euler bank phi at angle of attack
    alpha (beta = 0) and air-relative flight-path angle gamma (derivation in the module
    docstring). The one home of that inversion: the batch derivative calls it with the sines
    and cosines it has; element-wise arithmetic only, so it takes floats or arrays (and
    compiles under numba)."""
    a = cos_gamma * cos_phi
    b = cos_alpha * cos_gamma * sin_phi
    rr = np.maximum(np.sqrt(a * a + b * b), 1e-12)
    s_e = np.minimum(np.maximum(-sin_alpha * sin_gamma * sin_phi / rr, -1.0), 1.0)
    c_e = np.sqrt(1.0 - s_e * s_e)
    cd, sd = a / rr, b / rr
    return cd * c_e - sd * s_e, sd * c_e + cd * s_e


def mu_from_euler_bank(phi, alpha, gamma):
    """Wind-axis bank mu, rad, for Euler bank phi (see wind_bank_cos_sin)."""
    cm, sm = wind_bank_cos_sin(np.cos(gamma), np.sin(gamma), np.cos(alpha), np.sin(alpha),
                               np.cos(phi), np.sin(phi))
    return np.arctan2(sm, cm)


def _wrap_pi(a):
    return (a + np.pi) % (2.0 * np.pi) - np.pi


class _Derivative:
    """dy/dt of the batch; `trig` holds cos/sin of the held alpha, beta and Euler bank."""

    def __init__(self, model: FlightModel):
        self.m = model
        self.om = model.omega_rad_s
        self.k = model.aero_scale
        self.const_g = model.gravity == "constant"
        v = model.vehicle
        self.cx, self.cz0, self.cz1, self.cz1m = v.cx, v.cz0, v.cz1, v.cz1m
        self.cz2, self.cz2m, self.mfloor = v.cz2, v.cz2m, v.mach_floor

    @staticmethod
    def trig(alpha, beta, phi):
        return (alpha, np.abs(alpha), np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta),
                np.cos(phi), np.sin(phi))

    def __call__(self, y, trig, extras=False):
        x, yy, z, vx, vy, vz = y
        alpha, aabs, ca, sa, cb, sb, cp, sp = trig
        m, om = self.m, self.om
        r2 = x * x + yy * yy + z * z
        r = np.sqrt(r2)
        ux, uy, uz = x / r, yy / r, z / r                     # local up
        vax, vay, vaz = vx + om * yy, vy - om * x, vz         # V_a = V - Omega x r
        v = np.sqrt(vax * vax + vay * vay + vaz * vaz)
        tx, ty, tz = vax / v, vay / v, vaz / v                # x_w
        sg = tx * ux + ty * uy + tz * uz                      # sin(gamma), air-relative
        # vertical lift direction n0 (up, normal to V_a) and the right wing e at mu = 0
        nx, ny, nz = ux - sg * tx, uy - sg * ty, uz - sg * tz
        cg = np.sqrt(nx * nx + ny * ny + nz * nz)             # = cos(gamma)
        nx, ny, nz = nx / cg, ny / cg, nz / cg
        ex, ey, ez = ty * nz - tz * ny, tz * nx - tx * nz, tx * ny - ty * nx   # x_w x n0
        # wind-axis bank mu for the held Euler bank
        cm, sm = wind_bank_cos_sin(cg, sg, ca, sa, cp, sp)
        # wind axes at mu: y_w = cos(mu) e - sin(mu) n0, z_w = -(cos(mu) n0 + sin(mu) e)
        h = r - m.radius_ft
        rho, a_snd = m.rho_sound(h)
        qbar = 0.5 * rho * v * v
        mach = v / a_snd
        mf = np.maximum(mach, self.mfloor)
        cz = self.cz0 - (self.cz1 + self.cz1m / mf) * alpha - (self.cz2 + self.cz2m / mf) * alpha * aabs
        cx = self.cx
        cxw = ca * cb * cx + sa * cb * cz
        cyw = -ca * sb * cx - sa * sb * cz
        czw = -sa * cx + ca * cz
        qk = qbar * self.k
        f_t = qk * cxw
        f_e = qk * (cyw * cm - czw * sm)
        f_n = qk * (-cyw * sm - czw * cm)
        if self.const_g:
            g = m.g_constant_ft_s2
            gx, gy, gz = -g * ux, -g * uy, -g * uz
        else:
            gk = m.mu_ft3_s2 / (r2 * r)
            gx, gy, gz = -gk * x, -gk * yy, -gk * z
        ax = f_t * tx + f_e * ex + f_n * nx + gx
        ay = f_t * ty + f_e * ey + f_n * ny + gy
        az = f_t * tz + f_e * ez + f_n * nz + gz
        d = np.stack((vx, vy, vz, ax, ay, az))
        if not extras:
            return d
        load = qbar * np.sqrt(cx * cx + cz * cz) / m.vehicle.wing_loading_psf
        return d, h, v, np.arcsin(np.clip(sg, -1.0, 1.0)), qbar, m.heating(rho, v), load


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


def propagate(model: FlightModel, start: StartState, alpha_rad, bank_rad, beta_rad=None, *,
              schedule=(), events_seen=(), end_alt_ft: float = 100_000.0, dt_s: float = 5.0,
              t_max_s: float = 8_000.0, record_every: int = 1, stop_on_pullout: bool = False,
              starts=None, schedule_mask=None) -> Prediction:
    """Fly N trajectories from `start` (or from per-trajectory `starts` = (pos (3,N), vel (3,N))
    in the start's frame), each holding its alpha / beta / Euler bank, to `end_alt_ft`.

    `stop_on_pullout` ends a trajectory when its flight-path angle, having been negative,
    comes back to zero (used for the recovery ceiling). `schedule_mask` (bool per trajectory)
    says which trajectories follow the schedule (default: all); the others hold their commands."""
    alpha = np.array(alpha_rad, dtype=float).ravel()
    bank = np.array(bank_rad, dtype=float).ravel()
    n = max(alpha.size, bank.size)
    alpha = np.broadcast_to(alpha, (n,)).copy()
    bank = np.broadcast_to(bank, (n,)).copy()
    beta = np.zeros(n) if beta_rad is None else np.broadcast_to(
        np.array(beta_rad, dtype=float).ravel(), (n,)).copy()
    cmd = {"alpha": alpha, "beta": beta, "bank": bank}
    ramp_target = {k: np.full(n, np.nan) for k in AXES}
    ramp_rate = {k: np.zeros(n) for k in AXES}
    alpha0, bank0 = alpha.copy(), bank.copy()
    ramping = [False]

    if starts is None:
        pos, vel = start_vectors(model, start)
        y = np.repeat(np.concatenate([pos, vel])[:, None], n, axis=1)
    else:
        y = np.concatenate([np.asarray(starts[0], float), np.asarray(starts[1], float)])
    f = _Derivative(model)
    om = model.omega_rad_s
    t_end = np.full(n, np.nan)
    lat_end, lon_end = np.full(n, np.nan), np.full(n, np.nan)
    v_end, g_end, h_end_arr = np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
    reason = np.zeros(n, dtype=np.int8)
    pk_heat, pk_q, pk_n = np.zeros(n), np.zeros(n), np.zeros(n)
    timed = sorted([c for c in schedule if c.at_s is not None], key=lambda c: c.at_s)
    by_event = [c for c in schedule if c.at_event is not None]
    found = {"first_altitude_minimum": np.full(n, "first_altitude_minimum" in events_seen),
             "first_altitude_maximum": np.full(n, "first_altitude_maximum" in events_seen)}
    prev_h = np.full(n, np.nan)
    prev2_h = np.full(n, np.nan)
    was_down = np.zeros(n, dtype=bool)
    hist_t, hist = [], []
    active = np.arange(n)
    t0 = start.t_s
    tau = 0.0
    k = 0

    follows = np.ones(n, dtype=bool) if schedule_mask is None else np.asarray(schedule_mask, bool)

    def apply(c: Command, mask_idx):
        mask_idx = mask_idx[follows[mask_idx]]
        if mask_idx.size == 0:
            return
        axis = c.kind
        ramp_target[axis][mask_idx] = np.nan
        if c.op == "ramp":
            ramping[0] = True
            ramp_target[axis][mask_idx] = c.value_rad
            ramp_rate[axis][mask_idx] = c.rate_rad_s
            return
        val = c.value_rad if c.op == "set" else cmd[axis][mask_idx] + c.value_rad
        put(axis, mask_idx, val)

    def put(axis, idx, val):
        if axis == "bank":
            cmd[axis][idx] = _wrap_pi(np.asarray(val, dtype=float))
        else:
            lo, hi = _RANGES[axis]
            cmd[axis][idx] = np.clip(val, lo, hi)

    def ecef_latlon(yy, tau_s):
        lat = np.arctan2(yy[2], np.hypot(yy[0], yy[1]))
        lon = _wrap_pi(np.arctan2(yy[1], yy[0]) - om * tau_s)
        return lat, lon

    def finish(idx, yy, tau_s, h, v, gam, why):
        t_end[idx] = t0 + tau_s
        la, lo = ecef_latlon(yy, tau_s)
        lat_end[idx], lon_end[idx] = la, lo
        v_end[idx], g_end[idx], h_end_arr[idx] = v, gam, h
        reason[idx] = why

    while active.size:
        t = t0 + tau
        while timed and timed[0].at_s <= t + 1e-9:
            apply(timed.pop(0), active)
        # ramps move at their rate, held within a step
        for axis in (AXES if ramping[0] else ()):
            rt = ramp_target[axis][active]
            moving = ~np.isnan(rt)
            if moving.any():
                idx = active[moving]
                cur = cmd[axis][idx]
                diff = ramp_target[axis][idx] - cur
                if axis == "bank":
                    diff = _wrap_pi(diff)
                step = ramp_rate[axis][idx] * dt_s
                done = np.abs(diff) <= step
                put(axis, idx, np.where(done, ramp_target[axis][idx], cur + np.sign(diff) * step))
                ramp_target[axis][idx[done]] = np.nan
        a, b, p = cmd["alpha"][active], cmd["beta"][active], cmd["bank"][active]
        tr = f.trig(a, b, p)
        ya = y[:, active]
        k1, h, v, gam, qb, heat, load = f(ya, tr, extras=True)
        if k % record_every == 0:
            la, lo = ecef_latlon(ya, tau)
            row = np.full((4, n), np.nan)
            row[0, active], row[1, active], row[2, active], row[3, active] = h, v, la, lo
            hist_t.append(t)
            hist.append(row)
        pk_heat[active] = np.maximum(pk_heat[active], heat)
        pk_q[active] = np.maximum(pk_q[active], qb)
        pk_n[active] = np.maximum(pk_n[active], load)
        # events of the predicted path (the core's first altitude minimum / maximum)
        if by_event:
            ph, ph2 = prev_h[active], prev2_h[active]
            is_min = ~found["first_altitude_minimum"][active] & (ph < ph2) & (h >= ph)
            is_max = (found["first_altitude_minimum"][active] & ~found["first_altitude_maximum"][active]
                      & (ph > ph2) & (h <= ph))
            for name, hit in (("first_altitude_minimum", is_min), ("first_altitude_maximum", is_max)):
                if hit.any():
                    idx = active[hit]
                    found[name][idx] = True
                    for c in by_event:
                        if c.at_event == name:
                            apply(c, idx)
            prev2_h[active] = ph
            prev_h[active] = h
        if stop_on_pullout:
            was_down[active] |= gam < -1e-4
            up = was_down[active] & (gam >= 0.0)
            if up.any():
                idx = active[up]
                finish(idx, ya[:, up], tau, h[up], v[up], gam[up], 4)
                keep = ~up
                active, ya, k1 = active[keep], ya[:, keep], k1[:, keep]
                a, b, p = a[keep], b[keep], p[keep]
                tr = tuple(c[keep] for c in tr)
                h = h[keep]
                if not active.size:
                    break
        hs = dt_s
        if timed and t + 1e-9 < timed[0].at_s < t + dt_s - 1e-9:
            hs = timed[0].at_s - t                     # land on the next command's time
        k2 = f(ya + 0.5 * hs * k1, tr)
        k3 = f(ya + 0.5 * hs * k2, tr)
        k4 = f(ya + hs * k3, tr)
        yn = ya + (hs / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        hn = np.sqrt(yn[0] ** 2 + yn[1] ** 2 + yn[2] ** 2) - model.radius_ft
        tau_n = tau + hs
        crossed = hn < end_alt_ft
        if crossed.any():
            w = (h[crossed] - end_alt_ft) / (h[crossed] - hn[crossed])
            yc = ya[:, crossed] + w * (yn[:, crossed] - ya[:, crossed])
            _d, hc, vc, gc, *_ = f(yc, tuple(c[crossed] for c in tr), extras=True)
            finish(active[crossed], yc, tau + w * hs, hc, vc, gc, 1)
        y[:, active] = yn
        keep = ~crossed
        if tau_n >= t_max_s - 1e-9 and keep.any():
            idx = active[keep]
            _d, hk, vk, gk, *_ = f(yn[:, keep], tuple(c[keep] for c in tr), extras=True)
            finish(idx, yn[:, keep], tau_n, hk, vk, gk, 3)
            keep[:] = False
        active = active[keep]
        tau = tau_n
        k += 1
    ht = np.array(hist_t)
    hs = np.array(hist) if hist else np.zeros((0, 4, n))
    return Prediction(t0, start.lat_rad, start.lon_rad, alpha0, bank0, t_end, lat_end, lon_end,
                      v_end, g_end, h_end_arr, reason, pk_heat, pk_q, pk_n, ht,
                      hs[:, 0, :], hs[:, 1, :], hs[:, 2, :], hs[:, 3, :], k)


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
