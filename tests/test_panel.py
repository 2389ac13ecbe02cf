"""The instrument panel end to end: a recorded Case III session becomes a .rrd that the rerun CLI
verifies, with every view's entities and the expected number of samples; a live panel on a real
server over Zenoh; the web viewer in headless Chromium shows the views (OCR of the titles).

Real parts only: the `udoftt` CLI in subprocesses, real session files, the real `rerun` CLI and
RrdReader, a real Zenoh server, Debian's chromium driven by playwright, tesseract.
"""
from __future__ import annotations

import collections
import math
import os
import re
import subprocess
import sys
import time
import urllib.parse

import numpy as np
import pytest

from instruments import attitude, live_rate
from instruments import blueprint as bp
from instruments.logging_sinks import rerun_cli
from sim_server.session.reader import read_session
from tests.conftest import REPO, udoftt
from tests import web_viewer
from tests.server_harness import ServerProcess, free_port

DISPLAY_EVERY, PREDICT_EVERY = 1.0, 100.0

DISPLAY_ENTITIES = [bp.HV_CURRENT, bp.MAP_CURRENT, bp.ATT_VEHICLE, bp.ATT_VELOCITY, bp.ADI_BALL,
                    bp.ADI_LINES, bp.ADI_LABELS, bp.READOUT]
TRAIL_ENTITIES = [bp.HV_FLOWN, bp.MAP_TRACK]
PREDICTION_ENTITIES = [bp.HV_PREDICTED, bp.MAP_PREDICTED_TRACK, bp.MAP_LANDING, bp.MAP_FOOTPRINT,
                       bp.MAP_FOOTPRINT_POINTS, bp.MAP_MAX_CROSS_RANGE]
SERIES_ENTITIES = list(bp.SERIES) + list(bp.ANGLES)
STATIC_ENTITIES = ([f"{bp.HV_CORRIDOR}/{n}" for n in ("glide_clmax", "glide_alpha", "glide_clmax_rot",
                                                      "glide_alpha_rot", "heating", "qbar",
                                                      "circular", "recovery")]
                   + [bp.MAP_START, bp.ATT_MESH, bp.ATT_HORIZON,
                      f"{bp.ADI_FRAME}/ring"])


def rows_by_entity(path):
    from rerun.chunk import RrdReader
    reader = RrdReader(str(path))
    timed, static = collections.Counter(), collections.Counter()
    for chunk in reader.stream():
        (static if chunk.is_static else timed)[chunk.entity_path.lstrip("/")] += chunk.num_rows
    return reader, timed, static


@pytest.fixture(scope="module")
def case3_session(tmp_path_factory):
    out = tmp_path_factory.mktemp("panel") / "case3.msgpack"
    r = udoftt("run", "case3", "--dt", "0.1", "--out", str(out))
    assert r.returncode == 0, r.stderr
    return out


@pytest.fixture(scope="module")
def case3_rrd(case3_session):
    rrd = case3_session.with_suffix(".rrd")
    r = udoftt("panel", "--session", str(case3_session), "--save", str(rrd), "--display-every",
               str(DISPLAY_EVERY), "--predict-every", str(PREDICT_EVERY))
    assert r.returncode == 0, r.stdout + r.stderr
    return rrd


@pytest.mark.slow
def test_rrd_passes_the_rerun_cli(case3_rrd):
    cli = rerun_cli()
    v = subprocess.run([cli, "rrd", "verify", str(case3_rrd)], capture_output=True, text=True,
                       timeout=120)
    assert v.returncode == 0, v.stderr
    assert "1 file verified" in v.stderr, v.stderr          # "0 files verified" also exits 0
    st = subprocess.run([cli, "rrd", "stats", str(case3_rrd)], capture_output=True, text=True,
                        timeout=120)
    assert st.returncode == 0, st.stderr
    assert re.search(r"chunk", st.stdout + st.stderr, re.I)
    pr = subprocess.run([cli, "rrd", "print", str(case3_rrd)], capture_output=True, text=True,
                        timeout=120)
    assert pr.returncode == 0, pr.stderr
    printed = set(re.findall(r" - (/\S+) - ", pr.stdout + pr.stderr))
    want = DISPLAY_ENTITIES + TRAIL_ENTITIES + PREDICTION_ENTITIES + SERIES_ENTITIES + \
        STATIC_ENTITIES + [bp.EVENTS]
    missing = [e for e in want if "/" + e not in printed]
    assert not missing, missing


@pytest.mark.slow
def test_rrd_has_every_view_with_the_expected_samples(case3_session, case3_rrd):
    s = read_session(str(case3_session))
    states = s.of_type("state")
    events = s.of_type("event")
    times = [float(r["t_s"]) for r in states]
    # expected counts, from the rules stated in instruments.panel
    n_display, last = 0, -1
    for i, t in enumerate(times):
        k = math.floor(t / DISPLAY_EVERY + 1e-9)
        if k > last or i == len(times) - 1:
            n_display += 1
            last = k
    n_pred, last = 0, -1
    for r, t in zip(states, times):
        k = math.floor(t / PREDICT_EVERY + 1e-9)
        if k > last:
            last = k
            n_pred += r["alt_ft"] > 100_000.0
    reader, timed, static = rows_by_entity(case3_rrd)
    assert [(r.application_id) for r in reader.recordings()] == [bp.APP_ID]
    assert len(reader.blueprints()) >= 1                       # the layout travels in the file
    # n_display and n_pred are counted above from the session's own times (not pins); the
    # 2_150 and 22 are REGRESSION PINS of that count for this scenario at the shipped rates,
    # taken from our own output, not a published number
    assert len(states) > 20_000 and n_display == 2_150 and n_pred == 22
    for e in SERIES_ENTITIES:
        assert timed[e] == len(states), (e, timed[e])
    for e in DISPLAY_ENTITIES:
        assert timed[e] == n_display, (e, timed[e])
    for e in TRAIL_ENTITIES:
        assert timed[e] == n_display - 1, (e, timed[e])
    for e in PREDICTION_ENTITIES:
        assert timed[e] == n_pred, (e, timed[e])
    assert timed[bp.EVENTS] == len(events) >= 4               # first min / max, the bank step, end
    for e in STATIC_ENTITIES:
        assert static[e] >= 1, e


def test_attitude_conventions():
    """The vehicle's nose in NED is (cos th cos psi, cos th sin psi, -sin th), and the ADI horizon
    moves down for nose up and turns counter-clockwise on screen for a right bank."""
    from sim_server.dynamics import frames
    for phi, th, psi in ((0.0, 14.0, 120.0), (45.0, 10.0, 350.0), (-30.0, -5.0, 60.0)):
        c = frames.C_body_from_ned_euler(*map(math.radians, (phi, th, psi)))
        q = attitude.ned_from_body_xyzw(frames.quat_from_C(c))
        nose = attitude.rotate(q, [1.0, 0.0, 0.0])
        t, p = math.radians(th), math.radians(psi)
        assert np.allclose(nose, [math.cos(t) * math.cos(p), math.cos(t) * math.sin(p), -math.sin(t)])
        right = attitude.rotate(q, [0.0, 1.0, 0.0])
        assert abs(right[2] - math.sin(math.radians(phi)) * math.cos(t)) < 1e-12   # right wing down
    level = attitude.adi_dynamic(0.0, 0.0, 0.0)["horizon"][0]
    up = attitude.adi_dynamic(10.0, 0.0, 0.0)["horizon"][0]
    assert abs(level[:, 1]).max() < 1e-9 and np.all(up[:, 1] > 30.0)       # y down: lower
    banked = attitude.adi_dynamic(0.0, 30.0, 0.0)["horizon"][0]
    r_end = banked[np.argmax(banked[:, 0])]
    assert r_end[1] < -10.0                                    # right end higher on screen


def test_panel_cli_errors(tmp_path):
    r = udoftt("panel", "--session", str(tmp_path / "nope.msgpack"), "--save", str(tmp_path / "x.rrd"))
    assert r.returncode == 2 and "no such file" in r.stderr and "Traceback" not in r.stderr
    r = udoftt("panel", "--session", str(tmp_path / "nope.msgpack"))
    assert r.returncode == 2 and "no output" in r.stderr
    r = udoftt("panel", "--session", "x.msgpack", "--connect", "tcp/127.0.0.1:1", "--save", "x.rrd")
    assert r.returncode == 2 and "cannot be combined" in r.stderr
    bad = tmp_path / "bad.msgpack"
    bad.write_bytes(b"not a session")
    r = udoftt("panel", "--session", str(bad), "--save", str(tmp_path / "x.rrd"))
    assert r.returncode == 2 and "session" in r.stderr and "Traceback" not in r.stderr
    port = free_port()
    r = udoftt("panel", "--connect", f"tcp/127.0.0.1:{port}", "--save", str(tmp_path / "x.rrd"),
               timeout=60)
    assert r.returncode == 3 and "no udoftt server" in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


@pytest.mark.slow
def test_live_panel_over_zenoh(tmp_path):
    """A real server at 20x publishing every frame; the panel subscribes, logs and predicts in
    its background process; the .rrd has series, displays, predictions and the events."""
    srv = ServerProcess("case3", tmp_path, "--speed", "20", sim_id="live")
    rrd = tmp_path / "live.rrd"
    try:
        r = subprocess.run([sys.executable, "-m", "sim_server", "panel", "--connect", srv.endpoint,
                            "--save", str(rrd), "--duration", "14", "--predict-every", "2"],
                           capture_output=True, text=True, timeout=120, cwd=REPO)
    finally:
        srv.stop()
    assert r.returncode == 0, r.stdout + r.stderr
    assert "watching udoftt/live (case3)" in r.stdout
    v = subprocess.run([rerun_cli(), "rrd", "verify", str(rrd)], capture_output=True, text=True)
    assert v.returncode == 0 and "1 file verified" in v.stderr, v.stderr
    _reader, timed, static = rows_by_entity(rrd)
    assert_live_recording_is_light(rrd, r.stdout, timed, SERIES_ENTITIES)
    assert 10 <= timed[bp.ATT_VEHICLE] <= 14 * live_rate.DISPLAY_HZ + 1   # at most DISPLAY_HZ a second
    assert live_chunks_per_s(timed, SERIES_ENTITIES, 14.0) <= LIVE_CHUNKS_PER_S
    assert timed[bp.MAP_FOOTPRINT] >= 2                       # the background predictor ran
    assert timed[bp.EVENTS] >= 2                              # first minimum, the 185 s bank step
    assert static[f"{bp.HV_CORRIDOR}/glide_clmax"] == 1


# Regression pin, measured on our own output (issue 17): chunks a live panel sends per wall second.
# With 5 display updates a second and a nine-entity ADI it sent about 80 (case3 at 20x, 14 s) and
# rerun's web viewer fell minutes behind; with a three-entity ADI, measured 25.1 at DISPLAY_HZ 1
# and 29.8-29.9 at DISPLAY_HZ 2 (the pin about a fifth above that, far under the 80).
LIVE_CHUNKS_PER_S = 36.0


def live_chunks_per_s(timed, series_entities, wall_s: float) -> float:
    """An upper bound on the chunks a live panel sent per wall second, from its saved .rrd:
    every timed row of a display entity at most one chunk (the batcher may merge some), each
    series entity one chunk per FLUSH_EVERY_S (send_columns) plus the final flush."""
    display_rows = sum(n for e, n in timed.items() if e not in series_entities)
    series = sum(1 for e in series_entities if timed[e]) * (wall_s / live_rate.FLUSH_EVERY_S + 1)
    rate = (display_rows + series) / wall_s
    print(f"live panel: at most {rate:.1f} chunks a wall second ({display_rows} display rows)")
    return rate


def assert_live_recording_is_light(rrd, stdout, timed, series_entities):
    """A live recording: compacted (no "unoptimized" from `rerun rrd stats`), the series
    thinned (instruments.live_rate: 10 Hz of sim time, then the dead band) yet every entity
    sampled at least every MAX_GAP_S."""
    from instruments import live_rate
    st = subprocess.run([rerun_cli(), "rrd", "stats", str(rrd)], capture_output=True, text=True)
    assert st.returncode == 0 and "unoptimized" not in st.stdout + st.stderr, st.stdout[-800:]
    m = re.search(r"(\d+) states \((\d+) to the series\)", stdout)
    assert m, stdout
    frames, sent = int(m.group(1)), int(m.group(2))
    assert sent == sum(timed[e] for e in series_entities)
    assert frames > 2_000 and sent < frames * len(series_entities) / 10, (frames, sent)
    from rerun.chunk import RrdReader
    times = collections.defaultdict(list)
    for chunk in RrdReader(str(rrd)).stream():
        e = chunk.entity_path.lstrip("/")
        if e in series_entities and not chunk.is_static:
            rb = chunk.to_record_batch()
            times[e] += [x / 1e9 for x in rb.column(bp.TIMELINE).cast("int64").to_pylist()]
    for e in series_entities:
        t = np.sort(times[e])
        # the first frame the panel hears starts the 0.1 s grid wherever it falls
        assert len(t) >= 3 and np.all(np.diff(t)[1:] >= live_rate.SERIES_EVERY_S - 1e-6), e
        assert np.diff(t).max() <= live_rate.MAX_GAP_S + live_rate.SERIES_EVERY_S + 1e-6, e


def geo_rows(rrd, entities):
    """{entity: [(sim time s, [lat, lon] points of that row)]} of the map entities' timed rows."""
    from rerun.chunk import RrdReader
    out = collections.defaultdict(list)
    for chunk in RrdReader(str(rrd)).stream():
        e = chunk.entity_path.lstrip("/")
        if e not in entities or chunk.is_static:
            continue
        rb = chunk.to_record_batch()
        col = [n for n in rb.schema.names if n.endswith((":positions", ":line_strings"))]
        if not col:
            continue
        for t, v in zip(rb.column(bp.TIMELINE).cast("int64").to_pylist(),
                        rb.column(col[0]).to_pylist()):
            if v:
                flat = [p for line in v for p in line] if isinstance(v[0][0], list) else v
                out[e].append((t / 1e9, np.array(flat, float).reshape(-1, 2)))
    for rows in out.values():
        rows.sort(key=lambda r: r[0])
    return out


@pytest.mark.slow
def test_map_view_frames_the_track_the_landing_and_the_envelope(case3_rrd):
    """The footprint map's frame (instruments.map_frame) holds, at every sim time, the whole
    track flown so far, the predicted track and landing and the envelope; the earth drawn
    spans no more than the frame (rerun's map view centres on the span of what it shows); the
    blueprint is sent again with each new frame, with a zoom at which a view of the map's
    tile size centred there shows all of it; re-framed as the flight goes, not every display."""
    from rerun.chunk import RrdReader

    from instruments import map_frame
    drawn = [bp.MAP_TRACK, bp.MAP_CURRENT, bp.MAP_LANDING, bp.MAP_PREDICTED_TRACK,
             bp.MAP_FOOTPRINT, bp.MAP_FOOTPRINT_POINTS, bp.MAP_MAX_CROSS_RANGE]
    earth = [bp.MAP_GRATICULE, bp.MAP_COASTLINES, bp.MAP_LABELS]
    rows = geo_rows(case3_rrd, set(drawn + earth))
    frames = [(t, (p[:, 0].min(), p[:, 0].max(), p[:, 1].min(), p[:, 1].max()))
              for t, p in rows[bp.MAP_GRATICULE]]
    assert 1 <= len(frames) <= 12, [f[0] for f in frames]
    assert frames[0][0] == 0.0

    def frame_at(t):
        return [box for tf, box in frames if tf <= t + 1e-9][-1]

    def shown_at(t):                 # what the view shows: centred on the frame, its zoom
        box = frame_at(t)
        return map_frame.visible_box((box[0] + box[1]) / 2.0, (box[2] + box[3]) / 2.0,
                                     map_frame.zoom_for(box))

    for e in drawn:
        assert rows[e], e
        for t, pts in rows[e]:
            assert map_frame.contains(frame_at(t), pts), (e, t, frame_at(t))
            assert map_frame.contains(shown_at(t), pts), (e, t, shown_at(t))
    track = np.vstack([p for _t, p in rows[bp.MAP_TRACK]])
    track_t = np.concatenate([[t] * len(p) for t, p in rows[bp.MAP_TRACK]])
    for tf, box in frames:            # the track so far stays in view after each re-framing
        assert map_frame.contains(box, track[track_t <= tf + 1e-9])
    assert map_frame.contains(frames[-1][1], track)
    for e in earth:
        for t, pts in rows[e]:
            assert map_frame.contains(frame_at(t), pts), (e, t)
    coast = [pts for t, pts in rows[bp.MAP_COASTLINES]]
    assert len(coast) == len(frames) and min(len(c) for c in coast) > 100   # land in view
    reader = RrdReader(str(case3_rrd))
    stores = reader.blueprints()
    assert len(stores) == len(frames) + 1                 # the first, then one per frame
    zooms = []
    for store in stores:
        for chunk in reader.stream(store=store):
            rb = chunk.to_record_batch()
            zooms += [z for n in rb.schema.names if n.endswith(":zoom")
                      for z in rb.column(n).to_pylist() if z is not None]
    zooms = [z[0] if isinstance(z, list) else z for z in zooms]
    for _t, box in frames:
        assert min(abs(z - map_frame.zoom_for(box)) for z in zooms) < 1e-9, (zooms, box)


def test_map_frame_grows_at_once_and_shrinks_at_most_every_min_every_s():
    from instruments import map_frame as mf
    f = mf.Framer()
    start = np.array([[30.0, 0.0]])
    assert f.update(start, 0.0) and mf.contains(f.box, start)
    assert not f.update(start, 1.0)                            # nothing new: the same frame
    far = np.vstack([start, [[-40.0, 115.0]]])                 # a landing 7,000 n.mi. away
    assert f.update(far, 2.0) and mf.contains(f.box, far)      # out of the frame: at once
    near = np.array([[-38.0, 110.0], [-39.0, 113.0]])
    assert not f.update(near, 10.0)                            # too loose, framed just now
    assert f.update(near, 2.0 + mf.MIN_EVERY_S) and mf.contains(f.box, near)
    assert f.box[1] - f.box[0] < 15.0
    wrap = np.array([[0.0, 179.0], [1.0, -179.0]])             # across the 180 deg meridian
    assert mf.box_around(wrap) == mf.WORLD
    box = (0.0, 20.0, 0.0, 30.0)
    lines = mf.clip([np.array([[10.0, -5.0], [10.0, 5.0], [10.0, 10.0], [10.0, 40.0],
                               [11.0, 20.0], [12.0, 25.0]])], box)
    assert [len(x) for x in lines] == [2, 2]
    assert all(mf.contains(box, x) for x in mf.graticule_in(box) + mf.labels_in(box))


OCR_TITLES = ["corridor", "footprint", "attitude", "indicator", "angles", "events", "readout",
              "altitude", "velocity", "flight", "dynamic", "heating", "load", "mach", "range"]


@pytest.mark.slow
def test_web_viewer_shows_the_panel(case3_session, tmp_path):
    from playwright.sync_api import sync_playwright

    from instruments import views
    out_dir = os.environ.get("PANEL_SCREENSHOT_DIR") or str(tmp_path)
    png = os.path.join(out_dir, "panel.png")
    with web_viewer.web_panel("--session", str(case3_session), "--until", "700",
                              "--display-every", "1", "--predict-every", "100") as (url, gport):
        assert urllib.parse.quote(f"rerun+http://127.0.0.1:{gport}/proxy", safe="") in url
        with sync_playwright() as p:
            t0 = time.monotonic()
            browser, page = web_viewer.open_viewer(p, url)
            while True:          # wait for content: corridor, flown path, footprint drawn
                rgb = web_viewer.screenshot_rgb(page, png)
                seen = {name: web_viewer.colour_pixels(rgb, col) for name, col in
                        (("heating", views.CORRIDOR_STYLE["heating"][0]),
                         ("flown", views.C_FLOWN), ("footprint", (0, 230, 120)))}
                if rgb.std() > 20 and min(seen.values()) > 150:
                    break
                assert time.monotonic() - t0 < 150, f"the panel never drew: {seen}"
                time.sleep(1.0)
            # the viewer keeps streaming for a while: read up to four screenshots, pool words
            words, missing = "", OCR_TITLES
            for _ in range(4):
                time.sleep(3.0)
                page.screenshot(path=png)
                words += web_viewer.ocr_words(png, tmp_path)
                missing = [t for t in OCR_TITLES if t not in words]
                if not missing:
                    break
            browser.close()
    assert not missing, (missing, words[:3000])
    assert os.path.getsize(png) < 400_000


def test_event_text_names_mode_commands():
    from instruments.views import event_text

    mode = {"kind": "command_applied", "t_s": 183.0,
            "data": {"kind": "mode", "op": "set", "mode": "gamma_hold", "value_deg": 0.0,
                     "origin": "coach"}}
    assert event_text(mode).endswith("command_applied: mode gamma_hold (coach)")
    bank = {"kind": "command_applied", "t_s": 185.0,
            "data": {"kind": "bank", "op": "set", "value_deg": 45.0, "origin": "pilot"}}
    assert event_text(bank).endswith("command_applied: bank set 45 deg (pilot)")
