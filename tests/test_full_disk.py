"""Recording onto a full filesystem: a small tmpfs that the test mounts itself (as root, at a
unique mount point, always unmounted). One `recording_failed` event and one line on stderr,
no traceback; the flight goes on; the process ends on `stop` and on SIGTERM within 2 s (exit
3: the recording is incomplete); the partial file replays. At start-up: exit 3, one line, and
no empty session file left behind."""
from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

from conftest import REPO, udoftt
from server_harness import Collector, ServerProcess

pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(os.geteuid() != 0 or not shutil.which("mount"),
                                 reason="mounting a tmpfs needs root")]


@pytest.fixture
def small_disk(tmp_path):
    mnt = tmp_path / "disk"
    mnt.mkdir()
    subprocess.run(["mount", "-t", "tmpfs", "-o", "size=192k", "tmpfs", str(mnt)], check=True)
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], check=False)


def _fill_until_failed(tmp_path, disk):
    # paused until the test listens: on a loaded machine the disk can fill before a late
    # subscriber is declared, and the one `recording_failed` event would be missed
    srv = ServerProcess("case2", tmp_path, "--paused", "--speed", "10", "--sessions-dir", str(disk))
    events = Collector(srv.z, srv.key("events"))
    assert srv.control("resume")["ok"]
    ev = events.wait_for(lambda m: m["kind"] == "recording_failed", timeout=60)
    assert "No space left on device" in ev["data"]["error"]
    st = srv.wait_status()
    assert st["recording"] is False and st["run_state"] == "running"
    f0 = st["frame"]
    time.sleep(0.5)
    assert srv.wait_status()["frame"] > f0             # the flight goes on
    return srv, events


def _check_ended(srv, t0):
    assert srv.proc.returncode == 3
    assert time.monotonic() - t0 < 2.0
    log = srv.read_log()
    assert "Traceback" not in log
    lines = [ln for ln in log.splitlines() if "recording stopped" in ln]
    assert len(lines) == 1 and "No space left on device" in lines[0], log
    return log


def _replays(path):
    p = udoftt("replay", str(path), "--verify", timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "state frames re-flown exactly" in p.stdout
    assert "Traceback" not in p.stderr


def test_full_disk_then_stop(tmp_path, small_disk):
    srv, events = _fill_until_failed(tmp_path, small_disk)
    try:
        t0 = time.monotonic()
        srv.get("control", {"v": 1, "op": "stop"}, timeout=2.0)
        srv.proc.wait(5)
        _check_ended(srv, t0)
        assert sum(m["kind"] == "recording_failed" for m in events.snapshot()) == 1
        (path,) = small_disk.glob("*.msgpack")
        _replays(path)
    finally:
        srv.stop()


def test_full_disk_then_sigterm(tmp_path, small_disk):
    srv, _events = _fill_until_failed(tmp_path, small_disk)
    try:
        t0 = time.monotonic()
        srv.proc.send_signal(signal.SIGTERM)
        srv.proc.wait(5)
        _check_ended(srv, t0)
        (path,) = small_disk.glob("*.msgpack")
        _replays(path)
    finally:
        srv.stop()


def test_full_disk_at_start_leaves_no_file(tmp_path, small_disk):
    fd = os.open(small_disk / "filler", os.O_WRONLY | os.O_CREAT)
    try:
        while os.write(fd, b"\0" * 4096):
            pass
    except OSError:
        pass
    finally:
        os.close(fd)
    p = subprocess.run([sys.executable, "-m", "sim_server", "serve", "case2", "--listen",
                        "tcp/127.0.0.1:0", "--sessions-dir", str(small_disk)],
                       capture_output=True, text=True, timeout=60, cwd=REPO)
    assert p.returncode == 3, p.stdout + p.stderr
    assert "Traceback" not in p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "No space left on device" in lines[0], p.stderr
    assert sorted(x.name for x in small_disk.iterdir()) == ["filler"]
