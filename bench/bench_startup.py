"""First-start and cached-start time of each compiled kernel (docs/kernel.md, "Start-up").

    python bench/bench_startup.py [--repeats 3] [--only boost,...]

Per kernel, a fresh process builds the core that uses it and steps one frame under the numba
kernel: first with an empty cache (XDG_CACHE_HOME a new empty directory: numba compiles),
then again on the cache that run left (median of --repeats). Each kernel gets its own empty
cache, so no kernel's first start borrows callees another one compiled. Each run also prints
what the process compiled: the kernel functions with a compiled signature (a process should
compile only the kernel it uses) and the most signatures any one function got (one per type
mix: more than one means the same callee compiled again for other argument types).

Times are wall seconds of the whole process (interpreter, imports, the first frame); the
"in-process" column is the core's construction and first frame alone. The machine may be
shared: compare within one run.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

from sim_server.kernel.warm import WARMERS

_PRELUDE = """
import json, time
from sim_server import kernel
kernel.select("numba")
t0 = time.perf_counter()
"""
_REPORT = """
dt = time.perf_counter() - t0
fns = {f.__qualname__: len(d.signatures) for f, d in kernel._compiled.items()
       if hasattr(d, "signatures") and d.signatures}
print(json.dumps({"in_process_s": dt, "compiled": fns}))
"""
# what each kernel's first start runs: the same warmers the Dockerfile's build step runs
_WARM = """
from sim_server.kernel import warm
warm.WARMERS[{name!r}]()
"""


def start(name: str, cache_home: str) -> tuple[float, dict]:
    env = dict(os.environ, XDG_CACHE_HOME=cache_home)
    env.pop("NUMBA_CACHE_DIR", None)
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", _PRELUDE + _WARM.format(name=name) + _REPORT], check=True,
                         env=env, capture_output=True, text=True).stdout
    wall = time.perf_counter() - t0
    return wall, json.loads(out.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3, help="cached starts per kernel")
    ap.add_argument("--only", default="", help="comma-separated words: run the kernels whose "
                                               "name contains one of them")
    a = ap.parse_args()
    words = [w for w in a.only.split(",") if w]
    print(f"load average {os.getloadavg()[0]:.1f} (the machine may be shared)")
    print(f"{'kernel':30s} {'first start':>12s} {'in-process':>11s} {'cached':>8s} "
          f"{'in-process':>11s}  compiled")
    for name in WARMERS:
        if words and not any(w in name for w in words):
            continue
        home = tempfile.mkdtemp(prefix="udoftt-startup-")
        cold, info = start(name, home)
        warm = [start(name, home) for _ in range(a.repeats)]
        fns = info["compiled"]
        print(f"{name:30s} {cold:11.1f}s {info['in_process_s']:10.1f}s "
              f"{statistics.median(w[0] for w in warm):7.2f}s "
              f"{statistics.median(w[1]['in_process_s'] for w in warm):10.2f}s  "
              f"{len(fns)} functions, at most {max(fns.values(), default=0)} signatures "
              f"({', '.join(k for k, v in fns.items() if v > 1) or 'none twice'})",
              flush=True)


if __name__ == "__main__":
    main()
