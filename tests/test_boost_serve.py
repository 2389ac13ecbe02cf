"""The boost in the real-time server: a real subprocess and Zenoh on loopback. Auto guidance
flies trajectory 1 to orbit with its events on `events`; a console can take over (mode
manual, attitude commands) or abort, each acked with its frame."""
import time

import pytest

from conftest import udoftt
from server_harness import Collector, ServerProcess
from sim_server.session.reader import read_session

pytestmark = pytest.mark.slow


@pytest.fixture
def make(tmp_path):
    made = []

    def f(*args, sim_id="b"):
        s = ServerProcess("boost01", tmp_path, *args, sim_id=sim_id)
        made.append(s)
        return s
    yield f
    for s in made:
        s.stop()


def test_auto_guidance_to_orbit_through_the_server(make):
    srv = make("--paused", "--speed", "max", "--exit-at-end")
    ev = Collector(srv.z, srv.key("events"))
    st = srv.get("status")[0]
    assert st["scenario"] == "boost01" and st["model_options"]["formulation"] == "boost_6dof"
    assert srv.control("resume")["ok"]
    srv.proc.wait(120)
    time.sleep(0.2)
    kinds = [e["kind"] for e in ev.snapshot()]
    for k in ("staging", "perigee_radius_reached", "cutoff", "orbit_achieved", "end"):
        assert k in kinds, (k, kinds)
    assert kinds.count("staging") == 2
    end = [e for e in ev.snapshot() if e["kind"] == "end"][0]
    assert end["data"]["reason"] == "orbit"
    assert abs(end["data"]["a_ft"] / 30_700_000.0 - 1.0) <= 0.003
    s = read_session(str(srv.session_files()[0]))
    assert s.trailer["end_reason"] == "orbit"
    p = udoftt("replay", str(srv.session_files()[0]), "--verify")
    assert p.returncode == 0 and "re-flown exactly (scenario boost01, 0 commands)" in p.stdout


def test_console_takes_over_and_aborts(make):
    srv = make("--paused", "--speed", "10")
    col = Collector(srv.z, srv.key("state"))
    assert srv.get("control", {"v": 1, "op": "step", "n": 3000}, timeout=60)[0]["frame"] == 3000
    ack = srv.command(id="m1", origin="instructor", kind="mode", mode="manual")
    assert ack["accepted"] and ack["frame"] == 3000
    ack = srv.command(id="a1", origin="pilot", kind="alpha", op="set", value_deg=2.0)
    assert ack["accepted"] and ack["frame"] == 3000
    assert srv.control("step", n=100)["frame"] == 3100
    m = col.wait_for(lambda m: m["frame"] == 3100)
    assert m["guidance_mode"] == "manual" and m["alpha_cmd_deg"] == pytest.approx(2.0)
    assert m["last_command"]["id"] == "a1"
    ack = srv.command(id="x", origin="instructor", kind="abort")
    assert ack["accepted"]
    srv.control("step", n=50)
    m = col.wait_for(lambda m: m["frame"] == 3150)
    assert m["guidance_mode"] == "abort" and m["thrust_lb"] == 0.0
    bad = srv.command(id="bad", kind="bank", op="set", value_deg=400.0)
    assert bad["accepted"] is False and "outside -180..180" in bad["reason"]


def test_guidance_modes_belong_to_their_vehicle(make, tmp_path):
    boost = make("--paused", "--speed", "10")
    r = boost.command(id="g", kind="mode", mode="gamma_hold")
    assert r["accepted"] is False and "this vehicle flies auto, manual" in r["reason"]
    glider = ServerProcess("case2", tmp_path, "--paused", "--speed", "10", sim_id="g2")
    try:
        r = glider.command(id="a", kind="mode", mode="auto")
        assert r["accepted"] is False and "this vehicle flies manual, gamma_hold" in r["reason"]
        assert glider.command(id="m", kind="mode", mode="gamma_hold")["accepted"]
    finally:
        glider.stop()
