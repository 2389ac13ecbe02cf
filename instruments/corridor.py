"""The h-V corridor of Fig. 4.1 (docs/model/reentry.md 11.1), computed from the scenario's vehicle and
planet: nothing here is a tabulated altitude.

Each boundary is an altitude h(V) found by bisection on h (r = R0 + h, g = g(r) from the
scenario's gravity, rho and the speed of sound from its atmosphere):

- **equilibrium glide, non-rotating** (Eqs. 4.1-4.2): rho(h) = 2 (W/S) (1 - V^2/(g r)) / (C_L V^2),
  for C_L = 0.7 (the report's C_L max) and for the C_L of the trimmed aerodynamics at the held
  alpha (Mach-dependent: M = V / a(h));
- **equilibrium glide, rotating, eastward equatorial** (Eqs. 4.3-4.5): rho = 2 (W/S)
  (1 - V_I^2/(g r)) / (C_L V_R^2) with V_I = V_R + Omega r (psi_T = 90 deg at the equator), same two
  C_Ls. A curve is parametrised by the relative speed V_R that the panel plots; the report's
  table gives the inertial speed V_I on its abscissa, and `glide_altitude(..., abscissa=
  "inertial")` evaluates the same curve that way;
- **heating limit** (§4.2.2): K sqrt(rho/R_N) V^3 = 200 BTU/ft^2 s;
- **dynamic-pressure limit** (§4.2.3): rho V^2 / 2 = 500 psf;
- **load-factor limit** (§4.2.4, no value in the report; the server's 5 g event): q C_R/(W/S) = 5
  at the held alpha;
- **circular velocity**: V_c(h) = sqrt(g(r) r) (25,721 ft/s at 300,000 ft), non-rotating;
- **recovery ceiling** (§4.2.4: "sketched only", no formula). Construction used here: the
  highest apogee altitude from which a glider flying horizontally (gamma = 0) at relative speed V
  recovers inside the limits. From each apogee (V, h_a) on a grid the predictor flies the
  scenario's glider over a non-rotating earth, wings level at the largest alpha of the fitted
  aerodynamics (30 deg, the most lift the model offers), until the path is level again after
  the dive (the pull-out) or it reaches 100,000 ft; the apogee is recoverable when the peak
  heating stayed <= 200 BTU/ft^2 s and the peak dynamic pressure <= 500 psf. The ceiling at V
  is the altitude where the worse of the two margins, max(Q_peak/200, q_peak/500), crosses 1
  (linear interpolation between grid altitudes). It exists only below circular speed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from instruments.models import (ALPHA_MAX_DEG, CL_MAX, HEATING_LIMIT_BTU_FT2_S,
                                LOAD_FACTOR_LIMIT_G, QBAR_LIMIT_PSF, FlightModel)

H_LO_FT, H_HI_FT = 0.0, 1_500_000.0


def _bisect_altitude(residual, v, iters: int = 60):
    """The altitude where residual(h, v) changes sign from + (below) to - (above); NaN where
    it does not change sign in [H_LO_FT, H_HI_FT]. residual is vectorised over (h, v)."""
    v = np.asarray(v, dtype=float)
    lo = np.full(v.shape, H_LO_FT)
    hi = np.full(v.shape, H_HI_FT)
    f_lo, f_hi = residual(lo, v), residual(hi, v)
    ok = (f_lo > 0) & (f_hi < 0)
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        fm = residual(mid, v)
        up = fm > 0
        lo = np.where(up, mid, lo)
        hi = np.where(up, hi, mid)
    return np.where(ok, 0.5 * (lo + hi), np.nan)


def _log_rho(model: FlightModel, h):
    rho, _a = model.rho_sound(h)
    return np.log(rho)


def lift_coefficient(model: FlightModel, alpha_deg: float | None, h, v):
    if alpha_deg is None:
        return np.full(np.shape(v), CL_MAX)
    _rho, a = model.rho_sound(h)
    cl, _cd = model.cl_cd(math.radians(alpha_deg), v / a)
    return cl


def glide_altitude(model: FlightModel, v, alpha_deg: float | None = None, rotating: bool = False,
                   abscissa: str = "relative"):
    """Equilibrium-glide altitude at speed v (ft/s); alpha_deg None means C_L = 0.7.

    rotating: the eastward equatorial case, V_I = V_R + Omega r. abscissa says whether v is the
    relative speed V_R (the panel's axis) or the inertial speed V_I (the report's axis)."""
    ws = model.vehicle.wing_loading_psf
    om = model.omega_rad_s if rotating else 0.0

    def residual(h, vv):
        r = model.radius_ft + h
        if abscissa == "inertial":
            v_i, v_r = vv, vv - om * r
        else:
            v_r, v_i = vv, vv + om * r
        g = model.gravity_ft_s2(r)
        lift_frac = 1.0 - v_i * v_i / (g * r)
        cl = lift_coefficient(model, alpha_deg, h, v_r)
        need = 2.0 * ws * lift_frac / (cl * v_r * v_r)
        with np.errstate(invalid="ignore", divide="ignore"):
            return _log_rho(model, h) - np.log(np.where(need > 0, need, np.nan))

    def safe(h, vv):
        f = residual(h, vv)
        return np.where(np.isnan(f), -1.0, f)      # no lift needed: "above" the line
    return _bisect_altitude(safe, v)


def heating_altitude(model: FlightModel, v, limit=HEATING_LIMIT_BTU_FT2_S):
    veh = model.vehicle

    def residual(h, vv):
        rho_lim = veh.nose_radius_ft * (limit / (veh.heating_k * vv ** 3)) ** 2
        return _log_rho(model, h) - np.log(rho_lim)
    return _bisect_altitude(residual, v)


def qbar_altitude(model: FlightModel, v, limit=QBAR_LIMIT_PSF):
    def residual(h, vv):
        return _log_rho(model, h) - np.log(2.0 * limit / (vv * vv))
    return _bisect_altitude(residual, v)


def load_factor_altitude(model: FlightModel, v, alpha_deg: float, limit=LOAD_FACTOR_LIMIT_G):
    ws = model.vehicle.wing_loading_psf

    def residual(h, vv):
        _rho, a = model.rho_sound(h)
        cr = model.load_factor_coefficient(math.radians(alpha_deg), vv / a)
        return _log_rho(model, h) - np.log(2.0 * limit * ws / (cr * vv * vv))
    return _bisect_altitude(residual, v)


def circular_speed(model: FlightModel, h):
    return model.circular_speed_ft_s(h)


def recovery_ceiling(model: FlightModel, v_grid, h_grid=None, *, end_alt_ft: float = 100_000.0,
                     dt_s: float = 2.0):
    """Recovery-ceiling altitude for each relative speed of v_grid (construction in the module
    docstring); NaN where no apogee of the grid is recoverable or V is not below circular."""
    from instruments.predictor import StartState, propagate

    m0 = model.non_rotating()
    v_grid = np.asarray(v_grid, dtype=float)
    if h_grid is None:
        h_grid = np.arange(120_000.0, 700_001.0, 20_000.0)
    vv, hh = np.meshgrid(v_grid, h_grid, indexing="ij")          # (nV, nH)
    vv, hh = vv.ravel(), hh.ravel()
    r = model.radius_ft + hh
    below = vv < m0.circular_speed_ft_s(hh)
    # apogees along the equator heading east: position on x, velocity along y
    pos = np.stack([r, np.zeros_like(r), np.zeros_like(r)])
    vel = np.stack([np.zeros_like(r), vv, np.zeros_like(r)])
    start = StartState(0.0, 0.0, 0.0, 0.0, (0.0, 0.0, 0.0), 0.0, 0.0, 0.0)
    pred = propagate(m0, start, np.full(vv.shape, math.radians(ALPHA_MAX_DEG)), np.zeros(vv.shape),
                     starts=(pos, vel), end_alt_ft=end_alt_ft, dt_s=dt_s, t_max_s=3_000.0,
                     stop_on_pullout=True)
    margin = np.maximum(pred.peak_heat / HEATING_LIMIT_BTU_FT2_S, pred.peak_qbar / QBAR_LIMIT_PSF)
    margin = np.where(below, margin, np.inf).reshape(len(v_grid), len(h_grid))
    out = np.full(len(v_grid), np.nan)
    for i in range(len(v_grid)):
        m = margin[i]
        ok = m <= 1.0
        if not ok.any():
            continue
        j = int(np.where(ok)[0].max())
        if j + 1 < len(h_grid) and np.isfinite(m[j + 1]):
            w = (1.0 - m[j]) / (m[j + 1] - m[j])
            out[i] = h_grid[j] + w * (h_grid[j + 1] - h_grid[j])
        else:
            out[i] = h_grid[j]
    return out


@dataclass
class Corridor:
    """Every line of the h-V display as (V_rel ft/s, h ft) arrays, NaN where undefined."""
    alpha_deg: float
    lines: dict = field(default_factory=dict)     # name -> (v, h)
    labels: dict = field(default_factory=dict)    # name -> legend text


def compute(model: FlightModel, alpha_deg: float, *, v_max: float = 27_000.0,
            v_step: float = 250.0, with_recovery: bool = True) -> Corridor:
    v = np.arange(1_000.0, v_max + 1e-9, v_step)
    c = Corridor(alpha_deg)

    def add(name, vv, h, label):
        c.lines[name] = (np.asarray(vv, float), np.asarray(h, float))
        c.labels[name] = label
    add("glide_clmax", v, glide_altitude(model, v), "glide C_L 0.7")
    add("glide_alpha", v, glide_altitude(model, v, alpha_deg),
        f"glide alpha {alpha_deg:g} deg")
    add("glide_clmax_rot", v, glide_altitude(model, v, rotating=True),
        "glide C_L 0.7, rotating (E, equator)")
    add("glide_alpha_rot", v, glide_altitude(model, v, alpha_deg, rotating=True),
        f"glide alpha {alpha_deg:g} deg, rotating (E, equator)")
    add("heating", v, heating_altitude(model, v), "heating 200 BTU/ft2 s")
    add("qbar", v, qbar_altitude(model, v), "dynamic pressure 500 psf")
    add("load_factor", v, load_factor_altitude(model, v, alpha_deg),
        f"load factor 5 g at alpha {alpha_deg:g} deg")
    hc = np.linspace(0.0, 400_000.0, 41)
    add("circular", circular_speed(model, hc), hc, "circular velocity")
    if with_recovery:
        vr = np.arange(4_000.0, v_max + 1e-9, 1_000.0)
        add("recovery", vr, recovery_ceiling(model, vr), "recovery ceiling")
    return c
