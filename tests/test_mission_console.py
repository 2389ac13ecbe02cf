"""The console's keys, commands, limits and events in every phase of mission01 (issue 16).

Each phase is reached by a rewind: a real `udoftt serve mission01 --resume SESSION --at T`
(Zenoh on loopback, a free port) from one fast-time session of mission01, with the console in
this process on real pygame events (SDL dummy drivers): the keyboard's keys, a joystick button,
commands out of the protocol's limits refused with the server's reason, event-relative commands
on the mission's own events over the wire, and the phase's events reaching the console's
display. Times (from `udoftt run mission01`): boost 0-215.8 s, orbit -300 s, deorbit (the
burn) -408.8 s, descent -3285.1 s (the entry interface), reentry -4484.4 s.
"""
from __future__ import annotations

import pytest

from conftest import udoftt
from server_harness import Collector
from sim_server.scenario.model import STANDARD_GRAVITY_FT_S2 as G_FT_S2
from test_console import _console_in_process, _tick_until, pg  # noqa: F401  (pg: a fixture)

pytestmark = pytest.mark.slow

SMALL_BURN_FT_S = 2.0 * G_FT_S2          # the console's burn for these tests: 2 s at 1 g
WAIT_S = 120.0                            # a flight leg at --speed max on a shared machine


@pytest.fixture(scope="module")
def parent(tmp_path_factory):
    """mission01 flown once in fast time: its session (archive snapshots every 10 s) is what
    each phase's server rewinds into."""
    path = tmp_path_factory.mktemp("mission01") / "mission01.msgpack"
    r = udoftt("run", "mission01", "--out", str(path), timeout=1800)
    assert r.returncode == 0, r.stderr
    return path


@pytest.fixture
def at_phase(server_factory, parent, pg):  # noqa: F811
    """(server, console, link, display text, events collector) rewound to sim time t_s."""
    from operator_console.mapping import parse_mapping
    from operator_console.pilot import BurnSetting

    made = []

    def make(t_s):
        srv = server_factory("mission01", "--resume", str(parent), "--at", f"{t_s:g}",
                             "--paused", "--speed", "max", sim_id=f"m{int(t_s)}")
        events = Collector(srv.z, srv.key("events"))
        con, link, out = _console_in_process(
            srv, pg, "kbd", keyboard="window", burn=BurnSetting(SMALL_BURN_FT_S, G_FT_S2),
            mapping=parse_mapping("[buttons]\nburn = 1\nwings_level = 0\n", "burn.toml"))
        made.append(link)
        pg.event.clear()
        _tick_until(con, lambda: link.state is not None, timeout=30)
        return srv, con, link, out, events
    yield make
    for link in made:
        link.close()


def _press(pg, con, key, unicode="", mod=0):  # noqa: F811
    """One KEYDOWN through the console's keyboard; the ack it got."""
    before = con.pilot.last_ack
    pg.event.post(pg.event.Event(pg.KEYDOWN, key=key, mod=mod, unicode=unicode, scancode=0))
    _tick_until(con, lambda: con.pilot.last_ack is not before)
    return con.pilot.last_ack


def _button(pg, con, button):  # noqa: F811
    before = con.pilot.last_ack
    pg.event.post(pg.event.Event(pg.JOYBUTTONDOWN, joy=0, instance_id=0, button=button))
    _tick_until(con, lambda: con.pilot.last_ack is not before)
    return con.pilot.last_ack


def _state_until(con, link, pred, timeout=10.0):
    _tick_until(con, lambda: link.state is not None and pred(link.state), timeout)
    return link.state


def _shown(con, out, text, timeout=WAIT_S):
    """The console's display line that contains `text` (it ticks until one does)."""
    _tick_until(con, lambda: text in out.getvalue(), timeout)
    return next(ln for ln in out.getvalue().splitlines() if text in ln)


def _refused(ack, reason):
    assert ack is not None and ack["accepted"] is False, ack
    assert ack["reason"].startswith(reason), ack["reason"]


def _accepted(ack):
    assert ack is not None and ack["accepted"] is True and ack["origin"] == "kbd", ack
    return ack


def _out_of_limits(con, wrong_mode, modes_reason):
    """Commands beyond the protocol's ranges, from the console's command path: refused with
    the server's reason naming the field."""
    p = con.pilot
    _refused(p.send("alpha", "set", 60.0), "alpha.value_deg: 60 is outside -10..50")
    _refused(p.send("beta", "set", 25.0), "beta.value_deg: 25 is outside -20..20")
    _refused(p.send("bank", "step", 400.0),
             "bank.value_deg: a step of 400 is larger than the range -180..180")
    _refused(p.send("alpha", "ramp", 20.0, rate_deg_s=30.0),
             "alpha.rate_deg_s: 30 is outside 0 < r <= 20")
    _refused(p.send("mode", mode=wrong_mode), modes_reason)


def _wire(link, kind, event, **fields):
    """An event-relative command on the wire (what a scripted console sends for `at EVENT`)."""
    from sim_server import schema
    return link.command({"v": schema.SCHEMA_VERSION, "id": f"{kind}-at-{event}", "origin": "kbd",
                         "kind": kind, "at_event": event, **fields})


def _event(events, kind, timeout=WAIT_S):
    return events.wait_for(lambda m: m.get("kind") == kind, timeout)


def _applied_frame(events, cid):
    return events.wait_for(lambda m: m.get("kind") == "command_applied"
                           and m["data"].get("id") == cid, WAIT_S)["frame"]


def test_boost_takeover_hand_back_out_of_limits_burn_refused_orbit_events_and_abort(at_phase, pg):  # noqa: F811,E501
    srv, con, link, out, events = at_phase(100.0)
    st = link.state
    assert (st["phase"], st["phase_core"], st["guidance_mode"]) == ("boost", "boost", "auto")
    _accepted(_press(pg, con, pg.K_m, "m"))                          # take over
    _state_until(con, link, lambda s: s["guidance_mode"] == "manual")
    ack = _accepted(_press(pg, con, pg.K_UP))                        # alpha, held in manual
    _state_until(con, link, lambda s: (s.get("last_command") or {}).get("id") == ack["id"])
    _shown(con, out, f"alpha step 1 deg by kbd [{ack['id']}]")
    _accepted(_press(pg, con, pg.K_m, "m"))                          # hand back
    _state_until(con, link, lambda s: s["guidance_mode"] == "auto")
    _refused(_press(pg, con, pg.K_b, "b"), "burn: the boost phase flies the boost")
    _refused(_button(pg, con, 1), "burn: the boost phase flies the boost")
    _out_of_limits(con, "gamma_hold", "mode.mode: this vehicle flies auto, manual, not 'gamma_hold'")
    # a mission's own event over the wire: the boundary after orbit_achieved
    ack = _wire(link, "bank", "orbit_achieved", op="set", value_deg=0.0)
    assert ack["accepted"] and ack["at_event"] == "orbit_achieved", ack
    snap = con.pilot.control("snapshot")["snapshot_id"]               # to come back for the abort
    _step(srv, con, link, 12_000)                                   # to t = 220 s
    _shown(con, out, "staging (")                                    # the boost's own events
    _shown(con, out, "orbit_achieved (")
    _shown(con, out, "handover (")
    line = _shown(con, out, "phase (")
    assert "orbit (glider; ends on time)" in line, line
    assert _applied_frame(events, ack["id"]) == _event(events, "orbit_achieved")["frame"] + 1
    _shown(con, out, f"bank set 0 deg by kbd [{ack['id']}]")
    assert link.state["phase"] == "orbit"
    # back into the boost (the instructor's restore) and abort it: shift-x, thrust cut for good
    assert con.pilot.control("restore", snapshot_id=snap)["ok"]
    _state_until(con, link, lambda s: s["phase"] == "boost" and s["epoch"] == 1, 30)
    _accepted(_press(pg, con, pg.K_x, "X", pg.KMOD_LSHIFT))
    _state_until(con, link, lambda s: s["guidance_mode"] == "abort")


def _step(srv, con, link, frames):
    """The instructor's `step N` on the paused server: it flies N frames and stays paused, so
    an event and the frame it is seen at do not depend on the machine's load (N frames across
    a handover too: the boost's cut-off is detected in a call that flies no step of its own,
    and the mission flies that frame in the orbit phase)."""
    start = link.state["frame"]
    r = srv.get("control", {"v": 1, "op": "step", "n": frames, "origin": "instructor"},
                timeout=WAIT_S)
    assert r and r[0]["ok"] and r[0].get("stepped") == frames, r
    assert r[0]["frame"] == start + frames, (start, r)
    _state_until(con, link, lambda s: s["frame"] == r[0]["frame"] and s["run_state"] == "paused",
                 WAIT_S)


GLIDER_MODES = "mode.mode: this vehicle flies manual, gamma_hold, not 'auto'"


def _axis_keys(pg, con, link):  # noqa: F811
    """Up, Right, ] and space: alpha +1, bank +5, beta +0.5, bank 0, each in force after
    (from commands set first: a glider phase after the boost takes over the boost's attitude,
    whose alpha may lie outside the command range)."""
    for kind, value in (("alpha", 20.0), ("beta", 0.0), ("bank", 0.0)):
        ack = _accepted(con.pilot.send(kind, "set", value))
        st = _state_until(con, link, lambda s: (s.get("last_command") or {}).get("id") == ack["id"])
        assert st[f"{kind}_cmd_deg"] == value
    for key, field, delta in ((pg.K_UP, "alpha_cmd_deg", 1.0), (pg.K_RIGHT, "bank_cmd_deg", 5.0),
                              (pg.K_RIGHTBRACKET, "beta_cmd_deg", 0.5),
                              (pg.K_DOWN, "alpha_cmd_deg", -1.0)):
        before = link.state[field]
        ack = _accepted(_press(pg, con, key))
        st = _state_until(con, link, lambda s: (s.get("last_command") or {}).get("id") == ack["id"])
        assert st[field] == pytest.approx(before + delta, abs=1e-9), (field, before, st[field])
    ack = _accepted(_press(pg, con, pg.K_SPACE))
    st = _state_until(con, link, lambda s: (s.get("last_command") or {}).get("id") == ack["id"])
    assert st["bank_cmd_deg"] == 0.0


def _mode_key_glider(pg, con, link):  # noqa: F811
    """m: manual -> gamma_hold -> manual (the glider's modes, from the state's phase_core)."""
    for mode in ("gamma_hold", "manual"):
        _accepted(_press(pg, con, pg.K_m, "m"))
        _state_until(con, link, lambda s, mode=mode: s["guidance_mode"] == mode)


def test_orbit_coast_keys_modes_limits_and_the_burn_key(at_phase, pg):  # noqa: F811
    srv, con, link, out, events = at_phase(250.0)
    st = link.state
    assert (st["phase"], st["phase_core"], st["guidance_mode"]) == ("orbit", "glider", "manual")
    _axis_keys(pg, con, link)
    _mode_key_glider(pg, con, link)
    _out_of_limits(con, "auto", GLIDER_MODES)
    # b: a retrograde burn of the console's delta-V at its acceleration starts at once
    ack = _accepted(_press(pg, con, pg.K_b, "b"))
    start = _event(events, "burn_start")
    assert start["frame"] == ack["frame"] and start["data"]["origin"] == "kbd", start
    assert (start["data"]["delta_v_ft_s"], start["data"]["accel_ft_s2"],
            start["data"]["direction"]) == (SMALL_BURN_FT_S, G_FT_S2, "retrograde")
    line = _shown(con, out, "burn start (")
    assert "64.3 ft/s retrograde at 32.17 ft/s^2 (2.00 s)" in line, line
    _refused(_press(pg, con, pg.K_b, "b"), "burn: a burn is already under way")
    _step(srv, con, link, 300)
    assert "64.3 ft/s delivered in 200 steps" in _shown(con, out, "burn end (")
    assert link.state["phase"] == "orbit" and link.state["burn_active"] is False


def test_deorbit_burn_refuses_a_second_burn_and_the_wire_waits_for_burn_end(at_phase, pg):  # noqa: F811,E501
    srv, con, link, out, events = at_phase(350.0)
    st = link.state
    assert (st["phase"], st["burn_active"]) == ("deorbit", True)
    _refused(_press(pg, con, pg.K_b, "b"), "burn: a burn is already under way")
    _refused(_button(pg, con, 1), "burn: a burn is already under way")
    _axis_keys(pg, con, link)
    _out_of_limits(con, "auto", GLIDER_MODES)
    ack = _wire(link, "alpha", "burn_end", op="ramp", value_deg=30.0, rate_deg_s=1.0)
    assert ack["accepted"] and ack["at_event"] == "burn_end", ack
    _step(srv, con, link, 6_000)                                    # to t = 410 s
    _shown(con, out, "burn end (")
    assert "deorbit -> descent on burn_end" in _shown(con, out, "handover (")
    assert "descent (glider; ends on entry_interface)" in _shown(con, out, "phase (")
    assert _applied_frame(events, ack["id"]) == _event(events, "burn_end")["frame"] + 1
    _shown(con, out, f"alpha ramp 30 deg by kbd [{ack['id']}]")


def test_descent_joystick_burn_then_entry_limits_and_a_burn_refused_in_the_air(at_phase, pg):  # noqa: F811,E501
    srv, con, link, out, events = at_phase(3200.0)
    assert (link.state["phase"], link.state["phase_core"]) == ("descent", "glider")
    _axis_keys(pg, con, link)
    ack = _accepted(_button(pg, con, 1))                # the joystick's burn button
    assert _event(events, "burn_start")["frame"] == ack["frame"]
    at_ei = _wire(link, "bank", "entry_interface", op="set", value_deg=10.0)
    assert at_ei["accepted"] and at_ei["at_event"] == "entry_interface", at_ei
    at_min = _wire(link, "burn", "first_altitude_minimum", op="retrograde",
                   delta_v_ft_s=100.0, accel_ft_s2=G_FT_S2)
    assert at_min["accepted"] and at_min["at_event"] == "first_altitude_minimum", at_min
    _step(srv, con, link, 20_000)                                   # to t = 3400 s
    _shown(con, out, "burn end (")
    assert "400,000 ft, gamma -" in _shown(con, out, "entry interface (")
    assert "descent -> reentry on entry_interface" in _shown(con, out, "handover (")
    assert _applied_frame(events, at_ei["id"]) == _event(events, "entry_interface")["frame"] + 1
    _shown(con, out, "limit_heating (")                 # the glider's limits in the entry
    _shown(con, out, "first altitude minimum (")
    line = _shown(con, out, "burn refused (")
    assert "burn: the reentry phase flies in the atmosphere" in line and at_min["id"] in line, line
    # the same frame as the mission file's own `at_event = "first_altitude_minimum"` command
    gamma_hold = events.wait_for(lambda m: m.get("kind") == "command_applied"
                                 and m["data"].get("mode") == "gamma_hold", WAIT_S)
    assert gamma_hold["data"]["origin"] == "scenario"
    assert _applied_frame(events, at_min["id"]) == gamma_hold["frame"]
    heat = [e for e in events.snapshot() if e["kind"] == "limit_heating"]
    assert heat[0]["data"]["above"] is True and heat[0]["data"]["limit"] == 200.0, heat


def test_reentry_keys_gamma_hold_limits_burn_refused_and_abort(at_phase, pg):  # noqa: F811
    srv, con, link, out, events = at_phase(3300.0)
    assert (link.state["phase"], link.state["phase_core"]) == ("reentry", "glider")
    _axis_keys(pg, con, link)
    _out_of_limits(con, "auto", GLIDER_MODES)
    _refused(_press(pg, con, pg.K_b, "b"), "burn: the reentry phase flies in the atmosphere")
    _refused(_button(pg, con, 1), "burn: the reentry phase flies in the atmosphere")
    _mode_key_glider(pg, con, link)
    _step(srv, con, link, 6_000)                                    # to t = 3360 s
    line = _shown(con, out, "limit_heating (")                      # the glider's limits
    assert "above 200.0" in line, line
    _accepted(_press(pg, con, pg.K_x, "X", pg.KMOD_LSHIFT))        # abort: the run ends
    assert "abort" in _shown(con, out, "end of scenario (")
    _state_until(con, link, lambda s: s["run_state"] == "ended")


def test_the_mode_key_follows_the_missions_phase_core_and_the_help_names_the_burn_key():
    from operator_console.keyboard import KEY_NAMES
    from operator_console.pilot import help_lines, next_mode
    from operator_console.terminal_keys import KEY_ACTIONS, KEY_NAMES as TERMINAL_NAMES

    # a mission's frames carry the mission phase's name in `phase`, its core in `phase_core`
    assert next_mode({"guidance_mode": "manual", "phase": "orbit", "phase_core": "glider"}) \
        == "gamma_hold"
    assert next_mode({"guidance_mode": "gamma_hold", "phase": "reentry",
                      "phase_core": "glider"}) == "manual"
    assert next_mode({"guidance_mode": "auto", "phase": "boost", "phase_core": "boost"}) == "manual"
    assert next_mode({"guidance_mode": "manual", "phase": "boost", "phase_core": "boost"}) == "auto"
    assert KEY_ACTIONS["b"] == "burn" and TERMINAL_NAMES["burn"] == KEY_NAMES["burn"] == "b"
    line = [ln for ln in help_lines(KEY_NAMES) if ln.strip().startswith("b ")]
    assert len(line) == 1 and "retro-burn" in line[0] and "coast phases" in line[0], line


@pytest.mark.parametrize("args,expected", [
    (("--burn-delta-v", "40000 ft/s"), "--burn-delta-v: 40000 ft/s is outside 0 < dV <= 30000 ft/s"),
    (("--burn-delta-v", "3500"), "--burn-delta-v: expected a quantity in ft/s"),
    (("--burn-accel", "11 g"), "--burn-accel: 353.915 ft/s^2 is outside 0 < a <= 10 g"),
    (("--burn-accel", "3 ft"), "--burn-accel: "),
])
def test_the_burn_keys_options_are_checked_before_connecting(args, expected):
    r = udoftt("console", *args, "--connect", "tcp/127.0.0.1:9", "--wait", "0", timeout=60)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, (r.returncode, r.stderr)
    assert expected in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_one_step_frame_is_one_frame_across_the_boosts_cut_off_with_the_same_bits(parent):
    """A server steps a mission frame by frame (real time, `step N`): the call in which the
    boost detects its cut-off also flies the orbit phase's first frame."""
    from sim_server.replay import refly_until
    from sim_server.session.reader import read_session

    session = read_session(str(parent), states=False)
    by_frame, batched = refly_until(session, 215.0), refly_until(session, 215.0)
    while by_frame.phase.name == "boost":
        frame = by_frame.frame
        assert by_frame.step_frame() and by_frame.frame == frame + 1, frame
    assert by_frame.frame == by_frame.handovers[0]["frame"] + 1
    target = by_frame.frame + 10
    while by_frame.frame < target:
        by_frame.step_frame()
    while batched.frame < target:
        batched.step_frames(target - batched.frame)
    assert (batched.frame, batched.phase.name) == (target, "orbit")
    assert list(batched.sub.y) == list(by_frame.sub.y)      # bits, not approx
