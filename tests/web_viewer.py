"""The panel in rerun's web viewer, for the browser tests: `udoftt panel --web` in a
subprocess, Debian's chromium driven by playwright (headless, loopback only, WebGL rendered on
the CPU by Mesa's llvmpipe), pixel counts of a view's colours and OCR of the titles with
tesseract."""
from __future__ import annotations

import concurrent.futures
import contextlib
import math
import os
import re
import shutil
import statistics
import subprocess
import sys
import time
import urllib.parse

import numpy as np

from tests.conftest import REPO
from tests.server_harness import free_port

# WebGL without a GPU: headless chromium's default is SwiftShader (ANGLE on its Vulkan); told to
# use the GPU through ANGLE's GL-on-EGL backend it gets Mesa's llvmpipe (Debian's libegl-mesa0,
# libgl1-mesa-dri), which draws the live panel's frames in about 40 % of SwiftShader's CPU time
# here (docs/panel.md, "Watching live in a browser").
BROWSER_ARGS = ["--no-sandbox", "--enable-gpu", "--ignore-gpu-blocklist", "--use-gl=angle",
                "--use-angle=gl-egl", "--disable-background-networking",
                "--disable-dev-shm-usage"]

WEBGL_RENDERER_JS = """() => { const gl = document.createElement('canvas').getContext('webgl2');
  if (!gl) return 'no WebGL 2';
  const info = gl.getExtension('WEBGL_debug_renderer_info');
  return info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER); }"""


def webgl_renderer(page) -> str:
    """The page's WebGL 2 renderer, e.g. "ANGLE (Mesa/X.org, llvmpipe (LLVM 15.0.6 256 bits),
    OpenGL ES 3.2)"; the browser tests say what they drew with."""
    return page.evaluate(WEBGL_RENDERER_JS)


def chromium() -> str:
    path = shutil.which("chromium") or "/usr/bin/chromium"
    assert os.path.exists(path), "apt-get install -y chromium tesseract-ocr"
    assert shutil.which("tesseract"), "apt-get install -y tesseract-ocr"
    import ctypes.util
    assert ctypes.util.find_library("EGL_mesa"), "apt-get install -y libegl-mesa0 libgl1-mesa-dri"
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


def launch_page(p, viewport=(1600, 1000), init_script: str | None = None):
    """(browser, page): headless Debian chromium on llvmpipe (BROWSER_ARGS), a page of
    `viewport` pixels whose requests off loopback are refused (the machine has no network and
    the tests must not depend on one); `init_script` runs in the page before its own scripts."""
    browser = p.chromium.launch(executable_path=chromium(), args=BROWSER_ARGS, headless=True)
    page = browser.new_page(viewport={"width": viewport[0], "height": viewport[1]})
    if init_script:
        page.add_init_script(init_script)
    page.route("**/*", lambda r: r.continue_() if urllib.parse.urlparse(r.request.url).hostname
               in ("127.0.0.1", "localhost") else r.abort())
    return browser, page


def goto_viewer(page, url: str, wait_until: str = "load") -> None:
    """Open rerun's web viewer at `url` with WebGL (not WebGPU) and nothing persisted."""
    page.goto(url + "&renderer=webgl&persist=0", wait_until=wait_until)


def open_viewer(p, url: str):
    """(browser, page) with the viewer's canvas up; requests off loopback are refused."""
    browser, page = launch_page(p)
    goto_viewer(page, url)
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
        """When the server reached sim_t (its sim time never goes back within one run; for the
        time it waited paused at, the moment it left it)."""
        w, t = np.array(self.samples).T
        i0 = int(np.nonzero(t == t[0])[0][-1])
        return float(np.interp(sim_t, t[i0:], w[i0:]))


def _process_label(pid: str) -> str:
    """A short name a reader can place: chromium's process type, the udoftt command, else the
    program's name."""
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            argv = [a.decode(errors="replace") for a in f.read().split(b"\0") if a]
        with open(f"/proc/{pid}/comm") as f:
            comm = f.read().strip()
    except OSError:
        return "?"
    # chromium's child processes rewrite their command line as one space-separated string
    kind = re.search(r"(?:^| )--type=(\S+)", " ".join(argv))
    if kind:
        return f"{comm} {kind.group(1)}"
    if "sim_server" in argv:
        i = argv.index("sim_server")
        return "udoftt " + " ".join(argv[i + 1:i + 3])
    if "pytest" in " ".join(argv[:3]):
        return "pytest"
    return comm


def cpu_snapshot():
    """(wall time, /proc/stat's cpu counters, {pid: (label, user + system ticks)}): two of
    them bound a watch's CPU (cpu_summary). Labelled now: a child that has exited by the
    second snapshot and not yet been waited for keeps its ticks but not its command line."""
    with open("/proc/stat") as f:
        total = [int(v) for v in f.readline().split()[1:]]
    procs = {}
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open(f"/proc/{pid}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        procs[pid] = (_process_label(pid), int(fields[11]) + int(fields[12]))  # utime, stime
    return time.time(), total, procs


def cpu_summary(before, after, top: int = 6) -> str:
    """The machine's CPU between two cpu_snapshot()s: how busy its cores were, the share the
    hypervisor gave to other guests (steal), and the processes that used the most, in
    cores. On a fall-behind this says whether the browser had the machine to itself."""
    (w0, c0, p0), (w1, c1, p1) = before, after
    d = [b - a for a, b in zip(c0, c1)]
    ticks = sum(d[:8]) or 1                       # user nice system idle iowait irq softirq steal
    busy = 1.0 - (d[3] + d[4]) / ticks
    steal = d[7] / ticks
    hz = os.sysconf("SC_CLK_TCK")
    wall = max(w1 - w0, 1e-9)
    used = sorted(((t - p0.get(pid, (label, 0))[1], p0.get(pid, (label, 0))[0])
                   for pid, (label, t) in p1.items()), reverse=True)[:top]
    names = ", ".join(f"{label} {dt / hz / wall:.2f}" for dt, label in used if dt > 0)
    gone = [pid for pid, (label, _t) in p0.items() if label.endswith("gpu-process")
            and pid not in p1]
    return (f"the machine {busy:.0%} busy over {wall:.0f} s ({steal:.1%} stolen by the "
            f"hypervisor); cores used: {names}"
            + (f"; chromium's GPU process {', '.join(gone)} ended during it" if gone else ""))


def _tesseract_sim_t(img, psm: str, out: str) -> float | None:
    from PIL import Image

    img = img.resize((img.width * 3, img.height * 3), Image.LANCZOS)
    img.save(out)
    # one thread each: watch_live reads its frames two at a time
    text = subprocess.run(["tesseract", out, "-", "--psm", psm], capture_output=True, text=True,
                          timeout=120, env={**os.environ, "OMP_THREAD_LIMIT": "1"}).stdout
    m = SIM_T.search(text.replace("\n", " "))
    return float(m.group(1).replace(",", "")) if m else None


# the readout's first line ("sim t 1,234.5 s  h") within its box: find_readout_box's pad puts it
# at the box's top left
READOUT_LINE = (0, 0, 170, 22)


def readout_sim_t(png: str, box, work_dir) -> float | None:
    """The sim time the panel's readout shows in a screenshot: the readout's tile cropped
    (box: left, top, right, bottom in page pixels; None: the png is that box already), 3x
    upscaled, read by tesseract: its first line alone as one line of text (read right far more
    often than the tile with the events table beside it), else the whole box as a block."""
    from PIL import Image

    img = Image.open(png).convert("L")
    if box is not None:
        img = img.crop(box)
    line = img.crop((READOUT_LINE[0], READOUT_LINE[1], min(READOUT_LINE[2], img.width),
                     min(READOUT_LINE[3], img.height)))
    out = os.path.join(str(work_dir), os.path.basename(png) + ".readout.png")
    t = _tesseract_sim_t(line, "7", out)
    return t if t is not None else _tesseract_sim_t(img, "6", out)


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


def screenshots(page, seconds: float, every_s: float, out_dir, prefix: str = "shot", clip=None):
    """[(wall time asked, wall time returned, png path)], one every `every_s` for `seconds`;
    `clip` (left, top, right, bottom page pixels): only that box. (Chromium's screencast, CDP
    Page.startScreencast, sends no new frame while only the viewer's WebGL canvas changes, so
    it cannot follow the viewer.)"""
    shots = []
    kw = {}
    if clip is not None:
        kw["clip"] = {"x": clip[0], "y": clip[1], "width": clip[2] - clip[0],
                      "height": clip[3] - clip[1]}
    end = time.time() + seconds
    while time.time() < end:
        t0 = time.time()
        path = os.path.join(str(out_dir), f"{prefix}-{len(shots):03d}.png")
        page.screenshot(path=path, timeout=120_000, **kw)
        shots.append((t0, time.time(), path))
        page.wait_for_timeout(max(0.0, every_s - (time.time() - t0)) * 1000.0)
    return shots


# In the page: counts its animation frames (the viewer, egui, draws one per requestAnimationFrame)
# and, when asked (window.__grab = {x, y, w, h, asked}), copies the box of the frame just drawn
# into a 2-D canvas at the end of that frame's callback, while the WebGL drawing buffer still
# holds it, reads a pixel back (which waits for the rasterizer to finish the frame) and stamps
# the moment (the page's clock, ms since the epoch): the frame's pixels were complete then, and
# the compositor puts them on screen right after.
PAGE_JS = """
window.__frames = 0; window.__grab = null; window.__grabs = [];
// a lost WebGL context (chromium's GPU process gone) stops the viewer's frames: say when
window.__webgl_lost = [];
document.addEventListener('webglcontextlost', () => window.__webgl_lost.push(Date.now() / 1000),
                          true);
const _raf = window.requestAnimationFrame.bind(window);
window.requestAnimationFrame = (cb) => _raf((t) => {
  window.__frames++;
  cb(t);
  const g = window.__grab;
  const src = document.getElementById('the_canvas_id');
  if (g !== null && src && src.width > 0) {
    window.__grab = null;
    const c = document.createElement('canvas');
    c.width = g.w; c.height = g.h;
    const ctx = c.getContext('2d', {willReadFrequently: true});
    ctx.drawImage(src, g.x, g.y, g.w, g.h, 0, 0, g.w, g.h);
    ctx.getImageData(0, 0, 1, 1);
    window.__grabs.push({asked: g.asked, ready: performance.timeOrigin + performance.now(),
                         png: c.toDataURL('image/png')});
  }
});
"""


def page_grabs(page, seconds: float, every_s: float, out_dir, box, prefix: str = "grab"):
    """[(wall time asked, wall time the frame was complete, png path)]: every `every_s` for
    `seconds`, the readout's box (left, top, right, bottom page pixels) of the next frame the
    viewer draws, copied by the page itself (PAGE_JS); a frame is stamped when drawn, not when
    a screenshot of it got back (CDP screenshots took 1-2 s here, most of it waiting)."""
    import base64

    shots = []
    x, y, w, h = box[0], box[1], box[2] - box[0], box[3] - box[1]
    end = time.time() + seconds
    while time.time() < end:
        t0 = time.time()
        page.evaluate("(g) => { window.__grab = g; }",
                      {"x": x, "y": y, "w": w, "h": h, "asked": t0 * 1000.0})
        page.wait_for_timeout(max(0.0, every_s - (time.time() - t0)) * 1000.0)
        for g in page.evaluate("() => window.__grabs.splice(0)"):
            path = os.path.join(str(out_dir), f"{prefix}-{len(shots):03d}.png")
            with open(path, "wb") as f:
                f.write(base64.b64decode(g["png"].split(",", 1)[1]))
            shots.append((g["asked"] / 1000.0, g["ready"] / 1000.0, path))
    return shots


def watch_live(scenario: str, speed: float, watch_s: float, tmp_path, *, sim_id="live",
               every_s: float = 1.0, server_args=(), panel_args=(), join: str = "start",
               viewport=(1280, 800), first_render_timeout_s: float = 60.0,
               capture: str = "page"):
    """A real `udoftt serve SCENARIO --speed SPEED`, `udoftt panel --connect --web --save` on
    it, and the web viewer in headless chromium, watched for `watch_s` wall seconds of flight,
    the readout read every `every_s`.

    join "start": the page is opened while the server waits paused at t 0 (a user opening the
    panel, then starting the flight); once the readout shows (first_render_s: from opening the
    page to the return of the first whole-page screenshot that shows it, not counting
    tesseract's reading of it), the server is resumed, so the whole flight is watched. join
    "mid": the server is resumed first and the page opened while the flight is under way (the
    viewer then takes in the history first).

    The readout's box is found by tesseract on whole-page screenshots. Then, capture "page"
    (default): the page copies that box out of the next frame the viewer draws and stamps when
    the frame's pixels were complete (PAGE_JS, page_grabs); the lag is the server's sim time
    then minus the readout's, in wall seconds. capture "screenshot": CDP screenshots of the box,
    each stamped when asked for and when returned, so the lag from the return stamp is an upper
    bound and from the request stamp a lower one (a screenshot took 1-2 s here, most of it
    waiting for a frame). The images are read after the watch. Returns a dict: first_render_s,
    lags [(wall drawn (page) or returned (screenshot), shown sim t, server sim t then, lag in
    sim s, lag in wall s, lag in wall s from the request)] while the server flies, shown,
    frames, viewer_fps, webgl (the renderer), the .rrd path, the load average, the server's
    last sim time (t_end) and its exit code at the watch's end (server_exit, None if it still
    ran), each reading's lag split into the panel's part and the viewer's (split,
    lag_split), the machine's CPU over the watch (cpu, cpu_summary: the processes still
    running at its end) and when, from opening the page, the page lost its WebGL context
    (webgl_lost: chromium's GPU process ended; the viewer then draws no more)."""
    from playwright.sync_api import sync_playwright

    from tests.server_harness import ServerProcess

    assert join in ("start", "mid"), join
    assert capture in ("page", "screenshot"), capture
    rrd = os.path.join(str(tmp_path), f"{scenario}-live.rrd")
    srv = ServerProcess(scenario, tmp_path, "--speed", str(speed), "--paused", *server_args,
                        sim_id=sim_id)
    clock = None
    out = {"rrd": rrd, "load_before": os.getloadavg(), "join": join, "viewport": viewport}
    frames, box, t_open, first = [], None, None, None
    try:
        with web_panel("--connect", srv.endpoint, "--id", sim_id, "--save", rrd, *panel_args,
                       live=True) as (url, _gport):
            clock = SimClock(srv)
            if join == "mid":
                srv.control("resume")
            with sync_playwright() as p:
                browser, page = launch_page(p, viewport, init_script=PAGE_JS)
                t_open = time.time()
                goto_viewer(page, url, wait_until="domcontentloaded")
                out["webgl"] = webgl_renderer(page)
                # the readout's box: whole-page shots until tesseract finds "sim t"
                deadline = t_open + first_render_timeout_s
                n = 0
                while box is None and time.time() < deadline:
                    t0 = time.time()
                    path = os.path.join(str(tmp_path), f"{scenario}-page-{n:03d}.png")
                    page.screenshot(path=path, timeout=120_000)
                    t_shot = time.time()   # the page showed this by now; tesseract's time is ours
                    n += 1
                    found = find_readout_box(path, tmp_path)
                    if found is not None and readout_sim_t(path, found, tmp_path) is not None:
                        box, first = found, t_shot - t_open
                        break
                    page.wait_for_timeout(max(0.0, 2.0 - (time.time() - t0)) * 1000.0)
                if box is not None:
                    cpu0 = cpu_snapshot()
                    if join == "start":
                        srv.control("resume")
                    if capture == "page":
                        frames = page_grabs(page, watch_s, every_s, tmp_path, box,
                                            prefix=scenario)
                    else:
                        frames = screenshots(page, watch_s, every_s, tmp_path,
                                             prefix=scenario, clip=box)
                    out["cpu"] = cpu_summary(cpu0, cpu_snapshot())
                    out["webgl_lost"] = [t - t_open for t in page.evaluate("window.__webgl_lost")]
                out["viewer_fps"] = page.evaluate("window.__frames") / (time.time() - t_open)
                browser.close()
            clock.stop()
        out["load_after"] = os.getloadavg()
    finally:
        if clock is not None:
            clock.stop()
        out["server_exit"] = srv.proc.poll()    # 0: it flew to the end (--exit-at-end)
        srv.stop()
    out["t_open"], out["frames"], out["readout_box"] = t_open, frames, box
    out["first_render_s"] = first
    # read after the watch, when the machine is free again: as many at a time as it has cores
    with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        read = list(pool.map(lambda f: readout_sim_t(f[2], None, tmp_path), frames))
    shown = [(t_req, t_ret, s) for (t_req, t_ret, _png), s in zip(frames, read) if s is not None]
    running = [(w, t) for w, t in clock.samples]
    t_end = max(t for _w, t in running)
    t_start = min(t for _w, t in running if t > 0.0) if any(t > 0.0 for _w, t in running) else 0.0
    out["t_end"] = t_end
    shown, out["misread"] = split_misreads(shown, clock, speed)
    # while the server flies (before it starts and after its end the page and the server agree)
    out["lags"] = [(w1, s, clock.sim_at(w1), clock.sim_at(w1) - s, w1 - clock.wall_at(s),
                    w0 - clock.wall_at(s))
                   for w0, w1, s in shown
                   if t_start <= clock.sim_at(w0) and clock.sim_at(w1) < t_end - 1e-6]
    out["shown"] = shown
    out["split"] = lag_split(rrd, clock, out["lags"]) if os.path.exists(rrd) else []
    return out


def readout_rows(rrd: str) -> list[tuple[float, float]]:
    """(sim time s, wall time s it was logged at) of every readout the panel logged, from its
    saved .rrd: rerun stamps each row with the logging process's clock (`log_time`), the
    same clock as time.time() here."""
    from rerun.chunk import RrdReader

    from instruments import blueprint as bp
    rows = []
    for chunk in RrdReader(rrd).stream():
        if chunk.entity_path.lstrip("/") != bp.READOUT or chunk.is_static:
            continue
        rb = chunk.to_record_batch()
        rows += [(t / 1e9, w / 1e9) for t, w in
                 zip(rb.column(bp.TIMELINE).cast("int64").to_pylist(),
                     rb.column("log_time").cast("int64").to_pylist())]
    return sorted(rows)


def lag_split(rrd: str, clock, lags) -> list[tuple[float, float]]:
    """Each reading's lag in two parts, wall seconds: (panel, viewer). The panel's part runs
    from the server reaching the readout's sim time to the panel logging that readout (Zenoh
    and the panel's render tick); the viewer's from the logging to the page drawing it (the
    readout's own age until the next display replaces it included: up to half a wall second
    at 2 Hz). The readout is matched by its sim time (shown to 0.1 s, the displays seconds of
    sim time apart); a reading with no readout within 0.1 s is left out."""
    rows = readout_rows(rrd)
    if not rows:
        return []
    t_rows = np.array([t for t, _w in rows])
    out = []
    for w_drawn, s, *_rest in lags:
        i = int(np.argmin(np.abs(t_rows - s)))
        if abs(t_rows[i] - s) <= 0.1 + 1e-9:
            w_logged = rows[i][1]
            out.append((w_logged - clock.wall_at(rows[i][0]), w_drawn - w_logged))
    return out


def split_summary(split) -> str:
    """Where the lag was: the panel's part (the server reaching a sim time to the panel
    logging its readout) and the viewer's (the logging to the page drawing it, the readout's
    age included), lag_split; a failure then says which one fell behind."""
    if not split:
        return "lag not split (no readout matched in the .rrd)"
    panel, viewer = [p for p, _v in split], [v for _p, v in split]
    return (f"of the lag, the panel's part median {statistics.median(panel):.2f} s, max "
            f"{max(panel):.2f} s, the viewer's median {statistics.median(viewer):.2f} s, max "
            f"{max(viewer):.2f} s ({len(split)} readings matched)")


def machine_summary(r) -> str:
    """The machine over a watch (cpu_summary) and any lost WebGL context, for the callers'
    summaries: whether the browser had the machine to itself, and whether it still drew."""
    out = r.get("cpu", "no CPU read")
    if r.get("webgl_lost"):
        out += f"; the page lost its WebGL context at {r['webgl_lost']} s after opening it"
    return out


def split_misreads(shown, clock, speed: float):
    """(readings kept, readings that cannot be what the page showed): the viewer follows the
    newest data and the flight only goes forward, so the readout's sim time never goes back
    and is never ahead of the server (by more than half a wall second, the status polling's
    own uncertainty). A reading that does either is tesseract's: seen over whole flights, a
    thousands digit read one lower (2,0xx as 1,0xx: 1,005 s of sim time "behind"). The
    callers count them (the tests allow one in a hundred)."""
    kept, misread, last = [], [], -math.inf
    for w0, w1, s in shown:
        if s > clock.sim_at(w1) + 0.5 * speed or s < last - 0.05:
            misread.append((w0, w1, s))
        else:
            kept.append((w0, w1, s))
            last = s
    return kept, misread


def rrd_stats(rrd: str) -> str:
    from instruments.logging_sinks import rerun_cli
    st = subprocess.run([rerun_cli(), "rrd", "stats", rrd], capture_output=True, text=True,
                        timeout=300)
    assert st.returncode == 0, st.stderr
    return st.stdout + st.stderr
