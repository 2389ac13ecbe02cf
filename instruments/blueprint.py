"""Entity paths of every view and the blueprint that lays the views out.

One place names what is logged where, so the logging code, the blueprint and the tests agree.
"""
from __future__ import annotations

import rerun.blueprint as rrb

TIMELINE = "sim_time"
APP_ID = "udoftt_panel"

# h-V display (Spatial2D: x = V/1000 ft/s, y = -h/HV_FT_PER_UNIT, since 2-D views point y down)
HV = "hv"
HV_CORRIDOR = "hv/corridor"          # + "/<line name>", static
HV_AXES = "hv/axes"                  # static
HV_FLOWN = "hv/flown"                # one segment per display tick; shown from the start on
HV_CURRENT = "hv/current"
HV_PREDICTED = "hv/predicted"
HV_ADMISSIBLE = "hv/admissible"      # static: the shaded corridor (an image)
HV_FT_S_PER_UNIT = 1000.0
HV_FT_PER_UNIT = 25_000.0            # the plot about as high as wide

# range display (map view, lat/lon)
MAP = "map"
MAP_GRATICULE = "map/graticule"      # static
MAP_COASTLINES = "map/coastlines"    # static: Natural Earth 1:110m (instruments/data)
MAP_LABELS = "map/labels"            # static: degrees of the graticule near the start
MAP_START = "map/start"              # static
MAP_TRACK = "map/track"              # one segment per display tick; shown from the start on
MAP_CURRENT = "map/current"
MAP_PREDICTED_TRACK = "map/predicted_track"
MAP_LANDING = "map/landing"
MAP_FOOTPRINT = "map/footprint"
MAP_FOOTPRINT_POINTS = "map/footprint_points"
MAP_MAX_CROSS_RANGE = "map/max_cross_range"

# attitude: 3-D vehicle in the local NED frame, and the 2-D ADI
ATT = "attitude"
ATT_HORIZON = "attitude/horizon"     # static
ATT_NORTH = "attitude/north"         # static
ATT_VEHICLE = "attitude/vehicle"     # Transform3D per display tick
ATT_MESH = "attitude/vehicle/mesh"   # static
ATT_VELOCITY = "attitude/velocity"
ADI = "adi"
ADI_FRAME = "adi/frame"              # static (+ /ticks, /aircraft, /tape)
# the moving parts, three entities (each entity is a chunk a display tick live, issue 17):
ADI_BALL = "adi/ball"                # the ball's fill, sky and ground: chords of the instrument
ADI_LINES = "adi/lines"              # horizon, pitch ladder, bank pointer, heading tape ticks
ADI_LABELS = "adi/labels"            # ladder and tape numbers, the pitch/bank/alpha/hdg readout

# time series: entity -> (view title, [(series name, state field or computed key, colour)])
SERIES = {
    "series/altitude": ("Altitude, ft", [("h ft", "alt_ft", (0, 128, 255))]),
    "series/velocity": ("Velocity, ft/s", [("V rel", "v_rel_ft_s", (255, 120, 0)),
                                           ("V inertial", "v_inertial_ft_s", (150, 150, 150))]),
    "series/gamma": ("Flight path, deg", [("gamma", "gamma_deg", (0, 180, 120))]),
    "series/qbar": ("Dynamic q, psf", [("q", "qbar_psf", (200, 60, 200))]),
    "series/heating": ("Heating, BTU/ft2s", [("Q", "heat_btu_ft2_s", (230, 50, 50))]),
    "series/load_factor": ("Load factor, g", [("n", "load_factor_g", (120, 120, 255))]),
    "series/mach": ("Mach", [("M", "mach", (200, 200, 0))]),
    "series/range": ("Range, n.mi.", [("flown", "range_nmi", (0, 200, 255)),
                                      ("to go", "range_to_go_nmi", (255, 200, 0))]),
}
ANGLES = {
    "angles/alpha": [("alpha", "alpha_deg", (255, 80, 80)), ("alpha cmd", "alpha_cmd_deg", (120, 40, 40))],
    "angles/beta": [("beta", "beta_deg", (80, 220, 80)), ("beta cmd", "beta_cmd_deg", (40, 110, 40))],
    "angles/bank": [("bank", "bank_deg", (80, 160, 255)), ("bank cmd", "bank_cmd_deg", (40, 80, 140))],
}
EVENTS = "events"
READOUT = "readout"

# view titles (the browser test finds them in the screenshot)
TITLE_HV = "h-V corridor"
TITLE_MAP = "Footprint map"
TITLE_ATT = "Attitude 3-D"
TITLE_ADI = "ADI indicator"
TITLE_ANGLES = "Angles vs commands"
TITLE_EVENTS = "Events"
TITLE_READOUT = "Readout"


def _always_from_start():
    """Visible time range: everything from the start up to the time cursor (a trail)."""
    return rrb.VisibleTimeRanges(timeline=TIMELINE, start=rrb.TimeRangeBoundary.infinite(),
                                 end=rrb.TimeRangeBoundary.cursor_relative())


def _whole_run():
    """Time axis of the series: the whole run, not a window that follows the newest data."""
    inf = rrb.TimeRangeBoundary.infinite()
    return rrb.TimeAxis(view_range=rrb.TimeRange(start=inf, end=inf))


def _events_view() -> rrb.TextLogView:
    """The events: time, level and text (the entity column says nothing, one entity, and the
    tile is narrow)."""
    import rerun.blueprint.encodings as rbe
    return rrb.TextLogView(origin=EVENTS, name=TITLE_EVENTS, columns=rrb.archetypes.TextLogColumns(
        text_log_columns=[rbe.TextLogColumn("LogLevel"), rbe.TextLogColumn("Body"),
                          rbe.TextLogColumn("EntityPath", visible=False)]))


def blueprint(map_zoom: float = 2.0) -> rrb.Blueprint:
    """The glider panel's layout; map_zoom: the footprint map's (instruments.map_frame)."""
    hv = rrb.Spatial2DView(origin=HV, name=TITLE_HV,
                           visual_bounds=rrb.VisualBounds2D(x_range=[-3.0, 29.0],
                                                            y_range=[-20.0, 12.0]),
                           overrides={"/" + HV_FLOWN: _always_from_start()})
    mp = rrb.MapView(origin=MAP, name=TITLE_MAP, zoom=map_zoom,
                     overrides={"/" + MAP_TRACK: _always_from_start()})
    att = rrb.Spatial3DView(origin=ATT, name=TITLE_ATT)
    adi = rrb.Spatial2DView(origin=ADI, name=TITLE_ADI,
                            visual_bounds=rrb.VisualBounds2D(x_range=[-125.0, 125.0],
                                                             y_range=[-150.0, 150.0]))
    angles = rrb.TimeSeriesView(origin="angles", name=TITLE_ANGLES, axis_x=_whole_run())
    events = _events_view()
    readout = rrb.TextDocumentView(origin=READOUT, name=TITLE_READOUT)
    series = [rrb.TimeSeriesView(origin=e, name=title, axis_x=_whole_run())
              for e, (title, _s) in SERIES.items()]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(hv, mp, row_shares=[1.0, 1.0]),
            rrb.Vertical(rrb.Horizontal(att, adi), angles,
                         rrb.Horizontal(readout, events, column_shares=[1.0, 1.6]),
                         row_shares=[1.3, 1.0, 0.9]),
            rrb.Grid(*series, grid_columns=2),
            column_shares=[1.25, 1.1, 1.0]),
        rrb.TimePanel(timeline=TIMELINE, state="collapsed"),
        collapse_panels=True)


# ----- the boost panel (instruments.boost_panel) ----------------------------------------------
# altitude-velocity display (Spatial2D: x = V/1000 ft/s, y = -h / ft-per-unit of the scenario's
# boost_views.AVGeometry, since 2-D views point y down)
AV = "av"
AV_AXES = "av/axes"                  # static: axes, ticks, labels, legend
AV_GUIDES = "av/guides"              # static: + "/perigee", "/circular", "/target"
AV_FLOWN = "av/flown"                # inertial speed, one segment per display tick
AV_FLOWN_REL = "av/flown_rel"        # earth-relative speed, likewise
AV_CURRENT = "av/current"
AV_MARKERS = "av/markers"            # staging / perigee-radius points, at their time

# ground track (map view, lat/lon)
GT = "groundtrack"
GT_GRATICULE = "groundtrack/graticule"    # static
GT_COASTLINES = "groundtrack/coastlines"  # static
GT_LABELS = "groundtrack/labels"          # static
GT_SITE = "groundtrack/site"              # static
GT_TRACK = "groundtrack/track"            # one segment per display tick
GT_CURRENT = "groundtrack/current"
GT_PREDICTED = "groundtrack/predicted"    # coast track of the osculating orbit
GT_IMPACT = "groundtrack/impact"          # where that coast meets the earth
GT_ORBIT = "groundtrack/orbit"            # after orbit_achieved: one period of the orbit

BOOST_SERIES = {
    "series/altitude": ("Altitude, ft", [("h ft", "alt_ft", (0, 128, 255))]),
    # the glider's order of the two speeds (a mission logs both panels' series on one entity)
    "series/velocity": ("Velocity, ft/s", [("V rel", "v_rel_ft_s", (150, 150, 150)),
                                           ("V inertial", "v_inertial_ft_s", (255, 120, 0))]),
    "series/qbar": ("Dynamic q, psf", [("q", "qbar_psf", (200, 60, 200))]),
    "series/mach": ("Mach", [("M", "mach", (200, 200, 0))]),
    "series/thrust_weight": ("Thrust, weight, lb", [("thrust", "thrust_lb", (255, 80, 40)),
                                                      ("weight", "weight_lb", (80, 160, 255))]),
    "series/vgo": ("Velocity to go, ft/s", [("|V_go|", "vgo_ft_s", (0, 220, 160))]),
    "series/nozzles": ("Nozzles, deg",
                       [("delta theta", "delta_theta_deg", (255, 80, 80)),
                        ("delta psi", "delta_psi_deg", (80, 220, 80)),
                        ("delta phi", "delta_phi_deg", (80, 160, 255))]),
    "series/orbit": ("Perigee, apogee, ft",
                     [("perigee", "perigee_alt_ft", (255, 150, 0)),
                      ("apogee", "apogee_alt_ft", (0, 200, 255)),
                      ("target perigee", "target_perigee_alt_ft", (0, 200, 120))]),
}
BOOST_ANGLES = {
    "angles/alpha": [("alpha", "alpha_deg", (255, 80, 80)), ("alpha cmd", "alpha_cmd_deg", (120, 40, 40))],
    "angles/alpha_total": [("total alpha", "alpha_total_deg", (255, 200, 0))],
    "angles/beta_cmd": [("beta cmd", "beta_cmd_deg", (40, 160, 40))],
    "angles/bank_cmd": [("bank cmd", "bank_cmd_deg", (60, 110, 200))],
}

TITLE_AV = "Altitude-velocity"
TITLE_GT = "Ground track"


def boost_blueprint(av_x_range, av_y_range, orbit_y_range, eye_ned) -> rrb.Blueprint:
    """The boost panel's layout; the altitude-velocity bounds and the perigee / apogee axis
    come from the scenario (the osculating perigee starts near minus the earth's radius, which
    would flatten the approach to the target onto the zero line), and so does the 3-D eye
    (NED, beside the launch azimuth, so the pitch-over shows in profile)."""
    av = rrb.Spatial2DView(origin=AV, name=TITLE_AV,
                           visual_bounds=rrb.VisualBounds2D(x_range=list(av_x_range),
                                                            y_range=list(av_y_range)),
                           overrides={"/" + AV_FLOWN: _always_from_start(),
                                      "/" + AV_FLOWN_REL: _always_from_start(),
                                      "/" + AV_MARKERS: _always_from_start()})
    gt = rrb.MapView(origin=GT, name=TITLE_GT, zoom=1.0,
                     overrides={"/" + GT_TRACK: _always_from_start()})
    att = rrb.Spatial3DView(origin=ATT, name=TITLE_ATT,
                            eye_controls=rrb.archetypes.EyeControls3D(
                                position=list(eye_ned), look_target=[0.0, 0.0, -0.5],
                                eye_up=[0.0, 0.0, -1.0]))
    adi = rrb.Spatial2DView(origin=ADI, name=TITLE_ADI,
                            visual_bounds=rrb.VisualBounds2D(x_range=[-125.0, 125.0],
                                                             y_range=[-150.0, 150.0]))
    angles = rrb.TimeSeriesView(origin="angles", name=TITLE_ANGLES, axis_x=_whole_run())
    events = _events_view()
    readout = rrb.TextDocumentView(origin=READOUT, name=TITLE_READOUT)
    series = [rrb.TimeSeriesView(origin=e, name=title, axis_x=_whole_run(),
                                 axis_y=rrb.ScalarAxis(range=list(orbit_y_range))
                                 if e == "series/orbit" else None)
              for e, (title, _s) in BOOST_SERIES.items()]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(av, gt, row_shares=[1.1, 1.0]),
            rrb.Vertical(rrb.Horizontal(att, adi), readout,
                         rrb.Horizontal(angles, events, column_shares=[1.0, 1.3]),
                         row_shares=[1.2, 0.8, 1.0]),
            rrb.Grid(*series, grid_columns=2),
            column_shares=[1.25, 1.1, 1.0]),
        rrb.TimePanel(timeline=TIMELINE, state="collapsed"),
        collapse_panels=True)


# ----- a mission's orbit view (instruments.orbit_panel): the boost's ground-track map ---------
GT_PLAN_NOW = "groundtrack/deorbit/now"      # de-orbit planner: the landing if burning now
GT_PLAN_BEST = "groundtrack/deorbit/best"    # ... of the best burn time for the target
GT_TARGET = "groundtrack/deorbit/target"     # static: the mission's target
ORBIT_SERIES = "series/orbit"                # perigee / apogee heights (the boost's entity)
ORBIT_SERIES_VIEWS = ("series/altitude", "series/velocity", "series/gamma", ORBIT_SERIES)
TITLE_ORBIT = "Orbit: ground track and de-orbit planner"


def orbit_blueprint(orbit_y_range) -> rrb.Blueprint:
    """The coast and burn phases' layout: the ground track with the planner, the attitude,
    the readout (orbit, entry interface, burn, planner) and the events, the series."""
    gt = rrb.MapView(origin=GT, name=TITLE_ORBIT, zoom=1.0,
                     overrides={"/" + GT_TRACK: _always_from_start()})
    att = rrb.Spatial3DView(origin=ATT, name=TITLE_ATT)
    adi = rrb.Spatial2DView(origin=ADI, name=TITLE_ADI,
                            visual_bounds=rrb.VisualBounds2D(x_range=[-125.0, 125.0],
                                                             y_range=[-150.0, 150.0]))
    titles = {**{e: t for e, (t, _s) in SERIES.items()}, ORBIT_SERIES: BOOST_SERIES[ORBIT_SERIES][0]}
    series = [rrb.TimeSeriesView(origin=e, name=titles[e], axis_x=_whole_run(),
                                 axis_y=rrb.ScalarAxis(range=list(orbit_y_range))
                                 if e == ORBIT_SERIES else None)
              for e in ORBIT_SERIES_VIEWS]
    return rrb.Blueprint(
        rrb.Horizontal(
            gt,
            rrb.Vertical(rrb.Horizontal(att, adi),
                         rrb.TextDocumentView(origin=READOUT, name=TITLE_READOUT),
                         _events_view(), row_shares=[1.0, 1.1, 0.9]),
            rrb.Grid(*series, grid_columns=1),
            column_shares=[1.6, 1.0, 0.8]),
        rrb.TimePanel(timeline=TIMELINE, state="collapsed"),
        collapse_panels=True)
