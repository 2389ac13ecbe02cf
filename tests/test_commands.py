"""Command semantics: set / step / ramp at frame boundaries (docs/design.md 3)."""
import math

import pytest

from sim_server.commands import CommandState
from sim_server.scenario.loader import load_scenario
from sim_server.simulation import Simulation

D = math.radians


def test_set_step_ramp():
    c = CommandState(D(15), 0.0, 0.0)
    c.apply("bank", "set", D(45))
    assert c.bank_rad == pytest.approx(D(45))
    c.apply("bank", "step", D(-50))
    assert c.bank_rad == pytest.approx(D(-5))
    c.apply("bank", "step", D(-180))              # wraps to (-180, 180]
    assert c.bank_rad == pytest.approx(D(175))
    c.apply("alpha", "ramp", D(20), D(2))
    for _ in range(10):
        c.advance(0.1)                             # 1 s at 2 deg/s
    assert c.alpha_rad == pytest.approx(D(17))
    for _ in range(100):
        c.advance(0.1)
    assert c.alpha_rad == pytest.approx(D(20)) and "alpha" not in c.ramps
    c.apply("mode", "set", 0.0, mode="gamma_hold")
    assert c.guidance_mode == "gamma_hold"


def test_scheduled_command_applies_exactly_at_its_frame():
    sc = load_scenario("case3")
    sim = Simulation(sc)
    assert sim.pending[0][0] == 18_500            # 185 s at 100 Hz, one step per frame
    while sim.frame < 18_499:
        sim.step_frame()
    assert sim.cmd.bank_rad == 0.0                 # not yet
    sim.step_frame()
    # at the 185 s boundary: in force for every RK4 stage of the steps that follow
    assert sim.frame == 18_500 and sim.t_s == 185.0
    assert sim.cmd.bank_rad == pytest.approx(D(45))
    assert sim.applied[0].frame == 18_500
    assert sim.outputs()["bank_cmd_deg"] == pytest.approx(45.0)


def test_snapshot_restore_continues_bit_identically():
    sc = load_scenario("case3", ['integration.dt="0.1 s"', 'integration.frame_rate="10 Hz"'])
    a = Simulation(sc)
    for _ in range(1800):
        a.step_frame()
    snap = a.snapshot()
    for _ in range(300):
        a.step_frame()
    ya = list(a.y)
    a.restore(snap)
    assert a.epoch == 1
    for _ in range(300):
        a.step_frame()
    assert a.y == ya
    b = Simulation(sc)
    for _ in range(2100):
        b.step_frame()
    assert b.y == ya
