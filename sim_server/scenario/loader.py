"""Scenario TOML files -> :class:`sim_server.scenario.model.Scenario`.

The format is docs/scenario-format.md. This module is the only place that reads what a user
wrote: it resolves shipped names, follows ``extends``, applies ``--set`` overrides, checks every
key, type, unit, range and finiteness, and converts each quantity to the internal unit of the
model field (via :mod:`sim_server.units`).

Every problem is a :class:`ScenarioError` whose ``str()`` is one line,
``<file>: <key.path>: <problem>``, e.g.::

    scenarios/x.toml: initial.altitude: expected a quantity in ft, m, km or nmi (e.g. "300000 ft"), got "high"
"""
from __future__ import annotations

import copy
import dataclasses
import difflib
import importlib.resources
import math
import os
import re
import tomllib
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from sim_server.scenario.model import (
    ATMOSPHERES,
    SCENARIO_COMMAND_KINDS,
    COMMAND_OPS,
    EVENT_NAMES,
    FORMULATIONS,
    GENERIC_GRAVITY_MODELS,
    GRAVITY_MODELS,
    GUIDANCE_MODES,
    INITIAL_FORMS,
    SHAPES,
    SIMPLIFICATIONS,
    VEHICLE_KINDS,
    WIND_MODELS,
    Controller,
    GenericVehicle,
    GliderVehicle,
    InitialState,
    Integration,
    ModelOptions,
    Scenario,
    ScheduledCommand,
    StopConditions,
    WindModel,
)
from sim_server.planet.planets import GLIDER_PLANETS, PLANETS
from sim_server.suggest import did_you_mean
from sim_server.units import UNITS, QuantityError, parse_quantity

__all__ = [
    "ScenarioError",
    "VEHICLES",
    "shipped_scenarios_dir",
    "shipped_scenario_names",
    "resolve_scenario_path",
    "load_scenario",
    "resolved_document",
    "scenario_from_dict",
]

# Shipped vehicles by name; a [vehicle] table names one and overrides some of its values.
VEHICLES: dict[str, GliderVehicle] = {
    "navtradevcen_glider": GliderVehicle(),
}

# Keys of [vehicle] by kind, and of [initial] by form (the other kind's/form's keys are errors).
_GLIDER_KEYS = ("kind", "name", "wing_loading", "gx", "gy", "gz", "nose_radius", "cx_scale",
                "cz_scale")
_GENERIC_KEYS = ("kind", "name", "mass", "ixx", "iyy", "izz", "ixy", "ixz", "iyz", "ref_area",
                 "span", "chord", "cd", "cx", "cy", "cz", "c_l", "c_m", "c_n", "clp", "clr",
                 "cmq", "cnp", "cnr", "rate_airspeed_floor", "damping_rates")
_REPORT_INITIAL_KEYS = ("form", "altitude", "speed", "speed_kind", "flight_path_angle",
                        "latitude", "longitude", "heading", "alpha", "beta", "bank", "body_rates",
                        "rates_frame")
_NESC_INITIAL_KEYS = ("form", "altitude", "latitude", "longitude", "velocity_ned", "roll",
                      "pitch", "yaw", "body_rates", "rates_frame")

SPEED_KINDS = ("inertial", "relative")
RATES_FRAMES = ("inertial", "earth")
# Simplifications only the report-compatible 12-state formulation expresses.
# the [model] keys a named planet sets itself (`planet = "..."`, docs/model/planet.md 1)
_PLANET_FIXES = ("shape", "radius", "rotation_rate", "gravity", "gm", "atmosphere")
_REPORT_ONLY_SIMPLIFICATIONS = ("s5_omega_e_equals_omega", "s6_omega_bes_equals_omega")

# Known keys, by table path ("" is the top level). Unknown keys are errors.
_TABLE_KEYS: dict[tuple[str, ...], tuple[str, ...]] = {
    (): ("scenario", "model", "vehicle", "controller", "initial", "commands", "stop",
         "integration"),
    ("scenario",): ("name", "title", "description", "extends", "replace_commands"),
    ("model",): ("formulation", "planet", "shape", "radius", "rotation", "rotation_rate",
                 "gravity", "g0", "g_constant", "gm", "atmosphere", "density_scale",
                 "omit_transport_vertical",
                 "simplifications", "wind"),
    ("model", "wind"): ("kind", "constant_ned", "profile"),
    ("vehicle",): _GLIDER_KEYS + tuple(k for k in _GENERIC_KEYS if k not in _GLIDER_KEYS),
    ("controller",): ("wn", "zeta"),
    ("initial",): _REPORT_INITIAL_KEYS + tuple(k for k in _NESC_INITIAL_KEYS
                                               if k not in _REPORT_INITIAL_KEYS),
    ("stop",): ("altitude_below", "time", "max_time"),
    ("integration",): ("dt", "frame_rate", "fine_dt", "fine_from", "fine_to"),
}
_COMMAND_KEYS = ("at", "at_event", "kind", "op", "value", "rate", "mode")
_PROFILE_KEYS = ("altitude", "north", "east", "down")
# Keys handled while following `extends`; they are not part of a resolved document.
_EXTENDS_KEYS = ("extends", "replace_commands")

# Command ranges (deg), docs/design.md 3.
_COMMAND_LIMITS_DEG = {"alpha": (-10.0, 50.0), "beta": (-20.0, 20.0), "bank": (-180.0, 180.0)}
_MAX_EXTENDS_DEPTH = 32
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
_MISSING = object()


# --------------------------------------------------------------------------------------------
# Errors


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


class ScenarioError(Exception):
    """A bad scenario: ``str()`` is the one-line ``<file>: <key.path>: <problem>``.

    ``key_path`` is empty for problems that belong to no key (an unreadable file, an unknown
    scenario name); the message is then ``<file>: <problem>``. For TOML syntax errors the
    middle part is ``line L, column C``.
    """

    def __init__(self, file: str, key_path: str, problem: str):
        super().__init__(file, key_path, problem)
        self.file = _one_line(str(file))
        self.key_path = _one_line(key_path)
        self.problem = _one_line(problem)

    @property
    def message(self) -> str:
        if self.key_path:
            return f"{self.file}: {self.key_path}: {self.problem}"
        return f"{self.file}: {self.problem}"

    def __str__(self) -> str:
        return self.message


def _fmt_path(parts: Sequence[str | int]) -> str:
    out = ""
    for p in parts:
        if isinstance(p, int):
            out += f"[{p}]"
        else:
            out += ("." if out else "") + p
    return out


def _table_name(parts: Sequence[str | int]) -> str:
    return f"[{_fmt_path(parts)}]" if parts else "the top level"


def _show(value: Any) -> str:
    """A TOML value as it appears in a message."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        text = value if len(value) <= 60 else value[:57] + "..."
        out = []
        for ch in text:
            if ch in '"\\':
                out.append("\\" + ch)
            elif ch.isprintable():
                out.append(ch)
            else:
                out.append(ch.encode("unicode_escape", "backslashreplace").decode("ascii"))
        return '"' + "".join(out) + '"'
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "an array"
    return f"a {type(value).__name__}"


def _fmt_limit(x: float) -> str:
    if float(x).is_integer():
        return f"{int(x):,}"
    return repr(x)


def _choices(choices: Sequence[str]) -> str:
    quoted = [f'"{c}"' for c in choices]
    if len(quoted) == 1:
        return quoted[0]
    return ", ".join(quoted[:-1]) + " or " + quoted[-1]


# --------------------------------------------------------------------------------------------
# Where each part of a merged document came from (for error messages)


class _Origin:
    def __init__(self, top_file: str):
        self.top = top_file
        self.leaf: dict[tuple, str] = {}          # key path -> file that set it
        self.overridden: set[tuple] = set()       # key paths set by --set
        self.commands: list[tuple[str, int]] = []  # merged index -> (file, index in that file)

    def copy(self) -> "_Origin":
        """A copy that changes apart (its keys, labels and pairs are immutable)."""
        o = _Origin(self.top)
        o.leaf, o.overridden, o.commands = dict(self.leaf), set(self.overridden), \
            list(self.commands)
        return o

    def record(self, path: tuple, label: str) -> None:
        n = len(path)
        for key in [k for k in self.leaf if k[:n] == path]:
            del self.leaf[key]
        self.leaf[path] = label

    def locate(self, path: tuple, missing: bool = False) -> tuple[str, str, str]:
        """(file, displayed key path, suffix for the problem)."""
        for n in range(len(path), 0, -1):
            if path[:n] in self.overridden:
                return self.top, _fmt_path(path), " (from --set)"
        if (len(path) >= 2 and path[0] == "commands" and isinstance(path[1], int)
                and path[1] < len(self.commands)):
            file, local = self.commands[path[1]]
            return file, _fmt_path(("commands", local) + tuple(path[2:])), ""
        if missing:
            return self.top, _fmt_path(path), ""
        for n in range(len(path), 0, -1):
            if path[:n] in self.leaf:
                return self.leaf[path[:n]], _fmt_path(path), ""
        return self.top, _fmt_path(path), ""


# --------------------------------------------------------------------------------------------
# Finding files


def shipped_scenarios_dir() -> Path | None:
    """The folder of shipped scenarios: ``sim_server/scenarios`` in a wheel, else the
    repository's top-level ``scenarios/`` (editable or source checkout)."""
    try:
        packaged = importlib.resources.files("sim_server") / "scenarios"
        if isinstance(packaged, Path) and packaged.is_dir():
            return packaged
    except (ModuleNotFoundError, TypeError, OSError):  # pragma: no cover - defensive
        pass
    repo = Path(__file__).resolve().parents[2] / "scenarios"
    if repo.is_dir():
        return repo
    return None


def _natural_key(name: str) -> list:
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", name)]


def shipped_scenario_names() -> list[str]:
    """Names of the shipped scenarios (``case1``, ``p1``, ...), in natural order."""
    folder = shipped_scenarios_dir()
    if folder is None:
        return []
    return sorted((p.stem for p in folder.glob("*.toml")), key=_natural_key)


def _is_path(value: str) -> bool:
    return "/" in value or value.endswith(".toml") or os.sep in value


def _unknown_name(name: str) -> ScenarioError:
    names = shipped_scenario_names()
    close = difflib.get_close_matches(name, names, n=3, cutoff=0.5)
    hint = f"did you mean {', '.join(close)}? " if close else ""
    shown = names[:12]
    more = f" and {len(names) - len(shown)} more" if len(names) > len(shown) else ""
    listing = ", ".join(shown) + more if names else "none found"
    return ScenarioError(
        name, "",
        f"unknown scenario name {_show(name)} ({hint}shipped scenarios: {listing}; "
        "a value containing \"/\" or ending in .toml is a path)",
    )



def _not_a_file(path: Path) -> str:
    """Why a scenario path cannot be read: a folder is not "missing"."""
    if path.is_dir():
        return "is a folder, not a scenario file (give a .toml file or a shipped name)"
    return "no such scenario file"

def resolve_scenario_path(name_or_path: str | os.PathLike) -> Path:
    """The file a scenario argument means.

    A value containing ``/`` or ending in ``.toml`` (or any ``os.PathLike``) is a path; anything
    else is the name of a shipped scenario (``case3`` -> ``scenarios/case3.toml``). Raises
    :class:`ScenarioError` for an unknown name or a path that is not a file.
    """
    if isinstance(name_or_path, os.PathLike):
        path = Path(name_or_path)
        if not path.is_file():
            raise ScenarioError(str(name_or_path), "", _not_a_file(path))
        return path
    if not isinstance(name_or_path, str) or not name_or_path.strip():
        raise ScenarioError(str(name_or_path), "", "expected a scenario name or a path")
    value = name_or_path
    if _is_path(value):
        path = Path(value).expanduser()
        if not path.is_file():
            raise ScenarioError(value, "", _not_a_file(path))
        return path
    folder = shipped_scenarios_dir()
    if folder is not None:
        candidate = folder / f"{value}.toml"
        if candidate.is_file():
            return candidate
    raise _unknown_name(value)


def _display_of(name_or_path: str | os.PathLike, path: Path) -> str:
    """How a file is named in messages: as the user gave it, or the shipped file's path."""
    if isinstance(name_or_path, os.PathLike):
        return os.fspath(name_or_path)
    if _is_path(name_or_path):
        return name_or_path
    return str(path)


# --------------------------------------------------------------------------------------------
# Reading and merging


def _read_toml(path: Path, display: str) -> tuple[dict, str]:
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(display, "", f"cannot read the file ({exc.strerror or exc})") from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ScenarioError(display, "", f"not UTF-8 text (byte {exc.start})") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        m = re.search(r"\s*\(at line (\d+), column (\d+)\)\s*$", msg)
        if m:
            where = f"line {m.group(1)}, column {m.group(2)}"
            msg = msg[: m.start()]
        elif "(at end of document)" in msg:
            where = "end of document"
            msg = msg.replace("(at end of document)", "").strip()
        else:
            where = ""
        raise ScenarioError(display, where, f"invalid TOML: {msg}") from None
    return doc, text


def _merge_tables(base: dict, child: dict, path: tuple, label: str, origin: _Origin) -> None:
    for key, value in child.items():
        p = path + (key,)
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            _merge_tables(base[key], value, p, label, origin)
        else:
            base[key] = copy.deepcopy(value)
            origin.record(p, label)


def _merge_file(base: dict, doc: dict, label: str, replace_commands: bool,
                origin: _Origin) -> None:
    doc = dict(doc)
    commands = doc.pop("commands", None)
    scen = doc.get("scenario")
    if isinstance(scen, dict):
        doc["scenario"] = {k: v for k, v in scen.items() if k not in _EXTENDS_KEYS}
    _merge_tables(base, doc, (), label, origin)
    if replace_commands:
        base["commands"] = []
        origin.commands = []
    if commands is None:
        return
    if not isinstance(commands, list):
        raise ScenarioError(label, "commands",
                            f"expected an array of tables ([[commands]]), got {_show(commands)}")
    merged = base.setdefault("commands", [])
    for i, item in enumerate(commands):
        if not isinstance(item, dict):
            raise ScenarioError(label, f"commands[{i}]",
                                f"expected a table ([[commands]]), got {_show(item)}")
        merged.append(copy.deepcopy(item))
        origin.commands.append((label, i))


def _extends_target(value: str, child: Path, child_display: str) -> tuple[Path, str]:
    if _is_path(value):
        target = Path(value).expanduser()
        if not target.is_absolute():
            target = child.parent / target
            display = os.path.join(os.path.dirname(child_display), value)
        else:
            display = value
        if not target.is_file():
            raise ScenarioError(child_display, "scenario.extends",
                                f"no such scenario file {_show(display)}")
        return target, display
    try:
        target = resolve_scenario_path(value)
    except ScenarioError as exc:
        raise ScenarioError(child_display, "scenario.extends", exc.problem) from None
    return target, str(target)


def _load_chain(path: Path, display: str, stack: list[tuple[Path, str]], origin: _Origin,
                files: list[Path] | None = None) -> tuple[dict, str]:
    """The merged document of ``path`` and its ``extends`` ancestors, and its own text;
    ``files`` (when given) hears every file read."""
    if files is not None:
        files.append(path)
    doc, text = _read_toml(path, display)
    scen = doc.get("scenario", _MISSING)
    if scen is _MISSING:
        raise ScenarioError(display, "scenario",
                            'missing required table [scenario] (with name = "...")')
    if not isinstance(scen, dict):
        raise ScenarioError(display, "scenario", f"expected a table, got {_show(scen)}")
    if "name" not in scen:
        raise ScenarioError(display, "scenario.name",
                            "missing required key (the scenario id, e.g. name = \"case3\")")
    extends = scen.get("extends")
    replace = scen.get("replace_commands", False)
    if extends is not None and not isinstance(extends, str):
        raise ScenarioError(display, "scenario.extends",
                            f"expected a scenario name or path (a string), got {_show(extends)}")
    if not isinstance(replace, bool):
        raise ScenarioError(display, "scenario.replace_commands",
                            f"expected true or false, got {_show(replace)}")
    if "replace_commands" in scen and extends is None:
        raise ScenarioError(display, "scenario.replace_commands",
                            "only meaningful together with extends")
    base: dict = {}
    if extends is not None:
        target, target_display = _extends_target(extends, path, display)
        here = [p for p, _ in stack] + [path.resolve()]
        if target.resolve() in here:
            chain = [d for _, d in stack] + [display, target_display]
            raise ScenarioError(display, "scenario.extends",
                                f"extends cycle: {' -> '.join(chain)}")
        if len(stack) + 1 >= _MAX_EXTENDS_DEPTH:
            raise ScenarioError(display, "scenario.extends",
                                f"extends chain longer than {_MAX_EXTENDS_DEPTH} files")
        base, _ = _load_chain(target, target_display, stack + [(path.resolve(), display)], origin,
                              files)
    _merge_file(base, doc, display, replace, origin)
    return base, text


def _parse_override_key(key: str) -> tuple:
    if not re.fullmatch(r"[A-Za-z_][\w-]*(\[\d+\])*(\.[A-Za-z_][\w-]*(\[\d+\])*)*", key):
        raise ValueError
    parts: list[str | int] = []
    for m in re.finditer(r"([A-Za-z_][\w-]*)|\[(\d+)\]", key):
        parts.append(m.group(1) if m.group(1) is not None else int(m.group(2)))
    return tuple(parts)


def _parse_override_value(raw: str) -> Any:
    try:
        return tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        return raw


def _apply_overrides(doc: dict, overrides: Iterable[str], origin: _Origin) -> None:
    top = origin.top
    for item in overrides:
        if not isinstance(item, str) or "=" not in item:
            raise ScenarioError(top, "--set", f"expected KEY=VALUE (e.g. initial.altitude="
                                              f"\"250000 ft\"), got {_show(item)}")
        key, raw = item.split("=", 1)
        key, raw = key.strip(), raw.strip()
        try:
            parts = _parse_override_key(key)
        except ValueError:
            raise ScenarioError(top, key or "--set",
                                "expected a dotted key such as initial.altitude "
                                f"(from --set {_show(item)})") from None
        _check_override_key(doc, parts, top, key)
        value = _parse_override_value(raw)
        _set_path(doc, parts, value, top, key)
        origin.overridden.add(parts)


def _check_override_key(doc: dict, parts: tuple, top: str, key: str) -> None:
    def unknown(table: tuple, name: Any, known: Sequence[str]) -> ScenarioError:
        hint = did_you_mean(str(name), known)
        return ScenarioError(top, key, f"unknown key {_show(str(name))} in {_table_name(table)} "
                                       f"given to --set{hint} (known keys: {', '.join(known)})")

    if parts[0] == "commands":
        commands = doc.get("commands", [])
        if len(parts) == 1:
            return
        if not isinstance(parts[1], int):
            raise ScenarioError(top, key, "commands are addressed by index: commands[0].value")
        if parts[1] >= len(commands):
            raise ScenarioError(top, key, f"no such command: the scenario has {len(commands)} "
                                          "command(s), numbered from 0")
        if len(parts) == 2:
            return
        if not isinstance(parts[2], str) or parts[2] not in _COMMAND_KEYS or len(parts) > 3:
            raise unknown(("commands",), parts[2], _COMMAND_KEYS)
        return
    table: tuple = ()
    for i, part in enumerate(parts):
        known = _TABLE_KEYS[table]
        if not isinstance(part, str) or part not in known:
            raise unknown(table, part, known)
        if table == ("scenario",) and part in _EXTENDS_KEYS:
            raise ScenarioError(top, key, f"{part} cannot be changed with --set")
        sub = table + (part,)
        if sub not in _TABLE_KEYS:
            if i != len(parts) - 1:
                raise ScenarioError(top, key, f"{_fmt_path(sub)} is not a table")
            return
        table = sub


def _set_path(doc: dict, parts: tuple, value: Any, top: str, key: str) -> None:
    node: Any = doc
    for i, part in enumerate(parts[:-1]):
        if isinstance(part, int):
            node = node[part]
            continue
        nxt = node.get(part)
        if nxt is None:
            nxt = [] if part == "commands" else {}
            node[part] = nxt
        if not isinstance(nxt, (dict, list)):
            raise ScenarioError(top, key, f"{_fmt_path(parts[:i + 1])} is not a table")
        node = nxt
    last = parts[-1]
    if isinstance(node, list):
        node[last] = value
    else:
        if not isinstance(node, dict):
            raise ScenarioError(top, key, f"{_fmt_path(parts[:-1])} is not a table")
        node[last] = value


def file_stamp(path: Path):
    """(mtime ns, size) of a file, None when it cannot be stat()ed: has it changed?"""
    try:
        st = path.stat()
    except OSError:
        return None
    return (st.st_mtime_ns, st.st_size)


def _copy_doc(v):
    """A parsed TOML document copied apart: its tables and arrays copied, its values
    (str, int, float, bool, dates) immutable. copy.deepcopy's memo and dispatch made it a
    quarter of a Monte Carlo run's scenario build."""
    if isinstance(v, dict):
        return {k: _copy_doc(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_copy_doc(x) for x in v]
    return v


class ScenarioSource:
    """A scenario file read, parsed and merged with its extends chain once. `load(overrides)`
    is `load_scenario(name_or_path, overrides)`, the same Scenario, without reading or
    parsing the files again: a Monte Carlo worker flies many runs of one scenario, each with
    its own --set items. `unchanged()`: no file of the chain was modified since."""

    def __init__(self, name_or_path: str | os.PathLike):
        self.path = resolve_scenario_path(name_or_path)
        display = _display_of(name_or_path, self.path)
        self._origin = _Origin(display)
        files: list[Path] = []
        self._doc, self.text = _load_chain(self.path, display, [], self._origin, files)
        self._stamps = [(f, file_stamp(f)) for f in files]

    def unchanged(self) -> bool:
        return all(file_stamp(f) == s for f, s in self._stamps)

    def resolved(self, overrides: Iterable[str] | str | None) -> tuple[dict, _Origin]:
        """A fresh copy of the merged document with `overrides` applied, and its origins."""
        doc, origin = _copy_doc(self._doc), self._origin.copy()
        if overrides is None:
            overrides = ()
        elif isinstance(overrides, str):
            overrides = (overrides,)
        _apply_overrides(doc, overrides, origin)
        return doc, origin

    def load(self, overrides: Iterable[str] = ()) -> Scenario:
        doc, origin = self.resolved(overrides)
        return _Builder(origin).build(doc, source_text=self.text, source_path=str(self.path))


def _resolve(name_or_path: str | os.PathLike, overrides: Iterable[str]
             ) -> tuple[dict, str, Path, _Origin]:
    src = ScenarioSource(name_or_path)
    doc, origin = src.resolved(overrides)
    return doc, src.text, src.path, origin


# --------------------------------------------------------------------------------------------
# Validation and conversion


class _Builder:
    """Checks a merged document and builds the dataclasses; every failure names its key."""

    def __init__(self, origin: _Origin):
        self.origin = origin

    # -- failures

    def fail(self, path: tuple, problem: str, missing: bool = False) -> None:
        file, shown, suffix = self.origin.locate(tuple(path), missing=missing)
        raise ScenarioError(file, shown, problem + suffix)

    # -- tables

    def check_keys(self, table: dict, path: tuple, known: Sequence[str]) -> None:
        for key in table:
            if key not in known:
                hint = did_you_mean(key, known)
                self.fail(path + (key,), f"unknown key {_show(key)} in {_table_name(path)}{hint} "
                                         f"(known keys: {', '.join(known)})")

    def table(self, parent: dict, path: tuple, known: Sequence[str] | None = None) -> dict:
        value = parent.get(path[-1], _MISSING)
        if value is _MISSING:
            return {}
        if not isinstance(value, dict):
            self.fail(path, f"expected a table {_table_name(path)}, got {_show(value)}")
        self.check_keys(value, path, known if known is not None else _TABLE_KEYS[path])
        return value

    # -- leaves

    def raw(self, table: dict, path: tuple, required: bool, hint: str = "") -> Any:
        value = table.get(path[-1], _MISSING)
        if value is _MISSING and required:
            self.fail(path, "missing required key" + (f" ({hint})" if hint else ""),
                      missing=True)
        return value

    def quantity(self, table: dict, path: tuple, dimension: str, default: Any = _MISSING, *,
                 lo: float | None = None, hi: float | None = None, unit: str = "",
                 lo_open: bool = False, hi_open: bool = False, magnitude: float | None = None,
                 what: str = "a value", hint: str = "") -> Any:
        value = self.raw(table, path, default is _MISSING, hint)
        if value is _MISSING:
            return default
        return self.convert(value, path, dimension, lo=lo, hi=hi, unit=unit, lo_open=lo_open,
                            hi_open=hi_open, magnitude=magnitude, what=what)

    def convert(self, value: Any, path: tuple, dimension: str, *, lo: float | None = None,
                hi: float | None = None, unit: str = "", lo_open: bool = False,
                hi_open: bool = False, magnitude: float | None = None,
                what: str = "a value") -> float:
        try:
            number = parse_quantity(value, dimension)
        except QuantityError as exc:
            self.fail(path, str(exc))
        if unit:
            factor = UNITS[dimension][unit]
            self.check_range(number, value, path, lo, hi, unit, factor, lo_open, hi_open,
                             magnitude, what)
        return number

    def check_range(self, number: float, shown: Any, path: tuple, lo: float | None,
                    hi: float | None, unit: str, factor: float, lo_open: bool, hi_open: bool,
                    magnitude: float | None, what: str) -> None:
        def tol(x: float) -> float:
            return 1e-12 * max(1.0, abs(x))

        u = f" {unit}" if unit else ""
        if magnitude is not None:
            limit = magnitude * factor
            if abs(number) > limit + tol(limit):
                self.fail(path, f"expected {what} of at most {_fmt_limit(magnitude)}{u} in "
                                f"magnitude, got {_show(shown)}")
            return
        bad = False
        if lo is not None:
            limit = lo * factor
            bad |= number <= limit if lo_open else number < limit - tol(limit)
        if hi is not None:
            limit = hi * factor
            bad |= number >= limit if hi_open else number > limit + tol(limit)
        if not bad:
            return
        if lo is not None and hi is not None:
            if not lo_open and not hi_open:
                rng = f"between {_fmt_limit(lo)} and {_fmt_limit(hi)}{u}"
            else:
                rng = (f"{'greater than' if lo_open else 'at least'} {_fmt_limit(lo)}{u} and "
                       f"{'less than' if hi_open else 'at most'} {_fmt_limit(hi)}{u}")
        elif lo is not None:
            rng = f"{'greater than' if lo_open else 'of at least'} {_fmt_limit(lo)}{u}"
        else:
            rng = f"{'less than' if hi_open else 'of at most'} {_fmt_limit(hi)}{u}"
        self.fail(path, f"expected {what} {rng}, got {_show(shown)}")

    def number(self, table: dict, path: tuple, default: Any = _MISSING, *,
               lo: float | None = None, hi: float | None = None, lo_open: bool = False,
               hi_open: bool = False, what: str = "a number") -> Any:
        value = self.raw(table, path, default is _MISSING)
        if value is _MISSING:
            return default
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            extra = " (a plain number, without a unit)" if isinstance(value, str) else ""
            self.fail(path, f"expected a number{extra}, got {_show(value)}")
        number = float(value)
        if not math.isfinite(number):
            self.fail(path, f"expected a finite number, got {_show(value)}")
        self.check_range(number, value, path, lo, hi, "", 1.0, lo_open, hi_open, None, what)
        return number

    def boolean(self, table: dict, path: tuple, default: bool) -> bool:
        value = self.raw(table, path, False)
        if value is _MISSING:
            return default
        if not isinstance(value, bool):
            self.fail(path, f"expected true or false, got {_show(value)}")
        return value

    def string(self, table: dict, path: tuple, default: Any = _MISSING) -> Any:
        value = self.raw(table, path, default is _MISSING)
        if value is _MISSING:
            return default
        if not isinstance(value, str):
            self.fail(path, f"expected a string, got {_show(value)}")
        return value

    def choice(self, table: dict, path: tuple, choices: Sequence[str], default: Any = _MISSING,
               hint: str = "") -> Any:
        value = self.raw(table, path, default is _MISSING,
                         hint or f"one of {_choices(choices)}")
        if value is _MISSING:
            return default
        return self.one_of(value, path, choices)

    def one_of(self, value: Any, path: tuple, choices: Sequence[str]) -> str:
        if not isinstance(value, str) or value not in choices:
            extra = did_you_mean(value, choices) if isinstance(value, str) else ""
            self.fail(path, f"expected one of {_choices(choices)}, got {_show(value)}{extra}")
        return value

    def array(self, table: dict, path: tuple, length: int | None = None) -> Any:
        value = table.get(path[-1], _MISSING)
        if value is _MISSING:
            return value
        if not isinstance(value, list):
            self.fail(path, f"expected an array, got {_show(value)}")
        if length is not None and len(value) != length:
            self.fail(path, f"expected an array of {length} values, got {len(value)}")
        return value

    # -- sections

    def build(self, doc: Mapping, source_text: str, source_path: str) -> Scenario:
        if not isinstance(doc, Mapping):
            self.fail((), f"expected a TOML document (a table), got {_show(doc)}")
        doc = dict(doc)
        self.check_keys(doc, (), _TABLE_KEYS[()])
        if "scenario" not in doc:
            self.fail(("scenario",), 'missing required table [scenario] (with name = "...")',
                      missing=True)
        scen = self.table(doc, ("scenario",))
        for key in _EXTENDS_KEYS:
            if key in scen:
                self.fail(("scenario", key), "not allowed in a resolved document (extends is "
                                             "followed by load_scenario)")
        name = self.string(scen, ("scenario", "name"))
        if not _NAME_RE.match(name):
            self.fail(("scenario", "name"), "expected a scenario id of letters, digits, _ . - "
                                            f"(starting with a letter or digit), got {_show(name)}")
        title = self.string(scen, ("scenario", "title"), "")
        description = self.string(scen, ("scenario", "description"), "")

        model = self.model(doc)
        vehicle = self.vehicle(doc)
        controller = self.controller(doc)
        initial = self.initial(doc)
        commands = self.commands(doc)
        stop = self.stop(doc)
        integration = self.integration(doc, model)
        self.check_vehicle_model(doc, model, vehicle, initial, commands)
        return Scenario(
            name=name, title=title, description=description, model=model, vehicle=vehicle,
            controller=controller, initial=initial, commands=commands, stop=stop,
            integration=integration, source_text=source_text, source_path=source_path,
        )

    def check_vehicle_model(self, doc: dict, model: ModelOptions, vehicle, initial: InitialState,
                            commands: tuple) -> None:
        """What the generic rigid body and the glider can each fly (simulation dispatch)."""
        if isinstance(vehicle, GenericVehicle):
            need = 'with [vehicle] kind = "generic"'
            if initial.form != "nesc":
                self.fail(("initial", "form"), f'expected "nesc" {need} (geodetic position, '
                          "NED velocity, Euler angles), got "
                          f"{_show(doc.get('initial', {}).get('form', 'report'))}",
                          missing="form" not in doc.get("initial", {}))
            if model.formulation != "production":
                self.fail(("model", "formulation"), f'expected "production" {need}, got '
                                                    f"{_show(model.formulation)}")
            if model.gravity not in GENERIC_GRAVITY_MODELS:
                self.fail(("model", "gravity"), f"expected one of "
                          f"{_choices(GENERIC_GRAVITY_MODELS)} {need}, got {_show(model.gravity)}")
            if model.simplifications:
                self.fail(("model", "simplifications"), f"expected none {need} (they are the "
                                                        "report's glider simplifications)")
            if model.omit_transport_vertical:
                self.fail(("model", "omit_transport_vertical"), f"expected false {need}")
            if model.density_scale != 1.0:
                self.fail(("model", "density_scale"), f"expected 1 {need} (a dispersion of the "
                                                      "glider's atmosphere)")
            if "controller" in doc:
                self.fail(("controller",), f"not used {need} (it has no controller)")
            if commands:
                self.fail(("commands", 0), f"not used {need} (it has no controller; commands "
                                           "would be ignored)")
        elif initial.form == "nesc":
            self.fail(("initial", "form"), 'form = "nesc" needs [vehicle] kind = "generic", '
                                           'got the glider (use form = "report")')

    def model(self, doc: dict) -> ModelOptions:
        P = ("model",)
        t = self.table(doc, P)
        d = ModelOptions()
        formulation = self.choice(t, P + ("formulation",), FORMULATIONS, d.formulation)
        shape = self.choice(t, P + ("shape",), SHAPES, d.shape)
        radius = self.quantity(t, P + ("radius",), "length", d.radius_ft, lo=0, unit="ft",
                               lo_open=True)
        rotation = self.boolean(t, P + ("rotation",), d.rotation)
        rotation_rate = self.quantity(t, P + ("rotation_rate",), "angular_rate",
                                      d.rotation_rate_rad_s)
        gravity = self.choice(t, P + ("gravity",), GRAVITY_MODELS, d.gravity)
        g0 = self.quantity(t, P + ("g0",), "acceleration", d.g0_ft_s2, lo=0, unit="ft/s^2",
                           lo_open=True)
        g_constant = self.quantity(t, P + ("g_constant",), "acceleration", d.g_constant_ft_s2,
                                   lo=0, unit="ft/s^2", lo_open=True)
        gm = self.quantity(t, P + ("gm",), "gravitational_parameter", d.gm_ft3_s2, lo=0,
                           unit="ft^3/s^2", lo_open=True)
        atmosphere = self.choice(t, P + ("atmosphere",), ATMOSPHERES, d.atmosphere)
        density_scale = self.number(t, P + ("density_scale",), d.density_scale, lo=0, hi=10,
                                    lo_open=True, what="a factor on the density")
        omit_tv = self.boolean(t, P + ("omit_transport_vertical",), d.omit_transport_vertical)
        simplifications: list[str] = []
        arr = self.array(t, P + ("simplifications",))
        if arr is not _MISSING:
            for i, item in enumerate(arr):
                path = P + ("simplifications", i)
                self.one_of(item, path, SIMPLIFICATIONS)
                if item in simplifications:
                    self.fail(path, f"{_show(item)} is listed twice")
                if item in _REPORT_ONLY_SIMPLIFICATIONS and formulation != "report_12state":
                    self.fail(path, f"{_show(item)} is expressed only by formulation = "
                                    f"\"report_12state\", got formulation = {_show(formulation)}")
                simplifications.append(item)
        wind = self.wind(t)
        planet = self.choice(t, P + ("planet",), GLIDER_PLANETS, "")
        if planet:
            # a named planet is the whole planet: its surface, gravity, rotation rate and
            # atmosphere (docs/model/planet.md 1); a key that would change one is refused
            for key in _PLANET_FIXES:
                if key in t:
                    self.fail(P + (key,), f"fixed by planet = {_show(planet)} (its {key} is "
                                          "part of the named planet; remove one of the two)")
            pl = PLANETS[planet]
            if pl.ellipsoid and formulation == "report_12state":
                self.fail(P + ("planet",), f"{_show(planet)} is an ellipsoid; formulation = "
                                           '"report_12state" flies the sphere only (use '
                                           'formulation = "production")')
            shape = "wgs84" if pl.ellipsoid else "sphere"
            radius = pl.a_ft if not pl.ellipsoid else d.radius_ft
            rotation_rate = pl.omega_rad_s
            gravity = "j2" if pl.j2 != 0.0 else "inverse_square"
            gm = pl.mu_ft3_s2 if pl.ellipsoid else None
            atmosphere = pl.atmosphere
        return ModelOptions(
            formulation=formulation, shape=shape, radius_ft=radius, rotation=rotation,
            rotation_rate_rad_s=rotation_rate, gravity=gravity, g0_ft_s2=g0,
            g_constant_ft_s2=g_constant, gm_ft3_s2=gm, atmosphere=atmosphere, wind=wind,
            omit_transport_vertical=omit_tv, simplifications=tuple(simplifications),
            planet=planet,
            density_scale=density_scale,
        )

    def wind(self, model_table: dict) -> WindModel:
        P = ("model", "wind")
        t = self.table(model_table, P)
        d = WindModel()
        kind = self.choice(t, P + ("kind",), WIND_MODELS, d.kind)
        constant = d.constant_ned_ft_s
        arr = self.array(t, P + ("constant_ned",), 3)
        if arr is not _MISSING:
            constant = tuple(self.convert(v, P + ("constant_ned", i), "speed")
                             for i, v in enumerate(arr))
        elif kind == "constant":
            self.fail(P + ("constant_ned",), 'missing required key (kind = "constant" needs '
                      'constant_ned = ["0 ft/s", "20 ft/s", "0 ft/s"])', missing=True)
        profile: list[tuple[float, float, float, float]] = []
        arr = self.array(t, P + ("profile",))
        if arr is not _MISSING:
            for i, point in enumerate(arr):
                path = P + ("profile", i)
                if not isinstance(point, dict):
                    self.fail(path, "expected a table { altitude = ..., north = ..., east = ..., "
                                    f"down = ... }}, got {_show(point)}")
                self.check_keys(point, path, _PROFILE_KEYS)
                alt = self.quantity(point, path + ("altitude",), "length")
                n = self.quantity(point, path + ("north",), "speed")
                e = self.quantity(point, path + ("east",), "speed")
                dn = self.quantity(point, path + ("down",), "speed")
                if profile and alt <= profile[-1][0]:
                    self.fail(path + ("altitude",), "expected altitudes in ascending order, got "
                                                    f"{_show(point['altitude'])} after a higher "
                                                    "or equal one")
                profile.append((alt, n, e, dn))
        if kind == "profile" and not profile:
            self.fail(P + ("profile",), 'missing required key (kind = "profile" needs at least '
                                        "one profile point)", missing=True)
        return WindModel(kind=kind, constant_ned_ft_s=constant, profile=tuple(profile))

    def kind_keys(self, parent: dict, path: tuple, selector: str, kind: str,
                  own: Sequence[str], others: Mapping[str, Sequence[str]]) -> dict:
        """The table at ``path``, checked against the keys of its kind (or form): a key of
        another kind says which one it belongs to, any other key is unknown."""
        value = parent.get(path[-1], _MISSING)
        if value is _MISSING:
            return {}
        if not isinstance(value, dict):
            self.fail(path, f"expected a table {_table_name(path)}, got {_show(value)}")
        for key in value:
            if key in own:
                continue
            for other, keys in others.items():
                if key in keys:
                    self.fail(path + (key,), f"applies to {selector} = \"{other}\" only, got "
                                             f"{selector} = {_show(kind)}")
            hint = did_you_mean(key, own)
            self.fail(path + (key,), f"unknown key {_show(key)} in {_table_name(path)}{hint} "
                                     f"(known keys: {', '.join(own)})")
        return value

    def vehicle_kind(self, doc: dict) -> str:
        t = doc.get("vehicle")
        if isinstance(t, dict) and "kind" in t:
            return self.one_of(t["kind"], ("vehicle", "kind"), VEHICLE_KINDS)
        return "glider"

    def vehicle(self, doc: dict) -> GliderVehicle | GenericVehicle:
        P = ("vehicle",)
        kind = self.vehicle_kind(doc)
        if kind == "generic":
            return self.generic_vehicle(doc)
        t = self.kind_keys(doc, P, "kind", kind, _GLIDER_KEYS, {"generic": _GENERIC_KEYS})
        name = self.string(t, P + ("name",), "navtradevcen_glider")
        if name not in VEHICLES:
            self.fail(P + ("name",), f"expected a shipped vehicle ({_choices(list(VEHICLES))}), "
                                     f"got {_show(name)}")
        d = VEHICLES[name]
        wing_loading = self.quantity(t, P + ("wing_loading",), "pressure", d.wing_loading_psf,
                                     lo=0, unit="psf", lo_open=True)
        gx = self.number(t, P + ("gx",), d.gx)
        gy = self.number(t, P + ("gy",), d.gy)
        gz = self.number(t, P + ("gz",), d.gz)
        nose_radius = self.quantity(t, P + ("nose_radius",), "length", d.nose_radius_ft, lo=0,
                                    unit="ft", lo_open=True)
        scales = {f"{c}_scale": self.number(t, P + (f"{c}_scale",), getattr(d, f"{c}_scale"), lo=0,
                                            hi=10, lo_open=True, what=f"a factor on C_{c[1].upper()}")
                  for c in ("cx", "cz")}
        changes: dict[str, Any] = dict(gx=gx, gy=gy, gz=gz, nose_radius_ft=nose_radius, **scales)
        if wing_loading != d.wing_loading_psf:
            # The absolute weight is a placeholder that keeps W/S (model.py): keep it consistent.
            changes.update(wing_loading_psf=wing_loading,
                           weight_lb=wing_loading * d.ref_area_ft2)
        return dataclasses.replace(d, **changes)

    def generic_vehicle(self, doc: dict) -> GenericVehicle:
        """``kind = "generic"``: a rigid body defined inline (docs/model/nesc-cases.md 5)."""
        P = ("vehicle",)
        t = self.kind_keys(doc, P, "kind", "generic", _GENERIC_KEYS, {"glider": _GLIDER_KEYS})
        d = GenericVehicle()
        name = self.string(t, P + ("name",), d.name)
        if not _NAME_RE.match(name):
            self.fail(P + ("name",), "expected a label of letters, digits, _ . - (starting with "
                                     f"a letter or digit), got {_show(name)}")
        need = 'kind = "generic" needs it'
        mass = self.quantity(t, P + ("mass",), "mass", lo=0, hi=1e9, lo_open=True, unit="slug",
                             what="a mass", hint=f'{need}, e.g. "1 slug"')
        inertia = {}
        for key in ("ixx", "iyy", "izz"):
            inertia[key] = self.quantity(t, P + (key,), "moment_of_inertia", lo=0, hi=1e12,
                                         lo_open=True, unit="slug*ft^2",
                                         what="a moment of inertia",
                                         hint=f'{need}, e.g. "3.6 slug*ft^2"')
        for key in ("ixy", "ixz", "iyz"):
            inertia[key] = self.quantity(t, P + (key,), "moment_of_inertia", 0.0, magnitude=1e12,
                                         unit="slug*ft^2", what="a product of inertia")
        area = self.quantity(t, P + ("ref_area",), "area", lo=0, hi=1e6, lo_open=True,
                             unit="ft^2", what="a reference area",
                             hint=f'{need}, e.g. "0.1963495 ft^2"')
        span = self.quantity(t, P + ("span",), "length", lo=0, hi=1e4, lo_open=True, unit="ft",
                             what="a reference span", hint=f'{need}, e.g. "0.5 ft"')
        chord = self.quantity(t, P + ("chord",), "length", lo=0, hi=1e4, lo_open=True,
                              unit="ft", what="a reference chord", hint=f'{need}, e.g. "0.5 ft"')
        coeffs = {key: self.number(t, P + (key,), 0.0, lo=-1e6, hi=1e6, what="a coefficient")
                  for key in ("cd", "cx", "cy", "cz", "c_l", "c_m", "c_n", "clp", "clr", "cmq",
                              "cnp", "cnr")}
        floor = self.quantity(t, P + ("rate_airspeed_floor",), "speed",
                              d.rate_airspeed_floor_ft_s, lo=0, hi=1000, lo_open=True,
                              unit="ft/s", what="an airspeed floor")
        damping_rates = self.choice(t, P + ("damping_rates",), RATES_FRAMES,
                                    d.damping_rates_frame)
        a, b, c = inertia["ixx"], inertia["iyy"], inertia["izz"]
        xy, xz, yz = inertia["ixy"], inertia["ixz"], inertia["iyz"]
        det = a * (b * c - yz * yz) - xy * (xy * c + xz * yz) - xz * (xy * yz + b * xz)
        if not (a * b - xy * xy > 0.0 and det > 0.0):
            bad = next(k for k in ("ixy", "ixz", "iyz") if k in t) if any(
                k in t for k in ("ixy", "ixz", "iyz")) else "ixx"
            self.fail(P + (bad,), "expected an inertia tensor [[Ixx, -Ixy, -Ixz], [-Ixy, Iyy, "
                                  "-Iyz], [-Ixz, -Iyz, Izz]] that is positive definite, got "
                                  f"Ixx {a:g}, Iyy {b:g}, Izz {c:g}, Ixy {xy:g}, Ixz {xz:g}, "
                                  f"Iyz {yz:g} slug*ft^2")
        return GenericVehicle(
            name=name, mass_slug=mass, ixx_slug_ft2=a, iyy_slug_ft2=b, izz_slug_ft2=c,
            ixy_slug_ft2=xy, ixz_slug_ft2=xz, iyz_slug_ft2=yz, ref_area_ft2=area, span_ft=span,
            chord_ft=chord, rate_airspeed_floor_ft_s=floor, damping_rates_frame=damping_rates,
            **coeffs,
        )

    def controller(self, doc: dict) -> Controller:
        P = ("controller",)
        t = self.table(doc, P)
        d = Controller()
        wn = self.quantity(t, P + ("wn",), "angular_rate", d.wn_rad_s, lo=0, hi=20,
                           unit="rad/s", lo_open=True, what="a natural frequency")
        zeta = self.number(t, P + ("zeta",), d.zeta, lo=0, hi=5, lo_open=True,
                           what="a damping ratio")
        return Controller(wn_rad_s=wn, zeta=zeta)

    def initial_form(self, doc: dict) -> str:
        t = doc.get("initial")
        if isinstance(t, dict) and "form" in t:
            return self.one_of(t["form"], ("initial", "form"), INITIAL_FORMS)
        return "report"

    def initial(self, doc: dict) -> InitialState:
        P = ("initial",)
        form = self.initial_form(doc)
        if "initial" not in doc:
            self.fail(P, "missing required table [initial] (altitude, speed, "
                         "flight_path_angle, latitude, heading)", missing=True)
        if form == "nesc":
            return self.initial_nesc(doc)
        t = self.kind_keys(doc, P, "form", form, _REPORT_INITIAL_KEYS,
                           {"nesc": _NESC_INITIAL_KEYS})
        if self.vehicle_kind(doc) == "generic":
            self.fail(P + ("form",), 'expected "nesc" with [vehicle] kind = "generic" (geodetic '
                                     'position, NED velocity, Euler angles), got '
                                     f"{_show(t.get('form', 'report'))}",
                      missing="form" not in t)
        altitude = self.quantity(t, P + ("altitude",), "length", lo=-1000, hi=5_000_000,
                                 unit="ft", what="an altitude", hint='e.g. "300000 ft"')
        speed = self.quantity(t, P + ("speed",), "speed", lo=0, hi=60_000, unit="ft/s",
                              what="a speed", hint='e.g. "24000 ft/s"')
        speed_kind = self.choice(t, P + ("speed_kind",), SPEED_KINDS, "inertial")
        gamma = self.quantity(t, P + ("flight_path_angle",), "angle", lo=-90, hi=90, unit="deg",
                              what="a flight-path angle", hint='e.g. "-1 deg"')
        latitude = self.quantity(t, P + ("latitude",), "angle", lo=-90, hi=90, unit="deg",
                                 what="a latitude", hint='e.g. "30 deg"')
        longitude = self.quantity(t, P + ("longitude",), "angle", 0.0, lo=-360, hi=360,
                                  unit="deg", what="a longitude")
        heading = self.quantity(t, P + ("heading",), "angle", lo=-360, hi=360, unit="deg",
                                what="a heading", hint='e.g. "120 deg"')
        limits = _COMMAND_LIMITS_DEG
        alpha = self.quantity(t, P + ("alpha",), "angle", 0.0, lo=limits["alpha"][0],
                              hi=limits["alpha"][1], unit="deg", what="an angle")
        beta = self.quantity(t, P + ("beta",), "angle", 0.0, lo=limits["beta"][0],
                             hi=limits["beta"][1], unit="deg", what="an angle")
        bank = self.quantity(t, P + ("bank",), "angle", 0.0, lo=limits["bank"][0],
                             hi=limits["bank"][1], unit="deg", what="an angle")
        rates = (0.0, 0.0, 0.0)
        arr = self.array(t, P + ("body_rates",), 3)
        if arr is not _MISSING:
            rates = tuple(self.convert(v, P + ("body_rates", i), "angular_rate", magnitude=360,
                                       unit="deg/s", what="a body rate")
                          for i, v in enumerate(arr))
        rates_frame = self.choice(t, P + ("rates_frame",), RATES_FRAMES, "inertial")
        return InitialState(
            altitude_ft=altitude, speed_ft_s=speed, speed_kind=speed_kind, gamma_rad=gamma,
            latitude_rad=latitude, longitude_rad=longitude, heading_rad=heading,
            alpha_rad=alpha, beta_rad=beta, bank_rad=bank, body_rates_rad_s=rates,
            rates_frame=rates_frame,
        )

    def body_rates(self, t: dict, P: tuple) -> tuple[float, float, float]:
        arr = self.array(t, P + ("body_rates",), 3)
        if arr is _MISSING:
            return (0.0, 0.0, 0.0)
        return tuple(self.convert(v, P + ("body_rates", i), "angular_rate", magnitude=360,
                                  unit="deg/s", what="a body rate")
                     for i, v in enumerate(arr))

    def initial_nesc(self, doc: dict) -> InitialState:
        """``form = "nesc"`` (docs/model/nesc-cases.md 1): geodetic position, NED Earth-relative velocity,
        3-2-1 Euler angles of the body w.r.t. NED, body rates."""
        P = ("initial",)
        t = self.kind_keys(doc, P, "form", "nesc", _NESC_INITIAL_KEYS,
                           {"report": _REPORT_INITIAL_KEYS})
        altitude = self.quantity(t, P + ("altitude",), "length", lo=-1000, hi=5_000_000,
                                 unit="ft", what="an altitude", hint='e.g. "30000 ft"')
        latitude = self.quantity(t, P + ("latitude",), "angle", lo=-90, hi=90, unit="deg",
                                 what="a latitude", hint='e.g. "0 deg"')
        longitude = self.quantity(t, P + ("longitude",), "angle", 0.0, lo=-360, hi=360,
                                  unit="deg", what="a longitude")
        arr = self.array(t, P + ("velocity_ned",), 3)
        if arr is _MISSING:
            self.fail(P + ("velocity_ned",), 'missing required key (form = "nesc" needs the '
                      'Earth-relative velocity in NED, e.g. velocity_ned = ["0 ft/s", "1000 ft/s", '
                      '"-1000 ft/s"])', missing=True)
        velocity = tuple(self.convert(v, P + ("velocity_ned", i), "speed", magnitude=60_000,
                                      unit="ft/s", what="a velocity component")
                         for i, v in enumerate(arr))
        roll = self.quantity(t, P + ("roll",), "angle", 0.0, lo=-180, hi=180, unit="deg",
                             what="a roll angle")
        pitch = self.quantity(t, P + ("pitch",), "angle", 0.0, lo=-90, hi=90, unit="deg",
                              what="a pitch angle")
        yaw = self.quantity(t, P + ("yaw",), "angle", 0.0, lo=-360, hi=360, unit="deg",
                            what="a yaw angle")
        rates = self.body_rates(t, P)
        rates_frame = self.choice(t, P + ("rates_frame",), RATES_FRAMES, "inertial")
        return InitialState(
            altitude_ft=altitude, speed_ft_s=math.sqrt(sum(v * v for v in velocity)),
            speed_kind="relative", gamma_rad=0.0, latitude_rad=latitude,
            longitude_rad=longitude, heading_rad=0.0, body_rates_rad_s=rates,
            rates_frame=rates_frame, form="nesc", velocity_ned_ft_s=velocity, roll_rad=roll,
            pitch_rad=pitch, yaw_rad=yaw,
        )

    def commands(self, doc: dict) -> tuple[ScheduledCommand, ...]:
        arr = doc.get("commands", _MISSING)
        if arr is _MISSING:
            return ()
        if not isinstance(arr, list):
            self.fail(("commands",), f"expected an array of tables ([[commands]]), got "
                                     f"{_show(arr)}")
        return tuple(self.command(item, ("commands", i)) for i, item in enumerate(arr))

    def command(self, item: Any, path: tuple) -> ScheduledCommand:
        if not isinstance(item, dict):
            self.fail(path, f"expected a table ([[commands]]), got {_show(item)}")
        self.check_keys(item, path, _COMMAND_KEYS)
        has_at, has_event = "at" in item, "at_event" in item
        if has_at and has_event:
            self.fail(path, "has both at and at_event; give exactly one")
        if not has_at and not has_event:
            self.fail(path, 'needs exactly one of at (e.g. "185 s") or at_event '
                            f"({_choices(EVENT_NAMES)})")
        at = event = None
        if has_at:
            at = self.quantity(item, path + ("at",), "time", lo=0, unit="s",
                               what="a command time")
        else:
            event = self.choice(item, path + ("at_event",), EVENT_NAMES)
        kind = self.choice(item, path + ("kind",), SCENARIO_COMMAND_KINDS)
        op = self.choice(item, path + ("op",), COMMAND_OPS, "set")
        value = rate = 0.0
        mode = ""
        if kind in _COMMAND_LIMITS_DEG:
            lo, hi = _COMMAND_LIMITS_DEG[kind]
            hint = f'kind = "{kind}" needs a value, e.g. "{hi / 2:g} deg"'
            article = "an" if kind[0] in "aeiou" else "a"
            if op == "step":
                value = self.quantity(item, path + ("value",), "angle", magnitude=hi - lo,
                                      unit="deg", what=f"{article} {kind} step", hint=hint)
            else:
                value = self.quantity(item, path + ("value",), "angle", lo=lo, hi=hi,
                                      unit="deg", what=f"{article} {kind} command", hint=hint)
            if op == "ramp":
                rate = self.quantity(item, path + ("rate",), "angular_rate", lo=0, hi=20,
                                     unit="deg/s", lo_open=True, what="a ramp rate",
                                     hint='op = "ramp" needs a rate, e.g. "5 deg/s"')
            elif "rate" in item:
                self.fail(path + ("rate",), 'applies to op = "ramp" only, got op = '
                                            f"{_show(op)}")
            if "mode" in item:
                self.fail(path + ("mode",), f'applies to kind = "mode" only, got kind = '
                                            f"{_show(kind)}")
        else:
            if op != "set":
                self.fail(path + ("op",), f'expected "set" (or no op) for kind = {_show(kind)}, '
                                          f"got {_show(op)}")
            for key in ("value", "rate"):
                if key in item:
                    self.fail(path + (key,), f"not used by kind = {_show(kind)}")
            if kind == "mode":
                mode = self.choice(item, path + ("mode",), GUIDANCE_MODES)
            elif "mode" in item:
                self.fail(path + ("mode",), f'applies to kind = "mode" only, got kind = '
                                            f"{_show(kind)}")
        return ScheduledCommand(kind=kind, op=op, value_rad=value, rate_rad_s=rate, mode=mode,
                                at_sim_time_s=at, at_event=event)

    def stop(self, doc: dict) -> StopConditions:
        P = ("stop",)
        t = self.table(doc, P)
        d = StopConditions()
        altitude = self.quantity(t, P + ("altitude_below",), "length", d.altitude_below_ft,
                                 lo=-1000, hi=5_000_000, unit="ft", what="an altitude")
        time = self.quantity(t, P + ("time",), "time", d.time_s, lo=0, unit="s", lo_open=True,
                             what="a stop time")
        max_time = self.quantity(t, P + ("max_time",), "time", d.max_time_s, lo=0, unit="s",
                                 lo_open=True, what="a time")
        return StopConditions(altitude_below_ft=altitude, time_s=time, max_time_s=max_time)

    def integration(self, doc: dict, model: ModelOptions) -> Integration:
        P = ("integration",)
        t = self.table(doc, P)
        d = Integration()
        dt = self.quantity(t, P + ("dt",), "time", d.dt_s, lo=1e-4, hi=10, unit="s",
                           what="a step")
        rate = self.quantity(t, P + ("frame_rate",), "frequency", d.frame_rate_hz, lo=1,
                             hi=1000, unit="Hz", what="a frame rate")
        fine_dt = self.quantity(t, P + ("fine_dt",), "time", None, lo=1e-4, hi=10, unit="s",
                                what="a step")
        fine_from = self.quantity(t, P + ("fine_from",), "time", None, lo=0, unit="s",
                                  what="a time")
        fine_to = self.quantity(t, P + ("fine_to",), "time", None, lo=0, unit="s",
                                what="a time")
        if fine_dt is None:
            for key in ("fine_from", "fine_to"):
                if key in t:
                    self.fail(P + (key,), "only meaningful together with fine_dt")
        else:
            for key, val in (("fine_from", fine_from), ("fine_to", fine_to)):
                if val is None:
                    self.fail(P + (key,), "missing required key (fine_dt needs fine_from and "
                                          'fine_to, e.g. "185 s" and "206 s")', missing=True)
            if fine_to <= fine_from:
                self.fail(P + ("fine_to",), f"expected a time after fine_from "
                                            f"({_show(t['fine_from'])}), got {_show(t['fine_to'])}")
        if model.formulation == "production" and fine_dt is None:
            steps = 1.0 / (rate * dt)
            whole = round(steps)
            if whole < 1 or abs(steps - whole) > 1e-9:
                shown_rate = t.get("frame_rate", "100 Hz")
                shown_dt = t.get("dt", "0.01 s")
                self.fail(P + ("frame_rate",),
                          "expected 1/(frame_rate*dt) to be a whole number of steps per frame "
                          f"(>= 1), got {steps:.10g} steps per frame (frame_rate "
                          f"{_show(shown_rate)}, dt {_show(shown_dt)})")
        return Integration(dt_s=dt, frame_rate_hz=rate, fine_dt_s=fine_dt,
                           fine_from_s=fine_from, fine_to_s=fine_to)


# --------------------------------------------------------------------------------------------
# Public API


def resolved_document(name_or_path: str | os.PathLike, overrides: Iterable[str] = ()) -> dict:
    """The merged document (``extends`` followed, ``--set`` overrides applied) as a plain dict.

    It has no ``extends``/``replace_commands`` keys and is what :func:`scenario_from_dict`
    accepts, so a session header can carry it and replay can rebuild the scenario. Only
    structural problems are reported here; call :func:`load_scenario` to validate values.
    """
    doc, _, _, _ = _resolve(name_or_path, overrides)
    return doc


def load_scenario(name_or_path: str | os.PathLike, overrides: Iterable[str] = ()) -> Scenario:
    """Load, merge, override and validate a scenario file or shipped name.

    ``overrides`` are ``--set`` items, ``"dotted.key=value"``, the value read as a TOML value
    (``initial.alpha="16 deg"``, ``model.rotation=false``) or, if that fails, as the raw string
    (``initial.alpha=16 deg``). ``commands[N].key`` addresses the N-th merged command.
    Raises :class:`ScenarioError`.
    """
    return ScenarioSource(name_or_path).load(overrides)


def scenario_from_dict(doc: Mapping, origin: str, *, source_text: str = "") -> Scenario:
    """Validate a resolved document (see :func:`resolved_document`) into a :class:`Scenario`.

    ``origin`` names the document in error messages (e.g. the session file) and becomes
    ``Scenario.source_path``.
    """
    return _Builder(_Origin(str(origin))).build(doc, source_text=source_text,
                                                source_path=str(origin))
