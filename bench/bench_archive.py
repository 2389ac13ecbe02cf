"""The simulation archive's figure: a rewind to 2,900 s (sim_server/session/archive.py).

    python bench/bench_archive.py [--runs 5]

Records Case II in fast time to its end (about 3,060 s, dt 0.01 s, 100 Hz frames, an archive
record every 10 s) and, in the same run, rewinds it to 2,900 s (medians of `--runs`, wall and
CPU, the file read included, as `serve --resume FILE --at 2900` does):

1. from the nearest archive record (this build);
2. re-flying from 0, as before the archive (the same file without its archive records);
3. the whole `udoftt serve case2 --resume FILE --at 2900 --paused` start, to its first status
   answer on Zenoh (Python start-up and Zenoh included).

Goal: (1) under 1 s wall (moonshot 0.1 s). A shared machine inflates wall times: read the
ratios, and the CPU times.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time

import msgpack

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(REPO, "tests"))


def record(path: str) -> None:
    from sim_server import fast_time
    from sim_server.scenario.loader import load_scenario, resolved_document
    from sim_server.session.writer import SessionWriter
    from sim_server.simulation import Simulation

    sc = load_scenario("case2")
    sim = Simulation(sc)
    w = SessionWriter.create(path, sc, sim, "run", doc=resolved_document("case2"))
    fast_time.fly(sim, recorder=w)


def strip_archive(src: str, dst: str) -> None:
    with open(src, "rb") as f, open(dst, "wb") as g:
        for r in msgpack.Unpacker(f, raw=False):
            if r.get("type") != "snapshot":
                g.write(msgpack.packb(r, use_bin_type=True))


def rewind(path: str, t_s: float) -> tuple[float, float]:
    from sim_server.replay import refly_until
    from sim_server.session.reader import read_session

    w0, c0 = time.perf_counter(), time.process_time()
    sim = refly_until(read_session(path, states=False), t_s)
    assert sim.t_s == t_s
    return time.perf_counter() - w0, time.process_time() - c0


def serve_start(path: str, tmp: str) -> float:
    from server_harness import ServerProcess

    t0 = time.perf_counter()
    srv = ServerProcess("-", __import__("pathlib").Path(tmp), "--resume", path, "--at", "2900",
                        "--paused", "--no-record", sim_id="bench-rewind")
    dt = time.perf_counter() - t0
    srv.stop()
    return dt


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=5)
    a = ap.parse_args()
    tmp = tempfile.mkdtemp()
    path = os.path.join(tmp, "case2.msgpack")
    t0 = time.perf_counter()
    record(path)
    print(f"recorded Case II ({os.path.getsize(path) / 1e6:.1f} MB) in {time.perf_counter() - t0:.1f} s")
    v1 = os.path.join(tmp, "case2_no_archive.msgpack")
    strip_archive(path, v1)
    arch = [rewind(path, 2900.0) for _ in range(a.runs)]
    base = [rewind(v1, 2900.0) for _ in range(max(1, a.runs // 2))]
    serve = [serve_start(path, tmp) for _ in range(a.runs)]
    med = statistics.median
    aw, ac = med(x[0] for x in arch), med(x[1] for x in arch)
    bw, bc = med(x[0] for x in base), med(x[1] for x in base)
    print(f"rewind to 2,900 s from the archive: {aw:.3f} s wall, {ac:.3f} s CPU (median of {a.runs})")
    print(f"rewind to 2,900 s re-flying from 0: {bw:.3f} s wall, {bc:.3f} s CPU "
          f"(median of {len(base)}); ratio {bw / aw:.0f}x")
    print(f"serve --resume --at 2900 to its first status: {med(serve):.2f} s wall (median of {a.runs})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
