"""Boost vehicle data, propulsion, atmosphere and the 6-DOF derivative (docs/model/boost.md 3-6)."""
import math

import pytest

from sim_server.boost import orbital
from sim_server.boost.aero import coefficients
from sim_server.boost.dynamics import N_STATE, make_derivative
from sim_server.boost.propulsion import thrust, thrust_vac
from sim_server.boost.vehicle import (G0, MARTINSEN_VEHICLE, STAGE1, STAGE2, STAGE3,
                                      TABLE4_W, interp, mass_properties)
from sim_server.planet import zonal_gravity as zg
from sim_server.planet.us76 import ussa62_isothermal_180k


def _burned_lb(stage, t_b):
    """Weight burned to burn time t_b: exact integral of the piecewise-linear T_vac / Isp."""
    pts = [(tb, tv) for tb, tv in zip(stage.thrust_tb_s, stage.thrust_vac_lb)]
    pts.append((max(stage.burn_time_s, pts[-1][0]), pts[-1][1]))
    total = 0.0
    for (t0, f0), (t1, f1) in zip(pts, pts[1:]):
        if t_b <= t0:
            break
        te = min(t_b, t1)
        fe = f0 + (f1 - f0) * (te - t0) / (t1 - t0) if t1 > t0 else f1
        total += 0.5 * (f0 + fe) * (te - t0)
    if t_b > pts[-1][0]:
        total += pts[-1][1] * (min(t_b, stage.burn_time_s) - pts[-1][0])
    return total / stage.isp_s


def test_table2_thrusts_with_ambient_pressure():
    p0 = ussa62_isothermal_180k(0.0)[1]
    assert thrust(STAGE1, 0.0, p0)[0] == pytest.approx(125565.0, rel=1e-4)
    p27 = ussa62_isothermal_180k(18900.0)[1]
    assert thrust(STAGE1, 27.0, p27)[0] == pytest.approx(278288.0, rel=1e-3)
    p57 = ussa62_isothermal_180k(95700.0)[1]
    assert thrust(STAGE2, 0.0, p57)[0] == pytest.approx(74810.0, rel=1e-3)
    assert thrust(STAGE2, 33.0, ussa62_isothermal_180k(236000.0)[1])[0] == \
        pytest.approx(74999.0, rel=1e-3)
    assert thrust(STAGE3, 0.0, 0.0)[0] == 40000.0
    assert thrust(STAGE3, 24.0, 0.0)[0] == 40000.0
    assert thrust(STAGE3, 216.38 - 131.6, 0.0)[0] == 20000.0


def test_mass_flow_is_vacuum_thrust_over_g0_isp():
    t, mdot = thrust(STAGE1, 10.0, 1000.0)
    assert t == pytest.approx(290000.0 - 11500.0)
    assert mdot == pytest.approx(290000.0 / (G0 * 280.0))
    # the burn interval is closed: the RK stage at the cut-off still burns, after it nothing
    assert thrust(STAGE1, STAGE1.burn_time_s, 0.0)[0] == 290000.0
    assert thrust(STAGE1, STAGE1.burn_time_s + 1e-6, 0.0) == (0.0, 0.0)
    assert thrust_vac(STAGE1, -0.01) == 0.0


def test_table2_weights_from_the_thrust_curves():
    assert 100000.0 - _burned_lb(STAGE1, 27.0) == pytest.approx(72285.0, rel=1e-3)
    assert 100000.0 - _burned_lb(STAGE1, STAGE1.burn_time_s) == pytest.approx(41630.0, abs=5.0)
    assert 36000.0 - _burned_lb(STAGE2, 33.0) == pytest.approx(26522.0, rel=1e-3)
    assert 36000.0 - _burned_lb(STAGE2, 74.6) == pytest.approx(15121.0, rel=1e-3)
    assert 14000.0 - _burned_lb(STAGE3, 24.0) == pytest.approx(10461.0, rel=1e-3)
    assert 14000.0 - _burned_lb(STAGE3, 216.38 - 131.6) == pytest.approx(1828.0, rel=1e-3)
    # fuel-out of stage 3 at the 1,000-lb burn-out weight (section 14.2)
    assert 14000.0 - _burned_lb(STAGE3, STAGE3.burn_time_s) == pytest.approx(1000.0, abs=2.0)


def test_table4_interpolation():
    assert TABLE4_W == tuple(sorted(TABLE4_W))
    ixx, iyy, xcg = mass_properties(100000.0)
    assert (ixx, iyy, xcg * 12.0) == pytest.approx((11000.0, 515000.0, 553.0))
    ixx, iyy, xcg = mass_properties(41630.0)
    assert (ixx, iyy, xcg * 12.0) == pytest.approx((4670.0, 237000.0, 476.0))
    ixx, iyy, _ = mass_properties(0.5 * (2306.0 + 3241.0))
    assert ixx == pytest.approx(0.5 * (165.0 + 228.0))
    # every stage's nozzle is aft of every X_CG of that stage
    for st, (w_lo, w_hi) in ((STAGE1, (41630.0, 100000.0)), (STAGE2, (15121.0, 36000.0)),
                             (STAGE3, (1000.0, 14000.0))):
        for k in range(11):
            w = w_lo + (w_hi - w_lo) * k / 10.0
            assert st.x_nozzle_ft > mass_properties(w)[2]


def test_aero_tables_and_interp_hold_ends():
    assert interp((0.0, 1.0), (2.0, 4.0), -1.0) == 2.0
    assert interp((0.0, 1.0), (2.0, 4.0), 5.0) == 4.0
    assert interp((0.0, 1.0), (2.0, 4.0), 0.25) == 2.5
    c_a, c_na, x_cp = coefficients(STAGE1, 1.2)
    assert c_a == pytest.approx(0.36) and c_na == pytest.approx(3.2)
    assert x_cp == pytest.approx(270.0 / 12.0)
    c_a, c_na, x_cp = coefficients(STAGE2, 20.0)
    assert (c_a, c_na, x_cp * 12.0) == pytest.approx((0.14, 2.3, 150.0))


@pytest.mark.parametrize("alt, v_rw, mach", [
    (18900.0, 1900.0, 1.82), (95700.0, 6040.0, 6.11), (236000.0, 8150.0, 8.50),
    (450000.0, 12400.0, 14.0), (601000.0, 14600.0, 16.5), (879000.0, 28000.0, 31.7)])
def test_table2_mach_column_from_the_held_180k_atmosphere(alt, v_rw, mach):
    a = ussa62_isothermal_180k(alt)[3]
    assert v_rw / a == pytest.approx(mach, abs=0.006 * mach + 0.005)


def _state(alt=300000.0 * 3, w=14000.0, v=(0.0, 26000.0, 0.0), h=(0.0, 0.0, 0.0)):
    r = orbital.A_E + alt
    # xi along +y (velocity), eta along +z, zeta = xi x eta = +x
    return [r, 0.0, 0.0, *v, *h, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, w / G0]


def test_derivative_shape_and_coast_is_pure_gravity():
    f = make_derivative(MARTINSEN_VEHICLE)
    y = _state(alt=2.0e6)
    d = f(300.0, y, (2, 0.0, 0.0, 0.0, 1))       # stage 3 burnt out at t = 300 s
    assert isinstance(d, tuple) and len(d) == N_STATE
    g = zg.gravity_zonal(*y[:3], orbital.MU, orbital.A_E, zg.KOZAI1964_J2, zg.KOZAI1964_J3,
                         zg.KOZAI1964_J4, zg.KOZAI1964_J5, zg.KOZAI1964_J6)
    assert d[3:6] == pytest.approx(g, rel=1e-12, abs=1e-12)
    assert d[18] == 0.0 and d[6:9] == (0.0, 0.0, 0.0)


def test_thrust_acceleration_mass_rate_and_pitch_sign():
    f = make_derivative(MARTINSEN_VEHICLE)
    y = _state(alt=2.0e6)
    out = {}
    d = f(131.6, y, (2, 0.02, 0.0, 0.0, 1), out)
    m = y[18]
    # axial thrust along xi (+y) and the gimbal side force along +zeta (+x) for delta_theta > 0
    g = f(300.0, y, (2, 0.0, 0.0, 0.0, 1))
    assert (d[4] - g[4]) * m == pytest.approx(40000.0 * math.cos(0.02), rel=1e-12)
    assert (d[3] - g[3]) * m == pytest.approx(40000.0 * math.sin(0.02), rel=1e-12)
    assert d[18] == pytest.approx(-40000.0 / (G0 * 280.0))
    # positive delta_theta: positive pitch moment (H_eta grows: nose down, toward -zeta)
    l_n = STAGE3.x_nozzle_ft - out["x_cg_ft"]
    assert d[7] == pytest.approx(40000.0 * math.sin(0.02) * l_n)
    # yaw: positive delta_psi gives positive H_zeta (nose left); roll: positive delta_phi, +H_xi
    d = f(131.6, y, (2, 0.0, 0.02, 0.02, 1))
    assert d[8] > 0.0 and d[6] == pytest.approx(40000.0 * 1.4 * math.sin(0.02))


def test_direction_cosine_rates_and_torque_free_rotation():
    f = make_derivative(MARTINSEN_VEHICLE)
    ixx, iyy, _ = mass_properties(14000.0)
    y = _state(alt=2.0e6, h=(0.1 * ixx, 0.2 * iyy, -0.05 * iyy))
    d = f(300.0, y, (2, 0.0, 0.0, 0.0, 1))
    w = (0.1, 0.2, -0.05)
    eta, zeta = y[12:15], y[15:18]
    # xi' = w_zeta eta - w_eta zeta
    assert d[9:12] == pytest.approx(tuple(w[2] * a - w[1] * b for a, b in zip(eta, zeta)))
    # torque-free, constant mass: H' = -omega x H in body axes keeps |H| (H . H' = 0)
    h = y[6:9]
    assert sum(a * b for a, b in zip(h, d[6:9])) == pytest.approx(0.0, abs=1e-9)


def test_normal_force_acts_at_the_centre_of_pressure():
    """An angle of attack in the pitch plane gives a normal force opposite the cross flow and a
    destabilising moment (CP ahead of CG), as eq. (25)."""
    f = make_derivative(MARTINSEN_VEHICLE)
    r = orbital.A_E + 30000.0
    # wind in the xi-zeta plane: 2 deg with the wind below the nose (component along -zeta)
    a = math.radians(2.0)
    v_rw = 2000.0
    # xi = +y, zeta = +x: relative wind = v (cos a xi - sin a zeta) + omega x r
    vx = -v_rw * math.sin(a)
    vy = v_rw * math.cos(a) + orbital.OMEGA_E * r
    y = [r, 0.0, 0.0, vx, vy, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0,
         60000.0 / G0]
    out = {}
    d = f(200.0, y, (0, 0.0, 0.0, 0.0, 1), out)   # stage 1 burnt out: aero only
    f_neta, f_nzeta = out["f_n_body"]
    assert f_neta == pytest.approx(0.0, abs=1e-9)
    assert f_nzeta > 0.0
    assert f_nzeta == pytest.approx(out["c_n_alpha"] * a * out["qbar_psf"] * 23.76, rel=1e-6)
    # moment about eta: F_Nzeta (X_CP - X_CG) < 0 (CP ahead) pushes the nose further up
    assert d[7] == pytest.approx(f_nzeta * (out["x_cp_ft"] - out["x_cg_ft"]), rel=1e-9)
    assert d[7] < 0.0


def test_burn_out_weights_integrate_the_whole_burn():
    # The flown mass at each stage's burn-out equals the exact integral of its thrust curve:
    # stage 1 burns out inside a step (56.598 s, the step is split there), stage 2 on a step
    # boundary (131.6 s; the closed burn interval lets that step's last RK stage burn). Before
    # the fix stage 2 ended 0.47 lb heavy (its last RK stage saw no flow) and stage 1's step
    # integrated straight through the cut-off.
    from sim_server.boost.flight import BoostFlight
    fl = BoostFlight(30.7e6, 0.3, 55.0)
    seen = {}
    while fl.k < 13160:                       # to 131.6 s, before stage 3's ignition
        fl.step()
        if fl.k in (5660, 13160):             # 56.60 s and 131.60 s, before any staging
            seen[fl.k] = fl.y[18] * G0
    assert seen[5660] == pytest.approx(100000.0 - _burned_lb(STAGE1, STAGE1.burn_time_s),
                                       abs=1e-6)
    assert seen[13160] == pytest.approx(36000.0 - _burned_lb(STAGE2, STAGE2.burn_time_s),
                                        abs=1e-6)
