"""The mission scenario file (docs/scenario-format.md, "Missions"): a strict loader.

A mission is `[scenario] kind = "mission"`, one `[planet]` for every glider phase, the step,
the safety-net time, and `[[phases]]` in order. Each phase names its core (`boost` or
`glider`) and the event that ends it (`end = { event = ... }`). A bad file raises
MissionScenarioError with one line naming the file, the key and what is wrong.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass

from sim_server.scenario.model import STANDARD_GRAVITY_FT_S2 as STANDARD_G_FT_S2  # 1 g
from sim_server.schema import BURN_DIRECTIONS, BURN_MAX_ACCEL_G, BURN_MAX_DELTA_V_FT_S, MISSION_EVENT_NAMES
from sim_server.suggest import did_you_mean
from sim_server.units import parse_quantity

# the events that can end a phase, per core
BOOST_END_EVENTS = ("orbit_achieved",)
GLIDER_END_EVENTS = ("time", "burn_end", "entry_interface", "altitude_below")
GLIDER_ATMOSPHERES = ("vacuum", "us76", "navtradevcen_1962")
# the glider phases' planet (docs/model/missions.md 1): the modern one (sim_server.planet.planets),
# or the interim sphere of Martinsen's equatorial radius, GM and earth rate
PLANET_NAMES = ("wgs84_j2", "martinsen_sphere")

_TABLES = {
    "scenario": {"name", "title", "description", "kind"},
    "planet": {"name"},
    "integration": {"dt"},
    "stop": {"max_time"},
    "target": {"name", "latitude", "longitude"},
    "phases": None,
    "commands": None,
}
_PHASE_KEYS = {"name", "core", "scenario", "end", "atmosphere", "burn"}
_END_KEYS = {"event", "at", "altitude"}
_BURN_KEYS = {"delta_v", "acceleration", "direction"}
_COMMAND_KEYS = {"at", "at_event", "kind", "op", "value", "rate", "mode"}
# events a command may wait for (`at_event`), as the mission core raises them
COMMAND_EVENTS = MISSION_EVENT_NAMES


class MissionScenarioError(ValueError):
    pass


@dataclass(frozen=True)
class Burn:
    delta_v_ft_s: float
    accel_ft_s2: float
    direction: str                       # retrograde | body_axis


@dataclass(frozen=True)
class Phase:
    name: str
    core: str                            # boost | glider
    end_event: str
    scenario: str = ""                   # boost: the boost scenario it flies
    end_time_s: float | None = None      # end = time
    end_alt_ft: float | None = None      # end = entry_interface / altitude_below
    atmosphere: str = "vacuum"           # glider phases
    burn: Burn | None = None


@dataclass(frozen=True)
class Planet:
    name: str = "wgs84_j2"
    atmosphere: str = "us76"


@dataclass(frozen=True)
class MissionScenario:
    name: str
    title: str
    description: str
    planet: Planet
    dt_s: float
    max_time_s: float
    phases: tuple
    commands: tuple = ()                 # sim_server.scenario.model.ScheduledCommand
    source_text: str = ""
    source_path: str = ""
    doc: dict | None = None
    # the landing target of the de-orbit planner (geodetic lat, lon rad; the panel's map)
    target: tuple | None = None
    target_name: str = ""

    @property
    def frame_rate_hz(self) -> float:
        return 1.0 / self.dt_s


def is_mission_document(doc) -> bool:
    return isinstance(doc, dict) and doc.get("scenario", {}).get("kind") == "mission"


def load(name_or_path, overrides=()) -> MissionScenario:
    """A mission by shipped name (`mission01`) or path; `overrides`: `--set KEY=VALUE`."""
    from sim_server.scenario.loader import ScenarioError, resolve_scenario_path
    from sim_server.scenario.set_items import apply_set_items

    try:
        path = resolve_scenario_path(name_or_path)
    except ScenarioError as e:
        raise MissionScenarioError(str(e)) from None
    text = path.read_text()
    try:
        doc = apply_set_items(tomllib.loads(text), overrides)
    except tomllib.TOMLDecodeError as e:
        raise MissionScenarioError(f"{name_or_path}: {e}") from None
    except ValueError as e:
        raise MissionScenarioError(f"{name_or_path}: {e}") from None
    return from_dict(doc, str(name_or_path), source_text=text, source_path=str(path))


def from_dict(doc: dict, origin: str, source_text: str = "", source_path: str = "") -> MissionScenario:
    def fail(msg):
        raise MissionScenarioError(f"{origin}: {msg}")

    def keys_ok(table: dict, allowed: set, where: str):
        for k in table:
            if k not in allowed:
                fail(f"unknown key {where}.{k}{did_you_mean(k, allowed)} (known keys: "
                     f"{', '.join(sorted(allowed))})")

    def qty(v, dim, where):
        try:
            return parse_quantity(v, dim)
        except ValueError as e:
            fail(f"{where}: {e}")

    def choice(v, choices, where):
        if v not in choices:
            fail(f"{where}: expected one of {', '.join(choices)}, got {v!r}"
                 f"{did_you_mean(str(v), choices)}")
        return v

    for t, table in doc.items():
        if t not in _TABLES:
            fail(f"unknown table [{t}]{did_you_mean(t, _TABLES)} (known tables: "
                 f"{', '.join(_TABLES)})")
        if t not in ("phases", "commands"):
            if not isinstance(table, dict):
                fail(f"{t}: expected a table")
            keys_ok(table, _TABLES[t], t)
    s = doc.get("scenario", {})
    if s.get("kind") != "mission":
        fail('scenario.kind: expected "mission"')
    name = s.get("name")
    if not isinstance(name, str) or not name:
        fail("scenario.name: expected a name")
    p = doc.get("planet", {})
    pname = choice(p.get("name", "wgs84_j2"), PLANET_NAMES, "planet.name")
    planet = Planet(pname, "us76")
    dt = qty(doc.get("integration", {}).get("dt", "0.01 s"), "time", "integration.dt")
    if not 1e-4 <= dt <= 0.1:
        fail(f"integration.dt: expected 0.0001 .. 0.1 s, got {dt:g} s")
    max_time = qty(doc.get("stop", {}).get("max_time", "20000 s"), "time", "stop.max_time")
    if max_time <= 0.0:
        fail("stop.max_time: expected a positive time")

    raw = doc.get("phases")
    if not isinstance(raw, list) or not raw:
        fail("phases: expected one or more [[phases]] tables")
    phases, names = [], set()
    for i, ph in enumerate(raw):
        where = f"phases[{i}]"
        if not isinstance(ph, dict):
            fail(f"{where}: expected a table")
        keys_ok(ph, _PHASE_KEYS, where)
        pname = ph.get("name")
        if not isinstance(pname, str) or not pname:
            fail(f"{where}.name: expected a name")
        if pname in names:
            fail(f"{where}.name: {pname!r} names two phases")
        names.add(pname)
        core = choice(ph.get("core"), ("boost", "glider"), f"{where}.core")
        end = ph.get("end")
        if not isinstance(end, dict) or "event" not in end:
            fail(f"{where}.end: expected {{ event = ... }} (the event that ends the phase)")
        keys_ok(end, _END_KEYS, f"{where}.end")
        if core == "boost":
            if i != 0:
                fail(f"{where}.core: a boost phase must be the first (the mission starts on "
                     "the pad)")
            for k in ("atmosphere", "burn"):
                if k in ph:
                    fail(f"{where}.{k}: a boost phase flies its own scenario's model")
            scn = ph.get("scenario")
            if not isinstance(scn, str) or not scn:
                fail(f"{where}.scenario: expected a boost scenario name (e.g. \"boost01\")")
            ev = choice(end["event"], BOOST_END_EVENTS, f"{where}.end.event")
            for k in ("at", "altitude"):
                if k in end:
                    fail(f"{where}.end.{k}: {ev} takes no {k}")
            phases.append(Phase(pname, core, ev, scenario=scn))
            continue
        if i == 0:
            fail(f"{where}.core: the first phase must be a boost (the mission starts on the pad)")
        if "scenario" in ph:
            fail(f"{where}.scenario: a glider phase continues the previous phase's state")
        ev = choice(end["event"], GLIDER_END_EVENTS, f"{where}.end.event")
        atm = choice(ph.get("atmosphere", "vacuum"), GLIDER_ATMOSPHERES, f"{where}.atmosphere")
        if atm != "vacuum" and atm != planet.atmosphere:
            fail(f"{where}.atmosphere: {atm!r}: one planet for the whole mission "
                 f"(planet {planet.name}'s atmosphere is {planet.atmosphere!r}; a phase is "
                 "that or vacuum)")
        burn = None
        if "burn" in ph:
            b = ph["burn"]
            if not isinstance(b, dict):
                fail(f"{where}.burn: expected {{ delta_v = ..., acceleration = ..., "
                     "direction = ... }")
            keys_ok(b, _BURN_KEYS, f"{where}.burn")
            for k in _BURN_KEYS:
                if k not in b:
                    fail(f"{where}.burn.{k}: missing")
            dv = qty(b["delta_v"], "speed", f"{where}.burn.delta_v")
            acc = qty(b["acceleration"], "acceleration", f"{where}.burn.acceleration")
            if not 0.0 < acc <= BURN_MAX_ACCEL_G * STANDARD_G_FT_S2:
                fail(f"{where}.burn.acceleration: expected 0 < acceleration <= "
                     f"{BURN_MAX_ACCEL_G:g} g")
            if not 0.0 < dv <= BURN_MAX_DELTA_V_FT_S:
                fail(f"{where}.burn.delta_v: expected 0 < delta-V <= "
                     f"{BURN_MAX_DELTA_V_FT_S:g} ft/s")
            burn = Burn(dv, acc, choice(b["direction"], BURN_DIRECTIONS,
                                        f"{where}.burn.direction"))
        t_end = alt_end = None
        if ev == "time":
            if "at" not in end:
                fail(f"{where}.end.at: missing (the sim time that ends the phase)")
            t_end = qty(end["at"], "time", f"{where}.end.at")
        elif "at" in end:
            fail(f"{where}.end.at: {ev} takes no time")
        if ev in ("entry_interface", "altitude_below"):
            default = "400000 ft" if ev == "entry_interface" else "100000 ft"
            alt_end = qty(end.get("altitude", default), "length", f"{where}.end.altitude")
            if alt_end <= 0.0:
                fail(f"{where}.end.altitude: expected a positive altitude")
        elif "altitude" in end:
            fail(f"{where}.end.altitude: {ev} takes no altitude")
        if ev == "altitude_below" and i != len(raw) - 1:
            fail(f"{where}.end.event: altitude_below ends the mission: only the last phase")
        phases.append(Phase(pname, core, ev, end_time_s=t_end, end_alt_ft=alt_end,
                            atmosphere=atm, burn=burn))
    if phases[-1].end_event != "altitude_below":
        fail(f"phases[{len(phases) - 1}].end.event: the last phase ends the mission at an "
             "altitude (altitude_below; the glider has no aerodynamic data below 100,000 ft)")
    if len(phases) < 2:
        fail("phases: a mission has a boost and at least one glider phase")
    prev_t = 0.0
    for i, ph in enumerate(phases):
        if ph.end_time_s is not None:
            if ph.end_time_s <= prev_t:
                fail(f"phases[{i}].end.at: {ph.end_time_s:g} s is not after the previous "
                     f"timed end ({prev_t:g} s)")
            prev_t = ph.end_time_s
    commands = _commands(doc.get("commands", []), max_time, fail, qty, choice, keys_ok)
    target, target_name = None, ""
    if "target" in doc:
        tg = doc["target"]
        if "latitude" not in tg or "longitude" not in tg:
            fail("target: expected latitude and longitude")
        lat, lon = qty(tg["latitude"], "angle", "target.latitude"), qty(tg["longitude"], "angle",
                                                                        "target.longitude")
        if not abs(lat) <= 0.5 * math.pi or not abs(lon) <= 2.0 * math.pi:
            fail("target: expected a latitude within +-90 deg and a longitude within +-360 deg")
        target, target_name = (lat, lon), str(tg.get("name", ""))
    return MissionScenario(name, s.get("title", ""), s.get("description", ""), planet, dt,
                           max_time, tuple(phases), commands, source_text, source_path, doc,
                           target, target_name)


def _commands(raw, max_time, fail, qty, choice, keys_ok) -> tuple:
    """[[commands]]: kind, op, value / rate / mode, and `at` (a sim time) or `at_event`."""
    import math

    from sim_server.commands import MAX_RATE_RAD_S, RANGES_RAD
    from sim_server.scenario.model import ScheduledCommand
    from sim_server.schema import BOOST_GUIDANCE_MODES, GUIDANCE_MODES, SCENARIO_COMMAND_KINDS

    if not isinstance(raw, list):
        fail("commands: expected [[commands]] tables")
    out = []
    for i, c in enumerate(raw):
        where = f"commands[{i}]"
        if not isinstance(c, dict):
            fail(f"{where}: expected a table")
        keys_ok(c, _COMMAND_KEYS, where)
        if ("at" in c) == ("at_event" in c):
            fail(f"{where}: expected exactly one of at (a sim time) and at_event")
        t = ev = None
        if "at" in c:
            t = qty(c["at"], "time", f"{where}.at")
            if not 0.0 <= t <= max_time:
                fail(f"{where}.at: expected 0 .. stop.max_time")
        else:
            ev = choice(c["at_event"], COMMAND_EVENTS, f"{where}.at_event")
        kind = choice(c.get("kind"), SCENARIO_COMMAND_KINDS, f"{where}.kind")
        op, value, rate, mode = "set", 0.0, 0.0, ""
        if kind == "mode":
            modes = tuple(dict.fromkeys(GUIDANCE_MODES + BOOST_GUIDANCE_MODES))
            mode = choice(c.get("mode"), modes, f"{where}.mode")
        elif kind != "abort":
            op = choice(c.get("op", "set"), ("set", "step", "ramp"), f"{where}.op")
            if "value" not in c:
                fail(f"{where}.value: missing")
            value = qty(c["value"], "angle", f"{where}.value")
            lo, hi = RANGES_RAD[kind]
            if op != "step" and not lo <= value <= hi:
                fail(f"{where}.value: {kind} must be within {math.degrees(lo):g} .. "
                     f"{math.degrees(hi):g} deg")
            if op == "ramp":
                if "rate" not in c:
                    fail(f"{where}.rate: missing (a ramp's rate)")
                rate = qty(c["rate"], "angular_rate", f"{where}.rate")
                if not 0.0 < rate <= MAX_RATE_RAD_S:
                    fail(f"{where}.rate: expected 0 < rate <= 20 deg/s")
        allowed = ({"mode"} if kind == "mode" else set() if kind == "abort" else
                   {"op", "value", "rate"} if op == "ramp" else {"op", "value"})
        for k in ("value", "rate", "mode", "op"):
            if k in c and k not in allowed:
                fail(f"{where}.{k}: a {kind} command takes no {k}"
                     + (" (only a ramp has a rate)" if k == "rate" else ""))
        out.append(ScheduledCommand(kind, op, value, rate, mode, at_sim_time_s=t, at_event=ev,
                                    origin="scenario"))
    return tuple(out)
