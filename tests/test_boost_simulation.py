"""The frame-stepping boost core (sim_server/boost/simulation.py): events, guidance modes,
snapshots (issue 8, "The boost flies in the real-time server like re-entry")."""
import math

import pytest

from sim_server.boost import scenario as bs
from sim_server.boost.simulation import BoostSimulation
from sim_server.commands import PendingCommand

DEG = math.pi / 180.0


def _run_to(sim, t_s):
    while sim.t_s < t_s - 1e-9 and sim.step_frame():
        pass


def test_frames_fly_the_same_bits_as_fast_time():
    scn = bs.load("boost01")
    sim = BoostSimulation(scn, frame_rate_hz=10.0)
    assert sim.steps_per_frame == 10
    while sim.step_frame():
        pass
    res = bs.run(scn)
    assert sim.flight.res.state == res.state
    assert sim.end_reason == "orbit"
    kinds = [e.kind for e in sim.events]
    for k in ("lift_off", "staging", "perigee_radius_reached", "cutoff", "orbit_achieved", "end"):
        assert k in kinds
    end = sim.events[-1].data
    assert end["vgo_ft_s"] < 10.0 and abs(end["a_ft"] / 30.7e6 - 1.0) < 0.003
    assert sim.frame == -(-round(res.t_cutoff / 0.01) // 10)


def test_outputs_carry_unit_suffixed_fields():
    sim = BoostSimulation(bs.load("boost01"))
    _run_to(sim, 30.0)
    out = sim.outputs()
    for key in ("t_s", "alt_ft", "v_rel_ft_s", "theta_from_vertical_deg", "pitch_deg",
                "alpha_deg", "qbar_psf", "mach", "thrust_lb", "weight_lb", "lat_deg", "lon_deg",
                "guidance_mode", "frame", "epoch", "phase"):
        assert key in out
    assert out["guidance_mode"] == "auto" and out["phase"] == "gravity_turn"
    assert 28.5 < out["lat_deg"] < 29.5 and -80.6 < out["lon_deg"] < -79.5
    # Euler pitch is from the geodetic horizontal, theta from the geocentric vertical: at
    # 28.5 deg latitude the two verticals differ by 0.19 deg
    assert abs(out["pitch_deg"] - (90.0 - out["theta_from_vertical_deg"])) < 0.25
    assert out["roll_deg"] == pytest.approx(0.0, abs=1.0)
    # heading of the thrust axis near the launch azimuth; velocity in NED agrees with V rel
    assert 35.0 < out["heading_deg"] < 45.0
    vn, ve, vd = out["v_north_ft_s"], out["v_east_ft_s"], out["v_down_ft_s"]
    assert math.sqrt(vn * vn + ve * ve + vd * vd) == pytest.approx(out["v_rel_ft_s"], rel=1e-12)
    assert -vd / out["v_rel_ft_s"] == pytest.approx(math.sin(math.radians(out["gamma_deg"])),
                                                   abs=0.004)
    q = out["quat_body_from_ned"]
    assert sum(c * c for c in q) == pytest.approx(1.0, abs=1e-12)
    # docs/design.md 5: a boost frame carries mass, thrust, stage, V_go and the range flown
    assert out["mass_slug"] * 32.174 == pytest.approx(out["weight_lb"], rel=1e-3)
    assert out["stage"] == 1 and out["thrust_lb"] > 0.0 and out["vgo_ft_s"] is None  # not yet
    assert 0.0 < out["range_nmi"] < 5.0
    # still suborbital: the osculating perigee is deep inside the earth
    assert out["perigee_alt_ft"] < -1e7 and out["orbit_e"] < 1.0


def test_manual_attitude_hold_tracks_alpha_command():
    sim = BoostSimulation(bs.load("boost01"))
    _run_to(sim, 100.0)
    sim.apply_command("mode", mode="manual")
    sim.apply_command("alpha", "set", 5.0 * DEG)
    _run_to(sim, 110.0)
    out = sim.outputs()
    assert out["guidance_mode"] == "manual"
    assert out["alpha_deg"] == pytest.approx(5.0, abs=0.2)
    sim.apply_command("alpha", "ramp", 0.0, 1.0 * DEG)
    _run_to(sim, 118.0)
    assert sim.outputs()["alpha_deg"] == pytest.approx(0.0, abs=0.3)
    assert any(e.kind == "guidance_mode" for e in sim.events)


def test_abort_cuts_thrust_and_coasts_to_impact():
    sim = BoostSimulation(bs.load("boost01"))
    sim.schedule_command(sim.frame_at_or_after(10.0), PendingCommand("abort"))
    _run_to(sim, 10.5)
    out = sim.outputs()
    assert out["thrust_lb"] == 0.0 and out["guidance_mode"] == "abort"
    while sim.step_frame():
        pass
    assert sim.end_reason == "aborted"
    assert any(e.kind == "ground_impact" for e in sim.events)
    with pytest.raises(ValueError):
        sim.apply_command("mode", mode="auto")


def test_snapshot_restore_is_bit_identical_and_bad_mode_rejected():
    sim = BoostSimulation(bs.load("boost02"))
    _run_to(sim, 50.0)
    snap = sim.snapshot()
    _run_to(sim, 60.0)
    a = sim.outputs()
    sim.restore(snap)
    assert sim.epoch == 1
    _run_to(sim, 60.0)
    b = sim.outputs()
    a.pop("epoch"), b.pop("epoch")
    assert a == b
    with pytest.raises(ValueError, match="unknown boost guidance mode"):
        sim.apply_command("mode", mode="gamma_hold")


def test_infeasible_target_is_refused_before_launch():
    with pytest.raises(bs.NotReachable, match="above the target inclination"):
        BoostSimulation(bs.load("boost09"))


@pytest.mark.parametrize("kernel_name", ["python", "numba"])
def test_coarse_step_cuts_off_at_the_step_nearest_zero_v_go(kernel_name):
    # At dt 0.1 s one step of third-stage thrust adds ~50 ft/s: |V_go| steps from 25.6 to
    # 21.7 ft/s, never under Martinsen's 10 ft/s, and the steering used to chase it to fuel-out.
    # The cut-off band widens to half a step's velocity there (guidance.phase_step).
    import dataclasses

    scn = dataclasses.replace(bs.load("boost01"), dt=0.1)
    sim = BoostSimulation(scn, kernel_name=kernel_name)
    while sim.step_frame():
        pass
    assert sim.end_reason == "orbit"
    end = sim.events[-1].data
    assert 10.0 < end["vgo_ft_s"] < 25.0          # the widened band, not the 10 ft/s, cut it off
    assert abs(end["a_ft"] / 30.7e6 - 1.0) < 0.005 and abs(end["e"] - 0.3) < 0.005
    ref = bs.run(scn)                              # the stand-alone flight takes the same rule
    assert ref.status == "orbit" and ref.t_cutoff == sim.flight.res.t_cutoff
