"""Production formulation: Cartesian inertial position/velocity and a quaternion attitude.

State vector (14 floats, `STATE_NAMES`): ECI position ft, ECI velocity ft/s, the quaternion of
C_body_from_eci (scalar first), inertial body rates p, q, r rad/s, integrated stagnation heat
BTU/ft^2. ECI coincides with the earth-fixed frame at t = 0 (longitude 0 on the x axis).

This is the same physics as the report's 12-state form (docs/model/reentry.md 4, steps 1-11) in
other coordinates (13.4, "Production formulation"): no polar or vertical-attitude singularity
in the state, and the complete transport rate. The Euler angles, alpha, beta and their rates
are computed outputs that the ideal controller (section 6) acts on.

The derivative is one plain-Python function, `production_terms(t, y, cmd, prm)`, of the state,
the commands in force and a flat parameter vector (`production_params`): scalar `math` calls and
arithmetic only (CPU-independent results), no numpy, no dicts, no closures. CPython runs it as the
reference kernel; `sim_server.kernel` compiles the very same function with numba (no fastmath, no
FMA contraction), so there is one formula in one home. `make_derivative` wraps it in the
`f(t, y, cmd, out=None)` convention the other formulations share.
"""
from __future__ import annotations

import math

from sim_server.dynamics.frames import C_from_quat, ned_rows_eci, quat_rates
from sim_server.kernel.mathfns import fmod, new_vector
from sim_server.outputs import N_RAW, R_C, R_ECEF, R_HAS_ECEF, RAW_KEYS
from sim_server.planet import atmosphere_1962, wgs84
from sim_server.planet.atmosphere_1962 import rho_and_sound as rho_and_sound_1962
from sim_server.planet.us76 import us76 as us76_atmosphere
from sim_server.planet.planets import Planet
from sim_server.planet.us76 import ussa62_isothermal_180k
from sim_server.planet.wgs84 import geodetic_lat_alt
from sim_server.planet.zonal_gravity import gravity_j2
from sim_server.scenario.model import Controller, GliderVehicle, ModelOptions

STATE_NAMES = ("x_eci_ft", "y_eci_ft", "z_eci_ft", "vx_eci_ft_s", "vy_eci_ft_s", "vz_eci_ft_s",
               "q0", "q1", "q2", "q3", "p_rad_s", "q_rad_s", "r_rad_s", "heat_load_btu_ft2")
N_STATE = len(STATE_NAMES)

_TWO_PI = 2.0 * math.pi

# atmosphere codes in the parameter vector
ATM_1962, ATM_VACUUM, ATM_US76, ATM_USSA62 = 0, 1, 2, 3
_ATM_CODES = {"navtradevcen_1962": ATM_1962, "vacuum": ATM_VACUUM, "us76": ATM_US76,
              "ussa62_isothermal_180k": ATM_USSA62}

# the parameter vector of `production_terms` (production_params builds it). P_R0 is the
# sphere's radius or the ellipsoid's equatorial radius; P_ELLIPSOID 1.0 selects the
# ellipsoid's equations (geodetic latitude and altitude, docs/model/planet.md 3) with
# flattening P_FLAT; P_J2 and its reference radius P_J2_A the J2 term of GRAVITY_J2.
(P_OMEGA, P_MU, P_R0, P_GRAVITY, P_G_CONST, P_ATM, P_DROP_VER_DOT, P_DROP_TRANSPORT,
 P_AERO_SCALE, P_CX, P_CZ0, P_CZ1, P_CZ1M, P_CZ2, P_CZ2M, P_MACH_FLOOR, P_HEAT_K, P_GX, P_GY,
 P_GZ, P_K_ANG, P_K_RATE, P_ELLIPSOID, P_FLAT, P_J2, P_J2_A,
 P_DENSITY_SCALE) = range(27)
N_PARAMS = 27
GRAVITY_INVERSE_SQUARE, GRAVITY_CONSTANT, GRAVITY_NONE, GRAVITY_J2 = 0.0, 1.0, 2.0, 3.0


def _vacuum(alt_ft):
    # no air: qbar = 0 and no heating; the speed of sound only keeps Mach finite
    return 0.0, 1.0


def _atmosphere_pair(name: str, density_scale: float = 1.0):
    """A function alt_ft -> (rho slug/ft^3, a ft/s) for the named model, its density times
    `density_scale` (model.density_scale)."""
    if density_scale != 1.0:
        if name not in _ATM_CODES:
            raise ValueError(f"unknown atmosphere {name!r}")
        code = _ATM_CODES[name]
        return lambda alt_ft: scaled_atmosphere(code, alt_ft, density_scale)
    if name == "navtradevcen_1962":
        return atmosphere_1962.rho_and_sound
    if name == "vacuum":
        return _vacuum
    if name == "us76":
        from sim_server.planet import us76

        def pair(alt_ft, _f=us76.us76):
            _t, _p, rho, a = _f(alt_ft)
            return rho, a
        return pair
    if name == "ussa62_isothermal_180k":
        from sim_server.planet import us76

        def pair(alt_ft, _f=us76.ussa62_isothermal_180k):
            _t, _p, rho, a = _f(alt_ft)
            return rho, a
        return pair
    raise ValueError(f"unknown atmosphere {name!r}")


def atmosphere_code(name: str) -> int:
    """The ATM_* code of a named atmosphere (ValueError for an unknown name)."""
    if name not in _ATM_CODES:
        raise ValueError(f"unknown atmosphere {name!r}")
    return _ATM_CODES[name]


def glider_atmosphere(code, alt_ft):
    """(rho slug/ft^3, a ft/s) of the atmosphere with code `code` (ATM_*)."""
    if code == ATM_1962:
        return rho_and_sound_1962(alt_ft)
    if code == ATM_VACUUM:
        return 0.0, 1.0     # no air: qbar = 0 and no heating; a only keeps Mach finite
    if code == ATM_US76:
        _t, _p, rho, a = us76_atmosphere(alt_ft)
        return rho, a
    _t, _p, rho, a = ussa62_isothermal_180k(alt_ft)
    return rho, a


def scaled_atmosphere(code, alt_ft, density_scale):
    """glider_atmosphere with the density times `density_scale`: the one home of
    model.density_scale (production and report_12state; x * 1.0 is x, so the default flies
    the model's densities bit for bit)."""
    rho, a = glider_atmosphere(code, alt_ft)
    return rho * density_scale, a


def glider_planet(model: ModelOptions) -> Planet:
    """The planet the glider's equations fly on for these model options: the sphere of
    `radius_ft` (shape = "sphere"), or the WGS-84 ellipsoid (shape = "wgs84", the scenario's gm
    or WGS-84's GM); gravity = "j2" adds WGS-84's J2 (reference radius WGS-84's a)."""
    if model.shape == "sphere":
        a_ft, flat, mu, ellipsoid = model.radius_ft, 0.0, model.mu_ft3_s2, False
    elif model.shape == "wgs84":
        a_ft, flat, ellipsoid = wgs84.A_FT, wgs84.F, True
        mu = model.gm_ft3_s2 if model.gm_ft3_s2 is not None else wgs84.MU_FT3_S2
    else:
        raise ValueError(f"unknown shape {model.shape!r}")
    j2 = wgs84.J2 if model.gravity == "j2" else 0.0
    return Planet(model.planet or model.shape, a_ft, flat, mu, model.omega_rad_s,
                  model.atmosphere, j2, ellipsoid=ellipsoid, j_ref_ft=wgs84.A_FT)


def controller_gains(controller: Controller) -> tuple[float, float]:
    """The ideal controller's (K_ang, K_rate) (Eq. 4.41): K_phi = K_alpha = -wn^2 (K_beta =
    +wn^2), K_phidot = K_alphadot = -2 zeta wn (K_betadot = +2 zeta wn); both 0 when it is off."""
    if not controller.enabled:
        return 0.0, 0.0
    wn, zeta = controller.wn_rad_s, controller.zeta
    return -wn * wn, -2.0 * zeta * wn


def production_params(model: ModelOptions, vehicle: GliderVehicle, controller: Controller,
                      planet: Planet | None = None) -> tuple:
    """The flat parameter vector (P_* order) of the glider; checks options. `planet` (default
    `glider_planet(model)`) gives the surface, mu, J2, rotation rate and atmosphere."""
    if model.gravity not in ("inverse_square", "constant", "none", "j2"):
        raise ValueError(f"gravity {model.gravity!r} is not available for the glider")
    pl = glider_planet(model) if planet is None else planet
    if pl.atmosphere not in _ATM_CODES:
        raise ValueError(f"unknown atmosphere {pl.atmosphere!r}")
    if pl.j3 or pl.j4 or pl.j5 or pl.j6:
        raise ValueError("the glider's gravity has J2 only")
    if pl.j2 != 0.0 and model.gravity != "j2":
        raise ValueError(f"planet {pl.name!r} has J2; gravity {model.gravity!r} would drop it")
    simp = set(model.simplifications)
    if simp & {"s5_omega_e_equals_omega", "s6_omega_bes_equals_omega"}:
        raise ValueError("S5 and S6 exist in the report_12state formulation only")
    drop_ver_dot = "s1_drop_ver_dot" in simp or "s2_drop_transport_ver" in simp
    drop_transport = "s2_drop_transport_ver" in simp
    if model.omit_transport_vertical:
        raise ValueError("omit_transport_vertical exists in the report_12state formulation only")
    if model.wind.kind != "none":
        raise ValueError("winds are not modelled for the glider (the report never used them)")
    k_ang, k_rate = controller_gains(controller)
    gravity = {"inverse_square": GRAVITY_INVERSE_SQUARE, "constant": GRAVITY_CONSTANT,
               "none": GRAVITY_NONE, "j2": GRAVITY_J2}[model.gravity]
    prm = [0.0] * N_PARAMS
    prm[P_OMEGA] = pl.omega_rad_s
    prm[P_MU] = pl.mu_ft3_s2
    prm[P_R0] = pl.a_ft
    prm[P_GRAVITY] = gravity
    prm[P_G_CONST] = model.g_constant_ft_s2
    prm[P_ATM] = float(_ATM_CODES[pl.atmosphere])
    prm[P_DROP_VER_DOT] = 1.0 if drop_ver_dot else 0.0
    prm[P_DROP_TRANSPORT] = 1.0 if drop_transport else 0.0
    prm[P_AERO_SCALE] = model.g0_ft_s2 / vehicle.wing_loading_psf  # F_A/m = qbar g0/(W/S) C (3.79)
    (prm[P_CX], prm[P_CZ0], prm[P_CZ1], prm[P_CZ1M], prm[P_CZ2],
     prm[P_CZ2M]) = vehicle.aero_coefficients()
    prm[P_MACH_FLOOR] = vehicle.mach_floor
    prm[P_HEAT_K] = vehicle.heating_k / math.sqrt(vehicle.nose_radius_ft)
    prm[P_GX], prm[P_GY], prm[P_GZ] = vehicle.gx, vehicle.gy, vehicle.gz
    prm[P_K_ANG] = k_ang
    prm[P_K_RATE] = k_rate
    prm[P_ELLIPSOID] = 1.0 if pl.ellipsoid else 0.0
    prm[P_FLAT] = pl.flattening
    prm[P_J2] = pl.j2
    prm[P_J2_A] = pl.j_radius_ft
    prm[P_DENSITY_SCALE] = model.density_scale
    return tuple(prm)


def glider_altitude_ft(x, y, z, prm):
    """Altitude ft above the glider's reference surface (`production_params` prm): radial
    above the sphere, geodetic (along the normal) above the ellipsoid, as `production_terms`."""
    rxy2 = x * x + y * y
    flat = prm[P_FLAT]
    if prm[P_ELLIPSOID] != 0.0 and flat != 0.0:
        return geodetic_lat_alt(rxy2, z, prm[P_R0], flat)[1]
    return math.sqrt(rxy2 + z * z) - prm[P_R0]


def trimmed_aero(rho, v_air, a_snd, alpha, cz0, cz1, cz1m, cz2, cz2m, mach_floor,
                 aero_scale):
    """(q-bar psf, Mach, C_Z, q-bar times the force scale) of the trimmed glider: the normal
    force coefficient's fit in alpha and 1/M with Mach held at the floor below it
    (docs/model/reentry.md 13.4.12). The one home of the formula for both glider
    formulations (production_terms, report12.report12_terms)."""
    qbar = 0.5 * rho * v_air * v_air
    mach = v_air / a_snd
    m_eff = mach if mach > mach_floor else mach_floor
    cz = (cz0 - (cz1 + cz1m / m_eff) * alpha - (cz2 + cz2m / m_eff) * alpha * math.fabs(alpha))
    return qbar, mach, cz, qbar * aero_scale


def production_terms(t, y, cmd, prm, angles=True):
    """dy/dt of the glider (sphere or ellipsoid), and the intermediate quantities the outputs use.

    y: the 14-state (STATE_NAMES), indexable; cmd = (alpha_c_rad, beta_c_rad, phi_c_rad), held
    constant within a step; prm: production_params. Returns (rates 14-tuple, aux tuple).
    `angles` False leaves out the two angles that only the outputs read, the sphere's latitude
    and the pitch angle theta (0.0 in aux; the rates do not depend on them): an integrator's
    stages need the rates alone, and the atan2 and asin were a tenth of a compiled step.
    """
    sqrt, atan2, asin, sin, cos = math.sqrt, math.atan2, math.asin, math.sin, math.cos
    pi = math.pi
    omega = prm[P_OMEGA]
    x, yy, z = y[0], y[1], y[2]
    vx, vy, vz = y[3], y[4], y[5]
    q0, q1, q2, q3 = y[6], y[7], y[8], y[9]
    p, q, r = y[10], y[11], y[12]
    alpha_c, beta_c, phi_c = cmd[0], cmd[1], cmd[2]

    # --- position: latitude, inertial longitude, local NED rows in ECI. On the sphere the
    # latitude is geocentric and both radii of the transport rate are r; on the ellipsoid it is
    # geodetic (NED's down along the ellipsoid normal), the altitude is along that normal, and
    # the radii are the prime-vertical and meridian radii of curvature plus the altitude
    # (docs/model/planet.md 3). With f = 0 the ellipsoid is the sphere: the same closed form.
    rxy2 = x * x + yy * yy
    rxy = sqrt(rxy2)
    r2 = rxy2 + z * z
    r_ft = sqrt(r2)
    flat = prm[P_FLAT]
    if prm[P_ELLIPSOID] != 0.0 and flat != 0.0:
        lat, alt_ft = geodetic_lat_alt(rxy2, z, prm[P_R0], flat)
        slat = sin(lat)
        clat = cos(lat)
        e2 = flat * (2.0 - flat)
        den = 1.0 - e2 * slat * slat
        rn_ft = prm[P_R0] / sqrt(den)              # prime vertical radius of curvature N
        r_east_ft = rn_ft + alt_ft
        r_north_ft = rn_ft * (1.0 - e2) / den + alt_ft   # meridian radius M = N (1 - e^2)/den
    else:
        alt_ft = r_ft - prm[P_R0]
        slat = z / r_ft
        clat = rxy / r_ft
        lat = atan2(z, rxy) if angles else 0.0
        r_east_ft = r_ft
        r_north_ft = r_ft
    # (the inertial longitude: NED depends on it only)
    clon, slon, n0, n1, n2, e0, e1, d0, d1, d2 = ned_rows_eci(x, yy, rxy, slat, clat)

    # --- air-relative velocity: V_a = V - Omega x r  (atmosphere rotates with the earth)
    vax = vx + omega * yy
    vay = vy - omega * x
    vaz = vz
    v_n = n0 * vax + n1 * vay + n2 * vaz
    v_e = e0 * vax + e1 * vay
    v_d = d0 * vax + d1 * vay + d2 * vaz

    # --- attitude: C_body_from_eci from the quaternion
    c11, c12, c13, c21, c22, c23, c31, c32, c33 = C_from_quat((q0, q1, q2, q3))

    ua = c11 * vax + c12 * vay + c13 * vaz
    va = c21 * vax + c22 * vay + c23 * vaz
    wa = c31 * vax + c32 * vay + c33 * vaz
    v_air = sqrt(ua * ua + va * va + wa * wa)
    alpha = atan2(wa, ua)                          # Eq. 3.70
    sb = va / v_air
    beta = asin(sb)                                # Eq. 3.71
    cb = sqrt(1.0 - sb * sb)

    # --- atmosphere, aerodynamics (body axes)
    rho, a_snd = scaled_atmosphere(prm[P_ATM], alt_ft, prm[P_DENSITY_SCALE])
    qbar, mach, cz, qs = trimmed_aero(rho, v_air, a_snd, alpha, prm[P_CZ0], prm[P_CZ1],
                                      prm[P_CZ1M], prm[P_CZ2], prm[P_CZ2M],
                                      prm[P_MACH_FLOOR], prm[P_AERO_SCALE])
    cx = prm[P_CX]
    fx = qs * cx
    fz = qs * cz

    # --- translational acceleration in ECI: aero (C^T f) + gravity
    gravity = prm[P_GRAVITY]
    if gravity == GRAVITY_J2:
        # zonal J2 is symmetric about the spin axis: the same in ECI as in ECEF
        gx, gy, gz = gravity_j2(x, yy, z, prm[P_MU], prm[P_J2_A], prm[P_J2])
        ax = c11 * fx + c31 * fz + gx
        ay = c12 * fx + c32 * fz + gy
        az = c13 * fx + c33 * fz + gz
    else:
        if gravity == GRAVITY_CONSTANT:
            gk = prm[P_G_CONST] / r_ft
        elif gravity == GRAVITY_NONE:
            gk = 0.0
        else:
            gk = prm[P_MU] / (r2 * r_ft)
        ax = c11 * fx + c31 * fz - gk * x
        ay = c12 * fx + c32 * fz - gk * yy
        az = c13 * fx + c33 * fz - gk * z

    # --- Euler angles of C_body_from_ned = C_body_from_eci C_ned_from_eci^T
    l11 = c11 * n0 + c12 * n1 + c13 * n2
    l12 = c11 * e0 + c12 * e1
    l13 = c11 * d0 + c12 * d1 + c13 * d2
    l21 = c21 * n0 + c22 * n1 + c23 * n2
    l22 = c21 * e0 + c22 * e1
    l23 = c21 * d0 + c22 * d1 + c23 * d2
    l31 = c31 * n0 + c32 * n1 + c33 * n2
    l32 = c31 * e0 + c32 * e1
    l33 = c31 * d0 + c32 * d1 + c33 * d2
    s_theta = -l13
    if s_theta > 1.0:
        s_theta = 1.0
    elif s_theta < -1.0:
        s_theta = -1.0
    theta = asin(s_theta) if angles else 0.0
    phi = atan2(l23, l33)
    c_theta = sqrt(1.0 - s_theta * s_theta)

    # --- rotation of NED relative to inertial, in NED axes (complete transport rate):
    # [(lon_dot + Omega) cos lat, -lat_dot, -(lon_dot + Omega) sin lat]
    w_n = v_e / r_east_ft + omega * clat
    w_e = -v_n / r_north_ft
    w_d = -(v_e * slat / (r_east_ft * clat)) - omega * slat
    pp = p - (l11 * w_n + l12 * w_e + l13 * w_d)       # w_B/ES (Eq. 3.54)
    qp = q - (l21 * w_n + l22 * w_e + l23 * w_d)
    rp = r - (l31 * w_n + l32 * w_e + l33 * w_d)
    s_phi = l23 / c_theta if c_theta > 0.0 else 0.0
    c_phi = l33 / c_theta if c_theta > 0.0 else 1.0
    phi_dot = pp + (qp * s_phi + rp * c_phi) * s_theta / c_theta   # Eq. 3.55

    # --- body-frame rate of V_a (step 8): complete form C (a - Omega x V) - w x V_a,B
    if prm[P_DROP_VER_DOT] != 0.0:
        # inertial-velocity body rates (Eq. 3.37) ...
        ub = c11 * vx + c12 * vy + c13 * vz
        vb = c21 * vx + c22 * vy + c23 * vz
        wb = c31 * vx + c32 * vy + c33 * vz
        ud = c11 * ax + c12 * ay + c13 * az - (q * wb - r * vb)
        vd = c21 * ax + c22 * ay + c23 * az - (r * ub - p * wb)
        wd = c31 * ax + c32 * ay + c33 * az - (p * vb - q * ub)
        if prm[P_DROP_TRANSPORT] == 0.0:
            # ... plus w_B/ES x (L V_er), V_er in body axes = V_B - V_a,B (S1)
            erx, ery, erz = ub - ua, vb - va, wb - wa
            ud += qp * erz - rp * ery
            vd += rp * erx - pp * erz
            wd += pp * ery - qp * erx
    else:
        bx = ax + omega * vy
        by = ay - omega * vx
        ud = c11 * bx + c12 * by + c13 * az - (q * wa - r * va)
        vd = c21 * bx + c22 * by + c23 * az - (r * ua - p * wa)
        wd = c31 * bx + c32 * by + c33 * az - (p * va - q * ua)
    ca = cos(alpha)
    sa = sin(alpha)
    beta_dot = (-ud * ca * sb + vd * cb - wd * sa * sb) / v_air       # Eq. 3.74
    alpha_dot = (wd * ca - ud * sa) / (v_air * cb)                    # Eq. 3.75 / cos(beta)

    # --- ideal controller (Eq. 4.39) and the rotational equations (Eq. 3.38)
    k_ang = prm[P_K_ANG]
    k_rate = prm[P_K_RATE]
    dphi = fmod(phi - phi_c + pi, _TWO_PI)
    if dphi < 0.0:
        dphi += _TWO_PI
    dphi -= pi
    p_dot = prm[P_GX] * q * r + k_ang * dphi + k_rate * phi_dot
    q_dot = prm[P_GY] * r * p + k_ang * (alpha - alpha_c) + k_rate * alpha_dot
    r_dot = prm[P_GZ] * p * q - k_ang * (beta - beta_c) - k_rate * beta_dot

    # --- quaternion kinematics for C_body_from_eci with inertial body rates
    q0_dot, q1_dot, q2_dot, q3_dot = quat_rates(q0, q1, q2, q3, p, q, r)

    heat_rate = prm[P_HEAT_K] * sqrt(rho) * v_air * v_air * v_air   # Q = K sqrt(rho/R_N) V^3

    rates = (vx, vy, vz, ax, ay, az, q0_dot, q1_dot, q2_dot, q3_dot,
             p_dot, q_dot, r_dot, heat_rate)
    aux = (alt_ft, r_ft, rxy, slat, clat, slon, clon, v_n, v_e, v_d, v_air, alpha, beta, phi,
           theta, alpha_dot, beta_dot, phi_dot, rho, a_snd, mach, qbar, cx, cz, fx, fz,
           l11, l12, l13, l21, l22, l23, l31, l32, l33, lat)
    return rates, aux


# positions in production_terms' rates and aux that a sampler reads without production_raw
# (sim_server/kernel/glider_campaign.py)
RATE_HEAT = 13
AUX_ALT, AUX_V_N, AUX_V_E, AUX_V_D, AUX_QBAR, AUX_CX, AUX_CZ = 0, 7, 8, 9, 21, 22, 23


def relative_speed_ft_s(v_n, v_e, v_d):
    """|V| relative to the rotating planet from its north, east and down components."""
    v_rel_h = math.sqrt(v_n * v_n + v_e * v_e)
    return math.sqrt(v_rel_h * v_rel_h + v_d * v_d)


def production_raw(t, y, rates, aux, prm):
    """The raw vector (sim_server.outputs.RAW_KEYS order) of one evaluation: the quantities
    the outputs are derived from, from the state and production_terms' rates and aux."""
    sqrt, atan2, asin = math.sqrt, math.atan2, math.asin
    omega = prm[P_OMEGA]
    (alt_ft, r_ft, rxy, slat, clat, slon, clon, v_n, v_e, v_d, v_air, alpha, beta, phi,
     theta, alpha_dot, beta_dot, phi_dot, rho, a_snd, mach, qbar, cx, cz, fx, fz,
     l11, l12, l13, l21, l22, l23, l31, l32, l33, lat) = aux
    vx, vy, vz = y[3], y[4], y[5]
    p, q, r = y[10], y[11], y[12]
    v_rel = relative_speed_ft_s(v_n, v_e, v_d)
    rv = new_vector(N_RAW)
    rv[0], rv[1], rv[2] = t, alt_ft, r_ft
    rv[3], rv[4] = lat, atan2(slon, clon) - omega * t       # the earth-fixed longitude
    rv[5] = sqrt(vx * vx + vy * vy + vz * vz)
    rv[6], rv[7], rv[8], rv[9], rv[10] = v_rel, v_air, v_n, v_e, v_d
    rv[11] = asin(-v_d / v_rel) if v_rel > 0.0 else 0.0
    rv[12], rv[13] = atan2(v_e, v_n), mach
    rv[14], rv[15], rv[16], rv[17], rv[18] = alpha, beta, phi, theta, atan2(l12, l11)
    rv[19], rv[20], rv[21] = alpha_dot, beta_dot, phi_dot
    rv[22], rv[23], rv[24] = p, q, r
    rv[25] = p - (l11 * omega * clat - l13 * omega * slat)
    rv[26] = q - (l21 * omega * clat - l23 * omega * slat)
    rv[27] = r - (l31 * omega * clat - l33 * omega * slat)
    rv[28], rv[29], rv[30], rv[31] = rho, a_snd, qbar, rates[13]
    rv[32], rv[33], rv[34] = cx, 0.0, cz
    rv[R_C], rv[R_C + 1], rv[R_C + 2] = l11, l12, l13
    rv[R_C + 3], rv[R_C + 4], rv[R_C + 5] = l21, l22, l23
    rv[R_C + 6], rv[R_C + 7], rv[R_C + 8] = l31, l32, l33
    if prm[P_ELLIPSOID] != 0.0 and prm[P_FLAT] != 0.0:
        # geodetic latitude: the exact earth-fixed position (the outputs' spherical rebuild
        # from r and the latitude holds only where the latitude is geocentric)
        c_t, s_t = math.cos(omega * t), math.sin(omega * t)
        rv[R_HAS_ECEF] = 1.0
        rv[R_ECEF], rv[R_ECEF + 1], rv[R_ECEF + 2] = (c_t * y[0] + s_t * y[1],
                                                      c_t * y[1] - s_t * y[0], y[2])
    else:
        rv[R_HAS_ECEF] = 0.0
    return rv


def make_derivative(model: ModelOptions, vehicle: GliderVehicle, controller: Controller,
                    planet: Planet | None = None):
    """Return f(t_s, y, cmd, out=None) -> dy/dt for the glider on its planet (glider_planet).

    cmd = (alpha_c_rad, beta_c_rad, phi_c_rad), held constant within a step. If `out` is a
    dict it is filled with the derived quantities of this evaluation (slow path, for outputs).
    """
    prm = production_params(model, vehicle, controller, planet)

    def f(t, y, cmd, out=None):
        rates, aux = production_terms(t, y, cmd, prm)
        if out is not None:
            rv = production_raw(t, y, rates, aux, prm)
            out.update(zip(RAW_KEYS, rv))
            out["C_body_from_ned"] = tuple(rv[R_C:R_C + 9])
            out["body_force_per_mass_ft_s2"] = (aux[24], 0.0, aux[25])
            if rv[R_HAS_ECEF] != 0.0:
                out["pos_ecef_ft"] = tuple(rv[R_ECEF:R_ECEF + 3])
        return rates

    return f
