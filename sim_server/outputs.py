"""Derived outputs (docs/design.md 5): degrees and named units at the edge.

The derivative functions fill a dict of raw quantities in radians; this module adds what a
display, a table or a session needs, with the unit in every field name.

The formulas are one plain-Python function on flat vectors, `derived_values`: the raw
quantities in RAW_KEYS order in, the published quantities in OBSERVED_FIELDS order out. CPython
runs it for `derived_outputs` (the dict a driver reads); the compiled kernel runs the same
source (sim_server.kernel.glider_observe) for a served frame, with the same bits.
"""
from __future__ import annotations

import math

from sim_server.dynamics.frames import C_body_from_wind, mat_t, mat_vec, quat_from_C, wrap_pi
from sim_server.kernel.mathfns import new_vector
from sim_server.scenario.model import Scenario

NMI_FT = 6076.1          # the report's nautical mile (13.4.9)
RAD_TO_DEG = 180.0 / math.pi    # what math.degrees multiplies by (the same bits)
# Extra quantities a derivative may provide (the generic rigid body does), passed through as is.
PASS_THROUGH = ("pos_eci_ft", "vel_eci_ft_s", "wind_ned_ft_s", "local_gravity_ft_s2",
                "temperature_r", "pressure_psf", "aero_force_body_lbf", "aero_moment_body_ft_lbf",
                "climb_rate_ft_s")

# the raw vector: these scalars (a derivative's `out` keys), then C_body_from_ned (9), then a
# flag and the exact earth-fixed position (when the derivative gives one: the ellipsoid)
RAW_KEYS = ("t_s", "alt_ft", "r_ft", "lat_rad", "lon_rad", "v_inertial_ft_s", "v_rel_ft_s",
            "v_air_ft_s", "v_n_ft_s", "v_e_ft_s", "v_d_ft_s", "gamma_rad", "heading_rad", "mach",
            "alpha_rad", "beta_rad", "phi_rad", "theta_rad", "psi_rad", "alpha_dot_rad_s",
            "beta_dot_rad_s", "phi_dot_rad_s", "p_rad_s", "q_rad_s", "r_rad_s", "p_rel_rad_s",
            "q_rel_rad_s", "r_rel_rad_s", "rho_slug_ft3", "a_ft_s", "qbar_psf", "heat_btu_ft2_s",
            "cx", "cy", "cz")
R_C = len(RAW_KEYS)          # C_body_from_ned, row-major
R_HAS_ECEF = R_C + 9
R_ECEF = R_HAS_ECEF + 1
N_RAW = R_ECEF + 3

# the published quantities, in their declared order: (name, number of floats)
OBSERVED_FIELDS = (
    ("t_s", 1), ("alt_ft", 1), ("lat_deg", 1), ("lon_deg", 1), ("pos_eci_ft", 3),
    ("pos_ecef_ft", 3), ("v_inertial_ft_s", 1), ("v_rel_ft_s", 1), ("v_air_ft_s", 1),
    ("v_north_ft_s", 1), ("v_east_ft_s", 1), ("v_down_ft_s", 1), ("gamma_deg", 1),
    ("heading_deg", 1), ("mach", 1), ("alpha_deg", 1), ("beta_deg", 1), ("bank_deg", 1),
    ("mu_deg", 1), ("roll_deg", 1), ("pitch_deg", 1), ("yaw_deg", 1),
    ("quat_body_from_ned", 4), ("alpha_dot_deg_s", 1), ("beta_dot_deg_s", 1),
    ("bank_dot_deg_s", 1), ("p_deg_s", 1), ("q_deg_s", 1), ("r_deg_s", 1), ("p_rel_deg_s", 1),
    ("q_rel_deg_s", 1), ("r_rel_deg_s", 1), ("rho_slug_ft3", 1), ("sound_speed_ft_s", 1),
    ("qbar_psf", 1), ("heat_btu_ft2_s", 1), ("heat_load_btu_ft2", 1), ("n_x_g", 1),
    ("n_y_g", 1), ("n_z_g", 1), ("load_factor_g", 1), ("cl", 1), ("cd", 1),
    ("lift_over_drag", 1), ("lift_per_weight", 1), ("drag_per_weight", 1),
    ("alpha_cmd_deg", 1), ("beta_cmd_deg", 1), ("bank_cmd_deg", 1), ("range_nmi", 1),
)
OBSERVED_OFFSET = {}
_n = 0
for _name, _width in OBSERVED_FIELDS:
    OBSERVED_OFFSET[_name] = _n
    _n += _width
N_OBSERVED = _n
# the observation constants: wing loading, reference radius, earth rate, start position
(K_WS, K_R0, K_OMEGA, K_LAT0, K_LON0) = range(5)
N_K = 5


def great_circle_rad(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """Central angle by the haversine form (stable for small angles; Eq. 5.10 is arccos)."""
    s1 = math.sin(0.5 * (lat2 - lat1))
    s2 = math.sin(0.5 * (lon2 - lon1))
    a = s1 * s1 + math.cos(lat1) * math.cos(lat2) * s2 * s2
    return 2.0 * math.asin(min(1.0, math.sqrt(a)))


def observe_constants(scenario: Scenario, lat0_rad: float, lon0_rad: float,
                      radius_ft: float | None = None) -> list:
    """`radius_ft`: the radius the range is measured on (default the scenario's sphere; the
    glider passes its planet's equatorial radius)."""
    k = [0.0] * N_K
    k[K_WS] = scenario.vehicle.wing_loading_psf
    k[K_R0] = scenario.model.radius_ft if radius_ft is None else radius_ft
    k[K_OMEGA] = scenario.model.omega_rad_s
    k[K_LAT0], k[K_LON0] = lat0_rad, lon0_rad
    return k


def load_factor_g(qbar, cx, cy, cz, ws):
    """The aerodynamic load factor (g): |force coefficients| times qbar over wing loading."""
    return qbar * math.sqrt(cx * cx + cy * cy + cz * cz) / ws


def derived_values(rv, heat_load, cmd, kc):
    """The published quantities (OBSERVED_FIELDS order) from the raw vector `rv`, the heat
    load state, the commands in force and the constants `kc` (observe_constants)."""
    ws, r0, omega = kc[K_WS], kc[K_R0], kc[K_OMEGA]
    t = rv[0]
    lat, lon = rv[3], wrap_pi(rv[4])
    c_b_ned = (rv[R_C], rv[R_C + 1], rv[R_C + 2], rv[R_C + 3], rv[R_C + 4], rv[R_C + 5],
               rv[R_C + 6], rv[R_C + 7], rv[R_C + 8])
    alpha, beta = rv[14], rv[15]
    cx, cy, cz = rv[32], rv[33], rv[34]
    ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
    x_w = ca * cb * cx + sb * cy + sa * cb * cz
    z_w = -sa * cx + ca * cz
    cl, cd = -z_w, -x_w
    qbar = rv[30]
    # wind-axis (velocity) bank mu: local down expressed in wind axes (docs/model/reentry.md 2)
    c_b_w = C_body_from_wind(alpha, beta)
    down_b = (c_b_ned[2], c_b_ned[5], c_b_ned[8])
    dw = mat_vec(mat_t(c_b_w), down_b)
    mu = math.atan2(dw[1], dw[2])
    q_b_ned = quat_from_C(c_b_ned)
    r_ft = rv[2]
    cl_, sl_ = math.cos(lat), math.sin(lat)
    if rv[R_HAS_ECEF] != 0.0:            # exact position (geodetic latitude on the ellipsoid)
        e0, e1, e2 = rv[R_ECEF], rv[R_ECEF + 1], rv[R_ECEF + 2]
    else:
        e0, e1, e2 = r_ft * cl_ * math.cos(lon), r_ft * cl_ * math.sin(lon), r_ft * sl_
    th = omega * t
    rng = great_circle_rad(kc[K_LAT0], kc[K_LON0], lat, lon)
    o = new_vector(N_OBSERVED)
    d = RAD_TO_DEG
    # the order of OBSERVED_FIELDS
    o[0], o[1], o[2], o[3] = t, rv[1], lat * d, lon * d
    o[4] = math.cos(th) * e0 - math.sin(th) * e1
    o[5] = math.sin(th) * e0 + math.cos(th) * e1
    o[6] = e2
    o[7], o[8], o[9] = e0, e1, e2
    o[10], o[11], o[12] = rv[5], rv[6], rv[7]
    o[13], o[14], o[15] = rv[8], rv[9], rv[10]
    o[16], o[17] = rv[11] * d, (rv[12] * d) % 360.0
    o[18] = rv[13]
    o[19], o[20], o[21], o[22] = alpha * d, beta * d, rv[16] * d, mu * d
    o[23], o[24], o[25] = rv[16] * d, rv[17] * d, (rv[18] * d) % 360.0
    o[26], o[27], o[28], o[29] = q_b_ned[0], q_b_ned[1], q_b_ned[2], q_b_ned[3]
    o[30], o[31], o[32] = rv[19] * d, rv[20] * d, rv[21] * d
    o[33], o[34], o[35] = rv[22] * d, rv[23] * d, rv[24] * d
    o[36], o[37], o[38] = rv[25] * d, rv[26] * d, rv[27] * d
    o[39], o[40], o[41], o[42], o[43] = rv[28], rv[29], qbar, rv[31], heat_load
    o[44], o[45], o[46] = qbar * cx / ws, qbar * cy / ws, qbar * cz / ws
    o[47] = load_factor_g(qbar, cx, cy, cz, ws)
    o[48], o[49] = cl, cd
    o[50] = cl / cd if cd != 0.0 else 0.0
    o[51], o[52] = qbar * cl / ws, qbar * cd / ws
    o[53], o[54], o[55] = cmd[0] * d, cmd[1] * d, cmd[2] * d
    o[56] = rng * r0 / NMI_FT
    return o


def raw_vector(raw: dict) -> list:
    """A derivative's `out` dict as the raw vector of derived_values."""
    rv = [raw[k] for k in RAW_KEYS]
    rv += raw["C_body_from_ned"]
    if "pos_ecef_ft" in raw:
        rv.append(1.0)
        rv += raw["pos_ecef_ft"]
    else:
        rv += (0.0, 0.0, 0.0, 0.0)
    return rv


def outputs_dict(values) -> dict:
    """OBSERVED_FIELDS' vector as the outputs dict (the vectors as lists)."""
    out = {}
    for name, width in OBSERVED_FIELDS:
        i = OBSERVED_OFFSET[name]
        out[name] = values[i] if width == 1 else list(values[i:i + width])
    return out


def derived_outputs(raw: dict, y, scenario: Scenario, cmd, lat0_rad: float,
                    lon0_rad: float, radius_ft: float | None = None) -> dict:
    result = outputs_dict(derived_values(raw_vector(raw), y[-1], cmd,
                                         observe_constants(scenario, lat0_rad, lon0_rad,
                                                           radius_ft)))
    for key in PASS_THROUGH:
        if key in raw and raw[key] is not None:
            value = raw[key]
            result[key] = list(value) if isinstance(value, tuple) else value
    return result
