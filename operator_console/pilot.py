"""Pilot and instructor actions (from keys or buttons) to commands and controls.

Every command carries the console's origin and an id `<origin>-<n>`; the ack (or the
control's result) is shown as a message and on the status line.
"""
from __future__ import annotations

import itertools
import math
import os
from dataclasses import dataclass

from sim_server import schema
from sim_server.scenario.model import STANDARD_GRAVITY_FT_S2

SPEEDS = (0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, "max")

ACTIONS = {
    "alpha_up": "alpha up one increment",
    "alpha_down": "alpha down one increment",
    "bank_left": "bank left one increment",
    "bank_right": "bank right one increment",
    "beta_left": "sideslip left one increment",
    "beta_right": "sideslip right one increment",
    "wings_level": "bank to 0 deg",
    "mode": "take over / hand back: re-entry manual <-> gamma_hold, boost auto <-> manual",
    "abort": "abort (boost: thrust cut for good; re-entry: end the run)",
    "burn": "retro-burn: the console's delta-V at its acceleration, along minus the inertial "
            "velocity (a mission's coast phases; refused elsewhere)",
    "pause": "pause / resume",
    "faster": "speed up (0.1 .. 100x, max)",
    "slower": "speed down",
    "reset": "reset the scenario (a new epoch)",
    "quit": "quit the console (the server flies on)",
    "help": "this help",
}


@dataclass(frozen=True)
class Increments:
    alpha_deg: float = 1.0
    bank_deg: float = 5.0
    beta_deg: float = 0.5


@dataclass(frozen=True)
class BurnSetting:
    """What the burn key sends (`udoftt console --burn-delta-v/--burn-accel`): by default
    mission01's de-orbit burn, 3,500 ft/s at 1 g."""
    delta_v_ft_s: float = 3500.0
    accel_ft_s2: float = STANDARD_GRAVITY_FT_S2


def help_lines(keys: dict) -> list[str]:
    """keys: action -> key names, e.g. {"alpha_up": "Up"}."""
    return [f"  {keys.get(a, '-'):>10}  {text}" for a, text in ACTIONS.items() if a in keys]


class Pilot:
    def __init__(self, link, display, origin: str, increments: Increments = Increments(),
                 burn: BurnSetting = BurnSetting()):
        self.link = link
        self.display = display
        self.origin = origin
        self.inc = increments
        self.burn = burn
        self._ids = itertools.count(1)
        self._tag = f"{os.getpid():x}"
        self.last = ""               # "bank step +5 deg: accepted at frame 1234", for the status line
        self.last_ack: dict | None = None
        self.quit = False

    def next_id(self) -> str:
        return f"{self.origin}-{self._tag}-{next(self._ids)}"

    # ----- commands ------------------------------------------------------------------------
    def send(self, kind: str, op: str = "set", value_deg: float | None = None,
             rate_deg_s: float | None = None, mode: str | None = None, label: str = "") -> dict | None:
        from operator_console.status_line import describe_ack

        msg = {"v": schema.SCHEMA_VERSION, "id": self.next_id(), "origin": self.origin,
               "kind": kind}
        if kind in schema.COMMAND_RANGES_DEG:
            msg["op"] = op
            msg["value_deg"] = float(value_deg)
            if op == "ramp":
                msg["rate_deg_s"] = float(rate_deg_s)
        elif kind == "mode":
            msg["mode"] = mode
        elif kind == "burn":
            msg["op"] = op
            msg["delta_v_ft_s"] = float(self.burn.delta_v_ft_s)
            msg["accel_ft_s2"] = float(self.burn.accel_ft_s2)
        label = label or _label(msg)
        if self.link.server_alive is False:
            self.last = f"{label}: not sent (server gone)"
            self.display.message(f"{msg['id']} {self.last}")
            return None
        ack = self.link.command(msg)
        self.last_ack = ack
        why = self.link.why_no_reply("cmd") if ack is None else None
        self.last = f"{label}: {why or describe_ack(ack)}"
        self.display.message(f"{msg['id']} {self.last}")
        return ack

    def control(self, op: str, **fields) -> dict | None:
        label = " ".join([op] + [f"{v}" for v in fields.values()])
        if self.link.server_alive is False:
            self.last = f"{label}: not sent (server gone)"
            self.display.message(self.last)
            return None
        r = self.link.control(op, **fields)
        if r is None:
            why = self.link.why_no_reply("control")
            self.last = f"{label}: {why or 'no reply (server gone?)'}"
        elif r.get("ok"):
            self.last = f"{label}: ok ({r.get('run_state', '')} at frame {r.get('frame')})"
        else:
            self.last = f"{label}: refused: {r.get('reason', '?')}"
        self.display.message(self.last)
        return r

    # ----- actions -------------------------------------------------------------------------
    def do(self, action: str, keys: dict | None = None) -> None:
        inc = self.inc
        if action == "alpha_up":
            self.send("alpha", "step", inc.alpha_deg)
        elif action == "alpha_down":
            self.send("alpha", "step", -inc.alpha_deg)
        elif action == "bank_right":
            self.send("bank", "step", inc.bank_deg)
        elif action == "bank_left":
            self.send("bank", "step", -inc.bank_deg)
        elif action == "beta_right":
            self.send("beta", "step", inc.beta_deg)
        elif action == "beta_left":
            self.send("beta", "step", -inc.beta_deg)
        elif action == "wings_level":
            self.send("bank", "set", 0.0, label="wings level")
        elif action == "mode":
            self.send("mode", mode=next_mode(self.link.state or {}))
        elif action == "abort":
            self.send("abort")
        elif action == "burn":
            self.send("burn", "retrograde")
        elif action == "pause":
            st = self.link.state or {}
            self.control("resume" if st.get("run_state") == "paused" else "pause")
        elif action in ("faster", "slower"):
            self.control("speed", value=_next_speed((self.link.state or {}).get("speed", 1.0),
                                                    +1 if action == "faster" else -1))
        elif action == "reset":
            self.control("reset")
        elif action == "quit":
            self.quit = True
        elif action == "help":
            for line in ["keys:"] + help_lines(keys or {}):
                self.display.message(line)


def next_mode(state: dict) -> str:
    """The guidance mode the mode key switches to, from the latest state frame: a boost's
    frames carry its `phase` (schema.BOOST_STATE_FIELDS); a mission's carry the phase's core
    in `phase_core` (and the mission phase's name in `phase`)."""
    cur = state.get("guidance_mode", "")
    if state.get("phase_core", "boost" if "phase" in state else "glider") == "boost":
        return "manual" if cur == "auto" else "auto"
    return "gamma_hold" if cur == "manual" else "manual"


def _label(msg: dict) -> str:
    kind = msg["kind"]
    if kind in schema.COMMAND_RANGES_DEG:
        v = msg["value_deg"]
        text = f"{kind} {msg['op']} {v:+g} deg" if msg["op"] == "step" else f"{kind} {msg['op']} {v:g} deg"
        if msg["op"] == "ramp":
            text += f" at {msg['rate_deg_s']:g} deg/s"
        return text
    if kind == "mode":
        return f"mode {msg['mode']}"
    if kind == "burn":
        return (f"burn {msg['op']} {msg['delta_v_ft_s']:g} ft/s at "
                f"{msg['accel_ft_s2'] / STANDARD_GRAVITY_FT_S2:g} g")
    return kind


def _next_speed(current, direction: int):
    """The next speed on the ladder SPEEDS from the one in force."""
    if current == "max":
        i = len(SPEEDS) - 1
    else:
        try:
            x = float(current)
        except (TypeError, ValueError):
            x = 1.0
        if not math.isfinite(x):
            x = 1.0
        # the ladder entry nearest to the speed in force
        i = min(range(len(SPEEDS) - 1), key=lambda j: abs(math.log(SPEEDS[j] / x)) if x > 0 else j)
    i = max(0, min(len(SPEEDS) - 1, i + direction))
    return SPEEDS[i]
