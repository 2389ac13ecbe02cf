"""The de-orbit planner (instruments/deorbit.py, `MissionPlanner`) against the flown mission: the
predicted landing for mission01's scripted burn ("burn now" from the first frame of the deorbit
phase, 300 s) and the point where the flown glider crosses 100,000 ft, the miss as a fraction of
the entry range (the great circle from the entry interface at 400,000 ft to the landing), goal
1 % (docs/model/missions.md 7).

The planner predicts with the mission's own 6-DOF core placed at the state frame's state
(instruments/deorbit_core.py): mission01 as shipped (gamma_hold from the first altitude minimum)
is met to rounding (printed with -s). Its point mass (the quick scan of burn times) is checked
too: without the gamma_hold command 0.23 % (12 nmi of 5,301); as shipped about 17.6 %, because
the 6-DOF glider rolling into gamma_hold at the skip's bottom lifts its angle of attack from 30
to 36.5 deg for some 15 s and rolls faster than the point mass's roll model (a regression pin).
"""
from __future__ import annotations

import dataclasses
import math
import os

import numpy as np
import pytest

from conftest import REPO
from instruments import deorbit, deorbit_core, geo
from sim_server.mission.core import MissionSimulation
from sim_server.mission.scenario import load
from sim_server.planet import wgs84

MISSION01 = os.path.join(REPO, "scenarios", "mission01.toml")
NMI_FT = 6076.12


def _held_text() -> str:
    """mission01 without its gamma_hold command (the entry attitude held to the end)."""
    text = open(MISSION01).read()
    return text[:text.index('[[commands]]\nat_event = "first_altitude_minimum"')]


def _fly(path):
    """Fly a mission to its end: (the mission, the first deorbit frame's state frame and ECI
    state, the end crossing, the entry interface event's data, the events before that frame)."""
    ms = load(str(path))
    sim = MissionSimulation(ms)
    while sim.phase.name != "deorbit":
        sim.step_frames(1 << 30)
    st, y = sim.outputs(), list(sim.sub.y)
    seen = tuple(sorted({e.kind for e in sim.events if e.frame < st["frame"]}))
    while not sim.ended:
        sim.step_frames(1 << 30)
    assert sim.end_reason == "altitude_below"
    return ms, st, y, sim.events[-1].data["crossing"], sim.event("entry_interface").data, seen


def _point_mass(ms):
    return dataclasses.replace(deorbit.MissionPlanner.from_mission(ms), six_dof=False)


def _miss(plan, end, ei):
    """(miss nmi, entry range nmi) of a plan against a flown end crossing."""
    lat_f, lon_f = math.radians(end["lat_deg"]), math.radians(end["lon_deg"])
    miss = geo.central_angle(lat_f, lon_f, plan.lat_rad, plan.lon_rad) * wgs84.A_FT / NMI_FT
    rng = geo.central_angle(math.radians(ei["lat_deg"]), math.radians(ei["lon_deg"]), lat_f,
                            lon_f) * wgs84.A_FT / NMI_FT
    return miss, rng


@pytest.fixture(scope="module")
def shipped():
    return _fly(MISSION01)


@pytest.fixture(scope="module")
def held(tmp_path_factory):
    path = tmp_path_factory.mktemp("held") / "mission01_held.toml"
    path.write_text(_held_text())
    return path, _fly(path)


@pytest.mark.slow
def test_planner_api_on_a_live_mission_state_frame(shipped):
    """The panel's calls: the state frame's ECI state is the core's (from lat/lon and the NED
    velocity), `landing_if_burn_now` is `deorbit.landing` from it with the mission's burn and
    commands, its landing point geodetic (the frames' lat_deg) and its time the crossing's."""
    ms, st, y, _end, _ei, _seen = shipped
    pl = _point_mass(ms)
    r, v, t = deorbit.eci_of_frame(st, pl.model.omega_rad_s)
    assert t == st["t_s"] == 300.0
    assert np.allclose(r, y[0:3], rtol=0, atol=1e-6)
    assert np.allclose(v, y[3:6], rtol=0, atol=1e-8)
    assert [c.kind for c in pl.schedule] == ["alpha", "bank", "mode"]
    assert pl.delta_v_ft_s == 3500.0 and pl.accel_ft_s2 == pytest.approx(9.80665 / 0.3048)
    plan = pl.landing_if_burn_now(st)
    assert plan.burn_start_s == 300.0 and plan.delta_v_ft_s == 3500.0
    assert plan.prediction.reason[0] == 1 and plan.t_land_s == plan.prediction.t_end_s[0]
    assert plan.landed and plan.model == deorbit.POINT_MASS
    direct = deorbit.landing(pl.model, r, v, t, t, 3500.0, pl.accel_ft_s2,
                             alpha_rad=math.radians(st["alpha_cmd_deg"]),
                             bank_rad=math.radians(st["bank_cmd_deg"]), schedule=pl.schedule,
                             dt_s=pl.dt_s, dt_vacuum_s=pl.dt_vacuum_s,
                             record_every=pl.record_every)
    assert (direct.lat_rad, direct.lon_rad) == (plan.lat_rad, plan.lon_rad)
    # a smaller burn lands further on, and the burn later lands elsewhere
    assert pl.landing_if_burn_now(st, 3000.0).t_land_s > plan.t_land_s
    assert pl.landing_if_burn_now(st, events_seen=("first_altitude_minimum",)).lon_rad != plan.lon_rad


@pytest.mark.slow
def test_point_mass_on_the_shipped_mission01_with_gamma_hold(shipped):
    """mission01 as shipped (gamma_hold from the first altitude minimum), the point mass alone:
    regression pin of the measured miss (17.6 % of the entry range, 390 nmi; holding the
    attitude it missed by 152 %): why the planner predicts with the 6-DOF core."""
    ms, st, _y, end, ei, _seen = shipped
    plan = _point_mass(ms).landing_if_burn_now(st)
    miss, rng = _miss(plan, end, ei)
    print(f"shipped mission01: point mass miss {miss:.1f} nmi of an entry range {rng:.0f} nmi: "
          f"{100 * miss / rng:.2f} %; landing {plan.t_land_s:.1f} s predicted, "
          f"{end['t_s']:.1f} s flown")
    assert miss / rng < 0.20                     # regression pin (measured 0.176)


@pytest.mark.slow
def test_planner_within_1_percent_on_the_shipped_mission01(shipped):
    """The planner's "burn now" from the deorbit phase's first STATE FRAME (its lat/lon, NED
    velocity, attitude quaternion, body rates and commands; not the core's snapshot) flies the
    mission's own core: the landing is the flown one to within 1 % of the entry range (measured:
    to rounding, the state frame's ECI velocity being recovered to 1e-8 ft/s)."""
    ms, st, y, end, ei, seen = shipped
    pl = deorbit.MissionPlanner.from_mission(ms)
    # the state the prediction starts from is the core's, from the frame's fields alone
    y_frame = deorbit_core.glider_state_of_frame(st, pl.model.omega_rad_s)
    assert np.allclose(y_frame[0:6], y[0:6], rtol=0, atol=1e-6)
    assert np.allclose(y_frame[6:13], y[6:13], rtol=0, atol=1e-12) or \
        np.allclose(y_frame[6:10], [-x for x in y[6:10]], rtol=0, atol=1e-12)
    plan = pl.landing_if_burn_now(st, events_seen=seen)
    assert plan.model == deorbit.SIX_DOF and plan.landed and plan.burn_start_s == 300.0
    miss, rng = _miss(plan, end, ei)
    print(f"shipped mission01, 6-DOF: planner miss {miss:.3g} nmi of an entry range {rng:.0f} "
          f"nmi: {100 * miss / rng:.2g} %; landing {plan.t_land_s:.2f} s predicted, "
          f"{end['t_s']:.2f} s flown")
    assert miss / rng <= 0.01
    assert plan.t_land_s == pytest.approx(end["t_s"], abs=1.0)


@pytest.mark.slow
def test_6dof_prediction_flies_the_mission_commands_and_refuses_mid_burn(shipped):
    """The 6-DOF prediction from a frame in the burn (how much has flown is not in the frame)
    is refused, so the planner falls back to its point mass and says so; a ramp still moving at
    the frame is taken from the mission's commands (the frame shows its value, not its
    target)."""
    ms, st, _y, _end, _ei, seen = shipped
    pl = deorbit.MissionPlanner.from_mission(ms)
    with pytest.raises(deorbit_core.NotPredictable, match="mid-burn"):
        deorbit_core.landing(ms, st, events_seen=seen + ("burn_start",))
    fallback = pl.landing_if_burn_now(st, 0.0, events_seen=seen + ("burn_start",))
    assert fallback.model == deorbit.POINT_MASS
    # the entry ramp reconstructed from the mission's commands once burn_end is seen
    cmd = deorbit_core.commands_of_frame(ms, dict(st, alpha_cmd_deg=12.0),
                                         seen + ("burn_start", "burn_end"))
    assert cmd.ramps["alpha"].target_rad == pytest.approx(math.radians(30.0))
    assert not deorbit_core.commands_of_frame(ms, st, seen).ramps


@pytest.mark.slow
def test_planner_predicts_the_flown_landing_of_mission01_without_gamma_hold_within_1_percent(
        held):
    _path, (ms, st, _y, end, ei, _seen) = held
    plan = _point_mass(ms).landing_if_burn_now(st)
    assert plan.prediction.reason[0] == 1                     # it reached 100,000 ft
    miss, rng = _miss(plan, end, ei)
    print(f"held mission01: planner miss {miss:.1f} nmi of an entry range {rng:.0f} nmi: "
          f"{100 * miss / rng:.2f} %; landing {plan.t_land_s:.1f} s predicted, "
          f"{end['t_s']:.1f} s flown")
    assert miss / rng <= 0.01
    assert plan.t_land_s == pytest.approx(end["t_s"], abs=10.0)


@pytest.mark.slow
def test_point_mass_burn_time_for_a_target_lands_there_within_1_percent(held, tmp_path):
    """"Burn time and delta-V for target T" by the point mass alone (mission01 without
    gamma_hold, where it predicts within 1 %): the target is where the planner says a burn at
    520 s lands (a reachable point, 220 s of coast on); from the 300 s frame `burn_for_target`
    finds the burn time, and the mission flown with its burn at that time (the orbit phase ending
    there, to the frame) lands within 1 % of the entry range of the target."""
    path, (ms, st, _y, _end, _ei, _seen) = held
    pl = _point_mass(ms)
    r, v, t = deorbit.eci_of_frame(st, pl.model.omega_rad_s)
    aim = deorbit.landing(pl.model, r, v, t, 520.0, pl.delta_v_ft_s, pl.accel_ft_s2,
                          **pl._kw(st, ()))
    target = (aim.lat_rad, aim.lon_rad)
    plan = pl.burn_for_target(st, *target, window_s=600.0)
    print(f"burn for the target: start {plan.burn_start_s:.2f} s, delta-V "
          f"{plan.delta_v_ft_s:.0f} ft/s, predicted miss {plan.miss_nmi:.2f} nmi")
    assert plan.burn_start_s == pytest.approx(520.0, abs=2.0)
    assert plan.miss_nmi < 1.0 and plan.delta_v_ft_s == 3500.0
    t_burn = round(plan.burn_start_s, 2)
    text = path.read_text().replace('end = { event = "time", at = "300 s" }',
                                    f'end = {{ event = "time", at = "{t_burn:.2f} s" }}')
    flown = tmp_path / "mission01_target.toml"
    flown.write_text(text)
    _ms, _st, _y, end, ei, _seen = _fly(flown)
    fake = deorbit.Plan(t_burn, target[0], target[1], math.nan, plan.prediction)
    miss, rng = _miss(fake, end, ei)
    print(f"flown with the burn at {t_burn:.2f} s: {miss:.1f} nmi from the target, "
          f"{100 * miss / rng:.2f} % of the entry range {rng:.0f} nmi")
    assert miss / rng <= 0.01


def _fly_with_burn_at(text: str, t_burn: float, tmp_path):
    """mission01's text flown with its orbit phase ending (the burn starting) at t_burn."""
    flown = tmp_path / "mission01_target.toml"
    flown.write_text(text.replace('end = { event = "time", at = "300 s" }',
                                  f'end = {{ event = "time", at = "{t_burn:.2f} s" }}'))
    return _fly(flown)


@pytest.mark.slow
def test_6dof_burn_time_for_a_chosen_target_on_the_shipped_mission01(shipped, tmp_path):
    """"Burn time and delta-V for target T" on mission01 as shipped (gamma_hold), where the
    point mass misses by 17.6 %: the target is where the 6-DOF core lands a burn at 450 s (a
    reachable point). From the 300 s state frame the point mass's scan answers some 40 s late;
    the 6-DOF refinement moves the burn time to the target, and the mission flown with its
    burn at the answer (its orbit phase ending there) lands within 1 % of the entry range of
    the target."""
    ms, st, _y, _end, _ei, seen = shipped
    pl = deorbit.MissionPlanner.from_mission(ms)
    aim = pl._six_dof(st, 450.0, pl.delta_v_ft_s, seen)
    target = (aim.lat_rad, aim.lon_rad)
    scan = _point_mass(ms).burn_for_target(st, *target, window_s=600.0, events_seen=seen)
    plan = pl.burn_for_target(st, *target, window_s=600.0, events_seen=seen)
    print(f"shipped mission01, burn for the target: point mass {scan.burn_start_s:.2f} s, 6-DOF "
          f"{plan.burn_start_s:.2f} s (predicted miss {plan.miss_nmi:.2f} nmi)")
    assert plan.model == deorbit.SIX_DOF and plan.delta_v_ft_s == 3500.0
    assert plan.miss_nmi < 1.0
    assert abs(scan.burn_start_s - 450.0) > 10.0        # the refinement had work to do
    _ms, _st, _y, end, ei, _seen = _fly_with_burn_at(open(MISSION01).read(),
                                                    plan.burn_start_s, tmp_path)
    fake = deorbit.Plan(plan.burn_start_s, target[0], target[1], math.nan, None)
    miss, rng = _miss(fake, end, ei)
    print(f"flown with the burn at {plan.burn_start_s:.2f} s: {miss:.2f} nmi from the target, "
          f"{100 * miss / rng:.3f} % of the entry range {rng:.0f} nmi")
    assert miss / rng <= 0.01


@pytest.mark.slow
def test_the_live_panels_planner_job_names_its_model(shipped):
    """The live panel's background job (instruments.orbit_panel.PlannerJob): its process's first
    answer is the point mass's (quick), the next the 6-DOF's, and each summary the panel draws
    names its model (the map's label and the readout show it)."""
    from instruments import orbit_panel

    ms, st, _y, end, _ei, seen = shipped
    job = orbit_panel.PlannerJob(deorbit.MissionPlanner.from_mission(ms), True, six_dof=True)
    first, second = job(st, seen), job(st, seen)
    assert first["now"]["model"] == deorbit.POINT_MASS
    assert second["now"]["model"] == deorbit.SIX_DOF
    assert second["now"]["lat_deg"] == pytest.approx(end["lat_deg"], abs=1e-6)
    inline = orbit_panel.PlannerJob(deorbit.MissionPlanner.from_mission(ms), True)
    assert inline(st, seen)["now"]["model"] == inline(st, seen)["now"]["model"] == deorbit.POINT_MASS
