"""Trajectories 1-3 flown in 6-DOF to cut-off (docs/model/boost.md 12(b3), 12(c), 12(d))."""
import math

import pytest

from sim_server.boost import orbital
from sim_server.boost.flight import fly
from sim_server.boost.table2 import compare

TARGETS = {1: (30.7e6, 0.3, 55.0), 2: (23.9e6, 0.1, 55.0), 3: (43.0e6, 0.5, 55.0)}


@pytest.fixture(scope="module")
def traj1():
    return fly(*TARGETS[1])


def _terminal(res, a, e, i_deg):
    assert res.status == "orbit", res.reason
    assert res.vgo_cutoff < 10.0
    a2, e2, i2 = res.elements[:3]
    assert abs(a2 / a - 1.0) <= 0.003
    assert abs(e2 - e) <= 0.0015
    assert abs(math.degrees(i2) - i_deg) <= 0.05


def test_trajectory1_reaches_the_target_orbit(traj1):
    _terminal(traj1, *TARGETS[1])


@pytest.mark.parametrize("n", [2, 3])
def test_trajectories_2_and_3_reach_their_orbits(n):
    _terminal(fly(*TARGETS[n]), *TARGETS[n])


def test_trajectory1_against_table2(traj1):
    rows = compare(traj1)
    bad = [r for r in rows if r[6] is False]
    assert not bad, bad
    assert len([r for r in rows if r[6]]) >= 40


def test_trajectory1_events_and_max_q(traj1):
    names = [(round(t, 6), n) for t, n, _ in traj1.events]
    assert (57.0, "staging") in names and (131.6, "staging") in names
    kinds = [n for _, n in names]
    # REGRESSION PIN: the event order of our own flight (the thesis prints no event list); the
    # order of the phases follows docs/model/boost.md 8, the rest is ours
    assert kinds == ["lift_off", "tilt", "gravity_turn", "no_attitude_control", "staging",
                     "staging", "perigee_radius_reached", "cutoff", "orbit_achieved"]
    # the stage-1 coast between burn-out (56.598 s) and stage-2 ignition holds no attitude
    t_nc = [t for t, n in names if n == "no_attitude_control"][0]
    assert 56.59 < t_nc < 56.62
    t_tilt = [t for t, n in names if n == "tilt"][0]
    assert 2.5 < t_tilt < 4.0                      # 150 ft/s relative wind at ~3.2 s
    q, alt, _t = traj1.max_q
    assert 30000.0 <= alt <= 45000.0
    assert q == pytest.approx(2800.0, rel=0.1)


def test_trajectory1_cutoff_state(traj1):
    """12(b3): speed within 0.5 % of 28,855, path angle within 0.5 deg of 4.66, nu within 2 deg
    of 20.37; and the self-check against (r, V_REQ(r))."""
    x, y, z, vx, vy, vz = traj1.state[:6]
    r = math.sqrt(x * x + y * y + z * z)
    v = math.sqrt(vx * vx + vy * vy + vz * vz)
    assert abs(v / 28855.0 - 1.0) <= 0.005
    gam = math.degrees(math.asin((x * vx + y * vy + z * vz) / (r * v)))
    assert abs(gam - 4.66) <= 0.5
    a, e, i = traj1.elements[:3]
    nu = math.degrees(math.acos((a * (1 - e * e) / r - 1.0) / e))
    assert abs(nu - 20.37) <= 2.0
    vr = orbital.required_velocity(x, y, z, 30.7e6, 0.3, math.radians(55.0))
    a_r, e_r, i_r = orbital.elements_from_state(x, y, z, *vr)[:3]
    assert abs(a / a_r - 1.0) <= 0.0013
    assert abs(e - e_r) <= 0.00086
    assert abs(math.degrees(i - i_r)) <= 0.015


def test_flight_is_deterministic_and_direction_cosines_stay_orthonormal():
    r1 = fly(*TARGETS[1], t_max=20.0, history_every=100)
    r2 = fly(*TARGETS[1], t_max=20.0, history_every=100)
    assert r1.status == "timeout" and r1.history == r2.history
    assert len(r1.history) == 21
    h = r1.history[-1]
    assert h["phase"] == "gravity_turn" and h["theta_from_vertical_deg"] > 30.0
    assert r1.state == r2.state
    xi, eta, zeta = r1.state[9:12], r1.state[12:15], r1.state[15:18]
    dot = lambda a, b: sum(p * q for p, q in zip(a, b))  # noqa: E731
    for u in (xi, eta, zeta):
        assert dot(u, u) == pytest.approx(1.0, abs=1e-14)
    assert abs(dot(xi, eta)) < 1e-14 and abs(dot(eta, zeta)) < 1e-14
