"""Derived outputs (docs/design.md 5): degrees and named units at the edge.

The derivative functions fill a dict of raw quantities in radians; this module adds what a
display, a table or a session needs, with the unit in every field name.
"""
from __future__ import annotations

import math

from sim_server.dynamics import frames
from sim_server.scenario.model import Scenario

NMI_FT = 6076.1          # the report's nautical mile (13.4.9)
_D = math.degrees
# Extra quantities a derivative may provide (the generic rigid body does), passed through as is.
PASS_THROUGH = ("pos_eci_ft", "vel_eci_ft_s", "wind_ned_ft_s", "local_gravity_ft_s2",
                "temperature_r", "pressure_psf", "aero_force_body_lbf", "aero_moment_body_ft_lbf",
                "climb_rate_ft_s")


def great_circle_rad(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """Central angle by the haversine form (stable for small angles; Eq. 5.10 is arccos)."""
    s1 = math.sin(0.5 * (lat2 - lat1))
    s2 = math.sin(0.5 * (lon2 - lon1))
    a = s1 * s1 + math.cos(lat1) * math.cos(lat2) * s2 * s2
    return 2.0 * math.asin(min(1.0, math.sqrt(a)))


def derived_outputs(raw: dict, y, scenario: Scenario, cmd, lat0_rad: float,
                    lon0_rad: float) -> dict:
    v = scenario.vehicle
    r0 = scenario.model.radius_ft
    omega = scenario.model.omega_rad_s
    t = raw["t_s"]
    lat, lon = raw["lat_rad"], frames.wrap_pi(raw["lon_rad"])
    c_b_ned = raw["C_body_from_ned"]
    alpha, beta = raw["alpha_rad"], raw["beta_rad"]
    cx, cy, cz = raw["cx"], raw["cy"], raw["cz"]
    ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
    x_w = ca * cb * cx + sb * cy + sa * cb * cz
    z_w = -sa * cx + ca * cz
    cl, cd = -z_w, -x_w
    qbar = raw["qbar_psf"]
    ws = v.wing_loading_psf
    # wind-axis (velocity) bank mu: local down expressed in wind axes (docs/model/reentry.md 2)
    c_b_w = frames.C_body_from_wind(alpha, beta)
    down_b = (c_b_ned[2], c_b_ned[5], c_b_ned[8])
    dw = frames.mat_vec(frames.mat_t(c_b_w), down_b)
    mu = math.atan2(dw[1], dw[2])
    q_b_ned = frames.quat_from_C(c_b_ned)
    r_ft = raw["r_ft"]
    cl_, sl_ = math.cos(lat), math.sin(lat)
    pos_ecef = (r_ft * cl_ * math.cos(lon), r_ft * cl_ * math.sin(lon), r_ft * sl_)
    if "pos_ecef_ft" in raw:             # exact position (geodetic latitude on the ellipsoid)
        pos_ecef = tuple(raw["pos_ecef_ft"])
    th = omega * t
    pos_eci = (math.cos(th) * pos_ecef[0] - math.sin(th) * pos_ecef[1],
               math.sin(th) * pos_ecef[0] + math.cos(th) * pos_ecef[1], pos_ecef[2])
    rng = great_circle_rad(lat0_rad, lon0_rad, lat, lon)
    n_b = tuple(qbar * c / ws for c in (cx, cy, cz))
    result = {
        "t_s": t,
        "alt_ft": raw["alt_ft"],
        "lat_deg": _D(lat), "lon_deg": _D(lon),
        "pos_eci_ft": list(pos_eci), "pos_ecef_ft": list(pos_ecef),
        "v_inertial_ft_s": raw["v_inertial_ft_s"], "v_rel_ft_s": raw["v_rel_ft_s"],
        "v_air_ft_s": raw["v_air_ft_s"],
        "v_north_ft_s": raw["v_n_ft_s"], "v_east_ft_s": raw["v_e_ft_s"],
        "v_down_ft_s": raw["v_d_ft_s"],
        "gamma_deg": _D(raw["gamma_rad"]), "heading_deg": _D(raw["heading_rad"]) % 360.0,
        "mach": raw["mach"],
        "alpha_deg": _D(alpha), "beta_deg": _D(beta), "bank_deg": _D(raw["phi_rad"]),
        "mu_deg": _D(mu),
        "roll_deg": _D(raw["phi_rad"]), "pitch_deg": _D(raw["theta_rad"]),
        "yaw_deg": _D(raw["psi_rad"]) % 360.0,
        "quat_body_from_ned": list(q_b_ned),
        "alpha_dot_deg_s": _D(raw["alpha_dot_rad_s"]), "beta_dot_deg_s": _D(raw["beta_dot_rad_s"]),
        "bank_dot_deg_s": _D(raw["phi_dot_rad_s"]),
        "p_deg_s": _D(raw["p_rad_s"]), "q_deg_s": _D(raw["q_rad_s"]), "r_deg_s": _D(raw["r_rad_s"]),
        "p_rel_deg_s": _D(raw["p_rel_rad_s"]), "q_rel_deg_s": _D(raw["q_rel_rad_s"]),
        "r_rel_deg_s": _D(raw["r_rel_rad_s"]),
        "rho_slug_ft3": raw["rho_slug_ft3"], "sound_speed_ft_s": raw["a_ft_s"],
        "qbar_psf": qbar, "heat_btu_ft2_s": raw["heat_btu_ft2_s"],
        "heat_load_btu_ft2": y[-1],
        "n_x_g": n_b[0], "n_y_g": n_b[1], "n_z_g": n_b[2],
        "load_factor_g": qbar * math.sqrt(cx * cx + cy * cy + cz * cz) / ws,
        "cl": cl, "cd": cd, "lift_over_drag": cl / cd if cd != 0.0 else 0.0,
        "lift_per_weight": qbar * cl / ws, "drag_per_weight": qbar * cd / ws,
        "alpha_cmd_deg": _D(cmd[0]), "beta_cmd_deg": _D(cmd[1]), "bank_cmd_deg": _D(cmd[2]),
        "range_nmi": rng * r0 / NMI_FT,
    }
    for key in PASS_THROUGH:
        if key in raw and raw[key] is not None:
            value = raw[key]
            result[key] = list(value) if isinstance(value, tuple) else value
    return result
