"""Untrusted input from `cmd` and `control`: bounded decoding, field-by-field validation.

Nothing a client sends is evaluated, imported or used as a path. Every problem is a
`Rejected` whose reason names the field: `bank.value_deg: 270 is outside -180..180`.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

import msgpack

from sim_server import schema
from sim_server.commands import burn_mode
from sim_server.scenario.model import STANDARD_GRAVITY_FT_S2 as STANDARD_G_FT_S2

_LIMITS = dict(max_str_len=1024, max_bin_len=0, max_array_len=64, max_map_len=32, max_ext_len=0)
_ID_RE = re.compile(r"^[A-Za-z0-9_.:@/+-]{0,128}$")
_SNAP_RE = re.compile(r"^[A-Za-z0-9_-]{1,64}$")


class Rejected(ValueError):
    """A payload refused, with the reason sent back to the client."""


@dataclass(frozen=True)
class Command:
    kind: str
    op: str = "set"
    value_deg: float = 0.0
    rate_deg_s: float = 0.0
    mode: str = ""
    id: str = ""
    origin: str = ""
    at_frame: int | None = None
    at_sim_time_s: float | None = None
    at_event: str | None = None


@dataclass(frozen=True)
class Control:
    op: str
    n: int = 1
    speed: float | None = None      # None with op speed means "max"
    snapshot_id: str = ""
    origin: str = ""


def decode_map(buf) -> dict:
    if not isinstance(buf, (bytes, bytearray, memoryview)):
        raise Rejected("payload: expected bytes")
    if len(buf) > schema.MAX_PAYLOAD_BYTES:
        raise Rejected(f"payload: {len(buf)} bytes exceeds {schema.MAX_PAYLOAD_BYTES}")
    if len(buf) == 0:
        raise Rejected("payload: empty")
    try:
        obj = msgpack.unpackb(bytes(buf), raw=False, strict_map_key=True, **_LIMITS)
    except (ValueError, msgpack.UnpackException, TypeError, OverflowError, RecursionError):
        raise Rejected("payload: not a valid msgpack message (or beyond the size limits)") from None
    if not isinstance(obj, dict):
        raise Rejected(f"payload: expected a msgpack map, got {type(obj).__name__}")
    return obj


def _number(d: dict, key: str, where: str) -> float:
    x = d.get(key)
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise Rejected(f"{where}.{key}: expected a number, got {_tname(x)}")
    x = float(x)
    if not math.isfinite(x):
        raise Rejected(f"{where}.{key}: expected a finite number, got {x}")
    return x


def _tname(x) -> str:
    return "nothing" if x is None else type(x).__name__


def _string(d: dict, key: str, where: str, pattern=_ID_RE, default: str = "") -> str:
    x = d.get(key, default)
    if not isinstance(x, str):
        raise Rejected(f"{where}.{key}: expected a string, got {_tname(x)}")
    if not pattern.match(x):
        raise Rejected(f"{where}.{key}: only letters, digits and _.:@/+- up to 128 characters")
    return x


def _choice(d: dict, key: str, where: str, options, default=None):
    """A string field that must be one of `options`: anything else (a list, a map, a number)
    is rejected with the field named, never a TypeError from a membership test."""
    x = d.get(key, default)
    if not isinstance(x, str) or x not in options:
        shown = f"{x!r:.40}" if isinstance(x, (str, int, float)) or x is None else _tname(x)
        raise Rejected(f"{where}{key}: expected one of {', '.join(options)}, got {shown}")
    return x


def _version(d: dict) -> None:
    v = d.get("v")
    if isinstance(v, bool) or v != schema.SCHEMA_VERSION:
        raise Rejected(f"v: expected schema version {schema.SCHEMA_VERSION}, got {v!r:.40}")


def _unknown(d: dict, allowed) -> None:
    for k in d:
        if k not in allowed:
            raise Rejected(f"{k[:40]!r}: unknown field (expected {', '.join(sorted(allowed))})")


_CMD_FIELDS = set(schema.COMMAND_FIELDS)


def parse_command(buf) -> Command:
    d = decode_map(buf)
    _unknown(d, _CMD_FIELDS)
    _version(d)
    kind = _choice(d, "kind", "", schema.COMMAND_KINDS)
    cid = _string(d, "id", kind)
    origin = _string(d, "origin", kind)
    if len(origin) > 64:
        raise Rejected(f"{kind}.origin: at most 64 characters")
    at_frame = at_t = at_event = None
    if sum(k in d for k in ("at_frame", "at_sim_time_s", "at_event")) > 1:
        raise Rejected(f"{kind}: give at most one of at_frame, at_sim_time_s, at_event")
    if "at_event" in d:
        # every name a core may raise; the core refuses one it does not (a glider has no
        # burn_end), with the reason in the ack
        at_event = _choice(d, "at_event", f"{kind}.", schema.MISSION_EVENT_NAMES)
    if "at_frame" in d:
        f = d["at_frame"]
        if isinstance(f, bool) or not isinstance(f, int) or f < 0 or f > 2 ** 53:
            raise Rejected(f"{kind}.at_frame: expected a frame index >= 0, got {f!r:.40}")
        at_frame = f
    if "at_sim_time_s" in d:
        at_t = _number(d, "at_sim_time_s", kind)
        if at_t < 0.0 or at_t > 1e9:
            raise Rejected(f"{kind}.at_sim_time_s: expected 0 .. 1e9 s, got {at_t:g}")
    if kind != "burn":
        for k in ("delta_v_ft_s", "accel_ft_s2"):
            if k in d:
                raise Rejected(f"{kind}.{k}: only for kind = burn")
    if kind in ("alpha", "beta", "bank"):
        op = _choice(d, "op", f"{kind}.", schema.COMMAND_OPS)
        if "mode" in d:
            raise Rejected(f"{kind}.mode: only for kind = mode")
        value = _number(d, "value_deg", kind)
        lo, hi = schema.COMMAND_RANGES_DEG[kind]
        if op == "step":
            if abs(value) > hi - lo:
                raise Rejected(f"{kind}.value_deg: a step of {value:g} is larger than the range {lo:g}..{hi:g}")
        elif not lo <= value <= hi:
            raise Rejected(f"{kind}.value_deg: {value:g} is outside {lo:g}..{hi:g}")
        rate = 0.0
        if op == "ramp":
            rate = _number(d, "rate_deg_s", kind)
            if not 0.0 < rate <= schema.RATE_MAX_DEG_S:
                raise Rejected(f"{kind}.rate_deg_s: {rate:g} is outside 0 < r <= {schema.RATE_MAX_DEG_S:g}")
        elif "rate_deg_s" in d:
            raise Rejected(f"{kind}.rate_deg_s: only for op = ramp")
        return Command(kind, op, value, rate, "", cid, origin, at_frame, at_t, at_event)
    for k in ("value_deg", "rate_deg_s"):
        if k in d:
            raise Rejected(f"{kind}.{k}: not used by kind = {kind}")
    if kind == "burn":
        if "mode" in d:
            raise Rejected("burn.mode: not used by kind = burn")
        op = _choice(d, "op", "burn.", schema.BURN_DIRECTIONS)
        dv = _number(d, "delta_v_ft_s", kind)
        if not 0.0 < dv <= schema.BURN_MAX_DELTA_V_FT_S:
            raise Rejected(f"burn.delta_v_ft_s: {dv:g} is outside 0 < dV <= "
                           f"{schema.BURN_MAX_DELTA_V_FT_S:g}")
        acc = _number(d, "accel_ft_s2", kind)
        if not 0.0 < acc <= schema.BURN_MAX_ACCEL_G * STANDARD_G_FT_S2:
            raise Rejected(f"burn.accel_ft_s2: {acc:g} is outside 0 < a <= "
                           f"{schema.BURN_MAX_ACCEL_G:g} g ({schema.BURN_MAX_ACCEL_G * STANDARD_G_FT_S2:g})")
        return Command("burn", op, 0.0, 0.0, burn_mode(dv, acc), cid, origin, at_frame, at_t,
                       at_event)

    if kind == "mode":
        modes = schema.GUIDANCE_MODES + tuple(m for m in schema.BOOST_GUIDANCE_MODES
                                              if m not in schema.GUIDANCE_MODES)
        mode = _choice(d, "mode", "mode.", modes)
        if d.get("op", "set") != "set":
            raise Rejected("mode.op: only set")
        return Command("mode", "set", 0.0, 0.0, mode, cid, origin, at_frame, at_t, at_event)
    if "op" in d or "mode" in d:
        raise Rejected("abort: takes no op or mode")
    return Command("abort", "set", 0.0, 0.0, "", cid, origin, at_frame, at_t, at_event)


_CTL_FIELDS = set(schema.CONTROL_FIELDS)


def parse_control(buf) -> Control:
    d = decode_map(buf)
    _unknown(d, _CTL_FIELDS)
    _version(d)
    op = _choice(d, "op", "", tuple(schema.CONTROL_OPS))
    origin = _string(d, "origin", op)
    if op == "step":
        n = d.get("n", 1)
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= schema.STEP_MAX_N:
            raise Rejected(f"step.n: expected a whole number 1..{schema.STEP_MAX_N}, "
                           f"got {n!r:.40}")
        return Control("step", n=n, origin=origin)
    if op == "speed":
        v = d.get("value")
        if isinstance(v, str) and v == "max":
            return Control("speed", speed=None, origin=origin)
        x = _number(d, "value", "speed")
        if not 0.1 <= x <= 100.0:
            raise Rejected(f"speed.value: {x:g} is outside 0.1..100 (or \"max\")")
        return Control("speed", speed=x, origin=origin)
    if op == "seek":
        x = _number(d, "value", "seek")
        if not 0.0 <= x <= 1e9:
            raise Rejected(f"seek.value: {x:g} is outside 0..1e9 s")
        return Control("seek", speed=x, origin=origin)
    if op in ("restore", "delete"):
        return Control(op, snapshot_id=_string(d, "snapshot_id", op, _SNAP_RE), origin=origin)
    for k in ("n", "value", "snapshot_id"):
        if k in d:
            raise Rejected(f"{op}.{k}: not used by op = {op}")
    return Control(op, origin=origin)


def bound_name(key_expr) -> str | None:
    """<name> of `udoftt/<sim-id>/cmd/<name>` or `.../control/<name>`, else None."""
    parts = str(key_expr).split("/")
    return parts[3] if len(parts) == 4 and parts[3] else None


def bind_origin(msg, key_expr):
    """A command or control that came on `.../cmd/<name>` or `.../control/<name>` is from
    <name>: the access control lets an identity use only its own key (access_control.py), so
    the origin recorded is the authenticated one, whatever the payload says."""
    import dataclasses

    name = bound_name(key_expr)
    return dataclasses.replace(msg, origin=name) if name else msg
