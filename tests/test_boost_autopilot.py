"""AGC autopilot (Martinsen eqs. 26-31): the linearised closed loop has the asked-for wn, zeta.

The plant coefficients are measured by finite differences of the real 6-DOF derivative
(sim_server/boost/dynamics.py), so the test checks the gains against the signs and lever arms
the equations of motion actually use, not only the algebra of eq. (31).
"""
import math

import pytest

from sim_server.boost import autopilot, orbital
from sim_server.boost.dynamics import make_derivative
from sim_server.boost.vehicle import G0, MARTINSEN_VEHICLE, STAGE1, STAGE2, STAGE3, mass_properties
from sim_server.planet.us76 import ussa62_isothermal_180k


def _aligned_state(alt, v_rw, w_lb):
    """Body along the relative wind (xi = +y), eta = +z, zeta = +x, at rest rotationally."""
    r = orbital.A_E + alt
    return [r, 0.0, 0.0, 0.0, v_rw + orbital.OMEGA_E * r, 0.0, 0.0, 0.0, 0.0,
            0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, w_lb / G0]


def _pitched(y, eps):
    """Rotate the body by +eps about eta (nose toward -zeta: theta - gamma = +eps)."""
    y = list(y)
    xi, zeta = y[9:12], y[15:18]
    c, s = math.cos(eps), math.sin(eps)
    y[9:12] = [c * a - s * b for a, b in zip(xi, zeta)]
    y[15:18] = [s * a + c * b for a, b in zip(xi, zeta)]
    return y


CASES = [  # (stage index, t, alt ft, V_RW ft/s, weight lb): max-q, transonic, stage 2, stage 3
    (0, 36.8, 36150.0, 2900.0, 60000.0),
    (0, 20.0, 12000.0, 1150.0, 79000.0),
    (1, 60.0, 110000.0, 6200.0, 34900.0),
    (2, 140.0, 500000.0, 13000.0, 12800.0),
]


@pytest.mark.parametrize("k, t, alt, v_rw, w", CASES)
def test_linearised_pitch_loop_has_requested_wn_and_zeta(k, t, alt, v_rw, w):
    f = make_derivative(MARTINSEN_VEHICLE)
    st = MARTINSEN_VEHICLE.stages[k]
    y = _aligned_state(alt, v_rw, w)
    out = {}
    f(t, y, (k, 0.0, 0.0, 0.0, 1), out)
    i_yy = out["i_yy"]
    h = 1e-5
    b = f(t, y, (k, h, 0.0, 0.0, 1))[7] / (h * i_yy)              # d(theta'')/d(delta)
    a = f(t, _pitched(y, h), (k, 0.0, 0.0, 0.0, 1))[7] / (h * i_yy)  # d(theta'')/d(theta)
    gains = autopilot.agc_gains(out["i_xx"], i_yy, out["x_cg_ft"], st.x_nozzle_ft,
                                st.roll_arm_ft, out["thrust_lb"], out["qbar_psf"],
                                st.ref_area_ft2, out["c_n_alpha"], out["x_cp_ft"])
    # theta'' = b delta + a theta, delta = -K_thdot theta' - K_th theta
    c1 = b * gains[2]
    c0 = b * gains[3] - a
    wn = math.sqrt(c0)
    assert wn == pytest.approx(autopilot.WN_PITCH, rel=1e-3)
    assert c1 / (2.0 * wn) == pytest.approx(autopilot.ZETA_PITCH, rel=1e-3)
    if out["qbar_psf"] > 100.0:
        assert a > 0.0          # statically unstable airframe (CP ahead of CG)
    assert autopilot.closed_loop_pitch(i_yy, out["x_cg_ft"], st.x_nozzle_ft, out["thrust_lb"],
                                       out["qbar_psf"], st.ref_area_ft2, out["c_n_alpha"],
                                       out["x_cp_ft"], gains) == \
        pytest.approx((autopilot.WN_PITCH, autopilot.ZETA_PITCH), rel=1e-9)


def test_roll_loop_has_requested_wn_and_zeta():
    f = make_derivative(MARTINSEN_VEHICLE)
    y = _aligned_state(50000.0, 3000.0, 55000.0)
    out = {}
    f(40.0, y, (0, 0.0, 0.0, 0.0, 1), out)
    h = 1e-5
    b = f(40.0, y, (0, 0.0, 0.0, h, 1))[6] / (h * out["i_xx"])
    gains = autopilot.agc_gains(out["i_xx"], out["i_yy"], out["x_cg_ft"], STAGE1.x_nozzle_ft,
                                STAGE1.roll_arm_ft, out["thrust_lb"], out["qbar_psf"],
                                STAGE1.ref_area_ft2, out["c_n_alpha"], out["x_cp_ft"])
    wn = math.sqrt(b * gains[1])
    assert wn == pytest.approx(autopilot.WN_ROLL, rel=1e-3)
    assert b * gains[0] / (2.0 * wn) == pytest.approx(autopilot.ZETA_ROLL, rel=1e-3)


def test_error_signal_signs_and_limits():
    xi, eta, zeta = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
    d = math.radians(3.0)
    # command tipped toward -zeta (nose down): theta below theta_c
    c = (math.cos(d), 0.0, -math.sin(d))
    e_th, e_ps, e_ph = autopilot.attitude_errors(xi, eta, zeta, c, eta)
    assert e_th == pytest.approx(-d) and e_ps == pytest.approx(0.0, abs=1e-15)
    # command toward +eta (nose left): psi below psi_c
    c = (math.cos(d), math.sin(d), 0.0)
    e_th, e_ps, _ = autopilot.attitude_errors(xi, eta, zeta, c, eta)
    assert e_ps == pytest.approx(-d) and e_th == pytest.approx(0.0, abs=1e-15)
    # body rolled by +phi about xi relative to the reference: positive roll error
    phi = 0.1
    eta_r = (0.0, math.cos(phi), -math.sin(phi))
    assert autopilot.attitude_errors(xi, eta, zeta, xi, eta_r)[2] == pytest.approx(math.sin(phi))
    # large errors: angle-scaled (not sine) and limited to 6 deg
    c = (0.0, 0.0, -1.0)
    assert autopilot.attitude_errors(xi, eta, zeta, c, eta)[0] == pytest.approx(-math.pi / 2)
    gains = (1.0, 1.0, 1.0, 1.0)
    lim = MARTINSEN_VEHICLE.nozzle_limit_rad
    assert autopilot.deflections(gains, -1.0, 1.0, 0.0, 0.0, 0.0, 0.0, lim) == \
        pytest.approx((lim, -lim, 0.0))
    assert lim == pytest.approx(math.radians(6.0))


def test_gains_use_current_mass_properties():
    p = ussa62_isothermal_180k(0.0)
    ixx0, iyy0, xcg0 = mass_properties(100000.0)
    ixx1, iyy1, xcg1 = mass_properties(41630.0)
    g0 = autopilot.agc_gains(ixx0, iyy0, xcg0, STAGE1.x_nozzle_ft, 1.9, 125000.0, 0.0, 23.76,
                             2.6, 250.0 / 12.0)
    g1 = autopilot.agc_gains(ixx1, iyy1, xcg1, STAGE1.x_nozzle_ft, 1.9, 125000.0, 0.0, 23.76,
                             2.6, 250.0 / 12.0)
    assert g1[2] < g0[2] and g1[0] < g0[0]
    # with dynamic pressure the C_N-alpha term of K_theta (eq. 31) enters, and it too follows
    # the current X_CG: (C_Na q S (X_CG - X_CP))/(T l_N), X_CP 250 in from the nose
    q, s_ref, c_na, x_cp, thr = 2000.0, 23.76, 2.6, 250.0 / 12.0, 125000.0
    for ixx, iyy, xcg, g_still in ((ixx0, iyy0, xcg0, g0), (ixx1, iyy1, xcg1, g1)):
        g_q = autopilot.agc_gains(ixx, iyy, xcg, STAGE1.x_nozzle_ft, 1.9, thr, q, s_ref, c_na,
                                  x_cp)
        aero = c_na * q * s_ref * (xcg - x_cp) / (thr * (STAGE1.x_nozzle_ft - xcg))
        assert aero > 0.0                           # CP ahead of the CG: more gain needed
        assert g_q[3] - g_still[3] == pytest.approx(aero, rel=1e-12)
        assert g_q[:3] == g_still[:3]               # the rate and roll gains have no aero term
    aero0 = c_na * q * s_ref * (xcg0 - x_cp) / (thr * (STAGE1.x_nozzle_ft - xcg0))
    aero1 = c_na * q * s_ref * (xcg1 - x_cp) / (thr * (STAGE1.x_nozzle_ft - xcg1))
    assert abs(aero1 / aero0 - 1.0) > 0.1           # the CG moved: the aero term moved with it
    assert p[1] > 2000.0
    assert STAGE2.x_nozzle_ft > STAGE3.x_nozzle_ft
