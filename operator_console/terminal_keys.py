"""Single keys from the terminal (termios raw mode), for keyboard mode without a display.

Raw mode: no echo, no line buffering, ^C arrives as a byte (quit), and output needs "\\r\\n"
(status_line.StatusDisplay(raw_terminal=True)). The terminal is always restored on exit.
"""
from __future__ import annotations

import os
import select
import sys

# escape sequences first (normal and application cursor mode), then single bytes
SEQUENCES = {b"\x1b[A": "UP", b"\x1b[B": "DOWN", b"\x1b[C": "RIGHT", b"\x1b[D": "LEFT",
             b"\x1bOA": "UP", b"\x1bOB": "DOWN", b"\x1bOC": "RIGHT", b"\x1bOD": "LEFT"}
SINGLE = {b" ": "SPACE", b"\r": "ENTER", b"\n": "ENTER", b"\x03": "CTRL_C", b"\x04": "CTRL_D"}

KEY_ACTIONS = {
    "UP": "alpha_up", "DOWN": "alpha_down", "LEFT": "bank_left", "RIGHT": "bank_right",
    "[": "beta_left", "]": "beta_right", "SPACE": "wings_level", "m": "mode", "X": "abort",
    "b": "burn", "p": "pause",
    "+": "faster", "=": "faster", "-": "slower", "_": "slower", "r": "reset",
    "q": "quit", "CTRL_C": "quit", "CTRL_D": "quit", "?": "help", "h": "help",
}
KEY_NAMES = {"alpha_up": "Up", "alpha_down": "Down", "bank_left": "Left",
             "bank_right": "Right", "beta_left": "[", "beta_right": "]", "wings_level": "space",
             "mode": "m", "abort": "X", "burn": "b", "pause": "p", "faster": "+", "slower": "-", "reset": "r",
             "quit": "q", "help": "?"}


def decode(data: bytes) -> list[str]:
    """Bytes read from the terminal to key names (UP, SPACE, 'p', ...)."""
    keys, i = [], 0
    while i < len(data):
        for n in (3,):
            seq = data[i:i + n]
            if seq in SEQUENCES:
                keys.append(SEQUENCES[seq])
                i += n
                break
        else:
            if data[i:i + 1] == b"\x1b" and data[i + 1:i + 2] in (b"[", b"O"):
                # another escape sequence (F-keys, ...): skip to its final byte
                j = i + 2
                while j < len(data) and not (0x40 <= data[j] <= 0x7E):
                    j += 1
                i = j + 1
                continue
            b = data[i:i + 1]
            keys.append(SINGLE.get(b, b.decode("latin-1")))
            i += 1
    return keys


class RawTerminal:
    """Context manager: the terminal on `fd` in raw mode; read_keys() polls it."""

    def __init__(self, fd: int | None = None):
        self.fd = sys.stdin.fileno() if fd is None else fd
        self.old = None

    def __enter__(self) -> "RawTerminal":
        import termios
        import tty

        self.old = termios.tcgetattr(self.fd)        # not a tty: termios.error
        tty.setraw(self.fd)
        return self

    def __exit__(self, *exc) -> None:
        import termios

        if self.old is not None:
            termios.tcsetattr(self.fd, termios.TCSADRAIN, self.old)
            self.old = None

    def read_keys(self, timeout: float = 0.0) -> list[str]:
        if not select.select([self.fd], [], [], timeout)[0]:
            return []
        try:
            data = os.read(self.fd, 1024)
        except OSError:
            return ["CTRL_D"]
        if not data:                                # end of input: treat as quit
            return ["CTRL_D"]
        return decode(data)


class TerminalInput:
    """Keyboard mode on a terminal: key names to pilot actions."""

    def __init__(self, term: RawTerminal):
        self.term = term
        self.key_names = KEY_NAMES

    def poll(self) -> list[str]:
        return [KEY_ACTIONS[k] for k in self.term.read_keys(0.0) if k in KEY_ACTIONS]
