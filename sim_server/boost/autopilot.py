"""Automatic-gain-control (AGC) autopilot, Martinsen (1968) eqs. (26)-(31), docs/model/boost.md 7.

Gains are recomputed every step from the current mass properties, q, C_N_alpha, X_CP and
thrust so that each axis, linearised as eq. (27), behaves as s^2 + 2 zeta wn s + wn^2:

    K_phidot = 2 z_r w_r I_xx/(T R)           K_phi = w_r^2 I_xx/(T R)
    K_thdot  = 2 z w I_yy/(T l_N)             K_th  = [w^2 I_yy + C_Na q S (X_CG - X_CP)]/(T l_N)

(yaw as pitch with I_zeta = I_eta). Errors come from vectors (section 7 "Error signals"):
for a command unit vector c, e = xi x c scaled to the angle between them,
theta - theta_c = -e.eta, psi - psi_c = -e.zeta, phi - phi_c = -(eta x eta_ref).xi.
Deflections are limited to +-6 deg and zero while T < 1,000 lb.
"""
from __future__ import annotations

import math

WN_PITCH = 2.2     # rad/s  [P] (G15)
ZETA_PITCH = 0.7
WN_ROLL = 5.0
ZETA_ROLL = 0.7


def agc_gains(i_xx, i_yy, x_cg, x_n, r_roll, thrust, qbar, s_ref, c_na, x_cp,
              wn=WN_PITCH, zeta=ZETA_PITCH, wn_r=WN_ROLL, zeta_r=ZETA_ROLL):
    """(K_phidot, K_phi, K_thdot, K_th); yaw uses the pitch pair (I_zeta = I_eta)."""
    l_n = x_n - x_cg
    tr = thrust * r_roll
    tl = thrust * l_n
    return (2.0 * zeta_r * wn_r * i_xx / tr, wn_r * wn_r * i_xx / tr,
            2.0 * zeta * wn * i_yy / tl,
            (wn * wn * i_yy + c_na * qbar * s_ref * (x_cg - x_cp)) / tl)


def attitude_errors(xi, eta, zeta, c, eta_ref):
    """(theta - theta_c, psi - psi_c, phi - phi_c) rad for command direction c."""
    ex = xi[1] * c[2] - xi[2] * c[1]
    ey = xi[2] * c[0] - xi[0] * c[2]
    ez = xi[0] * c[1] - xi[1] * c[0]
    s = math.sqrt(ex * ex + ey * ey + ez * ez)
    cosang = xi[0] * c[0] + xi[1] * c[1] + xi[2] * c[2]
    if s > 0.0:
        k = math.atan2(s, cosang) / s
        ex, ey, ez = ex * k, ey * k, ez * k
    e_th = -(ex * eta[0] + ey * eta[1] + ez * eta[2])
    e_ps = -(ex * zeta[0] + ey * zeta[1] + ez * zeta[2])
    # (eta x eta_ref) . xi
    nx = eta[1] * eta_ref[2] - eta[2] * eta_ref[1]
    ny = eta[2] * eta_ref[0] - eta[0] * eta_ref[2]
    nz = eta[0] * eta_ref[1] - eta[1] * eta_ref[0]
    e_ph = -(nx * xi[0] + ny * xi[1] + nz * xi[2])
    return e_th, e_ps, e_ph


def _lim(d, lim):
    return lim if d > lim else (-lim if d < -lim else d)


def deflections(gains, e_th, e_ps, e_ph, w_xi, w_eta, w_zeta, limit):
    """Eq. (26): (delta_theta, delta_psi, delta_phi) rad, each limited to +-limit."""
    k_phd, k_ph, k_thd, k_th = gains
    return (_lim(-k_thd * w_eta - k_th * e_th, limit),
            _lim(-k_thd * w_zeta - k_th * e_ps, limit),
            _lim(-k_phd * w_xi - k_ph * e_ph, limit))


def closed_loop_pitch(i_yy, x_cg, x_n, thrust, qbar, s_ref, c_na, x_cp, gains):
    """Linearised eq. (27) pitch loop with the AGC law: (wn, zeta) of
    theta'' = (T l_N/I) delta + (C_Na q S l_CP/I)(theta - gamma), delta = -Kd theta' - K theta."""
    b = thrust * (x_n - x_cg) / i_yy
    a = c_na * qbar * s_ref * (x_cg - x_cp) / i_yy
    c1 = b * gains[2]
    c0 = b * gains[3] - a
    wn = math.sqrt(c0)
    return wn, c1 / (2.0 * wn)
