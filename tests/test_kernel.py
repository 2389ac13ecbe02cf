"""The compiled kernel (numba) against the pure-Python reference kernel: the same bits for
every state component of every frame and every event; golden sessions replay under both; the
session header names the kernel; selection, fallback and the on-disk cache behave.

The reference is the same source run by CPython (sim_server.kernel.glider_frame and
sim_server.dynamics.production.production_terms); the golden sessions, recorded before the
kernel existed, pin both to the earlier code."""
from __future__ import annotations

import glob
import os
import struct
from dataclasses import replace

import msgpack
import pytest

from conftest import REPO, udoftt
from sim_server.scenario.loader import load_scenario
from sim_server.scenario.model import StopConditions
from sim_server.simulation import Simulation

numba = pytest.importorskip("numba")
GOLDEN = sorted(glob.glob(os.path.join(REPO, "tests", "sessions", "*.msgpack")))


def _bits(values) -> list[str]:
    return [struct.pack("<d", v).hex() for v in values]


def _fly_frames(sc, kernel_name: str, scripted=None):
    """Every frame's state vector and commands, then the events."""
    sim = Simulation(sc, kernel_name)
    assert sim.kernel == kernel_name
    frames = [(sim.frame, tuple(sim.y), sim.cmd.as_tuple())]
    while sim.step_frame():
        if scripted is not None:
            scripted(sim)
        frames.append((sim.frame, tuple(sim.y), sim.cmd.as_tuple()))
    frames.append((sim.frame, tuple(sim.y), sim.cmd.as_tuple()))
    return sim, frames


def _first_difference(a, b, names):
    for (fa, ya, ca), (fb, yb, cb) in zip(a, b):
        for name, va, vb in zip(names + ("alpha_c", "beta_c", "bank_c"), ya + ca, yb + cb):
            if struct.pack("<d", va) != struct.pack("<d", vb):
                return f"frame {fa}: {name} python {va!r} numba {vb!r} (diff {vb - va:g})"
    return None


@pytest.mark.slow
def test_case3_same_bits_every_frame_under_both_kernels():
    from sim_server.dynamics.production import STATE_NAMES

    sc = load_scenario("case3")
    ref, a = _fly_frames(sc, "python")
    com, b = _fly_frames(sc, "numba")
    assert len(a) == len(b) > 20_000
    assert _first_difference(a, b, STATE_NAMES) is None
    assert [(e.kind, e.frame, e.t_s, e.data) for e in ref.events] == \
        [(e.kind, e.frame, e.t_s, e.data) for e in com.events]
    assert ref.end_reason == com.end_reason == "altitude_below"
    assert {e.kind for e in ref.events} >= {"first_altitude_minimum", "first_altitude_maximum",
                                            "command_applied", "end"}


def test_ramps_steps_and_gamma_hold_same_bits_under_both_kernels():
    """Commands in force, ramps held within a step (bank wraps through +-180), a step, the
    gamma_hold guidance at the boundary, the time stop: frame by frame and in batches."""
    from sim_server.commands import PendingCommand
    from sim_server.dynamics.production import STATE_NAMES

    sc = load_scenario("case2")
    sc = replace(sc, stop=StopConditions(altitude_below_ft=100_000.0, time_s=260.0))
    rad = 3.141592653589793 / 180.0

    def schedule(sim):
        sim.schedule_command(100, PendingCommand("bank", "ramp", 170 * rad, 20 * rad, id="r1"))
        sim.schedule_command(1_500, PendingCommand("bank", "ramp", -150 * rad, 7 * rad, id="r2"))
        sim.schedule_command(2_000, PendingCommand("alpha", "ramp", 25 * rad, 2 * rad, id="r3"))
        sim.schedule_command(2_100, PendingCommand("beta", "step", 1 * rad, id="s1"))
        sim.schedule_command(2_500, PendingCommand("bank", "ramp", 0.0, 10 * rad, id="r4"))
        sim.schedule_on_event("first_altitude_minimum", PendingCommand("mode", mode="gamma_hold"))

    runs = {}
    for k in ("python", "numba"):
        sim = Simulation(sc, k)
        schedule(sim)
        frames = [(sim.frame, tuple(sim.y), sim.cmd.as_tuple())]
        while sim.step_frame():
            frames.append((sim.frame, tuple(sim.y), sim.cmd.as_tuple()))
        runs[k] = (sim, frames)
        # the batch path (fast time) lands on the same end state
        sim2 = Simulation(sc, k)
        schedule(sim2)
        while not sim2.ended:
            assert sim2.step_frames(777) >= 1 or sim2.ended
        assert (sim2.frame, sim2.y, sim2.cmd.as_tuple()) == (sim.frame, sim.y, sim.cmd.as_tuple())
        assert [(e.kind, e.frame, e.t_s, e.data) for e in sim2.events] == \
            [(e.kind, e.frame, e.t_s, e.data) for e in sim.events]
    (ps, pf), (ns, nf) = runs["python"], runs["numba"]
    assert len(pf) == len(nf) == 26_000
    assert _first_difference(pf, nf, STATE_NAMES) is None
    assert [(e.kind, e.frame, e.t_s, e.data) for e in ps.events] == \
        [(e.kind, e.frame, e.t_s, e.data) for e in ns.events]
    assert ps.end_reason == ns.end_reason == "time" and ps.cmd.guidance_mode == "gamma_hold"
    assert {c.id for c in ps.applied} >= {"r1", "r2", "r3", "s1", "r4"}
    assert {"first_altitude_minimum", "first_altitude_maximum"} <= {e.kind for e in ps.events}


def test_snapshot_restore_mid_flight_continues_identically_across_kernels():
    """A snapshot taken under one kernel restores under the other and re-flies the same bits
    (the detector's samples travel with the snapshot)."""
    sc = load_scenario("case3")
    sc = replace(sc, stop=StopConditions(altitude_below_ft=100_000.0, time_s=400.0))
    a = Simulation(sc, "numba")
    for _ in range(15_000):
        a.step_frame()
    snap = a.snapshot()
    b = Simulation(sc, "python")
    b.restore(snap, new_epoch=False)
    while a.step_frame():
        pass
    while b.step_frame():
        pass
    assert _bits(a.y) == _bits(b.y)
    assert [(e.kind, e.frame, e.data) for e in a.events] == [(e.kind, e.frame, e.data) for e in b.events]


@pytest.mark.slow
@pytest.mark.parametrize("kernel_name", ["python", "numba"])
@pytest.mark.parametrize("path", GOLDEN, ids=os.path.basename)
def test_golden_session_replays_exactly_under_each_kernel(path, kernel_name):
    p = udoftt("replay", path, "--verify", "--kernel", kernel_name)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "re-flown exactly" in p.stdout


def test_session_header_names_the_kernel(tmp_path):
    for k in ("python", "numba"):
        out = tmp_path / f"{k}.msgpack"
        p = udoftt("run", "case3", "--kernel", k, "--set", "stop.time=\"30 s\"", "--out", str(out))
        assert p.returncode == 0, p.stderr
        with open(out, "rb") as fh:
            header = next(iter(msgpack.Unpacker(fh, raw=False)))
        assert header["kernel"] == k
        assert header["numba_version"] == (numba.__version__ if k == "numba" else None)


def test_environment_variable_selects_and_a_bad_one_is_one_line(tmp_path):
    out = tmp_path / "e.msgpack"
    env = dict(os.environ, UDOFTT_KERNEL="python")
    p = udoftt("run", "case3", "--set", "stop.time=\"10 s\"", "--out", str(out), env=env)
    assert p.returncode == 0, p.stderr
    with open(out, "rb") as fh:
        assert next(iter(msgpack.Unpacker(fh, raw=False)))["kernel"] == "python"
    env["UDOFTT_KERNEL"] = "fortran"
    p = udoftt("run", "case3", "--set", "stop.time=\"10 s\"", env=env)
    assert p.returncode == 2
    assert p.stderr.strip().count("\n") == 0 and "UDOFTT_KERNEL" in p.stderr, p.stderr
    assert "Traceback" not in p.stderr


def test_missing_numba_falls_back_to_the_reference_with_one_line(tmp_path):
    """A numba that cannot be imported (a package directory that raises ImportError, the way a
    broken or absent install looks to Python) gives the reference kernel and one line."""
    fake = tmp_path / "site" / "numba"
    fake.mkdir(parents=True)
    (fake / "__init__.py").write_text("raise ImportError('No module named numba')\n")
    env = dict(os.environ, PYTHONPATH=str(tmp_path / "site"))
    env.pop("UDOFTT_KERNEL", None)
    out = tmp_path / "f.msgpack"
    p = udoftt("run", "case3", "--set", "stop.time=\"10 s\"", "--out", str(out), env=env)
    assert p.returncode == 0, p.stderr
    # (besides run's own "wrote F: ..." line)
    lines = [ln for ln in p.stderr.splitlines() if ln.strip() and not ln.startswith("wrote ")]
    assert lines == ["udoftt: numba is not installed; using the python reference kernel"], lines
    with open(out, "rb") as fh:
        h = next(iter(msgpack.Unpacker(fh, raw=False)))
    assert h["kernel"] == "python" and h["numba_version"] is None


@pytest.mark.slow
def test_compiled_code_is_cached_in_a_user_cache_dir(tmp_path):
    """First start compiles into $XDG_CACHE_HOME/udoftt/numba-<source hash>; the second start
    loads it (numba's own cache index files are there)."""
    env = dict(os.environ, XDG_CACHE_HOME=str(tmp_path / "cache"))
    env.pop("NUMBA_CACHE_DIR", None)
    args = ("run", "case3", "--kernel", "numba", "--set", "stop.time=\"5 s\"")
    p = udoftt(*args, env=env)
    assert p.returncode == 0, p.stderr
    dirs = list((tmp_path / "cache" / "udoftt").glob("numba-*"))
    assert len(dirs) == 1
    index = list(dirs[0].rglob("*.nbi"))
    data = list(dirs[0].rglob("*.nbc"))
    assert index and data
    stamp = {f: f.stat().st_mtime_ns for f in data}
    p = udoftt(*args, env=env)
    assert p.returncode == 0, p.stderr
    assert {f: f.stat().st_mtime_ns for f in data} == stamp     # loaded, not rewritten
