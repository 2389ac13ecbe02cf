"""The fast-time driver: step a core (re-entry Simulation or BoostSimulation) to its end as
fast as it goes, feeding a pilot script at every frame boundary, recording the session and
sampling the state for a CSV. `udoftt run` uses it for both vehicles; the server and replay
drive the same cores frame by frame in their own loops.
"""
from __future__ import annotations

import csv
import math

from sim_server.core import Core


PROGRESS_EVERY_S = 10.0      # sim seconds between progress calls (each a cheap look at t_s)


def fly(sim: Core, *, script=None, recorder=None, sample=None, every_s: float = 1.0,
        warn=None, progress=None) -> None:
    """Fly `sim` to its end. `script`: a parsed sim_server.script.Script; `recorder`: a
    SessionWriter (closed at the end); `sample(sim)`: called at the start, at the first frame
    of every `every_s` of sim time and at the end; `progress(sim)`: called every
    PROGRESS_EVERY_S of sim time (it only reads the core: the frames flown are the same)."""
    feeder = None
    if script is not None:
        from sim_server.script import FastTimeScript
        feeder = FastTimeScript(sim, script, warn=warn)
        feeder.at_boundary()
    if sample is not None:
        sample(sim)
    next_t = every_s if sample is not None else math.inf
    next_p = PROGRESS_EVERY_S if progress is not None else math.inf
    # with nothing to do between samples, a core that can (the compiled kernel) steps the
    # frames in between in one call: the same frames, the same bits
    batch = feeder is None and recorder is None and hasattr(sim, "step_frames")
    while True:
        if batch:
            stop_t = min(next_t, next_p)
            n = 1 << 30 if stop_t == math.inf else max(1, sim.frame_at_or_after(stop_t) - sim.frame)
            sim.step_frames(n)
            if sim.ended:
                break
        elif not sim.step_frame():
            break
        if feeder is not None:
            feeder.at_boundary()
        if recorder is not None:
            recorder.after_frame(sim)
        if sample is not None and sim.t_s >= next_t - 1e-9:
            sample(sim)
            while next_t <= sim.t_s + 1e-9:
                next_t += every_s
        if progress is not None and sim.t_s >= next_p - 1e-9:
            progress(sim)
            while next_p <= sim.t_s + 1e-9:
                next_p += PROGRESS_EVERY_S
    if recorder is not None:
        recorder.after_frame(sim)
        recorder.close(sim)
    if sample is not None:
        sample(sim)


def write_csv(path: str, rows: list[dict]) -> None:
    """Rows of one shape (the first row's keys are the columns); raises OSError."""
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0].keys()), extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
