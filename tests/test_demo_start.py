"""`udoftt demo` waits for its own server as long as that process lives: a first start on a
machine compiles the kernels before the server listens (about a minute on a small machine), and
a fixed 30 s wait failed there (seen in CI, with a traceback)."""
from __future__ import annotations

import subprocess
import sys
import time

import pytest

from conftest import REPO
from server_harness import free_port
from sim_server.cli import demo_cmd
from sim_server.cli.errors import UserError


def test_the_demo_waits_for_a_server_that_listens_late_and_says_why():
    ep = f"tcp/127.0.0.1:{free_port()}"
    # a server that starts listening only after 6 s, as one compiling its kernels does
    proc = subprocess.Popen(["sh", "-c", f"sleep 6; exec {sys.executable} -m sim_server serve "
                             f"case2 --listen {ep} --paused --no-record --id late"], cwd=REPO)
    said = []
    try:
        t0 = time.monotonic()
        demo_cmd._wait_status(ep, "late", proc, timeout=120.0, say=said.append, try_s=1.0)
        waited = time.monotonic() - t0
    finally:
        proc.terminate()
        proc.wait(20)
    assert waited >= 6.0
    assert len(said) == 1 and "first start compiles the kernels" in said[0]


def test_the_demo_stops_waiting_when_its_server_exits():
    proc = subprocess.Popen([sys.executable, "-c", "import sys; sys.exit(3)"])
    proc.wait(20)
    with pytest.raises(UserError) as e:
        demo_cmd._wait_status(f"tcp/127.0.0.1:{free_port()}", "gone", proc, timeout=120.0,
                              say=lambda _m: None, try_s=0.5)
    assert e.value.code == 3 and "exited at start" in str(e.value)
