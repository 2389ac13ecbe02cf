"""Session files are untrusted input: a corpus of crafted files, made here from a real
recording (nothing binary committed). Each gets exit 2 and one line naming the file and the
problem, or a bounded run; none takes more than a few seconds; a file with no state frame
fails `--verify`; exit 1 stays for "the re-flight differs"."""
from __future__ import annotations

import time

import msgpack
import pytest

from conftest import udoftt

GOLDEN = "tests/sessions/case3_scripted.msgpack"


def _records():
    """The golden recording's first 40 s (a prefix of a recording is a recording): a crafted
    file that is rightly flown stays a short run."""
    with open(GOLDEN, "rb") as f:
        recs = list(msgpack.Unpacker(f, raw=False, strict_map_key=False))
    out = [r for r in recs if r["type"] in ("header", "trailer") or r.get("t_s", 0.0) <= 40.0
           and r.get("frame", 0) <= 4000][:-1]
    # a pilot's command inside the prefix (bank set to the 0 deg already held: same flight)
    i = next(i for i, r in enumerate(out) if r["type"] == "state" and r["frame"] == 100)
    out.insert(i + 1, {"type": "command", "epoch": 0, "frame": 150, "kind": "bank", "op": "set",
                       "value_deg": 0.0, "rate_deg_s": 0.0, "mode": "", "id": "c-1",
                       "origin": "t"})
    return out


def _write(path, recs):
    with open(path, "wb") as f:
        for r in recs:
            f.write(r if isinstance(r, bytes) else msgpack.packb(r, use_bin_type=True))
    return path


def _header_only(recs):
    return [recs[0]]


def _with(i_type, **change):
    """The first record of a type, changed."""
    def make(recs):
        out = [dict(r) if isinstance(r, dict) else r for r in recs]
        for r in out:
            if r.get("type") == i_type:
                r.update(change)
                break
        return out
    return make


def _header(**change):
    return _with("header", **change)


def _first_state_frame(frame):
    def make(recs):
        out = [dict(r) for r in recs]
        states = [r for r in out if r["type"] == "state"]
        states[1]["frame"] = frame
        return out
    return make


def _append(*extra):
    return lambda recs: list(recs) + list(extra)


CORPUS = {
    "header only (0 state frames)": (_header_only, "no state frame"),
    "header: steps_per_frame 10,000,000": (_header(steps_per_frame=10_000_000), "steps_per_frame"),
    "header: steps_per_frame a string": (_header(steps_per_frame="100"), "steps_per_frame"),
    "header: state_every_frames 1e9": (_header(state_every_frames=10 ** 9), "state_every_frames"),
    "header: format_version a list": (_header(format_version=[1]), "format version"),
    "header: dt_s NaN": (_header(dt_s=float("nan")), "dt_s"),
    "header: scenario_doc a string": (_header(scenario_doc="[scenario]"), "scenario_doc"),
    "header: stop at 1e15 s, a state at frame 1e12": (
        lambda recs: _first_state_frame(10 ** 12)(_header(scenario_doc={
            **recs[0]["scenario_doc"], "stop": {"time": "1e15 s"}})(recs)), "frame"),
    "header: start_snapshot garbage": (_header(start_snapshot={"y": "nope"}), "start_snapshot"),
    "header: start_replay records not a list": (_header(start_replay={"records": 5}), "start_replay"),
    "state: frame a float": (_with("state", frame=1.5), "frame"),
    "state: frame 2^60": (_first_state_frame(2 ** 60), "frame"),
    "state: frame far ahead": (_first_state_frame(5_000_000), "frame"),
    "state: frame one interval too far": (_first_state_frame(250), "frames after"),
    "state: t_s a map": (_with("state", t_s={"a": 1}), "t_s"),
    "command: frame a string": (_with("command", frame="10"), "frame"),
    "command: kind missing": (lambda recs: [
        {k: v for k, v in r.items() if not (r.get("type") == "command" and k == "kind")}
        for r in recs], "kind"),
    "command: value_deg a list": (_with("command", value_deg=[1.0]), "value_deg"),
    "control: restore of a list": (_append({"type": "control", "action": "restore", "frame": 10,
                                            "epoch": 0, "data": {"snapshot_id": [1]}}),
                                   "snapshot_id"),
    "control: data a string": (_append({"type": "control", "action": "reset", "frame": 10,
                                        "epoch": 0, "data": "x"}), "data"),
    "event: kind an int": (_with("event", kind=7), "kind"),
    "record: not a map": (_append([1, 2, 3]), "expected a map"),
    "record: unknown type": (_append({"type": "telemetry", "frame": 1}), "telemetry"),
    "record: type a map": (_append({"type": {"a": 1}}), "type"),
    "record: int keys": (_append({1: 2, "type": "event", "kind": "x"}), None),
    "snapshot: state a string": (_append({"type": "snapshot", "epoch": 0, "frame": 100,
                                          "t_s": 1.0, "state": "x"}), "state"),
    "garbage after the header": (lambda recs: [recs[0], b"\xc1\xc1\xc1"], "no state frame"),
    "not msgpack at all": (lambda recs: [b"hello, world\n"], "not a udoftt session"),
    "first record not a header": (lambda recs: recs[1:], "not a header"),
}


@pytest.mark.parametrize("name", sorted(CORPUS))
def test_crafted_session_is_refused_in_one_line(tmp_path, name):
    make, needle = CORPUS[name]
    path = _write(tmp_path / "crafted.msgpack", make(_records()))
    t0 = time.monotonic()
    p = udoftt("replay", str(path), "--verify", timeout=30)
    took = time.monotonic() - t0
    # start-up (numba's cached kernel, the scenario) takes seconds on a loaded machine: the
    # bound is that nothing runs unbounded
    assert took < 30.0, f"{name}: {took:.1f} s"
    assert "Traceback" not in p.stderr + p.stdout, p.stderr
    if p.returncode == 0:           # a bounded run that compared something
        assert "state frames re-flown" in p.stdout
        return
    assert p.returncode == 2, f"{name}: exit {p.returncode}: {p.stdout}{p.stderr}"
    # the reader's notice of a torn tail is its own line (docs/design.md 6)
    lines = [ln for ln in p.stderr.strip().splitlines() if "torn last record" not in ln]
    assert len(lines) == 1 and str(path) in lines[0], p.stderr
    if needle:
        assert needle in lines[0], lines[0]


@pytest.mark.parametrize("name", ["header only (0 state frames)", "state: frame a float",
                                  "header: start_snapshot garbage", "record: not a map"])
def test_crafted_session_in_the_panel_and_sessions_info(tmp_path, name):
    make, _needle = CORPUS[name]
    path = _write(tmp_path / "crafted.msgpack", make(_records()))
    p = udoftt("panel", "--session", str(path), "--save", str(tmp_path / "p.rrd"), timeout=60)
    assert "Traceback" not in p.stderr + p.stdout, p.stderr
    assert p.returncode in (0, 2), p.stderr
    if p.returncode == 2:
        assert len(p.stderr.strip().splitlines()) == 1
    p = udoftt("sessions", "info", str(path), timeout=30)
    assert "Traceback" not in p.stderr + p.stdout
    assert p.returncode in (0, 2)


def test_a_mismatch_is_still_exit_1(tmp_path):
    p = udoftt("replay", GOLDEN, "--verify", "--set", 'vehicle.wing_loading="23.7 psf"', timeout=120)
    assert p.returncode == 1, p.stdout + p.stderr
    assert "replay differs" in p.stdout
