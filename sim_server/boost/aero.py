"""Aerodynamic coefficients of a stage from its Mach tables (docs/model/boost.md section 4).

Linear in Mach, end values held. Returns (C_A, C_N_alpha per rad, X_CP ft from the nose).
"""
from __future__ import annotations

from sim_server.boost.vehicle import interp


def coefficients(stage, mach):
    return (interp(stage.mach, stage.c_a, mach), interp(stage.mach_cn, stage.c_n_alpha, mach),
            interp(stage.mach_cp, stage.x_cp_ft, mach))
