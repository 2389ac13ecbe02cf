"""The panel in rerun's web viewer, for the browser tests: `udoftt panel --web` in a
subprocess, Debian's chromium driven by playwright (loopback only, SwiftShader), pixel counts
of a view's colours and OCR of the titles with tesseract."""
from __future__ import annotations

import contextlib
import os
import re
import shutil
import subprocess
import sys
import time
import urllib.parse

import numpy as np

from tests.conftest import REPO
from tests.server_harness import free_port

BROWSER_ARGS = ["--no-sandbox", "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
                "--disable-background-networking", "--disable-dev-shm-usage"]


def chromium() -> str:
    path = shutil.which("chromium") or "/usr/bin/chromium"
    assert os.path.exists(path), "apt-get install -y chromium tesseract-ocr"
    assert shutil.which("tesseract"), "apt-get install -y tesseract-ocr"
    return path


@contextlib.contextmanager
def web_panel(*panel_args, live: bool = False):
    """Run `udoftt panel --web ... --serve-for 300`; yields (url, grpc_port) once it says it
    serves the web viewer (live: once it prints the viewer's URL); stops it afterwards."""
    gport, wport = free_port(), free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "sim_server", "panel", *panel_args, "--web", "--grpc-port",
         str(gport), "--web-port", str(wport), "--serve-for", "300"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=REPO)
    try:
        url, lines = None, []
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            lines.append(line)
            m = re.search(r"web viewer at (\S+)", line)
            if m:
                url = m.group(1)
            if "serving the web viewer" in line or (live and url):
                break
        assert url and url.startswith("http://127.0.0.1:"), "".join(lines)
        yield url, gport
    finally:
        proc.terminate()
        try:
            proc.wait(20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        if proc.stdout:
            proc.stdout.close()


def open_viewer(p, url: str):
    """(browser, page) with the viewer's canvas up; requests off loopback are refused."""
    browser = p.chromium.launch(executable_path=chromium(), args=BROWSER_ARGS, headless=True)
    page = browser.new_page(viewport={"width": 1600, "height": 1000})
    page.route("**/*", lambda r: r.continue_() if urllib.parse.urlparse(r.request.url).hostname
               in ("127.0.0.1", "localhost") else r.abort())
    page.goto(url + "&renderer=webgl&persist=0", wait_until="load")
    page.wait_for_selector("#the_canvas_id.visible", timeout=60_000)
    return browser, page


def screenshot_rgb(page, path: str):
    from PIL import Image

    page.screenshot(path=path)
    return np.asarray(Image.open(path).convert("RGB")).astype(int)


def colour_pixels(rgb, colour, tol: int = 40) -> int:
    return int((np.abs(rgb - np.array(colour)).sum(-1) <= tol).sum())


def ocr_words(png: str, work_dir) -> str:
    """Lower-case words tesseract reads in the 2x upscaled screenshot (egui text is small)."""
    from PIL import Image

    big = Image.open(png).convert("L")
    big = big.resize((big.width * 2, big.height * 2), Image.LANCZOS)
    out = os.path.join(str(work_dir), "ocr.png")
    big.save(out)
    return subprocess.run(["tesseract", out, "-", "--psm", "11"], capture_output=True,
                          text=True, timeout=300).stdout.lower()


# ----- the live panel watched in the browser (tests/test_panel_live.py, bench/bench_panel_live.py)
SIM_T = re.compile(r"sim\s*t\s*([0-9][0-9,]*\.[0-9])\s*s")


class SimClock:
    """The server's sim time against the wall clock (time.time()), from its status replies
    polled in a thread: what the page's sim time is compared with."""

    def __init__(self, server, every_s: float = 0.1):
        import threading
        self.samples: list[tuple[float, float]] = []
        self._server, self._every_s = server, every_s
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self):
        while not self._stop.is_set():
            w0 = time.time()
            st = self._server.get("status", timeout=2.0)
            w1 = time.time()
            if st:
                self.samples.append(((w0 + w1) / 2.0, float(st[0]["t_s"])))
            self._stop.wait(self._every_s)

    def stop(self):
        self._stop.set()
        self._thread.join(5)

    def sim_at(self, wall: float) -> float:
        w, t = np.array(self.samples).T
        return float(np.interp(wall, w, t))

    def wall_at(self, sim_t: float) -> float:
        """When the server reached sim_t (its sim time never goes back within one run)."""
        w, t = np.array(self.samples).T
        return float(np.interp(sim_t, t, w))


def readout_sim_t(png: str, box, work_dir) -> float | None:
    """The sim time the panel's readout shows in a screenshot: the readout's tile cropped
    (box: left, top, right, bottom in page pixels), 3x upscaled, read by tesseract."""
    from PIL import Image

    img = Image.open(png).convert("L").crop(box)
    img = img.resize((img.width * 3, img.height * 3), Image.LANCZOS)
    out = os.path.join(str(work_dir), "readout.png")
    img.save(out)
    text = subprocess.run(["tesseract", out, "-", "--psm", "6"], capture_output=True, text=True,
                          timeout=120).stdout
    m = SIM_T.search(text.replace("\n", " "))
    return float(m.group(1).replace(",", "")) if m else None


def find_readout_box(png: str, work_dir, pad=(12, 8, 360, 40)):
    """The page box around the words "sim t" of the readout, found by tesseract on the whole
    screenshot (once; the layout does not move while the page is open)."""
    from PIL import Image

    big = Image.open(png).convert("L")
    big = big.resize((big.width * 2, big.height * 2), Image.LANCZOS)
    out = os.path.join(str(work_dir), "whole.png")
    big.save(out)
    tsv = subprocess.run(["tesseract", out, "-", "--psm", "11", "tsv"], capture_output=True,
                         text=True, timeout=300).stdout.splitlines()
    rows = [r.split("\t") for r in tsv[1:]]
    for i, r in enumerate(rows[:-1]):
        word = r[11].strip().lower() if len(r) == 12 else ""
        # "sim", or the readout run together ("simt182.0s"); not the time panel's "sim_time"
        if word == "sim" or SIM_T.match(word):
            x, y = int(r[6]) // 2, int(r[7]) // 2
            return (max(x - pad[0], 0), max(y - pad[1], 0), x + pad[2], y + pad[3])
    return None


def screenshots(page, seconds: float, every_s: float, out_dir, prefix: str = "shot"):
    """[(wall time the screenshot returned, png path)], one every `every_s` for `seconds`.
    (Chromium's screencast, CDP Page.startScreencast, sends no new frame while only the
    viewer's WebGL canvas changes, so it cannot follow the viewer.) A screenshot shows a frame drawn before it
    returned, so its return time is a conservative stamp (the lag it gives is an upper bound)."""
    shots = []
    end = time.time() + seconds
    while time.time() < end:
        t0 = time.time()
        path = os.path.join(str(out_dir), f"{prefix}-{len(shots):03d}.png")
        page.screenshot(path=path, timeout=120_000)
        shots.append((time.time(), path))
        page.wait_for_timeout(max(0.0, every_s - (time.time() - t0)) * 1000.0)
    return shots


# Counts the page's animation frames: the viewer (egui) draws one per requestAnimationFrame, and
# takes in new data only about 10 ms per drawn frame, so its frame rate bounds what it can follow.
COUNT_FRAMES_JS = """
window.__frames = 0;
const _raf = window.requestAnimationFrame.bind(window);
window.requestAnimationFrame = (cb) => _raf((t) => { window.__frames++; cb(t); });
"""


def watch_live(scenario: str, speed: float, watch_s: float, tmp_path, *, sim_id="live",
               every_s: float = 1.0, server_args=(), panel_args=()):
    """A real `udoftt serve SCENARIO --speed SPEED`, `udoftt panel --connect --web --save` on
    it, and the web viewer opened in headless chromium while the flight is under way, watched
    for `watch_s` wall seconds, a screenshot every `every_s`. Each screenshot's readout is read
    (OCR) after the watch, so tesseract takes no CPU from the viewer meanwhile. Returns a dict:
    first_render_s (page opened -> the first screenshot with a readable sim t), lags [(wall,
    shown sim t, server sim t, lag in sim s, lag in wall s)] while the server flies, shown,
    frames, viewer_fps (frames the page drew a second), the .rrd path and the load average."""
    from playwright.sync_api import sync_playwright

    from tests.server_harness import ServerProcess

    rrd = os.path.join(str(tmp_path), f"{scenario}-live.rrd")
    srv = ServerProcess(scenario, tmp_path, "--speed", str(speed), "--paused", *server_args,
                        sim_id=sim_id)
    clock = None
    out = {"rrd": rrd, "load_before": os.getloadavg()}
    try:
        with web_panel("--connect", srv.endpoint, "--id", sim_id, "--save", rrd, *panel_args,
                       live=True) as (url, _gport):
            srv.control("resume")
            clock = SimClock(srv)
            with sync_playwright() as p:
                browser = p.chromium.launch(executable_path=chromium(), args=BROWSER_ARGS,
                                            headless=True)
                page = browser.new_page(viewport={"width": 1600, "height": 1000})
                page.add_init_script(COUNT_FRAMES_JS)
                page.route("**/*", lambda r: r.continue_()
                           if urllib.parse.urlparse(r.request.url).hostname
                           in ("127.0.0.1", "localhost") else r.abort())
                t_open = time.time()
                page.goto(url + "&renderer=webgl&persist=0", wait_until="domcontentloaded")
                frames = screenshots(page, watch_s, every_s, tmp_path, prefix=scenario)
                out["viewer_fps"] = page.evaluate("window.__frames") / (time.time() - t_open)
                browser.close()
            clock.stop()
        out["load_after"] = os.getloadavg()
    finally:
        if clock is not None:
            clock.stop()
        srv.stop()
    out["t_open"], out["frames"] = t_open, frames
    box = None              # the layout does not move: found in one of the last frames
    for _wall, png in frames[::-1][:3]:
        box = find_readout_box(png, tmp_path)
        if box is not None:
            break
    shown = []
    for wall, png in frames if box is not None else []:
        s = readout_sim_t(png, box, tmp_path)
        if s is not None:
            shown.append((wall, s))
    out["readout_box"] = box
    out["first_render_s"] = (shown[0][0] - t_open) if shown else None
    t_end = max(t for _w, t in clock.samples)
    # while the server flies (after its end the page and the server agree on the last frame)
    out["lags"] = [(w, s, clock.sim_at(w), clock.sim_at(w) - s, w - clock.wall_at(s))
                   for w, s in shown if clock.sim_at(w) < t_end - 1e-6]
    out["shown"] = shown
    return out


def rrd_stats(rrd: str) -> str:
    from instruments.logging_sinks import rerun_cli
    st = subprocess.run([rerun_cli(), "rrd", "stats", rrd], capture_output=True, text=True,
                        timeout=300)
    assert st.returncode == 0, st.stderr
    return st.stdout + st.stderr
