"""The real-time server: a real subprocess, real Zenoh on loopback, real session files."""
from __future__ import annotations

import signal
import time

import msgpack
import pytest

from conftest import udoftt
from server_harness import Collector
from sim_server.session.format import NOT_COMPARED
from sim_server.session.reader import read_session

pytestmark = pytest.mark.slow


def _consecutive(frames):
    return all(b == a + 1 for a, b in zip(frames, frames[1:]))


def test_state_stream_at_10x_has_no_gaps(server_factory):
    srv = server_factory("case3", "--speed", "10")
    col = Collector(srv.z, srv.key("state"))
    # each sample's source info, which the panel checks (instruments/source.py): the server's
    # session and a sequence number one more each sample (built in batches, bus.Sourced)
    infos = []
    srv.z.declare_subscriber(srv.key("state"), lambda s: infos.append(
        None if s.source_info is None else (str(s.source_info.source_id.zid),
                                            s.source_info.source_sn)))
    time.sleep(2.5)
    states = [m for m in col.snapshot() if m["run_state"] == "running"]
    frames = [m["frame"] for m in states]
    assert len(frames) > 1000                     # 10x at 100 Hz: ~1,000 frames per second
    assert _consecutive(frames), "gap or reorder in the state stream"
    from instruments.source import find_server
    _, server_zid = find_server(srv.z, "t", with_zid=True)
    seen = list(infos)
    assert len(seen) > 1000 and None not in seen
    assert {zid for zid, _ in seen} == {server_zid}
    assert _consecutive([sn for _, sn in seen]), "a sequence number repeated or skipped"
    assert all(m["every"] == 1 for m in states)
    m = states[-1]
    assert m["v"] == 1 and m["sim_id"] == "t" and m["scenario"] == "case3"
    assert m["t_s"] == pytest.approx(m["frame"] * 0.01)
    st = srv.get("status")[0]
    assert st["speed"] == 10.0 and st["rate_hz"] == 100.0 and st["run_state"] == "running"


def _comparable(rec):
    # besides replay's own NOT_COMPARED (wall time, speed, stats, decimation), two fields
    # describe how a flight was driven, not its state: run_state (a live server is "running"
    # or "paused" where fast time is "running") and last_command (its id and origin name the
    # process that sent it). guidance_mode is compared: a mode command lands on the same frame
    # either way.
    skip = set(NOT_COMPARED) | {"type", "run_state", "last_command"}
    return {k: v for k, v in rec.items() if k not in skip}


def test_live_bank_step_matches_run_bit_for_bit(server_factory, tmp_path):
    live = tmp_path / "live.toml"
    live.write_text('[scenario]\nname = "live"\nextends = "case2"\n\n[stop]\ntime = "215 s"\n')
    srv = server_factory(live, "--speed", "10", "--paused", "--exit-at-end", sim_id="live")
    col = Collector(srv.z, srv.key("state"))
    acks = Collector(srv.z, srv.key("events"))
    # fly the first 183 s at once (single-step while paused), then at 10x to the bank step
    assert srv.get("control", {"v": 1, "op": "step", "n": 18_300}, timeout=60)[0]["frame"] == 18_300
    assert srv.control("resume")["ok"]
    col.wait_for(lambda m: m["t_s"] >= 184.0)
    ack = srv.command(id="bank-1", origin="pilot", kind="bank", op="set", value_deg=45.0)
    assert ack["accepted"] is True and ack["id"] == "bank-1"
    k = ack["frame"]
    assert 18_300 < k < 18_700
    col.wait_for(lambda m: m["frame"] >= k + 50)
    assert srv.control("speed", value="max")["ok"]
    srv.proc.wait(60)
    states = {m["frame"]: m for m in col.snapshot() if m["epoch"] == 0}
    before = [m for f, m in states.items() if k - 100 <= f < k]
    after = [m for f, m in states.items() if k <= f <= k + 50]
    assert before and after
    assert all(m["bank_cmd_deg"] == 0.0 for m in before)
    assert all(m["bank_cmd_deg"] == pytest.approx(45.0) for m in after)
    assert states[k]["last_command"] == {"id": "bank-1", "origin": "pilot", "frame": k, "kind": "bank"}
    applied = [e for e in acks.snapshot() if e["kind"] == "command_applied"]
    assert applied and applied[0]["frame"] == k and applied[0]["data"]["origin"] == "pilot"

    # the same command at the same frame in fast time, through the scenario schedule
    run_toml = tmp_path / "run.toml"
    run_toml.write_text('[scenario]\nname = "live"\nextends = "live.toml"\n\n[[commands]]\n'
                        f'at = "{k / 100!r} s"\nkind = "bank"\nop = "set"\nvalue = "45 deg"\n')
    out = tmp_path / "run.msgpack"
    p = udoftt("run", str(run_toml), "--out", str(out))
    assert p.returncode == 0, p.stderr
    ran = {r["frame"]: r for r in read_session(str(out)).of_type("state")}
    served = {r["frame"]: r for r in read_session(str(srv.session_files()[0])).of_type("state")
              if r["epoch"] == 0}
    common = sorted(set(ran) & set(served))
    assert len(common) > 2000 and common[-1] >= k + 2000
    for f in common:
        assert _comparable(served[f]) == _comparable(ran[f]), f"first difference at frame {f}"


BAD = [
    (b"\xc1\xc1", "not a valid msgpack"),
    (msgpack.packb([1, 2, 3]), "expected a msgpack map"),
    (msgpack.packb({"v": 1, "kind": "bank", "op": "set", "value_deg": "x"}), "bank.value_deg: expected a number"),
    (msgpack.packb({"v": 1, "kind": "bank", "op": "set", "value_deg": float("nan")}), "finite"),
    (msgpack.packb({"v": 1, "kind": "alpha", "op": "set", "value_deg": float("inf")}), "finite"),
    (msgpack.packb({"v": 1, "kind": "bank", "op": "set", "value_deg": 270.0}), "outside -180..180"),
    (msgpack.packb({"v": 1, "kind": "flaps", "op": "set", "value_deg": 1.0}), "kind: expected one of"),
    (msgpack.packb({"v": 1, "kind": "bank", "op": "set", "value_deg": 1.0, "x": 1}), "unknown field"),
    (msgpack.packb({"v": 1, "kind": "bank", "op": "ramp", "value_deg": 10.0, "rate_deg_s": 99.0}), "rate_deg_s"),
    (msgpack.packb({"v": 2, "kind": "bank", "op": "set", "value_deg": 1.0}), "schema version"),
    (msgpack.packb({"v": 1, "kind": "bank", "op": "set", "value_deg": 1.0, "id": "x" * 70_000}), "exceeds"),
    (msgpack.packb({"v": 1, "kind": "bank", "op": "set", "value_deg": 1.0, "at_frame": 0}), "in the past"),
]


def test_bad_commands_rejected_counted_and_no_frame_missed(server_factory):
    srv = server_factory("case3", "--speed", "10")
    col = Collector(srv.z, srv.key("state"))
    stats = Collector(srv.z, srv.key("stats"))
    time.sleep(0.5)
    for raw, reason in BAD:
        r = srv.get_raw("cmd", raw)
        assert r and r[0]["accepted"] is False, raw[:40]
        assert reason in r[0]["reason"], (reason, r[0]["reason"])
    # a flood: 10,000 bad puts in about a second, and a good command inside it
    t0 = time.monotonic()
    bad = msgpack.packb({"v": 1, "kind": "bank", "op": "set", "value_deg": 999.0})
    for i in range(10_000):
        srv.z.put(srv.key("cmd"), bad)
        if i == 5000:
            good = srv.command(id="mid-flood", kind="alpha", op="set", value_deg=16.0)
            assert good["accepted"] is True
    flood_s = time.monotonic() - t0
    assert flood_s < 3.0
    expected = len(BAD) + 10_000
    last = stats.wait_for(lambda m: m["commands_rejected"] >= expected, timeout=20)
    assert last["commands_accepted"] >= 1
    time.sleep(0.5)
    frames = [m["frame"] for m in col.snapshot() if m["epoch"] == 0 and m["run_state"] == "running"]
    assert len(frames) > 1000
    assert _consecutive(frames), "the state stream missed a frame during the flood"
    assert srv.proc.poll() is None


def test_sigkill_leaves_a_readable_session(server_factory):
    srv = server_factory("case3", "--speed", "10")
    col = Collector(srv.z, srv.key("state"))
    time.sleep(3.0)
    srv.proc.send_signal(signal.SIGKILL)
    srv.proc.wait(10)
    last_seen = max(m["t_s"] for m in col.snapshot())
    s = read_session(str(srv.session_files()[0]))
    assert s.trailer is None                       # killed: no trailer
    states = s.of_type("state")
    assert states and states[0]["t_s"] == 0.0
    assert [r["frame"] for r in states] == sorted(r["frame"] for r in states)
    # at most ~1 s of wall time lost: 10 sim seconds at 10x (1.5 s allowed for the VM's stalls)
    assert states[-1]["t_s"] >= last_seen - 15.0, (states[-1]["t_s"], last_seen)
    p = udoftt("sessions", "info", str(srv.session_files()[0]))
    assert p.returncode == 0 and "no trailer" in p.stdout


def test_controls_pause_step_snapshot_restore_speed_reset(server_factory):
    srv = server_factory("case3", "--speed", "10")
    col = Collector(srv.z, srv.key("state"))
    time.sleep(1.0)
    r = srv.control("pause")
    assert r["ok"] and r["run_state"] == "paused"
    f0 = r["frame"]
    time.sleep(1.3)
    assert srv.get("status")[0]["frame"] == f0
    col.wait_for(lambda m: m["run_state"] == "paused" and m["frame"] == f0)
    assert srv.control("step", n=25)["frame"] == f0 + 25
    snap = srv.control("snapshot")
    sid = snap["snapshot_id"]
    assert srv.control("step", n=50)["frame"] == f0 + 75
    e0 = snap["epoch"]
    r = srv.control("restore", snapshot_id=sid)
    assert r["ok"] and r["epoch"] == e0 + 1 and r["frame"] == f0 + 25
    assert srv.control("step", n=50)["frame"] == f0 + 75
    time.sleep(0.3)
    got = col.snapshot()
    first = {m["frame"]: m for m in got if m["epoch"] == e0 and f0 + 25 < m["frame"] <= f0 + 75}
    second = {m["frame"]: m for m in got if m["epoch"] == e0 + 1 and f0 + 25 < m["frame"] <= f0 + 75}
    assert len(first) == len(second) == 50
    for f in first:
        a, b = _comparable(first[f]), _comparable(second[f])
        assert (a.pop("epoch"), b.pop("epoch")) == (e0, e0 + 1)
        assert a == b, f
    bad = srv.control("restore", snapshot_id="nope")
    assert bad["ok"] is False and "no snapshot" in bad["reason"]
    assert srv.control("speed", value=2)["ok"]
    assert srv.get("status")[0]["speed"] == 2.0
    r = srv.control("resume")
    f1 = r["frame"]
    time.sleep(1.5)
    adv = srv.get("status")[0]["frame"] - f1
    assert 150 <= adv <= 400, adv                   # 2x at 100 Hz for ~1.5 s
    r = srv.control("reset")
    assert r["ok"] and r["epoch"] == e0 + 2
    st = col.wait_for(lambda m: m["epoch"] == e0 + 2)
    assert st["frame"] < 50 and st["alt_ft"] > 299_000
    bad = srv.get("control", {"v": 1, "op": "explode"})[0]
    assert bad["ok"] is False and "op: expected one of" in bad["reason"]


def test_port_in_use_and_bad_arguments(server_factory, tmp_path):
    srv = server_factory("case1", "--speed", "1")
    p = udoftt("serve", "case1", "--listen", srv.endpoint, "--sessions-dir", str(tmp_path / "x"),
               timeout=60)
    assert p.returncode == 3 and "already in use" in p.stderr and "Traceback" not in p.stderr
    p = udoftt("serve", "case1", "--speed", "1000")
    assert p.returncode == 2 and "--speed" in p.stderr
    p = udoftt("serve", "case1", "--rate", "30")
    assert p.returncode == 2 and "--rate" in p.stderr
