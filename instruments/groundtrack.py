"""The boost's predicted ground track: the osculating two-body orbit over the rotating earth.

From the inertial state of a frame (pos_eci_ft, vel_eci_ft_s; ECI with Greenwich on +x at
t = 0, as sim_server.boost.simulation) the conic is propagated (instruments.conic) for about
one orbital period, or until it meets the earth ellipsoid, and turned into earth-fixed
geodetic latitude / longitude with the earth's rotation. Latitude and altitude use the
simulation's own formulas (sim_server.boost.simulation.outputs, dynamics), so the predicted
track starts exactly at the reported position.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from instruments import conic
from sim_server.boost import orbital

SAMPLES = 721                 # points of a drawn track
MAX_SPAN_S = 6.0 * 3600.0     # longest prediction (near-escape or hyperbolic conics)
_B_E = orbital.A_E * (1.0 - orbital.F_E)
_E2 = orbital.F_E * (2.0 - orbital.F_E)


def earth_fixed(r_eci_ft, t_s):
    """(lat_deg geodetic, lon_deg in [-180, 180), alt_ft) of inertial positions (N, 3) at
    sim times t_s (N,)."""
    r = np.asarray(r_eci_ft, float)
    x, y, z = r[:, 0], r[:, 1], r[:, 2]
    rxy = np.hypot(x, y)
    lat_gc_rad = np.arctan2(z, rxy)
    lat_deg = np.degrees(np.arctan(np.tan(lat_gc_rad) / (1.0 - orbital.F_E) ** 2))
    lon_rad = np.arctan2(y, x) - orbital.OMEGA_E * np.asarray(t_s, float)
    lon_deg = np.degrees((lon_rad + math.pi) % (2.0 * math.pi) - math.pi)
    rn = np.linalg.norm(r, axis=1)
    # height above the ellipsoid along the geocentric radius (the boost's alt_ft)
    alt_ft = rn - _B_E / np.sqrt(1.0 - _E2 * (rxy / rn) ** 2)
    return lat_deg, lon_deg, alt_ft


@dataclass
class Track:
    t_s: np.ndarray              # sim times of the points
    lat_deg: np.ndarray
    lon_deg: np.ndarray
    alt_ft: np.ndarray
    period_s: float              # inf when the conic is not an ellipse
    impact: tuple | None         # (t_s, lat_deg, lon_deg) where the conic meets the earth


def _alt_at(pos, vel, t0_s, dt_s):
    r, _v = conic.propagate(pos, vel, dt_s, orbital.MU)
    return earth_fixed(r, t0_s + np.asarray(dt_s, float))[2]


def predict(pos_eci_ft, vel_eci_ft_s, t_s: float, *, span_s: float | None = None,
            samples: int = SAMPLES) -> Track:
    """The coast track from the state at sim time t_s: one period (or span_s), cut at impact."""
    pos = np.asarray(pos_eci_ft, float)
    vel = np.asarray(vel_eci_ft_s, float)
    per = conic.period_s(pos, vel, orbital.MU)
    span = span_s if span_s is not None else min(per, MAX_SPAN_S)
    dt = np.linspace(0.0, span, samples)
    h = _alt_at(pos, vel, t_s, dt)
    # the first downward crossing of the surface; the start may sit a hair below it (the pad)
    h[0] = max(h[0], 0.0)
    down = np.nonzero((h[1:] < 0.0) & (h[:-1] >= 0.0))[0]
    impact = None
    if len(down):
        lo, hi = float(dt[down[0]]), float(dt[down[0] + 1])
        # narrow the bracket h(lo) >= 0 > h(hi) on finer grids (vectorised, unlike a bisection
        # of single points): three rounds of 32 divide a 12 s step to ~0.4 ms
        for _ in range(3):
            sub = np.linspace(lo, hi, 33)
            hs = _alt_at(pos, vel, t_s, sub)
            k = int(np.nonzero(hs[1:] < 0.0)[0][0]) if (hs[1:] < 0.0).any() else 31
            lo, hi = float(sub[k]), float(sub[k + 1])
        t_hit = 0.5 * (lo + hi)
        dt = np.linspace(0.0, t_hit, samples)        # redraw the arc finely up to the impact
    r, _v = conic.propagate(pos, vel, dt, orbital.MU)
    lat, lon, alt = earth_fixed(r, t_s + dt)
    if len(down):
        impact = (float(t_s + dt[-1]), float(lat[-1]), float(lon[-1]))
    return Track(t_s + dt, lat, lon, alt, per, impact)
