"""`udoftt panel`: the rerun instrument panel (instruments/), live over Zenoh or from a session."""
from __future__ import annotations

import math
import sys

from sim_server import schema
from sim_server.bus_security import add_client_options


def add_parser(sub) -> None:
    p = sub.add_parser(
        "panel", help="instrument panel in rerun: h-V corridor, footprint, attitude",
        description="Subscribe to a server's state and events (or read a session file) and log "
        "the pilot's displays to rerun on the sim_time timeline: h-V corridor with the flown "
        "and predicted path, footprint map with the predicted landing point, attitude (3-D and "
        "ADI), time series and events; for a boost (martinsen_1968) the altitude-velocity "
        "display, the ground track with the osculating orbit's predicted track, attitude, "
        "time series and events. Sinks can be combined.")
    p.add_argument("--connect", metavar="EP", help=f"Zenoh endpoint of the server or a router "
                   f"(default {schema.DEFAULT_ENDPOINT})")
    p.add_argument("--id", metavar="NAME", help="sim id (default: the only server found)")
    p.add_argument("--session", metavar="FILE", help="read a session file instead of Zenoh")
    p.add_argument("--scenario", metavar="NAME",
                   help="live: the scenario the server flies, when its session file is not "
                   "readable from here (default: the server's session header, else its "
                   "scenario name)")
    p.add_argument("--spawn", action="store_true", help="start a native rerun viewer")
    p.add_argument("--viewer", metavar="URL",
                   help="push to a running viewer, e.g. rerun+http://127.0.0.1:9876/proxy")
    p.add_argument("--web", action="store_true",
                   help="host a gRPC server and a web viewer, print the URL")
    p.add_argument("--web-bind", default="127.0.0.1", metavar="ADDR",
                   help="address the gRPC server and the web viewer bind (default 127.0.0.1)")
    p.add_argument("--grpc-port", type=int, default=9876, metavar="PORT",
                   help="rerun gRPC port for --web and --spawn (default 9876)")
    p.add_argument("--web-port", type=int, default=9090, metavar="PORT",
                   help="web viewer port (default 9090)")
    p.add_argument("--save", metavar="F.rrd", help="write a .rrd file")
    p.add_argument("--predict-every", type=float, metavar="S",
                   help="predictor refresh: wall seconds live (default 3; boost 1), sim seconds "
                   "from a session (default 60; boost 5)")
    p.add_argument("--display-every", type=float, default=0.5, metavar="S",
                   help="from a session: sim seconds between displays of the attitude, ADI, "
                   "h-V point and map position (default 0.5; the series get every frame)")
    p.add_argument("--until", type=float, metavar="S",
                   help="from a session: stop at sim time S (e.g. for a mid-flight picture)")
    p.add_argument("--no-predict", action="store_true", help="no predictor (no footprint)")
    p.add_argument("--exit-at-end", action="store_true",
                   help="live: exit once the server's run has ended")
    p.add_argument("--duration", type=float, metavar="S", help="live: exit after S wall seconds")
    p.add_argument("--serve-for", type=float, metavar="S",
                   help="with --web from a session: keep serving S seconds, then exit "
                   "(default: until interrupted)")
    add_client_options(p)
    p.set_defaults(func=panel)


def _positive(name: str, x):
    from sim_server.cli.errors import UserError
    if x is not None and not (math.isfinite(x) and x > 0):
        raise UserError(f"{name}: expected a positive number, got {x}")
    return x


def _dropped_line(dropped) -> str:
    """What the panel refused to draw (instruments/source.py: not the schema, not the
    watched server's session), by reason."""
    why = ", ".join(f"{k}: {v}" for k, v in dropped.most_common())
    return f"panel: dropped {sum(dropped.values())} frames" + (f" ({why})" if why else "")


def panel(args) -> int:
    import os

    from sim_server.cli.errors import UserError

    for name in ("predict_every", "display_every", "duration", "serve_for", "until"):
        _positive("--" + name.replace("_", "-"), getattr(args, name))
    for name in ("grpc_port", "web_port"):
        v = getattr(args, name)
        if not 1 <= v <= 65535:
            raise UserError(f"--{name.replace('_', '-')}: expected 1..65535, got {v}")
    if args.session and (args.connect or args.id):
        raise UserError("--session reads a file: it cannot be combined with --connect or --id")
    if not (args.save or args.spawn or args.viewer or args.web):
        raise UserError("no output: give --save F.rrd, --spawn, --viewer URL or --web")
    if args.session and not os.path.exists(args.session):
        raise UserError(f"--session {args.session}: no such file")

    from instruments import panel as panel_mod
    from instruments.logging_sinks import Sinks
    from instruments.models import FlightModel

    def check_vehicle(src, where):
        if not panel_mod.vehicle_of(src).glider_limits:   # no h-V corridor: the panel needs none
            return
        scenario = src.scenario
        try:
            FlightModel.from_scenario(scenario)
        except ValueError as e:            # e.g. an NESC rigid body: no glider corridor
            raise UserError(f"{where}: {e}") from None

    def say(msg):
        print(msg, flush=True)

    if args.session:
        from instruments.source import SessionSource
        src = SessionSource(args.session)
        check_vehicle(src, args.session)
        if src.torn_bytes:
            say(f"panel: {args.session}: ignored a torn last record ({src.torn_bytes} bytes)")
        sinks = Sinks(save=args.save, spawn=args.spawn, viewer=args.viewer, web=args.web,
                      web_bind=args.web_bind, grpc_port=args.grpc_port, web_port=args.web_port,
                      log=say)
        try:
            p = panel_mod.run_session(src, sinks, predict_every_s=args.predict_every,
                                      display_every_s=args.display_every,
                                      predict=not args.no_predict, until_s=args.until, log=say)
            c = p.counts
            say(f"panel: {args.session}: {c['states']} states, {c['displays']} displays, "
                f"{c['predictions']} predictions, {c['events']} events"
                + (f" -> {args.save}" if args.save else ""))
            if src.dropped:
                say(_dropped_line(src.dropped))
            if args.web:
                import rerun as rr
                rr.get_global_data_recording().flush()
                stop = panel_mod.StopFlag()
                say("panel: serving the web viewer; Ctrl-C to stop")
                stop.event.wait(args.serve_for)
        finally:
            import rerun as rr
            rr.disconnect()
            sinks.close()
        return 0

    from instruments.source import ZenohSource
    from sim_server.cli.console_cmd import client_security
    src = ZenohSource(args.connect, args.id, args.scenario, security=client_security(args))
    sinks = None
    try:
        check_vehicle(src, f"udoftt/{src.sim_id}")
        sinks = Sinks(save=args.save, spawn=args.spawn, viewer=args.viewer, web=args.web,
                      web_bind=args.web_bind, grpc_port=args.grpc_port, web_port=args.web_port,
                      compact=True, log=say)
        say(f"panel: watching udoftt/{src.sim_id} ({src.scenario.name})")
        p = panel_mod.run_live(src, sinks, predict_every_s=args.predict_every,
                               predict=not args.no_predict, exit_at_end=args.exit_at_end,
                               duration_s=args.duration, log=say)
        c = p.counts
        say(f"panel: {c['states']} states ({c['series']} to the series), {c['displays']} "
            f"displays, {c['predictions']} predictions, {c['events']} events")
        say(_dropped_line(src.dropped))
    finally:
        import rerun as rr
        rr.disconnect()
        if sinks is not None:
            sinks.close()
        src.close()
    sys.stdout.flush()
    return 0
