"""Inputs that used to be ignored or found late: one clear line and the documented exit code
before any work is done (README, "Exit codes"); and what serve and the console print."""
from __future__ import annotations

import os
import subprocess
import sys
import time

from conftest import udoftt
from sim_server.event_text import SlipSummary, TerminalEvents


def _one_line(p):
    lines = [l for l in p.stderr.splitlines() if l.strip()]
    assert len(lines) == 1 and "Traceback" not in p.stderr, p.stderr
    return lines[0]


def test_serve_at_without_resume_is_refused(tmp_path):
    p = udoftt("serve", "case3", "--at", "100", "--sessions-dir", str(tmp_path))
    assert p.returncode == 2
    assert "--at" in _one_line(p) and "--resume" in p.stderr
    assert not list(tmp_path.iterdir())                  # nothing was started or recorded


def test_run_out_to_a_missing_folder_fails_before_flying(tmp_path):
    t0 = time.monotonic()
    p = udoftt("run", "case3", "--out", str(tmp_path / "nowhere" / "x.csv"))
    assert p.returncode == 3
    assert "no folder" in _one_line(p) and "nowhere" in p.stderr
    assert "first minimum" not in p.stdout               # nothing was flown
    assert time.monotonic() - t0 < 20.0                  # (a flight of case3 takes ~30 s)
    p = udoftt("run", "boost01", "--out", str(tmp_path / "nowhere" / "b.msgpack"))
    assert p.returncode == 3 and "no folder" in _one_line(p)


def test_a_folder_given_as_a_scenario_says_so(tmp_path):
    p = udoftt("run", str(tmp_path))
    assert p.returncode == 2
    assert "is a folder" in _one_line(p)


def test_sessions_list_names_a_bad_file_once(tmp_path):
    bad = tmp_path / "bad.msgpack"
    bad.write_bytes(b"not a session")
    p = udoftt("sessions", "list", str(tmp_path))
    line = [l for l in (p.stdout + p.stderr).splitlines() if "bad.msgpack" in l]
    assert len(line) == 1 and line[0].count(str(bad)) == 1, p.stdout + p.stderr


def test_replay_counts_one_command_in_the_singular(tmp_path):
    script = tmp_path / "one.script"
    script.write_text("at 5 s bank set 10 deg\n")
    out = tmp_path / "one.msgpack"
    p = udoftt("run", "case2", "--dt", "0.1", "--set", 'stop.time="10 s"', "--script", str(script),
               "--out", str(out))
    assert p.returncode == 0, p.stderr
    p = udoftt("replay", str(out), "--verify")
    assert p.returncode == 0, p.stdout + p.stderr
    assert "1 command)" in p.stdout and "1 commands" not in p.stdout


def test_help_texts_for_router_sessions_and_options():
    for argv, want in ((["router", "--help"], "Route between"),
                       (["sessions", "--help"], "info FILE"),
                       (["serve", "--help"], "--sessions-dir DIR folder for the session"),
                       (["demo", "--help"], "the server's Zenoh endpoint")):
        p = udoftt(*argv)
        assert p.returncode == 0 and want in " ".join(p.stdout.split()), (argv, p.stdout)
    p = udoftt("serve", "--help")
    assert "override one scenario value" in " ".join(p.stdout.split())


def test_clock_slips_are_summarised_not_listed():
    now = [0.0]
    summary = SlipSummary(every_s=5.0)
    said = []
    for i in range(1918):                       # the demo's count, over 60 s
        now[0] = i * (60.0 / 1918)
        summary.add({"kind": "clock_slip", "data": {"slips": i + 1, "lateness_s": 0.3 if i == 7 else 0.05}})
        line = summary.due(now[0])
        if line:
            said.append(line)
    assert 10 <= len(said) <= 13                # at most one line every 5 s
    final = summary.final()
    assert "1,918 in all" in final and "worst 0.30 s" in final and "--speed" in final


def test_serve_terminal_says_what_happens_after_the_end():
    lines = []
    term = TerminalEvents(exit_at_end=False, out=lines.append, clock=lambda: 0.0)
    term({"kind": "clock_slip", "data": {"lateness_s": 0.4}})
    term({"kind": "first_altitude_minimum", "t_s": 185.0, "frame": 18500, "data": {"alt_ft": 207_460.0}})
    term({"kind": "end", "t_s": 2146.0, "frame": 214600, "data": {"reason": "altitude_below"}})
    text = "\n".join(lines)
    assert "first altitude minimum" in text and "end of scenario" in text
    assert "stays up" in lines[-1] and "--exit-at-end" in lines[-1]
    assert "clock slips: 1 in all" in text


def test_serve_prints_events_and_the_end(tmp_path):
    # at --speed max the server flies these 200 s in a fraction of a second and exits: the test
    # reads its terminal and does not connect (a client can arrive after the server has gone)
    from server_harness import REPO, free_port
    p = subprocess.run([sys.executable, "-m", "sim_server", "serve", "case1",
                        "--listen", f"tcp/127.0.0.1:{free_port()}", "--id", "t",
                        "--sessions-dir", str(tmp_path / "sessions"), "--speed", "max",
                        "--exit-at-end", "--set", 'stop.time="200 s"'],
                       capture_output=True, text=True, timeout=300, cwd=REPO)
    log = p.stdout + p.stderr
    assert p.returncode == 0, log
    assert "first altitude minimum" in log and "end of scenario" in log, log
    assert "the flight has ended: exiting" in log


def test_pause_on_an_ended_run_is_not_ok(tmp_path):
    from server_harness import ServerProcess
    srv = ServerProcess("case1", tmp_path, "--speed", "max", "--set", 'stop.time="20 s"')
    try:
        end = time.monotonic() + 60
        while srv.get("status")[0]["run_state"] != "ended" and time.monotonic() < end:
            time.sleep(0.2)
        r = srv.control("pause")
        assert r["ok"] is False and "has ended" in r["reason"]
    finally:
        srv.stop()


def test_joystick_default_without_a_joystick_says_so():
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
    import pygame

    from operator_console.joystick import JoystickInput
    from operator_console.mapping import DEFAULT

    class Lines:                                  # the console's display: lines kept
        def __init__(self):
            self.lines = []

        def message(self, text):
            self.lines.append(text)

    pygame.init()
    try:
        if pygame.joystick.get_count():
            return                                # a real joystick here: nothing to say
        shown = Lines()
        JoystickInput(pygame, DEFAULT, None, shown)
        assert len(shown.lines) == 1 and "none connected" in shown.lines[0]
    finally:
        pygame.quit()


def test_a_bad_endpoint_names_its_option_and_is_bad_input():
    # Zenoh alone says "invalid port value" at open time, as a runtime failure (exit 3)
    p = udoftt("serve", "case3", "--listen", "tcp/127.0.0.1:99999", "--sessions-dir", "/nonexistent")
    assert p.returncode == 2
    line = _one_line(p)
    assert "--listen tcp/127.0.0.1:99999" in line and "0-65535" in line
    p = udoftt("console", "--connect", "tcp/127.0.0.1:abc", "--script",
               "scenarios/scripts/case3.script")
    assert p.returncode == 2
    line = _one_line(p)
    assert line.count("--connect") == 1 and "'abc'" in line
    p = udoftt("router", "--listen", "tcp127.0.0.1:7448")
    assert p.returncode == 2 and "PROTOCOL/HOST:PORT" in _one_line(p)


def test_run_says_where_it_wrote_out(tmp_path):
    csv_path, session = tmp_path / "c1.csv", tmp_path / "c1.msgpack"
    p = udoftt("run", "case1", "--dt", "1", "--out", str(csv_path))
    assert p.returncode == 0 and csv_path.exists()
    rows = len(csv_path.read_text().splitlines()) - 1
    assert f"wrote {csv_path}: {rows:,} rows" in p.stderr
    p = udoftt("run", "case1", "--dt", "1", "--out", str(session))
    assert p.returncode == 0 and f"wrote {session}: a session of" in p.stderr


def test_run_shows_progress_on_a_terminal_and_the_same_flight():
    import pty
    import subprocess
    import sys

    from conftest import REPO
    master, slave = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "sim_server", "run", "case2", "--dt", "0.1",
                             "--kernel", "python"], cwd=REPO, stdout=subprocess.PIPE,
                            stderr=slave, text=True)
    os.close(slave)
    shown = b""
    while True:
        try:
            chunk = os.read(master, 4096)
        except OSError:                               # the child closed the terminal
            break
        if not chunk:
            break
        shown += chunk
    out, _ = proc.communicate(timeout=600)
    os.close(master)
    assert proc.returncode == 0
    assert b"case2: t " in shown and b"x real time" in shown, shown[-400:]
    assert shown.endswith(b"\r\x1b[K")                # the line is cleared at the end
    quiet = udoftt("run", "case2", "--dt", "0.1", "--kernel", "python")   # stderr not a terminal
    assert quiet.returncode == 0 and quiet.stderr == "" and quiet.stdout == out


def test_the_joystick_without_pygame_is_one_line(tmp_path):
    # pygame is the `console` extra: a package that fails to import stands in for its absence
    fake = tmp_path / "pygame"
    fake.mkdir()
    (fake / "__init__.py").write_text("raise ImportError('No module named pygame')\n")
    env = dict(os.environ, PYTHONPATH=f"{tmp_path}{os.pathsep}{os.environ.get('PYTHONPATH', '')}")
    p = udoftt("console", "--joystick", "default", "--connect", "tcp/127.0.0.1:9",
               "--wait", "0", env=env)
    assert p.returncode == 3
    assert "udoftt[console]" in _one_line(p)
