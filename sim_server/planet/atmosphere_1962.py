"""The atmosphere programmed for NAVTRADEVCEN 801A (docs/model/reentry.md 3.3, Eqs. 2.9-2.13).

Temperature is piecewise linear in geometric altitude and constant above 250,000 ft; density is
rho0 exp(-h / (H0 - X(h))) with the X(h) correction of Eq. 2.11. H0 = 31,600 ft is the reading
that reproduces every dynamic pressure in Tables 5.1 and 6.1 (rho = rho0 e^(-h/23,600) above
65,000 ft). Below sea level the sea-level values are held.
"""
from __future__ import annotations

import math

RHO0_SLUG_FT3 = 0.002378
H0_FT = 31_600.0
# a = sqrt(gamma R* T / M_w): gamma 1.4, R* 49,719.64 ft lb/(R slug-mol), M_w 28.966. A chosen
# 49.02118, computed from the report's constants rather than its printed, rounded "49.02": the
# constants are what the report states, and the rounding moves the reference runs by about
# 1 ft at the end point and 0.002 deg in heading, far inside every bar
# (docs/model/reentry.md 3.3).
SOUND_K = math.sqrt(1.4 * 49_719.64 / 28.966)
PRESSURE_R = 1716.5          # P = rho R T, lb/ft^2 (docs/model/reentry.md 3.3: the printed 3090.24 is ~1.8x off)

_T_BREAKS_FT = (0.0, 36_500.0, 82_000.0, 156_000.0, 175_000.0, 250_000.0)
_T_VALUES_R = (518.688, 389.988, 389.988, 508.788, 508.788, 354.35)


def temperature_R(alt_ft: float) -> float:
    if alt_ft <= 0.0:
        return _T_VALUES_R[0]
    if alt_ft >= 250_000.0:
        return 354.35
    i = 1
    while alt_ft > _T_BREAKS_FT[i]:
        i += 1
    h0, h1 = _T_BREAKS_FT[i - 1], _T_BREAKS_FT[i]
    t0, t1 = _T_VALUES_R[i - 1], _T_VALUES_R[i]
    return t0 + (t1 - t0) * (alt_ft - h0) / (h1 - h0)


def density_slug_ft3(alt_ft: float) -> float:
    if alt_ft <= 0.0:
        return RHO0_SLUG_FT3
    if alt_ft <= 25_000.0:
        x_ft = 0.0
    elif alt_ft <= 65_000.0:
        x_ft = 0.2 * alt_ft - 5_000.0
    else:
        x_ft = 8_000.0
    return RHO0_SLUG_FT3 * math.exp(-alt_ft / (H0_FT - x_ft))


def rho_and_sound(alt_ft: float) -> tuple[float, float]:
    """(rho slug/ft^3, speed of sound ft/s): the pair the derivative needs."""
    return density_slug_ft3(alt_ft), SOUND_K * math.sqrt(temperature_R(alt_ft))


def atmosphere(alt_ft: float) -> tuple[float, float, float, float]:
    """(T_R, p_lbf_ft2, rho_slug_ft3, a_ft_s), the same tuple as the other atmosphere models."""
    t = temperature_R(alt_ft)
    rho = density_slug_ft3(alt_ft)
    return t, PRESSURE_R * rho * t, rho, SOUND_K * math.sqrt(t)
