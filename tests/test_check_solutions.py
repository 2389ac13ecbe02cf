"""Appendix D.3.2 check solutions with their conditions (docs/model/reentry.md 13.5)."""
import math

import pytest

from sim_server.dynamics.frames import C_from_quat
from sim_server.scenario.model import (Controller, GliderVehicle, InitialState, Integration,
                                       ModelOptions, Scenario, ScheduledCommand, StopConditions)
from sim_server.simulation import Simulation

D = math.radians
IX, IY, IZ = 1.0, 5.725, 6.385          # the study vehicle's inertia ratios (docs/model/reentry.md 5)


def _scenario(model, initial, dt, t_end, controller=Controller(enabled=False), commands=()):
    vehicle = GliderVehicle(gx=(IY - IZ) / IX, gy=(IZ - IX) / IY, gz=(IX - IY) / IZ)
    return Scenario(name="check", model=model, vehicle=vehicle, controller=controller,
                    initial=initial, commands=commands,
                    stop=StopConditions(altitude_below_ft=None, time_s=t_end, max_time_s=1e7),
                    integration=Integration(dt_s=dt, frame_rate_hz=1.0 / dt))


@pytest.mark.slow
def test_torque_free_asymmetric_body_conserves_energy_and_momentum():
    model = ModelOptions(rotation=False, gravity="none", atmosphere="vacuum")
    ic = InitialState(altitude_ft=300_000.0, speed_ft_s=24_000.0, gamma_rad=0.0,
                      latitude_rad=D(10), heading_rad=D(70), alpha_rad=D(15),
                      body_rates_rad_s=(D(10), D(20), D(30)))
    sim = Simulation(_scenario(model, ic, 0.01, 1000.0))

    def invariants(y):
        p, q, r = y[10], y[11], y[12]
        c = C_from_quat(tuple(y[6:10]))
        hb = (IX * p, IY * q, IZ * r)
        h_eci = tuple(c[i] * hb[0] + c[3 + i] * hb[1] + c[6 + i] * hb[2] for i in range(3))
        return 0.5 * (IX * p * p + IY * q * q + IZ * r * r), h_eci

    e0, h0 = invariants(sim.y)
    worst_e = worst_h = 0.0
    while sim.step_frame():
        if sim.frame % 1000 == 0:
            e, h = invariants(sim.y)
            worst_e = max(worst_e, abs(e - e0) / e0)
            worst_h = max(worst_h, math.dist(h, h0) / math.hypot(*h0))
    assert sim.t_s == pytest.approx(1000.0)
    e, h = invariants(sim.y)
    worst_e = max(worst_e, abs(e - e0) / e0)
    worst_h = max(worst_h, math.dist(h, h0) / math.hypot(*h0))
    # the body really tumbles (the rates are not conserved one by one)
    assert abs(sim.y[10] - D(10)) > D(1)
    assert worst_e < 1e-9
    assert worst_h < 1e-9


def _orbit_error(dt):
    model = ModelOptions(rotation=False, atmosphere="vacuum")
    r = model.radius_ft + 300_000.0
    v = math.sqrt(model.mu_ft3_s2 / r)
    period = 2.0 * math.pi * r / v
    n = math.ceil(period / dt)
    ic = InitialState(altitude_ft=300_000.0, speed_ft_s=v, gamma_rad=0.0, latitude_rad=0.0,
                      heading_rad=D(90))
    sim = Simulation(_scenario(model, ic, dt, n * dt))
    while sim.step_frame():
        pass
    assert sim.step_index == n
    ang = v / r * n * dt
    exact = (r * math.cos(ang), r * math.sin(ang), 0.0)
    return math.dist(sim.y[0:3], exact), v


def test_circular_orbit_closes_and_rk4_order():
    err1, v = _orbit_error(1.0)
    assert v == pytest.approx(25_721, abs=1.0)        # circular speed at 300,000 ft (5.2.1)
    assert err1 < 100.0
    err8, _ = _orbit_error(8.0)
    err4, _ = _orbit_error(4.0)
    assert 14.0 <= err8 / err4 <= 18.0, (err8, err4)


def test_alpha_step_matches_second_order_response():
    wn, zeta = 0.3, 0.7
    model = ModelOptions(rotation=False, gravity="none", atmosphere="vacuum")
    ic = InitialState(altitude_ft=300_000.0, speed_ft_s=24_000.0, gamma_rad=0.0,
                      latitude_rad=0.0, heading_rad=D(90), alpha_rad=D(15))
    step = ScheduledCommand("alpha", "set", D(20), at_sim_time_s=0.0)
    sc = _scenario(model, ic, 0.01, 40.0, Controller(wn, zeta), (step,))
    sim = Simulation(sc)
    best = (-1e9, 0.0)
    while sim.step_frame():
        a = sim.outputs_at(sim.t_s, sim.y, sim.cmd.as_tuple())["alpha_deg"]
        if a > best[0]:
            best = (a, sim.t_s)
    wd = wn * math.sqrt(1 - zeta * zeta)
    overshoot = 5.0 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta * zeta))
    t_peak = math.pi / wd
    assert best[0] - 20.0 == pytest.approx(overshoot, rel=0.01)
    assert best[1] == pytest.approx(t_peak, rel=0.01)
