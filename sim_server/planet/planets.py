"""The planets a vehicle can fly on, by name: one home for the numbers both cores use.

A `Planet` is the reference surface (equatorial radius and flattening), the gravitational
parameter and zonal harmonics, the rotation rate and the atmosphere, all read at the altitude
above that surface (geodetic when the surface is an ellipsoid). docs/model/planet.md describes
them.

- ``navtradevcen_1962``: the 801A glider's own spherical earth (R0 20,860,000 ft, inverse-square
  gravity with g0 = 32.17 ft/s^2 at R0, Omega 7.292e-5 rad/s, the report's density fit;
  docs/model/reentry.md 3.1). The report's scenarios fly on it.
- ``martinsen_1968``: Martinsen's oblate earth (a_e 20,925,722 ft, J2-J6, the 1962 standard
  atmosphere held at 180.65 K; docs/model/boost.md 2 and 3). His tables fly on it.
- ``wgs84_j2``: the modern planet for a whole mission: the WGS-84 ellipsoid, GM and rotation
  rate (NIMA TR8350.2, docs/model/planet.md 2), its J2, and the 1976 standard atmosphere extended
  above 86 km (sim_server/planet/us76.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from sim_server.planet import wgs84
from sim_server.planet import zonal_gravity as zg

SPHERE_1962_RADIUS_FT = 20_860_000.0      # R0 (docs/model/reentry.md 3.1)
SPHERE_1962_G0_FT_S2 = 32.17              # g at R0
SPHERE_1962_OMEGA_RAD_S = 7.292e-5        # App. D value (docs/model/reentry.md 13.4.3)
MARTINSEN_OMEGA_RAD_S = 7.2921151e-5      # docs/model/boost.md 1 ([P]: the thesis prints none)


@dataclass(frozen=True)
class Planet:
    name: str
    a_ft: float                    # equatorial radius of the reference surface
    flattening: float              # 0: a sphere of radius a_ft (geocentric latitude)
    mu_ft3_s2: float
    omega_rad_s: float
    atmosphere: str                # a name of sim_server.scenario.model.ATMOSPHERES
    j2: float = 0.0                # zonal harmonics (sim_server.planet.zonal_gravity's sign)
    j3: float = 0.0
    j4: float = 0.0
    j5: float = 0.0
    j6: float = 0.0
    ellipsoid: bool = False        # the ellipsoid's equations (geodetic latitude and altitude)
    j_ref_ft: float | None = None  # the harmonics' reference radius; None: a_ft

    @property
    def j_radius_ft(self) -> float:
        return self.a_ft if self.j_ref_ft is None else self.j_ref_ft

    def local_radii_ft(self, lat_rad: float) -> tuple[float, float]:
        """(N, M) of the reference surface at latitude lat_rad: the radii of curvature of the
        prime vertical (east-west) and of the meridian (north-south), the feet per radian of a
        short east and north arc there (docs/model/planet.md 2); a sphere's are both a_ft."""
        if self.flattening == 0.0:
            return self.a_ft, self.a_ft
        e2 = self.flattening * (2.0 - self.flattening)
        w = 1.0 - e2 * math.sin(lat_rad) ** 2
        return self.a_ft / math.sqrt(w), self.a_ft * (1.0 - e2) / (w * math.sqrt(w))

    @property
    def zonal(self) -> tuple[float, float, float, float, float]:
        return (self.j2, self.j3, self.j4, self.j5, self.j6)


NAVTRADEVCEN_1962 = Planet(
    "navtradevcen_1962", SPHERE_1962_RADIUS_FT, 0.0,
    SPHERE_1962_G0_FT_S2 * SPHERE_1962_RADIUS_FT * SPHERE_1962_RADIUS_FT,
    SPHERE_1962_OMEGA_RAD_S, "navtradevcen_1962")

MARTINSEN_1968 = Planet(
    "martinsen_1968", zg.MARTINSEN_A_FT, zg.MARTINSEN_F, zg.MARTINSEN_MU_FT3_S2,
    MARTINSEN_OMEGA_RAD_S, "ussa62_isothermal_180k", zg.KOZAI1964_J2, zg.KOZAI1964_J3,
    zg.KOZAI1964_J4, zg.KOZAI1964_J5, zg.KOZAI1964_J6, ellipsoid=True)

WGS84_J2 = Planet(
    "wgs84_j2", wgs84.A_FT, wgs84.F, wgs84.MU_FT3_S2, wgs84.OMEGA_RAD_S, "us76", wgs84.J2,
    ellipsoid=True)

PLANETS = {p.name: p for p in (NAVTRADEVCEN_1962, MARTINSEN_1968, WGS84_J2)}
GLIDER_PLANETS = ("navtradevcen_1962", "wgs84_j2")     # `[model] planet` of a re-entry scenario
BOOST_PLANETS = ("martinsen_1968", "wgs84_j2")         # `[model] planet` of a boost scenario
