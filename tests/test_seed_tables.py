"""The report's published tables (docs/model/reentry.md 9) against both formulations.

Every number below is a row of `udoftt verify seed`: the bars are set in sim_server.verify.seed
(production: the work item's bars; reference: docs/model/reentry.md 13.5). Cells the specification
marks as misprinted, reconstructed or hand-calculated carry status "reported" and are listed
but not failed; a reported cell that starts to pass is fine, a new failure is not.
"""
import pytest

# Reference-formulation cells of Table 6.1/6.2 that miss their bar, with the likely cause
# (closing note of the dynamics issue). A change that fixes one must remove it from here.
KNOWN_REFERENCE_MISSES = {
    ("Table 6.1", "s4", "first max v_ft_s"),    # 22,913 vs 22,933: every other S4 cell matches
    ("Table 6.1", "s6", "first min gamma_deg"),  # S6 bottoms out at 100 s on a 5-s grid
    ("Table 6.2", "s6", "T6.2 beta_max"),        # 2.35 vs 2.39; S6 is "completely worthless"
}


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
    rows = _rows(seed_report, "Table 5.1 reference")
    _assert_all_pass(rows)
    by = {(c.case, c.item): c for c in rows}
    # the reproduction values of docs/model/reentry.md 9.1, to the printed digit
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
    failed = {(c.group[:9], c.case, c.item) for c in rows if c.failed}
    assert failed == KNOWN_REFERENCE_MISSES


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
