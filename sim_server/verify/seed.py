"""`udoftt verify seed`: the report's Tables 5.1, 5.2, 6.1 and 6.2 against both formulations.

Two sets of bars (docs/model/reentry.md 13.5):

* reference: `report_12state` with `omit_transport_vertical`, on the report's 5-s grid (1-s
  steps for 185-206 s in Case III-type runs); tight bars from what a reproduction achieves;
* production: quaternion/Cartesian state, complete physics, fixed dt (0.1 s here); the wider
  bars of the work item, plus the acceptance test of 13.4 (production = the complete 12-state
  form with the flag cleared, both at dt = 0.1 s).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from sim_server.outputs import NMI_FT, great_circle_rad
from sim_server.scenario.loader import load_scenario
from sim_server.scenario.model import Integration, Scenario
from sim_server.simulation import Simulation
from sim_server.verify import published as pub
from sim_server.verify.checks import Check, judge, judge_sign

REF = "reference (report_12state, flag set)"
PROD = "production (dt 0.1 s)"
R0_NMI = 20_860_000.0 / NMI_FT

# Table 6.2 window: the 185 s roll step and its short-period response.
T62_WINDOW_S = (185.0, 215.0)


@dataclass
class Flight:
    name: str
    scenario: Scenario
    first_min: dict
    first_max: dict
    end: dict                      # the last computed point above the stop altitude (tables)
    crossing: dict | None          # interpolated to the stop altitude
    history: list = field(default_factory=list)     # every 1 s (or every step on coarser grids)
    window: list = field(default_factory=list)      # every step inside T62_WINDOW_S
    mach_floor: dict | None = None  # the `mach_floor` event's data, if the floor engaged


def mach_floor_notes(flights: dict) -> list[str]:
    """One line per flown variant whose Mach fell below the glider's coefficient floor before
    the stop (docs/model/reentry.md 13.4.12): its last points use held, not published,
    aerodynamics."""
    out = []
    for key, fl in flights.items():
        mf = fl.mach_floor
        if mf:
            label = key if isinstance(key, str) else " ".join(str(k) for k in key)
            stop = fl.scenario.stop.altitude_below_ft
            where = ("above the stop altitude" if stop is None or mf["alt_ft"] >= stop
                     else "at the end of the step that crosses the stop altitude")
            out.append(f"{label}: Mach {mf['mach']:.4f} < {mf['floor']:g} at {mf['alt_ft']:,.0f} ft "
                       f"({where}): the aerodynamics are held at M = {mf['floor']:g} from there")
    return out


def has_185_step(sc: Scenario) -> bool:
    return any(c.at_sim_time_s is not None and abs(c.at_sim_time_s - 185.0) < 1e-9
               for c in sc.commands)


def reference_variant(sc: Scenario, omit: bool = True) -> Scenario:
    """The report's formulation on the report's grid (docs/model/reentry.md 10)."""
    grid = (Integration(dt_s=5.0, frame_rate_hz=0.2, fine_dt_s=1.0, fine_from_s=185.0, fine_to_s=206.0)
            if has_185_step(sc) else Integration(dt_s=5.0, frame_rate_hz=0.2))
    model = replace(sc.model, formulation="report_12state", omit_transport_vertical=omit)
    return replace(sc, model=model, integration=grid)


def production_variant(sc: Scenario, dt_s: float = 0.1) -> Scenario:
    model = replace(sc.model, formulation="production", omit_transport_vertical=False)
    return replace(sc, model=model, integration=Integration(dt_s=dt_s, frame_rate_hz=1.0 / dt_s))


def complete_reference_variant(sc: Scenario, dt_s: float = 0.1) -> Scenario:
    model = replace(sc.model, formulation="report_12state", omit_transport_vertical=False)
    return replace(sc, model=model, integration=Integration(dt_s=dt_s, frame_rate_hz=1.0 / dt_s))


def fly_for_tables(sc: Scenario, history_every_s: float = 1.0) -> Flight:
    sim = Simulation(sc)
    hist, win = [sim.outputs()], []
    next_h = history_every_s
    while sim.step_frame():
        t = sim.t_s
        if T62_WINDOW_S[0] - 1e-9 <= t <= T62_WINDOW_S[1] + 1e-9:
            win.append(sim.outputs())
        if t >= next_h - 1e-9:
            hist.append(sim.outputs())
            while next_h <= t + 1e-9:
                next_h += history_every_s
    mn = sim.event("first_altitude_minimum")
    mx = sim.event("first_altitude_maximum")
    end = sim.end_last_above if sim.end_last_above is not None else sim.outputs()
    mf = sim.event("mach_floor")
    return Flight(sc.name, sc, mn.data if mn else {}, mx.data if mx else {}, end, sim.end_crossing,
                  hist, win, mf.data if mf else None)


def _val(o: dict, key: str) -> float:
    return {"h_ft": o["alt_ft"], "v_ft_s": o["v_rel_ft_s"], "gamma_deg": o["gamma_deg"],
            "t_s": o["t_s"], "heat": o["heat_btu_ft2_s"], "qbar_psf": o["qbar_psf"],
            "lon_deg": o["lon_deg"], "lat_deg": o["lat_deg"], "heading_deg": o["heading_deg"],
            "range_nmi": o["range_nmi"]}[key]


def _angle_diff(a: float, b: float) -> float:
    return (a - b + 180.0) % 360.0 - 180.0


def eq510_range_nmi(lat_deg: float, lon_deg: float, lat0_deg: float = 30.0) -> float:
    return great_circle_rad(math.radians(lat0_deg), 0.0, math.radians(lat_deg),
                            math.radians(lon_deg)) * R0_NMI


# --- bars --------------------------------------------------------------------------------
ROWS = {"min": "first min", "max": "first max", "end": "end"}

# (row, key) -> (kind, value, text): kind "abs" or "rel" (fraction of the published value)
PROD_BARS = {
    ("min", "t_s"): ("abs", 5.0, "5 s"), ("min", "h_ft"): ("rel", 0.015, "1.5 %"),
    ("min", "v_ft_s"): ("rel", 0.005, "0.5 %"), ("min", "qbar_psf"): ("rel", 0.08, "8 %"),
    ("min", "heat"): ("rel", 0.25, "25 %"),
    ("max", "h_ft"): ("rel", 0.02, "2 %"), ("max", "t_s"): ("abs", 10.0, "10 s"),
    ("end", "t_s"): ("rel", 0.08, "8 %"), ("end", "range_nmi"): ("rel", 0.08, "8 %"),
    ("end", "v_ft_s"): ("rel", 0.15, "15 %"), ("end", "gamma_deg"): ("abs", 1.0, "1 deg"),
    ("end", "lat_deg"): ("abs", 12.0, "12 deg"), ("end", "lon_deg"): ("abs", 12.0, "12 deg"),
    ("end", "heading_deg"): ("abs", 20.0, "20 deg"),
}
REF_BARS = {
    ("min", "h_ft"): ("abs", 100.0, "100 ft"), ("min", "v_ft_s"): ("abs", 5.0, "5 ft/s"),
    ("min", "t_s"): ("abs", 0.0, "same point"), ("min", "gamma_deg"): ("abs", 0.002, "0.002 deg"),
    ("min", "qbar_psf"): ("abs", 0.5, "0.5 psf"), ("min", "heat"): ("rel", 0.02, "2 %"),
    ("max", "h_ft"): ("abs", 300.0, "300 ft"), ("max", "v_ft_s"): ("abs", 10.0, "10 ft/s"),
    ("max", "t_s"): ("abs", 5.0, "5 s"), ("max", "gamma_deg"): ("abs", 0.002, "0.002 deg"),
    ("max", "qbar_psf"): ("abs", 0.5, "0.5 psf"),
    ("end", "v_ft_s"): ("abs", 50.0, "50 ft/s"), ("end", "gamma_deg"): ("abs", 0.2, "0.2 deg"),
    ("end", "lat_deg"): ("abs", 0.1, "0.1 deg"), ("end", "lon_deg"): ("abs", 0.1, "0.1 deg"),
    ("end", "heading_deg"): ("abs", 0.5, "0.5 deg"), ("end", "t_s"): ("abs", 5.0, "5 s"),
    ("end", "range_nmi"): ("abs", 15.0, "15 n.mi."),
}


def _tol(bar, published: float) -> float:
    kind, v, _ = bar
    return v * abs(published) if kind == "rel" else v


def compare_events(group: str, case: str, flight: Flight, table: dict, bars: dict,
                   extra_suspect: dict | None = None, eq510: bool = False) -> list[Check]:
    out = []
    rows = {"min": flight.first_min, "max": flight.first_max, "end": flight.end}
    for row, cells in table.items():
        o = rows[row]
        for key, published in cells.items():
            bar = bars.get((row, key))
            if bar is None or not o:
                continue
            ours = _val(o, key)
            item = f"{ROWS[row]} {key}"
            note = ""
            if key == "heading_deg":
                ours = published + _angle_diff(ours, published)
            if key == "range_nmi" and eq510:
                # the printed ranges were hand-calculated; compare with Eq. 5.10 of the printed lat/lon
                eq = eq510_range_nmi(cells["lat_deg"], cells["lon_deg"],
                                     math.degrees(flight.scenario.initial.latitude_rad))
                note = f"vs Eq. 5.10 of the printed lat/lon ({eq:,.0f}; printed {published:,.0f})"
                published = eq
            reason = pub.SUSPECT.get((case, row, key), "")
            if extra_suspect and (case, row, key) in extra_suspect:
                reason = extra_suspect[(case, row, key)]
            out.append(judge(group, case, item, ours, published, _tol(bar, published),
                             bar[2], reason, note,
                             _reproduction(group, (case, row, key))))
    return out


def _reproduction(group: str, key: tuple):
    """The independent reproduction's value of a cell, for the reference formulation only (the
    reproduction is of the report's 12-state form on its grid)."""
    return pub.REPRODUCED.get(key) if REF in group else None


def _extreme(window: list, key: str, kind: str, t_from: float = 185.0):
    pts = [(o[key], o["t_s"]) for o in window if o["t_s"] >= t_from - 1e-9]
    return (min if kind == "min" else max)(pts, key=lambda e: e[0])


def compare_table_6_2(group: str, case: str, flight: Flight, production: bool) -> list[Check]:
    out = []
    keymap = {"alpha_min": ("alpha_deg", "min"), "alpha_max": ("alpha_deg", "max"),
              "beta_max": ("beta_deg", "max"), "beta_min": ("beta_deg", "min"),
              "p_max": ("p_deg_s", "max")}
    for name, (value, t_pub) in pub.TABLE_6_2[case].items():
        key, kind = keymap[name]
        ours, t_ours = _extreme(flight.window, key, kind)
        if production:
            vtol, vtext = ((0.10 * abs(value), "10 %") if name == "p_max" else (0.2, "0.2 deg"))
            ttol, ttext = 2.0, "2 s"
        else:
            vtol, vtext = 0.02, "0.02"
            ttol, ttext = 1.0, "1 s"
        reason = pub.SUSPECT.get((case, "t62", name), "")
        out.append(judge(group, case, f"T6.2 {name}", ours, value, vtol, vtext, reason,
                         reproduction=None if production else pub.REPRODUCED.get((case, "t62", name))))
        out.append(judge(group, case, f"T6.2 {name} t_s", t_ours, t_pub, ttol, ttext))
    return out


def _delta_checks(group, pname, fl, base, production: bool) -> list[Check]:
    out = []
    tab = pub.TABLE_5_2[pname]
    d_h = fl.first_max["alt_ft"] - base.first_max["alt_ft"]
    p_h = tab["max"]["h_ft"]
    if production:
        tol = max(0.15 * abs(p_h), 100.0)
        out.append(judge(group, pname, "d first max h_ft", d_h, p_h, tol, "15 % or 100 ft"))
    else:
        tol = max(0.05 * abs(p_h), 30.0)
        out.append(judge(group, pname, "d first max h_ft", d_h, p_h, tol, "5 % or 30 ft"))
        for key, okey, t, text in (("v_ft_s", "v_rel_ft_s", 5.0, "5 ft/s"),
                                   ("t_s", "t_s", 5.0, "5 s"),
                                   ("qbar_psf", "qbar_psf", 0.3, "0.3 psf")):
            d = fl.first_max[okey] - base.first_max[okey]
            out.append(judge(group, pname, f"d first max {key}", d, tab["max"][key], t, text,
                             pub.SUSPECT.get((pname, "max", key), "")))
    if "end" in tab:
        e, b = fl.end, base.end
        d_range = e["range_nmi"] - b["range_nmi"]
        d_t = e["t_s"] - b["t_s"]
        if production:
            out.append(judge_sign(group, pname, "d end range_nmi", d_range, tab["end"]["range_nmi"],
                                  "small difference of large numbers: reported"))
            out.append(judge_sign(group, pname, "d end t_s", d_t, tab["end"]["t_s"]))
        else:
            deltas = {"v_ft_s": e["v_rel_ft_s"] - b["v_rel_ft_s"],
                      "gamma_deg": e["gamma_deg"] - b["gamma_deg"],
                      "lon_deg": e["lon_deg"] - b["lon_deg"], "lat_deg": e["lat_deg"] - b["lat_deg"],
                      "heading_deg": _angle_diff(e["heading_deg"], b["heading_deg"]),
                      "t_s": d_t, "range_nmi": d_range}
            bars = {"v_ft_s": (10.0, "10 ft/s"), "gamma_deg": (0.05, "0.05 deg"),
                    "lon_deg": (0.05, "0.05 deg"), "lat_deg": (0.05, "0.05 deg"),
                    "heading_deg": (0.1, "0.1 deg"), "t_s": (5.0, "5 s"),
                    "range_nmi": (10.0, "10 n.mi.")}
            for key, d in deltas.items():
                t, text = bars[key]
                out.append(judge(group, pname, f"d end {key}", d, tab["end"][key], t, text,
                                 pub.SUSPECT.get((pname, "end", key), "")))
    return out


def _history_match(group, case, prod: Flight, ref: Flight) -> list[Check]:
    """Production vs the complete 12-state form on a common 1-s grid over the first 400 s."""
    by_t = {round(o["t_s"], 6): o for o in ref.history}
    dh = dv = 0.0
    for o in prod.history:
        r = by_t.get(round(o["t_s"], 6))
        if r is None or o["t_s"] > 400.0:
            continue
        dh = max(dh, abs(o["alt_ft"] - r["alt_ft"]))
        dv = max(dv, abs(o["v_rel_ft_s"] - r["v_rel_ft_s"]))
    out = [judge(group, case, "max |dh| 0-400 s", dh, 0.0, 1.0, "1 ft"),
           judge(group, case, "max |dV| 0-400 s", dv, 0.0, 0.01, "0.01 ft/s")]
    e, r = prod.crossing or prod.end, ref.crossing or ref.end
    for key, tol, text in (("t_s", 5.0, "5 s"), ("v_rel_ft_s", 50.0, "50 ft/s"),
                           ("gamma_deg", 0.2, "0.2 deg"), ("lat_deg", 0.05, "0.05 deg"),
                           ("lon_deg", 0.05, "0.05 deg"), ("heading_deg", 4.0, "4 deg"),
                           ("range_nmi", 10.0, "10 n.mi.")):
        a, b = e[key], r[key]
        if key == "heading_deg":
            a = b + _angle_diff(a, b)
        out.append(judge(group, case, f"end@100kft {key}", a, b, tol, text,
                         note="vs complete 12-state"))
    return out


@dataclass
class SeedReport:
    checks: list
    flights: dict          # (label, name) -> Flight


def run_seed(progress=None) -> SeedReport:
    def say(msg):
        if progress:
            progress(msg)

    checks: list[Check] = []
    flights: dict = {}
    base = {n: load_scenario(n) for n in ("case1", "case2", "case3", "p1", "p2", "p3", "p4", "p5",
                                          "p6", "s1", "s2", "s3", "s4", "s5", "s6")}

    # --- reference formulation (Tables 5.1, 5.2, 6.1, 6.2) -------------------------------
    ref = {}
    for n, sc in base.items():
        say(f"reference {n}")
        ref[n] = fly_for_tables(reference_variant(sc))
        flights[("reference", n)] = ref[n]
    for n in ("case1", "case2", "case3"):
        checks += compare_events("Table 5.1 " + REF, n, ref[n], pub.TABLE_5_1[n], REF_BARS, eq510=True)
    for n in ("p1", "p2", "p3"):
        checks += _delta_checks("Table 5.2 " + REF, n, ref[n], ref["case3"], production=False)
    for n in ("p4", "p5", "p6"):
        checks += _delta_checks("Table 5.2 " + REF, n, ref[n], ref["s1"], production=False)
    for n in ("s1", "s2", "s3", "s4", "s5", "s6"):
        checks += compare_events("Table 6.1 " + REF, n, ref[n], pub.TABLE_6_1[n], REF_BARS, eq510=True)
    for n in ("case3", "s1", "s2", "s3", "s4", "s5", "s6"):
        checks += compare_table_6_2("Table 6.2 " + REF, n, ref[n], production=False)

    # --- production formulation ------------------------------------------------------------
    prod = {}
    for n in ("case1", "case2", "case3", "p1", "p2", "p3", "p4", "p5", "p6", "s1", "s3", "s4"):
        say(f"production {n}")
        prod[n] = fly_for_tables(production_variant(base[n]))
        flights[("production", n)] = prod[n]
    case2_heading = {("case2", "end", "heading_deg"):
                     "known miss: complete transport rate (13.2) gives 92.7 deg; "
                     "see production vs complete 12-state"}
    for n in ("case1", "case2", "case3"):
        checks += compare_events("Table 5.1 " + PROD, n, prod[n], pub.TABLE_5_1[n], PROD_BARS,
                                 extra_suspect=case2_heading)
    checks += compare_table_6_2("Table 6.2 " + PROD, "case3", prod["case3"], production=True)
    for n in ("p1", "p2", "p3"):
        checks += _delta_checks("Table 5.2 " + PROD, n, prod[n], prod["case3"], production=True)
    for n in ("p4", "p5", "p6"):
        checks += _delta_checks("Table 5.2 " + PROD, n, prod[n], prod["s1"], production=True)
    for n in ("s3", "s4"):
        p_end = pub.TABLE_6_1[n]["end"]
        c_end = pub.TABLE_5_1["case3"]["end"]
        for key, okey in (("range_nmi", "range_nmi"), ("t_s", "t_s")):
            d_pub = p_end[key] - c_end[key]
            d_ours = prod[n].end[okey] - prod["case3"].end[okey]
            c = judge("Table 6.1 " + PROD, n, f"d end {key} vs III", d_ours, d_pub,
                      0.5 * abs(d_pub), "50 %, same sign")
            if (d_ours > 0) != (d_pub > 0):
                c.status = "FAIL"
            checks.append(c)

    # --- production = complete 12-state (13.4 acceptance), both at dt = 0.1 s -------------
    for n in ("case1", "case2", "case3"):
        say(f"complete 12-state {n}")
        cref = fly_for_tables(complete_reference_variant(base[n]))
        flights[("complete12", n)] = cref
        checks += _history_match("production vs 12-state (dt 0.1)", n, prod[n], cref)

    # --- Case III cross range (9.5): III end point to the nearest point of II's track -------
    e3 = ref["case3"].end
    lat3, lon3 = math.radians(e3["lat_deg"]), math.radians(e3["lon_deg"])
    xr = min(great_circle_rad(lat3, lon3, math.radians(o["lat_deg"]), math.radians(o["lon_deg"]))
             for o in ref["case2"].history) * R0_NMI
    checks.append(judge("Sec. 9.5 " + REF, "case3", "cross range vs II track", xr, 1600.0, 100.0,
                        "~1,600 (read off a plot)"))
    return SeedReport(checks, flights)
