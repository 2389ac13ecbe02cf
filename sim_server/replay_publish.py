"""`udoftt replay FILE --publish`: a recording re-published on Zenoh as if it were live.

Panels and consoles see it as a server with the same keys: state frames at their recorded
sim times (scaled by the speed factor), events, a status queryable and `control` with pause,
resume, speed and seek. A replay takes no commands: every `cmd` is answered with a rejection.
"""
from __future__ import annotations

import bisect
import collections
import os
import signal
import threading
import time

import msgpack

from sim_server import schema
from sim_server.bus import BusError, Sourced, open_session, public_endpoints
from sim_server.server.validate import Rejected, parse_control
from sim_server.version import __version__


def publish(session, args) -> int:
    from sim_server.cli.errors import UserError
    from sim_server.cli.serve_cmd import _security, _speed

    speed = _speed(args.speed) or 100.0
    header = session.header
    sim_id = getattr(args, "id", None) or header.get("sim_id") or header.get("scenario_name")
    listen = getattr(args, "listen", None) or [schema.DEFAULT_ENDPOINT]
    states = session.of_type("state")
    events = session.of_type("event")
    if not states:
        raise UserError(f"{session.path}: no state frames to publish")
    times = [s.get("t_s", 0.0) for s in states]
    security = _security(args)
    try:
        z = open_session(listen, getattr(args, "connect", None) or (), security=security)
    except BusError as e:
        raise UserError(f"zenoh: {e}", e.code) from None
    k = lambda s: schema.key(sim_id, s)  # noqa: E731
    pub_state = Sourced(z.declare_publisher(k("state")))      # the panel checks the source
    pub_events = Sourced(z.declare_publisher(k("events")))
    controls: collections.deque = collections.deque()
    st = {"i": 0, "paused": False, "speed": speed, "stop": False}

    def reply(q, msg):
        try:
            q.reply(q.key_expr, msgpack.packb(msg, use_bin_type=True))
        except Exception:
            pass
        finally:
            try:
                q.drop()              # finalise now: the asker's get() ends at once
            except Exception:
                pass

    def on_cmd_query(q):
        reply(q, {"v": 1, "id": "", "accepted": False, "reason": "a replay does not take commands"})

    def on_cmd_put(_s):
        z.put(k("ack"), msgpack.packb({"v": 1, "id": "", "accepted": False,
                                       "reason": "a replay does not take commands"}))

    def on_control(q):
        try:
            c = parse_control(q.payload.to_bytes() if q.payload is not None else b"")
        except Rejected as e:
            return reply(q, {"v": 1, "ok": False, "reason": str(e)})
        controls.append((c, q))

    def status():
        s = states[min(st["i"], len(states) - 1)]
        return {"v": 1, "sim_id": sim_id, "scenario": header.get("scenario_name"), "replay": True,
                "vehicle": header.get("vehicle", schema.VEHICLE_GLIDER),
                "model_options": header.get("model_options") or {},
                "session_file": os.path.basename(session.path), "t_s": s.get("t_s"), "frame": s.get("frame"),
                "epoch": s.get("epoch"), "speed": st["speed"],
                "run_state": ("paused" if st["paused"] else
                              "ended" if st["i"] >= len(states) else "running"),
                "rate_hz": header.get("frame_rate_hz"), "dt_s": header.get("dt_s"), "every": 1,
                "software_version": __version__, "endpoints": public_endpoints(listen), "snapshots": []}

    for key in (k("cmd"), k("cmd/*")):          # cmd/<name>: an authenticated sender
        z.declare_queryable(key, on_cmd_query)
        z.declare_subscriber(key, on_cmd_put)
    for key in (k("control"), k("control/*")):
        z.declare_queryable(key, on_control)
    z.declare_queryable(k("status"), lambda q: reply(q, status()))
    token = z.liveliness().declare_token(k("alive/server"))  # noqa: F841
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    print(f"udoftt replay: publishing {session.path} as sim id {sim_id} on "
          f"{', '.join(public_endpoints(listen))} "
          f"at {st['speed']:g}x", flush=True)
    ev_i = 0
    start_t = getattr(args, "from_t", None)
    if start_t is not None:              # --from T: as a seek to T before the first frame
        st["i"] = min(bisect.bisect_left(times, start_t), len(states) - 1)
        ev_i = bisect.bisect_left([e.get("t_s", 0.0) for e in events], start_t)
    t_wall0, t_sim0 = time.monotonic(), times[st["i"]]
    while not stop.is_set():
        while controls:
            c, q = controls.popleft()
            if c.op == "pause":
                st["paused"] = True
            elif c.op == "resume":
                st["paused"] = False
            elif c.op == "speed":
                st["speed"] = c.speed or 100.0
            elif c.op == "seek":
                st["i"] = min(bisect.bisect_left(times, c.speed), len(states) - 1)
                ev_i = bisect.bisect_left([e.get("t_s", 0.0) for e in events], c.speed)
            elif c.op == "stop":
                stop.set()
            else:
                reply(q, {"v": 1, "ok": False, "reason": f"{c.op}: not available in a replay"})
                continue
            t_wall0, t_sim0 = time.monotonic(), times[st["i"]]
            reply(q, {"v": 1, "ok": True, "op": c.op, **{x: status()[x] for x in ("t_s", "frame", "epoch", "run_state")}})
        if st["paused"] or st["i"] >= len(states):
            time.sleep(0.02)            # at the end it stays up, so a panel can seek back
            continue
        s = states[st["i"]]
        due = t_wall0 + (s.get("t_s", 0.0) - t_sim0) / st["speed"]
        now = time.monotonic()
        if now < due:
            time.sleep(min(0.02, due - now))
            continue
        msg = {k2: v for k2, v in s.items() if k2 != "type"}
        msg.update(v=schema.SCHEMA_VERSION, sim_id=sim_id, scenario=header.get("scenario_name"),
                   speed=st["speed"], run_state=s.get("run_state", "running"), replay=True)
        pub_state.put(msgpack.packb(msg, use_bin_type=True))
        while ev_i < len(events) and events[ev_i].get("t_s", 0.0) <= s.get("t_s", 0.0):
            e = {k2: v for k2, v in events[ev_i].items() if k2 != "type"}
            pub_events.put(msgpack.packb({"v": 1, **e}, use_bin_type=True))
            ev_i += 1
        st["i"] += 1
    z.close()
    return 0
