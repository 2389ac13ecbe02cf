"""Reference formulation: the report's 12-state Euler / latitude / longitude equations.

State (13 floats, `STATE_NAMES`): body components u, v, w of the inertial velocity ft/s,
inertial body rates p, q, r rad/s, Euler angles phi, theta, psi rad (psi unwrapped), altitude
ft, geocentric latitude and longitude rad, integrated heat BTU/ft^2. The programme order is
that of docs/model/reentry.md section 4, steps 1-11 (Eqs. 3.37-3.81).

This formulation exists to reproduce the published tables: with `omit_transport_vertical` it
drops -lon_dot sin(lat) from the whole w_ES/E vector (13.2, 13.4.1), which the report's results
need. It also expresses the S5 and S6 variants of Table 6.1. It is singular at the poles and at
theta = +-90 deg, like the original; production uses `production.py`.

The derivative is one plain-Python function, `report12_terms(t, y, cmd, prm)`, of the state,
the commands and a flat parameter vector (`report12_params`); CPython runs it as the
reference kernel and `sim_server.kernel` compiles the same function with numba
(sim_server/kernel/report12_frame.py, docs/kernel.md).
"""
from __future__ import annotations

import math

from sim_server.dynamics.production import _ATM_CODES, scaled_atmosphere, trimmed_aero
from sim_server.kernel.mathfns import fmod
from sim_server.scenario.model import Controller, GliderVehicle, ModelOptions

STATE_NAMES = ("u_ft_s", "v_ft_s", "w_ft_s", "p_rad_s", "q_rad_s", "r_rad_s",
               "phi_rad", "theta_rad", "psi_rad", "alt_ft", "lat_rad", "lon_rad",
               "heat_load_btu_ft2")
N_STATE = len(STATE_NAMES)
_TWO_PI = 2.0 * math.pi


# the parameter vector of `report12_terms` (report12_params builds it)
(P_OMEGA, P_R0, P_MU, P_GRAVITY, P_G_CONST, P_ATM, P_DROP_VER_DOT, P_DROP_TRANSPORT, P_S6,
 P_OMIT_VERTICAL, P_OMEGA_ANG, P_AERO_SCALE, P_CX, P_CZ0, P_CZ1, P_CZ1M, P_CZ2, P_CZ2M,
 P_MACH_FLOOR, P_HEAT_K, P_GX, P_GY, P_GZ, P_K_ANG, P_K_RATE, P_DENSITY_SCALE) = range(26)
N_PARAMS = 26
GRAVITY_CODES = {"inverse_square": 0.0, "constant": 1.0, "none": 2.0}
# the aux tuple of `report12_terms` (what the outputs need besides the state)
(AUX_R, AUX_SLAT, AUX_CLAT, AUX_V_N, AUX_V_E, AUX_V_D, AUX_V_AIR, AUX_ALPHA, AUX_BETA,
 AUX_ALPHA_DOT, AUX_BETA_DOT, AUX_PHI_DOT, AUX_RHO, AUX_A, AUX_MACH, AUX_QBAR, AUX_CZ,
 AUX_QS) = range(18)
AUX_L = 18         # C_body_from_ned, 9 entries


def report12_params(model: ModelOptions, vehicle: GliderVehicle, controller: Controller) -> tuple:
    """The flat parameter vector (P_* order) of the 12-state form; checks the options."""
    if model.shape != "sphere":
        raise ValueError("report_12state is a spherical-earth formulation")
    if model.gravity not in GRAVITY_CODES:
        raise ValueError(f"gravity {model.gravity!r} is not available in report_12state")
    if model.wind.kind != "none":
        raise ValueError("winds are not modelled in report_12state (the report never used them)")
    if model.atmosphere not in _ATM_CODES:
        raise ValueError(f"unknown atmosphere {model.atmosphere!r}")
    simp = set(model.simplifications)
    drop_ver_dot = "s1_drop_ver_dot" in simp or "s2_drop_transport_ver" in simp
    drop_transport = "s2_drop_transport_ver" in simp
    s5 = "s5_omega_e_equals_omega" in simp
    s6 = "s6_omega_bes_equals_omega" in simp
    omega = model.omega_rad_s
    wn, zeta = controller.wn_rad_s, controller.zeta
    k_ang, k_rate = (-wn * wn, -2.0 * zeta * wn) if controller.enabled else (0.0, 0.0)
    b = lambda flag: 1.0 if flag else 0.0     # noqa: E731
    return (omega, model.radius_ft, model.mu_ft3_s2, GRAVITY_CODES[model.gravity],
            model.g_constant_ft_s2, float(_ATM_CODES[model.atmosphere]), b(drop_ver_dot),
            b(drop_transport), b(s6), b(model.omit_transport_vertical),
            # S5: Omega dropped from the angular equations only (Eq. 6.2)
            0.0 if s5 else omega,
            model.g0_ft_s2 / vehicle.wing_loading_psf, *vehicle.aero_coefficients(),
            vehicle.mach_floor, vehicle.heating_k / math.sqrt(vehicle.nose_radius_ft),
            vehicle.gx, vehicle.gy, vehicle.gz, k_ang, k_rate, model.density_scale)


def report12_terms(t, y, cmd, prm):
    """dy/dt of the 12-state form and the intermediate quantities the outputs use.

    y: the 13-state (STATE_NAMES), indexable; cmd = (alpha_c_rad, beta_c_rad, phi_c_rad), held
    constant within a step; prm: report12_params. Returns (rates 13-tuple, aux tuple). Plain
    scalar `math` code: CPython runs it as the reference kernel and `sim_server.kernel`
    compiles the same function (sim_server/kernel/report12_frame.py, docs/kernel.md)."""
    sqrt, atan2, asin, sin, cos = math.sqrt, math.atan2, math.asin, math.sin, math.cos
    pi = math.pi
    u, v, w, p, q, r = y[0], y[1], y[2], y[3], y[4], y[5]
    phi, theta, psi, alt_ft, lat = y[6], y[7], y[8], y[9], y[10]
    alpha_c, beta_c, phi_c = cmd[0], cmd[1], cmd[2]
    omega, omega_ang = prm[P_OMEGA], prm[P_OMEGA_ANG]
    # step 1
    r_ft = prm[P_R0] + alt_ft
    sf, cf = sin(phi), cos(phi)
    st, ct = sin(theta), cos(theta)
    sp, cp = sin(psi), cos(psi)
    l11, l12, l13 = ct * cp, ct * sp, -st
    l21, l22, l23 = sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct
    l31, l32, l33 = cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct
    slat, clat = sin(lat), cos(lat)
    # step 2: V_E,ES = L^T [u,v,w] - V_er,ES  (3.41, 3.42)
    v_er = omega * r_ft * clat
    v_n = l11 * u + l21 * v + l31 * w
    v_e = l12 * u + l22 * v + l32 * w - v_er
    v_d = l13 * u + l23 * v + l33 * w
    alt_dot = -v_d
    lat_dot = v_n / r_ft
    lon_dot = v_e / (r_ft * clat)
    # step 3: V_a,B = [u,v,w] - L V_er  (no wind, no gusts)
    erx, ery, erz = l12 * v_er, l22 * v_er, l32 * v_er
    ua, va, wa = u - erx, v - ery, w - erz
    v_air = sqrt(ua * ua + va * va + wa * wa)
    alpha = atan2(wa, ua)
    sb = va / v_air
    beta = asin(sb)
    cb = sqrt(1.0 - sb * sb)
    # steps 4-5
    rho, a_snd = scaled_atmosphere(prm[P_ATM], alt_ft, prm[P_DENSITY_SCALE])
    qbar, mach, cz, qs = trimmed_aero(rho, v_air, a_snd, alpha, prm[P_CZ0], prm[P_CZ1],
                                      prm[P_CZ1M], prm[P_CZ2], prm[P_CZ2M],
                                      prm[P_MACH_FLOOR], prm[P_AERO_SCALE])
    g_kind = prm[P_GRAVITY]
    g = prm[P_G_CONST] if g_kind == 1.0 else (0.0 if g_kind == 2.0 else prm[P_MU] / (r_ft * r_ft))
    fx = qs * prm[P_CX] + g * l13
    fy = g * l23
    fz = qs * cz + g * l33
    # step 6 (Eq. 3.37)
    u_dot = r * v - q * w + fx
    v_dot = p * w - r * u + fy
    w_dot = q * u - p * v + fz
    # step 7: w_ES (ES relative to inertial, ES axes) and the Euler rates (3.54, 3.55)
    if prm[P_S6] != 0.0:
        w_n = w_e = w_d = 0.0
    else:
        w_n = (lon_dot + omega_ang) * clat
        w_e = -lat_dot
        if prm[P_OMIT_VERTICAL] != 0.0:
            w_d = -omega_ang * slat
        else:
            w_d = -(lon_dot + omega_ang) * slat
    pp = p - (l11 * w_n + l12 * w_e + l13 * w_d)
    qp = q - (l21 * w_n + l22 * w_e + l23 * w_d)
    rp = r - (l31 * w_n + l32 * w_e + l33 * w_d)
    phi_dot = pp + (qp * sf + rp * cf) * st / ct
    theta_dot = qp * cf - rp * sf
    psi_dot = (qp * sf + rp * cf) / ct
    # step 8: Vdot_a,B = Vdot_B + w_B/ES x (L V_er) - L Vdot_er  (3.72, 3.73)
    ud, vd, wd = u_dot, v_dot, w_dot
    if prm[P_DROP_TRANSPORT] == 0.0:
        ud += qp * erz - rp * ery
        vd += rp * erx - pp * erz
        wd += pp * ery - qp * erx
    if prm[P_DROP_VER_DOT] == 0.0:
        ver_dot = omega * (alt_dot * clat - r_ft * slat * lat_dot)
        ud -= l12 * ver_dot
        vd -= l22 * ver_dot
        wd -= l32 * ver_dot
    # step 9
    ca, sa = cos(alpha), sin(alpha)
    beta_dot = (-ud * ca * sb + vd * cb - wd * sa * sb) / v_air
    alpha_dot = (wd * ca - ud * sa) / (v_air * cb)
    # steps 10-11
    dphi = fmod(phi - phi_c + pi, _TWO_PI)
    if dphi < 0.0:
        dphi += _TWO_PI
    dphi -= pi
    k_ang, k_rate = prm[P_K_ANG], prm[P_K_RATE]
    p_dot = prm[P_GX] * q * r + k_ang * dphi + k_rate * phi_dot
    q_dot = prm[P_GY] * r * p + k_ang * (alpha - alpha_c) + k_rate * alpha_dot
    r_dot = prm[P_GZ] * p * q - k_ang * (beta - beta_c) - k_rate * beta_dot
    heat_rate = prm[P_HEAT_K] * sqrt(rho) * v_air * v_air * v_air
    aux = (r_ft, slat, clat, v_n, v_e, v_d, v_air, alpha, beta, alpha_dot, beta_dot, phi_dot,
           rho, a_snd, mach, qbar, cz, qs, l11, l12, l13, l21, l22, l23, l31, l32, l33)
    return (u_dot, v_dot, w_dot, p_dot, q_dot, r_dot, phi_dot, theta_dot, psi_dot,
            alt_dot, lat_dot, lon_dot, heat_rate), aux


def make_derivative(model: ModelOptions, vehicle: GliderVehicle, controller: Controller):
    """Return f(t_s, y, cmd, out=None) -> dy/dt; the same calling convention as production.
    If `out` is a dict it is filled with the derived quantities (slow path, for outputs)."""
    prm = report12_params(model, vehicle, controller)
    omega, cx = model.omega_rad_s, prm[P_CX]          # C_X as flown (cx_scale)
    sqrt, atan2, asin = math.sqrt, math.atan2, math.asin

    def f(t, y, cmd, out=None):
        rates, aux = report12_terms(t, y, cmd, prm)
        if out is not None:
            u, v, w, p, q, r, phi, theta, psi, alt_ft, lat, lon, _heat = y
            (r_ft, slat, clat, v_n, v_e, v_d, v_air, alpha, beta, alpha_dot, beta_dot, phi_dot,
             rho, a_snd, mach, qbar, cz, qs, l11, l12, l13, l21, l22, l23, l31, l32, l33) = aux
            v_rel = sqrt(v_n * v_n + v_e * v_e + v_d * v_d)
            out.update(
                t_s=t, alt_ft=alt_ft, r_ft=r_ft, lat_rad=lat, lon_rad=lon,
                v_n_ft_s=v_n, v_e_ft_s=v_e, v_d_ft_s=v_d, v_rel_ft_s=v_rel, v_air_ft_s=v_air,
                v_inertial_ft_s=sqrt(u * u + v * v + w * w),
                gamma_rad=asin(-v_d / v_rel), heading_rad=atan2(v_e, v_n),
                alpha_rad=alpha, beta_rad=beta, phi_rad=phi, theta_rad=theta, psi_rad=psi,
                alpha_dot_rad_s=alpha_dot, beta_dot_rad_s=beta_dot, phi_dot_rad_s=phi_dot,
                p_rad_s=p, q_rad_s=q, r_rad_s=r,
                p_rel_rad_s=p - (l11 * omega * clat - l13 * omega * slat),
                q_rel_rad_s=q - (l21 * omega * clat - l23 * omega * slat),
                r_rel_rad_s=r - (l31 * omega * clat - l33 * omega * slat),
                rho_slug_ft3=rho, a_ft_s=a_snd, mach=mach, qbar_psf=qbar,
                heat_btu_ft2_s=rates[12], cx=cx, cy=0.0, cz=cz,
                C_body_from_ned=(l11, l12, l13, l21, l22, l23, l31, l32, l33),
                body_force_per_mass_ft_s2=(qs * cx, 0.0, qs * cz),
            )
        return rates

    return f
