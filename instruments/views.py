"""rerun logging of every view: static layers, per-tick displays, batched series, predictions.

The caller (instruments.panel) owns the recording and sets the `sim_time` timeline; these
functions only log. Entity paths come from instruments.blueprint.
"""
from __future__ import annotations

import math

import numpy as np
import rerun as rr

from instruments import attitude, geo, live_rate
from instruments import blueprint as bp

C_FLOWN = (230, 170, 0)         # amber: no corridor line is; reads on the light and dark themes
C_CURRENT = (255, 60, 60)
C_PRED = (255, 150, 0)          # maps: orange reads on the tiles and offline alike
C_PRED_HV = (0, 165, 165)       # h-V: teal dots, apart from the red-orange heating line
C_ADMISSIBLE = (125, 195, 135)  # the shaded corridor: a mid green under the lines
C_ADI_LINE = (140, 140, 140)
C_ADI_TEXT = (235, 130, 0)
C_ADI_SKY = (70, 130, 200)      # the ball's sky and ground, as on a real ADI
C_ADI_GROUND = (140, 95, 50)
C_ADI_HORIZON = (240, 240, 240)
C_ADI_POINTER = (255, 200, 0)
ADI_HORIZON_UI, ADI_LINE_UI, ADI_POINTER_UI = 2.5, 1.0, 2.0   # line widths, ui points
CORRIDOR_STYLE = {      # name -> (colour, width)
    "glide_clmax": ((80, 160, 255), 1.6),
    "glide_alpha": ((0, 220, 255), 1.6),
    "glide_clmax_rot": ((80, 160, 255), 0.8),
    "glide_alpha_rot": ((0, 220, 255), 0.8),
    "heating": ((255, 80, 40), 1.6),
    "qbar": ((220, 60, 220), 1.6),
    "load_factor": ((160, 110, 255), 0.8),
    "circular": ((150, 150, 150), 1.2),
    "recovery": ((90, 220, 90), 1.6),
}
HV_TOP_FT = 450_000.0
MESH_SCALE = 1.6          # the vehicle in the 3-D view: ~10 units long on the 16-unit grid
V_ARROW = 8.0             # the relative-velocity arrow, past the nose
# h-V legend rows below the axis title (plot units: 1,000 ft/s across, 12,500 ft down)
HV_LEGEND_X0, HV_LEGEND_DX, HV_LEGEND_Y0, HV_LEGEND_DY = 0.0, 14.5, 4.0, 1.3
HV_SHADE_FT_S, HV_SHADE_FT = 100.0, 2_500.0      # one pixel of the shaded corridor
LIMIT_LINES = ("heating", "qbar", "load_factor")  # the floor of the corridor


def hv_xy(v_ft_s, h_ft):
    return np.column_stack([np.asarray(v_ft_s, float) / bp.HV_FT_S_PER_UNIT,
                            -np.asarray(h_ft, float) / bp.HV_FT_PER_UNIT])


def _runs(xy):
    """Split a polyline at NaNs into pieces of >= 2 points."""
    ok = ~np.isnan(xy).any(axis=1)
    pieces, cur = [], []
    for p, good in zip(xy, ok):
        if good:
            cur.append(p)
        elif cur:
            pieces.append(np.array(cur))
            cur = []
    if cur:
        pieces.append(np.array(cur))
    return [p for p in pieces if len(p) >= 2]


# ----- static layers ------------------------------------------------------------------------
def log_static(corridor, lat0_deg: float, lon0_deg: float, with_mesh: bool = True) -> None:
    """with_mesh False: no static vehicle mesh (a mission logs each phase's at its time)."""
    # h-V: corridor lines (clipped to the plot), axes with ticks
    legend = []
    for name, (v, h) in corridor.lines.items():
        h = np.where(h <= HV_TOP_FT, h, np.nan)
        pieces = _runs(hv_xy(v, h))
        if not pieces:
            continue
        col, width = CORRIDOR_STYLE.get(name, ((200, 200, 200), 1.0))
        rr.log(f"{bp.HV_CORRIDOR}/{name}",
               rr.LineStrips2D(pieces, colors=[col], radii=rr.Radius.ui_points(width)), static=True)
        legend.append((corridor.labels[name], col, width))
    log_admissible(corridor)
    legend.append(("admissible corridor", C_ADMISSIBLE, 4.0))
    legend += [("flown", C_FLOWN, 2.5), ("predicted (dots)", C_PRED_HV, 2.0)]
    # the legend below the velocity axis, two columns (inside the plot it hid the upper left)
    rows = []
    for i, (text, col, width) in enumerate(legend):
        text = text.replace(", rotating (E, equator)", ", rotating")
        x, y = HV_LEGEND_X0 + (i % 2) * HV_LEGEND_DX, HV_LEGEND_Y0 + (i // 2) * HV_LEGEND_DY
        rows.append((text, col, width, x, y, 1.2, x + 1.5 + 0.2 * len(text)))
    log_legend(f"{bp.HV_AXES}/legend", rows)
    x_max, y_min = 28.0, -HV_TOP_FT / bp.HV_FT_PER_UNIT
    axes = [np.array([[0.0, 0.0], [x_max, 0.0]]), np.array([[0.0, 0.0], [0.0, y_min]])]
    ticks, tick_pts, tick_txt = [], [], []
    for v in range(0, 28_001, 2_000):
        x = v / bp.HV_FT_S_PER_UNIT
        ticks.append(np.array([[x, 0.0], [x, 0.5]]))
        if v % 4_000 == 0:
            tick_pts.append([x, 1.2])
            tick_txt.append(f"{v // 1000}k")
    for h in range(0, int(HV_TOP_FT) + 1, 50_000):
        y = -h / bp.HV_FT_PER_UNIT
        ticks.append(np.array([[0.0, y], [-0.4, y]]))
        tick_pts.append([-1.6, y])
        tick_txt.append(f"{h // 1000}k")
    tick_pts += [[x_max / 2.0, 2.4], [5.0, y_min - 1.3]]
    tick_txt += ["relative velocity V, ft/s", "altitude h, ft"]
    rr.log(f"{bp.HV_AXES}/lines", rr.LineStrips2D(axes + ticks, colors=[(170, 170, 170)],
                                                   radii=rr.Radius.ui_points(0.8)), static=True)
    rr.log(f"{bp.HV_AXES}/labels", rr.Points2D(tick_pts, labels=tick_txt, radii=0.01,
                                               colors=[(170, 170, 170)]), static=True)
    # map: the start point (the earth, clipped to the map's frame, comes with each new frame:
    # instruments.map_frame)
    rr.log(bp.MAP_START, rr.GeoPoints(lat_lon=[[lat0_deg, lon0_deg]],
                                      radii=rr.Radius.ui_points(5.0), colors=[(0, 200, 0)]),
           static=True)
    log_attitude_static(attitude.glider_mesh() if with_mesh else None)
    log_display_styles()
    # series styles
    for ent, (_title, items) in bp.SERIES.items():
        rr.log(ent, rr.SeriesLines(names=[n for n, _k, _c in items],
                                   colors=[c for _n, _k, c in items]), static=True)
    for ent, items in bp.ANGLES.items():
        rr.log(ent, rr.SeriesLines(names=[n for n, _k, _c in items],
                                   colors=[c for _n, _k, c in items]), static=True)


def log_legend(entity: str, rows) -> None:
    """A plot's legend as two static entities, ENTITY/lines and ENTITY/text: rows are (text,
    colour, line width in ui points, x, y, line length, x of the text's centre; labels are drawn
    centred on their point). Two entities, not two per row: each entity is a chunk of its own,
    and a web viewer on a software rasterizer takes in only a few chunks per drawn frame
    (docs/panel.md, "Watching live in a browser")."""
    ui = rr.Radius.ui_points
    strips = [[[x, y], [x + n, y]] for _t, _c, _w, x, y, n, _x in rows]
    rr.log(f"{entity}/lines", rr.LineStrips2D(strips, colors=[c for _t, c, *_r in rows],
                                              radii=[ui(w) for _t, _c, w, *_r in rows]),
           static=True)
    rr.log(f"{entity}/text", rr.Points2D([[xt, y] for *_r, y, _n, xt in rows],
                                         labels=[t for t, *_r in rows], radii=0.01,
                                         colors=[c for _t, c, *_r in rows], show_labels=True),
           static=True)


def admissible_mask(corridor):
    """Boolean image (rows from the top of the plot down, columns from V = 0) of the
    admissible corridor: above every limit line (heating, q, load factor) and below the
    recovery ceiling, where the ceiling exists (below circular speed)."""
    ncol = int(round(28_000.0 / HV_SHADE_FT_S))
    nrow = int(round(HV_TOP_FT / HV_SHADE_FT))
    v = (np.arange(ncol) + 0.5) * HV_SHADE_FT_S
    h = HV_TOP_FT - (np.arange(nrow) + 0.5) * HV_SHADE_FT
    floor = np.zeros(ncol)
    for name in LIMIT_LINES:
        if name in corridor.lines:
            lv, lh = (np.asarray(a, float) for a in corridor.lines[name])
            ok = ~np.isnan(lh)
            floor = np.maximum(floor, np.interp(v, lv[ok], lh[ok], left=np.nan, right=np.nan))
    if "recovery" in corridor.lines:
        rv, rh = (np.asarray(a, float) for a in corridor.lines["recovery"])
        ok = ~np.isnan(rh)
        ceiling = np.interp(v, rv[ok], rh[ok], left=np.nan, right=np.nan)
    else:
        ceiling = np.full(ncol, np.nan)
    with np.errstate(invalid="ignore"):
        return (h[:, None] > floor[None, :]) & (h[:, None] < ceiling[None, :])


def log_admissible(corridor) -> None:
    """The admissible corridor shaded: a vertical band per column of the mask (scene-unit
    widths, so the bands tile), drawn under the corridor lines. (An RGBA image's transparent
    pixels showed black in the web viewer.)"""
    mask = admissible_mask(corridor)
    nrow = mask.shape[0]
    strips = []
    for j in range(mask.shape[1]):
        rows = np.flatnonzero(mask[:, j])
        if rows.size:
            x = (j + 0.5) * HV_SHADE_FT_S / bp.HV_FT_S_PER_UNIT
            h_top = HV_TOP_FT - rows[0] * HV_SHADE_FT
            h_bot = HV_TOP_FT - (rows[-1] + 1) * HV_SHADE_FT
            strips.append(hv_xy([x * bp.HV_FT_S_PER_UNIT] * 2, [h_top, h_bot]))
    assert nrow > 0
    if strips:
        rr.log(bp.HV_ADMISSIBLE, rr.LineStrips2D(
            strips, colors=[C_ADMISSIBLE], radii=HV_SHADE_FT_S / bp.HV_FT_S_PER_UNIT,
            draw_order=-20.0), static=True)


def log_earth(graticule: str, coast: str, labels: str, lat0_deg: float, lon0_deg: float) -> None:
    """What a map shows without tiles (offline): the 10-degree graticule, the coastlines
    (geo.coastlines) and the degrees of the lines near the start (lat along the start's
    meridian, lon along its parallel). Online the tiles lie under them."""
    ui = rr.Radius.ui_points
    rr.log(graticule, rr.GeoLineStrings(lat_lon=geo.graticule(), radii=ui(0.6),
                                        colors=[(110, 110, 110)]), static=True)
    coastlines = [p for line in geo.coastlines() for p in _split_dateline(line)]
    rr.log(coast, rr.GeoLineStrings(lat_lon=coastlines, radii=ui(1.0), colors=[(70, 160, 220)]),
           static=True)
    rr.log(labels, rr.GeoLineStrings(lat_lon=geo.degree_labels(lat0_deg, lon0_deg),
                                     radii=ui(0.9), colors=[(190, 190, 190)]), static=True)


def log_vehicle_mesh(mesh, static: bool = True) -> None:
    """The vehicle's mesh (vertices, triangles, colours) in body axes; a mission logs it on
    the timeline at each core's first phase (static data would hide the other vehicle)."""
    v, tri, col = mesh
    rr.log(bp.ATT_MESH, rr.Mesh3D(vertex_positions=np.asarray(v, float) * MESH_SCALE,
                                  triangle_indices=tri, vertex_colors=col), static=static)


def log_attitude_static(mesh) -> None:
    """The 3-D attitude view's world (NED, horizon grid, north / east arrows, the vehicle's
    mesh (vertices, triangles, colours) in body axes) and the ADI's fixed frame; shared by
    the glider and the boost panels."""
    rr.log(bp.ATT, rr.ViewCoordinates.RIGHT_HAND_Z_DOWN, static=True)
    rr.log(bp.ATT_HORIZON, rr.LineStrips3D(attitude.horizon_grid(), colors=[(90, 120, 90)],
                                           radii=0.02), static=True)
    # the compass in a corner of the grid, so its labels clear the vehicle and "V rel"
    rr.log(bp.ATT_NORTH, rr.Arrows3D(origins=[[-7.0, -7.0, 0.0]] * 2,
                                     vectors=[[3.5, 0, 0], [0, 3.5, 0]], colors=[(255, 200, 0),
                                     (0, 170, 255)], labels=["N", "E"], radii=0.06), static=True)
    if mesh is not None:
        log_vehicle_mesh(mesh)
    # ADI frame
    ring, ticks, aircraft, tape = attitude.adi_frame()
    # mid greys and amber text: readable on the viewer's light and dark themes alike
    rr.log(f"{bp.ADI_FRAME}/ring", rr.LineStrips2D([ring], colors=[C_ADI_LINE],
                                                   radii=rr.Radius.ui_points(1.5)), static=True)
    rr.log(f"{bp.ADI_FRAME}/ticks", rr.LineStrips2D(ticks, colors=[C_ADI_LINE],
                                                    radii=rr.Radius.ui_points(1.5)), static=True)
    rr.log(f"{bp.ADI_FRAME}/aircraft", rr.LineStrips2D(aircraft, colors=[(255, 200, 0)],
                                                       radii=rr.Radius.ui_points(2.5)), static=True)
    rr.log(f"{bp.ADI_FRAME}/tape", rr.LineStrips2D(tape, colors=[C_ADI_LINE],
                                                   radii=rr.Radius.ui_points(1.0)), static=True)


# ----- batched time series -------------------------------------------------------------------
SERIES_ENTITIES = [(e, [k for _n, k, _c in items]) for e, (_t, items) in bp.SERIES.items()] + \
    [(e, [k for _n, k, _c in items]) for e, items in bp.ANGLES.items()]


def log_series(times_s, columns: dict, deadband=None, final: bool = False) -> int:
    """One send_columns per entity for a batch of states: columns maps state field -> array;
    live, through a live_rate.Deadband."""
    return live_rate.send_series(SERIES_ENTITIES, times_s, columns, deadband, final)


# ----- per display tick ----------------------------------------------------------------------
def log_display_styles() -> None:
    """Colours and sizes of the per-tick entities, logged once as static components, so each
    tick logs positions only (rerun combines the static and the timed components)."""
    ui = rr.Radius.ui_points
    rr.log(bp.HV_CURRENT, rr.Points2D.from_fields(colors=[C_CURRENT], radii=ui(6.0)), static=True)
    rr.log(bp.HV_FLOWN, rr.LineStrips2D.from_fields(colors=[C_FLOWN], radii=ui(2.5)), static=True)
    rr.log(bp.MAP_CURRENT, rr.GeoPoints.from_fields(colors=[C_CURRENT], radii=ui(7.0)), static=True)
    rr.log(bp.MAP_TRACK, rr.GeoLineStrings.from_fields(colors=[C_FLOWN], radii=ui(2.0)), static=True)
    log_attitude_styles()


def log_attitude_styles() -> None:
    """Static colours and sizes of the 3-D velocity arrow and the ADI's moving parts (the ADI's
    lines carry a colour and width per strip: their parts share one entity)."""
    rr.log(bp.ATT_VELOCITY, rr.Arrows3D.from_fields(colors=[(255, 120, 0)], labels=["V rel"],
                                                    radii=0.05), static=True)
    fill_r = 0.5 * attitude.FILL_STEP + 0.3          # scene units: the chords overlap a little
    rr.log(bp.ADI_BALL, rr.LineStrips2D.from_fields(radii=fill_r, draw_order=-20.0), static=True)
    rr.log(bp.ADI_LABELS, rr.Points2D.from_fields(colors=[C_ADI_TEXT], radii=0.01), static=True)


_READOUT_XY = np.array([[-65.0, 125.0], [55.0, 125.0], [-65.0, 142.0], [55.0, 142.0]])


def _no_nan(seg):
    return seg[~np.isnan(seg).any(axis=(1, 2))]


def log_display(s: dict, prev: dict | None, readout: str, unchanged=None) -> None:
    """The heavy views for one state frame: h-V point and trail, map point and track, 3-D
    vehicle, ADI, readout (`unchanged`: see log_attitude)."""
    p = hv_xy([s["v_rel_ft_s"]], [s["alt_ft"]])
    rr.log(bp.HV_CURRENT, rr.Points2D.from_fields(positions=p))
    lat, lon = s["lat_deg"], s["lon_deg"]
    rr.log(bp.MAP_CURRENT, rr.GeoPoints.from_fields(positions=np.array([[lat, lon]])))
    if prev is not None:
        q = hv_xy([prev["v_rel_ft_s"]], [prev["alt_ft"]])
        rr.log(bp.HV_FLOWN, rr.LineStrips2D.from_fields(strips=np.vstack([q, p])[None]))
        plat, plon = prev["lat_deg"], prev["lon_deg"]
        if abs(lon - plon) < 180.0:
            rr.log(bp.MAP_TRACK, rr.GeoLineStrings.from_fields(
                line_strings=np.array([[[plat, plon], [lat, lon]]])))
    log_attitude(s, unchanged)
    rr.log(bp.READOUT, rr.TextDocument(readout, media_type=rr.MediaType.MARKDOWN))


# display units (the instrument's radius is 100, drawn a few hundred pixels wide): an ADI part
# whose geometry moved less than this is not logged again live (see Unchanged)
ADI_SAME_UNITS = 0.05


def _same(a, b, tol: float) -> bool:
    if isinstance(a, list) or isinstance(b, list):
        return a == b
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        return False
    na, nb = np.isnan(a), np.isnan(b)
    return bool(np.array_equal(na, nb) and (np.abs(a[~na] - b[~na]) <= tol).all())


class Unchanged:
    """Live, the ADI parts whose new geometry (and labels) is within `tol` display units of
    what was last logged are not logged again: the viewer shows an entity's latest value, so
    the picture is the same to well under a pixel, and a steady flight (held pitch, bank and
    heading) no longer costs nine rerun calls a display tick. From a session every display
    tick logs every part (a recording scrubbed frame by frame). `clear()` when sim time goes
    back (a reset), so the new timeline gets its own values."""

    def __init__(self, tol: float = ADI_SAME_UNITS):
        self.tol = tol
        self.last: dict = {}

    def clear(self) -> None:
        self.last.clear()

    def due(self, entity: str, *parts) -> bool:
        prev = self.last.get(entity)
        if prev is not None and all(_same(a, b, self.tol) for a, b in zip(prev, parts)):
            return False
        self.last[entity] = parts
        return True


def log_attitude(s: dict, unchanged: Unchanged | None = None) -> None:
    """The 3-D vehicle, its relative-velocity arrow and the ADI for one state frame (any
    vehicle whose frames carry quat_body_from_ned, v_north/east/down_ft_s, the Euler angles
    and alpha_deg). With `unchanged` (live), ADI parts that did not move are not logged."""
    q_xyzw = attitude.ned_from_body_xyzw(s["quat_body_from_ned"])
    rr.log(bp.ATT_VEHICLE, rr.Transform3D(rotation=rr.Quaternion(xyzw=q_xyzw)))
    vn, ve, vd = s["v_north_ft_s"], s["v_east_ft_s"], s["v_down_ft_s"]
    vm = math.sqrt(vn * vn + ve * ve + vd * vd) or 1.0
    rr.log(bp.ATT_VELOCITY, rr.Arrows3D.from_fields(
        vectors=np.array([[V_ARROW * vn / vm, V_ARROW * ve / vm, V_ARROW * vd / vm]])))
    bank, hdg = attitude.adi_bank_heading(s["pitch_deg"], s["roll_deg"], s["heading_deg"])
    d = attitude.adi_dynamic(s["pitch_deg"], bank, hdg)
    due = (lambda *_a: True) if unchanged is None else unchanged.due
    sky, ground = d["sky"], d["ground"]
    if due(bp.ADI_BALL, sky, ground):
        rr.log(bp.ADI_BALL, rr.LineStrips2D.from_fields(
            strips=list(sky) + list(ground),
            colors=[C_ADI_SKY] * len(sky) + [C_ADI_GROUND] * len(ground)))
    parts = [(_no_nan(d["horizon"]), C_ADI_HORIZON, ADI_HORIZON_UI),
             (_no_nan(d["ladder"]), C_ADI_LINE, ADI_LINE_UI),
             (d["bank_pointer"][None], C_ADI_POINTER, ADI_POINTER_UI),
             (d["tape_ticks"], C_ADI_LINE, ADI_LINE_UI)]
    if due(bp.ADI_LINES, *(p for p, _c, _r in parts)):
        ui = rr.Radius.ui_points
        rr.log(bp.ADI_LINES, rr.LineStrips2D.from_fields(
            strips=[seg for p, _c, _r in parts for seg in p],
            colors=[c for p, c, _r in parts for _seg in p],
            radii=[ui(r) for p, _c, r in parts for _seg in p]))
    labels = [f"pitch {s['pitch_deg']:+.1f}", f"bank {bank:+.1f}", f"alpha {s['alpha_deg']:.1f}",
              f"hdg {hdg:05.1f}"]
    (lad_pts, lad_txt), (tape_pts, tape_txt) = d["ladder_labels"], d["tape_labels"]
    txt = list(lad_txt) + list(tape_txt) + labels
    pts = np.vstack([np.reshape(lad_pts, (-1, 2)), np.reshape(tape_pts, (-1, 2)), _READOUT_XY])
    if due(bp.ADI_LABELS, pts, txt):
        rr.log(bp.ADI_LABELS, rr.Points2D.from_fields(positions=pts, labels=txt))


# ----- predictions ---------------------------------------------------------------------------
def log_prediction(fp) -> None:
    """The predicted path (h-V and map), the landing point, the footprint and its
    maximum-cross-range points."""
    nom = fp.nominal
    if nom is not None:
        _t, h, v, lat, lon = (a[_every_nth(len(a))] for a in nom.track(0))
        rr.log(bp.HV_PREDICTED, rr.Points2D(hv_xy(v, h), colors=[C_PRED_HV],
                                            radii=rr.Radius.ui_points(2.0)))
        ll = np.column_stack([np.degrees(lat), np.degrees(lon)])
        rr.log(bp.MAP_PREDICTED_TRACK, rr.GeoLineStrings(lat_lon=_split_dateline(ll),
                                                         colors=[C_PRED],
                                                         radii=rr.Radius.ui_points(1.5)))
        rr.log(bp.MAP_LANDING, rr.GeoPoints(lat_lon=[[ll[-1, 0], ll[-1, 1]]], colors=[C_PRED],
                                            radii=rr.Radius.ui_points(8.0)))
    hull = np.column_stack([fp.hull_lat_deg, fp.hull_lon_deg])
    rr.log(bp.MAP_FOOTPRINT, rr.GeoLineStrings(lat_lon=_split_dateline(hull),
                                               colors=[(0, 230, 120)],
                                               radii=rr.Radius.ui_points(2.0)))
    ends = np.column_stack([fp.end_lat_deg, fp.end_lon_deg])
    ok = ~np.isnan(ends).any(axis=1)
    cols = np.where(fp.admissible[ok, None], np.array([[0, 230, 120]]), np.array([[130, 130, 130]]))
    rr.log(bp.MAP_FOOTPRINT_POINTS, rr.GeoPoints(lat_lon=ends[ok], colors=cols.astype(np.uint8),
                                                 radii=rr.Radius.ui_points(3.0)))
    mx = ends[[fp.max_left, fp.max_right]]
    rr.log(bp.MAP_MAX_CROSS_RANGE, rr.GeoPoints(lat_lon=mx, colors=[(255, 0, 255)],
                                                radii=rr.Radius.ui_points(6.0)))


def prediction_map_points(fp) -> np.ndarray:
    """[lat, lon] degrees of everything log_prediction draws on the map (the predicted track
    and landing, the envelope's hull and end points): what the map's frame must hold."""
    parts = [np.column_stack([fp.hull_lat_deg, fp.hull_lon_deg]),
             np.column_stack([fp.end_lat_deg, fp.end_lon_deg])]
    if fp.nominal is not None:
        _t, _h, _v, lat, lon = fp.nominal.track(0)
        parts.append(np.degrees(np.column_stack([lat, lon])))
    return np.vstack(parts)


PREDICTED_POINTS = 150     # a drawn predicted path: enough for a smooth line at panel size


def _every_nth(n: int, most: int = PREDICTED_POINTS):
    """Indices of at most about `most` of n points, evenly spaced, first and last included
    (the predictor's 5 s steps give ~600 points a path; each refresh would log them all)."""
    step = max(1, math.ceil(n / most))
    idx = np.arange(0, n, step)
    return idx if n == 0 or idx[-1] == n - 1 else np.append(idx, n - 1)


def _split_dateline(ll):
    """Pieces of a lat/lon polyline that do not jump across the 180 deg meridian."""
    ll = np.asarray(ll, float)
    ll = ll[~np.isnan(ll).any(axis=1)]
    if len(ll) < 2:
        return [ll] if len(ll) else []
    cut = np.where(np.abs(np.diff(ll[:, 1])) > 180.0)[0]
    return [p for p in np.split(ll, cut + 1) if len(p) >= 2]


# ----- events --------------------------------------------------------------------------------
_WARN = {"limit_heating", "limit_qbar", "limit_load_factor", "clock_slip", "mach_floor", "abort"}


def event_text(e: dict) -> str:
    kind = e.get("kind", "?")
    data = e.get("data") or {}
    t = e.get("t_s", 0.0)
    bits = []
    if kind in ("first_altitude_minimum", "first_altitude_maximum"):
        bits.append(f"h {data.get('alt_ft', float('nan')):,.0f} ft, V {data.get('v_rel_ft_s', float('nan')):,.0f} ft/s")
    elif kind == "command_applied":
        what = (f"mode {data.get('mode')}" if data.get("kind") == "mode" else "abort"
                if data.get("kind") == "abort" else
                f"{data.get('kind')} {data.get('op')} {data.get('value_deg', 0.0):g} deg")
        bits.append(f"{what} ({data.get('origin') or 'scenario'})")
    elif kind.startswith("limit_"):
        bits.append("above" if data.get("above") else "back below")
    elif kind == "end":
        bits.append(str(data.get("reason", "")))
    return f"t {t:8.1f} s  {kind}" + (f": {'; '.join(bits)}" if bits else "")


class ClockSlips:
    """Clock slips (the server's sim time slipping against the wall clock) summarised in the
    readout rather than listed with the events: on a loaded machine they come by the hundred
    and hid the flight events."""

    def __init__(self):
        self.count = 0
        self.worst_s = 0.0

    def note(self, e: dict) -> bool:
        """True (and counted) for a clock_slip event."""
        if e.get("kind") != "clock_slip":
            return False
        data = e.get("data") or {}
        self.count = max(self.count + 1, int(data.get("slips") or 0))
        late = data.get("lateness_s")
        if isinstance(late, (int, float)) and math.isfinite(late):
            self.worst_s = max(self.worst_s, float(late))
        return True

    def summary(self) -> str | None:
        if not self.count:
            return None
        return (f"**clock** {self.count:,} slip{'s' if self.count != 1 else ''}, worst "
                f"{self.worst_s:.2f} s late: this machine cannot keep the speed; lower it "
                f"(`--speed`) or close other programs")


def log_event(e: dict) -> None:
    kind = e.get("kind", "")
    level = rr.TextLogLevel.WARN if kind in _WARN else rr.TextLogLevel.INFO
    rr.log(bp.EVENTS, rr.TextLog(event_text(e), level=level))
