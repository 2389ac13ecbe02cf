"""A boost flown from a pilot script: `udoftt run boost01 --script` and the same script sent by
a console to `udoftt serve boost01` take effect at the same frames and give the same flight,
bit for bit; each recording replays exactly (issue 8: "a console can take over")."""
from __future__ import annotations

import os
import subprocess
import sys

import pytest

from conftest import REPO, udoftt
from server_harness import ServerProcess
from sim_server.session.format import NOT_COMPARED
from sim_server.session.reader import read_session

SCRIPT = os.path.join(REPO, "scenarios", "scripts", "boost_takeover.script")
SKIP = set(NOT_COMPARED) | {"type", "run_state", "last_command"}


def _states(path):
    return {r["frame"]: {k: v for k, v in r.items() if k not in SKIP}
            for r in read_session(str(path)).of_type("state")}


@pytest.mark.slow
def test_scripted_takeover_through_console_equals_run_script(tmp_path):
    ran = tmp_path / "run.msgpack"
    p = udoftt("run", "boost01", "--script", SCRIPT, "--out", str(ran))
    assert p.returncode == 0, p.stderr
    assert "60.00  command_applied: mode manual (script)" in p.stdout
    assert "95.00  guidance_mode: auto" in p.stdout and "orbit_achieved" in p.stdout
    srv = ServerProcess("boost01", tmp_path, "--paused", "--speed", "max", "--exit-at-end",
                        sim_id="bc")
    try:
        con = subprocess.run([sys.executable, "-m", "sim_server", "console", "--connect",
                              srv.endpoint, "--id", "bc", "--script", SCRIPT, "--resume",
                              "--origin", "instructor"], cwd=REPO, capture_output=True,
                             text=True, timeout=120)
        assert con.returncode == 0, con.stdout + con.stderr
        assert "boost_takeover.script:12: at 95 s mode auto: accepted at frame 9500" in con.stdout
        assert srv.proc.wait(60) == 0
        served = srv.session_files()[0]
    finally:
        srv.stop()
    cmds = [(c["frame"], c["kind"], c["origin"]) for c in read_session(str(served)).of_type("command")]
    assert cmds == [(6000, "mode", "instructor"), (6000, "alpha", "instructor"),
                    (7000, "bank", "instructor"), (8000, "alpha", "instructor"),
                    (9500, "mode", "instructor")]
    a, b = _states(served), _states(ran)
    assert sorted(a) == sorted(b) and max(a) == 21_604
    for f in sorted(a):
        assert a[f] == b[f], f"first difference at frame {f}"
    for path in (served, ran):
        p = udoftt("replay", str(path), "--verify")
        assert p.returncode == 0, p.stdout + p.stderr


def test_boost_script_errors_name_the_line(tmp_path):
    bad = tmp_path / "bad.script"
    bad.write_text("at 10 s alpha set 1 deg\nat first altitude minimum bank set 0 deg\n")
    p = udoftt("run", "boost01", "--script", str(bad))
    assert p.returncode == 2 and "bad.script:2: first altitude minimum: a re-entry event" in p.stderr
    bad.write_text("mode gamma_hold\n")
    p = udoftt("run", "boost01", "--script", str(bad))
    assert p.returncode == 2 and "bad.script:1: mode gamma_hold: a boost flies auto or manual" in p.stderr
    p = udoftt("run", "case2", "--script", str(SCRIPT))
    assert p.returncode == 2 and "boost_takeover.script:10: mode manual" not in p.stderr
    assert "mode auto: a re-entry flies manual or gamma_hold" in p.stderr
    p = udoftt("run", "boost01", "--out", str(tmp_path / "x.txt"))
    assert p.returncode == 2 and "expected a file name ending in .csv or .msgpack" in p.stderr
    for p in (p,):
        assert "Traceback" not in p.stderr


def test_run_boost_csv_has_a_row_per_second(tmp_path):
    out = tmp_path / "b.csv"
    p = udoftt("run", "boost01", "--out", str(out), "--every", "10")
    assert p.returncode == 0, p.stderr
    lines = out.read_text().splitlines()
    head = lines[0].split(",")
    for col in ("t_s", "alt_ft", "thrust_lb", "vgo_ft_s", "pos_eci_ft_x", "quat_body_from_ned_w"):
        assert col in head
    t = [float(r.split(",")[0]) for r in lines[1:]]
    assert t[:3] == [0.0, 10.0, 20.0] and t[-1] == pytest.approx(215.82)


@pytest.mark.slow
def test_demo_boost_flies_the_takeover_with_the_panel(tmp_path):
    from server_harness import free_port

    out = tmp_path / "demo"
    p = subprocess.run([sys.executable, "-m", "sim_server", "demo", "boost", "--speed", "10",
                        "--listen", f"tcp/127.0.0.1:{free_port()}", "--grpc-port",
                        str(free_port()), "--web-port", str(free_port()), "--out", str(out)],
                       cwd=REPO, capture_output=True, text=True, timeout=240)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    # the demo's live flight is the fast-time flight of the same script, to the printed digit
    ran = udoftt("run", "boost01", "--script", "scenarios/scripts/boost_takeover.script")
    achieved = [l for l in ran.stdout.splitlines() if l.startswith("achieved a ")]
    assert ran.returncode == 0 and len(achieved) == 1, ran.stdout + ran.stderr
    assert achieved[0] in p.stdout
    # and it is an orbit inside the thesis's terminal box (|da/a| <= 0.3 %, Martinsen Table 3)
    da_pct = float(achieved[0].split("(")[1].split("%")[0])
    assert abs(da_pct) <= 0.3
    assert "applied (t 95.00 s, frame 9500): mode auto by demo-script" in p.stdout
    sessions = list((out / "sessions").glob("*.msgpack"))
    assert len(sessions) == 1 and (out / "boost01.rrd").stat().st_size > 100_000
    r = udoftt("replay", str(sessions[0]), "--verify")
    assert r.returncode == 0, r.stdout + r.stderr


def test_set_perturbs_a_boost_and_bad_keys_are_refused(tmp_path):
    out = tmp_path / "wn.msgpack"
    p = udoftt("run", "boost01", "--set", 'autopilot.wn="2.0 rad/s"', "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert "cut-off at 215.76 s" in p.stdout          # nominal 215.82 s with wn = 2.2 rad/s
    s = read_session(str(out))
    assert s.header["scenario_doc"]["autopilot"]["wn"] == "2.0 rad/s"
    r = udoftt("replay", str(out), "--verify")
    assert r.returncode == 0, r.stdout + r.stderr
    for item, msg in (("autopilot.foo=1", "boost01: unknown key autopilot.foo"),
                      ('target.inclination="20 deg"', "target not reachable"),
                      ('autopilot.wn="fast"', "autopilot.wn")):
        p = udoftt("run", "boost01", "--set", item)
        assert p.returncode == 2 and msg in p.stderr and "Traceback" not in p.stderr, p.stderr
        p = udoftt("serve", "boost01", "--set", item, "--no-record", "--listen",
                   "tcp/127.0.0.1:1")
        assert p.returncode == 2 and msg in p.stderr and "Traceback" not in p.stderr, p.stderr
