"""Classical fixed-step Runge-Kutta (App. D.2.2): the one integrator every driver uses."""
from __future__ import annotations


def rk4_step(f, t, y, h, cmd):
    """One RK4 step of dy/dt = f(t, y, cmd) with the command held over the step (docs/model/reentry.md 10)."""
    hh = 0.5 * h
    k1 = f(t, y, cmd)
    y2 = [a + hh * b for a, b in zip(y, k1)]
    k2 = f(t + hh, y2, cmd)
    y3 = [a + hh * b for a, b in zip(y, k2)]
    k3 = f(t + hh, y3, cmd)
    y4 = [a + h * b for a, b in zip(y, k3)]
    k4 = f(t + h, y4, cmd)
    h6 = h / 6.0
    return [a + h6 * (b1 + 2.0 * (b2 + b3) + b4) for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4)]
