"""Pilot scripts: the one parser for `udoftt console --script` and `udoftt run --script`.

One line, one instruction; `#` starts a comment; blank lines are ignored:

    at 185 s bank step 45 deg                 # time-tagged: applied at the first frame >= 185 s
    at 200 s alpha ramp 20 deg at 2 deg/s
    at first altitude minimum mode gamma_hold # event-relative: the boundary after the event
    at first altitude maximum bank set 0 deg
    at burn end alpha ramp 30 deg at 1 deg/s  # a mission's events too: cutoff, orbit achieved,
                                              # burn start, burn end, entry interface, handover
    until h < 150,000 ft                      # a wait: what follows waits for this
    beta set 1 deg                            # untagged: at once (after the waits before it)
    abort

Commands: `alpha|beta|bank set|step VALUE`, `alpha|beta|bank ramp VALUE at RATE`,
`mode manual|gamma_hold` (re-entry), `mode auto|manual` (boost), `abort`,
`burn retrograde|body_axis DELTA_V at ACCELERATION` (a mission's retro-burn, e.g.
`at 300 s burn retrograde 3500 ft/s at 1 g`). Waits: `until VAR <|<=|>|>= QUANTITY` with VAR one of
WAIT_VARIABLES. Quantities carry a unit (sim_server.units); thousands may be grouped with
commas. Ranges are those of the wire protocol (schema.COMMAND_RANGES_DEG). Any problem is a
ScriptError naming `file:line`, raised while parsing, so nothing is sent from a bad script.

How both drivers make a scripted flight bit-identical: time-tagged lines become commands
with `at_sim_time_s` and event-relative ones commands with `at_event`, sent ahead of time
(the console sends everything up to the next wait at once). The server schedules them into
the stepping core exactly as `run --script` does (Simulation.schedule_command /
schedule_on_event), so they take effect at the same frames. A wait holds back the lines
after it: the console sends them once it sees the condition in the live state, `run
--script` at the first frame boundary whose state meets it; for time-tagged and
event-relative lines this changes nothing (they are absolute), while an untagged line after
a wait takes effect when the condition is seen, which live is a few frames later.
"""
from __future__ import annotations

import math
import os as _os
import re
from dataclasses import dataclass

from sim_server import schema
from sim_server.units import EXAMPLES, QuantityError, parse_quantity

# `at EVENT`: the event's words (`at burn end`) or its name (`at burn_end`); a mission's
# events besides the re-entry's two (schema.MISSION_EVENT_NAMES), which the other cores refuse
EVENTS = {tuple(name.split("_")): name for name in schema.MISSION_EVENT_NAMES}
_EVENT_LIST = ", ".join(" ".join(words) for words in EVENTS)
AXES = ("alpha", "beta", "bank")
# until VAR: state field, dimension of the quantity, factor from the internal unit to the field
WAIT_VARIABLES = {
    "t": ("t_s", "time", 1.0), "time": ("t_s", "time", 1.0),
    "h": ("alt_ft", "length", 1.0), "altitude": ("alt_ft", "length", 1.0),
    "v": ("v_rel_ft_s", "speed", 1.0),
    "gamma": ("gamma_deg", "angle", 180.0 / math.pi),
    "alpha": ("alpha_deg", "angle", 180.0 / math.pi),
    "bank": ("bank_deg", "angle", 180.0 / math.pi),
    "q": ("qbar_psf", "pressure", 1.0), "qbar": ("qbar_psf", "pressure", 1.0),
    "heating": ("heat_btu_ft2_s", "heat_flux", 1.0),
    "mach": ("mach", None, 1.0),
}
_COMPARE = {"<": lambda a, b: a < b, "<=": lambda a, b: a <= b,
            ">": lambda a, b: a > b, ">=": lambda a, b: a >= b}
_NUMBER = re.compile(r"^[+-]?(\d{1,3}(,\d{3})+|\d+\.?\d*|\.\d+)(\.\d*)?([eE][+-]?\d+)?")
_SAFE_ID = re.compile(r"[^A-Za-z0-9_.:@/+-]")


class ScriptError(ValueError):
    """`file:line: problem` for a bad script line (or an unreadable file)."""


@dataclass(frozen=True)
class ScriptCommand:
    """A command line. Exactly one or none of at_sim_time_s / at_event is set."""
    line: int
    text: str
    kind: str
    op: str = "set"
    value_deg: float = 0.0
    rate_deg_s: float = 0.0
    mode: str = ""
    at_sim_time_s: float | None = None
    at_event: str | None = None

    def payload(self, cid: str, origin: str) -> dict:
        """The wire command (schema.COMMAND_FIELDS)."""
        d = {"v": schema.SCHEMA_VERSION, "id": cid, "origin": origin, "kind": self.kind}
        if self.kind in AXES:
            d["op"] = self.op
            d["value_deg"] = self.value_deg
            if self.op == "ramp":
                d["rate_deg_s"] = self.rate_deg_s
        elif self.kind == "mode":
            d["mode"] = self.mode
        elif self.kind == "burn":
            from sim_server.commands import burn_params
            d["op"] = self.op
            d["delta_v_ft_s"], d["accel_ft_s2"] = burn_params(self.mode)
        if self.at_sim_time_s is not None:
            d["at_sim_time_s"] = self.at_sim_time_s
        if self.at_event is not None:
            d["at_event"] = self.at_event
        return d


@dataclass(frozen=True)
class Wait:
    """`until VAR OP QUANTITY`: holds back the lines after it until the state meets it."""
    line: int
    text: str
    variable: str
    field: str
    op: str
    value: float            # in the state field's unit

    def holds(self, state: dict) -> bool:
        x = state.get(self.field)
        return isinstance(x, (int, float)) and _COMPARE[self.op](x, self.value)


@dataclass(frozen=True)
class Script:
    source: str
    items: tuple            # ScriptCommand | Wait, in file order

    @property
    def commands(self) -> list:
        return [i for i in self.items if isinstance(i, ScriptCommand)]

    def command_id(self, item: ScriptCommand) -> str:
        stem = self.source.replace("\\", "/").rsplit("/", 1)[-1]
        return _SAFE_ID.sub("_", f"{stem}:{item.line}")[-128:]

    def blocks(self) -> list:
        """[(wait or None, [commands])]: the commands sent together, each after its wait."""
        out = [(None, [])]
        for it in self.items:
            if isinstance(it, Wait):
                out.append((it, []))
            else:
                out[-1][1].append(it)
        return out


class _Line:
    def __init__(self, source: str, number: int, text: str):
        self.where = f"{source}:{number}"
        self.number = number
        self.text = text
        self.tokens = text.split()
        self.i = 0

    def fail(self, msg: str):
        raise ScriptError(f"{self.where}: {msg}")

    def peek(self) -> str | None:
        return self.tokens[self.i].lower() if self.i < len(self.tokens) else None

    def next(self, what: str) -> str:
        if self.i >= len(self.tokens):
            self.fail(f"expected {what} after {' '.join(self.tokens)!r}")
        t = self.tokens[self.i]
        self.i += 1
        return t

    def end(self) -> None:
        if self.i < len(self.tokens):
            self.fail(f"unexpected {' '.join(self.tokens[self.i:])!r} at the end of the line")

    def quantity(self, dimension: str | None, what: str) -> float:
        """A number and its unit ("185 s", "185s", "150,000 ft"), in the internal unit."""
        return self.quantity_parts(dimension, what)[0]

    def quantity_parts(self, dimension: str | None, what: str) -> tuple[float, float, str]:
        """(value in the internal unit, the number as written, the unit as written)."""
        tok = self.next(what)
        m = _NUMBER.match(tok)
        if m is None:
            self.fail(f"expected {what}, got {tok!r}")
        number = m.group(0).replace(",", "")
        unit = tok[m.end():]
        if dimension is None:                 # a plain number (mach)
            if unit:
                self.fail(f"expected {what} (a plain number), got {tok!r}")
            x = float(number)
            if not math.isfinite(x):
                self.fail(f"expected {what}, got {tok!r} (not finite)")
            return x, x, ""
        if not unit:
            if self.i >= len(self.tokens):
                self.fail(f"expected {what}, got {tok!r} (no unit)")
            unit = self.tokens[self.i]
            self.i += 1
        try:
            return parse_quantity(f"{number} {unit}", dimension), float(number), unit
        except QuantityError as e:
            self.fail(f"{what}: {e}")


def _in_deg(ln: _Line, dimension: str, deg_unit: str, what: str) -> float:
    """An angle (rate) in degrees, exactly as written when written in degrees."""
    value, number, unit = ln.quantity_parts(dimension, what)
    return number if unit == deg_unit else math.degrees(value)


def _angle_deg(ln: _Line, what: str) -> float:
    return _in_deg(ln, "angle", "deg", what)


def _rate_deg_s(ln: _Line, what: str) -> float:
    return _in_deg(ln, "angular_rate", "deg/s", what)


def _action(ln: _Line, at_t, at_event) -> ScriptCommand:
    word = ln.next("a command (alpha, beta, bank, mode or abort)")
    kind = word.lower()
    if kind in AXES:
        op = ln.next("set, step or ramp").lower()
        if op not in schema.COMMAND_OPS:
            ln.fail(f"{kind}: expected set, step or ramp, got {op!r}")
        lo, hi = schema.COMMAND_RANGES_DEG[kind]
        value = _angle_deg(ln, f"{'an' if kind[0] == 'a' else 'a'} {kind} angle (e.g. \"{hi / 2:g} deg\")")
        if op == "step":
            if abs(value) > hi - lo:
                ln.fail(f"{kind} step {value:g} deg is larger than the range {lo:g}..{hi:g} deg")
        elif not lo <= value <= hi:
            ln.fail(f"{kind} {value:g} deg is outside {lo:g}..{hi:g} deg")
        rate = 0.0
        if op == "ramp":
            if ln.peek() != "at":
                ln.fail(f'{kind} ramp needs a rate: "{kind} ramp {value:g} deg at 2 deg/s"')
            ln.next("at")
            rate = _rate_deg_s(ln, 'a ramp rate (e.g. "2 deg/s")')
            if not 0.0 < rate <= schema.RATE_MAX_DEG_S:
                ln.fail(f"ramp rate {rate:g} deg/s is outside 0 < r <= {schema.RATE_MAX_DEG_S:g} deg/s")
        ln.end()
        return ScriptCommand(ln.number, ln.text, kind, op, value, rate, "", at_t, at_event)
    if kind == "mode":
        # re-entry and boost modes: the server says which its vehicle flies
        modes = tuple(dict.fromkeys(schema.GUIDANCE_MODES + schema.BOOST_GUIDANCE_MODES))
        mode = ln.next(f"a guidance mode ({' or '.join(modes)})")
        if mode not in modes:
            ln.fail(f"mode: expected {' or '.join(modes)}, got {mode!r}")
        ln.end()
        return ScriptCommand(ln.number, ln.text, "mode", "set", 0.0, 0.0, mode, at_t, at_event)
    if kind == "abort":
        ln.end()
        return ScriptCommand(ln.number, ln.text, "abort", "set", 0.0, 0.0, "", at_t, at_event)
    if kind == "burn":
        return _burn(ln, at_t, at_event)
    ln.fail(f"unknown command {word!r} (expected alpha, beta, bank, mode, abort, burn, at or "
            "until)")


def _burn(ln: _Line, at_t, at_event) -> ScriptCommand:
    """`burn retrograde|body_axis DELTA_V at ACCELERATION` (a mission's retro-burn)."""
    from sim_server.commands import burn_mode
    from sim_server.scenario.model import STANDARD_GRAVITY_FT_S2

    direction = ln.next(f"a burn direction ({' or '.join(schema.BURN_DIRECTIONS)})")
    if direction not in schema.BURN_DIRECTIONS:
        ln.fail(f"burn: expected {' or '.join(schema.BURN_DIRECTIONS)}, got {direction!r}")
    dv = ln.quantity("speed", 'a delta-V (e.g. "3500 ft/s")')
    if not 0.0 < dv <= schema.BURN_MAX_DELTA_V_FT_S:
        ln.fail(f"burn delta-V {dv:g} ft/s is outside 0 < dV <= "
                f"{schema.BURN_MAX_DELTA_V_FT_S:g} ft/s")
    if ln.peek() != "at":
        ln.fail(f'burn needs an acceleration: "burn {direction} {dv:g} ft/s at 1 g"')
    ln.next("at")
    acc = ln.quantity("acceleration", 'an acceleration (e.g. "1 g" or "32.2 ft/s^2")')
    if not 0.0 < acc <= schema.BURN_MAX_ACCEL_G * STANDARD_GRAVITY_FT_S2:
        ln.fail(f"burn acceleration {acc:g} ft/s^2 is outside 0 < a <= "
                f"{schema.BURN_MAX_ACCEL_G:g} g")
    ln.end()
    return ScriptCommand(ln.number, ln.text, "burn", direction, 0.0, 0.0, burn_mode(dv, acc),
                         at_t, at_event)


def _parse_line(ln: _Line):
    head = ln.peek()
    if head == "until":
        ln.next("until")
        var = ln.next(f"a variable ({', '.join(WAIT_VARIABLES)})")
        spec = WAIT_VARIABLES.get(var.lower())
        if spec is None:
            ln.fail(f"until: unknown variable {var!r} (expected {', '.join(WAIT_VARIABLES)})")
        op = ln.next("a comparison (<, <=, > or >=)")
        if op not in _COMPARE:
            ln.fail(f"until {var}: expected <, <=, > or >=, got {op!r}")
        fld, dim, factor = spec
        what = f"a number to compare {var} with" if dim is None else \
            f"a {dim.replace('_', ' ')} to compare {var} with (e.g. \"{EXAMPLES[dim]}\")"
        x = ln.quantity(dim, what)
        ln.end()
        return Wait(ln.number, ln.text, var.lower(), fld, op, x * factor)
    if head == "at":
        ln.next("at")
        if ln.peek() is not None and not _NUMBER.match(ln.peek()):
            return _action(ln, None, _event(ln))
        t = ln.quantity("time", 'a sim time (e.g. "185 s") or an event (first altitude minimum)')
        if t < 0.0:
            ln.fail(f"a sim time must be >= 0, got {t:g} s")
        return _action(ln, t, None)
    return _action(ln, None, None)


def _event(ln: _Line) -> str:
    """The event after `at`: its words or its underscore name, the longest that matches."""
    rest = [t.lower() for t in ln.tokens[ln.i:]]
    if rest[0] in schema.MISSION_EVENT_NAMES:
        ln.i += 1
        return rest[0]
    for n in (3, 2, 1):
        name = EVENTS.get(tuple(rest[:n]))
        if name is not None:
            ln.i += n
            return name
    ln.fail(f"unknown event {' '.join(rest[:3])!r} after at (expected a sim time such as "
            f'"185 s", or one of {_EVENT_LIST})')


def parse_script(text: str, source: str = "<script>") -> Script:
    """Parse a whole script; the first bad line raises ScriptError."""
    items = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        if not line.isprintable():
            raise ScriptError(f"{source}:{number}: contains a control character")
        items.append(_parse_line(_Line(source, number, line)))
    return Script(source, tuple(items))


def shipped_script_path(name: str) -> str | None:
    """`case3` -> the shipped scenarios/scripts/case3.script (also inside a wheel)."""
    from sim_server.scenario.loader import shipped_scenarios_dir

    folder = shipped_scenarios_dir()
    if folder is None or not re.fullmatch(r"[A-Za-z0-9_-]+", name):
        return None
    p = folder / "scripts" / f"{name}.script"
    return str(p) if p.is_file() else None


def read_script(path: str) -> Script:
    """Read and parse a script file, or a shipped script by name (`case3`, `skip_damping`);
    an unreadable file is a ScriptError too."""
    if "/" not in path and not path.endswith(".script") and not _os.path.exists(path):
        shipped = shipped_script_path(path)
        if shipped is None:
            raise ScriptError(f"{path}: no such script file (nor a shipped script name; a value "
                              "containing \"/\" or ending in .script is a path)")
        path = shipped
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read(1_000_001)
    except OSError as e:
        raise ScriptError(f"{path}: cannot read: {e.strerror}") from None
    except UnicodeDecodeError:
        raise ScriptError(f"{path}: not a UTF-8 text file") from None
    if len(text) > 1_000_000:
        raise ScriptError(f"{path}: larger than 1 MB; is it a script?")
    return parse_script(text, path)


class FastTimeScript:
    """Feeds a script into a Simulation in fast time (`udoftt run --script`): call
    `at_boundary()` once before flying and after every frame."""

    def __init__(self, sim, script: Script, origin: str = "script", warn=None):
        self.sim = sim
        self.script = script
        self.origin = origin
        self.warn = warn or (lambda msg: None)
        self._blocks = script.blocks()
        self._next = 0

    @property
    def waiting_for(self) -> Wait | None:
        return self._blocks[self._next][0] if self._next < len(self._blocks) else None

    def at_boundary(self) -> None:
        while self._next < len(self._blocks):
            wait, cmds = self._blocks[self._next]
            if wait is not None and not wait.holds(self._state_for(wait)):
                return
            self._next += 1
            for c in cmds:
                self._schedule(c)

    def _state_for(self, wait: Wait) -> dict:
        sim = self.sim
        if wait.field == "t_s":                 # cheap ones without the full outputs
            return {"t_s": sim.t_s}
        if wait.field == "alt_ft":
            return {"alt_ft": sim.altitude_ft()}
        return sim.outputs()

    def _schedule(self, c: ScriptCommand) -> None:
        from sim_server.commands import PendingCommand

        sim = self.sim
        pc = PendingCommand(c.kind, c.op, math.radians(c.value_deg), math.radians(c.rate_deg_s),
                            c.mode, self.script.command_id(c), self.origin)
        try:
            if c.at_event is not None:
                sim.schedule_on_event(c.at_event, pc)
            elif c.at_sim_time_s is not None:
                sim.schedule_command(sim.frame_at_or_after(c.at_sim_time_s), pc)
            else:
                sim.schedule_command(sim.frame, pc)
        except ValueError as e:
            self.warn(f"{self.script.source}:{c.line}: not applied: {e}")
