"""Staged propulsion (docs/model/boost.md 5, G5): T = T_vac(t_b) - p_a A_e, mdot = T_vac/(g0 Isp).

T_vac is piecewise linear in the burn time t_b = t - t_ignition, zero once t_b reaches the
stage's burn time (burn-out by burn time, section 14.2). The delivered thrust is clamped at 0.
"""
from __future__ import annotations

from sim_server.boost.vehicle import G0, interp


def thrust_vac(stage, t_b):
    """Vacuum thrust lb at burn time t_b (0 before ignition and after burn-out)."""
    if t_b < 0.0 or t_b >= stage.burn_time_s:
        return 0.0
    return interp(stage.thrust_tb_s, stage.thrust_vac_lb, t_b)


def thrust(stage, t_b, p_a_psf):
    """(delivered thrust lb, mass flow slug/s) at burn time t_b and ambient pressure psf."""
    tv = thrust_vac(stage, t_b)
    if tv <= 0.0:
        return 0.0, 0.0
    t = tv - p_a_psf * stage.exit_area_ft2
    return (t if t > 0.0 else 0.0), tv / (G0 * stage.isp_s)
