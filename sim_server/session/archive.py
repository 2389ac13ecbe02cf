"""The simulation archive: a session carries the core's flat snapshot every N sim seconds
(format version 2), so a rewind, `serve --resume FILE --at T` and `replay --from T` start at
the nearest snapshot at or before T instead of re-flying from 0 (the idea of REBOUND's
Simulation Archive: Rein & Tamayo 2017, MNRAS 467, 2377).

An archive record is the state a re-flight of the file has at that point (sim_server.replay),
so it is taken from the live core with what the re-flight gets from the file's own records
left out:

- commands a client or script scheduled for a later frame (or an event): the file records
  each one as applied at its frame, and the re-flight applies it there;
- `command_applied` events: the command records are the history (keeping them would make
  every archive record carry the whole command log).

Record order is the contract: every command or control record before an archive record in the
file is in its state, every one after it is not.
"""
from __future__ import annotations

DEFAULT_EVERY_S = 10.0


def is_scenario_command(cid, origin) -> bool:
    """A command of the scenario's own schedule: the core applies it by itself on a re-flight."""
    return str(cid).startswith("scenario-") and origin == "scenario"


def archive_state(sim) -> dict:
    """`sim.snapshot()` as a re-flight of its session has it at this frame boundary."""
    s = sim.snapshot()
    s["pending"] = [p for p in s["pending"] if is_scenario_command(p[2][5], p[2][6])]
    s["event_pending"] = [p for p in s["event_pending"] if is_scenario_command(p[2][5], p[2][6])]
    s["events"] = [e for e in s["events"] if e["kind"] != "command_applied"]
    return s


def comparable(state: dict) -> dict:
    """An archive state without its command sequence counter, which only orders commands due
    at one frame and counts differently in a live server and a re-flight."""
    return {k: v for k, v in state.items() if k != "seq"}


def every_frames(every_s: float | None, frame_dt_s: float) -> int:
    """Frames between archive records (0: none)."""
    if not every_s:
        return 0
    return max(1, round(every_s / frame_dt_s))


def start_index(records: list, epoch: int, frame: int) -> int | None:
    """Index of the last archive record of `epoch` at or before `frame`, or None."""
    best = None
    for i, r in enumerate(records):
        if r.get("type") == "snapshot" and r.get("epoch") == epoch and r.get("frame", 0) <= frame:
            best = i
    return best
