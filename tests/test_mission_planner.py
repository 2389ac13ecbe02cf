"""The de-orbit planner (instruments/deorbit.py, `MissionPlanner`) against the flown mission: the
predicted landing for mission01's scripted burn ("burn now" from the first frame of the deorbit
phase, 300 s) and the point where the flown glider crosses 100,000 ft, the miss as a fraction of
the entry range (the great circle from the entry interface at 400,000 ft to the landing), goal
1 % (docs/model/missions.md 7).

The planner's point mass flies the mission's planet (J2, the ellipsoid), the retro-burn, the
entry commands at the burn's end, the glider's roll to its bank command and the guidance mode
gamma_hold from the first altitude minimum. Measured (printed with -s): mission01 without its
gamma_hold command 0.23 % (12 nmi of 5,301); mission01 as shipped about 17.6 %: the 6-DOF glider
rolling into gamma_hold at the skip's bottom lifts its angle of attack from 30 to 36.5 deg for
some 15 s and rolls faster than the point mass's roll model, so it levels off some 6,000 ft
lower, in denser air, and lands about 390 nmi short of the prediction. That goal is not met;
test_planner_within_1_percent_on_the_shipped_mission01 says so as a strict xfail.
"""
from __future__ import annotations

import math
import os

import numpy as np
import pytest

from conftest import REPO
from instruments import deorbit, geo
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
    state, the end crossing, the entry interface event's data)."""
    ms = load(str(path))
    sim = MissionSimulation(ms)
    while sim.phase.name != "deorbit":
        sim.step_frames(1 << 30)
    st, y = sim.outputs(), list(sim.sub.y)
    while not sim.ended:
        sim.step_frames(1 << 30)
    assert sim.end_reason == "altitude_below"
    return ms, st, y, sim.events[-1].data["crossing"], sim.event("entry_interface").data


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
    ms, st, y, _end, _ei = shipped
    pl = deorbit.MissionPlanner.from_mission(ms)
    r, v, t = deorbit.eci_of_frame(st, pl.model.omega_rad_s)
    assert t == st["t_s"] == 300.0
    assert np.allclose(r, y[0:3], rtol=0, atol=1e-6)
    assert np.allclose(v, y[3:6], rtol=0, atol=1e-8)
    assert [c.kind for c in pl.schedule] == ["alpha", "bank", "mode"]
    assert pl.delta_v_ft_s == 3500.0 and pl.accel_ft_s2 == pytest.approx(9.80665 / 0.3048)
    plan = pl.landing_if_burn_now(st)
    assert plan.burn_start_s == 300.0 and plan.delta_v_ft_s == 3500.0
    assert plan.prediction.reason[0] == 1 and plan.t_land_s == plan.prediction.t_end_s[0]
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
def test_planner_on_the_shipped_mission01_with_gamma_hold(shipped):
    """mission01 as shipped (gamma_hold from the first altitude minimum): the planner now flies
    the mode; regression pin of the measured miss (17.6 % of the entry range, 390 nmi; the
    planner held the attitude before and missed by 152 %)."""
    ms, st, _y, end, ei = shipped
    plan = deorbit.MissionPlanner.from_mission(ms).landing_if_burn_now(st)
    miss, rng = _miss(plan, end, ei)
    print(f"shipped mission01: planner miss {miss:.1f} nmi of an entry range {rng:.0f} nmi: "
          f"{100 * miss / rng:.2f} %; landing {plan.t_land_s:.1f} s predicted, "
          f"{end['t_s']:.1f} s flown")
    assert miss / rng < 0.20                     # regression pin (measured 0.176)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="the point mass cannot fly the 6-DOF glider's roll into "
                   "gamma_hold at the skip's bottom (alpha 30 -> 36.5 deg): about 17.6 %")
def test_planner_within_1_percent_on_the_shipped_mission01(shipped):
    ms, st, _y, end, ei = shipped
    miss, rng = _miss(deorbit.MissionPlanner.from_mission(ms).landing_if_burn_now(st), end, ei)
    assert miss / rng <= 0.01


@pytest.mark.slow
def test_planner_predicts_the_flown_landing_of_mission01_without_gamma_hold_within_1_percent(
        held):
    _path, (ms, st, _y, end, ei) = held
    plan = deorbit.MissionPlanner.from_mission(ms).landing_if_burn_now(st)
    assert plan.prediction.reason[0] == 1                     # it reached 100,000 ft
    miss, rng = _miss(plan, end, ei)
    print(f"held mission01: planner miss {miss:.1f} nmi of an entry range {rng:.0f} nmi: "
          f"{100 * miss / rng:.2f} %; landing {plan.t_land_s:.1f} s predicted, "
          f"{end['t_s']:.1f} s flown")
    assert miss / rng <= 0.01
    assert plan.t_land_s == pytest.approx(end["t_s"], abs=10.0)


@pytest.mark.slow
def test_burn_time_for_a_chosen_target_lands_there_within_1_percent(held, tmp_path):
    """"Burn time and delta-V for target T": the target is where the planner says a burn at
    520 s lands (a reachable point, 220 s of coast on); from the 300 s frame `burn_for_target`
    finds the burn time, and the mission flown with its burn at that time (the orbit phase ending
    there, to the frame) lands within 1 % of the entry range of the target."""
    path, (ms, st, _y, _end, _ei) = held
    pl = deorbit.MissionPlanner.from_mission(ms)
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
    _ms, _st, _y, end, ei = _fly(flown)
    fake = deorbit.Plan(t_burn, target[0], target[1], math.nan, plan.prediction)
    miss, rng = _miss(fake, end, ei)
    print(f"flown with the burn at {t_burn:.2f} s: {miss:.1f} nmi from the target, "
          f"{100 * miss / rng:.2f} % of the entry range {rng:.0f} nmi")
    assert miss / rng <= 0.01
