"""Martinsen (1968) boost vehicle data: stages, Table 4 mass properties, geometry.

docs/model/boost.md sections 4-5. Everything here is plain tuples so the derivative can bind it
into closures. "[P]" data are the proposals of docs/model/boost.md (the thesis's Figs. 13-15 are
lost), tuned there to Table 2; this module documents but does not change them.
"""
from __future__ import annotations

from dataclasses import dataclass, field

G0 = 32.174
"""ft/s^2; W = m g0."""
IN_FT = 1.0 / 12.0


def interp(xs, ys, x):
    """Piecewise-linear interpolation on ascending xs, holding the end values."""
    n = len(xs)
    if x <= xs[0]:
        return ys[0]
    if x >= xs[n - 1]:
        return ys[n - 1]
    i = 1
    while xs[i] < x:
        i += 1
    x0 = xs[i - 1]
    return ys[i - 1] + (ys[i] - ys[i - 1]) * (x - x0) / (xs[i] - x0)


# --- Table 4 [T], ascending in weight (lb); I slug ft^2; X_CG in inches from the nose -------
_T4 = (
    (0.0, 0.0, 0.0, 0.0),
    (2306.0, 165.0, 2100.0, 224.0),
    (3241.0, 228.0, 2460.0, 238.0),
    (4177.0, 280.0, 2850.0, 248.0),
    (5113.0, 340.0, 3290.0, 257.0),
    (5984.0, 390.0, 3710.0, 264.0),
    (6143.0, 400.0, 3820.0, 265.0),
    (15121.0, 687.0, 12700.0, 307.0),
    (16629.0, 1090.0, 20300.0, 335.0),
    (17156.0, 1380.0, 25200.0, 353.0),
    (20418.0, 1570.0, 28100.0, 362.0),
    (20914.0, 1650.0, 29200.0, 364.0),
    (34400.0, 1780.0, 31000.0, 369.0),
    (36500.0, 2680.0, 142000.0, 416.0),
    (41630.0, 4670.0, 237000.0, 476.0),
    (52226.0, 6590.0, 280000.0, 510.0),
    (64773.0, 7670.0, 342000.0, 532.0),
    (76456.0, 8210.0, 381000.0, 548.0),
    (100000.0, 11000.0, 515000.0, 553.0),
)
TABLE4_W = tuple(r[0] for r in _T4)
TABLE4_IXX = tuple(r[1] for r in _T4)
TABLE4_IYY = tuple(r[2] for r in _T4)
TABLE4_XCG_IN = tuple(r[3] for r in _T4)


def mass_properties(w_lb):
    """(I_xixi, I_etaeta = I_zetazeta slug ft^2, X_CG ft) interpolated linearly in W."""
    return (interp(TABLE4_W, TABLE4_IXX, w_lb), interp(TABLE4_W, TABLE4_IYY, w_lb),
            interp(TABLE4_W, TABLE4_XCG_IN, w_lb) * IN_FT)


@dataclass(frozen=True)
class Stage:
    """One stage (docs/model/boost.md section 5 [P] table, 6-DOF geometry and section 4 aero)."""
    ignition_s: float
    ignition_weight_lb: float
    burn_time_s: float                  # thrust ends at this burn time (section 14.2)
    thrust_tb_s: tuple                  # T_vac breakpoints: burn time s ...
    thrust_vac_lb: tuple                # ... and vacuum thrust lb, flat after the last
    exit_area_ft2: float
    isp_s: float
    x_nozzle_ft: float
    roll_arm_ft: float
    ref_area_ft2: float                 # S = S_B
    mach: tuple = ()
    c_a: tuple = ()
    mach_cn: tuple = ()
    c_n_alpha: tuple = ()               # per rad
    mach_cp: tuple = ()
    x_cp_ft: tuple = ()
    c_n2: float = 0.0                   # C_N = C_Na a_T + C_N2 a_T^2 (G3)
    c_pb: float = 0.0                   # P_B = C_PB q (G4)


_MACH_CA = (0.0, 0.6, 0.9, 1.1, 1.3, 2.0, 3.0, 5.0, 8.0, 11.0)
_CA1 = (.195, .195, .26, .36, .36, .29, .23, .18, .16, .16)
_CA23 = (.16, .16, .23, .31, .31, .25, .20, .16, .14, .14)
_CP_MACH = (0.0, 1.2, 3.0, 11.0)


def _in(v):
    return tuple(x * IN_FT for x in v)


STAGE1 = Stage(0.0, 100000.0, 56.598, (0.0, 1.0), (149900.0, 290000.0), 11.5, 280.0,
               750.0 * IN_FT, 1.9, 23.76, _MACH_CA, _CA1,
               (0.0, 0.8, 1.2, 2.0, 3.0, 5.0, 11.0), (2.6, 2.7, 3.2, 3.0, 2.8, 2.6, 2.5),
               _CP_MACH, _in((250.0, 270.0, 255.0, 245.0)))
STAGE2 = Stage(57.0, 36000.0, 74.6, (0.0, 16.5, 33.0, 74.6), (75000.0, 86030.0, 75000.0, 78480.0),
               6.70, 280.0, 500.0 * IN_FT, 1.4, 12.57, _MACH_CA, _CA23,
               (0.0, 1.2, 3.0, 11.0), (2.3, 2.8, 2.5, 2.3), _CP_MACH,
               _in((150.0, 165.0, 155.0, 150.0)))
STAGE3 = Stage(131.6, 14000.0, 96.38, (0.0, 12.0, 24.0, 83.38, 84.78),
               (40000.0, 42577.0, 40000.0, 40000.0, 20000.0), 0.0, 280.0, 380.0 * IN_FT, 1.4,
               12.57, _MACH_CA, _CA23, (0.0, 1.2, 3.0, 11.0), (2.3, 2.8, 2.5, 2.3), _CP_MACH,
               _in((150.0, 165.0, 155.0, 150.0)))


@dataclass(frozen=True)
class BoostVehicle:
    stages: tuple = (STAGE1, STAGE2, STAGE3)
    nozzle_limit_rad: float = 0.10471975511965977   # 6 deg
    min_control_thrust_lb: float = 1000.0            # delta = 0 below (section 7)
    burnout_weight_lb: float = 1000.0                # [P] out of fuel
    extra: dict = field(default_factory=dict)


MARTINSEN_VEHICLE = BoostVehicle()
