"""`udoftt run boostNN` through the real CLI: events and the achieved orbit; infeasible targets
are refused before launch with a clear message and exit 2."""
from conftest import udoftt


def test_run_boost01_reaches_orbit():
    p = udoftt("run", "boost01")
    assert p.returncode == 0, p.stderr
    for word in ("lift_off", "staging", "perigee_radius_reached", "cutoff", "orbit_achieved",
                 "achieved a"):
        assert word in p.stdout


def test_infeasible_case_refused_before_launch():
    p = udoftt("run", "boost09")
    assert p.returncode == 2
    assert "not reachable" in p.stderr and "WTR" in p.stderr and "Traceback" not in p.stderr
    assert "lift_off" not in p.stdout
