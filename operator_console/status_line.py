"""The one-line live status, and the console's messages.

On a terminal the status line is redrawn in place with `\\r` (at most `redraw_hz` times a
second) and messages scroll above it; not on a terminal it stays quiet: only the messages
(acks, rejections, server gone / back, script progress), one line each.
"""
from __future__ import annotations

import shutil
import sys
import time


def _num(state: dict, key: str, fmt: str, unit: str = "") -> str:
    x = state.get(key)
    if not isinstance(x, (int, float)) or isinstance(x, bool):
        return "-"
    return format(x, fmt) + unit


def describe_ack(ack: dict | None) -> str:
    if ack is None:
        return "no reply (server gone?)"
    if ack.get("accepted"):
        if "frame" in ack:
            return f"accepted at frame {ack['frame']}"
        if ack.get("at_event"):
            return f"accepted, waiting for {ack['at_event']}"
        return "accepted"
    return f"rejected: {ack.get('reason', '?')}"


def format_status(state: dict | None, last: str = "", connected: bool = True) -> str:
    """`t 185.00 s x10 running | h 207,460 ft V 22,461 ft/s gamma -0.008 ...`"""
    if state is None:
        head = "waiting for state"
    else:
        speed = state.get("speed")
        sp = "max" if speed == "max" else (f"x{speed:g}" if isinstance(speed, (int, float)) else "?")
        head = (f"t {_num(state, 't_s', '.2f')} s {sp} {state.get('run_state', '?')}"
                f"{' ' + state['guidance_mode'] if state.get('guidance_mode') not in (None, 'manual') else ''}"
                f" | h {_num(state, 'alt_ft', ',.0f')} ft V {_num(state, 'v_rel_ft_s', ',.0f')} ft/s"
                f" gamma {_num(state, 'gamma_deg', '+.3f')} alpha {_num(state, 'alpha_deg', '.2f')}"
                f" beta {_num(state, 'beta_deg', '+.2f')} bank {_num(state, 'bank_deg', '+.1f')}"
                f" q {_num(state, 'qbar_psf', '.1f')} psf Q {_num(state, 'heat_btu_ft2_s', '.0f')} BTU/ft2/s")
    if not connected:
        head = "SERVER GONE | " + head
    return head + (f" | {last}" if last else "")


class StatusDisplay:
    """Writes messages and (on a tty) the redrawn status line to `stream`."""

    def __init__(self, stream=None, redraw_hz: float = 10.0, raw_terminal: bool = False):
        self.stream = stream or sys.stdout
        try:
            self.tty = self.stream.isatty()
        except (AttributeError, ValueError):
            self.tty = False
        self.newline = "\r\n" if raw_terminal else "\n"
        self.period = 1.0 / redraw_hz
        self._last_draw = 0.0
        self._line_len = 0
        self._line = ""

    def _width(self) -> int:
        return max(20, shutil.get_terminal_size((160, 24)).columns - 1)

    def _clear(self) -> None:
        if self.tty and self._line_len:
            self.stream.write("\r" + " " * self._line_len + "\r")
            self._line_len = 0

    def message(self, text: str) -> None:
        """A line that stays (above the status line on a terminal)."""
        try:
            self._clear()
            self.stream.write(text + self.newline)
            if self.tty and self._line:
                self._draw(self._line)
            self.stream.flush()
        except (BrokenPipeError, ValueError, OSError):
            pass

    def status(self, text: str, force: bool = False) -> None:
        self._line = text
        if not self.tty:
            return
        now = time.monotonic()
        if not force and now - self._last_draw < self.period:
            return
        self._last_draw = now
        try:
            self._draw(text)
            self.stream.flush()
        except (BrokenPipeError, ValueError, OSError):
            pass

    def _draw(self, text: str) -> None:
        text = text[: self._width()]
        pad = max(0, self._line_len - len(text))
        self.stream.write("\r" + text + " " * pad)
        self._line_len = len(text)

    def close(self) -> None:
        if self.tty and self._line_len:
            try:
                self.stream.write(self.newline)
                self.stream.flush()
            except (BrokenPipeError, ValueError, OSError):
                pass
            self._line_len = 0
