"""Through a router: command latency and frame delivery, plain vs TLS vs TLS + ACL, one run.

    python bench/bench_remote.py [--seconds 20] [--commands 300]

For each of the three set-ups, on loopback: `udoftt router` (plain tcp/; tls/ with a users
file; tls/ with a users file and roles), `udoftt serve case3` at 1x, 100 Hz connected to the
router (as the `server` identity where there are roles), and in this process a console's own
connection (operator_console.client.connect, as a pilot) that
- times `--commands` command round trips (a `cmd` query until its ack), and
- counts the state frames that arrive over `--seconds` against the frames the server stepped
  (frame numbers: every missing one is a gap).
The three set-ups run one after another in the same run, so their ratios are comparable; the
machine is shared, so the absolute figures are not.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from bench_realtime import free_port, pct  # noqa: E402  (bench/ is the script's folder)

ROLES = '[users]\nsrv = "server"\nalice = "pilot"\n'


def udoftt(*args, log):
    return subprocess.Popen([sys.executable, "-m", "sim_server", *args], cwd=ROOT, stdout=log,
                            stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)


def wait_line(path, text, timeout=60.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        with open(path) as f:
            if text in f.read():
                return
        time.sleep(0.1)
    raise SystemExit(f"{text!r} not in {path}")


def one(kind, tmp, certs, seconds, n_cmds):
    from operator_console.client import connect
    from sim_server.bus_security import BusSecurity

    port = free_port()
    tls = kind != "plain"
    ep = f"{'tls' if tls else 'tcp'}/127.0.0.1:{port}"
    c = lambda n: os.path.join(certs, n)      # noqa: E731
    pw = lambda u: open(c(f"password-{u}.txt")).read().strip()   # noqa: E731
    srv_ep = f"tcp/127.0.0.1:{free_port()}"
    s_args = ["serve", "case3", "--no-record", "--id", "bench", "--listen", srv_ep]
    # plain: the router connects to the loopback server (README); secured: the server connects
    # to the router as its `server` identity (docs/remote-operation.md)
    r_args = ["router", "--listen", ep] + (["--connect", srv_ep] if not tls else [])
    if tls:
        s_args += ["--connect", ep]
        r_args += ["--tls-cert", c("router.pem"), "--tls-key", c("router-key.pem"),
                   "--tls-ca", c("ca.pem"), "--users", c("users.txt")]
        s_args += ["--tls-ca", c("ca.pem"), "--user", "srv", "--password-file", c("password-srv.txt")]
    if kind == "tls+acl":
        r_args += ["--roles", c("roles.toml")]
    logs = [open(os.path.join(tmp, f"{kind}-{w}.log"), "w") for w in ("router", "serve")]
    procs = [udoftt(*r_args, log=logs[0])]
    wait_line(logs[0].name, "udoftt router: listening")
    procs.append(udoftt(*s_args, log=logs[1]))
    wait_line(logs[1].name, "udoftt serve:")
    sec = BusSecurity(tls_ca=c("ca.pem"), user="alice", password=pw("alice")) if tls else None
    try:
        z, link, _st = connect(ep, "bench", "alice", wait_s=30.0, security=sec)
        frames: list[int] = []
        lock = threading.Lock()

        def on_state(sample):
            import msgpack
            d = msgpack.unpackb(sample.payload.to_bytes())
            with lock:
                frames.append(d["frame"])
        sub = z.declare_subscriber("udoftt/bench/state", on_state)
        time.sleep(1.0)
        with lock:
            frames.clear()
        time.sleep(seconds)
        with lock:
            got = sorted(set(frames))
        sub.undeclare()
        lat = []
        for i in range(n_cmds):
            t0 = time.perf_counter()
            ack = link.command({"v": 1, "id": f"b{i}", "origin": "alice", "kind": "bank",
                                "op": "set", "value_deg": float(i % 60)})
            dt = time.perf_counter() - t0
            if ack is None or not ack.get("accepted"):
                raise SystemExit(f"{kind}: command {i} not accepted: {ack}")
            lat.append(dt * 1e3)
        link.close()
        z.close()
    finally:
        for p in procs[::-1]:
            p.terminate()
            p.wait(20)
        for f in logs:
            f.close()
    span = got[-1] - got[0] + 1 if got else 0
    return {"setup": kind, "frames_received": len(got), "frames_stepped": span,
            "delivery": len(got) / span if span else 0.0,
            "cmd_p50_ms": pct(lat, 0.5), "cmd_p99_ms": pct(lat, 0.99), "cmd_max_ms": max(lat)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--commands", type=int, default=300)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        certs = os.path.join(tmp, "certs")
        subprocess.run([sys.executable, "-m", "sim_server", "certs", certs, "--server",
                        "router=127.0.0.1", "--user", "srv", "--user", "alice"], check=True,
                       cwd=ROOT, stdout=subprocess.DEVNULL)
        with open(os.path.join(certs, "roles.toml"), "w") as f:
            f.write(ROLES)
        rows = [one(k, tmp, certs, args.seconds, args.commands) for k in ("plain", "tls", "tls+acl")]
    base = rows[0]["cmd_p50_ms"]
    print(f"{'set-up':8} {'frames':>14} {'delivery':>9} {'cmd p50':>9} {'p99':>8} {'max':>8} {'p50/plain':>9}")
    for r in rows:
        print(f"{r['setup']:8} {r['frames_received']:>6}/{r['frames_stepped']:<7} {r['delivery']:>9.4f} "
              f"{r['cmd_p50_ms']:>7.2f}ms {r['cmd_p99_ms']:>6.2f}ms {r['cmd_max_ms']:>6.2f}ms "
              f"{r['cmd_p50_ms'] / base:>9.2f}")
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
