"""One predictor refresh (landing point + footprint), inline or in a background process.

Live, the refresh runs in a child process (multiprocessing, spawn) at a lower CPU priority
(nice +10), so neither the panel's render loop nor the server waits for it; the panel submits
the newest state when the child is idle and a refresh is due, and logs the result at the sim
time of the state it was computed from. From a session file the refresh runs inline at fixed
sim-time intervals, so the .rrd is deterministic.
"""
from __future__ import annotations

import multiprocessing as mp
import os
from dataclasses import dataclass

import numpy as np

from instruments import footprint
from instruments.models import FlightModel
from instruments.predictor import StartState, end_altitude, schedule_after


@dataclass(frozen=True)
class Config:
    dt_s: float = 5.0
    banks_deg: tuple = footprint.DEFAULT_BANKS_DEG
    alphas_deg: tuple = footprint.DEFAULT_ALPHAS_DEG


def refresh(model: FlightModel, scenario, state: dict, events_seen=(), cfg: Config = Config()):
    """The footprint (with the nominal landing as `nominal`) from a state frame, or None when
    the state is already at or below the end altitude."""
    end_alt = end_altitude(scenario)
    if float(state["alt_ft"]) <= end_alt:
        return None
    start = StartState.from_frame(state)
    fp = footprint.compute(model, start, end_alt_ft=end_alt, banks_deg=cfg.banks_deg,
                           alphas_deg=cfg.alphas_deg, dt_s=cfg.dt_s, nominal=True,
                           schedule=schedule_after(scenario, start.t_s, events_seen),
                           events_seen=tuple(events_seen))
    # the sweep's histories are not displayed: keep the result small for the pipe
    p = fp.prediction
    p.hist_t = np.zeros(0)
    p.hist_alt = p.hist_v = p.hist_lat = p.hist_lon = np.zeros((0, p.n))
    return fp


@dataclass
class Refresh:
    """The glider's job for a Worker: `refresh` of a state (model None: the scenario's)."""
    scenario: object
    cfg: Config = Config()
    model: FlightModel | None = None

    def __call__(self, state: dict, events_seen):
        if self.model is None:              # built once, in the child
            self.model = FlightModel.from_scenario(self.scenario)
        return refresh(self.model, self.scenario, state, events_seen, self.cfg)


def _child(conn, job) -> None:
    try:
        os.nice(10)
    except OSError:
        pass
    while True:
        try:
            msg = conn.recv()
        except EOFError:
            return
        if msg is None:
            return
        state, events_seen = msg
        try:
            conn.send((state, job(state, events_seen), None))
        except Exception as e:            # report, keep serving
            conn.send((state, None, f"{type(e).__name__}: {e}"))


class Worker:
    """A background predictor process; one refresh in flight at a time."""

    def __init__(self, scenario, cfg: Config = Config(), model: FlightModel | None = None,
                 job=None):
        """job: a picklable callable (state, events_seen) -> result; default the glider's
        Refresh of `scenario` (a mission's de-orbit planner brings its own)."""
        ctx = mp.get_context("spawn")
        self.conn, child = ctx.Pipe()
        job = job or Refresh(scenario, cfg, model)
        self.proc = ctx.Process(target=_child, args=(child, job), daemon=True,
                                name="udoftt-predictor")
        self.proc.start()
        child.close()
        self.busy = False

    def submit(self, state: dict, events_seen) -> bool:
        if self.busy or not self.proc.is_alive():
            return False
        self.conn.send((state, tuple(events_seen)))
        self.busy = True
        return True

    def poll(self):
        """(state, footprint or None, error or None) when a refresh has finished, else None."""
        if not self.busy or not self.conn.poll():
            return None
        self.busy = False
        return self.conn.recv()

    def close(self) -> None:
        try:
            self.conn.send(None)
        except (OSError, BrokenPipeError):
            pass
        self.proc.join(3)
        if self.proc.is_alive():
            self.proc.terminate()
            self.proc.join(3)
