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
    fast_time.fly(sim, script=script, recorder=recorder, sample=sample, every_s=every_s,
                  warn=lambda m: print(m, file=sys.stderr))
    if recorder is not None and recorder.failed:
        raise UserError(f"--out: recording stopped: {recorder.failed} (the file replays up to "
                        "its last complete record)", code=3)
    if rows:
        try:
            fast_time.write_csv(out, rows)
        except OSError as e:
            raise UserError(f"--out {out}: {e.strerror}", code=3) from None
