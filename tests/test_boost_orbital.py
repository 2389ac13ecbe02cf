"""Appendix I/II round trip and the required velocity (docs/model/boost.md 12(a), 12(b1)-(b2))."""
import math
import random

import pytest

from sim_server.boost import orbital
from sim_server.boost.orbital import (A_E, MU, Infeasible, elements_from_state,
                                      required_velocity, required_velocity_summary,
                                      state_from_elements)


def _rand_elements(rng):
    a = rng.uniform(21e6, 120e6)
    e = rng.uniform(0.01, 0.9)
    i = rng.uniform(0.01, math.pi - 0.01)
    w = rng.uniform(0.0, 2 * math.pi)
    om = rng.uniform(0.0, 2 * math.pi)
    period = 2 * math.pi * math.sqrt(a ** 3 / MU)
    t = rng.uniform(0.0, period)
    return a, e, i, w, om, t, period


def _ang(d):
    d = math.fmod(d, 2 * math.pi)
    return min(abs(d), 2 * math.pi - abs(d))


def test_elements_state_elements_round_trip():
    rng = random.Random(8)
    worst = 0.0
    for _ in range(3000):
        a, e, i, w, om, t, period = _rand_elements(rng)
        s = state_from_elements(a, e, i, w, om, t)
        a2, e2, i2, w2, om2, t2 = elements_from_state(*s)
        errs = (abs(a2 / a - 1), abs(e2 - e), abs(i2 - i), _ang(w2 - w), _ang(om2 - om),
                _ang(2 * math.pi * (t2 - t) / period))
        worst = max(worst, max(errs))
    assert worst <= 1e-9, worst


def _state_err(s, s2):
    r = math.sqrt(sum(v * v for v in s[:3]))
    v = math.sqrt(sum(v * v for v in s[3:]))
    dr = math.sqrt(sum((p - q) ** 2 for p, q in zip(s[:3], s2[:3])))
    dv = math.sqrt(sum((p - q) ** 2 for p, q in zip(s[3:], s2[3:])))
    return dr / r, dv / v


def test_state_elements_state_round_trip_including_i0_and_e0():
    rng = random.Random(68)
    worst = 0.0
    cases = []
    for _ in range(2000):
        a, e, i, w, om, t, _p = _rand_elements(rng)
        cases.append((a, e, i, w, om, t))
    # singular corners: equatorial, retrograde equatorial, near-circular
    for (e, i) in ((0.3, 0.0), (0.3, math.pi), (1e-9, 0.9), (1e-9, 0.0), (0.05, 1e-12)):
        for k in range(20):
            cases.append((30.7e6, e, i, 0.3 * k, 0.1 * k, 100.0 * k))
    for c in cases:
        s = state_from_elements(*c)
        s2 = state_from_elements(*elements_from_state(*s))
        worst = max(worst, *_state_err(s, s2))
    assert worst <= 1e-9, worst


def test_required_velocity_equals_orbit_velocity():
    """12(b1): at a post-perigee ascending state of a known orbit V_REQ is that velocity."""
    rng = random.Random(1968)
    worst = 0.0
    n = 0
    while n < 2000:
        a, e, i, w, om, t, period = _rand_elements(rng)
        s = state_from_elements(a, e, i, w, om, t)
        el = elements_from_state(*s)
        nu_plus_w = math.atan2(*_su_cu(s, i, om))
        nu = _nu(s, a, e)
        if not (0.0 < nu < math.pi) or math.cos(nu_plus_w) <= 1e-6:
            continue
        n += 1
        vr = required_velocity(s[0], s[1], s[2], a, e, i)
        v = math.sqrt(sum(x * x for x in s[3:]))
        dv = math.sqrt(sum((p - q) ** 2 for p, q in zip(vr, s[3:])))
        worst = max(worst, dv / v)
        assert el  # elements computed
    assert worst <= 1e-9, worst


def _su_cu(s, i, om):
    x, y, z = s[:3]
    r = math.sqrt(x * x + y * y + z * z)
    cu = (x * math.cos(om) + y * math.sin(om)) / r
    su = z / (r * math.sin(i))
    return su, cu


def _nu(s, a, e):
    x, y, z, vx, vy, vz = s
    r = math.sqrt(x * x + y * y + z * z)
    rv = x * vx + y * vy + z * vz
    return math.atan2(rv * math.sqrt(a * (1 - e * e) / MU) / r, a * (1 - e * e) / r - 1)


def test_required_velocity_equatorial_target():
    a, e = 30.7e6, 0.3
    s = state_from_elements(a, e, 0.0, 0.4, 0.0, 300.0)
    vr = required_velocity(s[0], s[1], s[2], a, e, 0.0)
    assert max(abs(p - q) for p, q in zip(vr, s[3:])) < 1e-7


def test_trajectory1_required_velocity_at_injection_radius():
    """12(b2): 28,855.3 +- 1 ft/s, 4.660 +- 0.005 deg, nu 20.372 +- 0.01 deg."""
    v, vh, vr, gam, nu = required_velocity_summary(A_E + 879000.0, 30.7e6, 0.3)
    assert abs(v - 28855.3) <= 1.0
    assert abs(vh - 28759.9) <= 1.0 and abs(vr - 2344.2) <= 1.0
    assert abs(gam - 4.660) <= 0.005
    assert abs(nu - 20.372) <= 0.01


def test_trajectory1_required_velocity_at_perigee_is_horizontal():
    v, vh, vr, gam, nu = required_velocity_summary(30.7e6 * 0.7, 30.7e6, 0.3)
    assert abs(v - 29181.1) <= 0.5
    assert vr == 0.0 and gam == 0.0


def test_required_velocity_vector_at_injection_radius_latitude_33():
    """The full eq. (32)-(36) vector at r = a_e + 879,000 ft, 33 deg N, i = 55 deg."""
    r = A_E + 879000.0
    lat = math.radians(33.0)
    x, y, z = r * math.cos(lat), 0.0, r * math.sin(lat)
    vx, vy, vz = required_velocity(x, y, z, 30.7e6, 0.3, math.radians(55.0))
    v = math.sqrt(vx * vx + vy * vy + vz * vz)
    radial = (x * vx + y * vy + z * vz) / r
    assert abs(v - 28855.3) <= 1.0
    assert abs(math.degrees(math.asin(radial / v)) - 4.660) <= 0.005
    el = elements_from_state(x, y, z, vx, vy, vz)
    assert abs(el[0] / 30.7e6 - 1) < 1e-12 and abs(el[1] - 0.3) < 1e-12
    assert abs(math.degrees(el[2]) - 55.0) < 1e-10
    # ascending pass: moving north
    assert vz > 0.0


def test_required_velocity_refuses_infeasible_positions():
    with pytest.raises(Infeasible):
        required_velocity(A_E + 100000.0, 0.0, 0.0, 30.7e6, 0.3, 0.9)   # below r_p
    with pytest.raises(Infeasible):
        r = 21.6e6
        lat = math.radians(40.0)
        required_velocity(r * math.cos(lat), 0.0, r * math.sin(lat), 30.7e6, 0.3,
                          math.radians(30.0))
    assert orbital.OMEGA_E == 7.2921151e-5
