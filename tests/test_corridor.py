"""The h-V corridor lines against values computed here independently, and the spec's table.

The independent values use only the formulas of docs/model/reentry.md 3.3, 5, 7 and 11.1 written out
again in plain `math` (above 65,000 ft rho = 0.002378 exp(-h/23,600); T = 354.35 R above
250,000 ft; a = 49.02 sqrt(T)), solved by fixed-point iteration instead of the module's
bisection. Table 11.1 ([D] values of the spec, rounded to 100 ft) is checked within 150 ft.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from instruments import corridor
from instruments.models import FlightModel
from sim_server.scenario.loader import load_scenario

R0, G0, OMEGA, WS = 20_860_000.0, 32.17, 7.292e-5, 23.6
MU = G0 * R0 * R0
RHO0, HS = 0.002378, 23_600.0


@pytest.fixture(scope="module")
def model():
    return FlightModel.from_scenario(load_scenario("case3"))


def _alt_of_rho(rho):
    return -HS * math.log(rho / RHO0)


def _temperature(h):
    pts = [(156_000.0, 508.788), (175_000.0, 508.788), (250_000.0, 354.35)]
    if h >= 250_000.0:
        return 354.35
    for (h0, t0), (h1, t1) in zip(pts, pts[1:]):
        if h0 <= h <= h1:
            return t0 + (t1 - t0) * (h - h0) / (h1 - h0)
    raise AssertionError("outside the range this test needs")


def _cl_trimmed(alpha_deg, mach):
    a = math.radians(alpha_deg)
    cx = -0.025
    cz = 0.0325 - (0.401 + 2.063 / mach) * a - (1.166 - 2.298 / mach) * a * abs(a)
    return cx * math.sin(a) - cz * math.cos(a)          # Eq. 5.7


def _glide_independent(v_abscissa, cl=None, alpha_deg=None, rotating=False, inertial=True):
    """Fixed point h <- h(rho_needed(h)) for the equilibrium glide (Eqs. 4.1-4.5)."""
    h = 200_000.0
    for _ in range(200):
        r = R0 + h
        g = MU / r ** 2
        if rotating and inertial:
            v_i, v_r = v_abscissa, v_abscissa - OMEGA * r
        else:
            v_i = v_r = v_abscissa
        c = cl if cl is not None else _cl_trimmed(alpha_deg, v_r / (49.02 * math.sqrt(_temperature(h))))
        rho = 2.0 * WS * (1.0 - v_i ** 2 / (g * r)) / (c * v_r ** 2)
        h = _alt_of_rho(rho)
    return h


def test_equilibrium_glide_at_20000_ft_s(model):
    ind = _glide_independent(20_000.0, cl=0.7)
    got = float(corridor.glide_altitude(model, np.array([20_000.0]))[0])
    assert abs(got - ind) < 5.0, (got, ind)
    assert abs(got - 247_300.0) < 150.0                       # table 11.1
    ind15 = _glide_independent(20_000.0, alpha_deg=15.0)
    got15 = float(corridor.glide_altitude(model, np.array([20_000.0]), 15.0)[0])
    assert abs(got15 - ind15) < 5.0, (got15, ind15)
    assert abs(got15 - 212_300.0) < 150.0
    ind_rot = _glide_independent(20_000.0, cl=0.7, rotating=True)
    got_rot = float(corridor.glide_altitude(model, np.array([20_000.0]), rotating=True,
                                            abscissa="inertial")[0])
    assert abs(got_rot - ind_rot) < 5.0
    assert abs(got_rot - 243_500.0) < 150.0


def test_heating_limit_at_24000_ft_s(model):
    # Q = K sqrt(rho/R_N) V^3 = 200, K = 2.50e-8, R_N = 0.5 ft: closed form
    rho = 0.5 * (200.0 / (2.50e-8 * 24_000.0 ** 3)) ** 2
    ind = _alt_of_rho(rho)
    got = float(corridor.heating_altitude(model, np.array([24_000.0]))[0])
    assert abs(got - ind) < 2.0, (got, ind)
    assert abs(got - 225_600.0) < 150.0


def test_qbar_limit_and_circular_velocity(model):
    ind = _alt_of_rho(1000.0 / 20_000.0 ** 2)
    got = float(corridor.qbar_altitude(model, np.array([20_000.0]))[0])
    assert abs(got - ind) < 2.0
    assert abs(got - 161_800.0) < 150.0
    vc = float(corridor.circular_speed(model, 300_000.0))
    assert abs(vc - math.sqrt(MU / (R0 + 300_000.0))) < 1e-6
    assert abs(vc - 25_721.0) < 1.0                            # §5.2.1


TABLE_11_1 = {   # V: (C_L 0.7, alpha 15, C_L 0.7 rotating E-equatorial, Q 200, q 500)
    10_000: (196_600, 164_800, 188_700, 101_700, 129_100),
    16_000: (226_400, 192_400, 221_700, 168_200, 151_300),
    20_000: (247_300, 212_300, 243_500, 199_800, 161_800),
    24_000: (282_200, 246_400, 279_100, 225_600, 170_400),
    25_000: (304_400, 268_100, 301_400, 231_400, 172_400),
}


def test_whole_table_11_1(model):
    v = np.array(sorted(TABLE_11_1), float)
    cols = (corridor.glide_altitude(model, v, abscissa="inertial"),
            corridor.glide_altitude(model, v, 15.0, abscissa="inertial"),
            corridor.glide_altitude(model, v, rotating=True, abscissa="inertial"),
            corridor.heating_altitude(model, v), corridor.qbar_altitude(model, v))
    for i, vv in enumerate(v):
        for j, want in enumerate(TABLE_11_1[int(vv)]):
            assert abs(cols[j][i] - want) < 150.0, (vv, j, cols[j][i], want)


def test_corridor_follows_the_scenario_vehicle(model):
    """Not hard-coded: doubling W/S raises the glide line by 23,600 ln 2 ft (rho ~ W/S)."""
    heavy = replace(model, vehicle=replace(model.vehicle, wing_loading_psf=47.2))
    v = np.array([16_000.0])
    dh = corridor.glide_altitude(model, v)[0] - corridor.glide_altitude(heavy, v)[0]
    assert abs(dh - HS * math.log(2.0)) < 400.0, dh      # g(r) moves a little with h
    blunt = replace(model, vehicle=replace(model.vehicle, nose_radius_ft=2.0))
    dq = corridor.heating_altitude(model, np.array([24_000.0]))[0] - \
        corridor.heating_altitude(blunt, np.array([24_000.0]))[0]
    assert abs(dq - HS * math.log(4.0)) < 1.0            # rho_lim ~ R_N: a blunter nose flies lower


def test_recovery_ceiling_is_inside_the_sketch(model):
    """The constructed ceiling (corridor module docstring) lies above the heating and q limits,
    is finite below circular speed and undefined at and above it."""
    v = np.array([8_000.0, 14_000.0, 20_000.0, 24_000.0, 26_500.0])
    ceil = corridor.recovery_ceiling(model, v)
    assert np.isnan(ceil[-1])
    ok = ceil[:-1]
    assert np.all(np.isfinite(ok)), ceil
    assert np.all(ok > corridor.heating_altitude(model, v[:-1]))
    assert np.all(ok > corridor.qbar_altitude(model, v[:-1]))
    assert np.all(ok > corridor.glide_altitude(model, v[:-1]))   # an apogee above the glide
