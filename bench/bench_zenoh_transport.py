"""The state put under Zenoh's two unicast transports (issue 13: serve CPU per frame).

    python bench/bench_zenoh_transport.py [--seconds 15] [--rounds 3]

A peer opened as the server opens its session (sim_server.bus.open_session with the server's
transmit queue), its state publisher (`bus.Sourced`, congestion control DROP) putting a
state-sized frame after each 100 Hz wake-up of the server's own Pacer, and a client subscriber
in another process on loopback, counting what it receives. Each round runs the default
transport, then the low-latency one (`transport/unicast/lowlatency` true, which Zenoh's config
requires with `transport/unicast/qos/enabled` false, on both sides; it is negotiated when the
session opens), each on a fresh port. Printed per run: the put's thread CPU right after the
wake-up and back to back (p50), the process's CPU per put (every thread: the pacer's spin,
Zenoh's transmit and runtime threads), and the samples received. Compare within a round: the
machine may be shared.

The low-latency transport sends from the calling thread instead of waking Zenoh's transmit
thread; docs/kernel.md ("Serving a frame at 100 Hz") has what this showed.
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, REPO)

from bench.bench_realtime import free_port  # noqa: E402

KEY = "udoftt/bench/state"
LOWLATENCY = (("transport/unicast/lowlatency", "true"), ("transport/unicast/qos/enabled", "false"))

SUBSCRIBER = """
import os, sys, time
sys.path.insert(0, sys.argv[1])
from sim_server.bus import zenoh_config
import zenoh
conf = zenoh_config((), (sys.argv[2],), "client")
if sys.argv[3] == "1":
    for path, value in {lowlatency}:
        conf.insert_json5(path, value)
z = zenoh.open(conf)
got = [0]
sub = z.declare_subscriber({key!r}, lambda _s: got.__setitem__(0, got[0] + 1))
time.sleep(float(sys.argv[4]))
print(got[0], flush=True)
os._exit(0)     # at once: the count is out, and closing the session at exit can stall
""".format(lowlatency=LOWLATENCY, key=KEY)


def run(lowlatency: bool, seconds: float) -> dict:
    import zenoh

    from sim_server.bus import SERVER_TX_QUEUE, Sourced, zenoh_config
    from sim_server.server.pacing import Pacer

    ep = f"tcp/127.0.0.1:{free_port()}"
    conf = zenoh_config((ep,), (), "peer", tx_queue=SERVER_TX_QUEUE)
    if lowlatency:
        for path, value in LOWLATENCY:
            conf.insert_json5(path, value)
    z = zenoh.open(conf)
    sub = subprocess.Popen([sys.executable, "-c", SUBSCRIBER, REPO, ep, "1" if lowlatency else "0",
                            str(seconds + 6.0)], stdout=subprocess.PIPE, text=True)
    try:
        pub = Sourced(z.declare_publisher(KEY, congestion_control=zenoh.CongestionControl.DROP))
        time.sleep(2.0)                     # the subscriber joins
        frame = os.urandom(330)             # about a state frame's length
        tt = time.thread_time
        pacer = Pacer(100.0, 1.0)
        woken, tight = [], []
        p0 = time.process_time()
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            pacer.wait_for_next()
            c0 = tt()
            pub.put(frame)
            woken.append(tt() - c0)
        per_put = (time.process_time() - p0) / len(woken)
        for _ in range(len(woken)):
            c0 = tt()
            pub.put(frame)
            tight.append(tt() - c0)
        received = int((sub.communicate(timeout=seconds + 30.0)[0] or "0").strip() or 0)
    finally:
        if sub.poll() is None:
            sub.kill()
        z.close()
    return {"woken_us": 1e6 * statistics.median(woken), "tight_us": 1e6 * statistics.median(tight),
            "process_us": 1e6 * per_put, "received": received, "sent": 2 * len(woken)}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=15.0)
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    for k in range(a.rounds):
        for ll in (False, True):
            r = run(ll, a.seconds)
            print(f"round {k + 1} {'lowlatency' if ll else 'default   '}: put after the wake-up "
                  f"p50 {r['woken_us']:5.1f} us, back to back {r['tight_us']:4.1f} us; process CPU "
                  f"per put (every thread) {r['process_us']:6.1f} us; received {r['received']:,} of "
                  f"{r['sent']:,}; load average {os.getloadavg()[0]:.2f}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
