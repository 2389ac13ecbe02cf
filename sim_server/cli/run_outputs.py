"""`run --out`: a replayable session (.msgpack) or a CSV time history, for every vehicle."""
from __future__ import annotations

import sys

from sim_server import fast_time


def fly_to_outputs(sim, scenario, doc, out, script, every_s, row, header_extra=None) -> None:
    """Fly a core in fast time (sim_server.fast_time) with `--out`: a session when it ends in
    .msgpack (header from `scenario`, `doc` and `header_extra`), else rows `row(sim)` every
    `every_s` written as CSV. A file that cannot be written is exit 3."""
    from sim_server.cli.errors import UserError

    recorder = None
    if out and out.endswith(".msgpack"):
        from sim_server.session.writer import SessionWriter
        try:
            recorder = SessionWriter.create(out, scenario, sim, driver="run", doc=doc,
                                            extra=header_extra)
        except OSError as e:
            raise UserError(f"--out {out}: {e.strerror}", code=3) from None
    rows: list[dict] = []
    sample = (lambda s: rows.append(row(s))) if out and out.endswith(".csv") else None
    shown = TerminalProgress(scenario.name) if sys.stderr.isatty() else None
    fast_time.fly(sim, script=script, recorder=recorder, sample=sample, every_s=every_s,
                  warn=lambda m: print(m, file=sys.stderr), progress=shown)
    if shown is not None:
        shown.done()
    if recorder is not None and recorder.failed:
        raise UserError(f"--out: recording stopped: {recorder.failed} (the file replays up to "
                        "its last complete record)", code=3)
    if rows:
        try:
            fast_time.write_csv(out, rows)
        except OSError as e:
            raise UserError(f"--out {out}: {e.strerror}", code=3) from None
        print(f"wrote {out}: {len(rows):,} rows every {every_s:g} s", file=sys.stderr)
    elif recorder is not None:
        print(f"wrote {out}: a session of {sim.frame:,} frames (udoftt replay {out} --verify)",
              file=sys.stderr)


class TerminalProgress:
    """`run` on a terminal: one line, rewritten at most twice a wall second, with sim time,
    frames and the speed against the wall clock; cleared when the flight ends."""

    def __init__(self, name: str, stream=None):
        import time
        self._clock = time.monotonic
        self.name = name
        self.stream = stream or sys.stderr
        self.start = self._clock()
        self.shown_at = self.start

    def __call__(self, sim) -> None:
        now = self._clock()
        if now - self.shown_at < 0.5:
            return
        self.shown_at = now
        wall = now - self.start
        self.stream.write(f"\r{self.name}: t {sim.t_s:,.0f} s sim, frame {sim.frame:,}, "
                          f"{wall:.0f} s wall ({sim.t_s / max(wall, 1e-9):,.0f}x real time)  ")
        self.stream.flush()

    def done(self) -> None:
        if self.shown_at > self.start:                 # something was shown: clear the line
            self.stream.write("\r\033[K")
            self.stream.flush()
