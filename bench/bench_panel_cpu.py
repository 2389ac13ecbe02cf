"""The live panel's CPU: percent of one core over a live flight (docs/panel.md, Performance).

    python bench/bench_panel_cpu.py [--seconds 30] [--warmup 10] [--whole-flight]
                                    [--only 100hz|5x] [--input case3|boost01]
                                    [--compare-with ../other-checkout]

Two runs, each a real `udoftt serve` on a free loopback port and `udoftt panel --connect ...
--save F.rrd` on it (the recording a user would keep):

1. 100 Hz input: `serve case3 --speed 1` (every 0.01 s frame published, 100 a second), or
   with `--input boost01` the boost panel on Martinsen's trajectory 1 at 1x;
2. a live flight at 5x: `serve case2 --speed 5` (500 frames a wall second); with
   `--whole-flight` the rest of the flight after the warm-up (`--exit-at-end` on both sides,
   about ten minutes on a quiet machine), else `--seconds` of it.

The CPU time (user + system) of the panel process and of its background predictor process is
read from /proc/<pid>/stat over `--seconds` of wall time, starting `--warmup` seconds after the
panel says it is drawing (its set-up, imports, corridor, compiled-kernel load, is not
counted), with the panel's threads apart (/proc/<pid>/task:
the Python thread that decodes, thins and logs, and rerun's own threads that encode, batch
and write). Goal: panel with predictor <= 10 % of a core at 100 Hz input. The machine may be
shared: the load average is printed with the figures; compare runs made at the same time.
"""
from __future__ import annotations

import argparse
import collections
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(REPO, "tests"))
from server_harness import free_port  # noqa: E402  (tests/ holds the loopback helpers)

TICK = os.sysconf("SC_CLK_TCK")


def _stat_cpu_s(path: str) -> float:
    with open(path) as fh:
        fields = fh.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK      # utime + stime


def cpu_s(pid: int) -> float:
    return _stat_cpu_s(f"/proc/{pid}/stat")


def thread_cpu_s(pid: int) -> dict:
    """{thread name: CPU seconds} over the process's threads (names summed)."""
    out: dict = collections.Counter()
    for tid in os.listdir(f"/proc/{pid}/task"):
        try:
            with open(f"/proc/{pid}/task/{tid}/comm") as fh:
                name = fh.read().strip()
            out[name] += _stat_cpu_s(f"/proc/{pid}/task/{tid}/stat")
        except OSError:
            pass
    return out


def children(pid: int) -> list[int]:
    out = []
    for tid in os.listdir(f"/proc/{pid}/task"):
        try:
            with open(f"/proc/{pid}/task/{tid}/children") as fh:
                out += [int(x) for x in fh.read().split()]
        except OSError:
            pass
    return out


_COUNTS = re.compile(r"panel: (\d+) states(?: \((\d+) to the series\))?, (\d+) displays, "
                     r"(\d+) predictions")


def run(scenario: str, speed: str, seconds: float, warmup: float, whole: bool,
        tree: str = REPO) -> dict:
    tmp = tempfile.mkdtemp(prefix="udoftt-bench-panel-")
    rrd = os.path.join(tmp, "bench.rrd")
    ep = f"tcp/127.0.0.1:{free_port()}"
    srv_cmd = [sys.executable, "-m", "sim_server", "serve", scenario, "--listen", ep, "--id",
               "bench", "--speed", speed, "--no-record"]
    panel_cmd = [sys.executable, "-m", "sim_server", "panel", "--connect", ep, "--id", "bench",
                 "--save", rrd]
    if whole:
        srv_cmd += ["--exit-at-end"]
        panel_cmd += ["--exit-at-end"]
    else:
        panel_cmd += ["--duration", str(warmup + seconds + 3.0)]
    srv = subprocess.Popen(srv_cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                           cwd=tree)
    panel = None
    try:
        # serving once it has said so (a first start may compile its kernel for a minute)
        first = srv.stdout.readline()
        if not first.startswith("udoftt serve:"):
            raise RuntimeError(f"the server did not start: {first}")
        threading.Thread(target=lambda: [None for _ in srv.stdout], daemon=True).start()
        time.sleep(1.0)
        panel = subprocess.Popen(panel_cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                 text=True, cwd=tree)
        lines: list[str] = []
        drawing = threading.Event()

        def read():
            for line in panel.stdout:
                lines.append(line)
                if "panel: drawing" in line:
                    drawing.set()
        reader = threading.Thread(target=read, daemon=True)
        reader.start()
        if not drawing.wait(300):
            raise RuntimeError("the panel did not start drawing: " + "".join(lines))
        time.sleep(warmup)
        kids = children(panel.pid)
        load0 = os.getloadavg()
        c0, k0, s0 = cpu_s(panel.pid), sum(cpu_s(k) for k in kids), cpu_s(srv.pid)
        th0 = thread_cpu_s(panel.pid)
        t0 = time.monotonic()
        if whole:
            while panel.poll() is None:
                c1, k1, s1 = cpu_s(panel.pid), sum(cpu_s(k) for k in kids), cpu_s(srv.pid)
                th1 = thread_cpu_s(panel.pid)
                wall = time.monotonic() - t0
                time.sleep(1.0)
        else:
            time.sleep(seconds)
            c1, k1, s1 = cpu_s(panel.pid), sum(cpu_s(k) for k in kids), cpu_s(srv.pid)
            th1 = thread_cpu_s(panel.pid)
            wall = time.monotonic() - t0
        load1 = os.getloadavg()
        panel.wait(300)
        reader.join(30)
        out = "".join(lines)
    finally:
        for p in (panel, srv):
            if p is not None and p.poll() is None:
                p.terminate()
                p.wait(15)
    rrd_mb = os.path.getsize(rrd) / 1e6 if os.path.exists(rrd) else float("nan")
    shutil.rmtree(tmp, ignore_errors=True)
    m = _COUNTS.search(out or "")
    threads = {k: 100.0 * (th1.get(k, 0.0) - th0.get(k, 0.0)) / wall for k in th1}
    return {"panel_pct": 100.0 * (c1 - c0) / wall, "predictor_pct": 100.0 * (k1 - k0) / wall,
            "server_pct": 100.0 * (s1 - s0) / wall, "wall_s": wall, "n_children": len(kids),
            "threads": sorted(threads.items(), key=lambda kv: -kv[1]),
            "counts": m.groups() if m else None, "rrd_mb": rrd_mb, "load": (load0[0], load1[0]),
            "log": out}


def report(title: str, r: dict) -> None:
    total = r["panel_pct"] + r["predictor_pct"]
    print(f"{title}: panel {total:.1f} % of a core with its predictor (panel process "
          f"{r['panel_pct']:.1f} %, background predictor {r['predictor_pct']:.1f} %, "
          f"{r['n_children']} child) over {r['wall_s']:.0f} s; server {r['server_pct']:.1f} %; "
          f"load average {r['load'][0]:.1f} -> {r['load'][1]:.1f} (machine may be shared)")
    print("  panel threads: " + ", ".join(f"{n} {p:.1f} %" for n, p in r["threads"][:6] if p > 0.05))
    if r["counts"] and int(r["counts"][0]) == 0:
        print("  NOT VALID: the panel heard no frames (the server was not publishing)")
    elif r["counts"]:
        st, series, disp, pred = r["counts"]
        print(f"  {int(st):,} frames heard over the panel's life, {series or '?'} series rows, "
              f"{disp} display ticks, {pred} predictions; .rrd {r['rrd_mb']:.1f} MB")
    else:
        print(r["log"])


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--warmup", type=float, default=10.0)
    ap.add_argument("--whole-flight", action="store_true",
                    help="the 5x run watches the whole Case II flight")
    ap.add_argument("--only", choices=("100hz", "5x"))
    ap.add_argument("--input", choices=("case3", "boost01"), default="case3",
                    help="the 100 Hz run's scenario (the glider panel, or the boost panel)")
    ap.add_argument("--compare-with", metavar="TREE",
                    help="also run another checkout's panel (e.g. main) right after, for a "
                         "same-session ratio")
    a = ap.parse_args()
    trees = [REPO] + ([os.path.abspath(a.compare_with)] if a.compare_with else [])
    pct = {}
    if a.only != "5x":
        for tree in trees:
            r = run(a.input, "1", a.seconds, a.warmup, False, tree)
            report(f"100 Hz input (serve {a.input} --speed 1), {tree}", r)
            heard = r["counts"] is not None and int(r["counts"][0]) > 0
            pct[tree] = r["panel_pct"] + r["predictor_pct"] if heard else math.nan
        print(f"  goal <= 10 % of a core: {'OK' if pct[REPO] <= 10.0 else 'MISSED'}")
        if len(trees) > 1:
            print(f"  this tree / {trees[1]}: {pct[REPO] / pct[trees[1]]:.2f}")
    if a.only != "100hz":
        for tree in trees:
            r = run("case2", "5", a.seconds, a.warmup, a.whole_flight, tree)
            report(f"live flight at 5x (serve case2 --speed 5), {tree}", r)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
