"""Variable-mass 6-DOF boost derivative (Martinsen 1968 eqs. 14-25; docs/model/boost.md section 6).

State (19 floats, `STATE_NAMES`): inertial position ft and velocity ft/s (x to the vernal
equinox, z north; Greenwich on +x at t = 0), body-axis angular momentum H_xi, H_eta, H_zeta
(slug ft^2/s; the thesis integrates H, not omega), the inertial components of the body unit
vectors xi (roll, forward), eta (pitch, out of the left wing), zeta (= xi x eta), and the
mass in slugs.

cmd = (stage_index, delta_theta_rad, delta_psi_rad, delta_phi_rad, thrust_on), held over a
step (docs/model/boost.md 13, G17). Thrust, mass properties (Table 4, linear in W), J2-J6 gravity, the USSA-62
atmosphere held at 180.65 K above 79 km' and the Mach-table aerodynamics are evaluated at
every RK stage. Scalar ``math`` only, constants bound in closures, no dicts in the hot path;
if `out` is a dict it receives the auxiliary quantities (not on the hot path).
"""
from __future__ import annotations

import math

from sim_server.boost import orbital
from sim_server.boost.aero import mach_coefficients
from sim_server.boost.propulsion import burn, flow_per_lb
from sim_server.boost.vehicle import G0, IN_FT, TABLE4_IXX, TABLE4_IYY, TABLE4_W, \
    TABLE4_XCG_IN, interp
from sim_server.planet import zonal_gravity as zg
from sim_server.planet.us76 import ussa62_isothermal_180k

STATE_NAMES = ("x_ft", "y_ft", "z_ft", "vx_ft_s", "vy_ft_s", "vz_ft_s",
               "h_xi", "h_eta", "h_zeta",
               "xi_x", "xi_y", "xi_z", "eta_x", "eta_y", "eta_z", "zeta_x", "zeta_y", "zeta_z",
               "mass_slug")
N_STATE = len(STATE_NAMES)


def ellipsoid_radius(x, y, z, a=orbital.A_E, f=orbital.F_E):
    """Radius ft of the reference ellipsoid along the geocentric radial through (x, y, z)."""
    b = a * (1.0 - f)
    e2 = f * (2.0 - f)
    rxy2 = x * x + y * y
    c2 = rxy2 / (rxy2 + z * z)
    return b / math.sqrt(1.0 - e2 * c2)


def make_derivative(vehicle, mu=orbital.MU, a_e=orbital.A_E, omega_e=orbital.OMEGA_E,
                    j=(zg.KOZAI1964_J2, zg.KOZAI1964_J3, zg.KOZAI1964_J4, zg.KOZAI1964_J5,
                       zg.KOZAI1964_J6), atmosphere=ussa62_isothermal_180k):
    """Return f(t, y, cmd, out=None) -> tuple dy/dt for `vehicle` (a BoostVehicle)."""
    sqrt, sin, cos, atan2 = math.sqrt, math.sin, math.cos, math.atan2
    grav = zg.gravity_zonal
    j2, j3, j4, j5, j6 = j
    b_e = a_e * (1.0 - orbital.F_E)
    e2 = orbital.F_E * (2.0 - orbital.F_E)
    tw, tix, tiy, txcg = TABLE4_W, TABLE4_IXX, TABLE4_IYY, tuple(v * IN_FT for v in TABLE4_XCG_IN)
    # per stage: (t_ign, burn_time, tb, T_vac, A_e, 1/(g0 Isp), x_N, R, S, mach, C_A,
    #             mach_cn, C_Na, mach_cp, X_CP, C_N2, C_PB)
    stages = tuple((s.ignition_s, s.burn_time_s, s.thrust_tb_s, s.thrust_vac_lb,
                    s.exit_area_ft2, flow_per_lb(s), s.x_nozzle_ft, s.roll_arm_ft,
                    s.ref_area_ft2, s.mach, s.c_a, s.mach_cn, s.c_n_alpha, s.mach_cp,
                    s.x_cp_ft, s.c_n2, s.c_pb) for s in vehicle.stages)

    def f(t, y, cmd, out=None):
        (x, yy, z, vx, vy, vz, hxi, heta, hzeta,
         xx, xy, xz, ex, ey, ez, zx, zy, zz, m) = y
        k_stage, d_th, d_ps, d_ph, thrust_on = cmd
        (t_ign, t_burn, tb_pts, tv_pts, a_exit, k_flow, x_n, r_roll, s_ref, mach_ca, c_a_t,
         mach_cn, cna_t, mach_cp, xcp_t, c_n2, c_pb) = stages[k_stage]

        rxy2 = x * x + yy * yy
        r2 = rxy2 + z * z
        r = sqrt(r2)
        alt = r - b_e / sqrt(1.0 - e2 * rxy2 / r2)
        temp_r, p_a, rho, a_snd = atmosphere(alt)

        # relative wind, eq. (8)
        wx = vx + omega_e * yy
        wy = vy - omega_e * x
        wz = vz
        v_rw = sqrt(wx * wx + wy * wy + wz * wz)
        mach = v_rw / a_snd
        qbar = 0.5 * rho * v_rw * v_rw

        # propulsion (the driver sets thrust_on = 0 once the stage has burnt out)
        if thrust_on:
            thr, t_vac, mdot = burn(t - t_ign, t_burn, tb_pts, tv_pts, a_exit, k_flow, p_a)
        else:
            t_vac = thr = mdot = 0.0

        # mass properties (Table 4, linear in W)
        w = m * G0
        i_xx = interp(tw, tix, w)
        i_yy = interp(tw, tiy, w)
        x_cg = interp(tw, txcg, w)

        # aerodynamics, eqs. (6)-(13): body components of the relative wind
        u_xi = wx * xx + wy * xy + wz * xz
        u_eta = wx * ex + wy * ey + wz * ez
        u_zeta = wx * zx + wy * zy + wz * zz
        v_perp = sqrt(u_eta * u_eta + u_zeta * u_zeta)
        c_a, c_na, x_cp = mach_coefficients(mach, mach_ca, c_a_t, mach_cn, cna_t, mach_cp, xcp_t)
        qs = qbar * s_ref
        alpha_t = atan2(v_perp, u_xi)
        if v_perp > 1e-12 * (v_rw + 1.0):
            f_n = (c_na * alpha_t + c_n2 * alpha_t * alpha_t) * qs
            f_neta = -f_n * u_eta / v_perp
            f_nzeta = -f_n * u_zeta / v_perp
        else:
            f_neta = f_nzeta = 0.0

        # thrust components and body force sums, eq. (14)
        sth, cth = sin(d_th), cos(d_th)
        sps, cps = sin(d_ps), cos(d_ps)
        t_xi = thr * cth * cps
        t_zeta = thr * sth
        t_eta = -thr * sps
        f_xi = t_xi - c_a * qs - c_pb * qs      # base pressure on S_B = S
        f_eta = t_eta + f_neta
        f_zeta = t_zeta + f_nzeta

        gx, gy, gz = grav(x, yy, z, mu, a_e, j2, j3, j4, j5, j6)
        im = 1.0 / m
        ax = gx + (f_xi * xx + f_eta * ex + f_zeta * zx) * im
        ay = gy + (f_xi * xy + f_eta * ey + f_zeta * zy) * im
        az = gz + (f_xi * xz + f_eta * ez + f_zeta * zz) * im

        # moments, eq. (25), and Euler's equations in H, eq. (24)
        l_n = x_n - x_cg
        l_cp = x_cp - x_cg
        m_xi = thr * r_roll * sin(d_ph)
        m_eta = t_zeta * l_n + f_nzeta * l_cp
        m_zeta = -t_eta * l_n - f_neta * l_cp
        w_xi = hxi / i_xx
        w_eta = heta / i_yy
        w_zeta = hzeta / i_yy
        hd_xi = m_xi                                   # I_eta = I_zeta
        hd_eta = m_eta - hzeta * hxi * (1.0 / i_yy - 1.0 / i_xx)
        hd_zeta = m_zeta - hxi * heta * (1.0 / i_xx - 1.0 / i_yy)

        if out is not None:
            out.update(alt_ft=alt, r_ft=r, v_rw_ft_s=v_rw, wind=(wx, wy, wz), mach=mach,
                       qbar_psf=qbar, p_a_psf=p_a, thrust_lb=thr, thrust_vac_lb=t_vac,
                       weight_lb=w, i_xx=i_xx, i_yy=i_yy, x_cg_ft=x_cg, x_cp_ft=x_cp,
                       x_n_ft=x_n, roll_arm_ft=r_roll, ref_area_ft2=s_ref, c_a=c_a,
                       c_n_alpha=c_na, alpha_t_rad=alpha_t, w_body=(w_xi, w_eta, w_zeta),
                       f_n_body=(f_neta, f_nzeta), temp_r=temp_r)

        return (vx, vy, vz, ax, ay, az, hd_xi, hd_eta, hd_zeta,
                w_zeta * ex - w_eta * zx, w_zeta * ey - w_eta * zy, w_zeta * ez - w_eta * zz,
                w_xi * zx - w_zeta * xx, w_xi * zy - w_zeta * xy, w_xi * zz - w_zeta * xz,
                w_eta * xx - w_xi * ex, w_eta * xy - w_xi * ey, w_eta * xz - w_xi * ez,
                mdot)

    return f
