"""Hostile and careless clients against a real 100 Hz server (issue: no client can stall the
loop). Each flood is bounded in count and time, on loopback; the loop's pace is measured from
the server's own publish times (each state frame's `wall_time_s`), so subscriber jitter does
not enter: sim/wall >= 0.98 during the flood and 1.00 (to two places) after it, no frame
missing from the state stream, RSS bounded, and every refusal counted in `stats`.

The machine these run on may be shared with other work (CI runs alone). A stall of the whole
machine is not the loop's doing, so each test also runs a bare pacer in its own process (the
server's Pacer at 100 Hz, nothing else: no Zenoh, no model) over the same windows. The bar is
the issue's, sim/wall >= 0.98 during and 1.00 after; where the machine itself held the bare
pacer below that in the same window, the server must do at least as well as the bare pacer
(within 0.02), and the test prints both so the report can say which case it was.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time

import msgpack
import pytest

from server_harness import Collector

pytestmark = pytest.mark.slow

BASE_S, AFTER_S = 2.0, 2.5


BARE_PACER = """
import sys, time
from sim_server.server.pacing import Pacer
p, n, t_end = Pacer(100.0, 1.0), 0, time.monotonic() + float(sys.argv[1])
with open(sys.argv[2], "w", buffering=1) as f:     # line by line: read while it runs
    while time.monotonic() < t_end:
        p.wait_for_next()
        n += 1
        f.write(f"{n} {time.time()}\\n")
"""


def _bare_ratio(path, w0, w1) -> float:
    xs = [tuple(map(float, ln.split())) for ln in open(path) if ln.count(" ") == 1]
    xs = [x for x in xs if w0 <= x[1] <= w1]
    return (xs[-1][0] - xs[0][0]) * 0.01 / (xs[-1][1] - xs[0][1])


def _meets(name, what, ratio, bare, bar):
    """The issue's bar, or, when the machine held even a bare pacer below it in the same
    window, no worse than that bare pacer."""
    ok = ratio >= bar or (bare < bar and ratio >= bare - 0.02)
    assert ok, f"{name}: sim/wall {ratio:.3f} {what} (bare pacer in the same window {bare:.3f})"


class StateClock(Collector):
    """Every state frame: (epoch, frame, t_s, wall_time_s, run_state)."""

    def _cb(self, sample):
        m = msgpack.unpackb(sample.payload.to_bytes())
        with self._lock:
            self.items.append((m["epoch"], m["frame"], m["t_s"], m["wall_time_s"], m["run_state"]))


def _rss_kb(pid) -> int:
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise AssertionError("no VmRSS")


def _ratio(items, w0, w1, speed=1.0) -> float:
    """sim/wall over the frames published in [w0, w1], relative to the speed factor."""
    xs = [m for m in items if w0 <= m[3] <= w1 and m[4] == "running"]
    assert len(xs) > 50, f"only {len(xs)} frames in the window"
    return (xs[-1][2] - xs[0][2]) / (xs[-1][3] - xs[0][3]) / speed


def _no_gaps(items):
    frames = [m[1] for m in items if m[4] == "running"]
    gaps = [(a, b) for a, b in zip(frames, frames[1:]) if b != a + 1]
    assert not gaps, f"{len(gaps)} gaps in the state stream, first {gaps[:3]}"


def _stats(srv, timeout=5.0):
    col = Collector(srv.z, srv.key("stats"))
    try:
        return col.wait_for(lambda m: True, timeout)
    finally:
        col.sub.undeclare()


class Flood:
    """Run a flood function between a baseline and an after window; returns the figures."""

    def __init__(self, srv, speed=1.0):
        self.srv = srv
        self.speed = speed
        self.clock = StateClock(srv.z, srv.key("state"))

    def run(self, flood, name):
        import tempfile
        bare_log = tempfile.mktemp(suffix=".bare")
        bare = subprocess.Popen([sys.executable, "-c", BARE_PACER, "60", bare_log])
        try:
            return self._run(flood, name, bare_log)
        finally:
            bare.kill()
            bare.wait()
            try:
                os.remove(bare_log)
            except OSError:
                pass

    def _run(self, flood, name, bare_log):
        srv = self.srv
        time.sleep(0.5)
        rss0 = _rss_kb(srv.proc.pid)
        b0 = time.time()
        time.sleep(BASE_S)
        f0 = time.time()
        result = flood()
        f1 = time.time()
        time.sleep(AFTER_S)
        a1 = time.time()
        rss1 = _rss_kb(srv.proc.pid)
        items = self.clock.snapshot()
        base = _ratio(items, b0, f0, self.speed)
        during = _ratio(items, f0, f1, self.speed)
        after = _ratio(items, f1, a1, self.speed)
        bare = [_bare_ratio(bare_log, *w) for w in ((b0, f0), (f0, f1), (f1, a1))]
        print(f"{name}: flood {f1 - f0:.1f} s; sim/wall baseline {base:.3f}, during {during:.3f}, "
              f"after {after:.3f} (bare pacer {bare[0]:.3f}, {bare[1]:.3f}, {bare[2]:.3f}); "
              f"RSS {rss0 // 1024} -> {rss1 // 1024} MiB")
        _meets(name, "during the flood", during, bare[1], 0.98)
        _meets(name, "after the flood", after, bare[2], 0.995)   # 1.00 to two places
        _no_gaps(items)
        assert rss1 - rss0 < 40_000, f"{name}: RSS grew {(rss1 - rss0) // 1024} MiB"
        return result


class Replies:
    """A reply callback for non-blocking `get`s: keeps every decoded reply."""

    def __init__(self):
        self._items, self._lock = [], threading.Lock()

    def __call__(self, r):
        if r.ok is not None:
            m = msgpack.unpackb(r.ok.payload.to_bytes())
            with self._lock:
                self._items.append(m)

    def all(self):
        with self._lock:
            return list(self._items)


def _paced(n_per_s, seconds, fn):
    """Call fn(i) n_per_s times a second for `seconds` (bounded in count and time)."""
    t0 = time.monotonic()
    n = int(n_per_s * seconds)
    for i in range(n):
        fn(i)
        ahead = t0 + (i + 1) / n_per_s - time.monotonic()
        if ahead > 0:
            time.sleep(ahead)
    return n


def test_far_future_command_flood_is_capped_and_counted(server_factory):
    srv = server_factory("case2", "--speed", "1")
    key = srv.key("cmd")

    def put(i):
        origin = f"o{i % 8}"
        if i % 4 == 3:        # beyond the scenario's end: refused at once
            extra = {"at_frame": 2 ** 40} if i % 8 == 3 else {"at_sim_time_s": 1e9}
        else:                 # far ahead but inside the flight: held, up to the caps
            extra = {"at_frame": 1_000_000 + i}
        srv.z.put(key, msgpack.packb({"v": 1, "id": f"f{i}", "origin": origin, "kind": "bank",
                                      "op": "set", "value_deg": 1.0, **extra}))

    sent = Flood(srv).run(lambda: _paced(2000, 3.0, put), "far-future commands")
    st = _stats(srv)
    time.sleep(1.2)
    st = _stats(srv)
    assert st["commands_accepted"] + st["commands_rejected"] == sent
    assert st["horizon_rejected"] == sent // 4
    # 8 origins x 256 would exceed the total: the total cap binds
    assert st["commands_accepted"] == 1024
    assert st["pending_rejected"] == sent - sent // 4 - 1024 - st["queue_rejected"]
    ack = srv.command(id="late", origin="o0", kind="bank", op="set", value_deg=2.0,
                      at_frame=1_500_000)
    assert ack["accepted"] is False and "waiting for a later frame" in ack["reason"]
    ack = srv.command(id="now", origin="o0", kind="bank", op="set", value_deg=2.0)
    assert ack["accepted"] is True                       # untagged commands still go in


def test_snapshot_flood_keeps_the_cap_and_delete_frees_one(server_factory):
    srv = server_factory("case2", "--speed", "1")
    replies = Replies()

    payload = msgpack.packb({"v": 1, "op": "snapshot", "origin": "flood"})
    key = srv.key("control")
    n = Flood(srv).run(lambda: _paced(500, 3.0, lambda i: srv.z.get(key, replies, payload=payload,
                                                                    timeout=10.0)),
                       "snapshot flood")
    time.sleep(1.0)
    got = replies.all()
    ok = [r for r in got if r.get("ok")]
    assert len(ok) == 16
    refused = [r for r in got if not r.get("ok")]
    assert all("16 are held" in r["reason"] or "queue full" in r["reason"] for r in refused)
    st = _stats(srv)
    time.sleep(1.1)
    st = _stats(srv)
    assert st["snapshots_rejected"] + st["control_queue_rejected"] == n - 16
    assert len(got) == n                                # every query answered
    status = srv.get("status")[0]
    assert len(status["snapshots"]) == 16
    assert len(msgpack.packb(status)) < 4096
    r = srv.control("delete", snapshot_id=ok[0]["snapshot_id"])
    assert r["ok"] is True
    r = srv.control("snapshot")
    assert r["ok"] is True and r["snapshot_id"] not in status["snapshots"]
    r = srv.control("delete", snapshot_id="snap-999")
    assert r["ok"] is False and "no snapshot" in r["reason"]


def test_query_burst(server_factory):
    srv = server_factory("case2", "--speed", "1")
    answered = [0]
    lock = threading.Lock()

    def on_reply(r):
        if r.ok is not None:
            with lock:
                answered[0] += 1

    key = srv.key("status")

    def burst():
        for _ in range(10_000):
            srv.z.get(key, on_reply, timeout=10.0)
        t_end = time.monotonic() + 5.0                   # answered within 5 s
        while time.monotonic() < t_end and answered[0] < 10_000:
            time.sleep(0.05)
        return answered[0]

    n = Flood(srv).run(burst, "10,000 status queries")
    assert n == 10_000


SLOW_SUBSCRIBER = """
import sys, time
from sim_server.bus import client_session
z = client_session(sys.argv[1])
z.declare_subscriber(sys.argv[2], lambda s: None)
print("subscribed", flush=True)
time.sleep(60)
"""


def test_slow_subscriber_costs_the_loop_nothing(server_factory, tmp_path):
    """A subscriber that stops reading (SIGSTOP; a 4 KiB receive buffer, so its socket and
    then the server's queue for it fill within seconds): with BLOCK this held the loop for
    Zenoh's 5 s close timeout, twice."""
    srv = server_factory("case2", "--speed", "1")

    def slow():
        p = subprocess.Popen([sys.executable, "-c", SLOW_SUBSCRIBER,
                              srv.endpoint + "#so_rcvbuf=4096",
                              f"udoftt/{srv.sim_id}/**"], stdout=subprocess.PIPE, text=True)
        try:
            assert p.stdout.readline().strip() == "subscribed"
            time.sleep(0.5)
            p.send_signal(signal.SIGSTOP)
            time.sleep(10.0)
            assert srv.get("status", timeout=2.0)       # the loop still answers
        finally:
            p.kill()
            p.wait()

    Flood(srv).run(slow, "slow subscriber")


def test_step_100000_yields_to_pause_and_stop(server_factory):
    srv = server_factory("case2", "--paused")
    box = {}

    def ask(name, payload, timeout=120.0):
        def run():
            box[name] = srv.get("control", payload, timeout=timeout)
        t = threading.Thread(target=run)
        t.start()
        return t

    t_step = ask("step", {"v": 1, "op": "step", "n": 100_000})
    # status served while stepping; polled, not after a fixed sleep: the compiled served path
    # steps close to 100,000 frames a wall second, so a 1 s sleep could see the step done
    deadline = time.monotonic() + 30.0
    st = srv.get("status", timeout=2.0)[0]
    while st["frame"] == 0 and time.monotonic() < deadline:
        time.sleep(0.02)
        st = srv.get("status", timeout=2.0)[0]
    assert 0 < st["frame"] < 100_000
    t0 = time.monotonic()
    r = srv.control("pause")
    assert r["ok"] is True
    t_step.join(5.0)
    assert time.monotonic() - t0 < 2.0
    step = box["step"][0]
    assert step["ok"] is True and step["interrupted_by"] == "pause"
    assert 0 < step["stepped"] < 100_000 and step["frame"] == step["stepped"]

    t_step = ask("step2", {"v": 1, "op": "step", "n": 100_000})
    time.sleep(0.5)
    t0 = time.monotonic()
    ask("stop", {"v": 1, "op": "stop"}, timeout=5.0)
    srv.proc.wait(5.0)
    assert time.monotonic() - t0 < 2.0
    t_step.join(5.0)
    assert srv.proc.returncode == 0
    assert "Traceback" not in srv.read_log()


BAD_OPS = [["pause"], {"op": "pause"}, 7, 2.5, None, True, b"pause", "", "x" * 500,
           [[[[1]]]], {"a": [1, 2]}]


def test_bad_typed_controls_are_all_answered_and_counted(server_factory):
    srv = server_factory("case2", "--speed", "1")
    replies = Replies()

    key = srv.key("control")
    bad = [msgpack.packb({"v": 1, "op": op}) for op in BAD_OPS]
    bad += [msgpack.packb({"v": 1, "op": "step", "n": n}) for n in ([5], {"n": 1}, "5", 1.5)]
    bad += [msgpack.packb({"v": 1, "op": "speed", "value": v}) for v in (["max"], {"x": 1}, b"max")]
    bad += [msgpack.packb({"v": 1, "op": "restore", "snapshot_id": s}) for s in ([1], {"a": 1}, 3)]
    bad += [msgpack.packb({"v": [1], "op": "pause"}), msgpack.packb([1, 2]), b"\xc1", b""]
    n = Flood(srv).run(lambda: _paced(700, 3.0, lambda i: srv.z.get(
        key, replies, payload=bad[i % len(bad)], timeout=10.0)), "bad-typed controls")
    time.sleep(1.0)
    got = replies.all()
    assert len(got) == n
    assert all(r["ok"] is False and r["reason"] for r in got)
    assert not any(r["reason"].startswith("internal") for r in got)
    time.sleep(1.1)
    st = _stats(srv)
    assert st["controls_rejected"] == n and st["callback_errors"] == 0
    assert srv.get("status")[0]["run_state"] == "running"
    assert "Traceback" not in srv.read_log()
