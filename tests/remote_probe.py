"""A client for the remote tests, run inside a test's network namespace: it uses the panel's
and the console's own connection code (instruments.source.ZenohSource,
operator_console.client.connect) with the same security options as `udoftt console`.

    python remote_probe.py watch EP SECONDS [security options]   -> {"states": n, "forged": m}
    python remote_probe.py forge EP SECONDS SIM_ID [security]    -> {"sent": n}
    python remote_probe.py ask EP OPS [security]                 -> {"results": [...]}

OPS is a comma list: pause, resume, cmd (bank set 30 deg), raw-cmd-as-NAME and raw-control
(a put/query on keys other than the identity's own, which the access control must drop).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import msgpack  # noqa: E402

from sim_server.bus_security import add_client_options, security_from_args  # noqa: E402

FORGED_T_S = -12345.0          # a sim time no real frame has


def watch(args, sec):
    from instruments.source import ZenohSource
    src = ZenohSource(args.endpoint, None, None, security=sec)
    states = forged = forged_events = 0
    end = time.monotonic() + args.seconds
    while time.monotonic() < end:
        got, events = src.drain()
        states += len(got)
        forged += sum(1 for s in got if s.get("forged") or s.get("t_s") == FORGED_T_S)
        forged_events += sum(1 for e in events if e.get("forged"))
        time.sleep(0.05)
    src.close()
    return {"states": states, "forged": forged, "forged_events": forged_events,
            "sim_id": src.sim_id}


def forge(args, sec):
    from sim_server.bus import client_session
    z = client_session(args.endpoint, security=sec)
    key = f"udoftt/{args.sim_id}/state"
    pub = z.declare_publisher(key)
    n = 0
    end = time.monotonic() + args.seconds
    while time.monotonic() < end:
        pub.put(msgpack.packb({"v": 1, "forged": True, "t_s": FORGED_T_S, "frame": 10**9,
                               "epoch": 0, "alt_ft": 1.0, "v_rel_ft_s": 1.0}))
        z.put(f"udoftt/{args.sim_id}/events", msgpack.packb({"v": 1, "kind": "end", "forged": True}))
        n += 1
        time.sleep(0.02)
    z.close()
    return {"sent": n}


def ask(args, sec):
    from operator_console.client import connect
    z, link, st = connect(args.endpoint, None, "probe", wait_s=10.0, security=sec)
    time.sleep(0.5)                     # the server's liveliness token arrives
    out = []
    for op in args.ops.split(","):
        t0 = time.monotonic()
        if op in ("pause", "resume"):
            r = link.control(op)
            why = link.why_no_reply("control") if r is None else None
        elif op == "cmd":
            r = link.command({"v": 1, "id": f"probe-{len(out)}", "origin": link.origin,
                              "kind": "bank", "op": "set", "value_deg": 30.0})
            why = link.why_no_reply("cmd") if r is None else None
        elif op.startswith("raw-cmd-as-") or op == "raw-control":
            suffix = (f"cmd/{op.removeprefix('raw-cmd-as-')}" if op != "raw-control" else "control")
            key = f"udoftt/{link.sim_id}/{suffix}"
            body = ({"v": 1, "id": f"probe-{len(out)}", "origin": "forged", "kind": "bank",
                     "op": "set", "value_deg": -30.0} if op != "raw-control" else
                    {"v": 1, "op": "pause", "origin": "forged"})
            z.put(key, msgpack.packb(body))
            replies = list(z.get(key, payload=msgpack.packb(body), timeout=2.0))
            r = [x.ok is not None for x in replies] or None
            why = None
        else:
            raise SystemExit(f"unknown op {op}")
        out.append({"op": op, "reply": r, "why": why, "s": round(time.monotonic() - t0, 3),
                    "origin": link.origin})
    link.close()
    z.close()
    return {"results": out, "sim_id": st["sim_id"]}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("what", choices=["watch", "forge", "ask"])
    p.add_argument("endpoint")
    p.add_argument("arg")
    p.add_argument("sim_id", nargs="?")
    add_client_options(p)
    args = p.parse_args()
    sec = security_from_args(args, server=False)
    if args.what == "ask":
        args.ops = args.arg
        res = ask(args, sec)
    else:
        args.seconds = float(args.arg)
        res = watch(args, sec) if args.what == "watch" else forge(args, sec)
    print(json.dumps(res), flush=True)


if __name__ == "__main__":
    main()
