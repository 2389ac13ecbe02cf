"""The console's main loop: one thread, a fixed tick, every input polled at the tick.

Each tick: take the newest state; report the server gone / back (its liveliness token
`alive/server`) and what the server's events say (who applied what, pause, reset, the
end; clock slips summarised, sim_server.event_text); poll the keyboard (pygame window or terminal), the joystick and the script; redraw the
status line. Killing the console leaves the server flying: it holds nothing the server needs.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

from operator_console.pilot import BurnSetting, Increments, Pilot
from operator_console.status_line import StatusDisplay, format_status
from sim_server.event_text import SlipSummary, describe_event

TICK_S = 0.02
KEYS_HELP = ("arrows alpha/bank, [ ] sideslip, space wings level, m mode, X abort, b burn, "
             "p pause, +/- speed, r reset, q quit, ? help")
END_EVENT_WAIT_S = 1.0      # at the end, how long an exiting console waits for the end's event


@dataclass
class Options:
    script: object = None           # sim_server.script.Script
    resume: bool = False
    keyboard: str | None = None     # None | "window" | "terminal"
    mapping: object = None          # operator_console.mapping.Mapping
    increments: Increments = Increments()
    burn: BurnSetting = BurnSetting()   # what the burn key (b) or a burn button sends
    exit_at_end: bool | None = None  # default: scripted-only consoles exit at the end


class Console:
    """One console on one server link. `tick()` does one round; `run()` loops."""

    def __init__(self, link, opts: Options, display: StatusDisplay | None = None,
                 terminal=None, pygame=None):
        from operator_console.scripted import ScriptPlayer

        self.link = link
        self.opts = opts
        self.display = display or StatusDisplay()
        self.pilot = Pilot(link, self.display, link.origin, opts.increments, opts.burn)
        self.player = (ScriptPlayer(opts.script, link, self.display, link.origin, opts.resume)
                       if opts.script is not None else None)
        self.terminal = terminal
        self.pg = pygame
        self.window = None
        self.joystick = None
        self.key_names = {}
        if opts.keyboard == "window":
            from operator_console.keyboard import PygameKeyboard
            self.window = PygameKeyboard(pygame)
            self.key_names = self.window.key_names
        elif opts.keyboard == "terminal":
            self.key_names = terminal.key_names
        if opts.mapping is not None:
            from operator_console.joystick import JoystickInput
            self.joystick = JoystickInput(pygame, opts.mapping, self.pilot, self.display)
        self.ended = False
        # the end is seen in a state frame first: its event comes through the server's outbox
        # thread a moment later, so a console that exits at the end waits for it (a bounded
        # time) to print the end's line
        self.ended_since = None
        self.end_event_seen = False
        self.gone_since = None
        self.slips = SlipSummary()
        interactive = opts.keyboard is not None or opts.mapping is not None
        self.exit_at_end = opts.exit_at_end if opts.exit_at_end is not None else (
            self.player is not None and not interactive)

    # ----- one round ---------------------------------------------------------------------
    def tick(self) -> bool:
        """Returns False when the console should stop."""
        link = self.link
        st = link.poll_state()
        if st is not None:
            self.ended = st.get("run_state") == "ended"
        while link.events:
            e = link.events.popleft()
            if e.get("kind") == "end":
                self.ended = True
                self.end_event_seen = True
            if e.get("kind") == "clock_slip":
                self.slips.add(e)                # summarised below, not one line each
                continue
            text = describe_event(e)
            if text:
                self.display.message(text)
        slip_note = self.slips.due(time.monotonic())
        if slip_note:
            self.display.message(slip_note)
        while link.presence:
            alive = link.presence.popleft()
            if alive and self.gone_since is not None:
                s = link.status() or {}
                self.display.message(f"server back: udoftt/{link.sim_id} (t {float(s.get('t_s', 0.0)):.2f} s, "
                                     f"frame {s.get('frame')}, epoch {s.get('epoch')}, "
                                     f"{s.get('run_state', '?')})")
                self.gone_since = None
                if s.get("run_state") != "ended":
                    self.ended = False
            elif not alive and self.gone_since is None:
                self.gone_since = time.monotonic()
                if self.ended:
                    # the flight is over and its server has gone: that is a normal finish
                    self.display.message(f"server finished: udoftt/{link.sim_id} (the flight "
                                         "had ended)")
                else:
                    self.display.message(f"server gone: udoftt/{link.sim_id} (waiting for it to "
                                         "come back; nothing acked is sent again)")
        actions = []
        if self.pg is not None and (self.window is not None or self.joystick is not None):
            for ev in self.pg.event.get():
                a = None
                if self.window is not None:
                    a = self.window.handle(ev)
                if a is None and self.joystick is not None:
                    a = self.joystick.handle(ev)
                if a is not None:
                    actions.append(a)
        if self.terminal is not None:
            actions += self.terminal.poll()
        for a in actions:
            self.pilot.do(a, self.key_names)
        if self.joystick is not None:
            self.joystick.tick()
        if self.player is not None:
            self.player.tick(link.state)
        last = self.pilot.last or (self.player.last if self.player else "")
        line = format_status(link.state, last, connected=self.gone_since is None)
        self.display.status(line)
        if self.window is not None:
            self.window.draw([line[:150], line[150:300], KEYS_HELP])
        if self.pilot.quit:
            return False
        if self.player is not None and self.player.denied and self.exit_at_end:
            return False
        if not self.ended:
            self.ended_since, self.end_event_seen = None, False
        elif self.ended_since is None:
            self.ended_since = time.monotonic()
        if (self.exit_at_end and self.ended and not self.end_event_seen
                and time.monotonic() - self.ended_since < END_EVENT_WAIT_S):
            return True
        if self.exit_at_end and self.ended:
            if self.player is not None and not self.player.done:
                self.display.message("script: the scenario ended before the rest of the script "
                                     "could be sent")
            return False
        return True

    def run(self) -> int:
        if self.opts.keyboard is not None:
            self.display.message(f"keyboard: {KEYS_HELP}")
        nxt = time.monotonic()
        while self.tick():
            nxt += TICK_S
            delay = nxt - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            else:
                nxt = time.monotonic()
        final = self.slips.final()
        if final:
            self.display.message(final)
        self.display.close()
        if self.player is not None and self.player.denied:
            return 3                    # the script could not be flown: not permitted
        return 0
