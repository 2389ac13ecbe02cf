"""What a frame of rerun's web viewer costs here for a page of one view, or of none (issue 17).

    python bench/bench_viewer_floor.py [--page text] [--page series] [--page webgl] ...
                                       [--viewport 1280x800] [--viewport 640x400] ...
                                       [--window S]

Each page, at each viewport, in Debian's headless chromium on llvmpipe (tests/web_viewer.py),
with data growing live so that the viewer draws every frame anew:

- `text`: rerun's web viewer showing one text view (a line of text on an empty page), fed
  by a recording that grows by 50 scalar rows a second on its timeline;
- `series`: the same with one time series view of those rows instead;
- `lines`: the same with one 2-D view of a growing line strip;
- `webgl`: no rerun, a bare WebGL 2 canvas over the whole page, cleared every frame
  (chromium's own cost of putting a canvas on the screen).

It prints the frames the page was given and the CPU of chromium's GPU process (where WebGL is
rasterized in software) and of its page process per frame (bench_viewer_frames.window). The
live panel's own figures are bench_viewer_frames.py's; docs/panel.md compares the two.
"""
from __future__ import annotations

import argparse
import math
import os
import signal
import subprocess
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, REPO)

from bench.bench_viewer_frames import FRAME_STAMPS_JS, window  # noqa: E402

PAGES = ("text", "series", "lines", "webgl")
ROWS_PER_S = 50

WEBGL_PAGE = """<html><body style="margin:0"><canvas id="c" style="width:100vw;height:100vh;
display:block"></canvas><script>
const c = document.getElementById("c"); c.width = innerWidth; c.height = innerHeight;
const gl = c.getContext("webgl2", {antialias: false}); let n = 0;
const f = () => { n++; gl.clearColor((n % 100) / 100, 0.2, 0.3, 1);
  gl.clear(gl.COLOR_BUFFER_BIT); requestAnimationFrame(f); };
requestAnimationFrame(f);
</script></body></html>"""


def serve(page: str) -> None:
    """The child: one recording, one view, served to a web viewer; prints the viewer's URL."""
    import rerun as rr
    import rerun.blueprint as rrb

    from instruments.logging_sinks import Sinks

    view = {"text": rrb.TextDocumentView(origin="/text"),
            "series": rrb.TimeSeriesView(origin="/series"),
            "lines": rrb.Spatial2DView(origin="/lines")}[page]
    rr.init("bench_viewer_floor", spawn=False)
    sinks = Sinks(web=True, log=lambda m: print(m, flush=True))
    sinks.attach(rrb.Blueprint(view, rrb.TimePanel(timeline="t", state="collapsed"),
                               collapse_panels=True))

    def stop(*_):
        sinks.close()
        sys.exit(0)

    signal.signal(signal.SIGTERM, stop)
    points = []
    i = 0
    while True:
        rr.set_time("t", duration=i / ROWS_PER_S)
        rr.log("/series", rr.Scalars(math.sin(i / 30)))
        if i % 10 == 0:
            rr.log("/text", rr.TextDocument(f"t {i / ROWS_PER_S:.1f} s"))
            points.append((i, 100 * math.sin(i / 20)))
            rr.log("/lines", rr.LineStrips2D([points]))
        i += 1
        time.sleep(1 / ROWS_PER_S)


def measure(p, page: str, viewport, seconds: float) -> dict:
    from tests import web_viewer

    child = None
    browser, tab = web_viewer.launch_page(p, viewport)
    try:
        if page == "webgl":
            tab.set_content(WEBGL_PAGE)
        else:
            child = subprocess.Popen([sys.executable, os.path.abspath(__file__), "--serve", page],
                                     stdout=subprocess.PIPE, text=True, cwd=REPO)
            line = ""
            while "web viewer at" not in line:
                line = child.stdout.readline()
                if not line:
                    raise SystemExit(f"{page}: the recording's process ended before its viewer")
            web_viewer.goto_viewer(tab, line.split(" at ", 1)[1].strip())
            tab.wait_for_selector("#the_canvas_id.visible", timeout=120_000)
        time.sleep(10.0)                      # the viewer's own start settles
        tab.evaluate(FRAME_STAMPS_JS)
        return window(tab, seconds)
    finally:
        browser.close()
        if child is not None:
            child.terminate()
            child.wait(20)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--page", action="append", choices=PAGES)
    ap.add_argument("--viewport", action="append", help="WxH page pixels (default 1280x800)")
    ap.add_argument("--window", type=float, default=12.0, help="wall seconds measured")
    ap.add_argument("--serve", choices=PAGES[:3], help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.serve:
        serve(a.serve)
        return
    from playwright.sync_api import sync_playwright

    for vp in a.viewport or ["1280x800"]:
        viewport = tuple(int(x) for x in vp.split("x"))
        for page in a.page or ["text", "webgl"]:
            with sync_playwright() as p:
                w = measure(p, page, viewport, a.window)
            print(f"{page:>6} {vp:>9}: {w['fps']:5.1f} frames/s; CPU ms a frame: GPU process "
                  f"{1e3 * w['gpu_s_per_frame']:6.1f} ({w['gpu_s_per_s']:.2f} cores), page "
                  f"{1e3 * w['page_s_per_frame']:5.1f} (load {w['load']:.1f})", flush=True)


if __name__ == "__main__":
    main()
