"""The continuous mission (docs/model/missions.md): the mission file's strict loader, the phase
machine's handovers (the same ECI bits in both cores, energy and angular momentum continuous,
the boost's cut-off elements kept), rewinding into each phase, and `udoftt run mission01`."""
from __future__ import annotations

import math
import os

import msgpack
import pytest

from conftest import REPO, udoftt
from sim_server.boost import orbital
from sim_server.mission.core import MissionSimulation
from sim_server.mission.scenario import MissionScenarioError, from_dict, load

MISSION01 = os.path.join(REPO, "scenarios", "mission01.toml")


def _doc():
    import tomllib
    with open(MISSION01, "rb") as fh:
        return tomllib.load(fh)


# --- the loader ---------------------------------------------------------------------------

def _bad(edit):
    d = _doc()
    edit(d)
    with pytest.raises(MissionScenarioError) as e:
        from_dict(d, "m.toml")
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith("m.toml: ")
    return msg


def test_mission01_loads_with_its_phases_in_order():
    ms = load("mission01")
    assert [p.name for p in ms.phases] == ["boost", "orbit", "deorbit", "descent", "reentry"]
    assert [p.core for p in ms.phases] == ["boost", "glider", "glider", "glider", "glider"]
    assert [p.end_event for p in ms.phases] == ["orbit_achieved", "time", "burn_end",
                                                "entry_interface", "altitude_below"]
    assert ms.phases[2].burn.direction == "retrograde"
    assert ms.phases[2].burn.accel_ft_s2 == pytest.approx(32.174, abs=1e-3)     # "1 g"
    assert ms.phases[-1].end_alt_ft == 100_000.0 and ms.phases[3].end_alt_ft == 400_000.0


@pytest.mark.parametrize("edit, expected", [
    (lambda d: d["phases"][1].update(core="rocket"), "phases[1].core: expected one of boost, glider"),
    (lambda d: d["phases"][1].update(ends="x"), "unknown key phases[1].ends"),
    (lambda d: d["phases"][0].update(end={"event": "burn_end"}), "phases[0].end.event"),
    (lambda d: d["phases"][1].update(end={"event": "time"}), "phases[1].end.at: missing"),
    (lambda d: d["phases"][2]["burn"].update(acceleration="fast"), "phases[2].burn.acceleration"),
    (lambda d: d["phases"][2]["burn"].update(direction="up"), "phases[2].burn.direction"),
    (lambda d: d["phases"][2]["burn"].update(delta_v="3500"), "phases[2].burn.delta_v"),
    (lambda d: d["phases"][4].update(atmosphere="navtradevcen_1962"),
     "phases[4].atmosphere: 'navtradevcen_1962': one planet for the whole mission"),
    (lambda d: d["planet"].update(name="mars"), "planet.name: expected one of wgs84_j2"),
    (lambda d: d["phases"].pop(), "phases[3].end.event: the last phase ends the mission"),
    (lambda d: d["phases"].pop(0), "phases[0].core: the first phase must be a boost"),
    (lambda d: d["phases"][1].update(name="boost"), "phases[1].name: 'boost' names two phases"),
    (lambda d: d["scenario"].update(kind="boost"), 'scenario.kind: expected "mission"'),
    (lambda d: d.update(planets={}), "unknown table [planets]"),
    (lambda d: d["integration"].update(dt="1 s"), "integration.dt: expected 0.0001 .. 0.1 s"),
    (lambda d: d["commands"][0].update(value="90 deg"), "commands[0].value: alpha must be within"),
    (lambda d: d["commands"][0].update(at_event="apogee"), "commands[0].at_event"),
    (lambda d: d["commands"][1].update(rate="1 deg/s"), "commands[1].rate: a bank command takes no rate"),
])
def test_a_bad_mission_file_is_one_line_naming_the_key(edit, expected):
    assert expected in _bad(edit)


def test_udoftt_run_of_a_bad_mission_file_is_exit_2_and_one_line(tmp_path):
    text = open(MISSION01).read().replace('direction = "retrograde"', 'direction = "sideways"')
    bad = tmp_path / "bad_mission.toml"
    bad.write_text(text)
    r = udoftt("run", str(bad))
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "bad_mission.toml" in lines[0]
    assert "phases[2].burn.direction" in lines[0] and "Traceback" not in r.stderr


# --- one flight of mission01, shared ------------------------------------------------------

def _energy_h(y):
    """Specific energy in the glider phases' gravity field (WGS-84 GM and J2: the potential
    -mu/r + mu J2 R^2 (3 sin^2 lat - 1) / (2 r^3), time-independent in ECI since the field is
    axisymmetric) and the polar angular momentum h_z: the two a coast conserves."""
    from sim_server.planet import wgs84

    mu, j2, re = wgs84.MU_FT3_S2, wgs84.J2, wgs84.A_FT
    x, yy, z, vx, vy, vz = y[0:6]
    r = math.sqrt(x * x + yy * yy + z * z)
    s2 = (z / r) ** 2
    e = 0.5 * (vx * vx + vy * vy + vz * vz) - mu / r + mu * j2 * re * re * (3.0 * s2 - 1.0) / (2.0 * r ** 3)
    return e, x * vy - yy * vx


def _state(core):
    sub = core.sub
    return list(sub.flight.y) if hasattr(sub, "flight") else list(sub.y)


@pytest.fixture(scope="module")
def flown():
    """mission01 flown once in fast time (the compiled glider kernel between events), with a
    snapshot at frame 5,000 of the boost and at the first frame of every later phase, the
    states 1 and 300 frames after each, and the flight's end."""
    sim = MissionSimulation(load("mission01"))
    marks = []          # (phase index, snapshot, state at +1, state at +300, frame)

    def mark():
        snap = msgpack.unpackb(msgpack.packb(sim.snapshot(), use_bin_type=True), raw=False)
        f = sim.frame
        sim.step_frame()
        s1 = _state(sim)
        sim.step_frames(299)
        assert sim.frame == f + 300 and not sim.ended
        marks.append((snap["phase_index"], snap, s1, _state(sim), f))

    sim.step_frames(5000)
    mark()
    phase = sim.phase_index
    while not sim.ended:
        sim.step_frames(1 << 30)
        if sim.phase_index != phase and not sim.ended:
            phase = sim.phase_index
            mark()
    return sim, marks


@pytest.mark.slow
def test_mission01_flies_every_phase_to_100000_ft_and_says_why_it_ends(flown):
    sim, _ = flown
    assert sim.ended and sim.end_reason == "altitude_below" and sim.phase.name == "reentry"
    kinds = [e.kind for e in sim.events]
    assert [e.data["phase"] for e in sim.events if e.kind == "phase"] == [
        "boost", "orbit", "deorbit", "descent", "reentry"]
    assert kinds.count("handover") == 4 and kinds[-1] == "end"
    for k in ("lift_off", "cutoff", "orbit_achieved", "burn_start", "burn_end",
              "entry_interface", "command_applied"):
        assert k in kinds, k
    end = sim.events[-1]
    assert "no aerodynamic data" in end.data["note"]
    assert end.data["crossing"]["alt_ft"] == 100_000.0
    # one clock: every event at or after the one before it, frames from integers
    for a, b in zip(sim.events, sim.events[1:]):
        assert b.t_s >= a.t_s - 1e-9 and b.frame >= a.frame
        assert b.frame == sim.frame_at_or_after(b.t_s)
    # the burn delivered its delta-V: 3,500 ft/s at 1 g is 108.78 s of steps
    bs, be = sim.event("burn_start"), sim.event("burn_end")
    assert be.frame - bs.frame == math.ceil(3500.0 / (bs.data["accel_ft_s2"] * 0.01))


@pytest.mark.slow
def test_at_each_handover_the_eci_state_is_the_same_bits_in_both_cores(flown):
    sim, marks = flown
    assert len(sim.handovers) == 4
    for h in sim.handovers:
        assert h["out_y"][0:6] == h["in_y"][0:6], h["from"]          # bits, not approx
    for ev, h in zip([e for e in sim.events if e.kind == "handover"], sim.handovers):
        assert ev.data["pos_eci_ft"] + ev.data["vel_eci_ft_s"] == h["in_y"][0:6]
    # and the first state a new phase's core holds is that state
    for _i, snap, _s1, _s300, _f in marks[1:]:
        assert snap["sub"]["y"][0:6] in [h["in_y"][0:6] for h in sim.handovers]


@pytest.mark.slow
def test_elements_after_injection_equal_the_boosts_cut_off_elements(flown):
    sim, _ = flown
    ho = sim.event("handover")
    y = sim.handovers[0]["in_y"]
    from sim_server.planet import wgs84
    # the boost flew the mission's planet, so its cut-off elements are WGS-84's (GM)
    a, e, i = orbital.elements_from_state(*y[0:6], mu=wgs84.MU_FT3_S2)[:3]
    assert a == pytest.approx(ho.data["a_ft"], rel=1e-12)
    assert e == pytest.approx(ho.data["e"], rel=1e-12)
    assert math.degrees(i) == pytest.approx(ho.data["i_deg"], rel=1e-12)


def test_every_phase_flies_one_planet_the_boost_too():
    """mission01's boost (boost01, which names Martinsen's earth) flies the mission's planet:
    the same WGS-84 GM, J2 (J3-J6 zero), equatorial radius and rotation as the glider phases."""
    from sim_server.boost.dynamics import boost_params
    from sim_server.planet import planets

    sim = MissionSimulation(load("mission01"))
    assert sim.scenario.planet.name == "wgs84_j2"
    pl = sim._boost_scn.planet_model
    assert pl is planets.WGS84_J2
    prm = boost_params(sim._boost_scn.vehicle, pl)[2]
    mu, a_e, omega, *zonal = prm[:8]
    for i, g in sim._glider_scn.items():
        m = g.model
        assert (m.shape, m.gravity, m.planet) == ("wgs84", "j2", "wgs84_j2")
        assert (m.gm_ft3_s2, m.rotation_rate_rad_s) == (mu, omega)
    assert a_e == pl.a_ft and zonal == [pl.zonal[0], 0.0, 0.0, 0.0, 0.0]


@pytest.mark.slow
def test_at_injection_both_cores_feel_the_same_gravitation(flown):
    """One planet: at the boost -> orbit handover state the boost's gravitation (its zonal
    formula with WGS-84's GM and J2, J3-J6 zero) and the glider's (the NESC J2 form) agree to
    rounding, so no force jumps at the handover; energy in the one field is continuous."""
    from sim_server.boost.dynamics import boost_params
    from sim_server.planet import wgs84
    from sim_server.planet.zonal_gravity import gravity_j2, gravity_zonal

    sim, _ = flown
    y = sim.handovers[0]["in_y"]
    prm = boost_params(sim._boost_scn.vehicle, sim._boost_scn.planet_model)[2]
    g_boost = gravity_zonal(y[0], y[1], y[2], *prm[:2], *prm[3:8])
    g_glider = gravity_j2(y[0], y[1], y[2], wgs84.MU_FT3_S2, wgs84.A_FT, wgs84.J2)
    for gb, gg in zip(g_boost, g_glider):
        assert gb == pytest.approx(gg, rel=1e-12, abs=1e-12)
    assert sim.handovers[0]["out_y"][0:6] == y[0:6]     # so _energy_h is the same number


@pytest.mark.slow
def test_energy_and_angular_momentum_are_continuous_across_each_handover(flown):
    sim, marks = flown
    for idx, snap, s1, _s300, _f in marks[1:]:
        e0, h0 = _energy_h(snap["sub"]["y"])
        e1, h1 = _energy_h(s1)
        ph = sim.scenario.phases[idx]
        # one step of the new core after the handover: in vacuum a coast conserves both to
        # the integrator's error; the burn phase's first step removes a g dt of speed (and
        # h_z by r x the kick)
        if ph.burn is None and ph.atmosphere == "vacuum":
            assert abs(e1 - e0) <= 1e-9 * abs(e0), ph.name
            assert abs(h1 - h0) <= 1e-9 * abs(h0), ph.name
        elif ph.burn is not None:
            v = math.sqrt(sum(c * c for c in snap["sub"]["y"][3:6]))
            dv = ph.burn.accel_ft_s2 * 0.01
            assert abs((e1 - e0) + v * dv) <= 1e-3 * v * dv, ph.name
            assert abs(h1 - h0) <= 1.01 * dv * math.sqrt(sum(c * c for c in snap["sub"]["y"][0:3]))
        else:
            assert abs(e1 - e0) <= 1e-6 * abs(e0), ph.name      # the thin air at 400,000 ft


@pytest.mark.slow
def test_rewind_into_each_phase_continues_bit_for_bit(flown):
    sim, marks = flown
    assert sorted({m[0] for m in marks}) == [0, 1, 2, 3, 4]
    for idx, snap, s1, s300, frame in marks:
        b = MissionSimulation(load("mission01"))
        b.restore(snap, new_epoch=True)
        assert b.phase_index == idx and b.frame == frame and b.epoch == 1
        b.step_frame()
        assert _state(b) == s1, idx
        b.step_frames(299)
        assert _state(b) == s300, idx


@pytest.mark.slow
def test_udoftt_run_mission01_prints_the_phases_and_the_end(tmp_path):
    r = udoftt("run", "mission01", timeout=1200)
    assert r.returncode == 0, r.stderr
    out = r.stdout
    for s in ("handover: boost -> orbit on orbit_achieved", "burn_start: 3,500.0 ft/s retrograde",
              "entry_interface: 400,000 ft", "the mission ends here", "ended: altitude_below"):
        assert s in out, s


# --- the retro-burn command -----------------------------------------------------------------

def test_a_burn_is_one_script_line_and_one_wire_command_with_exact_parameters():
    import msgpack as mp

    from sim_server.commands import burn_params
    from sim_server.script import ScriptError, parse_script
    from sim_server.server.validate import Rejected, parse_command

    c = parse_script("at 300 s burn retrograde 3500 ft/s at 1 g").commands[0]
    assert (c.kind, c.op, c.at_sim_time_s) == ("burn", "retrograde", 300.0)
    wire = c.payload("id1", "pilot")
    assert wire["delta_v_ft_s"] == 3500.0 and wire["accel_ft_s2"] == 9.80665 / 0.3048
    cmd = parse_command(mp.packb(wire))
    assert cmd.mode == c.mode and burn_params(cmd.mode) == (3500.0, 9.80665 / 0.3048)
    for line, why in (("burn sideways 10 ft/s at 1 g", "expected retrograde or body_axis"),
                      ("burn retrograde 10 ft/s", "burn needs an acceleration"),
                      ("burn retrograde 40000 ft/s at 1 g", "outside 0 < dV <= 30000"),
                      ("burn body_axis 10 ft/s at 11 g", "outside 0 < a <= 10 g")):
        with pytest.raises(ScriptError, match=why):
            parse_script(line)
    for change, why in (({"op": "up"}, "burn.op"), ({"delta_v_ft_s": -1.0}, "burn.delta_v_ft_s"),
                        ({"accel_ft_s2": 1e4}, "burn.accel_ft_s2"),
                        ({"value_deg": 1.0}, "burn.value_deg")):
        with pytest.raises(Rejected, match=why):
            parse_command(mp.packb({**wire, **change}))
    with pytest.raises(Rejected, match="bank.delta_v_ft_s: only for kind = burn"):
        parse_command(mp.packb({"v": 1, "kind": "bank", "op": "set", "value_deg": 1.0,
                                "delta_v_ft_s": 5.0}))


def test_a_burn_in_the_boost_phase_is_acked_applied_and_refused_by_an_event():
    from sim_server.commands import burn_mode

    sim = MissionSimulation(load("mission01"))
    assert sim.burn_refusal().startswith("burn: the boost phase flies the boost")
    sim.apply_command("burn", "retrograde", mode=burn_mode(100.0, 32.0), id="b", origin="pilot")
    kinds = [e.kind for e in sim.events]
    assert kinds[-2:] == ["command_applied", "burn_refused"] and sim.burn is None
    assert sim.applied[-1].kind == "burn" and sim.last_command["id"] == "b"


def test_run_script_with_a_burn_on_a_glider_or_a_boost_is_exit_2(tmp_path):
    script = tmp_path / "b.script"
    script.write_text("at 10 s burn retrograde 100 ft/s at 1 g\n")
    for scenario, why in (("case3", "a re-entry glider has no retro-rockets"),
                          ("boost01", "the boost flies its own engines")):
        r = udoftt("run", scenario, "--script", str(script))
        assert r.returncode == 2 and why in r.stderr and "Traceback" not in r.stderr, r.stderr


@pytest.mark.slow
def test_a_scripted_burn_command_flies_the_same_bits_as_the_mission_files_burn_phase(tmp_path):
    """mission01's deorbit phase and the same burn commanded at 300 s by a script line in a
    mission whose orbit phase ends on burn_end: the same kicks, the same state bits."""
    from sim_server.script import FastTimeScript, parse_script

    text = open(MISSION01).read()
    a = text.index("[[phases]]\nname = \"orbit\"")
    b = text.index("[[phases]]\nname = \"descent\"")
    variant = (text[:a] + '[[phases]]\nname = "orbit"\ncore = "glider"\n'
               'end = { event = "burn_end" }\n\n' + text[b:])
    path = tmp_path / "mission_cmd.toml"
    path.write_text(variant)
    by_phase = MissionSimulation(load("mission01"))
    by_cmd = MissionSimulation(load(str(path)))
    feeder = FastTimeScript(by_cmd, parse_script("at 300 s burn retrograde 3500 ft/s at 1 g"))
    feeder.at_boundary()
    for sim in (by_phase, by_cmd):
        while sim.event("burn_end") is None:
            sim.step_frames(1 << 30)
        sim.step_frames(100)
    assert by_cmd.event("burn_start").t_s == by_phase.event("burn_start").t_s == 300.0
    assert by_cmd.event("burn_end").frame == by_phase.event("burn_end").frame
    assert by_cmd.frame == by_phase.frame and by_cmd.sub.y == by_phase.sub.y
    assert by_cmd.event("burn_start").data["origin"] == "script"


@pytest.mark.slow
def test_the_coast_on_wgs84_j2_drifts_at_the_analytic_j2_secular_rates(tmp_path):
    """mission01 with its orbit phase extended to one Keplerian period after injection (the
    short-period J2 terms come back at the same mean anomaly, the secular ones remain): the
    node and the perigee move as -3/2 n J2 (R/p)^2 cos i and 3/4 n J2 (R/p)^2 (5 cos^2 i - 1)
    (the classical first-order secular rates), within 1 %."""
    from sim_server.planet import wgs84

    mu = wgs84.MU_FT3_S2
    sim = MissionSimulation(load("mission01"))
    while sim.phase_index == 0:
        sim.step_frames(1 << 30)
    y0, t0 = list(sim.sub.y), sim.t_s
    a, e, inc, argp0, raan0, _ = orbital.elements_from_state(*y0[0:6], mu=mu)
    period = 2.0 * math.pi * math.sqrt(a ** 3 / mu)
    t_end = math.ceil((t0 + period) * 100.0) / 100.0
    text = open(MISSION01).read().replace('end = { event = "time", at = "300 s" }',
                                          f'end = {{ event = "time", at = "{t_end:.2f} s" }}')
    path = tmp_path / "mission_orbit.toml"
    path.write_text(text)
    long = MissionSimulation(load(str(path)))
    while long.phase_index < 2:
        long.step_frames(1 << 30)
    assert long.handovers[0]["in_y"] == y0                # the same injection, bit for bit
    y1, t1 = long.handovers[1]["out_y"], long.t_s
    _a, _e, _i, argp1, raan1, _ = orbital.elements_from_state(*y1[0:6], mu=mu)
    dt = t1 - t0
    n = math.sqrt(mu / a ** 3)
    k = n * wgs84.J2 * (wgs84.A_FT / (a * (1.0 - e * e))) ** 2
    raan_rate, argp_rate = -1.5 * k * math.cos(inc), 0.75 * k * (5.0 * math.cos(inc) ** 2 - 1.0)
    d_raan = math.remainder(raan1 - raan0, 2.0 * math.pi)
    d_argp = math.remainder(argp1 - argp0, 2.0 * math.pi)
    assert d_raan == pytest.approx(raan_rate * dt, rel=0.01)
    assert d_argp == pytest.approx(argp_rate * dt, rel=0.01)
