"""`udoftt replay FILE`: re-fly a recorded session and compare, or re-publish it."""
from __future__ import annotations

from sim_server.bus_security import add_server_options

import math
import sys


def add_parser(sub) -> None:
    p = sub.add_parser("replay", help="replay a recorded session (--verify: re-fly and compare)",
                       description="Re-simulate a session file from its header and applied "
                       "commands and compare every recorded state frame (exact by default).")
    p.add_argument("file", help="a session file (.msgpack)")
    p.add_argument("--verify", action="store_true", help="re-fly and compare every state frame")
    p.add_argument("--tolerance", type=float, default=0.0, metavar="X",
                   help="relative tolerance per field (cross-platform use); default exact")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="perturb a scenario value before re-flying (e.g. model.g0=\"32.2 ft/s^2\")")
    p.add_argument("--from", dest="from_t", type=float, metavar="T",
                   help="start at sim time T (of the last epoch): --verify re-flies from the "
                   "nearest archive snapshot at or before T, --publish starts there")
    p.add_argument("--kernel", choices=("python", "numba"),
                   help="stepping kernel (default: $UDOFTT_KERNEL, else numba when installed)")
    p.add_argument("--publish", action="store_true", help="re-publish the recording on Zenoh")
    p.add_argument("--speed", default="1", metavar="X", help="with --publish: speed factor")
    p.add_argument("--to-rrd", metavar="FILE", help="write the panel's views to an .rrd file")
    p.add_argument("--listen", action="append", metavar="EP", help="with --publish: Zenoh endpoint")
    p.add_argument("--connect", action="append", default=[], metavar="EP",
                   help="with --publish: a router to connect to; repeatable")
    p.add_argument("--id", metavar="NAME", help="with --publish: sim id (default: the recorded one)")
    add_server_options(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from sim_server.cli.errors import UserError
    from sim_server.replay import describe_mismatch, verify
    from sim_server.scenario.loader import ScenarioError
    from sim_server.session.format import SessionError
    from sim_server.session.reader import read_session

    if not (args.verify or args.publish or args.to_rrd):
        raise UserError("replay: say what to do: --verify, --publish or --to-rrd FILE")
    if args.from_t is not None and not (math.isfinite(args.from_t) and args.from_t >= 0.0):
        raise UserError(f"--from: expected sim seconds >= 0, got {args.from_t}")
    if not (math.isfinite(args.tolerance) and 0.0 <= args.tolerance < 1.0):
        raise UserError(f"--tolerance: expected 0 <= X < 1, got {args.tolerance}")
    try:
        session = read_session(args.file)
    except SessionError as e:
        raise UserError(str(e)) from None
    if session.header.get("replayable") is False:    # written by a build before boost replay
        raise UserError(f"{args.file}: recorded by udoftt {session.header.get('software_version')}"
                        ", which marked its boost sessions as not replayable; fly it again with "
                        "this build", 3)
    if session.torn_bytes:
        print(f"{args.file}: torn last record ({session.torn_bytes} bytes) ignored", file=sys.stderr)
    status = 0
    if args.verify:
        tty = sys.stderr.isatty()
        prog = (lambda n, tot: print(f"\rcompared {n}/{tot} frames", end="", file=sys.stderr)) if tty else None
        try:
            res = verify(session, args.tolerance, args.set, progress=prog, from_t_s=args.from_t)
        except ScenarioError as e:
            raise UserError(f"{args.file}: recorded scenario: {e}") from None
        except SessionError as e:
            raise UserError(str(e)) from None
        except Exception as e:      # noqa: BLE001 - exit 1 means "differs", never "crashed"
            raise UserError(f"{args.file}: unexpected error while re-flying: "
                            f"{type(e).__name__}: {str(e)[:120]} (please report it)", 3) from None
        if tty:
            print("\r" + " " * 40 + "\r", end="", file=sys.stderr)
        if res.mismatch is not None:
            for line in describe_mismatch(res, args.file):
                print(line)
            return 1
        if res.frames_compared == 0:
            raise UserError(f"{args.file}: no state frame to compare: nothing was verified")
        mode = "exactly" if args.tolerance == 0.0 else f"within {args.tolerance:g}"
        start = f" from t = {res.start_t_s:g} s" if res.start_t_s > 0.0 else ""
        print(f"{args.file}: {res.frames_compared} state frames re-flown{start} {mode} "
              f"(scenario {res.scenario.name}, {_n(len(session.of_type('command')), 'command')})")
    if args.to_rrd:
        from sim_server.cli.main import main as udoftt_main
        rc = udoftt_main(["panel", "--session", args.file, "--save", args.to_rrd])
        if rc:
            return rc
        print(f"wrote {args.to_rrd}")
    if args.publish:
        from sim_server.replay_publish import publish
        status = publish(session, args)
    return status


def _n(k: int, word: str) -> str:
    """'1 command', '5 commands'."""
    return f"{k:,} {word}{'' if k == 1 else 's'}"
