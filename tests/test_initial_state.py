"""Appendix D.3 initial conditions (docs/model/reentry.md 8.2 and 13.4.4)."""
import math

import pytest

from sim_server.dynamics.initial import initial_kinematics
from sim_server.scenario.loader import load_scenario


def test_case2_appendix_d3():
    sc = load_scenario("case2")
    k = initial_kinematics(sc.initial, sc.model)
    u, v, w = k.uvw_inertial_body_ft_s
    # REGRESSION PINS of our own computation from the initial conditions (docs/model/reentry.md
    # 13.4.4; the independent reproduction gives the same): not published numbers. The printed
    # ones, 23,178.450 / 6,189.7513, follow from a path angle rounded to 0.9518 deg and are
    # the validation below, to 0.1 ft/s
    assert k.sink_rate_ft_s == pytest.approx(398.5017, abs=0.02)
    assert u == pytest.approx(23_178.454, abs=0.02)
    assert w == pytest.approx(6_189.739, abs=0.02)
    assert v == pytest.approx(-668.132, abs=0.02)
    # and the printed report values themselves, to 0.1 ft/s as the work item asks
    assert k.sink_rate_ft_s == pytest.approx(398.50, abs=0.1)
    assert u == pytest.approx(23_178.45, abs=0.1)
    assert w == pytest.approx(6_189.75, abs=0.1)
    assert k.v_er_ft_s == pytest.approx(1_336.2661, abs=1e-3)
    assert math.sqrt(u * u + v * v + w * w) == pytest.approx(24_000.0, abs=1e-6)


def test_case1_initial_state():
    # REGRESSION PINS: our own values (docs/model/reentry.md 8.2; the report prints none for
    # Case I)
    sc = load_scenario("case1")
    k = initial_kinematics(sc.initial, sc.model)
    u, v, w = k.uvw_inertial_body_ft_s
    assert k.v_t_ft_s == pytest.approx(22_453.81, abs=0.02)
    assert k.sink_rate_ft_s == pytest.approx(391.93, abs=0.02)
    assert u == pytest.approx(23_189.175, abs=0.02)
    assert w == pytest.approx(6_185.64, abs=0.02)
    assert v == pytest.approx(0.0, abs=1e-9)


def test_s4_non_rotating_initial_state():
    # REGRESSION PIN: our own values (docs/model/reentry.md 8.2), not printed in the report
    sc = load_scenario("s4")
    k = initial_kinematics(sc.initial, sc.model)
    u, v, w = k.uvw_inertial_body_ft_s
    assert (u, v, w) == pytest.approx((23_182.22, 0.0, 6_211.66), abs=0.02)


def test_production_and_reference_start_from_the_same_state():
    from sim_server.simulation import Simulation
    from sim_server.verify.seed import complete_reference_variant, production_variant

    for name in ("case1", "case2"):
        sc = load_scenario(name)
        a = Simulation(production_variant(sc)).outputs()
        b = Simulation(complete_reference_variant(sc)).outputs()
        for key in ("alt_ft", "v_rel_ft_s", "gamma_deg", "heading_deg", "alpha_deg", "beta_deg",
                    "bank_deg", "pitch_deg", "lat_deg", "lon_deg", "v_inertial_ft_s"):
            assert a[key] == pytest.approx(b[key], abs=1e-9), key
