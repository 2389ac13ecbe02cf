"""What the panel draws, without a viewer: the shaded corridor, the ADI's ball, the offline
map's coastlines and degree labels, the clock-slip summary, and a session full of clock slips
made into a .rrd by the panel (issue 17's readability items)."""
from __future__ import annotations

import math
import os

import numpy as np

from instruments import attitude, corridor, geo, views
from instruments import blueprint as bp
from instruments.models import FlightModel
from sim_server.scenario.loader import load_scenario


def test_admissible_corridor_is_above_the_limits_and_below_the_recovery_ceiling():
    sc = load_scenario("case2")
    c = corridor.compute(FlightModel.from_scenario(sc), math.degrees(sc.initial.alpha_rad),
                         with_recovery=True)
    mask = views.admissible_mask(c)
    col = int(20_000 / views.HV_SHADE_FT_S)
    h = views.HV_TOP_FT - (np.arange(mask.shape[0]) + 0.5) * views.HV_SHADE_FT
    inside = h[mask[:, col]]
    v, lines = 20_000.0, c.lines
    floor = max(np.interp(v, *lines[k]) for k in views.LIMIT_LINES)
    ceiling = np.interp(v, *lines["recovery"])
    assert inside.size and inside.min() >= floor and inside.max() <= min(ceiling, views.HV_TOP_FT)
    assert inside.min() - floor < 2 * views.HV_SHADE_FT          # the band reaches the limits
    assert not mask[:, int(27_000 / views.HV_SHADE_FT_S)].any()   # no ceiling above circular


def test_adi_ball_sky_above_the_horizon_ground_below_and_turning_with_bank():
    d = attitude.adi_dynamic(0.0, 0.0, 90.0)
    assert (d["sky"][..., 1] < 0).all() and (d["ground"][..., 1] > 0).all()     # y points down
    assert len(d["sky"]) == len(d["ground"]) == 9          # chords 10 units apart
    assert (np.hypot(d["sky"][..., 0], d["sky"][..., 1]) <= attitude.RADIUS + 1e-9).all()
    d = attitude.adi_dynamic(10.0, 90.0, 90.0)       # pitch up: more sky; banked
    assert len(d["sky"]) > len(d["ground"])
    xs, xg = d["sky"][..., 0].mean(), d["ground"][..., 0].mean()
    assert abs(xs - xg) > 20.0 and abs(d["sky"][..., 1].mean()) < 5.0   # the ball turned 90 deg


def test_offline_map_has_small_coastlines_and_readable_degree_labels():
    path = os.path.join(os.path.dirname(geo.__file__), "data", "coastlines_110m.json")
    assert os.path.getsize(path) < 200_000
    pts = np.vstack(geo.coastlines())
    assert len(pts) > 4_000 and np.abs(pts[:, 0]).max() <= 90 and np.abs(pts[:, 1]).max() <= 180
    # Cape Agulhas (34.83 S, 20.0 E) and Cape Horn (55.98 S, 67.27 W) are on the 1:110m coast
    for lat, lon in ((-34.83, 20.0), (-55.98, -67.27)):
        assert np.hypot(pts[:, 0] - lat, pts[:, 1] - lon).min() < 1.0
    strokes = geo.degree_label("-30", 10.0, 20.0, 3.0)
    assert len(strokes) == 1 + 5 + 6           # '-': g; '3': abgcd; '0': abcdef
    lab = np.vstack(geo.degree_labels(-10.0, 30.0))
    assert np.abs(lab[:, 0]).max() < 90 and len(lab) > 100


def test_clock_slips_are_summarised_with_count_worst_and_advice():
    c = views.ClockSlips()
    assert c.summary() is None and not c.note({"kind": "first_altitude_minimum"})
    for k, late in enumerate([0.2, 0.9, 0.4]):
        assert c.note({"kind": "clock_slip", "data": {"slips": k + 1, "lateness_s": late}})
    text = c.summary()
    assert "3 slips" in text and "worst 0.90 s" in text and "--speed" in text


def test_adi_near_the_vertical_folds_bank_into_heading_continuously():
    """boost01 on the pad: pitch ~90, Euler roll +141; the ADI reads bank 0 there and the true
    roll below 80 deg pitch, with the heading taking up the difference (same attitude)."""
    bank, hdg = attitude.adi_bank_heading(89.9, 141.0, 200.0)
    assert abs(bank) < 1.5 and abs(((hdg - (200.0 - 141.0)) + 180) % 360 - 180) < 1.5
    assert attitude.adi_bank_heading(75.0, 141.0, 200.0) == (141.0, 200.0)
    prev = None
    for p in np.linspace(70.0, 90.0, 201):            # continuous through the fade
        b, h = attitude.adi_bank_heading(p, 141.0, 200.0)
        if prev is not None:
            assert abs(b - prev[0]) < 2.0 and abs((h - prev[1] + 180) % 360 - 180) < 2.0
        prev = (b, h)
    b, h = attitude.adi_bank_heading(-89.9, 30.0, 10.0)
    assert abs(b) < 0.5 and abs(((h - 40.0) + 180) % 360 - 180) < 0.5


def test_demo_closing_lines_say_how_to_look_at_the_recording_headless():
    from sim_server.cli.demo_cmd import recording_hints
    lines = recording_hints("demo/case3.rrd", "demo/sessions/x.msgpack", "0.0.0.0")
    text = "\n".join(lines)
    assert "rerun demo/case3.rrd" in text
    assert "rerun --web-viewer --bind 127.0.0.1 --web-viewer-port 9090 demo/case3.rrd" in text
    assert "ssh -L 9090:127.0.0.1:9090" in text
    assert "udoftt panel --session demo/sessions/x.msgpack --web" in text


def test_a_session_full_of_clock_slips_shows_its_flight_events_and_one_summary(tmp_path):
    """The panel end to end (`udoftt panel --session ... --save`, the file read back with
    RrdReader): a recording whose server slipped its clock a hundred times (as on a loaded
    machine) lists only the flight events in the events view, and the readout sums the slips
    up. The golden Case III recording's first 150 s (the start, the speed, the heating limit)
    with clock_slip events written between its frames, as a server writes them."""
    import msgpack
    from rerun.chunk import RrdReader

    from tests.conftest import udoftt

    with open("tests/sessions/case3_scripted.msgpack", "rb") as f:
        recs = [r for r in msgpack.Unpacker(f, raw=False, strict_map_key=False)
                if r["type"] == "header" or r.get("t_s", 0.0) <= 150.0 and r["type"] != "trailer"]
    flight_events = [r for r in recs if r["type"] == "event"]
    assert "limit_heating" in {e["kind"] for e in flight_events}
    states = [i for i, r in enumerate(recs) if r["type"] == "state"]
    slips = 100
    for k, i in enumerate(reversed(states[1::len(states) // slips][:slips])):
        s = recs[i]
        n = slips - k
        recs.insert(i + 1, {"type": "event", "server": True, "v": 1, "kind": "clock_slip",
                            "epoch": 0, "frame": s["frame"], "t_s": s["t_s"],
                            "data": {"slips": n, "lateness_s": 0.75 if n == 40 else 0.05}})
    session, rrd = tmp_path / "slipped.msgpack", tmp_path / "slipped.rrd"
    with open(session, "wb") as f:
        for r in recs:
            f.write(msgpack.packb(r, use_bin_type=True))
    r = udoftt("panel", "--session", str(session), "--save", str(rrd), "--predict-every", "100")
    assert r.returncode == 0, r.stdout + r.stderr
    logged, readouts = [], []
    for ch in RrdReader(str(rrd)).stream():
        e = ch.entity_path.lstrip("/")
        if e in (bp.EVENTS, bp.READOUT) and not ch.is_static:
            rb = ch.to_record_batch()
            col = "TextLog:text" if e == bp.EVENTS else "TextDocument:text"
            texts = [t[0] for t in rb.column(col).to_pylist()]
            times = rb.column(bp.TIMELINE).cast("int64").to_pylist()
            (logged if e == bp.EVENTS else readouts).extend(zip(times, texts))
    assert len(logged) == len(flight_events), [t for _t, t in logged]
    assert not any("slip" in t.lower() for _t, t in logged), logged
    assert any("heating" in t.lower() for _t, t in logged), logged
    last = max(readouts)[1]
    assert "100 slips, worst 0.75 s late" in last and "--speed" in last, last
