"""A bounded outbox: the loop hands over events, acks and control replies, and one thread
sends them, so a subscriber that does not read (a congested link: a Zenoh put with congestion
control BLOCK waits for it) delays that thread, never a frame.

Full (the thread is blocked on a congested link): the message is dropped and counted; the
loop does not wait.
"""
from __future__ import annotations

import collections
import threading


class Outbox:
    def __init__(self, capacity: int, on_drop):
        self._q: collections.deque = collections.deque()
        self._capacity = capacity
        self._on_drop = on_drop
        self._cv = threading.Condition()
        self._closed = False
        self._thread = threading.Thread(target=self._run, name="udoftt-outbox", daemon=True)
        self._thread.start()

    def send(self, fn, *args) -> None:
        """Queue `fn(*args)` (a put or a reply); never blocks."""
        with self._cv:
            if self._closed or len(self._q) >= self._capacity:
                dropped = True
            else:
                self._q.append((fn, args))
                self._cv.notify()
                dropped = False
        if dropped:
            self._on_drop()

    def _run(self) -> None:
        while True:
            with self._cv:
                while not self._q and not self._closed:
                    self._cv.wait()
                if not self._q:
                    return
                fn, args = self._q.popleft()
            try:
                fn(*args)
            except Exception:       # the asker or the session went away: nothing to do
                pass

    def close(self, timeout_s: float) -> None:
        """Send what is queued for at most `timeout_s`, then give up (a blocked link)."""
        with self._cv:
            self._closed = True
            self._cv.notify()
        self._thread.join(timeout_s)
