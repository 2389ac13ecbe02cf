"""Replay: golden sessions re-fly bit-identically; a changed model fails with a readable
first difference; old or unknown format versions are refused; rewind reproduces the original."""
from __future__ import annotations

import glob
import os
import time

import msgpack
import pytest

from conftest import REPO, udoftt
from server_harness import Collector, ServerProcess
from sim_server.session.format import NOT_COMPARED
from sim_server.session.reader import read_session

GOLDEN = sorted(glob.glob(os.path.join(REPO, "tests", "sessions", "*.msgpack")))


def test_golden_sessions_exist_and_are_small():
    names = {os.path.basename(p) for p in GOLDEN}
    assert {"case3_scripted.msgpack", "keyboard_mixed.msgpack", "paused_resumed.msgpack",
            "with_rejections.msgpack"} <= names
    for p in GOLDEN:
        assert os.path.getsize(p) < 1_000_000, p


@pytest.mark.parametrize("path", GOLDEN, ids=os.path.basename)
def test_golden_session_replays_exactly(path):
    p = udoftt("replay", path, "--verify")
    assert p.returncode == 0, p.stdout + p.stderr
    assert "re-flown exactly" in p.stdout
    n = int(p.stdout.split(":")[1].split()[0])
    assert n == len(read_session(path).of_type("state"))


def test_golden_sessions_cover_what_they_claim():
    s = read_session(os.path.join(REPO, "tests", "sessions", "case3_scripted.msgpack"))
    cmds = s.of_type("command")
    assert [(c["kind"], c["frame"], c["origin"]) for c in cmds] == [("bank", 18_500, "script")]
    s = read_session(os.path.join(REPO, "tests", "sessions", "keyboard_mixed.msgpack"))
    assert len(s.of_type("command")) >= 12
    assert {c["op"] for c in s.of_type("command")} == {"set", "step", "ramp"}
    s = read_session(os.path.join(REPO, "tests", "sessions", "paused_resumed.msgpack"))
    actions = [c["action"] for c in s.of_type("control")]
    for a in ("pause", "step", "snapshot", "restore", "reset", "resume", "speed"):
        assert a in actions
    assert {r["epoch"] for r in s.of_type("state")} == {0, 1, 2}
    s = read_session(os.path.join(REPO, "tests", "sessions", "with_rejections.msgpack"))
    assert [c["id"] for c in s.of_type("command")] == ["ok-1", "ok-2"]


def test_perturbed_model_constant_fails_with_first_difference():
    path = os.path.join(REPO, "tests", "sessions", "case3_scripted.msgpack")
    p = udoftt("replay", path, "--verify", "--set", 'vehicle.wing_loading="23.7 psf"')
    assert p.returncode == 1
    out = p.stdout
    assert "replay differs at epoch 0 frame" in out
    assert "recorded" in out and "re-flown" in out and "model options:" in out
    assert "Traceback" not in p.stderr
    # within a tolerance larger than the change it passes again
    p = udoftt("replay", path, "--verify", "--tolerance", "0.01", "--set", 'vehicle.wing_loading="23.6001 psf"')
    assert p.returncode == 0, p.stdout


def _with_version(src, dst, version):
    recs = list(msgpack.Unpacker(open(src, "rb"), raw=False))
    recs[0]["format_version"] = version
    with open(dst, "wb") as f:
        for r in recs:
            f.write(msgpack.packb(r, use_bin_type=True))


def test_other_format_versions_are_refused_clearly(tmp_path):
    src = os.path.join(REPO, "tests", "sessions", "with_rejections.msgpack")
    for v in (0, 3):
        dst = tmp_path / f"v{v}.msgpack"
        _with_version(src, dst, v)
        p = udoftt("replay", str(dst), "--verify")
        assert p.returncode == 2
        assert f"session format version {v}" in p.stderr and "this build reads versions 1, 2" in p.stderr
        assert "Traceback" not in p.stderr
    junk = tmp_path / "junk.msgpack"
    junk.write_bytes(b"not a session")
    p = udoftt("replay", str(junk), "--verify")
    assert p.returncode == 2 and "not a udoftt session file" in p.stderr


@pytest.mark.slow
def test_rewind_reproduces_the_original_from_t(tmp_path):
    # the original: case2 with a 185 s bank step and a 250 s alpha step, to 330 s
    orig = ServerProcess("case2", tmp_path, "--paused", "--exit-at-end", "--state-rate", "10",
                         "--set", 'stop.time="330 s"', sim_id="orig")
    for cid, kind, v, t in (("b", "bank", 45.0, 185.0), ("a", "alpha", 16.0, 250.0)):
        assert orig.command(id=cid, origin="pilot", kind=kind, op="set", value_deg=v, at_sim_time_s=t)["accepted"]
    orig.control("speed", value="max")
    orig.control("resume")
    orig.proc.wait(60)
    parent = orig.session_files()[0]
    orig.stop()
    # resume at T = 200 s: the 250 s step has not happened yet and is sent again
    child_dir = tmp_path / "child"
    child_dir.mkdir()
    child = ServerProcess("case2", child_dir, "--resume", str(parent), "--at", "200", "--paused",
                          "--exit-at-end", "--state-rate", "10", sim_id="orig")
    st = child.get("status")[0]
    assert st["frame"] == 20_000 and st["t_s"] == 200.0
    assert child.command(id="a", origin="pilot", kind="alpha", op="set", value_deg=16.0, at_sim_time_s=250.0)["frame"] == 25_000
    child.control("speed", value="max")
    child.control("resume")
    child.proc.wait(60)
    s_child = read_session(str(child.session_files()[0]))
    assert s_child.header["parent"] == str(parent)
    skip = set(NOT_COMPARED) | {"type", "run_state", "last_command"}
    a = {r["frame"]: {k: v for k, v in r.items() if k not in skip} for r in read_session(str(parent)).of_type("state")}
    b = {r["frame"]: {k: v for k, v in r.items() if k not in skip} for r in s_child.of_type("state")}
    common = sorted(set(a) & set(b))
    assert common[0] == 20_000 and common[-1] == 33_000 and len(common) > 1000
    for f in common:
        assert a[f] == b[f], f"first difference at frame {f}"
    # and the rewound session replays on its own
    p = udoftt("replay", str(child.session_files()[0]), "--verify")
    assert p.returncode == 0, p.stdout + p.stderr
    child.stop()


@pytest.mark.slow
def test_replay_publish_looks_like_a_server(tmp_path):
    import subprocess
    import sys

    from server_harness import free_port
    from sim_server.bus import client_session

    port = free_port()
    ep = f"tcp/127.0.0.1:{port}"
    path = os.path.join(REPO, "tests", "sessions", "case3_scripted.msgpack")
    proc = subprocess.Popen([sys.executable, "-m", "sim_server", "replay", path, "--publish",
                             "--speed", "50", "--listen", ep], cwd=REPO, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT)
    try:
        z = client_session(ep)
        end = time.monotonic() + 20
        while not list(z.get("udoftt/golden-case3/status", timeout=1.0)):
            assert time.monotonic() < end, "replay never answered status"
            time.sleep(0.1)
        col = Collector(z, "udoftt/golden-case3/state")
        first = col.wait_for(lambda m: True, timeout=20)
        assert first["sim_id"] == "golden-case3" and first["replay"] is True

        def get(suffix, payload):
            return [msgpack.unpackb(r.ok.payload.to_bytes())
                    for r in z.get(f"udoftt/golden-case3/{suffix}", payload=msgpack.packb(payload), timeout=5)
                    if r.ok is not None]
        ack = get("cmd", {"v": 1, "kind": "bank", "op": "set", "value_deg": 1.0})[0]
        assert ack["accepted"] is False and "replay does not take commands" in ack["reason"]
        r = get("control", {"v": 1, "op": "seek", "value": 300.0})[0]
        assert r["ok"] and r["t_s"] == pytest.approx(300.0)
        col.wait_for(lambda m: m["t_s"] >= 301.0)
        r = get("control", {"v": 1, "op": "pause"})[0]
        assert r["ok"] and r["run_state"] == "paused"
        z.close()
    finally:
        proc.terminate()
        proc.wait(10)
