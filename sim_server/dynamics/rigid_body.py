"""Generic rigid-body 6-DOF: the NESC check-case vehicle (docs/model/nesc-checkcases.md 1-5, 8).

Same state layout and calling convention as :mod:`sim_server.dynamics.production`, so the
one stepping core (`Simulation`, RK4, quaternion renormalisation) drives it unchanged:

    y = [x, y, z ECI ft, vx, vy, vz ECI ft/s, q0, q1, q2, q3 (C_body_from_eci, scalar
         first), p, q, r inertial body rates rad/s, heat load (unused, stays 0)]

ECI coincides with the Earth-fixed frame at t = 0 (X through latitude 0 / longitude 0, Z the
spin axis) and the Earth turns about Z at omega (0 when rotation is off).

Physics, per evaluation:

- position: geodetic latitude and altitude on the WGS-84 ellipsoid (`wgs84.ecef_to_geodetic`,
  every evaluation) or geocentric ones on a sphere of the scenario's radius; local NED with
  "down" along the ellipsoid normal (the radius on the sphere);
- air-relative velocity v_air = (v - omega x r) - w, with the wind w fixed to the rotating
  Earth and given in NED (constant, altitude profile or the 1962 westerly);
- atmosphere at the geometric altitude above the ellipsoid/sphere (us76 converts to
  geopotential altitude itself, docs/model/nesc-checkcases.md 4);
- aerodynamics of :class:`GenericVehicle`: drag along -v_air, constant body-axis force and
  moment coefficients, damping Clp Clr Cmq Cnp Cnr with b/2V and cbar/2V (V floored,
  docs/model/nesc-checkcases.md 5.2) on the inertial body rates, or on the rates relative to the Earth
  (w - C_body<-ECI (0, 0, omega)) with damping_rates_frame = "earth";
- gravitation in ECI: inverse_square (mu/r^2), j2 (WGS-84 a and J2, `zonal_gravity.gravity_j2`),
  constant (g_constant along local down) or none. Integrated in ECI, so the centrifugal and
  Coriolis terms appear by themselves (docs/model/nesc-checkcases.md 3);
- rotation: I w_dot = M - w x (I w) with the full inertia tensor (products included) and its
  inverse precomputed.

There is no controller: `cmd` is accepted and ignored. `make_derivative` binds every constant
into a closure; the hot path is scalar `math` arithmetic on locals (no numpy, no dicts), and
`out` is filled only when given (slow path, for outputs).
"""
from __future__ import annotations

import math

from sim_server.dynamics import frames
from sim_server.dynamics.frames import C_from_quat, ned_rows_eci, quat_rates
from sim_server.planet import us76 as _us76
from sim_server.planet import wgs84
from sim_server.planet import wind as _wind
from sim_server.planet.zonal_gravity import gravity_j2
from sim_server.scenario.model import (GENERIC_GRAVITY_MODELS, GenericVehicle, InitialState,
                                       ModelOptions)

STATE_NAMES = ("x_eci_ft", "y_eci_ft", "z_eci_ft", "vx_eci_ft_s", "vy_eci_ft_s", "vz_eci_ft_s",
               "q0", "q1", "q2", "q3", "p_rad_s", "q_rad_s", "r_rad_s", "heat_load_btu_ft2")
N_STATE = len(STATE_NAMES)


def planet_geometry(model: ModelOptions) -> tuple[float, float]:
    """(equatorial radius ft, flattening) of the reference surface."""
    if model.shape == "wgs84":
        return wgs84.A_FT, wgs84.F
    if model.shape == "sphere":
        return model.radius_ft, 0.0
    raise ValueError(f"unknown shape {model.shape!r}")


def gravitational_parameter(model: ModelOptions) -> float:
    """mu: the scenario's gm; without one, WGS-84's GM on the ellipsoid, g0 R0^2 on a sphere."""
    if model.gm_ft3_s2 is not None:
        return model.gm_ft3_s2
    if model.shape == "wgs84":
        return wgs84.MU_FT3_S2
    return model.mu_ft3_s2


def geodetic_altitude_ft(model: ModelOptions, y) -> float:
    """Altitude above the reference surface (geodetic on WGS-84) of a state vector."""
    a_ft, f = planet_geometry(model)
    if f == 0.0:
        return math.sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2]) - a_ft
    return wgs84.ecef_to_geodetic(y[0], y[1], y[2], a_ft, f)[2]


def _inverse_inertia(v: GenericVehicle):
    """The inertia tensor (products with the minus sign, see GenericVehicle) and its inverse."""
    a, b, c = v.ixx_slug_ft2, v.iyy_slug_ft2, v.izz_slug_ft2
    d, e, f = -v.ixy_slug_ft2, -v.ixz_slug_ft2, -v.iyz_slug_ft2
    tensor = (a, d, e, d, b, f, e, f, c)
    # cofactors of the symmetric matrix [[a, d, e], [d, b, f], [e, f, c]]
    c11 = b * c - f * f
    c12 = e * f - d * c
    c13 = d * f - b * e
    c22 = a * c - e * e
    c23 = d * e - a * f
    c33 = a * b - d * d
    det = a * c11 + d * c12 + e * c13
    if not (a > 0.0 and c33 > 0.0 and det > 0.0):
        raise ValueError("the inertia tensor is not positive definite")
    inv = (c11 / det, c12 / det, c13 / det, c12 / det, c22 / det, c23 / det,
           c13 / det, c23 / det, c33 / det)
    return tensor, inv


def _atmosphere(name: str):
    """alt_ft -> (T_R, p_psf, rho_slug_ft3, a_ft_s); T and p are None where a model has none."""
    if name == "us76":
        return _us76.us76
    if name == "ussa62_isothermal_180k":
        return _us76.ussa62_isothermal_180k
    from sim_server.dynamics.production import _atmosphere_pair
    pair = _atmosphere_pair(name)

    def full(alt_ft, _pair=pair):
        rho, a = _pair(alt_ft)
        return None, None, rho, a
    return full


def make_derivative(model: ModelOptions, vehicle: GenericVehicle, controller=None):
    """Return f(t_s, y, cmd, out=None) -> dy/dt for the generic rigid body (cmd is ignored)."""
    if model.formulation != "production":
        raise ValueError("the generic vehicle uses formulation = production (ECI/quaternion)")
    if model.gravity not in GENERIC_GRAVITY_MODELS:
        raise ValueError(f"gravity {model.gravity!r} is not available for the generic vehicle "
                         f"(expected one of {', '.join(GENERIC_GRAVITY_MODELS)})")
    if model.simplifications or model.omit_transport_vertical:
        raise ValueError("the report's simplifications do not apply to the generic vehicle")
    a_ft, flat = planet_geometry(model)
    ellipsoid = flat != 0.0
    e2 = flat * (2.0 - flat)
    mu = gravitational_parameter(model)
    j2 = wgs84.J2
    j2_a_ft = wgs84.A_FT
    g_kind = model.gravity
    g_const = model.g_constant_ft_s2
    omega = model.omega_rad_s
    atmosphere = _atmosphere(model.atmosphere)
    to_geodetic = wgs84.ecef_to_geodetic

    wk = model.wind.kind
    if wk not in ("none", "constant", "profile", "navtradevcen_1962"):
        raise ValueError(f"unknown wind kind {wk!r}")
    w_const_n, w_const_e, w_const_d = model.wind.constant_ned_ft_s if wk == "constant" \
        else (0.0, 0.0, 0.0)
    w_profile = tuple(tuple(float(c) for c in row) for row in model.wind.profile)
    wind_profile = _wind.wind_profile_ned
    wind_1962 = _wind.wind_navtradevcen_1962
    if wk == "profile" and not w_profile:
        raise ValueError("wind kind = profile needs at least one profile point")
    wind_none, wind_profile_on, wind_1962_on = wk == "none", wk == "profile", \
        wk == "navtradevcen_1962"

    mass = vehicle.mass_slug
    inv_m = 1.0 / mass
    tensor, inv = _inverse_inertia(vehicle)
    jxx, jxy, jxz, _jyx, jyy, jyz, _jzx, _jzy, jzz = tensor
    i11, i12, i13, i21, i22, i23, i31, i32, i33 = inv
    s_ref = vehicle.ref_area_ft2
    b_ref = vehicle.span_ft
    c_ref = vehicle.chord_ft
    cd = vehicle.cd
    cx0, cy0, cz0 = vehicle.cx, vehicle.cy, vehicle.cz
    cl0, cm0, cn0 = vehicle.c_l, vehicle.c_m, vehicle.c_n
    clp, clr, cmq, cnp, cnr = vehicle.clp, vehicle.clr, vehicle.cmq, vehicle.cnp, vehicle.cnr
    v_floor = vehicle.rate_airspeed_floor_ft_s
    if vehicle.damping_rates_frame not in ("inertial", "earth"):
        raise ValueError(f"unknown damping_rates_frame {vehicle.damping_rates_frame!r}")
    om_damp = omega if vehicle.damping_rates_frame == "earth" else 0.0
    has_moments = any(c != 0.0 for c in (cl0, cm0, cn0, clp, clr, cmq, cnp, cnr))
    sqrt, sin, cos, atan2 = math.sqrt, math.sin, math.cos, math.atan2

    def f(t, y, cmd, out=None):
        x, yy, z, vx, vy, vz, q0, q1, q2, q3, p, q, r, _heat = y

        # --- position: latitude (geodetic on the ellipsoid), altitude, NED rows in ECI
        rxy = sqrt(x * x + yy * yy)
        if ellipsoid:
            lat, _lon, alt = to_geodetic(x, yy, z, a_ft, flat)
            slat = sin(lat)
            clat = cos(lat)
        else:
            r_c = sqrt(rxy * rxy + z * z)
            alt = r_c - a_ft
            slat = z / r_c
            clat = rxy / r_c
        # (the inertial longitude: NED depends on it only)
        clon, slon, n0, n1, n2, e0, e1, d0, d1, d2 = ned_rows_eci(x, yy, rxy, slat, clat)

        # --- velocity relative to the Earth (ECI components), and the wind
        vrx = vx + omega * yy
        vry = vy - omega * x
        vrz = vz
        if wind_none:
            vax, vay, vaz = vrx, vry, vrz
            wn = we = wd = 0.0
        else:
            if wind_profile_on:
                wn, we, wd = wind_profile(alt, w_profile)
            elif wind_1962_on:
                wn, we, wd = wind_1962(alt, atan2(slat, clat))
            else:
                wn, we, wd = w_const_n, w_const_e, w_const_d
            vax = vrx - (n0 * wn + e0 * we + d0 * wd)
            vay = vry - (n1 * wn + e1 * we + d1 * wd)
            vaz = vrz - (n2 * wn + d2 * wd)

        # --- attitude: C_body_from_eci from the quaternion
        c11, c12, c13, c21, c22, c23, c31, c32, c33 = C_from_quat((q0, q1, q2, q3))
        ua = c11 * vax + c12 * vay + c13 * vaz
        va = c21 * vax + c22 * vay + c23 * vaz
        wa = c31 * vax + c32 * vay + c33 * vaz
        v_air = sqrt(ua * ua + va * va + wa * wa)

        # --- atmosphere and aerodynamics (body axes, lbf and ft lbf)
        temp_r, press, rho, a_snd = atmosphere(alt)
        qs = 0.5 * rho * v_air * v_air * s_ref
        fx = qs * cx0
        fy = qs * cy0
        fz = qs * cz0
        if v_air > 0.0:
            kd = qs * cd / v_air
            fx -= kd * ua
            fy -= kd * va
            fz -= kd * wa
        if has_moments:
            vf = v_air if v_air > v_floor else v_floor
            kb = 0.5 * b_ref / vf
            kc = 0.5 * c_ref / vf
            pd = p - c13 * om_damp         # rates in the damping terms (inertial: om_damp 0)
            qd = q - c23 * om_damp
            rd = r - c33 * om_damp
            ml = qs * b_ref * (cl0 + (clp * pd + clr * rd) * kb)
            mm = qs * c_ref * (cm0 + cmq * qd * kc)
            mn = qs * b_ref * (cn0 + (cnp * pd + cnr * rd) * kb)
        else:
            ml = mm = mn = 0.0

        # --- gravitation (mass attraction only), ECI
        if g_kind == "j2":
            gx, gy, gz = gravity_j2(x, yy, z, mu, j2_a_ft, j2)
        elif g_kind == "inverse_square":
            r2 = rxy * rxy + z * z
            gk = -mu / (r2 * sqrt(r2))
            gx, gy, gz = gk * x, gk * yy, gk * z
        elif g_kind == "constant":
            gx, gy, gz = g_const * d0, g_const * d1, g_const * d2
        else:
            gx = gy = gz = 0.0

        # --- translational acceleration in ECI: C^T F / m + g
        ax = (c11 * fx + c21 * fy + c31 * fz) * inv_m + gx
        ay = (c12 * fx + c22 * fy + c32 * fz) * inv_m + gy
        az = (c13 * fx + c23 * fy + c33 * fz) * inv_m + gz

        # --- rotational: I w_dot = M - w x (I w)
        hx = jxx * p + jxy * q + jxz * r
        hy = jxy * p + jyy * q + jyz * r
        hz = jxz * p + jyz * q + jzz * r
        tx = ml - (q * hz - r * hy)
        ty = mm - (r * hx - p * hz)
        tz = mn - (p * hy - q * hx)
        p_dot = i11 * tx + i12 * ty + i13 * tz
        q_dot = i21 * tx + i22 * ty + i23 * tz
        r_dot = i31 * tx + i32 * ty + i33 * tz

        # --- quaternion kinematics for C_body_from_eci with inertial body rates
        q0_dot, q1_dot, q2_dot, q3_dot = quat_rates(q0, q1, q2, q3, p, q, r)

        if out is not None:
            _fill_outputs(out, t, y, (alt, slat, clat, clon, slon, vrx, vry, vrz),
                          (wn, we, wd), (ua, va, wa, v_air), (temp_r, press, rho, a_snd),
                          (qs, fx, fy, fz, ml, mm, mn), (gx, gy, gz), (ax, ay, az),
                          (c11, c12, c13, c21, c22, c23, c31, c32, c33),
                          omega, a_ft, e2, s_ref, inv_m)
        return (vx, vy, vz, ax, ay, az, q0_dot, q1_dot, q2_dot, q3_dot,
                p_dot, q_dot, r_dot, 0.0)

    return f


def _fill_outputs(out: dict, t: float, y, pos, wind_ned, air, atmos, aero, grav, acc, c_b_eci,
                  omega: float, a_ft: float, e2: float, s_ref: float, inv_m: float) -> None:
    """Slow path: the derived quantities of one evaluation (production.py's keys and more)."""
    alt, slat, clat, clon, slon, vrx, vry, vrz = pos
    wn, we, wd = wind_ned
    ua, va, wa, v_air = air
    temp_r, press, rho, a_snd = atmos
    qs, fx, fy, fz, ml, mm, mn = aero
    gx, gy, gz = grav
    ax, ay, az = acc
    c11, c12, c13, c21, c22, c23, c31, c32, c33 = c_b_eci
    x, yy, z, vx, vy, vz, _q0, _q1, _q2, _q3, p, q, r, _heat = y
    sqrt, atan2, asin = math.sqrt, math.atan2, math.asin
    n = (-slat * clon, -slat * slon, clat)
    e = (-slon, clon, 0.0)
    d = (-clat * clon, -clat * slon, -slat)
    v_n = n[0] * vrx + n[1] * vry + n[2] * vrz
    v_e = e[0] * vrx + e[1] * vry
    v_d = d[0] * vrx + d[1] * vry + d[2] * vrz
    v_rel = sqrt(v_n * v_n + v_e * v_e + v_d * v_d)

    # C_body_from_ned = C_body_from_eci C_ned_from_eci^T, and its Euler angles
    l11 = c11 * n[0] + c12 * n[1] + c13 * n[2]
    l12 = c11 * e[0] + c12 * e[1]
    l13 = c11 * d[0] + c12 * d[1] + c13 * d[2]
    l21 = c21 * n[0] + c22 * n[1] + c23 * n[2]
    l22 = c21 * e[0] + c22 * e[1]
    l23 = c21 * d[0] + c22 * d[1] + c23 * d[2]
    l31 = c31 * n[0] + c32 * n[1] + c33 * n[2]
    l32 = c31 * e[0] + c32 * e[1]
    l33 = c31 * d[0] + c32 * d[1] + c33 * d[2]
    c_b_ned = (l11, l12, l13, l21, l22, l23, l31, l32, l33)
    phi, theta, psi = frames.euler_from_C_body_from_ned(c_b_ned)

    # air-relative angles and their rates (the wind's own rate of change is left out)
    if v_air > 0.0:
        alpha = atan2(wa, ua)
        sb = max(-1.0, min(1.0, va / v_air))
        beta = asin(sb)
        bx = ax + omega * vy
        by = ay - omega * vx
        ud = c11 * bx + c12 * by + c13 * az - (q * wa - r * va)
        vd = c21 * bx + c22 * by + c23 * az - (r * ua - p * wa)
        wd_ = c31 * bx + c32 * by + c33 * az - (p * va - q * ua)
        uw2 = ua * ua + wa * wa
        alpha_dot = (ua * wd_ - wa * ud) / uw2 if uw2 > 0.0 else 0.0
        v_dot = (ua * ud + va * vd + wa * wd_) / v_air
        cb = math.cos(beta)
        beta_dot = (vd - sb * v_dot) / (v_air * cb) if cb > 0.0 else 0.0
    else:
        alpha = beta = alpha_dot = beta_dot = 0.0

    # rotation of NED relative to inertial space, in NED: [(lon_dot + omega) cos lat,
    # -lat_dot, -(lon_dot + omega) sin lat] with the ellipsoid's radii of curvature
    w_ = 1.0 - e2 * slat * slat
    r_n = a_ft / sqrt(w_)                       # prime vertical
    r_m = r_n * (1.0 - e2) / w_                 # meridian
    lat_dot = v_n / (r_m + alt)
    lon_dot = v_e / ((r_n + alt) * clat) if clat > 0.0 else 0.0
    w_nn = (lon_dot + omega) * clat
    w_ne = -lat_dot
    w_nd = -(lon_dot + omega) * slat
    pp = p - (l11 * w_nn + l12 * w_ne + l13 * w_nd)     # body w.r.t. NED
    qp = q - (l21 * w_nn + l22 * w_ne + l23 * w_nd)
    rp = r - (l31 * w_nn + l32 * w_ne + l33 * w_nd)
    c_theta = math.cos(theta)
    if c_theta > 1e-12:
        phi_dot = pp + (qp * math.sin(phi) + rp * math.cos(phi)) * math.tan(theta)
    else:
        phi_dot = 0.0

    th = omega * t
    ct, st = math.cos(th), math.sin(th)
    pos_ecef = (ct * x + st * yy, -st * x + ct * yy, z)
    lat_out = atan2(slat, clat)
    lon_ecef = atan2(pos_ecef[1], pos_ecef[0])
    qbar = qs / s_ref
    g_mag = sqrt(gx * gx + gy * gy + gz * gz)
    out.update(
        t_s=t, alt_ft=alt, r_ft=sqrt(x * x + yy * yy + z * z), lat_rad=lat_out, lon_rad=lon_ecef,
        v_n_ft_s=v_n, v_e_ft_s=v_e, v_d_ft_s=v_d, v_rel_ft_s=v_rel, v_air_ft_s=v_air,
        v_inertial_ft_s=sqrt(vx * vx + vy * vy + vz * vz),
        gamma_rad=asin(max(-1.0, min(1.0, -v_d / v_rel))) if v_rel > 0.0 else 0.0,
        heading_rad=atan2(v_e, v_n),
        alpha_rad=alpha, beta_rad=beta, phi_rad=phi, theta_rad=theta, psi_rad=psi,
        alpha_dot_rad_s=alpha_dot, beta_dot_rad_s=beta_dot, phi_dot_rad_s=phi_dot,
        p_rad_s=p, q_rad_s=q, r_rad_s=r,
        p_rel_rad_s=p - (l11 * omega * clat - l13 * omega * slat),
        q_rel_rad_s=q - (l21 * omega * clat - l23 * omega * slat),
        r_rel_rad_s=r - (l31 * omega * clat - l33 * omega * slat),
        rho_slug_ft3=rho, a_ft_s=a_snd, mach=v_air / a_snd, qbar_psf=qbar,
        heat_btu_ft2_s=0.0,
        cx=fx / qs if qs > 0.0 else 0.0, cy=fy / qs if qs > 0.0 else 0.0,
        cz=fz / qs if qs > 0.0 else 0.0,
        C_body_from_ned=c_b_ned,
        body_force_per_mass_ft_s2=(fx * inv_m, fy * inv_m, fz * inv_m),
        # NESC / generic-vehicle extras (unit-suffixed; outputs.py passes them through)
        pos_ecef_ft=pos_ecef,
        pos_eci_ft=(x, yy, z), vel_eci_ft_s=(vx, vy, vz),
        wind_ned_ft_s=(wn, we, wd),
        local_gravity_ft_s2=g_mag,
        temperature_r=temp_r, pressure_psf=press,
        aero_force_body_lbf=(fx, fy, fz), aero_moment_body_ft_lbf=(ml, mm, mn),
        climb_rate_ft_s=-v_d,
    )


def initial_state(ic: InitialState, model: ModelOptions) -> list[float]:
    """ECI state at t = 0 from the NESC initial-condition form (docs/model/nesc-checkcases.md 1 and 8).

    Position: ECEF from geodetic latitude/longitude/altitude (ECI = ECEF at t = 0). Velocity:
    v_ECI = C_ECI<-NED v_NED + omega x r. Attitude: C_body<-NED from the 3-2-1 Euler angles.
    Rates: with rates_frame = "earth", omega_b_inertial = omega_b + C_body<-ECI (0, 0, omega).
    """
    if ic.form != "nesc":
        raise ValueError('the generic vehicle needs initial.form = "nesc"')
    a_ft, flat = planet_geometry(model)
    lat, lon = ic.latitude_rad, ic.longitude_rad
    x, y, z = wgs84.geodetic_to_ecef(lat, lon, ic.altitude_ft, a_ft, flat)
    c_ned_ecef = wgs84.C_ned_from_ecef(lat, lon)
    vx, vy, vz = frames.mat_vec(frames.mat_t(c_ned_ecef), ic.velocity_ned_ft_s)
    om = model.omega_rad_s
    vx, vy = vx - om * y, vy + om * x
    c_b_ned = frames.C_body_from_ned_euler(ic.roll_rad, ic.pitch_rad, ic.yaw_rad)
    c_b_eci = frames.mat_mul(c_b_ned, c_ned_ecef)
    quat = frames.quat_from_C(c_b_eci)
    p, q, r = ic.body_rates_rad_s
    if ic.rates_frame == "earth":
        dp, dq, dr = frames.mat_vec(c_b_eci, (0.0, 0.0, om))
        p, q, r = p + dp, q + dq, r + dr
    elif ic.rates_frame != "inertial":
        raise ValueError(f"unknown rates_frame {ic.rates_frame!r}")
    return [x, y, z, vx, vy, vz, *quat, p, q, r, 0.0]
