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
