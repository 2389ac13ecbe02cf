"""rerun logging of the boost panel's views: altitude-velocity display, ground track, series.

The caller (instruments.boost_panel) owns the recording and sets the `sim_time` timeline;
these functions only log. Entity paths come from instruments.blueprint (the BOOST_* and AV_ /
GT_ names); the attitude and ADI views are the glider's (instruments.views.log_attitude*),
with a rocket mesh.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import rerun as rr

from instruments import attitude, geo, live_rate, views
from instruments import blueprint as bp
from sim_server.boost import orbital

C_FLOWN = views.C_FLOWN              # inertial speed: the one the orbit cares about
C_FLOWN_REL = (90, 160, 255)
C_CURRENT = views.C_CURRENT
C_PRED = views.C_PRED
C_ORBIT = (0, 230, 120)
C_PERIGEE = (0, 200, 120)
C_CIRCULAR = (150, 150, 150)
C_TARGET = (255, 200, 0)
C_MARKER = (0, 220, 255)
C_AXES = (170, 170, 170)
FT_S_PER_UNIT = 1000.0               # x: 1 unit = 1,000 ft/s, as the glider's h-V display


def _nice_ceil(x: float, step: float) -> float:
    return step * math.ceil(x / step - 1e-9)


@dataclass(frozen=True)
class AVGeometry:
    """Scales and ranges of the altitude-velocity display, from the target orbit: the
    vehicle cuts off above the target perigee altitude (boost01: 866,000 ft against
    564,000), so the altitude axis runs to 1.6 times it (at least 1,000,000 ft and the
    highest altitude flown when that is known); the speed axis covers the speed the
    target orbit needs at perigee."""
    perigee_alt_ft: float            # target a(1 - e) - equatorial radius (perigee_alt_ft's datum)
    perigee_speed_ft_s: float        # sqrt(mu (1 + e) / (a (1 - e)))
    h_top_ft: float
    v_top_ft_s: float
    h_step_ft: float
    ft_per_unit: float

    @classmethod
    def from_scenario(cls, scn, h_max_flown_ft: float | None = None) -> "AVGeometry":
        r_p = scn.a_ft * (1.0 - scn.e)
        h_p = r_p - orbital.A_E
        v_p = math.sqrt(orbital.MU * (1.0 + scn.e) / r_p)
        h_need = max(1.6 * h_p, 1.0e6, 1.05 * (h_max_flown_ft or 0.0))
        h_step = 100_000.0 if h_need <= 1.5e6 else _nice_ceil(h_need / 10.0, 100_000.0)
        h_top = _nice_ceil(h_need, h_step)
        v_top = _nice_ceil(max(30_000.0, 1.08 * v_p), 2_000.0)
        # about as tall as wide (0.85 of the speed span), the shape of the tile it sits in
        ft_per_unit = h_top / (0.85 * v_top / FT_S_PER_UNIT)
        return cls(h_p, v_p, h_top, v_top, h_step, ft_per_unit)

    def xy(self, v_ft_s, h_ft):
        return np.column_stack([np.asarray(v_ft_s, float) / FT_S_PER_UNIT,
                                -np.asarray(h_ft, float) / self.ft_per_unit])

    @property
    def x_range(self):
        return (-3.2, self.v_top_ft_s / FT_S_PER_UNIT + 1.0)

    @property
    def y_range(self):
        return (-self.h_top_ft / self.ft_per_unit - 1.6, 2.8)


def circular_speed_ft_s(h_ft):
    """Circular-orbit speed at altitude h above the equatorial radius (two-body)."""
    return np.sqrt(orbital.MU / (orbital.A_E + np.asarray(h_ft, float)))


# ----- static layers ------------------------------------------------------------------------
def log_static(geom: AVGeometry, lat0_deg: float, lon0_deg: float, site: str,
               with_mesh: bool = True) -> None:
    ui = rr.Radius.ui_points
    x_max, y_min = geom.v_top_ft_s / FT_S_PER_UNIT, -geom.h_top_ft / geom.ft_per_unit
    # guides: target perigee altitude, circular speed, the speed the target needs at perigee
    hp = geom.xy([0.0, geom.v_top_ft_s], [geom.perigee_alt_ft] * 2)
    rr.log(f"{bp.AV_GUIDES}/perigee", rr.LineStrips2D([hp], colors=[C_PERIGEE], radii=ui(1.4)),
           static=True)
    h = np.linspace(0.0, geom.h_top_ft, 60)
    rr.log(f"{bp.AV_GUIDES}/circular", rr.LineStrips2D([geom.xy(circular_speed_ft_s(h), h)],
                                                       colors=[C_CIRCULAR], radii=ui(1.2)),
           static=True)
    tp = geom.xy([geom.perigee_speed_ft_s], [geom.perigee_alt_ft])
    rr.log(f"{bp.AV_GUIDES}/target", rr.Points2D(
        tp, colors=[C_TARGET], radii=ui(7.0),
        labels=[f"target V_p {geom.perigee_speed_ft_s:,.0f}"], show_labels=True), static=True)
    # under the line, between the flown path (crosses at ~15,000 ft/s) and the circular speed
    rr.log(f"{bp.AV_GUIDES}/perigee_label", rr.Points2D(
        [[0.64 * x_max, tp[0, 1] + 0.9]], radii=0.01, colors=[C_PERIGEE],
        labels=[f"perigee {geom.perigee_alt_ft:,.0f} ft"]), static=True)
    # legend in the empty top-left corner (high up at low speed is never flown)
    legend = [("flown, V inertial", C_FLOWN, 1.5), ("flown, V rel", C_FLOWN_REL, 1.2),
              ("circular speed", C_CIRCULAR, 1.2), ("target perigee", C_PERIGEE, 1.4)]
    x0, y0, dy = 1.0, y_min + 2.2, 1.5
    views.log_legend(f"{bp.AV_AXES}/legend",
                     [(text, col, width, x0, y0 + i * dy, 1.6, x0 + 2.0 + 0.21 * len(text))
                      for i, (text, col, width) in enumerate(legend)])
    axes = [np.array([[0.0, 0.0], [x_max, 0.0]]), np.array([[0.0, 0.0], [0.0, y_min]])]
    ticks, tick_pts, tick_txt = [], [], []
    for v in range(0, int(geom.v_top_ft_s) + 1, 2_000):
        x = v / FT_S_PER_UNIT
        ticks.append(np.array([[x, 0.0], [x, 0.5]]))
        if v % 4_000 == 0:
            tick_pts.append([x, 1.4])
            tick_txt.append(f"{v // 1000}k")
    n_h = int(round(geom.h_top_ft / geom.h_step_ft))
    for k in range(n_h + 1):
        hh = k * geom.h_step_ft
        y = -hh / geom.ft_per_unit
        ticks.append(np.array([[0.0, y], [-0.4, y]]))
        tick_pts.append([-1.9, y])
        tick_txt.append(f"{hh / 1000:,.0f}k")
    tick_pts += [[x_max - 2.0, 2.4], [1.6, y_min - 0.9]]
    tick_txt += ["V, ft/s", "h, ft"]
    rr.log(f"{bp.AV_AXES}/lines", rr.LineStrips2D(axes + ticks, colors=[C_AXES], radii=ui(0.8)),
           static=True)
    rr.log(f"{bp.AV_AXES}/labels", rr.Points2D(tick_pts, labels=tick_txt, radii=0.01,
                                               colors=[C_AXES]), static=True)
    # ground track: a whole-world graticule and coastlines (offline there are no tiles; an orbit's track
    # spans every longitude, and the view is zoomed out to show it) and the launch site
    views.log_earth(bp.GT_GRATICULE, bp.GT_COASTLINES, bp.GT_LABELS, lat0_deg, lon0_deg)
    rr.log(bp.GT_SITE, rr.GeoPoints(lat_lon=[[lat0_deg, lon0_deg]], radii=ui(6.0),
                                    colors=[(0, 200, 0)]), static=True)
    # attitude and ADI: the glider's views with a rocket
    views.log_attitude_static(attitude.rocket_mesh() if with_mesh else None)
    # per-tick styles, so each tick logs positions only
    rr.log(bp.AV_CURRENT, rr.Points2D.from_fields(colors=[C_CURRENT, C_FLOWN_REL],
                                                  radii=[ui(6.0), ui(4.0)]), static=True)
    rr.log(bp.AV_FLOWN, rr.LineStrips2D.from_fields(colors=[C_FLOWN], radii=ui(1.8)), static=True)
    rr.log(bp.AV_FLOWN_REL, rr.LineStrips2D.from_fields(colors=[C_FLOWN_REL], radii=ui(1.2)),
           static=True)
    rr.log(bp.AV_MARKERS, rr.Points2D.from_fields(colors=[C_MARKER], radii=ui(5.0),
                                                  show_labels=True), static=True)
    rr.log(bp.GT_CURRENT, rr.GeoPoints.from_fields(colors=[C_CURRENT], radii=ui(7.0)), static=True)
    rr.log(bp.GT_TRACK, rr.GeoLineStrings.from_fields(colors=[C_FLOWN], radii=ui(2.5)),
           static=True)
    views.log_attitude_styles()
    for ent, (_title, items) in bp.BOOST_SERIES.items():
        rr.log(ent, rr.SeriesLines(names=[n for n, _k, _c in items],
                                   colors=[c for _n, _k, c in items]), static=True)
    for ent, items in bp.BOOST_ANGLES.items():
        rr.log(ent, rr.SeriesLines(names=[n for n, _k, _c in items],
                                   colors=[c for _n, _k, c in items]), static=True)


# ----- batched time series -------------------------------------------------------------------
SERIES_ITEMS = list(bp.BOOST_SERIES.items()) + [(e, ("", i)) for e, i in bp.BOOST_ANGLES.items()]
SERIES_FIELDS = sorted({k for _e, (_t, items) in SERIES_ITEMS for _n, k, _c in items})


SERIES_ENTITIES = [(e, [k for _n, k, _c in items]) for e, (_t, items) in SERIES_ITEMS]


def log_series(times_s, columns: dict, deadband=None, final: bool = False) -> int:
    """One send_columns per entity for a batch of states: columns maps field -> array."""
    return live_rate.send_series(SERIES_ENTITIES, times_s, columns, deadband, final)


# ----- per display tick ----------------------------------------------------------------------
def log_display(geom: AVGeometry, s: dict, prev: dict | None, readout: str) -> None:
    """Altitude-velocity point and trails, map point and track, 3-D vehicle, ADI, readout."""
    h = s["alt_ft"]
    p = geom.xy([s["v_inertial_ft_s"], s["v_rel_ft_s"]], [h, h])
    rr.log(bp.AV_CURRENT, rr.Points2D.from_fields(positions=p))
    if prev is not None:
        hq = prev["alt_ft"]
        q = geom.xy([prev["v_inertial_ft_s"], prev["v_rel_ft_s"]], [hq, hq])
        rr.log(bp.AV_FLOWN, rr.LineStrips2D.from_fields(strips=np.stack([q[0], p[0]])[None]))
        rr.log(bp.AV_FLOWN_REL, rr.LineStrips2D.from_fields(strips=np.stack([q[1], p[1]])[None]))
    log_ground_position(s, prev)
    views.log_attitude(s)
    rr.log(bp.READOUT, rr.TextDocument(readout, media_type=rr.MediaType.MARKDOWN))


def log_ground_position(s: dict, prev: dict | None) -> None:
    """The ground track's current point and the segment flown since the previous display
    (none across the date line); shared with a mission's orbit view."""
    lat, lon = s["lat_deg"], s["lon_deg"]
    rr.log(bp.GT_CURRENT, rr.GeoPoints.from_fields(positions=np.array([[lat, lon]])))
    if prev is not None:
        plat, plon = prev["lat_deg"], prev["lon_deg"]
        if abs(lon - plon) < 180.0:
            rr.log(bp.GT_TRACK, rr.GeoLineStrings.from_fields(
                line_strings=np.array([[[plat, plon], [lat, lon]]])))


def log_marker(geom: AVGeometry, s: dict, label: str) -> None:
    """A staging / perigee-radius point on the altitude-velocity display, at the event's time
    (the view shows every marker from the start to the cursor)."""
    rr.log(bp.AV_MARKERS, rr.Points2D.from_fields(
        positions=geom.xy([s["v_inertial_ft_s"]], [s["alt_ft"]]), labels=[label]))


def log_predicted_track(track) -> None:
    """The coast track of the osculating orbit and, when it meets the earth, the impact point
    (cleared when the orbit clears the earth)."""
    ll = np.column_stack([track.lat_deg, track.lon_deg])
    rr.log(bp.GT_PREDICTED, rr.GeoLineStrings(lat_lon=views._split_dateline(ll), colors=[C_PRED],
                                              radii=rr.Radius.ui_points(1.6)))
    if track.impact is not None:
        _t, lat, lon = track.impact
        rr.log(bp.GT_IMPACT, rr.GeoPoints(lat_lon=[[lat, lon]], colors=[C_PRED],
                                          radii=rr.Radius.ui_points(8.0)))
    else:
        rr.log(bp.GT_IMPACT, rr.Clear(recursive=False))


def log_achieved_orbit(track) -> None:
    """One period of the achieved orbit's ground track; the coast prediction is the same
    orbit, so it and any impact point are cleared."""
    ll = np.column_stack([track.lat_deg, track.lon_deg])
    rr.log(bp.GT_ORBIT, rr.GeoLineStrings(lat_lon=views._split_dateline(ll), colors=[C_ORBIT],
                                          radii=rr.Radius.ui_points(2.0)))
    rr.log(bp.GT_PREDICTED, rr.Clear(recursive=False))
    rr.log(bp.GT_IMPACT, rr.Clear(recursive=False))


# ----- events --------------------------------------------------------------------------------
WARN = {"limit_qbar", "limit_heating", "limit_load_factor", "clock_slip", "out_of_fuel",
        "no_attitude_control", "abort"}


def event_text(e: dict) -> str:
    """views.event_text plus the boost's details (staging, perigee radius, orbit)."""
    data = e.get("data") or {}
    kind = e.get("kind", "")
    if kind == "command_applied" and data.get("kind") in ("mode", "abort"):
        # a mode command carries no angle: name the mode, not "set 0 deg"
        what = data.get("mode") or data.get("kind")
        return (f"t {e.get('t_s', 0.0):8.1f} s  {kind}: {data.get('kind')} {what} "
                f"({data.get('origin') or 'scenario'})")
    text = views.event_text(e)
    if kind == "end" and "a_ft" in data:
        text += (f" a {data['a_ft']:,.0f} ft, e {data.get('e', float('nan')):.5f}, "
                 f"i {data.get('i_deg', float('nan')):.4f} deg, |V_go| "
                 f"{data.get('vgo_ft_s', float('nan')):.1f} ft/s")
    if data.get("detail") and kind != "end":
        text += f"{':' if ':' not in text else ';'} {data['detail']}"
    return text


def log_event(e: dict) -> None:
    level = rr.TextLogLevel.WARN if e.get("kind", "") in WARN else rr.TextLogLevel.INFO
    rr.log(bp.EVENTS, rr.TextLog(event_text(e), level=level))
