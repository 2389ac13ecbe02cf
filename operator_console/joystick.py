"""Joystick input through pygame: axes to bank / alpha / beta commands, buttons to actions,
devices added and removed while running (hot-plug).

Axis events only record the newest position; `tick()` turns positions into commands at most
`send_rate` times a second per axis: absolute mode sends `set` when the shaped value moved
(by at least MIN_CHANGE_DEG), rate mode sends `step`s of deflection x rate x elapsed time.
"""
from __future__ import annotations

import time

from operator_console.mapping import Mapping

MIN_CHANGE_DEG = 0.01


class JoystickInput:
    def __init__(self, pygame, mapping: Mapping, pilot, display, clock=time.monotonic):
        self.pg = pygame
        self.map = mapping
        self.pilot = pilot
        self.display = display
        self.clock = clock
        self.devices: dict = {}                 # instance_id -> pygame Joystick
        self.by_axis = {a.axis: a for a in mapping.axes}
        self.position: dict = {}                # axis index -> raw position -1..1
        self._dirty: set = set()
        self._last_time: dict = {}              # command -> last send (or rate tick) time
        self._last_value: dict = {}             # command -> last absolute value sent
        self.period = 1.0 / mapping.send_rate_hz
        pygame.joystick.init()
        if pygame.joystick.get_count() == 0:
            # not an error (a joystick plugged in later is picked up), but never silent
            display.message("joystick: none connected; waiting for one (it is used as soon "
                            "as it is plugged in)")

    # ----- events --------------------------------------------------------------------------
    def handle(self, event) -> str | None:
        """Process one pygame event; returns a button's action, if any."""
        pg = self.pg
        t = event.type
        if t == pg.JOYDEVICEADDED:
            self._added(getattr(event, "device_index", None))
        elif t == pg.JOYDEVICEREMOVED:
            self._removed(getattr(event, "instance_id", None))
        elif t == pg.JOYAXISMOTION:
            ax = getattr(event, "axis", None)
            if ax in self.by_axis:
                try:
                    self.position[ax] = float(event.value)
                except (TypeError, ValueError, AttributeError):
                    return None
                self._dirty.add(ax)
        elif t == pg.JOYBUTTONDOWN:
            return self.map.buttons.get(getattr(event, "button", None))
        return None

    def _added(self, index) -> None:
        try:
            js = self.pg.joystick.Joystick(index)
            js.init()
            iid = js.get_instance_id()
        except Exception as e:          # unplugged again before we got to it, bad index
            self.display.message(f"joystick {index}: could not open ({e})")
            return
        self.devices[iid] = js
        self.display.message(f"joystick added: {js.get_name()} (instance {iid}, "
                             f"{js.get_numaxes()} axes, {js.get_numbuttons()} buttons)")

    def _removed(self, iid) -> None:
        js = self.devices.pop(iid, None)
        name = "?"
        if js is not None:
            try:
                name = js.get_name()
            except Exception:
                pass
        self.display.message(f"joystick removed: {name} (instance {iid}); "
                             f"{len(self.devices)} left, commands held")

    # ----- commands ------------------------------------------------------------------------
    def tick(self) -> None:
        now = self.clock()
        for ax, m in self.by_axis.items():
            if ax not in self.position:
                continue
            last = self._last_time.get(m.command)
            if last is not None and now - last < self.period:
                continue
            x = self.position[ax]
            if m.mode == "absolute":
                if ax not in self._dirty:
                    continue
                value = m.absolute_deg(x)
                prev = self._last_value.get(m.command)
                self._dirty.discard(ax)
                if prev is not None and abs(value - prev) < MIN_CHANGE_DEG:
                    continue
                ack = self.pilot.send(m.command, "set", round(value, 6))
                if ack is not None and ack.get("accepted"):
                    self._last_value[m.command] = value
                self._last_time[m.command] = now
            else:
                d = m.shape(x)
                if d == 0.0:
                    self._last_time.pop(m.command, None)
                    continue
                elapsed = self.period if last is None else min(now - last, 2.0 * self.period)
                self.pilot.send(m.command, "step", round(d * m.rate_deg_s * elapsed, 6))
                self._last_time[m.command] = now
