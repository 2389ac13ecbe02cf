"""The operator console against a real server subprocess, real Zenoh on loopback, real pygame
events (SDL dummy drivers), a virtual SDL joystick and a pseudo-terminal for terminal keys."""
from __future__ import annotations

import io
import os
import pty
import select
import signal
import subprocess
import sys
import threading
import time

import pytest

from conftest import REPO, udoftt
from server_harness import Collector, ServerProcess
from sim_server.session.format import NOT_COMPARED
from sim_server.session.reader import read_session

pytestmark = pytest.mark.slow

SCRIPTS = os.path.join(REPO, "scenarios", "scripts")
CASE3_SCRIPT = os.path.join(SCRIPTS, "case3.script")


class ConsoleProcess:
    """`udoftt console ...` in a subprocess; its output lines collected by a thread."""

    def __init__(self, *args, env=None):
        self.proc = subprocess.Popen([sys.executable, "-m", "sim_server", "console", *args],
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                     cwd=REPO, env=env, stdin=subprocess.DEVNULL)
        self.lines: list[str] = []
        self._t = threading.Thread(target=self._read, daemon=True)
        self._t.start()

    def _read(self):
        for line in self.proc.stdout:
            self.lines.append(line.rstrip("\n"))

    def wait_line(self, text, timeout=30.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            for ln in list(self.lines):
                if text in ln:
                    return ln
            if self.proc.poll() is not None and not self._t.is_alive():
                break
            time.sleep(0.05)
        raise AssertionError(f"{text!r} not in console output:\n" + "\n".join(self.lines))

    def output(self):
        return "\n".join(self.lines)

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


@pytest.fixture
def consoles():
    made = []

    def make(*args, env=None):
        c = ConsoleProcess(*args, env=env)
        made.append(c)
        return c
    yield make
    for c in made:
        c.stop()


def _comparable(rec):
    # besides replay's own NOT_COMPARED (wall time, speed, stats, decimation), two fields
    # describe how a flight was driven, not its state: run_state (a live server is "running"
    # or "paused" where fast time is "running") and last_command (its id and origin name the
    # process that sent it). guidance_mode is compared: a mode command lands on the same frame
    # either way.
    skip = set(NOT_COMPARED) | {"type", "run_state", "last_command"}
    return {k: v for k, v in rec.items() if k not in skip}


def _states(path):
    return {r["frame"]: r for r in read_session(str(path)).of_type("state") if r["epoch"] == 0}


def _assert_same_states(a: dict, b: dict, what: str):
    assert sorted(a) == sorted(b), what
    for f in sorted(a):
        assert _comparable(a[f]) == _comparable(b[f]), f"{what}: first difference at frame {f}"


# ----- scripted flights: bit-identical with `udoftt run` -------------------------------------

def test_scripted_case3_through_console_is_bit_identical_to_run(server_factory, consoles, tmp_path):
    srv = server_factory("case2", "--paused", "--speed", "max", "--exit-at-end",
                         "--state-rate", "10")
    # the two fast-time flights, meanwhile
    ran3, ran2s = tmp_path / "case3.msgpack", tmp_path / "case2_script.msgpack"
    runs = [subprocess.Popen([sys.executable, "-m", "sim_server", "run", *a, "--out", str(o)],
                             cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
            for a, o in ((["case3"], ran3), (["case2", "--script", CASE3_SCRIPT], ran2s))]
    con = consoles("--connect", srv.endpoint, "--script", CASE3_SCRIPT, "--resume",
                   "--origin", "pilot")
    ack = con.wait_line("case3.script:7: at 185 s bank set 45 deg:", timeout=30)
    assert ack.endswith("accepted at frame 18500"), ack
    assert con.proc.wait(240) == 0, con.output()         # exits once the scenario has ended
    assert srv.proc.wait(60) == 0
    out = con.output()
    assert "resume: ok" in out
    assert "applied (t 185.00 s, frame 18500): bank set 45 deg by pilot [case3.script:7]" in out
    assert "end of scenario" in out
    for p in runs:
        assert p.wait(240) == 0, p.stderr.read()
    served = read_session(str(srv.session_files()[0]))
    assert [(c["frame"], c["kind"], c["value_deg"], c["origin"]) for c in served.of_type("command")] == [
        (18_500, "bank", 45.0, "pilot")]
    s_served, s_run3, s_run2 = _states(srv.session_files()[0]), _states(ran3), _states(ran2s)
    assert max(s_served) > 200_000 and 18_500 in s_served
    _assert_same_states(s_served, s_run3, "console+server vs run case3")
    _assert_same_states(s_run2, s_run3, "run case2 --script vs run case3")
    assert _comparable(served.trailer["end_state"]) == _comparable(read_session(str(ran3)).trailer["end_state"])


def test_event_relative_script_through_console_is_bit_identical(server_factory, consoles, tmp_path):
    """skip_damping.script (`at first altitude minimum mode gamma_hold`): the server schedules
    it on the event in the core, so it takes effect at the same frame as in `run --script`."""
    stop = 'stop.time="500 s"'
    script = os.path.join(SCRIPTS, "skip_damping.script")
    srv = server_factory("case2", "--paused", "--speed", "max", "--exit-at-end",
                         "--state-rate", "10", "--set", stop)
    ran = tmp_path / "run.msgpack"
    run = subprocess.Popen([sys.executable, "-m", "sim_server", "run", "case2", "--set", stop,
                            "--script", script, "--out", str(ran)], cwd=REPO,
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    con = consoles("--connect", srv.endpoint, "--script", script, "--resume", "--origin", "coach")
    line = con.wait_line("mode gamma_hold:")
    assert line.endswith("accepted, waiting for first_altitude_minimum"), line
    assert con.proc.wait(120) == 0, con.output()
    assert run.wait(120) == 0, run.stderr.read()
    srv.proc.wait(60)
    served = read_session(str(srv.session_files()[0]))
    cmds = served.of_type("command")
    ev = [e for e in served.of_type("event") if e["kind"] == "first_altitude_minimum"]
    assert len(cmds) == 1 and cmds[0]["mode"] == "gamma_hold" and cmds[0]["origin"] == "coach"
    assert cmds[0]["frame"] == ev[0]["frame"] + 1
    assert [c["frame"] for c in read_session(str(ran)).of_type("command")] == [cmds[0]["frame"]]
    a, b = _states(srv.session_files()[0]), _states(ran)
    _assert_same_states(a, b, "console+server vs run --script")
    assert any(abs(r["bank_cmd_deg"]) > 60 for r in a.values())       # the law banked


def test_bad_script_line_exits_2_and_sends_nothing(server_factory, tmp_path):
    srv = server_factory("case2", "--paused")
    stats = Collector(srv.z, srv.key("stats"))
    bad = tmp_path / "bad.script"
    bad.write_text("# fine so far\nat 185 s bank set 45 deg\nat 200 s bank sett 0 deg\n")
    p = udoftt("console", "--connect", srv.endpoint, "--script", str(bad), timeout=60)
    assert p.returncode == 2
    assert f"{bad}:3: bank: expected set, step or ramp, got 'sett'" in p.stderr
    assert "Traceback" not in p.stderr and p.stderr.count("\n") == 1
    time.sleep(1.5)                                   # a stats message from after the console
    last = stats.snapshot()[-1]
    assert last["commands_accepted"] == 0 and last["commands_rejected"] == 0
    # other bad input: exit 2 before connecting, one line each
    for args, text in [(["--origin", "bad origin"], "--origin"),
                       (["--bank-step", "0"], "--bank-step"),
                       (["--resume"], "--resume: only with --script"),
                       (["--joystick", str(tmp_path / "nope.toml")], "cannot read"),
                       (["--connect", "nonsense"], "--connect nonsense: expected PROTOCOL/HOST:PORT")]:
        p = udoftt("console", "--connect", srv.endpoint, *args, timeout=60)
        assert p.returncode == 2 and text in p.stderr and "Traceback" not in p.stderr, p.stderr
    # no server there: exit 3
    p = udoftt("console", "--connect", "tcp/127.0.0.1:9", "--wait", "0.5", timeout=60)
    assert p.returncode == 3 and "no server answered" in p.stderr


# ----- server gone and back; console killed --------------------------------------------------

def test_server_gone_and_back_resends_nothing_acked(tmp_path, consoles, monkeypatch):
    import server_harness

    first = ServerProcess("case2", tmp_path, "--paused", sim_id="gone")
    script = tmp_path / "two.script"
    script.write_text("at 100 s alpha set 16 deg\nuntil t > 2 s\nat 150 s bank set 10 deg\n")
    con = consoles("--connect", first.endpoint, "--id", "gone", "--script", str(script))
    con.wait_line("two.script:1: at 100 s alpha set 16 deg: accepted at frame 10000")
    con.wait_line("two.script:2: waiting: until t > 2 s")
    first.proc.send_signal(signal.SIGKILL)
    first.proc.wait(10)
    first.stop()
    con.wait_line("server gone: udoftt/gone", timeout=20)
    time.sleep(0.5)
    assert con.proc.poll() is None
    # a new server on the same endpoint: the console's Zenoh peer reconnects by itself
    monkeypatch.setattr(server_harness, "free_port", lambda: first.port)
    second = ServerProcess("case2", tmp_path, "--speed", "10", sim_id="gone")
    try:
        stats = Collector(second.z, second.key("stats"))
        con.wait_line("server back: udoftt/gone", timeout=30)
        con.wait_line("two.script:2: until t > 2 s: met", timeout=30)
        ln = con.wait_line("two.script:3: at 150 s bank set 10 deg:", timeout=30)
        assert ln.endswith("accepted at frame 15000"), ln
        stats.wait_for(lambda m: m["commands_accepted"] >= 1, timeout=20)
        time.sleep(1.5)
        m = stats.snapshot()[-1]
        assert m["commands_accepted"] == 1        # line 1 was acked by the first server: not resent
        assert m["clients"] >= 1
        assert con.output().count("two.script:1:") == 1
    finally:
        second.stop()


def test_console_killed_server_flies_on(server_factory, consoles):
    srv = server_factory("case2", "--speed", "5")
    stats = Collector(srv.z, srv.key("stats"))
    con = consoles("--connect", srv.endpoint, "--origin", "instructor")
    con.wait_line("udoftt console: instructor on udoftt/t")
    stats.wait_for(lambda m: m["clients"] >= 1, timeout=15)
    con.proc.send_signal(signal.SIGKILL)
    con.proc.wait(10)
    col = Collector(srv.z, srv.key("state"))
    time.sleep(2.0)
    frames = [m["frame"] for m in col.snapshot() if m["run_state"] == "running"]
    assert len(frames) > 500 and frames == sorted(frames)     # 5x at 100 Hz: ~1,000 in 2 s
    stats.wait_for(lambda m: m["clients"] == 0, timeout=15)    # its liveliness token is gone
    assert srv.proc.poll() is None


# ----- keyboard and joystick through real pygame events ---------------------------------------

@pytest.fixture(scope="module")
def pg():
    keys = ("SDL_VIDEODRIVER", "SDL_AUDIODRIVER", "SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS",
            "PYGAME_HIDE_SUPPORT_PROMPT")
    saved = {k: os.environ.get(k) for k in keys}
    os.environ["SDL_VIDEODRIVER"] = "dummy"          # headless, whatever the machine has
    from operator_console.sdl import import_pygame
    pygame = import_pygame(headless=True)
    yield pygame
    pygame.quit()
    for k, v in saved.items():                       # later subprocesses see the old values
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def _console_in_process(srv, pygame, origin, **opts):
    from operator_console.app import Console, Options
    from operator_console.client import ServerLink
    from operator_console.status_line import StatusDisplay

    link = ServerLink(srv.z, srv.sim_id, origin)
    out = io.StringIO()
    con = Console(link, Options(**opts), StatusDisplay(out), pygame=pygame)
    return con, link, out


def _tick_until(con, pred, timeout=10.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        con.tick()
        if pred():
            return
        time.sleep(0.02)
    raise AssertionError("condition not reached")


def test_pygame_keydown_events_become_commands_and_acks(server_factory, pg):
    srv = server_factory("case2", "--paused")
    state = Collector(srv.z, srv.key("state"))
    events = Collector(srv.z, srv.key("events"))
    con, link, out = _console_in_process(srv, pg, "kbd", keyboard="window")
    try:
        pg.event.clear()
        expected = [(pg.K_UP, "alpha", 16.0), (pg.K_UP, "alpha", 17.0), (pg.K_DOWN, "alpha", 16.0),
                    (pg.K_RIGHT, "bank", 5.0), (pg.K_RIGHT, "bank", 10.0), (pg.K_LEFT, "bank", 5.0),
                    (pg.K_RIGHTBRACKET, "beta", 0.5), (pg.K_LEFTBRACKET, "beta", 0.0),
                    (pg.K_SPACE, "bank", 0.0)]
        for key, axis, value in expected:
            before = con.pilot.last_ack
            pg.event.post(pg.event.Event(pg.KEYDOWN, key=key, mod=0, unicode="", scancode=0))
            _tick_until(con, lambda: con.pilot.last_ack is not before)
            ack = con.pilot.last_ack
            assert ack["accepted"] is True and ack["origin"] == "kbd" and ack["frame"] == 0, ack
            state.wait_for(lambda m: m.get("last_command") and m["last_command"]["id"] == ack["id"])
            m = [m for m in state.snapshot() if m.get("last_command") and m["last_command"]["id"] == ack["id"]][-1]
            assert m[f"{axis}_cmd_deg"] == pytest.approx(value, abs=1e-9), (key, m[f"{axis}_cmd_deg"])
        end = time.monotonic() + 10
        while time.monotonic() < end:
            applied = [e for e in events.snapshot() if e["kind"] == "command_applied"]
            if len(applied) >= len(expected):
                break
            time.sleep(0.05)
        assert len(applied) == len(expected) and {e["data"]["origin"] for e in applied} == {"kbd"}
        # p resumes the paused server, - slows it, p pauses again; ? prints the help
        for key, text in [(pg.K_p, "resume: ok"), (pg.K_MINUS, "speed 0.5: ok"),
                          (pg.K_p, "pause: ok"), (pg.K_QUESTION, "this help")]:
            pg.event.post(pg.event.Event(pg.KEYDOWN, key=key, mod=0, unicode="", scancode=0))
            _tick_until(con, lambda: text in out.getvalue())
            if text == "resume: ok":
                _tick_until(con, lambda: (link.state or {}).get("run_state") == "running")
        pg.event.post(pg.event.Event(pg.KEYDOWN, key=pg.K_q, mod=0, unicode="q", scancode=0))
        assert con.tick() is False                    # q quits the console
    finally:
        link.close()


MAPPING = """
[axes.bank]
axis = 0
mode = "absolute"
range = "60 deg"
deadzone = 0.1
expo = 0.5

[axes.alpha]
axis = 1
mode = "absolute"
center = "15 deg"
range = "10 deg"
deadzone = 0.0
invert = true

[buttons]
wings_level = 0

[options]
send_rate = "20 Hz"
"""


def test_joystick_axis_events_and_hot_plug(server_factory, pg):
    from operator_console.mapping import parse_mapping
    from operator_console.sdl import VirtualJoystick

    srv = server_factory("case2", "--paused")
    state = Collector(srv.z, srv.key("state"))
    mapping = parse_mapping(MAPPING, "test.toml")
    con, link, out = _console_in_process(srv, pg, "stick", mapping=mapping)

    def sent(value, axis):
        """Tick until the server's command in force shows `value` (an accepted ack)."""
        key = f"{axis}_cmd_deg"
        _tick_until(con, lambda: state.snapshot() and abs(state.snapshot()[-1][key] - value) < 1e-6)
        ack = con.pilot.last_ack
        assert ack["accepted"] is True and ack["origin"] == "stick", ack

    try:
        pg.event.clear()
        # posted JOYAXISMOTION: bank 0.55 -> deadzone 0.1, expo 0.5: 0.3125 of 60 deg
        pg.event.post(pg.event.Event(pg.JOYAXISMOTION, joy=0, instance_id=0, axis=0, value=0.55))
        sent(18.75, "bank")
        assert "bank set 18.75 deg: accepted at frame 0" in out.getvalue()
        # alpha, inverted: stick forward (-0.5) is nose up by half of 10 deg
        pg.event.post(pg.event.Event(pg.JOYAXISMOTION, joy=0, instance_id=0, axis=1, value=-0.5))
        sent(20.0, "alpha")
        # inside the deadzone: bank centre
        pg.event.post(pg.event.Event(pg.JOYAXISMOTION, joy=0, instance_id=0, axis=0, value=0.05))
        sent(0.0, "bank")
        pg.event.post(pg.event.Event(pg.JOYAXISMOTION, joy=0, instance_id=0, axis=0, value=-1.0))
        sent(-60.0, "bank")
        pg.event.post(pg.event.Event(pg.JOYBUTTONDOWN, joy=0, instance_id=0, button=0))
        sent(0.0, "bank")
        assert "wings level: accepted" in out.getvalue()

        # a real (virtual) device: added, moved, button, removed, while the console runs
        vj = VirtualJoystick(axes=4, buttons=8, hats=1)
        _tick_until(con, lambda: "joystick added" in out.getvalue())
        assert len(con.joystick.devices) == 1
        vj.set_axis(0, 1.0)
        sent(60.0, "bank")
        vj.set_button(0, True)
        sent(0.0, "bank")
        vj.set_button(0, False)
        vj.detach()
        _tick_until(con, lambda: "joystick removed" in out.getvalue())
        assert con.joystick.devices == {}
        for _ in range(20):                           # still alive and well
            assert con.tick() is True
        # and plugged in again
        vj2 = VirtualJoystick()
        _tick_until(con, lambda: out.getvalue().count("joystick added") == 2)
        vj2.detach()
        _tick_until(con, lambda: out.getvalue().count("joystick removed") == 2)
    finally:
        link.close()


def test_mapping_file_is_validated_strictly(tmp_path):
    from operator_console.mapping import MappingError, load_mapping, parse_mapping

    m = parse_mapping(MAPPING, "m.toml")
    assert [(a.command, a.axis, a.mode) for a in m.axes] == [("bank", 0, "absolute"), ("alpha", 1, "absolute")]
    assert m.buttons == {0: "wings_level"} and m.send_rate_hz == 20.0
    takeover = parse_mapping('[buttons]\nmode = 3\nabort = 4\n', "t.toml")
    assert takeover.buttons == {3: "mode", 4: "abort"}
    rate = parse_mapping('[axes.bank]\naxis = 2\nmode = "rate"\nrate = "10 deg/s"\n', "r.toml")
    assert rate.axes[0].rate_deg_s == pytest.approx(10.0)
    bad = [
        ('[axes.bank]\naxis = 0\ndeadzon = 0.1\n', "m.toml: axes.bank.deadzon: unknown key"),
        ('[axes.flaps]\naxis = 0\n', "m.toml: axes.flaps: unknown key"),
        ('[axes.bank]\nmode = "absolute"\n', "m.toml: axes.bank: needs axis"),
        ('[axes.bank]\naxis = -1\n', "axes.bank.axis: expected a whole number 0..63, got -1"),
        ('[axes.bank]\naxis = 0\n[axes.alpha]\naxis = 0\n', "axis 0 is already used by axes.bank"),
        ('[axes.bank]\naxis = 0\nmode = "fast"\n', 'axes.bank.mode: expected "absolute" or "rate"'),
        ('[axes.bank]\naxis = 0\nrange = 60\n', "axes.bank.range: expected a quantity in deg or rad"),
        ('[axes.bank]\naxis = 0\nrange = "400 deg"\n', "axes.bank.range: expected >0 .. 360 deg"),
        ('[axes.bank]\naxis = 0\nrate = "5 deg/s"\n', 'axes.bank.rate: applies to mode = "rate" only'),
        ('[axes.bank]\naxis = 0\nexpo = 2\n', "axes.bank.expo: expected a number 0..1, got 2"),
        ('[axes.bank]\naxis = 0\ninvert = "yes"\n', "axes.bank.invert: expected true or false"),
        ('[buttons]\nfire = 1\n', "buttons.fire: unknown key"),
        ('[buttons]\nwings_level = 1\npause = 1\n', "button 1 is already buttons.wings_level"),
        ('[options]\nsend_rate = "500 Hz"\n[buttons]\npause = 1\n', "options.send_rate: expected >0 .. 50 Hz"),
        ('[axes.bank\n', "not valid TOML"),
        ('', "maps no axis and no button"),
    ]
    for text, msg in bad:
        with pytest.raises(MappingError) as e:
            parse_mapping(text, "m.toml")
        assert msg in str(e.value), (text, str(e.value))
    p = tmp_path / "stick.toml"
    p.write_text(MAPPING)
    assert load_mapping(str(p)).axes == m.axes


# ----- terminal keys through a pseudo-terminal -------------------------------------------------

def _read_until(fd, token: bytes, buf: bytearray, timeout=20.0) -> bytes:
    end = time.monotonic() + timeout
    while token not in buf and time.monotonic() < end:
        if select.select([fd], [], [], 0.1)[0]:
            try:
                buf += os.read(fd, 4096)
            except OSError:
                break
    assert token in buf, f"{token!r} not in {bytes(buf)[-2000:]!r}"
    return bytes(buf)


def test_terminal_keys_through_a_pty(server_factory):
    srv = server_factory("case2", "--paused")
    state = Collector(srv.z, srv.key("state"))
    master, slave = pty.openpty()
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    p = subprocess.Popen([sys.executable, "-m", "sim_server", "console", "--keyboard",
                          "--connect", srv.endpoint, "--origin", "tty", "--bank-step", "7.5"],
                         stdin=slave, stdout=slave, stderr=slave, close_fds=True, env=env, cwd=REPO)
    os.close(slave)
    buf = bytearray()
    try:
        _read_until(master, b"keyboard: arrows", buf)
        steps = [(b"\x1b[A", b"alpha step +1 deg: accepted at frame 0", "alpha_cmd_deg", 16.0),
                 (b"\x1b[C", b"bank step +7.5 deg: accepted at frame 0", "bank_cmd_deg", 7.5),
                 (b"\x1b[C", b"bank step +7.5 deg: accepted at frame 0", "bank_cmd_deg", 15.0),
                 (b"\x1b[D", b"bank step -7.5 deg: accepted at frame 0", "bank_cmd_deg", 7.5),
                 (b"]", b"beta step +0.5 deg: accepted at frame 0", "beta_cmd_deg", 0.5),
                 (b" ", b"wings level: accepted at frame 0", "bank_cmd_deg", 0.0)]
        for n, (keys, text, field, value) in enumerate(steps, start=1):
            os.write(master, keys)
            _read_until(master, b"tty-", buf)
            marker = f"-{n} ".encode() + text
            _read_until(master, marker, buf)
            m = state.wait_for(lambda m: (m.get("last_command") or {}).get("id", "").endswith(f"-{n}"))
            assert m[field] == pytest.approx(value, abs=1e-9)
            assert m["last_command"]["origin"] == "tty"
        os.write(master, b"?")
        _read_until(master, b"this help", buf)
        os.write(master, b"p")                        # resume the paused server
        _read_until(master, b"resume: ok", buf)
        state.wait_for(lambda m: m["run_state"] == "running" and m["frame"] > 20)
        _read_until(master, b"running | h ", buf)      # the live status line is drawn
        os.write(master, b"q")
        assert p.wait(15) == 0
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
        os.close(master)
    out = bytes(buf)
    assert b"\r\n" in out and b"Traceback" not in out


def test_mode_key_takes_over_a_boost_and_hands_it_back(pg, tmp_path):
    """m toggles the boost's guidance auto <-> manual (re-entry: manual <-> gamma_hold);
    shift-x aborts; plain x does nothing."""
    from operator_console.pilot import next_mode

    assert next_mode({"guidance_mode": "manual"}) == "gamma_hold"
    assert next_mode({"guidance_mode": "gamma_hold"}) == "manual"
    assert next_mode({"guidance_mode": "auto", "phase": "tilt"}) == "manual"
    assert next_mode({"guidance_mode": "manual", "phase": "tilt"}) == "auto"
    srv = ServerProcess("boost01", tmp_path, "--paused", sim_id="kb")
    state = Collector(srv.z, srv.key("state"))
    con, link, out = _console_in_process(srv, pg, "kbd", keyboard="window")
    try:
        _tick_until(con, lambda: link.state is not None)
        for unicode, key, mod, mode in (("m", pg.K_m, 0, "manual"), ("m", pg.K_m, 0, "auto"),
                                        ("m", pg.K_m, 0, "manual")):
            before = con.pilot.last_ack
            pg.event.post(pg.event.Event(pg.KEYDOWN, key=key, mod=mod, unicode=unicode, scancode=0))
            _tick_until(con, lambda: con.pilot.last_ack is not before)
            assert con.pilot.last_ack["accepted"], con.pilot.last_ack
            state.wait_for(lambda m, mode=mode: m.get("guidance_mode") == mode)
            _tick_until(con, lambda mode=mode: (link.state or {}).get("guidance_mode") == mode)
        before = con.pilot.last_ack
        pg.event.post(pg.event.Event(pg.KEYDOWN, key=pg.K_x, mod=0, unicode="x", scancode=0))
        for _ in range(10):
            con.tick()
        assert con.pilot.last_ack is before                # a plain x sends nothing
        pg.event.post(pg.event.Event(pg.KEYDOWN, key=pg.K_x, mod=pg.KMOD_LSHIFT, unicode="X",
                                     scancode=0))
        _tick_until(con, lambda: con.pilot.last_ack is not before)
        assert con.pilot.last_ack["accepted"]
        state.wait_for(lambda m: m.get("guidance_mode") == "abort")
    finally:
        link.close()
        srv.stop()
