"""Joystick mapping files (TOML), validated strictly: unknown keys, wrong types and values out
of range are errors naming the file and the key path.

    # bank on axis 0, alpha on axis 1 (pulled back = nose up), button 0 levels the wings
    [axes.bank]
    axis = 0
    mode = "absolute"        # absolute: stick position -> command; rate: stick -> command rate
    center = "0 deg"         # absolute: the command at the centre
    range = "60 deg"         # absolute: the command change at full deflection
    deadzone = 0.05          # 0 .. 0.9 of the travel
    expo = 0.3               # 0 (linear) .. 1 (cubic)
    invert = false

    [axes.alpha]
    axis = 1
    mode = "rate"
    rate = "5 deg/s"         # rate: the command rate at full deflection
    invert = true

    [buttons]
    wings_level = 0          # also: mode (take over / hand back), abort, burn (the console's
                             # retro-burn), pause, reset, faster, slower

    [options]
    send_rate = "10 Hz"      # at most this many commands a second per axis
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field

from sim_server import schema
from sim_server.units import QuantityError, parse_quantity

AXIS_COMMANDS = ("bank", "alpha", "beta")
BUTTON_ACTIONS = ("wings_level", "mode", "abort", "burn", "pause", "reset", "faster", "slower")
_AXIS_KEYS = ("axis", "mode", "center", "range", "rate", "deadzone", "expo", "invert")
_DEFAULT_CENTER_DEG = {"bank": 0.0, "alpha": 15.0, "beta": 0.0}
_DEFAULT_RANGE_DEG = {"bank": 60.0, "alpha": 10.0, "beta": 5.0}


class MappingError(ValueError):
    """`file: key.path: problem`."""


@dataclass(frozen=True)
class AxisMap:
    command: str                  # bank | alpha | beta
    axis: int
    mode: str = "absolute"        # absolute | rate
    center_deg: float = 0.0
    range_deg: float = 60.0
    rate_deg_s: float = 5.0
    deadzone: float = 0.05
    expo: float = 0.0
    invert: bool = False

    def shape(self, x: float) -> float:
        """Raw axis position (-1..1) -> shaped deflection (-1..1): invert, deadzone, expo."""
        x = max(-1.0, min(1.0, float(x)))
        if self.invert:
            x = -x
        a = abs(x)
        if a <= self.deadzone:
            return 0.0
        a = (a - self.deadzone) / (1.0 - self.deadzone)
        a = (1.0 - self.expo) * a + self.expo * a * a * a
        return math.copysign(a, x)

    def absolute_deg(self, x: float) -> float:
        lo, hi = schema.COMMAND_RANGES_DEG[self.command]
        return max(lo, min(hi, self.center_deg + self.shape(x) * self.range_deg))


@dataclass(frozen=True)
class Mapping:
    source: str = "<default>"
    axes: tuple = ()              # AxisMap
    buttons: dict = field(default_factory=dict)     # button index -> action
    send_rate_hz: float = 10.0


DEFAULT = Mapping(axes=(AxisMap("bank", 0), AxisMap("alpha", 1, center_deg=15.0, range_deg=10.0,
                                                      invert=True)),
                  buttons={0: "wings_level"})


class _Checker:
    def __init__(self, source: str):
        self.source = source

    def fail(self, path: str, msg: str):
        raise MappingError(f"{self.source}: {path}: {msg}" if path else f"{self.source}: {msg}")

    def table(self, d, path: str, allowed) -> dict:
        if not isinstance(d, dict):
            self.fail(path, f"expected a table, got {_show(d)}")
        for k in d:
            if k not in allowed:
                self.fail(f"{path}.{k}" if path else k,
                          f"unknown key (expected {', '.join(allowed)})")
        return d

    def integer(self, d: dict, key: str, path: str, lo: int, hi: int) -> int:
        x = d[key]
        if isinstance(x, bool) or not isinstance(x, int) or not lo <= x <= hi:
            self.fail(f"{path}.{key}", f"expected a whole number {lo}..{hi}, got {_show(x)}")
        return x

    def fraction(self, d: dict, key: str, path: str, default: float, hi: float) -> float:
        if key not in d:
            return default
        x = d[key]
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) \
                or not 0.0 <= x <= hi:
            self.fail(f"{path}.{key}", f"expected a number 0..{hi:g}, got {_show(x)}")
        return float(x)

    def quantity(self, d: dict, key: str, path: str, dimension: str, unit: str, default: float,
                 lo: float, hi: float, lo_open: bool = False) -> float:
        if key not in d:
            return default
        try:
            v = parse_quantity(d[key], dimension)
        except QuantityError as e:
            self.fail(f"{path}.{key}", str(e))
        scale = parse_quantity(f"1 {unit}", dimension)
        v = v / scale
        if v < lo or v > hi or (lo_open and v <= lo):
            self.fail(f"{path}.{key}", f"expected {'>' if lo_open else ''}{lo:g} .. {hi:g} {unit}, "
                                       f"got {d[key]!r}")
        return v


def _show(x) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, (dict,)):
        return "a table"
    if isinstance(x, list):
        return "an array"
    return repr(x)


def parse_mapping(text: str, source: str = "<mapping>") -> Mapping:
    ck = _Checker(source)
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        ck.fail("", f"not valid TOML: {e}")
    ck.table(doc, "", ("axes", "buttons", "options"))
    axes, used = [], {}
    for cmd, spec in ck.table(doc.get("axes", {}), "axes", AXIS_COMMANDS).items():
        p = f"axes.{cmd}"
        ck.table(spec, p, _AXIS_KEYS)
        if "axis" not in spec:
            ck.fail(p, "needs axis = <index> (0 is usually the stick's left-right)")
        ax = ck.integer(spec, "axis", p, 0, 63)
        if ax in used:
            ck.fail(f"{p}.axis", f"axis {ax} is already used by axes.{used[ax]}")
        used[ax] = cmd
        mode = spec.get("mode", "absolute")
        if mode not in ("absolute", "rate"):
            ck.fail(f"{p}.mode", f'expected "absolute" or "rate", got {_show(mode)}')
        lo, hi = schema.COMMAND_RANGES_DEG[cmd]
        if mode == "absolute":
            if "rate" in spec:
                ck.fail(f"{p}.rate", 'applies to mode = "rate" only')
            center = ck.quantity(spec, "center", p, "angle", "deg", _DEFAULT_CENTER_DEG[cmd], lo, hi)
            rng = ck.quantity(spec, "range", p, "angle", "deg", _DEFAULT_RANGE_DEG[cmd], 0.0,
                              hi - lo, lo_open=True)
            rate = 5.0
        else:
            for k in ("center", "range"):
                if k in spec:
                    ck.fail(f"{p}.{k}", 'applies to mode = "absolute" only')
            center, rng = _DEFAULT_CENTER_DEG[cmd], _DEFAULT_RANGE_DEG[cmd]
            rate = ck.quantity(spec, "rate", p, "angular_rate", "deg/s", 5.0, 0.0,
                               schema.RATE_MAX_DEG_S * 5, lo_open=True)
        dz = ck.fraction(spec, "deadzone", p, 0.05, 0.9)
        expo = ck.fraction(spec, "expo", p, 0.0, 1.0)
        inv = spec.get("invert", False)
        if not isinstance(inv, bool):
            ck.fail(f"{p}.invert", f"expected true or false, got {_show(inv)}")
        axes.append(AxisMap(cmd, ax, mode, center, rng, rate, dz, expo, inv))
    buttons = {}
    for action, idx in ck.table(doc.get("buttons", {}), "buttons", BUTTON_ACTIONS).items():
        b = ck.integer({action: idx}, action, "buttons", 0, 127)
        if b in buttons:
            ck.fail(f"buttons.{action}", f"button {b} is already buttons.{buttons[b]}")
        buttons[b] = action
    opts = ck.table(doc.get("options", {}), "options", ("send_rate",))
    rate_hz = ck.quantity(opts, "send_rate", "options", "frequency", "Hz", 10.0, 0.0, 50.0,
                          lo_open=True)
    if not axes and not buttons:
        ck.fail("", "maps no axis and no button (add [axes.bank] axis = 0, ...)")
    return Mapping(source, tuple(axes), buttons, rate_hz)


def load_mapping(path: str) -> Mapping:
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read(200_001)
    except OSError as e:
        raise MappingError(f"{path}: cannot read: {e.strerror}") from None
    except UnicodeDecodeError:
        raise MappingError(f"{path}: not a UTF-8 text file") from None
    return parse_mapping(text, path)
