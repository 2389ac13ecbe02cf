"""`udoftt demo`: the README's main job, on one headless machine.

Starts a server on Case III (flown as `case2` plus the console's scripted 185 s bank step, as
docs/design.md 3 says), the scripted console and the panel with the web viewer; prints
the viewer's URL; waits for the flight to end; prints the Table 5.1 summary and where the
session and the .rrd were saved. Every part is a separate process, as in a real installation.
`udoftt demo boost` does the same for Martinsen's trajectory 1 with a console takeover
(scenarios/scripts/boost_takeover.script) and prints the achieved orbit.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

from sim_server import schema


def add_parser(sub) -> None:
    p = sub.add_parser("demo", help="server + scripted console + panel (web viewer) on Case III",
                       description="Fly Case III in a few minutes: a server, the scripted console "
                       "and the rerun panel (web viewer); save the session and the .rrd; print "
                       "the Table 5.1 summary. `demo boost`: Martinsen's boost to orbit with a "
                       "console takeover; prints the achieved orbit.")
    p.add_argument("what", nargs="?", default="reentry", choices=sorted(DEMOS),
                   help="reentry (default): Case III; boost: trajectory 1 with a takeover")
    p.add_argument("--speed", default=None, metavar="X",
                   help="speed factor (default 10 for re-entry: Case III's 2,149 s take about "
                   "3.6 minutes, and with the panel beside it 20x already overloads two cores; "
                   "2 for the boost's 216 s)")
    p.add_argument("--listen", default=schema.DEFAULT_ENDPOINT, metavar="EP",
                   help=f"the server's Zenoh endpoint (default {schema.DEFAULT_ENDPOINT}, "
                   "loopback only; tcp/0.0.0.0:7447 in Docker)")
    p.add_argument("--insecure", action="store_true",
                   help="let the demo's server listen beyond loopback without TLS and "
                   "authentication (inside a container, whose published ports you choose)")
    p.add_argument("--web-bind", default="127.0.0.1", metavar="ADDR",
                   help="address for the web viewer and rerun gRPC (default loopback)")
    p.add_argument("--out", default="demo", metavar="DIR", help="where to save the session and .rrd")
    p.add_argument("--no-panel", action="store_true", help="skip the panel")
    p.add_argument("--grpc-port", default="9876", metavar="PORT", help="the panel's rerun gRPC port")
    p.add_argument("--web-port", default="9090", metavar="PORT", help="the panel's web viewer port")
    p.set_defaults(func=run)


# what each demo flies: (served scenario, script, .rrd name, speed)
DEMOS = {"reentry": ("case2", "case3.script", "case3.rrd", "10"),
         "boost": ("boost01", "boost_takeover.script", "boost01.rrd", "2")}


def _udoftt(*args):
    return [sys.executable, "-m", "sim_server", *args]


# A server's first start on a machine (or after an upgrade) compiles its kernels before it
# listens: 13 s on the lightly loaded 2-core VM, about a minute when it is shared
# (docs/kernel.md, The on-disk cache). The demo waits for its own server as long as that process
# lives, up to FIRST_START_S, and says why after SAY_WAITING_S.
FIRST_START_S = 300.0
SAY_WAITING_S = 5.0


def _wait_status(ep: str, sim_id: str, proc, timeout: float = FIRST_START_S, say=print,
                 try_s: float = 2.0) -> None:
    """Until the demo's own server answers a status request: a client session tried every
    `try_s` while the server's process lives, `timeout` seconds in all."""
    from sim_server.bus import BusError, client_session
    from sim_server.cli.errors import UserError

    t0 = time.monotonic()
    said = False
    z = None
    try:
        while True:
            if proc.poll() is not None:
                raise UserError("demo: the server exited at start (see its message above)", 3)
            waited = time.monotonic() - t0
            if z is None:
                try:
                    z = client_session(ep, wait_s=try_s)
                except BusError as e:
                    waited = time.monotonic() - t0
                    if e.code == 2 or waited >= timeout:
                        raise UserError(f"demo: the server did not come up within {waited:.0f} s: "
                                        f"{e}", e.code) from None
                    if not said and waited >= SAY_WAITING_S:
                        say("demo: waiting for the server: its first start compiles the kernels "
                            "(about a minute on a small machine; later starts take a second or two)")
                        said = True
                continue
            if list(z.get(schema.key(sim_id, "status"), timeout=1.0)):
                return
            if waited >= timeout:
                raise UserError(f"demo: the server did not answer within {waited:.0f} s", 3)
            time.sleep(0.2)
    finally:
        if z is not None:
            z.close()


def run(args) -> int:
    from sim_server.cli.errors import UserError
    from sim_server.cli.serve_cmd import _speed

    scenario, script_name, rrd_name, default_speed = DEMOS[args.what]
    args.speed = args.speed or default_speed
    _speed(args.speed)
    os.makedirs(args.out, exist_ok=True)
    sessions = os.path.join(args.out, "sessions")
    rrd = os.path.join(args.out, rrd_name)
    script = _script_path(script_name)
    sim_id = "demo"
    # clients connect to loopback even when the server listens on all interfaces (Docker)
    connect = args.listen.replace("0.0.0.0", "127.0.0.1").replace("[::]", "[::1]")
    procs = []

    def stop_all(*_a):
        for p in procs[::-1]:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in procs[::-1]:
            try:
                p.wait(20)
            except subprocess.TimeoutExpired:
                p.kill()

    server = subprocess.Popen(_udoftt("serve", scenario, "--id", sim_id, "--listen", args.listen,
                                      "--speed", args.speed, "--paused", "--exit-at-end",
                                      "--quiet", "--sessions-dir", sessions,
                                      *(["--insecure"] if args.insecure else [])))
    procs.append(server)
    try:
        _wait_status(connect, sim_id, server)
        time.sleep(0.5)
        if server.poll() is not None:       # another server answered for it (port in use)
            raise UserError(f"demo: the server could not start on {args.listen} (see above)", 3)
        if not args.no_panel:
            panel = subprocess.Popen(_udoftt("panel", "--connect", connect, "--id", sim_id,
                                             "--web", "--web-bind", args.web_bind, "--save", rrd,
                                             "--grpc-port", args.grpc_port,
                                             "--web-port", args.web_port))
            procs.append(panel)
            time.sleep(3.0)        # the panel subscribes before the flight starts
            if panel.poll() is not None:
                raise UserError("demo: the panel could not start (see above)", 3)
        console = subprocess.Popen(_udoftt("console", "--connect", connect, "--id", sim_id,
                                           "--script", script, "--origin", "demo-script",
                                           "--resume"))
        procs.append(console)
        server.wait()
        try:
            console_rc = console.wait(30)
        except subprocess.TimeoutExpired:
            console.terminate()            # the flight is over; the console may stop
            console.wait(10)
            console_rc = 0
        time.sleep(2.0)            # let the panel log the last frames
    except KeyboardInterrupt:
        print("demo: interrupted", file=sys.stderr)
        stop_all()
        return 130
    finally:
        stop_all()
    files = sorted(f for f in os.listdir(sessions) if f.endswith(".msgpack")) if os.path.isdir(sessions) else []
    if not files:
        raise UserError("demo: no session was recorded", 3)
    session_path = os.path.join(sessions, files[-1])
    (_boost_summary if args.what == "boost" else _summary)(session_path)
    print(f"\nsession: {session_path}")
    if not args.no_panel:
        for line in recording_hints(rrd, session_path, args.web_bind):
            print(line)
    if console_rc not in (0, None):
        print(f"demo: the console exited with {console_rc}", file=sys.stderr)
        return 3
    return 0


def recording_hints(rrd: str, session_path: str, web_bind: str = "127.0.0.1") -> list[str]:
    """The demo's closing lines: where the panel's recording is and how to look at it, with a
    display or on a headless host (a browser elsewhere, through an ssh tunnel)."""
    host = "127.0.0.1" if web_bind in ("0.0.0.0", "::") else web_bind
    return [f"panel recording: {rrd}",
            f"  with a display:   rerun {rrd}",
            f"  on a headless host: rerun --web-viewer --bind {host} --web-viewer-port 9090 {rrd}",
            "    and open the URL it prints in a browser (from another machine: "
            "ssh -L 9090:127.0.0.1:9090 -L 9876:127.0.0.1:9876 HOST first);",
            f"    or redraw the session: udoftt panel --session {session_path} --web"]


def _script_path(name: str) -> str:
    from sim_server.scenario.loader import shipped_scenarios_dir

    return str(shipped_scenarios_dir() / "scripts" / name)


def _boost_summary(path: str) -> None:
    import math

    from sim_server.session.reader import read_session

    s = read_session(path)
    doc = s.header.get("scenario_doc") or {}
    print("\nBoost, trajectory 1 (events):")
    for e in s.of_type("event"):
        if e.get("kind") in ("command_applied", "no_attitude_control"):
            continue
        d = e.get("data") or {}
        print(f"{e.get('t_s', 0.0):10.2f} s  {e.get('kind')}"
              + (f": {d['detail']}" if d.get("detail") else ""))
    end = [e for e in s.of_type("event") if e.get("kind") == "end"]
    if end and end[-1]["data"].get("reason") == "orbit":
        d = end[-1]["data"]
        from sim_server.units import parse_quantity
        a_t = parse_quantity(doc["target"]["semimajor_axis"], "length")
        e_t = doc["target"]["eccentricity"]
        i_t = math.degrees(parse_quantity(doc["target"]["inclination"], "angle"))
        print(f"achieved a {d['a_ft']:,.0f} ft ({100 * (d['a_ft'] / a_t - 1):+.3f} %), e "
              f"{d['e']:.5f} ({d['e'] - e_t:+.5f}), i {d['i_deg']:.4f} deg "
              f"({d['i_deg'] - i_t:+.4f}); |V_go| at cut-off {d['vgo_ft_s']:.2f} ft/s")
    else:
        print(f"no orbit: {end[-1]['data'].get('reason') if end else 'the flight did not end'}")


def _summary(path: str) -> None:
    from sim_server.cli.run_cmd import EVENT_COLUMNS
    from sim_server.session.reader import read_session

    s = read_session(path)
    rows = []
    for e in s.of_type("event"):
        if e.get("kind") in ("first_altitude_minimum", "first_altitude_maximum") and e.get("epoch", 0) == 0:
            rows.append((e["kind"].replace("_altitude_", " ").replace("first ", "first "), e["data"]))
        if e.get("kind") == "end" and "last_above" in e.get("data", {}):
            rows.append(("end (last above)", e["data"]["last_above"]))
            rows.append(("end (crossing)", e["data"]["crossing"]))
    print("\nCase III (Table 5.1 events):")
    print(f"{'':18}" + "".join(f"{c[0]:>14}" for c in EVENT_COLUMNS))
    for label, o in rows:
        print(f"{label:18}" + "".join(f"{fmt.format(o[key]):>14}" for _, key, fmt in EVENT_COLUMNS))
