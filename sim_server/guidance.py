"""Guidance laws: from the current outputs to a command. Pure scalar `math`, no state, no I/O.

`gamma_hold` is the report's skip-damping technique (docs/model/reentry.md 11.1): "Once gamma = 0
at the skip bottom, phi can hold gammadot ~ 0 and damp the hypersonic phugoid (alpha
controls D, phi controls h)". From the vertical equation of motion over a rotating sphere
(Eq. 4.8 plus the Coriolis term; the centrifugal term of the earth's rotation, ~0.1 ft/s^2,
is left out)

    V gammadot = (L/m) cos(mu) - g cos(gamma) + V^2 cos(gamma) / r
                 + 2 Omega V cos(lat) sin(psi_T)

the lift bank mu that gives a wanted gammadot is
cos(mu) = (g cos(gamma) - V^2 cos(gamma)/r - 2 Omega V cos(lat) sin(psi_T) + V gammadot_w) / (L/m).
The law asks for gammadot_w = -gamma / TAU_S, a first-order return of gamma to zero. The
command is the Euler roll phi (what the report's bank command is), related to the lift bank by
sin(mu) cos(gamma) = sin(phi) cos(theta) for beta = 0. When more lift is needed than the
vehicle has (cos(mu) >= 1) the wings are level. The bank keeps the side (sign) of the bank in
force, right if that is zero. A function of the current state alone: it needs nothing in a
snapshot and replays bit for bit.
"""
from __future__ import annotations

import math

TAU_S = 20.0                          # time constant of the return of gamma to zero
MAX_BANK_RAD = math.radians(150.0)    # never roll further than this


def gamma_hold_bank(*, v_rel_ft_s: float, gamma_rad: float, r_ft: float, lift_per_weight: float,
                    pitch_rad: float, lat_rad: float, heading_rad: float, g0_ft_s2: float,
                    mu_ft3_s2: float, omega_rad_s: float, bank_now_rad: float) -> float:
    """The bank command (Euler roll, rad) that holds gamma near zero.

    v_rel_ft_s, gamma_rad, heading_rad: earth-relative speed, flight-path angle and track
    heading; r_ft: distance from the centre of the earth; lift_per_weight: L / (m g0);
    pitch_rad: Euler pitch from the horizontal; g0_ft_s2: the g0 that weight is referred to;
    mu_ft3_s2: gravitational parameter; omega_rad_s: earth rotation (0 if off);
    bank_now_rad: the bank in force (the side to bank to).
    """
    return gamma_hold_bank_rad(v_rel_ft_s, gamma_rad, r_ft, lift_per_weight, pitch_rad, lat_rad,
                               heading_rad, g0_ft_s2, mu_ft3_s2, omega_rad_s, bank_now_rad)


def gamma_hold_bank_rad(v_rel_ft_s, gamma_rad, r_ft, lift_per_weight, pitch_rad, lat_rad,
                        heading_rad, g0_ft_s2, mu_ft3_s2, omega_rad_s, bank_now_rad):
    """`gamma_hold_bank` with positional arguments: the law's one home, plain scalar `math` so
    that numba compiles it for the point-mass kernel (sim_server/kernel/point_mass.py), which
    cannot call keyword-only functions."""
    side = -1.0 if bank_now_rad < 0.0 else 1.0
    lift_accel = lift_per_weight * g0_ft_s2
    v = v_rel_ft_s
    if not lift_accel > 1e-9 or not v > 1.0:
        return 0.0                                  # no lift to steer with: wings level
    cg = math.cos(gamma_rad)
    g = mu_ft3_s2 / (r_ft * r_ft)
    coriolis = 2.0 * omega_rad_s * v * math.cos(lat_rad) * math.sin(heading_rad)
    wanted = -gamma_rad / TAU_S
    c = (g * cg - v * v * cg / r_ft - coriolis + v * wanted) / lift_accel
    if c >= 1.0:
        return 0.0
    mu = math.acos(max(-1.0, c))
    s = math.sin(mu) * cg / math.cos(pitch_rad)
    phi = math.asin(min(1.0, s))
    if mu > 0.5 * math.pi:
        phi = math.pi - phi
    return side * min(phi, MAX_BANK_RAD)
