"""Boost sessions replay like re-entry ones (issue 8 with issue 7): the golden takeover session
re-flies bit for bit, a changed autopilot gain fails with its first difference, and a boost
rewound with `serve --resume` re-flies its parent's commands and replays on its own."""
from __future__ import annotations

import os

import msgpack
import pytest

from conftest import REPO, udoftt
from server_harness import ServerProcess
from sim_server.session.format import NOT_COMPARED
from sim_server.session.reader import read_session

GOLDEN = os.path.join(REPO, "tests", "sessions", "boost_takeover.msgpack")


def test_golden_boost_session_is_what_it_claims():
    s = read_session(GOLDEN)
    assert s.header["vehicle"] == "martinsen_1968" and s.header["scenario_name"] == "boost01"
    assert s.header["scenario_doc"]["scenario"]["kind"] == "boost"
    cmds = [(c["kind"], c.get("mode", ""), c["frame"], c["origin"]) for c in s.of_type("command")]
    assert cmds == [("mode", "manual", 6000, "instructor"), ("alpha", "", 6000, "pilot"),
                    ("bank", "", 7000, "pilot"), ("alpha", "", 8000, "pilot"),
                    ("mode", "auto", 9500, "instructor")]
    states = s.of_type("state")
    modes = {r["guidance_mode"] for r in states if 6000 < r["frame"] < 9500}
    assert modes == {"manual"}
    assert states[-1]["phase"] == "cutoff" and states[-1]["run_state"] == "ended"
    assert s.trailer["end_reason"] == "orbit"
    kinds = [e["kind"] for e in s.of_type("event")]
    for k in ("lift_off", "staging", "guidance_mode", "perigee_radius_reached", "orbit_achieved"):
        assert k in kinds


def test_golden_boost_session_replays_exactly():
    p = udoftt("replay", GOLDEN, "--verify")
    assert p.returncode == 0, p.stdout + p.stderr
    n = len(read_session(GOLDEN).of_type("state"))
    assert f"{n} state frames re-flown exactly (scenario boost01, 5 commands)" in p.stdout


def test_changed_autopilot_gain_fails_with_first_difference():
    p = udoftt("replay", GOLDEN, "--verify", "--set", 'autopilot.wn="2.3 rad/s"')
    assert p.returncode == 1, p.stdout + p.stderr
    assert "replay differs at epoch 0 frame" in p.stdout
    assert "delta_theta_deg: recorded" in p.stdout and "wn=2.3" in p.stdout
    assert "Traceback" not in p.stderr
    # a bad value in the override is the user's input: one message, exit 2
    p = udoftt("replay", GOLDEN, "--verify", "--set", 'autopilot.wn="fast"')
    assert p.returncode == 2 and "autopilot.wn" in p.stderr and "Traceback" not in p.stderr


def test_session_marked_not_replayable_by_an_old_build_is_refused(tmp_path):
    recs = list(msgpack.Unpacker(open(GOLDEN, "rb"), raw=False))
    recs[0]["replayable"] = False
    recs[0]["software_version"] = "0.9.0"
    dst = tmp_path / "old.msgpack"
    with open(dst, "wb") as f:
        for r in recs:
            f.write(msgpack.packb(r, use_bin_type=True))
    p = udoftt("replay", str(dst), "--verify")
    assert p.returncode == 3 and "recorded by udoftt 0.9.0" in p.stderr
    assert "Traceback" not in p.stderr


@pytest.mark.slow
def test_rewound_boost_reproduces_the_original_and_replays_alone(tmp_path):
    # resume the golden takeover at 80 s (manual, alpha ramp not yet sent): same commands again
    child = ServerProcess("-", tmp_path, "--resume", GOLDEN, "--at", "80", "--paused",
                          "--exit-at-end", "--state-rate", "2", sim_id="rewound")
    st = child.get("status")[0]
    assert st["frame"] == 8000 and st["vehicle"] == "martinsen_1968"
    # the same commands at the same points as the original: the first now (frame 8000), the
    # second after stepping to frame 9500 while paused
    ack = child.command(id="r1", origin="pilot", kind="alpha", op="ramp", value_deg=0.0,
                        rate_deg_s=1.0)
    assert ack["accepted"] and ack["frame"] == 8000, ack
    assert child.control("step", n=1500)["frame"] == 9500
    ack = child.command(id="r2", origin="instructor", kind="mode", mode="auto")
    assert ack["accepted"] and ack["frame"] == 9500, ack
    child.control("speed", value="max")
    child.control("resume")
    child.proc.wait(60)
    path = str(child.session_files()[0])
    s_child = read_session(path)
    # the boost's state is a flat record: the child starts from it (no re-flight of the parent)
    assert s_child.header["parent"] == GOLDEN and s_child.header["start_snapshot"]["core"] == "boost"
    skip = set(NOT_COMPARED) | {"type", "run_state", "last_command"}
    a = {r["frame"]: {k: v for k, v in r.items() if k not in skip}
         for r in read_session(GOLDEN).of_type("state")}
    b = {r["frame"]: {k: v for k, v in r.items() if k not in skip} for r in s_child.of_type("state")}
    common = sorted(set(a) & set(b))
    assert common[0] == 8000 and common[-1] == max(a) and len(common) > 250
    for f in common:
        assert a[f] == b[f], f"first difference at frame {f}"
    p = udoftt("replay", path, "--verify")
    assert p.returncode == 0, p.stdout + p.stderr
    child.stop()
    # and a rewind of the rewound session (at 120 s, after every command): the chain of
    # parents' commands is carried, so it too equals the original and replays alone
    gdir = tmp_path / "grandchild"
    gdir.mkdir()
    grand = ServerProcess("-", gdir, "--resume", path, "--at", "120", "--paused", "--speed",
                          "max", "--exit-at-end", "--state-rate", "2", sim_id="rewound2")
    assert grand.get("status")[0]["frame"] == 12_000
    grand.control("resume")
    grand.proc.wait(60)
    gpath = str(grand.session_files()[0])
    grand.stop()
    g = {r["frame"]: {k: v for k, v in r.items() if k not in skip}
         for r in read_session(gpath).of_type("state")}
    assert min(g) == 12_000 and max(g) == max(a)
    for f in sorted(set(a) & set(g)):
        assert a[f] == g[f], f"first difference at frame {f}"
    p = udoftt("replay", gpath, "--verify")
    assert p.returncode == 0, p.stdout + p.stderr
