"""The panel watched live in the web viewer: time to first render and lag (issue 17).

    python bench/bench_panel_live.py [--scenario case2] [--speed 5] [--watch S] [--every S]
                                     [--join start|mid] [--viewport 1280x800]
                                     [--capture page|screenshot]

A real `udoftt serve SCENARIO --speed SPEED`, `udoftt panel --connect --web --save` on it, and
rerun's web viewer in Debian's headless chromium (playwright, llvmpipe), opened while the
server waits at t 0 (`--join start`, the flight started once the panel shows) or while the
flight is under way (`--join mid`), watched for `--watch` wall seconds (default: the whole
flight, Case II 3,061 s of sim time, boost01 300 s), the readout read every `--every` s
(tests/web_viewer.watch_live: `--capture page`, the page copies it out of the next frame drawn
and stamps when that frame was complete; `--capture screenshot`, CDP screenshots stamped when
returned, an upper bound, and when asked for, a lower one). Prints the time from opening the
page to the first screenshot whose readout shows a sim time, the lag of the page behind the
server (median and max, in wall seconds and in sim seconds), the
size of the saved .rrd and whether `rerun rrd stats` calls it unoptimized, and the load
average (the machine may be shared: the figures are that run's).
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
from pathlib import Path

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, REPO)

FLIGHT_S = {"case2": 3_061.1, "boost01": 300.0}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="case2")
    ap.add_argument("--speed", type=float, default=5.0)
    ap.add_argument("--watch", type=float, default=None, help="wall seconds (default: the flight)")
    ap.add_argument("--every", type=float, default=1.0)
    ap.add_argument("--join", choices=("start", "mid"), default="start")
    ap.add_argument("--viewport", default="1280x800", help="WxH page pixels")
    ap.add_argument("--capture", choices=("page", "screenshot"), default="page")
    a = ap.parse_args()
    from tests import web_viewer
    watch = a.watch or FLIGHT_S.get(a.scenario, 600.0) / a.speed + 15.0
    with tempfile.TemporaryDirectory() as tmp:
        r = web_viewer.watch_live(a.scenario, a.speed, watch, Path(tmp), sim_id="bench",
                                  every_s=a.every, server_args=("--exit-at-end",), join=a.join,
                                  viewport=tuple(int(x) for x in a.viewport.split("x")),
                                  capture=a.capture)
        stats = web_viewer.rrd_stats(r["rrd"])
        size_mb = os.path.getsize(r["rrd"]) / 1e6
    lags = r["lags"]
    print(f"{a.scenario} at {a.speed:g}x, joined at the {a.join}, {a.viewport}, watched "
          f"{watch:.0f} s: {len(r['frames'])} readouts captured ({a.capture}), "
          f"{len(r['shown']) + len(r['misread'])} with a readable sim t, of which "
          f"{len(r['misread'])} misread (back in time or ahead of the server: "
          f"web_viewer.split_misreads) {[round(x[2], 1) for x in r['misread']]}")
    print(f"the viewer drew {r.get('viewer_fps', float('nan')):.2f} frames a second, WebGL on "
          f"{r.get('webgl')}")
    first = r["first_render_s"]
    print(f"first render: {'never' if first is None else f'{first:.1f} s'} after opening the page"
          " (goal <= 30 s)")
    if lags:
        wall, sim = [x[4] for x in lags], [x[3] for x in lags]
        low = [x[5] for x in lags]
        print(f"lag behind the server: median {statistics.median(wall):.2f} s wall "
              f"({statistics.median(sim):.1f} s sim), max {max(wall):.2f} s wall "
              f"({max(sim):.1f} s sim) over {len(lags)} readouts (goal <= 2 s); from the "
              f"request stamps median {statistics.median(low):.2f} s, max {max(low):.2f} s")
        print(web_viewer.split_summary(r["split"]))
    print(web_viewer.machine_summary(r))
    print(f".rrd {size_mb:.2f} MB (goal <= 10 MB), "
          f"{'UNOPTIMIZED' if 'unoptimized' in stats else 'no unoptimized warning'}")
    print(f"load average before {r['load_before'][0]:.1f}, after "
          f"{r.get('load_after', (float('nan'),))[0]:.1f} (2 cores; shared machine)")


if __name__ == "__main__":
    main()
