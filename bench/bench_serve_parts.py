"""Where `serve`'s CPU per frame goes: each part of the served frame timed on the real server.

    python bench/bench_serve_parts.py [--seconds 20] [--no-subscriber]

Runs `udoftt serve case3`'s server (sim_server.server.loop.Server, the compiled kernel, 1x,
100 Hz, state every frame, recording on) in a child process with each part of a frame wrapped
in a thread-CPU timer (time.thread_time_ns), and a subscriber to `state` in this process (as a
panel would be). Prints each part's p50 and p99 per frame in microseconds, the frame's whole
thread CPU (the figure `stats` reports, timed as the server times it), and the process's CPU per
frame. Each wrapper adds a Python call and two clock reads, so the parts add up to a little more
than the unwrapped frame; bench/bench_realtime.py gives the figure without wrappers. A shared
machine inflates every part (the load average is printed).
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time

CHILD = r"""
import json, signal, sys, time
from sim_server.scenario.loader import load_scenario, resolved_document
from sim_server.server import loop

ep, seconds, dump, sessions = sys.argv[1], float(sys.argv[2]), sys.argv[3], sys.argv[4]
sc = load_scenario("case3", [])
srv = loop.Server(sc, resolved_document("case3", []), sim_id="parts", speed=1.0, listen=[ep],
                  sessions_dir=sessions, stats_dump=dump + ".stats")
srv.open()
parts = {}

def timed(name, fn):
    xs = parts.setdefault(name, [])
    clock = time.thread_time_ns
    def wrapper(*a, **k):
        t0 = clock()
        r = fn(*a, **k)
        xs.append(clock() - t0)
        return r
    return wrapper

PARTS = {"step (compiled served frame)": (srv.sim, "step_frame"),
         "observe and pack": (srv, "_observe_and_pack"),
         "limits": (srv, "_check_limits"),
         "zenoh put": (srv.pub_state, "put"),
         "session writer": (srv.writer, "after_frame"),
         "core events": (srv, "_publish_core_events")}
for name, (obj, attr) in PARTS.items():
    setattr(obj, attr, timed(name, getattr(obj, attr)))
signal.signal(signal.SIGTERM, srv.request_stop)
import threading
threading.Timer(seconds, srv.request_stop).start()
srv.serve_forever()
stats = json.load(open(dump + ".stats"))
json.dump({"parts": parts, "frame_cpu_s": stats["cpu_s"],
           "process_cpu_s": stats["process_cpu_s"], "frames": stats["frames"]}, open(dump, "w"))
"""


def pct(xs, p):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(p * (len(xs) - 1) + 0.5))] if xs else float("nan")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--no-subscriber", action="store_true")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="udoftt-parts-")
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    ep, dump = f"tcp/127.0.0.1:{port}", os.path.join(tmp, "parts.json")
    proc = subprocess.Popen([sys.executable, "-c", CHILD, ep, str(a.seconds), dump,
                             os.path.join(tmp, "sessions")])
    seen = [0]
    z = None
    if not a.no_subscriber:
        from sim_server.bus import client_session
        z = client_session(ep)
        z.declare_subscriber("udoftt/parts/state", lambda s: seen.__setitem__(0, seen[0] + 1))
    proc.wait(a.seconds + 120)
    if z is not None:
        z.close()
    d = json.load(open(dump))
    print(f"{d['frames']:,} frames at 1x, 100 Hz, case3, compiled kernel, recording on, "
          f"subscriber {'no' if a.no_subscriber else f'yes ({seen[0]:,} frames seen)'}; "
          f"load average {os.getloadavg()[0]:.2f} (a shared machine inflates every part)")
    print(f"{'part':32s} {'p50 us':>8s} {'p99 us':>8s}")
    for name, xs in d["parts"].items():
        if not xs:          # the server calls it only when there is something to do
            print(f"{name:32s} {'-':>8s} {'-':>8s}  (not called in a plain frame)")
            continue
        print(f"{name:32s} {pct(xs, .5) / 1e3:8.1f} {pct(xs, .99) / 1e3:8.1f}")
    fc = d["frame_cpu_s"]
    print(f"{'whole frame (thread CPU)':32s} {1e6 * pct(fc, .5):8.1f} {1e6 * pct(fc, .99):8.1f}")
    print(f"process CPU per frame (every thread, the pacer's spin included): "
          f"{1e6 * d['process_cpu_s'] / max(1, d['frames']):.1f} us")


if __name__ == "__main__":
    main()
