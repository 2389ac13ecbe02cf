"""The frame-boundary command schedule that both stepping cores share (sim_server.simulation
for re-entry, sim_server.boost.simulation for the boost), so "a command takes effect exactly at
its frame" (docs/design.md 3) is written once.

The core provides `frame`, `ended`, `pending` (a list of (frame, seq, PendingCommand) kept
sorted), `_seq`, `events`, `end_time_s()` (the scenario's last possible sim time) and
`apply_command(kind, op, value_rad, rate_rad_s, mode, id, origin)`.

The schedule is kept sorted by insertion (bisect), never re-sorted: a flood of far-future
commands costs O(log n) comparisons each, and the server caps how many wait (schema.LIMITS).
"""
from __future__ import annotations

import bisect
import collections


class CommandQueue:
    def schedule_command(self, frame: int, command) -> int:
        """Queue a command for `frame` (>= the current frame); at the current frame it is
        applied at once, since the core is always at a frame boundary between calls."""
        if frame < self.frame:
            raise ValueError(f"frame {frame} is in the past (now {self.frame})")
        self._seq += 1
        # (frame, seq) is unique, so the tuples never compare their commands
        bisect.insort(self.pending, (frame, self._seq, command))
        self._apply_due()
        return frame

    def schedule_at_time(self, t_s: float, command) -> int:
        """Queue a command for the first frame at or after sim time t_s."""
        return self.schedule_command(self.frame_at_or_after(t_s), command)

    def horizon_frame(self) -> int:
        """The last frame the scenario can reach (its stop time or safety net): a command
        scheduled beyond it would wait for ever, and a session record beyond it is a bad file."""
        return self.frame_at_or_after(self.end_time_s())

    def pending_by_origin(self) -> collections.Counter:
        """Waiting commands that a client sent (not the scenario's own), by origin."""
        own = self.scenario_command_count()      # the scenario's commands are seq 0 .. n-1
        entries = list(self.pending) + list(getattr(self, "event_pending", ()))
        return collections.Counter(c.origin for _k, seq, c in entries if seq >= own)

    def scenario_command_count(self) -> int:
        return 0

    def _apply_due(self) -> None:
        """At a frame boundary: every command due, in the order scheduled, then the core's
        own boundary work (`_after_due`)."""
        while self.pending and self.pending[0][0] <= self.frame and not self.ended:
            _fr, _i, c = self.pending.pop(0)
            self.apply_command(c.kind, c.op, c.value_rad, c.rate_rad_s, c.mode, id=c.id,
                               origin=c.origin)
        self._after_due()

    def _after_due(self) -> None:
        pass

    def event(self, kind: str):
        """The first event of this kind, or None."""
        for e in self.events:
            if e.kind == kind:
                return e
        return None
