"""The script language (sim_server.script), `udoftt run --script`, event-relative commands in
the core and the gamma_hold guidance (skip damping)."""
from __future__ import annotations

import math
import os

import msgpack
import pytest

from conftest import REPO, udoftt
from sim_server.commands import PendingCommand
from sim_server.scenario.loader import load_scenario
from sim_server.script import FastTimeScript, ScriptCommand, ScriptError, parse_script, read_script
from sim_server.server.validate import Rejected, parse_command
from sim_server.session.format import NOT_COMPARED
from sim_server.session.reader import read_session
from sim_server.simulation import Simulation

SCRIPTS = os.path.join(REPO, "scenarios", "scripts")


def test_parse_every_kind_of_line():
    s = parse_script("""# a comment

at 185 s bank step 45 deg        # trailing comment
at 185s bank set -45deg
at 200 s alpha ramp 20 deg at 2 deg/s
at 3 min beta set 1 deg
at first altitude minimum mode gamma_hold
AT FIRST ALTITUDE MAXIMUM bank set 0 deg
until h < 150,000 ft
until t >= 300 s
until gamma > 0.5 deg
until mach < 3
bank set 0.5 rad
mode manual
abort
""", "x.script")
    kinds = [(type(i).__name__, i.line) for i in s.items]
    assert kinds == [("ScriptCommand", 3), ("ScriptCommand", 4), ("ScriptCommand", 5),
                     ("ScriptCommand", 6), ("ScriptCommand", 7), ("ScriptCommand", 8),
                     ("Wait", 9), ("Wait", 10), ("Wait", 11), ("Wait", 12),
                     ("ScriptCommand", 13), ("ScriptCommand", 14), ("ScriptCommand", 15)]
    c = s.items
    assert c[0] == ScriptCommand(3, "at 185 s bank step 45 deg", "bank", "step", 45.0,
                                 at_sim_time_s=185.0)
    assert (c[1].op, c[1].value_deg) == ("set", -45.0)
    assert (c[2].kind, c[2].op, c[2].value_deg, c[2].rate_deg_s, c[2].at_sim_time_s) == (
        "alpha", "ramp", 20.0, 2.0, 200.0)
    assert c[3].at_sim_time_s == 180.0
    assert (c[4].kind, c[4].mode, c[4].at_event) == ("mode", "gamma_hold", "first_altitude_minimum")
    assert c[5].at_event == "first_altitude_maximum"
    assert (c[6].field, c[6].op, c[6].value) == ("alt_ft", "<", 150_000.0)
    assert c[6].holds({"alt_ft": 149_999.0}) and not c[6].holds({"alt_ft": 150_000.0})
    assert (c[7].field, c[7].op, c[7].value) == ("t_s", ">=", 300.0)
    assert c[8].value == pytest.approx(0.5) and c[9].value == 3.0
    assert c[10].value_deg == pytest.approx(math.degrees(0.5))
    assert c[10].at_sim_time_s is None and c[10].at_event is None
    assert c[12].kind == "abort"
    # the wire form, and that the server's validator takes every one of them
    for cmd in s.commands:
        p = cmd.payload(s.command_id(cmd), "pilot")
        parsed = parse_command(msgpack.packb(p))
        assert (parsed.kind, parsed.at_sim_time_s, parsed.at_event) == (
            cmd.kind, cmd.at_sim_time_s, cmd.at_event)
    assert s.commands[0].payload("x.script:3", "pilot") == {
        "v": 1, "id": "x.script:3", "origin": "pilot", "kind": "bank", "op": "step",
        "value_deg": 45.0, "at_sim_time_s": 185.0}
    assert [len(cmds) for _w, cmds in s.blocks()] == [6, 0, 0, 0, 3]


BAD_LINES = [
    ("at 185 bank set 45 deg", 'unknown unit "bank"'),
    ("at 185 s bank set 270 deg", "bank 270 deg is outside -180..180 deg"),
    ("at 185 s alpha set 60 deg", "alpha 60 deg is outside -10..50 deg"),
    ("beta step 45 deg", "beta step 45 deg is larger than the range -20..20 deg"),
    ("bank", "expected set, step or ramp after 'bank'"),
    ("bank set", "expected a bank angle"),
    ("bank set 45", "(no unit)"),
    ("bank set 45 ft", "ft is a unit of length, not of angle"),
    ("bank set nan deg", "expected a bank angle"),
    ("flaps set 3 deg", "unknown command 'flaps'"),
    ("at 185 s", "expected a command"),
    ("at -5 s abort", "a sim time must be >= 0"),
    ("at first altitude middle bank set 3 deg", "unknown event 'first altitude middle'"),
    ("at burn bank set 3 deg", "unknown event 'burn bank set' after at (expected a sim time"),
    ("alpha ramp 20 deg", "alpha ramp needs a rate"),
    ("alpha ramp 20 deg at 30 deg/s", "ramp rate 30 deg/s is outside 0 < r <= 20 deg/s"),
    ("alpha ramp 20 deg at 0 deg/s", "is outside 0 < r <= 20"),
    ("mode cruise", "mode: expected manual or gamma_hold or auto, got 'cruise'"),
    ("abort now", "unexpected 'now' at the end of the line"),
    ("until h < 3", "(no unit)"),
    ("until h = 3 ft", "expected <, <=, > or >=, got '='"),
    ("until zz < 3 ft", "until: unknown variable 'zz'"),
    ("until mach < 3 ft", "unexpected 'ft'"),
]


@pytest.mark.parametrize("line,expected", BAD_LINES)
def test_bad_line_names_file_line_and_problem(line, expected):
    with pytest.raises(ScriptError) as e:
        parse_script(f"# header\nat 10 s bank set 1 deg\n{line}\n", "bad.script")
    msg = str(e.value)
    assert msg.startswith("bad.script:3: "), msg
    assert expected in msg, msg
    assert "\n" not in msg


def test_unreadable_script_file(tmp_path):
    with pytest.raises(ScriptError, match="cannot read"):
        read_script(str(tmp_path / "missing.script"))
    (tmp_path / "bin.script").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ScriptError, match="not a UTF-8"):
        read_script(str(tmp_path / "bin.script"))


def test_shipped_scripts_parse():
    case3 = read_script(os.path.join(SCRIPTS, "case3.script"))
    assert [(c.kind, c.op, c.value_deg, c.at_sim_time_s) for c in case3.commands] == [
        ("bank", "set", 45.0, 185.0)]
    assert read_script("case3").commands == case3.commands          # a shipped name works too
    with pytest.raises(ScriptError, match="no such script file"):
        read_script("case4")
    damp = read_script(os.path.join(SCRIPTS, "skip_damping.script"))
    assert [(c.kind, c.mode, c.at_event) for c in damp.commands] == [
        ("mode", "gamma_hold", "first_altitude_minimum")]


def test_a_missions_events_are_script_events_in_words_or_names():
    s = parse_script("at burn end alpha ramp 30 deg at 1 deg/s\nat burn_start bank set 10 deg\n"
                     "at entry interface mode gamma_hold\nat orbit achieved beta set 1 deg\n"
                     "at cutoff mode manual\nat handover bank set 0 deg\n", "m.script")
    assert [c.at_event for c in s.commands] == ["burn_end", "burn_start", "entry_interface",
                                                "orbit_achieved", "cutoff", "handover"]
    assert s.commands[0].payload("i", "o")["at_event"] == "burn_end"
    assert (s.commands[0].kind, s.commands[0].op, s.commands[0].value_deg) == ("alpha", "ramp", 30.0)


def test_a_glider_and_a_boost_refuse_a_missions_event_with_the_reason():
    from sim_server.boost.serving import served_boost

    glider = Simulation(load_scenario("case2"), "python")
    with pytest.raises(ValueError, match="unknown event 'burn_end' .expected first_altitude_minimum"):
        glider.schedule_on_event("burn_end", PendingCommand("abort"))
    _face, boost = served_boost("boost01")
    with pytest.raises(ValueError, match="unknown event 'entry_interface' for a boost"):
        boost.schedule_on_event("entry_interface", PendingCommand("abort"))


def test_run_script_with_a_missions_event_on_a_glider_is_exit_2(tmp_path):
    script = tmp_path / "m.script"
    script.write_text("at burn end alpha set 30 deg\n")
    r = udoftt("run", "case2", "--script", str(script), timeout=120)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, (r.returncode, r.stderr)
    assert "m.script:1: burn end: a mission's event" in r.stderr, r.stderr


def test_validator_at_event():
    ok = parse_command(msgpack.packb({"v": 1, "kind": "mode", "mode": "gamma_hold",
                                      "at_event": "first_altitude_minimum"}))
    assert ok.at_event == "first_altitude_minimum"
    ok = parse_command(msgpack.packb({"v": 1, "kind": "bank", "op": "set", "value_deg": 0.0,
                                      "at_event": "first_altitude_maximum"}))
    assert ok.at_event == "first_altitude_maximum"
    for name in ("cutoff", "orbit_achieved", "burn_start", "burn_end", "entry_interface",
                 "handover"):                  # a mission's own (the core refuses others)
        assert parse_command(msgpack.packb({"v": 1, "kind": "abort", "at_event": name})
                             ).at_event == name
    for bad, reason in [({"at_event": "apogee"}, "at_event: expected one of"),
                        ({"at_event": 3}, "at_event: expected one of"),
                        ({"at_event": "first_altitude_minimum", "at_sim_time_s": 10.0},
                         "at most one of"),
                        ({"at_event": "first_altitude_minimum", "at_frame": 10}, "at most one of")]:
        with pytest.raises(Rejected, match=reason):
            parse_command(msgpack.packb({"v": 1, "kind": "abort", **bad}))


def _fly(sim, until_frame=None):
    while (until_frame is None or sim.frame < until_frame) and sim.step_frame():
        pass
    return sim


def _short_case2(t_stop="400 s"):
    return load_scenario("case2", [f'stop.time="{t_stop}"'])


def test_event_relative_script_line_matches_scenario_at_event(tmp_path):
    """A script's `at first altitude minimum ...` (core: schedule_on_event) takes effect at
    the same frame, with the same bits, as a scenario's at_event command."""
    toml = tmp_path / "ev.toml"
    toml.write_text('[scenario]\nname = "ev"\nextends = "case2"\n\n[stop]\ntime = "300 s"\n\n'
                    '[[commands]]\nat_event = "first_altitude_minimum"\nkind = "bank"\n'
                    'op = "set"\nvalue = "30 deg"\n')
    a = _fly(Simulation(load_scenario(str(toml))))
    b = Simulation(_short_case2("300 s"))
    FastTimeScript(b, parse_script("at first altitude minimum bank set 30 deg")).at_boundary()
    _fly(b)
    fa = [c.frame for c in a.applied]
    fb = [c.frame for c in b.applied]
    assert fa == fb and len(fa) == 1
    assert fa[0] == a.event("first_altitude_minimum").frame + 1
    assert a.y == b.y                                    # bit for bit
    # once the event has happened, scheduling on it is refused
    with pytest.raises(ValueError, match="already happened"):
        b.schedule_on_event("first_altitude_minimum", PendingCommand("abort"))


def test_wait_in_fast_time_applies_following_untagged_lines_where_the_condition_holds():
    sim = Simulation(_short_case2("30 s"))
    warnings = []
    feed = FastTimeScript(sim, parse_script("until t > 10 s\nbank set 10 deg\n"
                                            "at 5 s alpha set 16 deg\n"
                                            "until h < 290,000 ft\nbeta set 1 deg\n"),
                          warn=warnings.append)
    feed.at_boundary()
    while sim.step_frame():
        feed.at_boundary()
    applied = [(c.kind, c.frame) for c in sim.applied]
    assert applied[0] == ("bank", 1001)                # first frame with t > 10 s
    # the time-tagged line after the wait came too late: refused like a live server would
    assert warnings and "alpha" not in [k for k, _ in applied]
    assert "<script>:3: not applied" in warnings[0]
    beta = [f for k, f in applied if k == "beta"]
    assert beta and sim.frame_time(beta[0]) > 10.0


def _comparable(rec):
    # besides replay's own NOT_COMPARED (wall time, speed, stats, decimation), two fields
    # describe how a flight was driven, not its state: run_state (a live server is "running"
    # or "paused" where fast time is "running") and last_command (its id and origin name the
    # process that sent it). guidance_mode is compared: a mode command lands on the same frame
    # either way.
    skip = set(NOT_COMPARED) | {"type", "run_state", "last_command"}
    return {k: v for k, v in rec.items() if k not in skip}


@pytest.mark.slow
def test_run_script_case3_is_bit_identical_to_run_case3(tmp_path):
    stop = 'stop.time="400 s"'
    a, b = tmp_path / "a.msgpack", tmp_path / "b.msgpack"
    p = udoftt("run", "case3", "--set", stop, "--out", str(a))
    assert p.returncode == 0, p.stderr
    p2 = udoftt("run", "case2", "--set", stop, "--script", os.path.join(SCRIPTS, "case3.script"),
                "--out", str(b))
    assert p2.returncode == 0, p2.stderr
    assert p.stdout.splitlines()[3:] == p2.stdout.splitlines()[3:]      # the event tables
    ra = {r["frame"]: r for r in read_session(str(a)).of_type("state")}
    rb = {r["frame"]: r for r in read_session(str(b)).of_type("state")}
    assert sorted(ra) == sorted(rb) and max(ra) == 40_000
    for f in ra:
        assert _comparable(ra[f]) == _comparable(rb[f]), f"first difference at frame {f}"
    cmds = read_session(str(b)).of_type("command")
    assert [(c["frame"], c["kind"], c["value_deg"], c["id"]) for c in cmds] == [
        (18_500, "bank", 45.0, "case3.script:7")]


def test_run_script_bad_line_exits_2_without_flying(tmp_path):
    bad = tmp_path / "bad.script"
    bad.write_text("at 185 s bank set 45 deg\nat 190 s bank set 450 deg\n")
    out = tmp_path / "never.msgpack"
    p = udoftt("run", "case2", "--script", str(bad), "--out", str(out))
    assert p.returncode == 2
    assert f"{bad}:2: bank 450 deg is outside -180..180 deg" in p.stderr
    assert "Traceback" not in p.stderr and not out.exists()


def _altitude_history(sim, every=100):
    hs = []
    while sim.step_frame():
        if sim.frame % every == 0:
            hs.append((sim.t_s, sim.altitude_ft(), sim.cmd.bank_rad))
    return hs


@pytest.mark.slow
def test_gamma_hold_damps_the_phugoid():
    """Case II, gamma_hold from the first altitude minimum (skip_damping.script): the climb
    after the first skip bottom (the hypersonic phugoid) is damped to a small fraction."""
    window = 600.0                      # about one and a half phugoid periods (~415 s)

    def swing(hs, t0):
        seg = [h for t, h, _b in hs if t0 <= t <= t0 + window]
        return max(seg) - min(seg)

    free = Simulation(_short_case2("800 s"))
    hs_free = _altitude_history(free)
    t_min = free.event("first_altitude_minimum").t_s
    held = Simulation(_short_case2("800 s"))
    FastTimeScript(held, read_script(os.path.join(SCRIPTS, "skip_damping.script"))).at_boundary()
    hs_held = _altitude_history(held)
    assert held.event("first_altitude_minimum").t_s == t_min       # same flight up to there
    a_free, a_held = swing(hs_free, t_min), swing(hs_held, t_min)
    print(f"second-skip swing over {window:g} s after the first minimum: wings level "
          f"{a_free:,.0f} ft, gamma_hold {a_held:,.0f} ft")
    assert a_free > 60_000                     # Case II climbs ~70,000 ft to its first maximum
    assert a_held < 0.05 * a_free
    banks = [b for t, _h, b in hs_held if t > t_min + 5]
    assert max(banks) > math.radians(60)       # it did bank to shed lift
    assert held.cmd.guidance_mode == "gamma_hold"


def test_gamma_hold_snapshot_restore_is_bit_identical():
    sim = Simulation(_short_case2("400 s"))
    sim.schedule_command(0, PendingCommand("mode", mode="gamma_hold"))
    _fly(sim, 19_000)
    snap = sim.snapshot()
    _fly(sim, 20_000)
    y1, bank1 = list(sim.y), sim.cmd.bank_rad
    sim.restore(snap)
    _fly(sim, 20_000)
    assert sim.y == y1 and sim.cmd.bank_rad == bank1 and bank1 != 0.0
