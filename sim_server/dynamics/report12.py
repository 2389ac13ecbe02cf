"""Reference formulation: the report's 12-state Euler / latitude / longitude equations.

State (13 floats, `STATE_NAMES`): body components u, v, w of the inertial velocity ft/s,
inertial body rates p, q, r rad/s, Euler angles phi, theta, psi rad (psi unwrapped), altitude
ft, geocentric latitude and longitude rad, integrated heat BTU/ft^2. The programme order is
that of docs/model/reentry.md section 4, steps 1-11 (Eqs. 3.37-3.81).

This formulation exists to reproduce the published tables: with `omit_transport_vertical` it
drops -lon_dot sin(lat) from the whole w_ES/E vector (13.2, 13.4.1), which the report's results
need. It also expresses the S5 and S6 variants of Table 6.1. It is singular at the poles and at
theta = +-90 deg, like the original; production uses `production.py`.
"""
from __future__ import annotations

import math

from sim_server.dynamics.production import _atmosphere_pair
from sim_server.scenario.model import Controller, GliderVehicle, ModelOptions

STATE_NAMES = ("u_ft_s", "v_ft_s", "w_ft_s", "p_rad_s", "q_rad_s", "r_rad_s",
               "phi_rad", "theta_rad", "psi_rad", "alt_ft", "lat_rad", "lon_rad",
               "heat_load_btu_ft2")
N_STATE = len(STATE_NAMES)
_TWO_PI = 2.0 * math.pi


def make_derivative(model: ModelOptions, vehicle: GliderVehicle, controller: Controller):
    """Return f(t_s, y, cmd, out=None) -> dy/dt; the same calling convention as production."""
    if model.shape != "sphere":
        raise ValueError("report_12state is a spherical-earth formulation")
    if model.gravity not in ("inverse_square", "constant", "none"):
        raise ValueError(f"gravity {model.gravity!r} is not available in report_12state")
    if model.wind.kind != "none":
        raise ValueError("winds are not modelled in report_12state (the report never used them)")
    omega = model.omega_rad_s
    r0_ft = model.radius_ft
    g0 = model.g0_ft_s2
    mu = model.mu_ft3_s2
    constant_g = model.gravity == "constant"
    no_gravity = model.gravity == "none"
    g_const = model.g_constant_ft_s2
    rho_and_sound = _atmosphere_pair(model.atmosphere)
    simp = set(model.simplifications)
    drop_ver_dot = "s1_drop_ver_dot" in simp or "s2_drop_transport_ver" in simp
    drop_transport = "s2_drop_transport_ver" in simp
    s5 = "s5_omega_e_equals_omega" in simp
    s6 = "s6_omega_bes_equals_omega" in simp
    omit_vertical = model.omit_transport_vertical
    # S5: Omega dropped from the angular equations only (Eq. 6.2).
    omega_ang = 0.0 if s5 else omega

    aero_scale = g0 / vehicle.wing_loading_psf
    cx = vehicle.cx
    cz0, cz1, cz1m = vehicle.cz0, vehicle.cz1, vehicle.cz1m
    cz2, cz2m = vehicle.cz2, vehicle.cz2m
    mach_floor = vehicle.mach_floor
    heat_k = vehicle.heating_k / math.sqrt(vehicle.nose_radius_ft)
    gx_i, gy_i, gz_i = vehicle.gx, vehicle.gy, vehicle.gz
    wn, zeta = controller.wn_rad_s, controller.zeta
    k_ang = -wn * wn
    k_rate = -2.0 * zeta * wn
    if not controller.enabled:
        k_ang = k_rate = 0.0
    sqrt, atan2, asin, sin, cos, fabs, fmod = (math.sqrt, math.atan2, math.asin, math.sin,
                                              math.cos, math.fabs, math.fmod)
    pi = math.pi

    def f(t, y, cmd, out=None):
        u, v, w, p, q, r, phi, theta, psi, alt_ft, lat, lon, _heat = y
        alpha_c, beta_c, phi_c = cmd
        # step 1
        r_ft = r0_ft + alt_ft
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
        rho, a_snd = rho_and_sound(alt_ft)
        qbar = 0.5 * rho * v_air * v_air
        mach = v_air / a_snd
        m_eff = mach if mach > mach_floor else mach_floor
        cz = cz0 - (cz1 + cz1m / m_eff) * alpha - (cz2 + cz2m / m_eff) * alpha * fabs(alpha)
        qs = qbar * aero_scale
        g = g_const if constant_g else (0.0 if no_gravity else mu / (r_ft * r_ft))
        fx = qs * cx + g * l13
        fy = g * l23
        fz = qs * cz + g * l33
        # step 6 (Eq. 3.37)
        u_dot = r * v - q * w + fx
        v_dot = p * w - r * u + fy
        w_dot = q * u - p * v + fz
        # step 7: w_ES (ES relative to inertial, ES axes) and the Euler rates (3.54, 3.55)
        if s6:
            w_n = w_e = w_d = 0.0
        else:
            w_n = (lon_dot + omega_ang) * clat
            w_e = -lat_dot
            w_d = -omega_ang * slat if omit_vertical else -(lon_dot + omega_ang) * slat
        pp = p - (l11 * w_n + l12 * w_e + l13 * w_d)
        qp = q - (l21 * w_n + l22 * w_e + l23 * w_d)
        rp = r - (l31 * w_n + l32 * w_e + l33 * w_d)
        phi_dot = pp + (qp * sf + rp * cf) * st / ct
        theta_dot = qp * cf - rp * sf
        psi_dot = (qp * sf + rp * cf) / ct
        # step 8: Vdot_a,B = Vdot_B + w_B/ES x (L V_er) - L Vdot_er  (3.72, 3.73)
        ud, vd, wd = u_dot, v_dot, w_dot
        if not drop_transport:
            ud += qp * erz - rp * ery
            vd += rp * erx - pp * erz
            wd += pp * ery - qp * erx
        if not drop_ver_dot:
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
        p_dot = gx_i * q * r + k_ang * dphi + k_rate * phi_dot
        q_dot = gy_i * r * p + k_ang * (alpha - alpha_c) + k_rate * alpha_dot
        r_dot = gz_i * p * q - k_ang * (beta - beta_c) - k_rate * beta_dot
        heat_rate = heat_k * sqrt(rho) * v_air * v_air * v_air

        if out is not None:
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
                heat_btu_ft2_s=heat_rate, cx=cx, cy=0.0, cz=cz,
                C_body_from_ned=(l11, l12, l13, l21, l22, l23, l31, l32, l33),
                body_force_per_mass_ft_s2=(qs * cx, 0.0, qs * cz),
            )
        return (u_dot, v_dot, w_dot, p_dot, q_dot, r_dot, phi_dot, theta_dot, psi_dot,
                alt_dot, lat_dot, lon_dot, heat_rate)

    return f
