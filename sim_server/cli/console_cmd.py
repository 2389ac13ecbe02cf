"""`udoftt console`: the operator console (operator_console/): status, script, keyboard, joystick."""
from __future__ import annotations

import math
import re
import signal
import sys

from sim_server import schema
from sim_server.bus_security import add_client_options

_ORIGIN_RE = re.compile(r"^[A-Za-z0-9_.:@+-]{1,64}$")
_ID_RE = re.compile(r"^[A-Za-z0-9_.:@+-]{1,128}$")


def add_parser(sub) -> None:
    p = sub.add_parser("console", help="operator console: live status, scripts, keyboard, joystick",
                       description="Connect to a server, show a one-line live status and send "
                       "commands from a script, the keyboard (a pygame window, or the terminal "
                       "without a display) or a joystick. Several consoles can fly one server; "
                       "every command carries --origin.")
    p.add_argument("--connect", metavar="EP", default=schema.DEFAULT_ENDPOINT,
                   help=f"Zenoh endpoint of the server or a router (default {schema.DEFAULT_ENDPOINT})")
    p.add_argument("--id", metavar="NAME", help="sim id of the server (default: the only one "
                   "answering udoftt/*/status)")
    p.add_argument("--script", metavar="FILE", help="send a pilot script "
                   "(scenarios/scripts/*.script; the language of `udoftt run --script`)")
    p.add_argument("--resume", action="store_true", help="with --script: resume a paused server "
                   "once the script's first lines are acked (time-tagged lines are then in "
                   "place before the flight reaches them)")
    p.add_argument("--keyboard", action="store_true", help="keyboard input: a pygame window with "
                   "a display, else the terminal's keys")
    p.add_argument("--joystick", metavar="MAP", help="joystick input with a mapping file "
                   "(TOML; `default` for bank on axis 0, alpha on axis 1, button 0 wings level)")
    p.add_argument("--origin", default="pilot", metavar="NAME",
                   help="who this console is, sent with every command (default pilot); with --user "
                   "or a client certificate, the authenticated name instead")
    p.add_argument("--alpha-step", type=float, default=1.0, metavar="DEG",
                   help="alpha increment of the up/down keys (default 1 deg)")
    p.add_argument("--bank-step", type=float, default=5.0, metavar="DEG",
                   help="bank increment of the left/right keys (default 5 deg)")
    p.add_argument("--beta-step", type=float, default=0.5, metavar="DEG",
                   help="sideslip increment of the [ ] keys (default 0.5 deg)")
    p.add_argument("--burn-delta-v", default="3500 ft/s", metavar="DV",
                   help="the burn key's (b) delta-V, e.g. \"3500 ft/s\" or \"1 km/s\" (default "
                   "3500 ft/s): a retrograde retro-burn in a mission's coast phases")
    p.add_argument("--burn-accel", default="1 g", metavar="A",
                   help="the burn key's acceleration, e.g. \"1 g\" or \"32.2 ft/s^2\" (default 1 g)")
    p.add_argument("--wait", type=float, default=5.0, metavar="S",
                   help="how long to look for the server at start (default 5 s)")
    add_client_options(p)
    p.set_defaults(func=console)


def _check_increment(name: str, x: float, kind: str):
    from sim_server.cli.errors import UserError
    lo, hi = schema.COMMAND_RANGES_DEG[kind]
    if not (math.isfinite(x) and 0.0 < x <= hi - lo):
        raise UserError(f"--{name}: expected 0 < DEG <= {hi - lo:g}, got {x:g}")


def _burn_setting(args):
    """--burn-delta-v and --burn-accel, in the wire protocol's ranges (exit 2 otherwise)."""
    from operator_console.pilot import BurnSetting
    from sim_server.cli.errors import UserError
    from sim_server.scenario.model import STANDARD_GRAVITY_FT_S2
    from sim_server.units import QuantityError, parse_quantity

    try:
        dv = parse_quantity(args.burn_delta_v, "speed")
    except QuantityError as e:
        raise UserError(f"--burn-delta-v: {e}") from None
    try:
        acc = parse_quantity(args.burn_accel, "acceleration")
    except QuantityError as e:
        raise UserError(f"--burn-accel: {e}") from None
    if not 0.0 < dv <= schema.BURN_MAX_DELTA_V_FT_S:
        raise UserError(f"--burn-delta-v: {dv:g} ft/s is outside 0 < dV <= "
                        f"{schema.BURN_MAX_DELTA_V_FT_S:g} ft/s")
    if not 0.0 < acc <= schema.BURN_MAX_ACCEL_G * STANDARD_GRAVITY_FT_S2:
        raise UserError(f"--burn-accel: {acc:g} ft/s^2 is outside 0 < a <= "
                        f"{schema.BURN_MAX_ACCEL_G:g} g")
    return BurnSetting(dv, acc)


def console(args) -> int:
    from operator_console.app import Console, Options
    from operator_console.client import ConsoleError, connect
    from operator_console.mapping import DEFAULT, MappingError, load_mapping
    from operator_console.pilot import Increments
    from operator_console.status_line import StatusDisplay
    from sim_server.cli.errors import UserError
    from sim_server.script import ScriptError, read_script

    # everything the user gave is checked before anything is sent
    if not _ORIGIN_RE.match(args.origin):
        raise UserError(f"--origin: expected 1-64 letters, digits or _.:@+-, got {args.origin!r}")
    if args.id is not None and not _ID_RE.match(args.id):
        raise UserError(f"--id: expected letters, digits or _.:@+-, got {args.id!r}")
    _check_increment("alpha-step", args.alpha_step, "alpha")
    _check_increment("bank-step", args.bank_step, "bank")
    _check_increment("beta-step", args.beta_step, "beta")
    burn = _burn_setting(args)
    if not (math.isfinite(args.wait) and 0.0 <= args.wait <= 3600.0):
        raise UserError(f"--wait: expected 0..3600 s, got {args.wait:g}")
    if args.resume and not args.script:
        raise UserError("--resume: only with --script")
    script = None
    if args.script:
        try:
            script = read_script(args.script)
        except ScriptError as e:
            raise UserError(str(e)) from None
    mapping = None
    if args.joystick:
        try:
            mapping = DEFAULT if args.joystick == "default" else load_mapping(args.joystick)
        except MappingError as e:
            raise UserError(str(e)) from None
    keyboard = None
    if args.keyboard:
        from operator_console.sdl import display_available
        if display_available():
            keyboard = "window"
        elif sys.stdin.isatty():
            keyboard = "terminal"
        else:
            raise UserError("--keyboard: no display for a window (DISPLAY) and standard input "
                            "is not a terminal")
    pygame = None
    if keyboard == "window" or mapping is not None:
        from operator_console.sdl import PygameMissing, import_pygame
        try:
            pygame = import_pygame(headless=keyboard != "window")
        except PygameMissing as e:
            raise UserError(str(e), 3) from None

    security = client_security(args)
    signal.signal(signal.SIGTERM, _terminated)     # clean up (terminal mode, Zenoh) on kill
    try:
        z, link, st = connect(args.connect, args.id, args.origin, wait_s=args.wait,
                              security=security)
    except ConsoleError as e:
        raise UserError(str(e), e.code) from None
    opts = Options(script=script, resume=args.resume, keyboard=keyboard, mapping=mapping,
                   increments=Increments(args.alpha_step, args.bank_step, args.beta_step),
                   burn=burn)
    try:
        if keyboard == "terminal":
            from operator_console.terminal_keys import RawTerminal, TerminalInput
            with RawTerminal() as term:
                display = StatusDisplay(raw_terminal=True)
                _hello(display, st, args, link)
                return Console(link, opts, display, terminal=TerminalInput(term),
                               pygame=pygame).run()
        display = StatusDisplay()
        _hello(display, st, args, link)
        return Console(link, opts, display, pygame=pygame).run()
    finally:
        link.close()
        try:
            z.close()
        except Exception:
            pass
        if pygame is not None:
            pygame.quit()


def client_security(args):
    """A client's security options, checked (exit 2 on bad ones)."""
    from sim_server.bus import BusError
    from sim_server.bus_security import security_from_args
    from sim_server.cli.errors import UserError
    try:
        return security_from_args(args, server=False)
    except BusError as e:
        raise UserError(str(e), 2) from None


def _terminated(signum, frame):
    raise SystemExit(128 + signum)


def _hello(display, st: dict, args, link) -> None:
    display.message(f"udoftt console: {link.origin} on udoftt/{st['sim_id']} ({st.get('scenario')}: "
                    f"{st.get('run_state')}, t {float(st.get('t_s', 0.0)):.2f} s) via {args.connect}")
