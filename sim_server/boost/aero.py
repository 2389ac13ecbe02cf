"""Aerodynamic coefficients of a stage from its Mach tables (docs/model/boost.md 4).

Linear in Mach, end values held. `mach_coefficients` is the one home of the lookup: the 6-DOF
derivative calls it at every RK stage (plain scalar arithmetic on tuples, numba-friendly).
"""
from __future__ import annotations

from sim_server.boost.vehicle import interp


def mach_coefficients(mach, mach_ca, c_a, mach_cn, c_n_alpha, mach_cp, x_cp_ft):
    """(C_A, C_N_alpha per rad, X_CP ft from the nose) at `mach` from the stage's tables."""
    return (interp(mach_ca, c_a, mach), interp(mach_cn, c_n_alpha, mach),
            interp(mach_cp, x_cp_ft, mach))


def coefficients(stage, mach):
    """The same for a `vehicle.Stage`."""
    return mach_coefficients(mach, stage.mach, stage.c_a, stage.mach_cn, stage.c_n_alpha,
                             stage.mach_cp, stage.x_cp_ft)
