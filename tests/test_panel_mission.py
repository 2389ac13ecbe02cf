"""A mission's panel (instruments.mission_panel): one recording that follows the phase.

Real parts only, as tests/test_panel_boost.py: a real `udoftt serve mission01` session (flown at
full speed and stopped early, 25 s into the re-entry, so the test does not fly the whole
mission), `udoftt panel --session` in a subprocess, the .rrd read back with the rerun CLI and
RrdReader; a live panel on a real server over Zenoh that starts late (`--resume ... --at`) in
the coast and crosses the entry interface; the web viewer in headless Chromium for the README's
pictures of each phase (PANEL_SCREENSHOT_DIR=docs keeps them).
"""
from __future__ import annotations

import os
import subprocess
import sys
import time

import numpy as np
import pytest

from instruments import blueprint as bp
from instruments import boost_views, orbit_panel, views
from instruments.logging_sinks import rerun_cli
from sim_server.session.reader import read_session
from tests import web_viewer
from tests.conftest import REPO, udoftt
from tests.server_harness import ServerProcess, free_port
from tests.test_panel_boost import chunks_by_entity, column

pytestmark = pytest.mark.slow
STOP_S = 3310.0                  # mission01's entry interface is at 3,285 s


@pytest.fixture(scope="module")
def mission_session(tmp_path_factory):
    out = tmp_path_factory.mktemp("mission_sessions")
    r = udoftt("serve", "mission01", "--speed", "max", "--exit-at-end", "--quiet",
               "--state-rate", "2", "--sessions-dir", str(out), "--listen",
               f"tcp/127.0.0.1:{free_port()}", "--id", "panelmission", "--set",
               f'stop.max_time="{STOP_S:.0f} s"', timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    files = sorted(out.glob("*.msgpack"))
    assert len(files) == 1, files
    return files[0]


@pytest.fixture(scope="module")
def mission_rrd(mission_session):
    rrd = mission_session.with_suffix(".rrd")
    r = udoftt("panel", "--session", str(mission_session), "--save", str(rrd),
               "--display-every", "5", timeout=900)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "Traceback" not in r.stderr
    return rrd


def _phase_times(session):
    """{phase name: sim time it began}."""
    return {e["data"]["phase"]: e["t_s"] for e in read_session(str(session)).of_type("event")
            if e["kind"] == "phase"}


def test_mission_rrd_follows_the_phase(mission_session, mission_rrd):
    v = subprocess.run([rerun_cli(), "rrd", "verify", str(mission_rrd)], capture_output=True,
                       text=True)
    assert v.returncode == 0 and "1 file verified" in v.stderr, v.stderr
    starts = _phase_times(mission_session)
    assert list(starts) == ["boost", "orbit", "deorbit", "descent", "reentry"]
    t_orbit, t_entry = starts["orbit"], starts["reentry"]
    _reader, batches, timed, static = chunks_by_entity(mission_rrd)

    def span(entity, comp):
        t, _v = column(batches[entity], comp)
        assert t, f"{entity} has no {comp}"
        return min(t), max(t)

    # the boost's views only in the boost; the orbit's planner between injection and entry;
    # the glider's h-V corridor and footprint only from the entry interface on
    lo, hi = span(bp.AV_CURRENT, "Points2D:positions")
    assert lo == 0.0 and hi < t_orbit
    lo, hi = span(bp.GT_PLAN_NOW, "GeoPoints:positions")
    assert t_orbit <= lo and hi < t_entry
    for ent, comp in ((bp.HV_CURRENT, "Points2D:positions"), (bp.MAP_LANDING, "GeoPoints:positions")):
        lo, _hi = span(ent, comp)
        assert lo >= t_entry, (ent, lo)
    assert static[f"{bp.HV_CORRIDOR}/heating"] == 1 and static[bp.GT_GRATICULE] == 1
    # the same attitude, series and readout entities continue over every phase
    for ent, comp in ((bp.ATT_VEHICLE, "Transform3D:quaternion"),
                      ("series/altitude", "Scalars:scalars")):
        lo, hi = span(ent, comp)
        assert lo == 0.0 and hi > t_entry, ent
    # the vehicle's mesh on the timeline: the rocket at lift-off, the glider at injection
    t, verts = column(batches[bp.ATT_MESH], "Mesh3D:vertex_positions")
    assert t == [0.0, pytest.approx(t_orbit, abs=1.0)] and len(verts[0]) != len(verts[1])
    # the readout says which view: the boost's stage, the orbit's planner, the glider's landing
    t, texts = column(batches[bp.READOUT], "TextDocument:text")
    by_phase = {name: [x[0] for tt, x in zip(t, texts) if start <= tt < nxt]
                for (name, start), nxt in zip(starts.items(), list(starts.values())[1:] + [1e9])}
    assert all("**stage**" in x for x in by_phase["boost"])
    assert any("**if burning now**" in x for x in by_phase["orbit"]), by_phase["orbit"][-1]
    # the planner for mission01's target: the burn time and delta-V, drawn on the map
    assert any("**for the target** Dumont d'Urville Station burn at t" in x and
               "delta-V 3,500 ft/s" in x for x in by_phase["orbit"]), by_phase["orbit"][-1]
    lo, hi = span(bp.GT_PLAN_BEST, "GeoPoints:positions")
    assert t_orbit <= lo and hi <= starts["deorbit"]
    assert static[bp.GT_TARGET] == 1
    assert any("**burning** retrograde" in x for x in by_phase["deorbit"])
    assert any("**entry interface** (400,000 ft) in" in x for x in by_phase["descent"])
    assert all("**footprint**" in x or "no prediction" in x for x in by_phase["reentry"])
    assert "**footprint**" in by_phase["reentry"][-1]


def test_panel_on_a_mission_session_exits_0_and_names_it(mission_session, tmp_path):
    """`--until` in the coast: a shorter .rrd, exit 0, the one-line summary."""
    rrd = tmp_path / "coast.rrd"
    r = udoftt("panel", "--session", str(mission_session), "--save", str(rrd), "--until", "260",
               "--display-every", "5", timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    assert f"-> {rrd}" in r.stdout and r.stderr.strip() == "", r.stderr
    _reader, batches, timed, _static = chunks_by_entity(rrd)
    assert timed[bp.GT_PLAN_NOW] >= 1 and timed[bp.HV_CURRENT] == 0


def test_live_mission_panel_over_zenoh_across_the_entry_interface(mission_session, tmp_path):
    """A real server rewound into the coast 60 s before the entry interface (`--resume
    --at`), at 5x: the panel finds it, draws the orbit view with the planner (its background
    process), then the glider's panel once the entry interface is crossed."""
    t_entry = _phase_times(mission_session)["reentry"]
    srv = ServerProcess("mission01", tmp_path, "--speed", "5", "--resume", str(mission_session),
                        "--at", f"{t_entry - 60.0:.0f}", sim_id="livemission")
    rrd = tmp_path / "live_mission.rrd"
    try:
        r = subprocess.run([sys.executable, "-m", "sim_server", "panel", "--connect", srv.endpoint,
                            "--save", str(rrd), "--duration", "25"],
                           capture_output=True, text=True, timeout=180, cwd=REPO)
    finally:
        srv.stop()
    assert r.returncode == 0, r.stdout + r.stderr
    assert "watching udoftt/livemission (mission01)" in r.stdout, r.stdout
    _reader, batches, timed, static = chunks_by_entity(rrd)
    assert timed[bp.GT_CURRENT] >= 3 and timed[bp.GT_PREDICTED] >= 1
    assert timed[bp.GT_PLAN_NOW] >= 1, r.stdout          # the planner's process answered
    t, _v = column(batches[bp.HV_CURRENT], "Points2D:positions")
    assert t and min(t) >= t_entry                         # the glider's panel after entry
    assert static[f"{bp.HV_CORRIDOR}/heating"] == 1


# ----- the web viewer: a picture of each phase ---------------------------------------------------
# (phase, --until, [(colour, pixels at least)] that say the phase's view is drawn)
PICTURES = (("boost", 200.0, [(boost_views.C_FLOWN, 800)]),
            ("orbit", 290.0, [(views.C_PRED, 300), (orbit_panel.C_PLAN_NOW, 30)]),
            ("reentry", STOP_S, [(views.C_PRED_HV, 100), (views.C_FLOWN, 200)]))


@pytest.mark.parametrize("name,until_s,drawn", PICTURES, ids=[p[0] for p in PICTURES])
def test_web_viewer_shows_each_phase_of_the_mission(mission_session, tmp_path, name, until_s,
                                                    drawn):
    from playwright.sync_api import sync_playwright

    out_dir = os.environ.get("PANEL_SCREENSHOT_DIR") or str(tmp_path)
    png = os.path.join(out_dir, f"panel_mission_{name}.png")
    shot = str(tmp_path / "shot.png")
    with web_viewer.web_panel("--session", str(mission_session), "--display-every", "5",
                              "--until", str(until_s)) as (url, _gport):
        with sync_playwright() as p:
            t0 = time.monotonic()
            browser, page = web_viewer.open_viewer(p, url)
            prev = None
            while True:             # drawn and steady
                rgb = web_viewer.screenshot_rgb(page, shot)
                seen = [web_viewer.colour_pixels(rgb, c) for c, _n in drawn]
                steady = prev is not None and (np.abs(rgb - prev).sum(-1) > 30).mean() < 0.001
                if steady and all(k >= n for k, (_c, n) in zip(seen, drawn)):
                    break
                assert time.monotonic() - t0 < 180, f"the panel never drew: {seen}"
                prev = rgb
                time.sleep(1.0)
            # the README's copy in 256 colours (the viewer's flat colours survive; < 300 KB)
            from PIL import Image
            Image.open(shot).convert("RGB").quantize(256).save(png, optimize=True)
            words = web_viewer.ocr_words(shot, tmp_path)
            browser.close()
    title = {"boost": "altitude-velocity", "orbit": "planner", "reentry": "corridor"}[name]
    assert title in words, words[:2000]
    assert os.path.getsize(png) < 300_000
