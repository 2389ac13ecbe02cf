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


def screencast(page, seconds: float, every_s: float, out_dir, prefix: str = "frame"):
    """[(wall time the frame was drawn, png path)] from Chromium's screencast (CDP
    Page.startScreencast) for `seconds`, one frame kept every `every_s`: each frame carries
    the time the compositor drew it, so a page's content can be compared with a clock without
    a screenshot's own delay (1-6 s under the software rasterizer)."""
    import base64

    cdp = page.context.new_cdp_session(page)
    frames, acks, last = [], [], [-1e9]

    def on_frame(ev):
        acks.append(ev["sessionId"])
        ts = float(ev.get("metadata", {}).get("timestamp") or time.time())
        if ts - last[0] >= every_s:
            last[0] = ts
            path = os.path.join(str(out_dir), f"{prefix}-{len(frames):03d}.png")
            with open(path, "wb") as fh:
                fh.write(base64.b64decode(ev["data"]))
            frames.append((ts, path))

    cdp.on("Page.screencastFrame", on_frame)
    cdp.send("Page.startScreencast", {"format": "png", "everyNthFrame": 1})
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        page.wait_for_timeout(100)
        while acks:
            cdp.send("Page.screencastFrameAck", {"sessionId": acks.pop()})
    cdp.send("Page.stopScreencast")
    cdp.detach()
    return frames
