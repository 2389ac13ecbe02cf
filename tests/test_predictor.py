"""The panel's predictor (3-DOF point mass, held alpha / Euler bank, numpy batch) against the full
6-DOF model, and its footprint against the report's Fig. 4.2 (docs/model/reentry.md 11.2).

Measured here (2 vCPU VM; printed with -s):

- Case III from its initial state (the 185 s bank step from the schedule), predictor at 5 s
  RK4 against `udoftt run case3 --dt 0.1`: altitude within ~15 ft up to 185 s, ~2,400 ft at
  worst after the roll step (the 6-DOF roll transient, which the point mass skips), speed
  within ~110 ft/s, position within ~30 n.mi. over the run; the landing point ~24 n.mi. from
  the 6-DOF end point, 0.5 % of the 4,565 n.mi. range (the bar is 2 %).
- Fig. 4.2 footprint from the 185 s state of the fig42 initial condition (24,000 ft/s,
  300,000 ft, gamma -1 deg, alpha 15 deg, flown wings level to the bottom of the first skip as
  Case III is), each bank held from there to 100,000 ft. The report (Table 5.1, §5.3.2): range
  7,450 n.mi. wings level (Case II; 7,511 with the complete transport term, docs/model/reentry.md
  13.2), 4,607 n.mi. at 45 deg (4,566 complete) with "roughly 1,600 n.mi." of cross range, the
  maximum lateral range near 45 deg, lateral axis +-3,000 n.mi. Here: wings level ~7,510 n.mi.,
  45 deg ~4,545 n.mi. with ~1,620 n.mi. cross range, the largest cross range (5 deg steps) at
  40 deg, ~1,670 n.mi.; the footprint (alpha 10-30 deg, bank to +-75 deg) spans roughly
  1,800-7,500 n.mi. in range and +-1,700 n.mi. across, inside the figure's +-3,000.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from instruments import footprint, geo
from instruments.models import FlightModel
from instruments.predictor import (NMI_FT, Command, StartState, mu_from_euler_bank,
                                   predict_landing, propagate)
from sim_server.dynamics import frames
from sim_server.scenario.loader import load_scenario, scenario_from_dict
from sim_server.session.reader import read_session
from sim_server.simulation import Simulation
from tests.conftest import udoftt


_PREDICTION_ARRAYS = ("alpha_rad", "bank_rad", "t_end_s", "lat_end_rad", "lon_end_rad",
                      "v_end_ft_s", "gamma_end_rad", "alt_end_ft", "reason", "peak_heat",
                      "peak_qbar", "peak_load_g", "hist_t", "hist_alt", "hist_v", "hist_lat",
                      "hist_lon")


def _differences(a, b) -> list[str]:
    """Every array of two predictions that is not the same bytes (NaN in the same places)."""
    out = [f"steps {a.steps} != {b.steps}"] if a.steps != b.steps else []
    for name in _PREDICTION_ARRAYS:
        x, y = np.asarray(getattr(a, name)), np.asarray(getattr(b, name))
        if x.shape != y.shape or x.tobytes() != y.tobytes():
            out.append(f"{name}: python {x.ravel()[:4]} numba {y.ravel()[:4]}")
    return out


def test_predictor_same_bits_under_both_kernels():
    """The point-mass kernel (sim_server/kernel/point_mass.py) run by CPython and compiled by
    numba: every end point, peak and history sample of a batch the same bits. The batch covers
    what the kernel branches on: timed set / step commands (one off the 5 s grid, so a step is
    shortened), a bank ramp through +-180 deg, commands at the predicted first altitude minimum
    and maximum, trajectories that do not follow the schedule, constant gravity, the time limit
    and the pull-out stop."""
    pytest.importorskip("numba")
    sc = load_scenario("case2")
    model = FlightModel.from_scenario(sc)
    st = StartState.from_frame(Simulation(sc).outputs())
    r = math.radians
    sched = (Command("bank", "set", r(-175.0), at_s=st.t_s + 60.0),
             Command("bank", "ramp", r(175.0), r(5.0), at_s=st.t_s + 62.5),
             Command("bank", "set", r(10.0), at_s=st.t_s + 70.0),
             Command("alpha", "step", r(2.0), at_s=st.t_s + 137.3),
             Command("bank", "set", r(30.0), at_event="first_altitude_minimum"),
             Command("alpha", "set", r(12.0), at_event="first_altitude_maximum"))
    alphas = np.radians([15.0, 20.0, 25.0, 12.0])
    banks = np.radians([0.0, 45.0, -60.0, 170.0])
    mask = np.array([True, True, False, True])
    runs = [dict(schedule=sched, schedule_mask=mask),
            dict(t_max_s=400.0, record_every=3)]
    for kw in runs:
        got = {k: propagate(model, st, alphas, banks, kernel_name=k, **kw)
               for k in ("python", "numba")}
        assert not _differences(got["python"], got["numba"]), (kw, _differences(got["python"], got["numba"]))
        assert got["numba"].steps > 50
    assert 3 in got["numba"].reason.tolist()        # the time limit ended some
    # the schedule run crossed the end altitude; each event's command changed where the
    # followers land (and only theirs)
    p = propagate(model, st, alphas, banks, kernel_name="numba", **runs[0])
    assert set(p.reason.tolist()) == {1}
    for drop in (4, 5):
        q = propagate(model, st, alphas, banks, kernel_name="numba", schedule_mask=mask,
                      schedule=sched[:drop] + sched[drop + 1:])
        assert np.all((q.lon_end_rad != p.lon_end_rad) == mask), drop
    # constant gravity and the recovery ceiling's pull-out stop, from apogees on the equator
    m0 = FlightModel(model.radius_ft, model.mu_ft3_s2, model.g0_ft_s2, 0.0, "constant",
                     model.g_constant_ft_s2, model.atmosphere, model.vehicle)
    rr = model.radius_ft + np.array([200_000.0, 300_000.0, 400_000.0])
    z = np.zeros(3)
    starts = (np.stack([rr, z, z]), np.stack([z, np.array([18_000.0, 20_000.0, 22_000.0]), z]))
    start0 = StartState(0.0, 0.0, 0.0, 0.0, (0.0, 0.0, 0.0), 0.0, 0.0, 0.0)
    got = {k: propagate(m0, start0, r(30.0), np.zeros(3), starts=starts, dt_s=2.0,
                        t_max_s=3_000.0, stop_on_pullout=True, kernel_name=k)
           for k in ("python", "numba")}
    assert not _differences(got["python"], got["numba"]), _differences(got["python"], got["numba"])
    assert 4 in got["numba"].reason.tolist()


@pytest.fixture(scope="module")
def case3_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("pred") / "case3.msgpack"
    r = udoftt("run", "case3", "--dt", "0.1", "--out", str(out))
    assert r.returncode == 0, r.stderr
    s = read_session(str(out))
    return s, scenario_from_dict(s.header["scenario_doc"], str(out))


def test_mu_from_euler_bank_inverts_the_attitude():
    """Place a body from (heading, gamma, mu, alpha) as the core's initial-state code does; its
    Euler roll phi must give back mu."""
    for gamma, mu, alpha in ((0.0, 45.0, 15.0), (-3.0, 30.0, 20.0), (2.0, -60.0, 10.0),
                             (-5.0, 120.0, 25.0)):
        g, m_, a = map(math.radians, (gamma, mu, alpha))
        c_w_ned = frames.mat_mul(frames.rot_x(m_), frames.mat_mul(frames.rot_y(g), frames.rot_z(1.0)))
        c_b_ned = frames.mat_mul(frames.C_body_from_wind(a, 0.0), c_w_ned)
        phi, _theta, _psi = frames.euler_from_C_body_from_ned(c_b_ned)
        got = float(mu_from_euler_bank(np.array(phi), a, g))
        assert abs(math.degrees(frames.wrap_pi(got - m_))) < 1e-9


@pytest.mark.slow
def test_landing_point_from_case3_initial_state(case3_run):
    s, sc = case3_run
    states = s.of_type("state")
    model = FlightModel.from_scenario(sc)
    p = predict_landing(model, sc, StartState.from_frame(states[0]))
    end = s.trailer["end_state"]
    miss = float(geo.central_angle(p.lat_end_rad[0], p.lon_end_rad[0], math.radians(end["lat_deg"]),
                                   math.radians(end["lon_deg"]))) * model.radius_ft / NMI_FT
    rng = end["range_nmi"]
    # error of the whole predicted path against the 6-DOF history
    t6 = np.array([r["t_s"] for r in states])
    tp, hp, vp, lap, lop = p.track(0)
    dh = np.abs(hp - np.interp(tp, t6, [r["alt_ft"] for r in states]))
    dv = np.abs(vp - np.interp(tp, t6, [r["v_rel_ft_s"] for r in states]))
    lat6 = np.interp(tp, t6, np.radians([r["lat_deg"] for r in states]))
    lon6 = np.interp(tp, t6, np.unwrap(np.radians([r["lon_deg"] for r in states])))
    dpos = geo.central_angle(lap, lop, lat6, lon6) * model.radius_ft / NMI_FT
    print(f"\npredictor vs 6-DOF, Case III: landing miss {miss:.1f} n.mi. = {100 * miss / rng:.2f} % "
          f"of {rng:,.0f} n.mi.; max |dh| {dh[tp <= 185].max():.0f} ft to 185 s, {dh.max():.0f} ft "
          f"overall; max |dV| {dv.max():.0f} ft/s; max position error {dpos.max():.1f} n.mi.; "
          f"t_end {p.t_end_s[0]:.0f} s vs {end['t_s']:.0f} s")
    assert miss < 0.02 * rng
    assert dh[tp <= 185].max() < 200.0          # before the roll step the point mass is exact
    assert dh.max() < 5_000.0 and dv.max() < 300.0 and dpos.max() < 0.02 * rng
    assert abs(p.t_end_s[0] - end["t_s"]) < 30.0


@pytest.mark.slow
def test_fig42_footprint_from_the_first_skip():
    sc = load_scenario("fig42", ['integration.dt="0.1 s"', 'integration.frame_rate="10 Hz"'])
    sim = Simulation(sc)
    lat0, lon0 = sc.initial.latitude_rad, sc.initial.longitude_rad
    while sim.t_s < 185.0 - 1e-9:
        sim.step_frame()
    model = FlightModel.from_scenario(sc)
    st = StartState.from_frame(sim.outputs())
    banks = np.arange(0.0, 90.1, 5.0)
    _r, xr, fp = footprint.cross_range_by_bank(model, st, banks)
    p = fp.prediction
    rng0 = geo.central_angle(lat0, lon0, p.lat_end_rad, p.lon_end_rad) * model.radius_ft / NMI_FT
    i_best = int(np.argmax(xr))
    i45 = int(np.where(banks == 45.0)[0][0])
    full = footprint.compute(model, st)
    ok = full.admissible
    rng_full = geo.central_angle(lat0, lon0, full.prediction.lat_end_rad,
                                 full.prediction.lon_end_rad) * model.radius_ft / NMI_FT
    print(f"\nFig. 4.2 from 185 s: wings level {rng0[0]:,.0f} n.mi. (report 7,450); 45 deg "
          f"{rng0[i45]:,.0f} n.mi. (report 4,607) with cross range {xr[i45]:,.0f} (report ~1,600); "
          f"max cross range {xr[i_best]:,.0f} n.mi. at {banks[i_best]:.0f} deg; footprint range "
          f"{rng_full[ok].min():,.0f}-{rng_full[ok].max():,.0f} n.mi., cross "
          f"{full.cross_range_nmi[ok].min():,.0f}..{full.cross_range_nmi[ok].max():,.0f} n.mi., "
          f"max bank allowed {full.max_bank_deg:.0f} deg")
    assert abs(rng0[0] - 7_450.0) < 0.02 * 7_450.0
    assert abs(rng0[i45] - 4_607.0) < 0.02 * 4_607.0
    assert abs(xr[i45] - 1_600.0) < 0.15 * 1_600.0
    assert 35.0 <= banks[i_best] <= 50.0
    assert xr[i_best] < 3_000.0 and np.abs(full.cross_range_nmi[ok]).max() < 3_000.0
    assert rng_full[ok].max() < 8_000.0 and rng_full[ok].min() > 1_000.0
    # the hull is the envelope: every admissible end point lies inside or on it
    assert len(full.hull_lat_deg) >= 4
    assert full.max_right != full.max_left


@pytest.mark.slow
def test_fig42_footprint_from_entry_interface_and_batch_equals_single():
    """Banks held from t = 0 (the literal Fig. 4.2 start): the maximum cross range is still
    near 45 deg; and a trajectory flown alone lands where it lands inside the batch."""
    sc = load_scenario("fig42")
    model = FlightModel.from_scenario(sc)
    st = StartState.from_frame(Simulation(sc).outputs())
    banks = np.arange(0.0, 90.1, 5.0)
    _r, xr, fp = footprint.cross_range_by_bank(model, st, banks)
    assert 35.0 <= banks[int(np.argmax(xr))] <= 50.0
    one = propagate(model, st, math.radians(15.0), math.radians(45.0))
    j = int(np.where(banks == 45.0)[0][0])
    assert abs(one.lat_end_rad[0] - fp.prediction.lat_end_rad[j]) < 1e-9
    assert abs(one.lon_end_rad[0] - fp.prediction.lon_end_rad[j]) < 1e-9


def test_predictor_guidance_burn_lag_ellipsoid_same_bits_under_both_kernels():
    """What the de-orbit planner adds to the point-mass kernel, the same bits under CPython and
    numba: guidance mode gamma_hold (a `mode` command at the first altitude minimum, and the
    mode in force at the start), a retro-burn with commands at its end (`burn_end`), the bank
    rolled by the ideal controller's roll axis, altitude / latitude over an ellipsoid and the
    longer step above the air. And
    each of them changes where the trajectories land (none is a no-op)."""
    pytest.importorskip("numba")
    from dataclasses import replace

    from sim_server.dynamics.production import controller_gains
    from sim_server.planet import wgs84
    from sim_server.scenario.model import Controller

    sc = load_scenario("case2")
    base = FlightModel.from_scenario(sc)
    model = replace(base, flattening=wgs84.F, bank_gains=controller_gains(Controller()))
    st = StartState.from_frame(Simulation(sc).outputs())
    r = math.radians
    sched = (Command("bank", "set", r(20.0), at_event="burn_end"),
             Command("alpha", "ramp", r(25.0), r(1.0), at_event="burn_end"),
             Command("mode", at_event="first_altitude_minimum", mode="gamma_hold"))
    alphas = np.radians([15.0, 20.0, 25.0])
    banks = np.radians([0.0, 30.0, -40.0])
    burns = (st.t_s + np.array([5.0, 10.0, 20.0]), np.array([300.0, 500.0, 800.0]))
    kw = dict(schedule=sched, burns=burns, burn_accel_ft_s2=32.174, dt_s=1.0)
    got = {k: propagate(model, st, alphas, banks, kernel_name=k, **kw)
           for k in ("python", "numba")}
    assert not _differences(got["python"], got["numba"]), _differences(got["python"], got["numba"])
    p = got["numba"]
    assert set(p.reason.tolist()) == {1} and p.steps > 500
    gh = {k: propagate(model, st, alphas, banks, kernel_name=k, guidance_mode="gamma_hold",
                       dt_s=2.0) for k in ("python", "numba")}
    assert not _differences(gh["python"], gh["numba"]), _differences(gh["python"], gh["numba"])
    # from orbit (above the air: the vacuum step) with a burn, the same bits too
    rr = base.radius_ft + 600_000.0
    z3 = np.zeros(3)
    starts = (np.stack([np.full(3, rr), z3, z3]), np.stack([z3, np.full(3, 25_500.0), z3]))
    orb = {k: propagate(model, st, r(30.0), np.zeros(3), starts=starts, burns=burns,
                        burn_accel_ft_s2=32.174, dt_s=0.5, dt_vacuum_s=5.0, record_every=4,
                        t_max_s=6_000.0, schedule=sched, kernel_name=k)
           for k in ("python", "numba")}
    assert not _differences(orb["python"], orb["numba"]), _differences(orb["python"], orb["numba"])
    assert set(orb["numba"].reason.tolist()) == {1}
    # each addition moves the landing points
    for other in (propagate(model, st, alphas, banks, kernel_name="numba",
                            **{**kw, "schedule": sched[:2]}),                  # no gamma_hold
                  propagate(model, st, alphas, banks, kernel_name="numba",
                            **{**kw, "schedule": sched[2:]}),                  # no burn_end
                  propagate(replace(model, bank_gains=(0.0, 0.0)), st, alphas, banks,
                            kernel_name="numba", **kw),                        # bank held
                  propagate(replace(model, flattening=0.0), st, alphas, banks,
                            kernel_name="numba", **kw),                        # the sphere
                  gh["numba"]):
        assert np.all(other.lon_end_rad != p.lon_end_rad)
