"""The Mach-2 coefficient floor of the glider (docs/model/reentry.md 13.4.12) is an event.

Case II's production glide reaches M < 2 just above its 100,000-ft stop (M 1.99997 at about
100,100 ft at dt 0.01 s): below M = 2 the trimmed coefficients are held, no longer the
report's, and every driver must say so: the core raises the event, so fast time (`run`),
`serve` (which publishes the core's events) and `verify seed` all carry it.
"""
from __future__ import annotations

from dataclasses import replace

from conftest import udoftt
from sim_server.scenario.loader import load_scenario
from sim_server.simulation import Simulation


def _fly(name, dt_s=0.1, **vehicle):
    sc = load_scenario(name, [f'integration.dt="{dt_s} s"', f'integration.frame_rate="{1 / dt_s} Hz"'])
    if vehicle:
        sc = replace(sc, vehicle=replace(sc.vehicle, **vehicle))
    sim = Simulation(sc)
    while sim.step_frame():
        pass
    return sim


def test_case2_raises_the_event_once_before_the_end():
    sim = _fly("case2")
    floor = [e for e in sim.events if e.kind == "mach_floor"]
    assert len(floor) == 1
    e = floor[0]
    assert e.data["mach"] < 2.0 <= e.data["floor"]
    assert e.data["alt_ft"] > 100_000.0               # inside the published envelope
    kinds = [x.kind for x in sim.events]
    assert kinds.index("mach_floor") < kinds.index("end")


def test_no_event_while_mach_stays_above_the_floor():
    assert not [e for e in _fly("case3").events if e.kind == "mach_floor"]   # ends near M 2.5
    # the same flight with a floor it crosses early: the event follows the floor, not a constant
    sim = _fly("case3", mach_floor=2.6)
    (e,) = [e for e in sim.events if e.kind == "mach_floor"]
    assert e.data["floor"] == 2.6 and e.data["mach"] < 2.6


def test_run_prints_a_note():
    p = udoftt("run", "case2", "--dt", "0.1")
    assert p.returncode == 0, p.stderr
    notes = [l for l in p.stdout.splitlines() if l.startswith("note: Mach")]
    assert len(notes) == 1 and "held at M = 2" in notes[0], p.stdout
