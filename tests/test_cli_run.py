"""`udoftt run` and `udoftt verify` through the real CLI in a subprocess."""
import csv
import os


from conftest import udoftt
from sim_server.session.reader import read_session


def test_run_case1_prints_the_event_table():
    p = udoftt("run", "case1", "--dt", "0.1")
    assert p.returncode == 0, p.stderr
    out = p.stdout
    for label in ("first minimum", "first maximum", "end (last above)", "end (crossing)"):
        assert label in out
    for col in ("h, ft", "V_E, ft/s", "gamma, deg", "q, psf", "Q, BTU/ft2 s", "lat, deg",
                "lon, deg", "psi_T, deg", "t, s", "range, n.mi."):
        assert col in out
    crossing = [l for l in out.splitlines() if l.startswith("end (crossing)")][0]
    assert "100,000" in crossing
    assert "+122.5" in crossing            # Case I ends near 122.5 deg east (Table 5.1: 122.53)


def test_run_writes_csv_and_msgpack(tmp_path):
    c = tmp_path / "c3.csv"
    p = udoftt("run", "case3", "--dt", "0.1", "--out", str(c), "--every", "10")
    assert p.returncode == 0, p.stderr
    rows = list(csv.DictReader(open(c)))
    assert 200 < len(rows) < 230
    assert {"t_s", "alt_ft", "v_rel_ft_s", "bank_deg", "pos_eci_ft_x"} <= set(rows[0])
    assert float(rows[0]["alt_ft"]) == 300_000.0
    assert abs(float(rows[-1]["bank_deg"]) - 45.0) < 0.5

    m = tmp_path / "c1.msgpack"
    p = udoftt("run", "case1", "--dt", "0.5", "--out", str(m))
    assert p.returncode == 0, p.stderr
    s = read_session(str(m))
    assert s.header["scenario_name"] == "case1"
    assert s.header["dt_s"] == 0.5
    assert s.header["scenario_doc"]["scenario"]["name"] == "case1"
    assert s.trailer is not None and s.trailer["end_reason"] == "altitude_below"
    assert s.torn_bytes == 0
    states = s.of_type("state")
    assert len(states) > 100
    # a torn last record is detected and ignored
    data = m.read_bytes()
    m.write_bytes(data[:-7])
    s2 = read_session(str(m))
    assert s2.torn_bytes > 0 and s2.trailer is None
    assert len(s2.records) == len(s.records) - 1


def test_bad_scenario_file_gives_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "x.toml"
    bad.write_text(open(os.path.join(os.path.dirname(__file__), "..", "scenarios", "case1.toml")).read()
                   .replace('altitude = "300000 ft"', 'altitude = "high"'))
    p = udoftt("run", str(bad))
    assert p.returncode == 2
    assert "Traceback" not in p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1
    assert "x.toml: initial.altitude: expected a quantity in ft" in lines[0]
    assert '"high"' in lines[0]


def test_bad_cli_values_exit_2():
    p = udoftt("run", "case1", "--dt", "nan")
    assert p.returncode == 2 and "Traceback" not in p.stderr
    p = udoftt("run", "case1", "--out", "x.txt")
    assert p.returncode == 2 and "expected a file name ending in .csv or .msgpack" in p.stderr
    p = udoftt("run", "nosuchcase")
    assert p.returncode == 2 and "unknown scenario name" in p.stderr
    p = udoftt("run", "case1", "--set", "initial.alpha=\"99 deg\"")
    assert p.returncode == 2 and "initial.alpha" in p.stderr
