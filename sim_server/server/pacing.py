"""Wall-clock pacing: absolute deadlines from a monotonic clock, sleep then spin.

Frame n of a paced stretch is due at `t0 + n * period / speed`. The loop sleeps until about
1 ms before the deadline and spins the rest. Policy for overruns (a frame that starts more
than one period late): frames are stepped back to back to catch up, at most `max_catch_up`
frames behind; beyond that the clock is slipped (the schedule restarts from now) and the slip
is reported, so sim time stays honest about what the wall clock allowed.
"""
from __future__ import annotations

import time

SPIN_S = 0.001


class Pacer:
    def __init__(self, rate_hz: float, speed: float | None = 1.0, max_catch_up: int = 25):
        self.period_s = 1.0 / rate_hz
        self.speed = speed                   # None: as fast as possible
        self.max_catch_up = max_catch_up
        self.overruns_total = 0
        self.overruns_consecutive = 0
        self.slips = 0
        self._restart()

    def _restart(self) -> None:
        self._t0 = time.monotonic()
        self._n = 0

    def set_speed(self, speed: float | None) -> None:
        self.speed = speed
        self._restart()

    def resume(self) -> None:
        """After a pause or a single step: a new schedule from now."""
        self._restart()

    def frame_period_wall_s(self) -> float:
        return 0.0 if self.speed is None else self.period_s / self.speed

    def wait_for_next(self, poll=None) -> tuple[float, bool] | None:
        """Block until the next frame is due. Returns (lateness_s, slipped).

        `poll` is called while sleeping (at most every ~5 ms) so the caller can service its
        queues; if it returns True the wait ends early (e.g. a pause or stop arrived), the
        frame is not counted and None is returned. Once the frame is due it is stepped
        whatever arrives: a stream of controls cannot starve the frames.
        """
        if self.speed is None:
            self._n += 1
            return 0.0, False
        per = self.period_s / self.speed
        deadline = self._t0 + self._n * per
        now = time.monotonic()
        while now < deadline - SPIN_S:
            if poll is not None and poll():
                return None
            time.sleep(min(0.005, deadline - SPIN_S - now))
            now = time.monotonic()
        while now < deadline:
            time.sleep(0)               # spin, but hand the GIL to Zenoh's callback threads
            now = time.monotonic()
        lateness = now - deadline
        slipped = False
        if lateness > per:
            self.overruns_total += 1
            self.overruns_consecutive += 1
            if lateness > self.max_catch_up * per:
                self.slips += 1
                slipped = True
                self._t0 = now
                self._n = 0
        else:
            self.overruns_consecutive = 0
        self._n += 1
        return lateness, slipped
