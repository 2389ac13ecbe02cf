"""Events as one terminal line each, and clock slips summarised instead of one line per slip.

Used by the console (its status display) and by `udoftt serve` (its terminal), so a server, a
console and the demo word an event the same way.
"""
from __future__ import annotations

import math

# a mission's own events (docs/model/missions.md), worded by mission_event_text
MISSION_EVENTS = ("phase", "handover", "burn_start", "burn_end", "burn_refused",
                  "entry_interface")
SHOWN = ("first_altitude_minimum", "first_altitude_maximum", "command_applied",
         "paused", "resumed", "reset", "restored", "speed", "end", "limit_heating",
         "limit_qbar", "limit_load_factor", "mach_floor", "staging", "perigee_radius_reached",
         "orbit_achieved", "out_of_fuel", "guidance_mode", "abort", "cutoff") + MISSION_EVENTS


def mission_event_text(kind: str, d: dict) -> str:
    """The words of a mission event's data (`udoftt run mission01`'s table, the console and
    the server's terminal)."""
    if kind == "phase":
        return f"{d.get('phase')} ({d.get('core')}; ends on {d.get('ends_on')})"
    if kind == "handover":
        r, v = d.get("pos_eci_ft") or (0.0,), d.get("vel_eci_ft_s") or (0.0,)
        return (f"{d.get('from')} -> {d.get('to')} on {d.get('reason')}: |r| "
                f"{math.sqrt(sum(c * c for c in r)):,.0f} ft, |V| "
                f"{math.sqrt(sum(c * c for c in v)):,.1f} ft/s")
    if kind == "burn_start":
        return (f"{float(d.get('delta_v_ft_s', 0.0)):,.1f} ft/s {d.get('direction')} at "
                f"{float(d.get('accel_ft_s2', 0.0)):.2f} ft/s^2 "
                f"({float(d.get('duration_s', 0.0)):.2f} s)")
    if kind == "burn_end":
        return (f"{float(d.get('delta_v_ft_s', 0.0)):,.1f} ft/s delivered in "
                f"{d.get('steps')} steps")
    if kind == "burn_refused":
        return f"{d.get('reason')} [{d.get('id', '')}]"
    if kind == "entry_interface":
        return (f"{float(d.get('alt_ft', 0.0)):,.0f} ft, gamma "
                f"{float(d.get('gamma_deg', 0.0)):+.3f} deg")
    raise KeyError(kind)

SLIP_EVERY_S = 5.0
"""A live slip summary comes at most this often."""


def describe_event(e: dict) -> str | None:
    """One line for an event record (a state of `udoftt/<id>/events`), or None if not shown."""
    kind = e.get("kind")
    if kind not in SHOWN:
        return None
    d = e.get("data") if isinstance(e.get("data"), dict) else {}
    at = f"t {float(e.get('t_s', 0.0)):.2f} s, frame {e.get('frame')}"
    if kind in MISSION_EVENTS:
        return f"{kind.replace('_', ' ')} ({at}): {mission_event_text(kind, d)}"
    if kind == "command_applied":
        what = d.get("kind", "?")
        if what in ("alpha", "beta", "bank"):
            what += f" {d.get('op')} {float(d.get('value_deg', 0.0)):g} deg"
        elif what == "mode":
            what += f" {d.get('mode')}"
        elif what == "burn":
            what += f" {d.get('op')}"
        return f"applied ({at}): {what} by {d.get('origin') or '?'} [{d.get('id', '')}]"
    if kind in ("first_altitude_minimum", "first_altitude_maximum"):
        return f"{kind.replace('_', ' ')} ({at}): h {float(d.get('alt_ft', 0.0)):,.0f} ft"
    if kind == "end":
        return f"end of scenario ({at}): {d.get('reason', '?')}"
    if kind.startswith("limit_"):
        side = "above" if d.get("above") else "below"
        return f"{kind} ({at}): {side} {d.get('limit')} ({float(d.get('value', 0.0)):.1f})"
    if kind == "mach_floor":
        return (f"mach floor ({at}): Mach {float(d.get('mach', 0.0)):.3f}; the trimmed "
                f"aerodynamics are held at M = {d.get('floor', 2)} from here")
    if d.get("detail"):
        return f"{kind} ({at}): {d['detail']}"
    who = d.get("origin")
    extra = f" value {d.get('value')}" if kind == "speed" else ""
    return f"{kind}{extra} ({at})" + (f" by {who}" if who else "")


class SlipSummary:
    """Counts `clock_slip` events; says what they mean at most every SLIP_EVERY_S, and at the
    end. A slip: the frames fell further behind the wall clock than the server catches up, so
    the clock was restarted and sim time now lags the wall by that much (times the speed)."""

    def __init__(self, every_s: float = SLIP_EVERY_S):
        self.every_s = every_s
        self.total = 0
        self.worst_s = 0.0
        self.lag_s = 0.0                 # wall seconds given up, summed over the slips
        self._since = 0
        self._last_said = None

    def add(self, e: dict) -> None:
        d = e.get("data") if isinstance(e.get("data"), dict) else {}
        late = float(d.get("lateness_s", 0.0) or 0.0)
        self.total += 1
        self._since += 1
        self.worst_s = max(self.worst_s, late)
        self.lag_s += late

    def _line(self, head: str) -> str:
        return (f"{head}: {self.total:,} in all, worst {self.worst_s:.2f} s late; the sim has "
                f"fallen {self.lag_s:.1f} s of wall time behind real time. This machine cannot "
                "keep up at this speed: try a lower --speed (or fewer programs beside it)")

    def due(self, now: float) -> str | None:
        """The live line, if slips came since the last one and it is time; else None."""
        if not self._since:
            return None
        if self._last_said is not None and now - self._last_said < self.every_s:
            return None
        n, self._since, self._last_said = self._since, 0, now
        return self._line(f"clock slips: {n:,} since the last note")

    def final(self) -> str | None:
        return self._line("clock slips") if self.total else None


class TerminalEvents:
    """`udoftt serve`'s terminal: each shown event as a line, clock slips summarised, and at
    the end of the flight what the server does next."""

    def __init__(self, exit_at_end: bool, out=None, clock=None):
        import sys
        import time
        self.exit_at_end = exit_at_end
        self.out = out or (lambda line: print(line, file=sys.stdout, flush=True))
        self.clock = clock or time.monotonic
        self.slips = SlipSummary()

    def __call__(self, e: dict) -> None:
        if e.get("kind") == "clock_slip":
            self.slips.add(e)
            note = self.slips.due(self.clock())
            if note:
                self.out(note)
            return
        text = describe_event(e)
        if text:
            self.out(text)
        if e.get("kind") == "end":
            final = self.slips.final()
            if final:
                self.out(final)
            self.out("the flight has ended: exiting" if self.exit_at_end else
                     "the flight has ended: the server stays up with its final state (for "
                     "panels, snapshots and reset) until Ctrl-C; --exit-at-end exits instead")

    def close(self) -> None:
        final = self.slips.final()
        if final and self.slips._since:
            self.out(final)
