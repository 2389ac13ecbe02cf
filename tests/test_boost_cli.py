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


def test_dt_option_is_the_integration_step_of_a_boost():
    # `run SCENARIO --dt S` works for every vehicle: on the boost it is integration.dt
    a = udoftt("run", "boost01", "--dt", "0.05")
    b = udoftt("run", "boost01", "--set", 'integration.dt="0.05 s"')
    assert a.returncode == 0 and b.returncode == 0, a.stderr + b.stderr
    # 215.85 s: a regression pin from our own output at dt 0.05 s
    assert a.stdout == b.stdout and "cut-off at 215.85 s" in a.stdout


def test_dt_out_of_range_is_one_line_and_exit_2():
    for dt, words in (("0.5", "integration.dt: expected 1e-4 .. 0.1 s"), ("-1", "--dt")):
        p = udoftt("run", "boost01", "--dt", dt)
        assert p.returncode == 2 and words in p.stderr, p.stderr
        assert p.stderr.count("\n") == 1 and "Traceback" not in p.stderr
