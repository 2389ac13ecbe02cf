"""Two-body (Kepler) propagation of an inertial state, numpy, for the boost's predicted track.

Universal-variable form (one formula for ellipse, parabola and hyperbola), so the nearly
rectilinear osculating orbits of the first seconds after lift-off (e -> 1) need no special
case. For each requested time the universal anomaly chi solves

    sqrt(mu) t = sigma0 chi^2 C(z) + (1 - alpha r0) chi^3 S(z) + r0 chi,   z = alpha chi^2,

with alpha = 2/r0 - v0^2/mu (1/a), sigma0 = r0.v0 / sqrt(mu) and the Stumpff functions C, S;
the left side grows monotonically with chi (its derivative is r > 0), so a Newton step kept
inside a bisection bracket always converges. Positions and velocities then follow from the
Lagrange coefficients f, g, f', g'. Drag, thrust and the zonal harmonics are left out on
purpose: the display shows where the vehicle would coast if the engine stopped now.
"""
from __future__ import annotations

import math

import numpy as np

_Z_SERIES = 1e-6          # |z| below this: Stumpff series (the closed forms lose digits)


def stumpff(z):
    """C(z), S(z) for an array z (elliptic z > 0, hyperbolic z < 0)."""
    z = np.asarray(z, float)
    c = np.empty_like(z)
    s = np.empty_like(z)
    pos, neg = z > _Z_SERIES, z < -_Z_SERIES
    mid = ~(pos | neg)
    sz = np.sqrt(z[pos])
    c[pos] = (1.0 - np.cos(sz)) / z[pos]
    s[pos] = (sz - np.sin(sz)) / sz ** 3
    sn = np.sqrt(-z[neg])
    c[neg] = (np.cosh(sn) - 1.0) / -z[neg]
    s[neg] = (np.sinh(sn) - sn) / sn ** 3
    zm = z[mid]
    c[mid] = 0.5 - zm / 24.0 + zm * zm / 720.0
    s[mid] = 1.0 / 6.0 - zm / 120.0 + zm * zm / 5040.0
    return c, s


def period_s(r0, v0, mu: float) -> float:
    """Orbital period of the conic through (r0, v0); inf when it is not an ellipse."""
    r = float(np.linalg.norm(r0))
    alpha = 2.0 / r - float(np.dot(v0, v0)) / mu
    return 2.0 * math.pi / math.sqrt(mu * alpha ** 3) if alpha > 0.0 else math.inf


def propagate(r0, v0, dt_s, mu: float, iterations: int = 80):
    """Positions (N, 3) and velocities (N, 3) at times dt_s (N,) after the state (r0, v0).

    Units are the caller's, consistent with mu (here ft, ft/s, ft^3/s^2). dt_s may be
    negative (backwards in time)."""
    r0 = np.asarray(r0, float)
    v0 = np.asarray(v0, float)
    dt = np.atleast_1d(np.asarray(dt_s, float))
    rn = float(np.linalg.norm(r0))
    sqmu = math.sqrt(mu)
    sigma0 = float(np.dot(r0, v0)) / sqmu
    alpha = 2.0 / rn - float(np.dot(v0, v0)) / mu
    ellipse = alpha > 1e-14 / rn
    sign = np.where(dt < 0.0, -1.0, 1.0)
    t = np.abs(dt)
    # an ellipse repeats: drop whole periods and solve within one, where chi lies in
    # [0, 2 pi / sqrt(alpha)) (chi advances by that much per period); this keeps the bracket
    # finite and the Stumpff arguments small
    if ellipse:
        per = 2.0 * math.pi / math.sqrt(mu * alpha ** 3)
        turns = np.floor(t / per)
        t = t - turns * per
        chi_turn = 2.0 * math.pi / math.sqrt(alpha)
    # backwards in time is forwards with the velocity reversed (sigma0 changes sign)
    sig = sigma0 * sign

    def kepler(chi):
        z = alpha * chi * chi
        c, s = stumpff(z)
        f = sig * chi * chi * c + (1.0 - alpha * rn) * chi ** 3 * s + rn * chi - sqmu * t
        r = sig * chi * (1.0 - z * s) + (1.0 - alpha * rn) * chi * chi * c + rn
        return f, r

    lo = np.zeros_like(t)
    if ellipse:
        hi = np.full_like(t, chi_turn)
    else:                               # grow the bracket until the time is passed
        hi = np.maximum(sqmu * t / rn, 1.0)
        for _ in range(200):
            f_hi, _r = kepler(hi)
            short = f_hi < 0.0
            if not short.any():
                break
            hi = np.where(short, 2.0 * hi, hi)
    chi = np.clip(sqmu * t * max(alpha, 0.0) if ellipse else sqmu * t / rn, lo, hi)
    chi = np.where((chi <= lo) | (chi >= hi), 0.5 * (lo + hi), chi)
    for _ in range(iterations):
        f, r = kepler(chi)
        lo = np.where(f < 0.0, chi, lo)
        hi = np.where(f > 0.0, chi, hi)
        step = chi - f / r
        bad = (step <= lo) | (step >= hi) | ~np.isfinite(step)
        new = np.where(bad, 0.5 * (lo + hi), step)
        done = np.abs(new - chi) <= 1e-13 * np.maximum(np.abs(chi), 1.0)
        chi = new
        if done.all():
            break
    z = alpha * chi * chi
    c, s = stumpff(z)
    f_l = 1.0 - chi * chi / rn * c
    g_l = t - chi ** 3 / sqmu * s
    rv = f_l[:, None] * r0 + (sign * g_l)[:, None] * v0
    r = np.linalg.norm(rv, axis=1)
    fdot = sqmu / (r * rn) * chi * (z * s - 1.0)
    gdot = 1.0 - chi * chi / r * c
    vv = (sign * fdot)[:, None] * r0 + gdot[:, None] * v0
    return rv, vv
