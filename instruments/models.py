"""The scenario's planet and glider aerodynamics as numpy functions over arrays.

The panel's corridor and predictor use the same models as the 6-DOF core (the 1962 atmosphere,
the trimmed C_X/C_Z of docs/model/reentry.md 5, inverse-square or constant gravity on the sphere),
rewritten to work on whole arrays at once. numpy is fine here: the panel is not the
bit-identical stepping core (docs/design.md 1).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from sim_server.planet import atmosphere_1962
from sim_server.scenario.model import GliderVehicle, ModelOptions, Scenario

# The report's C_L max (Newtonian, §4.2.5, §4.3): the upper equilibrium-glide line of Fig. 4.1.
CL_MAX = 0.7
# Limits of the h-V diagram (docs/model/reentry.md 11.1); the same numbers raise server events.
HEATING_LIMIT_BTU_FT2_S = 200.0
QBAR_LIMIT_PSF = 500.0
LOAD_FACTOR_LIMIT_G = 5.0
# The alpha range the trimmed aerodynamics were fitted for (docs/model/reentry.md 11.2).
ALPHA_MIN_DEG, ALPHA_MAX_DEG = 10.0, 30.0

_T_BREAKS_FT = np.array([0.0, 36_500.0, 82_000.0, 156_000.0, 175_000.0, 250_000.0])
_T_VALUES_R = np.array([518.688, 389.988, 389.988, 508.788, 508.788, 354.35])


def _atm_1962(h):
    """(rho, a) of the NAVTRADEVCEN 1962 atmosphere, as sim_server.planet.atmosphere_1962."""
    h = np.asarray(h, dtype=float)
    hc = np.maximum(h, 0.0)
    x = np.minimum(np.maximum(0.2 * hc - 5_000.0, 0.0), 8_000.0)     # X(h) of Eq. 2.11: 0 / 0.2h - 5000 / 8000
    rho = atmosphere_1962.RHO0_SLUG_FT3 * np.exp(-hc / (atmosphere_1962.H0_FT - x))
    t = np.interp(hc, _T_BREAKS_FT, _T_VALUES_R)
    return rho, atmosphere_1962.SOUND_K * np.sqrt(t)


def _atm_scalar(name: str):
    """Any other atmosphere of the core, through its scalar function (slower, same values)."""
    from sim_server.dynamics.production import _atmosphere_pair

    pair = _atmosphere_pair(name)

    def f(h):
        h = np.asarray(h, dtype=float)
        flat = [pair(float(v)) for v in h.ravel()]
        rho = np.array([p[0] for p in flat]).reshape(h.shape)
        a = np.array([p[1] for p in flat]).reshape(h.shape)
        return rho, a
    return f


@dataclass(frozen=True)
class FlightModel:
    """Planet + vehicle for the panel: everything the corridor and the predictor need."""
    radius_ft: float
    mu_ft3_s2: float
    g0_ft_s2: float              # scales the aerodynamic acceleration (Eq. 3.79)
    omega_rad_s: float
    gravity: str                 # inverse_square | constant
    g_constant_ft_s2: float
    atmosphere: str
    vehicle: GliderVehicle
    # over an ellipsoid (radius_ft its equatorial radius), the point mass's altitude and
    # latitude are geodetic (a mission's planet, instruments.deorbit); 0: the sphere
    flattening: float = 0.0
    # the ideal controller's roll-axis gains (K_ang, K_rate), when the bank is to follow its
    # command as the glider rolls (sim_server.dynamics.production.controller_gains); (0, 0): held
    bank_gains: tuple = (0.0, 0.0)
    j2: float = 0.0              # J2 gravitation (inverse-square gravity only) and its radius
    j2_radius_ft: float = 0.0

    @classmethod
    def from_scenario(cls, sc: Scenario) -> "FlightModel":
        return cls.from_parts(sc.model, sc.vehicle)

    @classmethod
    def from_parts(cls, m: ModelOptions, v) -> "FlightModel":
        if not isinstance(v, GliderVehicle):
            raise ValueError("the panel's corridor and predictor model the re-entry glider only")
        if m.shape != "sphere":
            raise ValueError("the panel's predictor models the spherical earth only")
        grav = m.gravity if m.gravity in ("inverse_square", "constant") else "inverse_square"
        return cls(m.radius_ft, m.mu_ft3_s2, m.g0_ft_s2, m.omega_rad_s, grav,
                   m.g_constant_ft_s2, m.atmosphere, v)

    def non_rotating(self) -> "FlightModel":
        return replace(self, omega_rad_s=0.0)

    # --- planet -------------------------------------------------------------------------
    def rho_sound(self, h):
        if self.atmosphere == "navtradevcen_1962":
            return _atm_1962(h)
        return _atm_scalar(self.atmosphere)(h)

    def gravity_ft_s2(self, r_ft):
        r_ft = np.asarray(r_ft, dtype=float)
        if self.gravity == "constant":
            return np.full_like(r_ft, self.g_constant_ft_s2)
        return self.mu_ft3_s2 / (r_ft * r_ft)

    def circular_speed_ft_s(self, h_ft):
        r = self.radius_ft + np.asarray(h_ft, dtype=float)
        return np.sqrt(self.gravity_ft_s2(r) * r)

    # --- vehicle ------------------------------------------------------------------------
    @property
    def aero_scale(self) -> float:
        """F_A/m = qbar * aero_scale * C (Eq. 3.79: g0/(W/S))."""
        return self.g0_ft_s2 / self.vehicle.wing_loading_psf

    def body_coefficients(self, alpha_rad, mach):
        v = self.vehicle
        cx, cz0, cz1, cz1m, cz2, cz2m = v.aero_coefficients()
        m = np.maximum(np.asarray(mach, dtype=float), v.mach_floor)
        a = np.asarray(alpha_rad, dtype=float)
        cz = cz0 - (cz1 + cz1m / m) * a - (cz2 + cz2m / m) * a * np.abs(a)
        return np.full_like(cz, cx), cz

    def wind_coefficients(self, alpha_rad, beta_rad, mach):
        """(x_w, y_w, z_w) force coefficients in wind axes (L_B/W^T [C_X, 0, C_Z])."""
        cx, cz = self.body_coefficients(alpha_rad, mach)
        ca, sa = np.cos(alpha_rad), np.sin(alpha_rad)
        cb, sb = np.cos(beta_rad), np.sin(beta_rad)
        return ca * cb * cx + sa * cb * cz, -ca * sb * cx - sa * sb * cz, -sa * cx + ca * cz

    def cl_cd(self, alpha_rad, mach):
        xw, _yw, zw = self.wind_coefficients(alpha_rad, 0.0, mach)
        return -zw, -xw

    def load_factor_coefficient(self, alpha_rad, mach):
        cx, cz = self.body_coefficients(alpha_rad, mach)
        return np.sqrt(cx * cx + cz * cz)

    def heating(self, rho, v_ft_s):
        v = self.vehicle
        return v.heating_k / math.sqrt(v.nose_radius_ft) * np.sqrt(rho) * v_ft_s ** 3
