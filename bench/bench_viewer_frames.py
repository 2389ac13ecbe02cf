"""How often the web viewer draws a live panel, and what a drawn frame costs (issue 17).

    python bench/bench_viewer_frames.py [--scenario case2] [--speed 5] [--window S]
                                        [--viewport 1280x800] [--no-predict] [--split-draws]

A real `udoftt serve SCENARIO --speed SPEED --paused`, `udoftt panel --connect --web` on it and
rerun's web viewer in Debian's headless chromium (llvmpipe, tests/web_viewer.py). Once the viewer
is up, three windows of `--window` wall seconds: the server paused, the server flying, the
server paused again. For each it prints the frames the page was given (requestAnimationFrame
callbacks counted in the page), the CPU time of chromium's GPU process (where WebGL is
rasterized in software) and of its page process (the viewer's wasm) per wall second and per
frame, and, while flying, the spread of the
intervals between frames. A frame in which nothing changed costs next to nothing; a frame
drawn anew costs the whole page's rasterization (docs/panel.md, "Watching live in a browser").

With `--split-draws`, two more flying windows, each with one kind of the page's WebGL draw
calls made to do nothing (the picture is then wrong; only the cost is read): the indexed ones
(`drawElementsInstanced`: egui's meshes, i.e. the viewer's whole user interface, text, plot
lines and the views' frames) and the non-indexed ones (`drawArraysInstanced`: re_renderer's,
the 2-D and 3-D views' contents and their composition into the page). That is how wgpu's
WebGL backend issued them for rerun 0.41 here (every draw instanced; seen by logging the calls).
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, REPO)

from bench.bench_panel_cpu import cpu_s  # noqa: E402

# the page's own clock for each frame it is given (the bench reads them after each window)
FRAME_STAMPS_JS = """() => { window.__stamps = [];
  const f = (t) => { window.__stamps.push(t); requestAnimationFrame(f); };
  requestAnimationFrame(f); }"""


# in the page, before the viewer's scripts: a draw call kind listed in window.__skip_draws does
# nothing (--split-draws)
SKIP_DRAWS_JS = """window.__skip_draws = [];
for (const m of ['drawElementsInstanced', 'drawArraysInstanced']) {
  const o = WebGL2RenderingContext.prototype[m];
  WebGL2RenderingContext.prototype[m] = function (...a) {
    if (window.__skip_draws.includes(m)) return; return o.apply(this, a); };
}"""


def chromium_cpu_s(kind: bytes) -> float:
    """User + system CPU seconds of every chromium process of `--type=kind` on the machine
    (gpu-process: WebGL rasterized; renderer: the page, the viewer's wasm)."""
    total = 0.0
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                cmd = f.read()
            if b"chromium" in cmd and b"--type=" + kind in cmd:
                total += cpu_s(int(pid))
        except OSError:         # the process ended meanwhile
            continue
    return total


def window(page, seconds: float) -> dict:
    page.evaluate("() => { window.__stamps = []; }")
    c0, r0, t0 = chromium_cpu_s(b"gpu-process"), chromium_cpu_s(b"renderer"), time.monotonic()
    time.sleep(seconds)
    stamps = page.evaluate("window.__stamps")
    c1, r1, t1 = chromium_cpu_s(b"gpu-process"), chromium_cpu_s(b"renderer"), time.monotonic()
    frames = max(1, len(stamps))
    gaps = [b - a for a, b in zip(stamps, stamps[1:])]
    return {"fps": len(stamps) / (t1 - t0), "gpu_s_per_s": (c1 - c0) / (t1 - t0),
            "gpu_s_per_frame": (c1 - c0) / frames, "page_s_per_s": (r1 - r0) / (t1 - t0),
            "page_s_per_frame": (r1 - r0) / frames, "gaps_ms": gaps,
            "load": os.getloadavg()[0]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="case2")
    ap.add_argument("--speed", type=float, default=5.0)
    ap.add_argument("--window", type=float, default=20.0, help="wall seconds per window")
    ap.add_argument("--viewport", default="1280x800", help="WxH page pixels")
    ap.add_argument("--no-predict", action="store_true", help="the panel without its predictor")
    ap.add_argument("--split-draws", action="store_true",
                    help="also fly without egui's draws, then without re_renderer's")
    a = ap.parse_args()
    from playwright.sync_api import sync_playwright

    from tests import web_viewer
    from tests.server_harness import ServerProcess

    viewport = tuple(int(x) for x in a.viewport.split("x"))
    with tempfile.TemporaryDirectory() as tmp:
        srv = ServerProcess(a.scenario, Path(tmp), "--speed", f"{a.speed:g}", "--paused",
                            sim_id="frames")
        try:
            args = ["--connect", srv.endpoint, "--id", "frames"]
            if a.no_predict:
                args.append("--no-predict")
            with web_viewer.web_panel(*args, live=True) as (url, _grpc_port):
                with sync_playwright() as p:
                    browser, page = web_viewer.launch_page(
                        p, viewport, init_script=SKIP_DRAWS_JS if a.split_draws else None)
                    web_viewer.goto_viewer(page, url)
                    page.wait_for_selector("#the_canvas_id.visible", timeout=120_000)
                    time.sleep(10.0)                      # the viewer's own start settles
                    page.evaluate(FRAME_STAMPS_JS)
                    out = {"paused": window(page, a.window)}
                    srv.control("resume")
                    out["flying"] = window(page, a.window)
                    if a.split_draws:
                        for kind, name in (("drawElementsInstanced", "no egui"),
                                           ("drawArraysInstanced", "no views")):
                            page.evaluate(f"() => {{ window.__skip_draws = ['{kind}']; }}")
                            out[name] = window(page, a.window)
                        page.evaluate("() => { window.__skip_draws = []; }")
                        out["flying again"] = window(page, a.window)
                    srv.control("pause")
                    time.sleep(2.0)
                    out["paused again"] = window(page, a.window)
                    renderer = web_viewer.webgl_renderer(page)
                    browser.close()
        finally:
            srv.stop()
    print(f"{a.scenario} at {a.speed:g}x, {a.viewport}, predictor "
          f"{'off' if a.no_predict else 'on'}, WebGL on {renderer}")
    for name, w in out.items():
        gaps = w["gaps_ms"]
        spread = (f"; frame intervals median {statistics.median(gaps):.0f} ms, max "
                  f"{max(gaps):.0f} ms" if gaps else "")
        print(f"{name:>12}: {w['fps']:6.2f} frames/s; CPU s a second (ms a frame): GPU process "
              f"{w['gpu_s_per_s']:.2f} ({1e3 * w['gpu_s_per_frame']:.1f}), page "
              f"{w['page_s_per_s']:.2f} ({1e3 * w['page_s_per_frame']:.1f}){spread} "
              f"(load {w['load']:.1f})")


if __name__ == "__main__":
    main()
