"""Shared fixtures: the verification run is computed once per test session."""
from __future__ import annotations

import os
import subprocess
import sys

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def udoftt(*args, check=False, timeout=600, cwd=None, env=None):
    """Run the real CLI in a subprocess (the console script's module)."""
    return subprocess.run([sys.executable, "-m", "sim_server", *args], capture_output=True,
                          text=True, timeout=timeout, check=check, cwd=cwd or REPO, env=env)


@pytest.fixture(scope="session")
def seed_report():
    from sim_server.verify.seed import run_seed
    return run_seed()


@pytest.fixture
def server_factory(tmp_path):
    """Real `udoftt serve` subprocesses on free loopback ports, stopped after the test."""
    from server_harness import ServerProcess

    made = []

    def make(scenario, *args, sim_id="t"):
        s = ServerProcess(scenario, tmp_path, *args, sim_id=sim_id)
        made.append(s)
        return s
    yield make
    for s in made:
        s.stop()


def pytest_sessionstart(session):
    """Compile the numba kernel once before any test starts a server subprocess, so a cold
    cache (a fresh machine) costs one compile here rather than a server's start-up timeout."""
    try:
        from sim_server import kernel
        if kernel.select() == "numba":
            from sim_server.scenario.loader import load_scenario
            from sim_server.simulation import Simulation
            Simulation(load_scenario("case3"), "numba").step_frame()
    except Exception:       # the tests themselves report whatever is wrong
        pass
