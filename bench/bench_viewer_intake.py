"""How fast rerun's web viewer takes in chunks, in headless Chromium with software rendering
(the limit behind the live panel's lag, issue 17; docs/panel.md, "Watching live in a browser").

    python bench/bench_viewer_intake.py [--chunks 10 100 200] [--points 50] [--timeout 240]

For each N: a recording with N static entities, one short line strip each (one chunk each; the
last one red, the others blue) in a square grid of cells, so that each strip is drawn at least
a few pixels wide whatever N (a single row of N strips, as this bench first had, shrinks each
to a few pixels when the view keeps its aspect ratio, and the red one was then too small to be
found: that read as "not all drawn"), hosted by rerun's gRPC server sink and web viewer on
loopback, and the page opened in Debian's headless chromium (playwright, tests/web_viewer.py's
WebGL, 1280x800). Prints the seconds from opening the page to the first screenshot with the
red strip drawn (every chunk taken in) and that minus the time the first strip appeared.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
import urllib.parse

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, REPO)


def one(n: int, points: int, timeout_s: float, tmp: str):
    import rerun as rr
    import rerun.blueprint as rrb
    from PIL import Image
    from playwright.sync_api import sync_playwright

    from tests.server_harness import free_port
    from tests.web_viewer import goto_viewer, launch_page

    grpc_port, web_port = free_port(), free_port()
    rec = rr.RecordingStream("udoftt_intake", recording_id=f"intake-{n}")
    sink = rr.GrpcServerSink(bind_ip="127.0.0.1", port=grpc_port)
    side = max(1, int(np.ceil(np.sqrt(n))))
    bp = rrb.Blueprint(rrb.Spatial2DView(origin="/", visual_bounds=rrb.VisualBounds2D(
        x_range=[-0.5, side + 0.5], y_range=[-0.5, side + 0.5])))
    rec.set_sinks(sink, default_blueprint=bp)
    rr.serve_web_viewer(web_port=web_port, open_browser=False)
    for i in range(n):
        x0, y0 = i % side, i // side
        xy = np.column_stack([np.linspace(x0, x0 + 0.8, points), np.linspace(y0, y0 + 0.8, points)])
        rec.log(f"strips/{i:04d}", rr.LineStrips2D([xy], colors=[(255, 0, 0) if i == n - 1
                                                              else (0, 0, 255)],
                                                   radii=rr.Radius.ui_points(3.0)), static=True)
    url = (f"http://127.0.0.1:{web_port}/?url="
           + urllib.parse.quote(f"rerun+http://127.0.0.1:{grpc_port}/proxy", safe=""))
    png = os.path.join(tmp, f"intake-{n}.png")
    first = done = None
    with sync_playwright() as p:
        browser, page = launch_page(p, (1280, 800))
        t0 = time.time()
        goto_viewer(page, url, wait_until="domcontentloaded")
        while time.time() - t0 < timeout_s:
            page.screenshot(path=png, timeout=120_000)
            rgb = np.asarray(Image.open(png).convert("RGB")).astype(int)
            r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
            if first is None and ((b > 200) & (r < 60) & (g < 60)).sum() > 50:
                first = time.time() - t0
            if ((r > 200) & (g < 60) & (b < 60)).sum() > 50:
                done = time.time() - t0
                break
            page.wait_for_timeout(500)
        browser.close()
    rec.disconnect()
    return first, done


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--chunks", type=int, nargs="+", default=[10, 100, 200])
    ap.add_argument("--points", type=int, default=50)
    ap.add_argument("--timeout", type=float, default=240.0)
    a = ap.parse_args()
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        for n in a.chunks:
            load = os.getloadavg()[0]
            first, done = one(n, a.points, a.timeout, tmp)
            if done is None:
                print(f"{n:5d} chunks: not all drawn within {a.timeout:.0f} s "
                      f"(first strip at {first} s); load {load:.1f}")
            else:
                rate = (n - 1) / max(done - first, 1e-9) if first is not None else float("nan")
                print(f"{n:5d} chunks: all drawn {done:.1f} s after opening the page, first at "
                      f"{first:.1f} s: {rate:.1f} chunks a second; load {load:.1f}")


if __name__ == "__main__":
    main()
