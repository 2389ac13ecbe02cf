"""The report's published tables (docs/model/reentry.md 9) against both formulations.

Every number below is a row of `udoftt verify seed`: the bars are set in sim_server.verify.seed
(production: the work item's bars; reference: docs/model/reentry.md 13.5). Cells the specification
marks as misprinted, reconstructed or hand-calculated carry status "reported" and are listed
but not failed; a reported cell that starts to pass is fine, a new failure is not.
"""
import math

import pytest

from sim_server.verify import published as pub
from sim_server.verify.checks import judge

# Reference-formulation cells where the report prints a number that an independent
# reproduction from the report alone does not give, while it gives ours to the printed digit
# (sim_server.verify.published.REPRODUCED; evidence in docs/validation/seed.md): reported.
REPRODUCED_CELLS = {
    ("Table 6.1", "s4", "first max v_ft_s"),     # ours and the reproduction 22,913; printed 22,933
    ("Table 6.1", "s6", "first min gamma_deg"),  # 0.1565; printed 0.1374
    ("Table 6.2", "s6", "T6.2 beta_max"),        # 2.35; printed 2.39
}


def test_a_reproduced_cell_is_reported_only_at_the_reproduction_value():
    # S4's first-maximum V: printed 22,933, the reproduction 22,913, bar 10 ft/s
    repro = pub.REPRODUCED[("s4", "max", "v_ft_s")]
    args = ("Table 6.1 reference", "s4", "first max v_ft_s")
    assert judge(*args, 22_913.3, 22_933.0, 10.0, "10 ft/s", reproduction=repro).status == "reported"
    assert judge(*args, 22_927.0, 22_933.0, 10.0, "10 ft/s", reproduction=repro).status == "pass"
    # a real miss is not absorbed: one ft/s off the reproduction, or far off, still fails
    for ours in (22_914.0, 22_900.0, 22_960.0):
        assert judge(*args, ours, 22_933.0, 10.0, "10 ft/s", reproduction=repro).status == "FAIL"
    # and to the printed digit means the printed digit: 0.1565 vs 0.1566 is a miss
    g = pub.REPRODUCED[("s6", "min", "gamma_deg")]
    args = ("Table 6.1 reference", "s6", "first min gamma_deg")
    assert judge(*args, 0.15652, 0.1374, 0.002, "0.002 deg", reproduction=g).status == "reported"
    assert judge(*args, 0.1566, 0.1374, 0.002, "0.002 deg", reproduction=g).status == "FAIL"


def _rows(report, prefix):
    rows = [c for c in report.checks if c.group.startswith(prefix)]
    assert rows, prefix
    return rows


def _assert_all_pass(rows):
    bad = [f"{c.case} {c.item}: ours {c.ours:.6g} published {c.published:.6g} tol {c.tol_text}"
           for c in rows if c.failed]
    assert not bad, "\n".join(bad)


@pytest.mark.slow
def test_table_5_1_production(seed_report):
    rows = _rows(seed_report, "Table 5.1 production")
    assert len(rows) == 3 * 14
    _assert_all_pass(rows)
    # the one known miss is Case II's end heading (complete transport rate, 13.2) and it is
    # reported with its cause, not hidden
    reported = [(c.case, c.item) for c in rows if c.status == "reported"]
    assert reported == [("case2", "end heading_deg")]


@pytest.mark.slow
def test_table_5_1_reference(seed_report):
    _assert_all_pass(_rows(seed_report, "Table 5.1 reference"))


@pytest.mark.slow
def test_regression_pins_reference_table_5_1(seed_report):
    # REGRESSION PINS, not validation: values of our own output when this was written (they
    # also equal the independent reproduction's, docs/model/reentry.md 9.1). The report prints
    # 206,677 / 207,337 / 49.17; those are judged against the bars by the test above. A model
    # change that moves these must say why.
    by = {(c.case, c.item): c for c in _rows(seed_report, "Table 5.1 reference")}
    assert round(by[("case1", "first min h_ft")].ours) == 206_715
    assert round(by[("case2", "first min h_ft")].ours) == 207_376
    assert round(by[("case3", "end lon_deg")].ours, 2) == 49.20


@pytest.mark.slow
def test_table_5_2_perturbations(seed_report):
    _assert_all_pass(_rows(seed_report, "Table 5.2 production"))
    _assert_all_pass(_rows(seed_report, "Table 5.2 reference"))
    prod = {(c.case, c.item): c for c in _rows(seed_report, "Table 5.2 production")}
    for p in ("p1", "p2", "p3", "p4", "p5", "p6"):
        assert prod[(p, "d first max h_ft")].status == "pass"
    for p in ("p1", "p2", "p3"):
        assert prod[(p, "d end range_nmi")].status == "pass"
        assert prod[(p, "d end t_s")].status == "pass"


@pytest.mark.slow
def test_table_6_1_s3_s4_production(seed_report):
    rows = _rows(seed_report, "Table 6.1 production")
    assert {c.case for c in rows} == {"s3", "s4"}
    _assert_all_pass(rows)


@pytest.mark.slow
def test_table_6_1_and_6_2_reference(seed_report):
    rows = _rows(seed_report, "Table 6.1 reference") + _rows(seed_report, "Table 6.2 reference")
    assert not [c for c in rows if c.failed]
    by = {(c.group[:9], c.case, c.item): c for c in rows}
    for key in REPRODUCED_CELLS:
        c = by[key]
        assert c.status == "reported" and "independent reproduction" in c.note, c
        # the same cell with ours moved a further two bars from the printed value: FAIL again
        away = math.copysign(2.0 * c.tol, c.ours - c.published)
        moved = judge(c.group, c.case, c.item, c.ours + away, c.published, c.tol,
                      c.tol_text, reproduction=pub.REPRODUCED[_published_key(key)])
        assert moved.status == "FAIL", moved


def _published_key(key):
    table, case, item = key
    if table == "Table 6.2":
        return (case, "t62", item.split()[-1])
    row, col = item.split(" ", 2)[1], item.split(" ", 2)[2]
    return (case, row, col)


@pytest.mark.slow
def test_table_6_2_roll_transient_production(seed_report):
    rows = _rows(seed_report, "Table 6.2 production")
    assert len(rows) == 10
    _assert_all_pass(rows)


@pytest.mark.slow
def test_production_equals_complete_12_state(seed_report):
    """13.4 acceptance: same physics in other coordinates, both at dt = 0.1 s."""
    rows = _rows(seed_report, "production vs 12-state")
    assert len(rows) == 3 * 9
    _assert_all_pass(rows)


@pytest.mark.slow
def test_case3_cross_range(seed_report):
    _assert_all_pass(_rows(seed_report, "Sec. 9.5"))


@pytest.mark.slow
def test_no_cell_fails_so_verify_seed_exits_0(seed_report):
    # `udoftt verify seed` exits 1 exactly when a row FAILs (sim_server/cli/verify_cmd.py)
    assert not [f"{c.group} {c.case} {c.item}" for c in seed_report.checks if c.failed]
