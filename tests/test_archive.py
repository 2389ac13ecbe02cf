"""The simulation archive (sim_server/session/archive.py): a session carries the core's flat
snapshot (tests/test_core_contract.py checks those on every core) every N sim seconds, and
rewind, `serve --resume --at T` and `replay --from T` start at the nearest one."""
import math
import os
import time

import msgpack
import pytest

from server_harness import REPO, ServerProcess
from test_cli_run import udoftt

from sim_server import fast_time
from sim_server.commands import PendingCommand
from sim_server.plain import plain
from sim_server.replay import refly_until, verify
from sim_server.scenario.loader import load_scenario, resolved_document
from sim_server.session.format import NOT_COMPARED
from sim_server.session.reader import read_session
from sim_server.session.writer import SessionWriter
from sim_server.simulation import Simulation

DEG = math.pi / 180.0
SKIP = set(NOT_COMPARED) | {"type", "run_state", "last_command"}


def _record_case2(path, every_s=10.0):
    """Case II in fast time to its end (about 3,060 s) with a wings-level bank command at
    185 s and a 0.5 deg alpha step at 2,000 s, both scheduled ahead as a script does (so the
    archive records must leave them out), recorded."""
    sc = load_scenario("case2", [])
    sim = Simulation(sc)
    w = SessionWriter.create(str(path), sc, sim, "run", doc=resolved_document("case2", []),
                             snapshot_every_s=every_s)
    sim.schedule_command(sim.frame_at_or_after(185.0),
                         PendingCommand("bank", "set", 0.0, id="s-1", origin="script"))
    sim.schedule_command(sim.frame_at_or_after(2000.0),
                         PendingCommand("alpha", "step", 0.5 * DEG, id="s-2", origin="script"))
    fast_time.fly(sim, recorder=w)
    return sim


@pytest.fixture(scope="module")
def case2_session(tmp_path_factory):
    path = tmp_path_factory.mktemp("archive") / "case2.msgpack"
    sim = _record_case2(path)
    assert sim.t_s > 3000.0
    return str(path)


@pytest.mark.slow
def test_rewind_to_2900_s_starts_at_the_archive_in_under_a_second(case2_session):
    s = read_session(case2_session)
    assert s.header["format_version"] == 2 and s.header["snapshot_every_frames"] == 1000
    snaps = s.of_type("snapshot")
    frames = [r["frame"] for r in snaps]
    assert frames == list(range(1000, frames[-1] + 1, 1000)) and frames[-1] >= 300_000
    t0, c0 = time.perf_counter(), time.process_time()
    sim = refly_until(read_session(case2_session, states=False), 2900.0)   # as serve --resume
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    assert sim.frame == 290_000
    # started from the archive record at 2,890 s: 1,000 frames flown, not 290,000 (the
    # deterministic half of "under a second")
    assert sim.applied == [] and sim.step_index == 290_000
    print(f"rewind to 2,900 s: {wall:.3f} s wall, {cpu:.3f} s CPU (reading the file included)")
    # the CPU it costs, reading included; the wall time is about the same on an idle machine
    # (0.17-0.3 s measured) but not on one shared by many test runs (1.2 s at load 18)
    assert cpu < 1.0
    # the resumed flight equals the original, bit for bit, to the end
    recorded = {r["frame"]: {k: v for k, v in r.items() if k not in SKIP}
                for r in s.of_type("state") if r["frame"] >= 290_000}
    compared = 0
    while True:
        if sim.frame in recorded:
            ours = {k: v for k, v in plain(sim.outputs()).items() if k not in SKIP}
            assert ours == recorded[sim.frame], f"frame {sim.frame}"
            compared += 1
        if sim.ended:
            break
        sim.step_frame()
    assert compared == len(recorded) > 1500


@pytest.mark.slow
def test_every_archive_record_equals_the_re_flown_core_and_replay_from_uses_it(case2_session):
    res = verify(read_session(case2_session))
    assert res.mismatch is None and res.frames_compared > 30_000
    p = udoftt("replay", case2_session, "--verify", "--from", "2900")
    assert p.returncode == 0, p.stdout + p.stderr
    assert "re-flown from t = 2900 s exactly" in p.stdout
    # a damaged archive record is found (and named) by a full verify
    recs = list(msgpack.Unpacker(open(case2_session, "rb"), raw=False))
    snap = [r for r in recs if r.get("type") == "snapshot"][150]
    snap["state"]["y"][3] = math.nextafter(snap["state"]["y"][3], math.inf)
    bad = case2_session + ".bad.msgpack"
    with open(bad, "wb") as f:
        for r in recs:
            f.write(msgpack.packb(r, use_bin_type=True))
    p = udoftt("replay", bad, "--verify")
    assert p.returncode == 1
    assert "archive snapshot differs" in p.stdout and "snapshot.y" in p.stdout
    os.remove(bad)


def test_a_version_1_session_replays_from_and_resumes_without_an_archive():
    path = os.path.join(REPO, "tests", "sessions", "case3_scripted.msgpack")
    s = read_session(path)
    assert s.header["format_version"] == 1 and not s.of_type("snapshot")
    p = udoftt("replay", path, "--verify", "--from", "300")
    assert p.returncode == 0 and "421 state frames re-flown exactly" in p.stdout, p.stdout
    sim = refly_until(s, 200.0)
    assert sim.frame == 20_000 and sim.cmd.bank_rad == pytest.approx(45 * DEG)


@pytest.mark.slow
def test_live_archive_with_instructor_snapshot_restore_and_reset_replays_and_rewinds(tmp_path):
    # archive every sim second; a command scheduled ahead (in the live core's pending, not in
    # the archive: the file records it where it was applied), an instructor's snapshot and
    # restore (a new epoch): replay --from and a rewind start at an archive record of epoch 1
    srv = ServerProcess("case2", tmp_path, "--paused", "--exit-at-end", "--state-rate", "10",
                        "--snapshot-every", "1", "--set", 'stop.time="60 s"', sim_id="arch")
    assert srv.command(id="ahead", origin="pilot", kind="bank", op="set", value_deg=30.0,
                       at_sim_time_s=25.0)["frame"] == 2500
    step = lambda n: srv.get("control", {"v": 1, "op": "step", "n": n}, timeout=60)[0]  # noqa: E731
    assert step(1050)["frame"] == 1050
    sid = srv.control("snapshot")["snapshot_id"]
    assert step(1200)["frame"] == 2250
    assert srv.command(id="now", origin="instructor", kind="alpha", op="set",
                       value_deg=17.0)["frame"] == 2250
    assert step(500)["frame"] == 2750
    assert srv.control("restore", snapshot_id=sid)["epoch"] == 1
    assert step(2000)["frame"] == 3050         # the bank at 25 s again, in epoch 1
    srv.control("speed", value="max")
    srv.control("resume")
    srv.proc.wait(60)
    path = str(srv.session_files()[0])
    srv.stop()
    s = read_session(path)
    assert {r["epoch"] for r in s.of_type("snapshot")} == {0, 1}
    p = udoftt("replay", path, "--verify")
    assert p.returncode == 0, p.stdout + p.stderr
    p = udoftt("replay", path, "--verify", "--from", "40")
    assert p.returncode == 0 and "from t = 40 s exactly" in p.stdout, p.stdout + p.stderr
    # a rewind into epoch 1 at 45 s equals the original there
    sim = refly_until(s, 45.0)
    rec = [r for r in s.of_type("state") if r["epoch"] == 1 and r["frame"] == 4500][0]
    ours = {k: v for k, v in plain(sim.outputs()).items() if k not in SKIP}
    assert ours == {k: v for k, v in rec.items() if k not in SKIP}


def test_reading_without_states_skips_only_the_states_even_in_a_torn_file(tmp_path):
    src = os.path.join(REPO, "tests", "sessions", "paused_resumed.msgpack")
    data = open(src, "rb").read()
    for cut in (len(data), len(data) - 7):          # whole, and torn inside the trailer
        path = tmp_path / f"cut{cut}.msgpack"
        path.write_bytes(data[:cut])
        full, lean = read_session(str(path)), read_session(str(path), states=False)
        assert lean.records == [r for r in full.records if r["type"] != "state"]
        assert lean.records and lean.header == full.header
        assert (lean.trailer, lean.torn_bytes) == (full.trailer, full.torn_bytes)
    assert read_session(str(tmp_path / f"cut{len(data) - 7}.msgpack")).torn_bytes > 0
