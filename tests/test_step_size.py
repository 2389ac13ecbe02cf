"""The step size changes results by less than the tolerances between dt = 0.01 and 0.1 s."""
import pytest

from sim_server.scenario.loader import load_scenario
from sim_server.verify.seed import PROD_BARS, _tol, fly_for_tables, production_variant
from sim_server.verify import published as pub


@pytest.mark.slow
def test_case3_dt_001_vs_01():
    sc = load_scenario("case3")
    coarse = fly_for_tables(production_variant(sc, 0.1), history_every_s=1e9)
    fine = fly_for_tables(production_variant(sc, 0.01), history_every_s=1e9)
    keys = {"h_ft": "alt_ft", "v_ft_s": "v_rel_ft_s", "gamma_deg": "gamma_deg", "t_s": "t_s",
            "heat": "heat_btu_ft2_s", "qbar_psf": "qbar_psf", "lat_deg": "lat_deg",
            "lon_deg": "lon_deg", "heading_deg": "heading_deg", "range_nmi": "range_nmi"}
    rows = {"min": (coarse.first_min, fine.first_min), "max": (coarse.first_max, fine.first_max),
            "end": (coarse.crossing, fine.crossing)}
    checked = 0
    for (row, key), bar in PROD_BARS.items():
        a, b = rows[row]
        tol = _tol(bar, pub.TABLE_5_1["case3"][row][key])
        diff = abs(a[keys[key]] - b[keys[key]])
        if key == "heading_deg":
            diff = abs((a[keys[key]] - b[keys[key]] + 180) % 360 - 180)
        # far inside the bar, not merely inside it
        assert diff < 0.1 * tol, (row, key, diff, tol)
        checked += 1
    assert checked == len(PROD_BARS)
