"""Scenario files: shipped scenarios, --set overrides, one-line errors, quantity parsing."""
from __future__ import annotations

import math
from pathlib import Path

import msgpack
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sim_server.scenario.loader import (
    ScenarioError,
    load_scenario,
    resolve_scenario_path,
    resolved_document,
    scenario_from_dict,
    shipped_scenario_names,
)
from sim_server.scenario.model import Scenario
from sim_server.units import UNITS, QuantityError, parse_quantity

DEG = math.pi / 180.0
REPO = Path(__file__).resolve().parents[1]

EXPECTED_NAMES = (
    ["case1", "case2", "case3", "fig42"]
    + [f"p{i}" for i in range(1, 7)]
    + [f"s{i}" for i in range(1, 7)]
)


def approx(x: float) -> object:
    return pytest.approx(x, rel=1e-12, abs=1e-12)


def without_source(s: Scenario) -> Scenario:
    return s.with_changes(source_text="", source_path="")


# --------------------------------------------------------------------------------------------
# Shipped scenarios


@pytest.mark.parametrize("name", EXPECTED_NAMES)
def test_every_shipped_scenario_loads_with_the_common_conditions(name):
    s = load_scenario(name)
    assert s.name == name
    assert s.title
    assert Path(s.source_path).name == f"{name}.toml"
    assert s.source_text.startswith("#") and "NAVTRADEVCEN 801A" in s.source_text
    ini = s.initial
    assert ini.altitude_ft == approx(300_000.0)
    assert ini.speed_ft_s == approx(24_000.0)
    assert ini.speed_kind == "inertial"
    assert ini.gamma_rad == approx(-1 * DEG)
    assert ini.alpha_rad == approx(15 * DEG)
    assert ini.beta_rad == 0.0 and ini.bank_rad == 0.0
    assert ini.body_rates_rad_s == (0.0, 0.0, 0.0)
    assert ini.rates_frame == "inertial"
    assert s.controller.wn_rad_s == approx(0.3)
    assert s.controller.zeta == approx(0.7)
    assert s.stop.altitude_below_ft == approx(100_000.0)
    assert s.stop.max_time_s == approx(20_000.0)
    assert s.integration.dt_s == approx(0.01)
    assert s.integration.frame_rate_hz == approx(100.0)
    assert s.integration.fine_dt_s is None
    m = s.model
    assert m.shape == "sphere"
    assert m.radius_ft == approx(20_860_000.0)
    assert m.rotation_rate_rad_s == approx(7.292e-5)
    assert m.g0_ft_s2 == approx(32.17)
    assert m.atmosphere == "navtradevcen_1962"
    assert m.wind.kind == "none"
    assert m.gm_ft3_s2 is None
    assert s.vehicle.name == "navtradevcen_glider"


def test_shipped_names_are_listed():
    names = shipped_scenario_names()
    for name in EXPECTED_NAMES:
        assert name in names
    assert resolve_scenario_path("case3") == REPO / "scenarios" / "case3.toml"


def test_basic_cases():
    c1, c2, c3 = (load_scenario(n) for n in ("case1", "case2", "case3"))
    assert c1.initial.latitude_rad == 0.0
    assert c1.initial.heading_rad == approx(90 * DEG)
    assert c2.initial.latitude_rad == approx(30 * DEG)
    assert c2.initial.heading_rad == approx(120 * DEG)
    assert c1.commands == () and c2.commands == ()
    assert c3.initial == c2.initial
    assert c3.model == c2.model
    (bank,) = c3.commands
    assert (bank.kind, bank.op, bank.at_sim_time_s, bank.at_event) == ("bank", "set", 185.0, None)
    assert bank.value_rad == approx(45 * DEG)
    for s in (c1, c2, c3):
        assert s.model.formulation == "production"
        assert s.model.rotation is True
        assert s.model.gravity == "inverse_square"
        assert s.model.simplifications == ()
        assert s.stop.time_s is None


def test_fig42_has_no_commands():
    s = load_scenario("fig42")
    assert s.commands == ()
    assert s.initial.latitude_rad == approx(30 * DEG)
    assert s.initial.heading_rad == approx(120 * DEG)


@pytest.mark.parametrize(
    "name, kind, value_deg, stop_s, simplifications",
    [
        ("p1", "alpha", 16, None, ()),
        ("p2", "bank", 46, None, ()),
        ("p3", "beta", 1, None, ()),
        ("p4", "alpha", 14, 500.0, ("s1_drop_ver_dot",)),
        ("p5", "bank", 44, 500.0, ("s1_drop_ver_dot",)),
        ("p6", "beta", -1, 500.0, ("s1_drop_ver_dot",)),
    ],
)
def test_perturbations(name, kind, value_deg, stop_s, simplifications):
    s = load_scenario(name)
    assert s.stop.time_s == stop_s
    assert s.stop.altitude_below_ft == approx(100_000.0)
    assert s.model.simplifications == simplifications
    assert all(c.at_sim_time_s == 185.0 and c.op == "set" for c in s.commands)
    if kind == "bank":
        # The bank step itself is replaced, never doubled.
        (bank,) = s.commands
        assert bank.kind == "bank"
        assert bank.value_rad == approx(value_deg * DEG)
    else:
        bank, extra = s.commands
        assert bank.kind == "bank" and bank.value_rad == approx(45 * DEG)
        assert extra.kind == kind and extra.value_rad == approx(value_deg * DEG)


def test_simplifications():
    s = {n: load_scenario(n) for n in ("case3", "s1", "s2", "s3", "s4", "s5", "s6")}
    assert s["s1"].model.simplifications == ("s1_drop_ver_dot",)
    assert s["s2"].model.simplifications == ("s1_drop_ver_dot", "s2_drop_transport_ver")
    assert s["s3"].model.simplifications == ("s1_drop_ver_dot", "s2_drop_transport_ver")
    assert s["s3"].model.gravity == "constant"
    assert s["s3"].model.g_constant_ft_s2 == approx(31.2643)
    assert s["s4"].model.rotation is False
    assert s["s4"].model.omega_rad_s == 0.0
    assert s["s4"].model.simplifications == ()
    assert s["s5"].model.simplifications == ("s5_omega_e_equals_omega",)
    assert s["s6"].model.simplifications == ("s6_omega_bes_equals_omega",)
    for n in ("s5", "s6"):
        assert s[n].model.formulation == "report_12state"
    for n in ("s1", "s2", "s3", "s4"):
        assert s[n].model.formulation == "production"
    for n, sc in s.items():
        assert sc.commands == s["case3"].commands, n
        assert sc.initial == s["case3"].initial, n
        assert sc.stop.time_s is None


# --------------------------------------------------------------------------------------------
# --set overrides and resolved documents


def test_overrides_change_values():
    s = load_scenario(
        "case3",
        [
            'initial.altitude="250000 ft"',
            "initial.alpha=16 deg",            # not TOML: taken as the raw string
            "model.rotation=false",
            "controller.zeta=0.5",
            "stop.time=600 s",
            "model.simplifications=['s1_drop_ver_dot']",
            "commands[0].value=30 deg",
            "model.wind.kind=constant",
            'model.wind.constant_ned=["0 ft/s", "20 ft/s", "0 ft/s"]',
            "integration.dt = 0.005 s",
        ],
    )
    assert s.initial.altitude_ft == approx(250_000.0)
    assert s.initial.alpha_rad == approx(16 * DEG)
    assert s.model.rotation is False
    assert s.controller.zeta == 0.5
    assert s.stop.time_s == 600.0
    assert s.model.simplifications == ("s1_drop_ver_dot",)
    assert s.commands[0].value_rad == approx(30 * DEG)
    assert s.model.wind.kind == "constant"
    assert s.model.wind.constant_ned_ft_s == (0.0, 20.0, 0.0)
    assert s.integration.dt_s == 0.005


@pytest.mark.parametrize(
    "override, key, phrase",
    [
        ("initial.altitud=3 ft", "initial.altitud", 'unknown key "altitud"'),
        ("nosuchtable.x=1", "nosuchtable.x", 'unknown key "nosuchtable"'),
        ("model.wind.speed=3", "model.wind.speed", "unknown key"),
        ("commands[5].value=3 deg", "commands[5].value", "no such command"),
        ("commands[0].valu=3 deg", "commands[0].valu", "unknown key"),
        ("scenario.extends=case1", "scenario.extends", "cannot be changed"),
        ("initial.altitude.x=1", "initial.altitude.x", "not a table"),
    ],
)
def test_unknown_override_keys_fail(override, key, phrase):
    with pytest.raises(ScenarioError) as info:
        load_scenario("case3", [override])
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(str(resolve_scenario_path("case3")) + ": ")
    assert f": {key}: " in msg
    assert phrase in msg


def test_override_without_equals_fails():
    with pytest.raises(ScenarioError, match="KEY=VALUE"):
        load_scenario("case3", ["initial.altitude"])


def test_bad_override_value_is_reported_as_from_set():
    with pytest.raises(ScenarioError) as info:
        load_scenario("case3", ["initial.altitude=250000"])
    msg = str(info.value)
    assert ": initial.altitude: " in msg
    assert "bare number" in msg and "(from --set)" in msg


def test_resolved_document_round_trips_through_msgpack():
    for name in EXPECTED_NAMES:
        overrides = ["controller.zeta=0.6"]
        doc = resolved_document(name, overrides)
        assert "extends" not in doc["scenario"]
        assert "replace_commands" not in doc["scenario"]
        packed = msgpack.unpackb(msgpack.packb(doc), raw=False)
        rebuilt = scenario_from_dict(packed, "session.msgpack")
        assert rebuilt.source_path == "session.msgpack"
        assert without_source(rebuilt) == without_source(load_scenario(name, overrides))


def test_scenario_from_dict_reports_errors_under_its_origin():
    doc = resolved_document("case3")
    doc["initial"]["altitude"] = "high"
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(doc, "golden.msgpack")
    assert str(info.value) == (
        'golden.msgpack: initial.altitude: expected a quantity in ft, m, km or nmi '
        '(e.g. "300000 ft"), got "high"'
    )


def test_unknown_scenario_name_lists_names():
    with pytest.raises(ScenarioError) as info:
        load_scenario("case9")
    msg = str(info.value)
    assert msg.startswith("case9: ")
    assert "unknown scenario name" in msg
    assert "case1" in msg and "case3" in msg
    assert "\n" not in msg


def test_missing_path():
    with pytest.raises(ScenarioError, match="no such scenario file"):
        load_scenario("does/not/exist.toml")


# --------------------------------------------------------------------------------------------
# Bad files

BASE = """\
[scenario]
name = "bad"

[model]
formulation = "production"
rotation = true

[controller]
wn = "0.3 rad/s"
zeta = 0.7

[initial]
altitude = "300000 ft"
speed = "24000 ft/s"
flight_path_angle = "-1 deg"
latitude = "30 deg"
heading = "120 deg"
alpha = "15 deg"

[stop]
altitude_below = "100000 ft"

[integration]
dt = "0.01 s"
frame_rate = "100 Hz"

[[commands]]
at = "185 s"
kind = "bank"
value = "45 deg"
"""


def edit(old: str, new: str) -> str:
    assert old in BASE, old
    return BASE.replace(old, new, 1)


def cmd(body: str) -> str:
    return BASE + "\n[[commands]]\n" + body + "\n"


BAD_FILES = [
    # (id, text, key path, phrase)
    ("unknown-top-key", BASE + "\n[extra]\nfoo = 1\n", "extra", 'unknown key "extra"'),
    ("unknown-nested-key", edit('alpha = "15 deg"', 'alpha = "15 deg"\naltitud = "1 ft"'),
     "initial.altitud", 'did you mean "altitude"'),
    ("unknown-wind-key", BASE + '\n[model.wind]\nkind = "none"\nspeed = "3 ft/s"\n',
     "model.wind.speed", "unknown key"),
    ("wrong-type-number", edit("zeta = 0.7", 'zeta = "0.7"'), "controller.zeta",
     "expected a number"),
    ("wrong-type-bool", edit("rotation = true", 'rotation = "yes"'), "model.rotation",
     "expected true or false"),
    ("wrong-type-table", "controller = 3\n" + edit('[controller]\nwn = "0.3 rad/s"\nzeta = 0.7\n',
                                                  ""),
     "controller", "expected a table"),
    ("bare-number", edit('altitude = "300000 ft"', "altitude = 300000"), "initial.altitude",
     "bare number"),
    ("table-quantity", edit('altitude = "300000 ft"', 'altitude = { value = 300000, unit = "ft" }'),
     "initial.altitude", 'write a string like "300000 ft"'),
    ("wrong-dimension", edit('alpha = "15 deg"', 'alpha = "15 s"'), "initial.alpha",
     "s is a unit of time, not of angle"),
    ("unknown-unit", edit('altitude = "300000 ft"', 'altitude = "300000 furlong"'),
     "initial.altitude", 'unknown unit "furlong"'),
    ("missing-required", edit('latitude = "30 deg"\n', ""), "initial.latitude",
     "missing required key"),
    ("missing-scenario-name", edit('name = "bad"', 'title = "x"'), "scenario.name",
     "missing required key"),
    ("alpha-range", edit('alpha = "15 deg"', 'alpha = "60 deg"'), "initial.alpha",
     "between -10 and 50 deg"),
    ("latitude-range", edit('latitude = "30 deg"', 'latitude = "91 deg"'), "initial.latitude",
     "between -90 and 90 deg"),
    ("dt-range", edit('dt = "0.01 s"', 'dt = "20 s"'), "integration.dt",
     "between 0.0001 and 10 s"),
    ("wn-range", edit('wn = "0.3 rad/s"', 'wn = "0 rad/s"'), "controller.wn",
     "greater than 0 rad/s and at most 20 rad/s"),
    ("nan-quantity", edit('altitude = "300000 ft"', 'altitude = "nan ft"'), "initial.altitude",
     "not a finite number"),
    ("nan-number", edit("zeta = 0.7", "zeta = nan"), "controller.zeta",
     "expected a finite number"),
    ("toml-syntax", edit('altitude = "300000 ft"', 'altitude = "300000 ft'), "line 13, column 22",
     "invalid TOML"),
    ("steps-per-frame", edit('frame_rate = "100 Hz"', 'frame_rate = "30 Hz"'),
     "integration.frame_rate", "3.333333333 steps per frame"),
    ("fine-window-incomplete", edit('dt = "0.01 s"', 'dt = "5 s"\nfine_dt = "1 s"'),
     "integration.fine_from", "missing required key"),
    ("both-at-and-event", cmd('at = "10 s"\nat_event = "first_altitude_minimum"\nkind = "mode"\n'
                              'mode = "gamma_hold"'),
     "commands[1]", "both at and at_event"),
    ("neither-at-nor-event", cmd('kind = "abort"'), "commands[1]", "exactly one of at"),
    ("unknown-event", cmd('at_event = "apogee"\nkind = "abort"'), "commands[1].at_event",
     'expected one of "first_altitude_minimum"'),
    ("unknown-command-kind", cmd('at = "10 s"\nkind = "yaw"\nvalue = "1 deg"'),
     "commands[1].kind", 'expected one of "alpha", "beta", "bank", "mode" or "abort"'),
    ("unknown-command-key", cmd('at = "10 s"\nkind = "alpha"\nvalue = "1 deg"\nvalu = 3'),
     "commands[1].valu", "unknown key"),
    ("command-without-value", cmd('at = "10 s"\nkind = "alpha"'), "commands[1].value",
     "missing required key"),
    ("command-value-range", cmd('at = "10 s"\nkind = "beta"\nvalue = "25 deg"'),
     "commands[1].value", "between -20 and 20 deg"),
    ("command-step-range", cmd('at = "10 s"\nkind = "alpha"\nop = "step"\nvalue = "61 deg"'),
     "commands[1].value", "an alpha step of at most 60 deg in magnitude"),
    ("ramp-without-rate", cmd('at = "10 s"\nkind = "bank"\nop = "ramp"\nvalue = "30 deg"'),
     "commands[1].rate", "missing required key"),
    ("ramp-rate-range", cmd('at = "10 s"\nkind = "bank"\nop = "ramp"\nvalue = "30 deg"\n'
                            'rate = "25 deg/s"'),
     "commands[1].rate", "greater than 0 deg/s and at most 20 deg/s"),
    ("rate-without-ramp", cmd('at = "10 s"\nkind = "bank"\nvalue = "30 deg"\nrate = "5 deg/s"'),
     "commands[1].rate", 'applies to op = "ramp" only'),
    ("mode-without-mode", cmd('at = "10 s"\nkind = "mode"'), "commands[1].mode",
     "missing required key"),
    ("unknown-mode", cmd('at = "10 s"\nkind = "mode"\nmode = "autopilot"'), "commands[1].mode",
     'expected one of "manual" or "gamma_hold"'),
    ("negative-command-time", cmd('at = "-1 s"\nkind = "abort"'), "commands[1].at",
     "a command time of at least 0 s"),
    ("unknown-vehicle", BASE + '\n[vehicle]\nname = "x15"\n', "vehicle.name",
     "shipped vehicle"),
    ("body-rates-length", edit('alpha = "15 deg"', 'alpha = "15 deg"\nbody_rates = ["0 deg/s"]'),
     "initial.body_rates", "array of 3 values"),
    ("body-rate-range", edit('alpha = "15 deg"',
                             'alpha = "15 deg"\nbody_rates = ["0 deg/s", "400 deg/s", "0 deg/s"]'),
     "initial.body_rates[1]", "at most 360 deg/s in magnitude"),
    ("report-only-simplification", edit("rotation = true",
                                        'rotation = true\nsimplifications = ["s5_omega_e_equals_omega"]'),
     "model.simplifications[0]", 'formulation = "report_12state"'),
    ("unknown-simplification", edit("rotation = true", 'rotation = true\nsimplifications = ["s3"]'),
     "model.simplifications[0]", "expected one of"),
    ("wind-profile-order", BASE + '\n[model.wind]\nkind = "profile"\nprofile = [\n'
     '  { altitude = "100 ft", north = "0 ft/s", east = "1 ft/s", down = "0 ft/s" },\n'
     '  { altitude = "50 ft", north = "0 ft/s", east = "1 ft/s", down = "0 ft/s" },\n]\n',
     "model.wind.profile[1].altitude", "ascending"),
    ("replace-commands-alone", edit('name = "bad"', 'name = "bad"\nreplace_commands = true'),
     "scenario.replace_commands", "only meaningful together with extends"),
    ("unknown-extends-target", edit('name = "bad"', 'name = "bad"\nextends = "nosuchcase"'),
     "scenario.extends", "unknown scenario name"),
    ("missing-extends-file", edit('name = "bad"', 'name = "bad"\nextends = "gone.toml"'),
     "scenario.extends", "no such scenario file"),
]


@pytest.mark.parametrize("text, key, phrase", [c[1:] for c in BAD_FILES],
                         ids=[c[0] for c in BAD_FILES])
def test_bad_file(tmp_path, text, key, phrase):
    path = tmp_path / "x.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(str(path))
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(f"{path}: {key}: "), msg
    assert phrase in msg, msg


def test_base_file_is_valid(tmp_path):
    path = tmp_path / "x.toml"
    path.write_text(BASE)
    s = load_scenario(str(path))
    assert s.name == "bad"
    assert s.source_text == BASE
    assert s.source_path == str(path)


def test_error_message_format_exactly(tmp_path):
    path = tmp_path / "x.toml"
    path.write_text(edit('altitude = "300000 ft"', 'altitude = "high"'))
    with pytest.raises(ScenarioError) as info:
        load_scenario(str(path))
    assert str(info.value) == (
        f'{path}: initial.altitude: expected a quantity in ft, m, km or nmi (e.g. "300000 ft"), '
        'got "high"'
    )


def test_extends_cycle(tmp_path):
    (tmp_path / "a.toml").write_text('[scenario]\nname = "a"\nextends = "b.toml"\n')
    (tmp_path / "b.toml").write_text('[scenario]\nname = "b"\nextends = "a.toml"\n')
    with pytest.raises(ScenarioError) as info:
        load_scenario(str(tmp_path / "a.toml"))
    msg = str(info.value)
    assert msg.startswith(f"{tmp_path / 'b.toml'}: scenario.extends: "), msg
    assert "extends cycle" in msg
    assert "a.toml -> " in msg and "\n" not in msg


def test_self_extends_is_a_cycle(tmp_path):
    (tmp_path / "a.toml").write_text('[scenario]\nname = "a"\nextends = "a.toml"\n')
    with pytest.raises(ScenarioError, match="extends cycle"):
        load_scenario(str(tmp_path / "a.toml"))


def test_extends_merges_and_names_the_file_with_the_problem(tmp_path):
    parent = tmp_path / "parent.toml"
    parent.write_text(BASE)
    child = tmp_path / "child.toml"
    child.write_text(
        '[scenario]\nname = "child"\nextends = "parent.toml"\n\n[initial]\nlatitude = "10 deg"\n'
        '\n[[commands]]\nat = "200 s"\nkind = "alpha"\nvalue = "20 deg"\n'
    )
    s = load_scenario(str(child))
    assert s.name == "child"
    assert s.initial.latitude_rad == approx(10 * DEG)
    assert s.initial.heading_rad == approx(120 * DEG)
    assert [c.kind for c in s.commands] == ["bank", "alpha"]
    assert s.source_text == child.read_text()

    # A bad value inherited from the parent is reported in the parent, at its own index.
    parent.write_text(edit('value = "45 deg"', 'value = "450 deg"'))
    with pytest.raises(ScenarioError) as info:
        load_scenario(str(child))
    assert str(info.value).startswith(f"{parent}: commands[0].value: ")
    # A bad command in the child is named by its index in the child.
    parent.write_text(BASE)
    child.write_text(child.read_text().replace('"20 deg"', '"99 deg"'))
    with pytest.raises(ScenarioError) as info:
        load_scenario(str(child))
    assert str(info.value).startswith(f"{child}: commands[0].value: ")


def test_replace_commands(tmp_path):
    (tmp_path / "parent.toml").write_text(BASE)
    child = tmp_path / "child.toml"
    child.write_text(
        '[scenario]\nname = "child"\nextends = "parent.toml"\nreplace_commands = true\n'
        '\n[[commands]]\nat = "185 s"\nkind = "bank"\nvalue = "46 deg"\n'
    )
    (bank,) = load_scenario(str(child)).commands
    assert bank.value_rad == approx(46 * DEG)


def test_extends_shipped_name_from_a_user_file(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text('[scenario]\nname = "mine"\nextends = "case3"\n\n[stop]\ntime = "300 s"\n')
    s = load_scenario(str(path))
    base = load_scenario("case3")
    assert s.stop.time_s == 300.0
    assert s.commands == base.commands
    assert s.title == base.title


def test_report_formulation_skips_the_steps_per_frame_check(tmp_path):
    path = tmp_path / "x.toml"
    path.write_text(edit('frame_rate = "100 Hz"', 'frame_rate = "30 Hz"')
                    .replace('formulation = "production"', 'formulation = "report_12state"'))
    assert load_scenario(str(path)).integration.frame_rate_hz == 30.0


def test_fine_grid_is_accepted(tmp_path):
    path = tmp_path / "x.toml"
    path.write_text(edit('dt = "0.01 s"',
                         'dt = "5 s"\nfine_dt = "1 s"\nfine_from = "185 s"\nfine_to = "206 s"'))
    i = load_scenario(str(path)).integration
    assert (i.dt_s, i.fine_dt_s, i.fine_from_s, i.fine_to_s) == (5.0, 1.0, 185.0, 206.0)


def test_steps_per_frame_may_be_several(tmp_path):
    path = tmp_path / "x.toml"
    path.write_text(edit('dt = "0.01 s"', 'dt = "0.001 s"'))
    assert load_scenario(str(path)).integration.dt_s == 0.001


def test_vehicle_overrides(tmp_path):
    path = tmp_path / "x.toml"
    path.write_text(BASE + '\n[vehicle]\nname = "navtradevcen_glider"\nwing_loading = "30 psf"\n'
                           'gx = -0.5\nnose_radius = "1 ft"\n')
    v = load_scenario(str(path)).vehicle
    assert v.wing_loading_psf == 30.0 and v.gx == -0.5 and v.nose_radius_ft == 1.0
    assert v.gy == 0.94
    assert v.weight_lb / v.ref_area_ft2 == approx(30.0)


def test_event_and_mode_commands(tmp_path):
    path = tmp_path / "x.toml"
    path.write_text(cmd('at_event = "first_altitude_minimum"\nkind = "mode"\nmode = "gamma_hold"')
                    + '\n[[commands]]\nat = "1 min"\nkind = "alpha"\nop = "ramp"\n'
                      'value = "20 deg"\nrate = "2 deg/s"\n')
    _, mode, ramp = load_scenario(str(path)).commands
    assert (mode.kind, mode.mode, mode.at_event, mode.at_sim_time_s) == (
        "mode", "gamma_hold", "first_altitude_minimum", None)
    assert (ramp.op, ramp.at_sim_time_s) == ("ramp", 60.0)
    assert ramp.rate_rad_s == approx(2 * DEG)


# --------------------------------------------------------------------------------------------
# Quantities


@pytest.mark.parametrize(
    "text, dimension, expected",
    [
        ("300000 ft", "length", 300000.0),
        ("300000ft", "length", 300000.0),
        ("  1 nmi ", "length", 1852 / 0.3048),
        ("0.3048 m", "length", 1.0),
        ("1 km", "length", 1000 / 0.3048),
        ("1 kt", "speed", 1852 / 3600 / 0.3048),
        ("0.3048 m/s", "speed", 1.0),
        ("9.80665 m/s^2", "acceleration", 9.80665 / 0.3048),
        ("7.292e-5 rad/s", "angular_rate", 7.292e-5),
        ("180 deg", "angle", math.pi),
        ("-1.5E1 deg", "angle", -15 * DEG),
        ("1 min", "time", 60.0),
        ("100 Hz", "frequency", 100.0),
        ("47.88025898033584 Pa", "pressure", 1.0),
        ("23.6 psf", "pressure", 23.6),
        ("1 lbf/ft^2", "pressure", 1.0),
        ("14.59390293720636 kg", "mass", 1.0),
        ("1 kg*m^2", "moment_of_inertia", 1 / (14.59390293720636 * 0.3048**2)),
        ("1 m^2", "area", 1 / 0.3048**2),
        ("1 m^3/s^2", "gravitational_parameter", 1 / 0.3048**3),
        ("200 BTU/ft^2/s", "heat_flux", 200.0),
    ],
)
def test_parse_quantity(text, dimension, expected):
    assert parse_quantity(text, dimension) == pytest.approx(expected, rel=1e-14)


@pytest.mark.parametrize(
    "value, dimension, phrase",
    [
        ("high", "length", 'expected a quantity in ft, m, km or nmi (e.g. "300000 ft"), '
                           'got "high"'),
        (300000, "length", "bare number"),
        (1.5, "angle", "bare number"),
        (True, "angle", "got true"),
        ({"value": 1, "unit": "ft"}, "length", 'write a string like "300000 ft"'),
        ("15 s", "angle", "s is a unit of time, not of angle"),
        ("nan ft", "length", "not a finite number"),
        ("inf deg", "angle", "not a finite number"),
        ("1e400 ft", "length", "not a finite number"),
        ("12", "time", "no unit"),
        ("100 hz", "frequency", 'did you mean "Hz"'),
        ("3 furlong", "length", 'unknown unit "furlong"'),
    ],
)
def test_parse_quantity_errors(value, dimension, phrase):
    with pytest.raises(QuantityError) as info:
        parse_quantity(value, dimension)
    assert phrase in str(info.value)


ALL_UNITS = sorted({u for units in UNITS.values() for u in units})
_numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-10**400, max_value=10**400),
    st.text(alphabet="0123456789.eE+-", max_size=12),
)
_values = st.one_of(
    st.text(),
    st.integers(),
    st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(),
    st.none(),
    st.lists(st.integers(), max_size=3),
    st.dictionaries(st.text(max_size=5), st.one_of(st.integers(), st.text(max_size=5)),
                    max_size=3),
    st.builds(lambda n, sep, u: f"{n}{sep}{u}", _numbers, st.sampled_from(["", " ", "  ", "\t"]),
              st.one_of(st.sampled_from(ALL_UNITS), st.text(max_size=8))),
)


@settings(max_examples=500, deadline=None)
@given(value=_values, dimension=st.sampled_from(sorted(UNITS)))
def test_parse_quantity_raises_only_quantity_error(value, dimension):
    try:
        result = parse_quantity(value, dimension)
    except QuantityError as exc:
        msg = str(exc)
        assert msg.startswith("expected a quantity in ")
        assert "\n" not in msg and "\r" not in msg
    else:
        assert isinstance(result, float)
        assert math.isfinite(result)
