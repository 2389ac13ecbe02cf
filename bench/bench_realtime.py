"""Real-time pacing at 1x and 100 Hz: jitter, overruns, CPU per frame, command latency.

    python bench/bench_realtime.py [--seconds 300]

Runs, in the same run and at the same time: (1) `udoftt serve case3` at 1x, 100 Hz, state
published every frame, recording on, with a client that puts a command every 0.5 s and times
until the first state frame showing it; (2) a bare 100 Hz loop (the same Pacer, no work) as
the machine's own noise floor (docs/design.md 10: virtual machines stall whole processes), which
also times a fixed small workload (a 300-iteration Python loop) right after each wake-up and the
same workload back to back: the wake-up's cost on this machine, the floor under the server's CPU
per frame; and then a state-sized Zenoh put (the server's publisher, its source info, a
subscriber) the same two ways: the part of the frame that is Zenoh's. The server's figure is
thread CPU from the pacer's return to the frame's end (step, commands, publish, record); the
process's CPU per frame (every thread, the pacer's spin and Zenoh's threads included) is
printed beside it. Then the
highest sustained speed factor: the server at `--speed max` for 10 s, under each kernel
(`--speed-max-only` skips the 1x part; `--kernel` picks the kernel of the 1x part).
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time

import msgpack

BARE = """
import json, sys, time
import zenoh
from sim_server.bus import SERVER_TX_QUEUE, Sourced, open_session
from sim_server.server.pacing import Pacer
z = open_session([sys.argv[3]], [], tx_queue=SERVER_TX_QUEUE)
pub = Sourced(z.declare_publisher("udoftt/bare/state",
                                  congestion_control=zenoh.CongestionControl.DROP))
frame = bytes(330)          # about a state frame's length
time.sleep(2.0)             # the bench's subscriber joins
p = Pacer(100.0, 1.0)
lat, woken, tight, put_woken, put_tight = [], [], [], [], []
def work():
    s = 0
    for i in range(300):
        s += i
end = time.monotonic() + float(sys.argv[1])
while time.monotonic() < end:
    l, _ = p.wait_for_next()
    lat.append(l)
    c0 = time.thread_time()
    work()
    c1 = time.thread_time()
    pub.put(frame)
    put_woken.append(time.thread_time() - c1)
    woken.append(c1 - c0)
for _ in range(len(woken)):
    c0 = time.thread_time()
    work()
    c1 = time.thread_time()
    pub.put(frame)
    put_tight.append(time.thread_time() - c1)
    tight.append(c1 - c0)
z.close()
json.dump({"lateness_s": lat, "overruns_total": p.overruns_total, "slips": p.slips,
           "woken_s": woken, "tight_s": tight, "put_woken_s": put_woken,
           "put_tight_s": put_tight}, open(sys.argv[2], "w"))
"""


def pct(xs, p):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(p * (len(xs) - 1) + 0.5))] if xs else float("nan")


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def serve(args, tmp, extra):
    port = free_port()
    ep = f"tcp/127.0.0.1:{port}"
    dump = os.path.join(tmp, f"stats-{port}.json")
    proc = subprocess.Popen([sys.executable, "-m", "sim_server", "serve", "case3", "--listen", ep,
                             "--id", "bench", "--sessions-dir", os.path.join(tmp, "sessions"),
                             "--stats-dump", dump, *extra], stdout=subprocess.DEVNULL)
    return proc, ep, dump


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=300.0)
    ap.add_argument("--kernel", choices=("python", "numba"), default="numba")
    ap.add_argument("--speed-max-only", action="store_true")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="udoftt-bench-")
    if not a.speed_max_only:
        realtime(a, tmp)
    for k in ("numba", "python"):
        speed_max(a, tmp, k)


def realtime(a, tmp):
    from sim_server.bus import client_session

    bare_out = os.path.join(tmp, "bare.json")
    bare_ep = f"tcp/127.0.0.1:{free_port()}"
    bare = subprocess.Popen([sys.executable, "-c", BARE, str(a.seconds), bare_out, bare_ep])
    proc, ep, dump = serve(a, tmp, ["--speed", "1", "--kernel", a.kernel])
    time.sleep(1.0)
    bare_z = client_session(bare_ep)        # the bare loop's puts have a subscriber, as the server's
    bare_z.declare_subscriber("udoftt/bare/state", lambda s: None)
    z = client_session(ep)
    pending = {}
    lat_ms = []
    lock = threading.Lock()

    def on_state(s):
        now = time.monotonic()
        m = msgpack.unpackb(s.payload.to_bytes())
        lc = m.get("last_command")
        if lc:
            with lock:
                t0 = pending.pop(lc["id"], None)
            if t0 is not None:
                lat_ms.append(1e3 * (now - t0))
    z.declare_subscriber("udoftt/bench/state", on_state)
    t_end = time.monotonic() + a.seconds
    i = 0
    while time.monotonic() < t_end:
        i += 1
        cid = f"b{i}"
        msg = msgpack.packb({"v": 1, "id": cid, "origin": "bench", "kind": "beta", "op": "set",
                             "value_deg": 0.01 * (i % 2)})
        with lock:
            pending[cid] = time.monotonic()
        z.put("udoftt/bench/cmd", msg)
        time.sleep(0.5)
    proc.send_signal(signal.SIGTERM)
    proc.wait(30)
    bare.wait(60)
    z.close()
    bare_z.close()
    srv = json.load(open(dump))
    b = json.load(open(bare_out))
    ms = lambda x: 1e3 * x   # noqa: E731
    L, C, B = srv["lateness_s"], srv["cpu_s"], b["lateness_s"]
    print(f"duration {a.seconds:.0f} s at 1x, 100 Hz, state every frame, recording on, "
          f"kernel {a.kernel}")
    print(f"server: {srv['frames']:,} frames, overruns {srv['overruns_total']}, slips {srv['slips']}, "
          f"frame-start lateness p50 {ms(pct(L, .5)):.3f} ms, p99 {ms(pct(L, .99)):.3f} ms, "
          f"max {ms(max(L)):.1f} ms, >1 ms late {100 * sum(x > 1e-3 for x in L) / len(L):.2f} %")
    print(f"bare loop: {len(B):,} frames, overruns {b['overruns_total']}, slips {b['slips']}, "
          f"lateness p50 {ms(pct(B, .5)):.3f} ms, p99 {ms(pct(B, .99)):.3f} ms, max {ms(max(B)):.1f} ms, "
          f">1 ms late {100 * sum(x > 1e-3 for x in B) / len(B):.2f} %")
    print(f"CPU per frame: p50 {ms(pct(C, .5)):.3f} ms, p99 {ms(pct(C, .99)):.3f} ms, max {ms(max(C)):.2f} ms; "
          f"process CPU per frame (all threads, the pacer's spin included) "
          f"{ms(srv['process_cpu_s'] / srv['frames']):.3f} ms")
    wk, tt = pct(b["woken_s"], .5), pct(b["tight_s"], .5)
    print(f"wake-up floor: a 300-iteration loop costs p50 {1e6 * wk:.1f} us right after the 100 Hz "
          f"wake-up, {1e6 * tt:.1f} us back to back (x{wk / tt:.1f}); load average "
          f"{os.getloadavg()[0]:.2f} (a shared machine inflates both)")
    pw, pt = pct(b["put_woken_s"], .5), pct(b["put_tight_s"], .5)
    print(f"put floor: a state-sized Zenoh put with its source info (bus.Sourced, a subscriber "
          f"on loopback) costs p50 {1e6 * pw:.1f} us of thread CPU right after the wake-up, "
          f"{1e6 * pt:.1f} us back to back (x{pw / pt:.1f})")
    print(f"command latency ({len(lat_ms)} commands): p50 {pct(lat_ms, .5):.2f} ms "
          f"({pct(lat_ms, .5) / 10:.2f} frames), p99 {pct(lat_ms, .99):.2f} ms ({pct(lat_ms, .99) / 10:.2f} frames)")


def speed_max(a, tmp, kernel_name):
    """The highest sustained speed factor of `serve --speed max`: started paused, resumed,
    and timed by polling `status` until the flight ends (Case III to 100,000 ft, 214,900
    frames) or 10 wall seconds pass; the rate is over the samples while it was running."""
    from sim_server.bus import client_session

    proc, ep, dump = serve(a, tmp, ["--speed", "max", "--paused", "--no-record",
                                    "--kernel", kernel_name])
    z = client_session(ep)

    def st():
        for reply in z.get("udoftt/bench/status", timeout=5):
            return msgpack.unpackb(reply.ok.payload.to_bytes())
        return None
    t_up = time.monotonic() + 180.0       # a first start with an empty cache compiles
    while st() is None:
        if time.monotonic() > t_up or proc.poll() is not None:
            raise SystemExit(f"speed max ({kernel_name}): the server did not answer `status`")
        time.sleep(0.5)
    for _reply in z.get("udoftt/bench/control", payload=msgpack.packb({"v": 1, "op": "resume"}),
                        timeout=5):
        pass
    t0 = time.monotonic()
    f0, last = 0, (0, t0)
    every = set()
    while time.monotonic() - t0 < 10.0:
        time.sleep(0.02)
        s = st()
        now = time.monotonic()
        if s is None:
            continue
        if s["run_state"] != "running":
            break
        last = (s["frame"], now)
        every.add(s["every"])
    z.close()
    proc.send_signal(signal.SIGTERM)
    proc.wait(30)
    fps = (last[0] - f0) / (last[1] - t0)
    print(f"speed max ({kernel_name} kernel): {fps:,.0f} frames/s = {fps / 100:,.0f}x real time "
          f"at 100 Hz (dt 0.01 s), over {last[1] - t0:.2f} s and {last[0]:,} frames; "
          f"`every` seen {sorted(every)}")

if __name__ == "__main__":
    main()
