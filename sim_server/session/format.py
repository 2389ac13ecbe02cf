"""Session files: append-only msgpack records (docs/design.md 6).

Every record is a map with a `type`: header | command | control | state | event | snapshot |
trailer.
The header carries everything needed to re-fly the session: the full scenario text, the
resolved scenario document (extends followed, overrides applied), dt and frame rate.
"""
from __future__ import annotations

# 2: archive records (type "snapshot", sim_server/session/archive.py) every N sim seconds, and
# a resumed session's start_snapshot for the boost too; version 1 has no archive records and
# still replays and resumes (re-flying from frame 0)
FORMAT_VERSION = 2
READABLE_VERSIONS = (1, 2)
RECORD_TYPES = ("header", "command", "control", "state", "event", "snapshot", "trailer")
# Fields that differ between two flights of the same inputs by design: not compared on replay
# (a served state record is the Zenoh frame, so it also names its server: v, sim_id, scenario).
NOT_COMPARED = ("wall_time_s", "speed", "stats", "every", "v", "sim_id", "scenario")


class SessionError(Exception):
    """A session file that cannot be used: one line naming the file and the problem."""


# ----- typed validation of records (a session file is untrusted input) ---------------------
# One row per record type: field -> (accepted types, required). Fields not listed are not
# checked here (a state frame carries every output; replay compares them as recorded). A new
# record type is one more row (and one more entry of RECORD_TYPES).
INT, NUM, STR, MAP, LIST, BOOL, NIL = "int", "number", "str", "map", "list", "bool", "nil"
RECORD_FIELDS = {
    "header": {"format_version": ((INT,), True), "dt_s": ((NUM,), True),
               "frame_rate_hz": ((NUM,), True), "steps_per_frame": ((INT,), True),
               "state_every_frames": ((INT,), True), "scenario_name": ((STR,), False),
               "scenario_text": ((STR, NIL), False), "scenario_path": ((STR, NIL), False),
               "scenario_doc": ((MAP, NIL), False), "sim_id": ((STR,), False),
               "vehicle": ((STR,), False), "parent": ((STR, NIL), False),
               "start_snapshot": ((MAP,), False), "start_replay": ((MAP,), False),
               "replayable": ((BOOL,), False), "model_options": ((MAP,), False)},
    "command": {"frame": ((INT,), True), "epoch": ((INT,), False), "kind": ((STR,), True),
                "op": ((STR,), False), "value_deg": ((NUM,), False),
                "rate_deg_s": ((NUM,), False), "mode": ((STR,), False), "id": ((STR,), False),
                "origin": ((STR,), False)},
    "control": {"action": ((STR,), True), "frame": ((INT,), True), "epoch": ((INT,), False),
                "data": ((MAP,), False)},
    "state": {"frame": ((INT,), True), "epoch": ((INT,), False), "t_s": ((NUM,), True),
              "run_state": ((STR,), False)},
    "event": {"kind": ((STR,), True), "frame": ((INT,), False), "epoch": ((INT,), False),
              "t_s": ((NUM,), False), "data": ((MAP,), False)},
    "snapshot": {"frame": ((INT,), True), "epoch": ((INT,), False), "t_s": ((NUM,), False),
                 "state": ((MAP,), True)},
    "trailer": {"frames": ((INT,), False), "epoch": ((INT,), False)},
}
assert set(RECORD_FIELDS) == set(RECORD_TYPES)
# what a control action needs in its `data` to be re-flown
CONTROL_DATA = {"snapshot": {"snapshot_id": ((STR,), True)},
                "restore": {"snapshot_id": ((STR,), True)}}
# bounds on the re-fly a header can ask for
MAX_STEPS_PER_FRAME = 10_000                 # the scenario format's own limit (1 Hz, dt 1e-4 s)
MAX_STEPS_BETWEEN_STATES = 1_000_000         # state_every_frames * steps_per_frame
MAX_INDEX = 2 ** 40                          # frames and epochs
_CHECK = {INT: lambda x: isinstance(x, int) and not isinstance(x, bool),
          NUM: lambda x: isinstance(x, (int, float)) and not isinstance(x, bool),
          STR: lambda x: isinstance(x, str), MAP: lambda x: isinstance(x, dict),
          LIST: lambda x: isinstance(x, list), BOOL: lambda x: isinstance(x, bool),
          NIL: lambda x: x is None}


def _type_name(x) -> str:
    return {type(None): "nil", dict: "map", bytes: "bin"}.get(type(x), type(x).__name__)


def check_fields(rec: dict, table: dict, where: str) -> None:
    """Raise SessionError naming `where`, the field, what was expected and what was found."""
    import math

    for name, (kinds, required) in table.items():
        if name not in rec:
            if required:
                raise SessionError(f"{where}: missing {name!r}")
            continue
        x = rec[name]
        if not any(_CHECK[k](x) for k in kinds):
            raise SessionError(f"{where}: {name}: expected {' or '.join(kinds)}, got "
                               f"{_type_name(x)} {repr(x)[:40]}")
        if isinstance(x, float) and not math.isfinite(x):
            raise SessionError(f"{where}: {name}: expected a finite number, got {x}")
        if kinds == (INT,) and not 0 <= x <= MAX_INDEX:
            raise SessionError(f"{where}: {name}: expected 0..2^40, got {x}")


def check_record(rec, index: int, path: str) -> None:
    """One record of a session file: a map with a known `type` and typed fields."""
    if not isinstance(rec, dict):
        raise SessionError(f"{path}: record {index}: expected a map, got {_type_name(rec)}")
    kind = rec.get("type")
    if not isinstance(kind, str) or kind not in RECORD_FIELDS:
        raise SessionError(f"{path}: record {index}: type {repr(kind)[:40]} is not one of "
                           f"{', '.join(RECORD_FIELDS)}")
    where = f"{path}: record {index} ({kind})"
    check_fields(rec, RECORD_FIELDS[kind], where)
    if kind == "control" and rec["action"] in CONTROL_DATA:
        check_fields(rec.get("data") or {}, CONTROL_DATA[rec["action"]], where + " data")
    if kind == "header":
        _check_header(rec, where)


def _check_header(h: dict, where: str) -> None:
    spf, every = h["steps_per_frame"], h["state_every_frames"]
    if not 1 <= spf <= MAX_STEPS_PER_FRAME:
        raise SessionError(f"{where}: steps_per_frame: expected 1..{MAX_STEPS_PER_FRAME:,}, "
                           f"got {spf}")
    if every < 1 or every * spf > MAX_STEPS_BETWEEN_STATES:
        raise SessionError(f"{where}: state_every_frames: {every} frames of {spf} steps between "
                           f"recorded states; at most {MAX_STEPS_BETWEEN_STATES:,} steps")
    if not h["dt_s"] > 0 or not h["frame_rate_hz"] > 0:
        raise SessionError(f"{where}: dt_s and frame_rate_hz must be positive")
    rp = h.get("start_replay")
    if rp is not None:
        recs = rp.get("records", [])
        if not isinstance(recs, list):
            raise SessionError(f"{where}: start_replay.records: expected a list, got "
                               f"{_type_name(recs)}")
        for i, r in enumerate(recs):
            check_record(r, i, where + " start_replay")
            if r["type"] not in ("command", "control"):
                raise SessionError(f"{where} start_replay: record {i}: a {r['type']} record")
        check_fields(rp, {"epoch": ((INT,), False), "frame": ((INT,), False)},
                     where + " start_replay")
