"""Table 3 scenario files (docs/model/boost.md 11.3, 12(d), 14.14)."""
import math

import pytest

from sim_server.boost import scenario as bs
from sim_server.boost.table3 import NAMES, run_case

FLIES = [f"boost{n:02d}" for n in (1, 2, 3, 4, 5, 6, 7, 8, 10, 11, 13, 14, 15, 16)]
NOT_REACHABLE = ["boost12", "boost03_as_printed", "boost14_as_printed"]


def test_every_table3_scenario_loads():
    cases = set()
    for name in NAMES:
        scn = bs.load(name)
        assert scn.name == name
        assert scn.dt == 0.01 and scn.tilt_deg == pytest.approx(34.0)
        assert scn.wn == pytest.approx(2.2) and scn.zeta == 0.7
        cases.add(scn.table3_case)
    assert cases == set(range(1, 17))
    s3, s14 = bs.load("boost03"), bs.load("boost14")
    assert (s3.a_ft, s3.e) == (43e6, 0.5) and s14.a_ft == 43e6
    assert bs.load("boost03_as_printed").e == 0.4 and bs.load("boost14_as_printed").a_ft == 45e6
    s11 = bs.load("boost11")
    assert s11.inc_deg == 0.0 and s11.lat_deg == 0.0


def test_latitude_above_inclination_is_refused_before_launch():
    scn = bs.load("boost09")
    with pytest.raises(bs.NotReachable, match="not reachable: launch latitude 34.60 deg"):
        bs.run(scn)
    for name in FLIES + NOT_REACHABLE:
        assert bs.check_feasible(bs.load(name))


def _doc(**target):
    t = {"semimajor_axis": "30.7e6 ft", "eccentricity": 0.3, "inclination": "55 deg"}
    t.update(target)
    return {"scenario": {"name": "x", "kind": "boost"},
            "launch": {"latitude": "28.5 deg", "longitude": "-80.55 deg"}, "target": t}


def test_loader_rejects_bad_input():
    assert bs.from_dict(_doc()).inc_deg == pytest.approx(55.0)
    with pytest.raises(bs.BoostScenarioError, match="target.semimajor_axis"):
        bs.from_dict(_doc(semimajor_axis=30.7e6))          # bare number
    with pytest.raises(bs.BoostScenarioError, match="eccentricity"):
        bs.from_dict(_doc(eccentricity=0.0))
    d = _doc()
    d["target"]["apogee"] = "1 ft"
    with pytest.raises(bs.BoostScenarioError, match="unknown key target.apogee"):
        bs.from_dict(d)
    d = _doc()
    d["scenario"]["kind"] = "reentry"
    with pytest.raises(bs.BoostScenarioError, match="not a boost scenario"):
        bs.from_dict(d)


@pytest.mark.slow
@pytest.mark.parametrize("name", FLIES)
def test_table3_case_reaches_its_orbit(name):
    row = run_case(name)
    assert row["status"] == "orbit", row
    assert abs(row["da"]) <= 0.003 and abs(row["de"]) <= 0.0015 and abs(row["di"]) <= 0.05
    assert row["vgo"] < 10.0
    assert not math.isnan(row["t"])


@pytest.mark.slow
@pytest.mark.parametrize("name", NOT_REACHABLE)
def test_table3_propellant_shortfall_ends_not_reachable(name):
    row = run_case(name)
    assert row["status"] == "not_reachable"
    assert "out of fuel before the perigee radius" in row["reason"]


@pytest.mark.parametrize("item, message", [
    ('target.inclination="190 deg"', "target.inclination: expected 0 .. 180 deg, got 190 deg"),
    ('target.semimajor_axis="2.2e7 ft"', "target.semimajor_axis: the perigee radius a(1 - e)"),
    ('integration.dt="1 s"', "integration.dt: expected 1e-4 .. 0.1 s, got 1 s"),
    ('stop.max_time="-5 s"', "stop.max_time: expected 0 .. 3600 s"),
    ("autopilot.zeta=0", "autopilot.zeta: expected a positive value, got 0"),
    ('guidance.tilt_angle="120 deg"', "guidance.tilt_angle: expected 0 .. 90 deg"),
    ('launch.latitude="95 deg"', "launch.latitude: expected -90 .. 90 deg"),
])
def test_values_the_equations_cannot_fly_are_refused(item, message):
    from conftest import udoftt

    p = udoftt("run", "boost01", "--set", item)
    assert p.returncode == 2 and message in p.stderr and "Traceback" not in p.stderr, p.stderr
