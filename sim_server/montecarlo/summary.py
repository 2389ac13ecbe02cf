"""The outcome table (runs.csv) and the campaign summary: means, sigmas, percentiles, the
footprint dispersion ellipses and the fraction of runs over each h-V limit; for a boost, the
insertion outcomes (a, e, i at cut-off, cut-off time, fuel left) and the a-e dispersion ellipse.

Downrange and crossrange are measured from the nominal run's end point in its direction of
travel there (azimuthal-equidistant about that point, instruments.geo.local_xy), in nmi;
crossrange is positive to the right.
"""
from __future__ import annotations

import csv
import math

import numpy as np

from sim_server.montecarlo.campaign import NOMINAL, finite
from sim_server.outputs import NMI_FT

OUTCOME_COLUMNS = ("end_reason", "end_lat_deg", "end_lon_deg", "downrange_nmi",
                   "crossrange_nmi", "flight_time_s", "max_heat_btu_ft2_s",
                   "total_heat_btu_ft2", "max_qbar_psf", "max_load_g", "first_min_alt_ft",
                   "first_min_t_s", "end_v_rel_ft_s", "limits_crossed", "steps")
STAT_COLUMNS = ("downrange_nmi", "crossrange_nmi", "end_lat_deg", "end_lon_deg",
                "flight_time_s", "max_heat_btu_ft2_s", "total_heat_btu_ft2", "max_qbar_psf",
                "max_load_g", "first_min_alt_ft")
BOOST_OUTCOME_COLUMNS = ("end_reason", "end_detail", "a_ft", "e", "i_deg", "a_error_ft",
                         "e_error", "i_error_deg", "perigee_alt_ft", "t_cutoff_s",
                         "vgo_cutoff_ft_s", "fuel_left_lb", "max_qbar_psf", "steps")
BOOST_STAT_COLUMNS = ("a_ft", "e", "i_deg", "a_error_ft", "e_error", "i_error_deg",
                      "perigee_alt_ft", "t_cutoff_s", "fuel_left_lb", "max_qbar_psf")
PERCENTILES = (1, 5, 50, 95, 99)
# a 2-D normal puts 1 - exp(-k^2/2) of its mass inside the k-sigma ellipse
ELLIPSE_SIGMAS = (1, 2, 3)


def limits():
    """The h-V diagram's limits (the panel's and the server's events' one home)."""
    from instruments.models import HEATING_LIMIT_BTU_FT2_S, LOAD_FACTOR_LIMIT_G, QBAR_LIMIT_PSF

    return {"heating": ("max_heat_btu_ft2_s", HEATING_LIMIT_BTU_FT2_S),
            "qbar": ("max_qbar_psf", QBAR_LIMIT_PSF),
            "load_factor": ("max_load_g", LOAD_FACTOR_LIMIT_G)}


def down_cross_nmi(nominal: dict, planet, lat_deg, lon_deg):
    """(downrange, crossrange) nmi of end points from the nominal's end point, on the
    scenario's planet (sim_server.planet.planets.Planet): the east and north angles about that
    point in feet by the surface's radii of curvature there (one radius on a sphere)."""
    from instruments.geo import local_xy

    lat0, lon0 = math.radians(nominal["end_lat_deg"]), math.radians(nominal["end_lon_deg"])
    x, y = local_xy(lat0, lon0, np.radians(lat_deg), np.radians(lon_deg))
    n_ft, m_ft = planet.local_radii_ft(lat0)
    x = x * (n_ft / m_ft)          # east in meridian radians (a sphere: unchanged)
    psi = math.radians(nominal["end_heading_deg"])
    k = m_ft / NMI_FT
    return ((x * math.sin(psi) + y * math.cos(psi)) * k,
            (x * math.cos(psi) - y * math.sin(psi)) * k)


def _row(i: int, rec: dict, dispersions, columns) -> dict:
    """Run, dispersed values and outcome columns of one finished run (a failed run's: empty)."""
    row = {"run": i}
    for d, v in zip(dispersions.items, rec.get("values", [])):
        row[d.column] = v
    ok = "error" not in rec
    for c in columns:
        row[c] = rec.get(c) if ok else ""
    if not ok:
        row["end_reason"] = "error"
    return row


def _tail(row: dict, rec: dict) -> dict:
    row["error"] = rec.get("error", "")
    row["set"] = " ".join(f"--set '{s}'" for s in rec.get("set", []))
    return row


def boost_table_rows(done: dict[int, dict], dispersions) -> list[dict]:
    """A boost campaign's rows (index order): run, dispersed values, insertion outcomes, --set."""
    return [_tail(_row(i, done[i], dispersions, BOOST_OUTCOME_COLUMNS), done[i])
            for i in sorted(k for k in done if k != NOMINAL)]


def table_rows(done: dict[int, dict], dispersions, planet) -> list[dict]:
    """One row per finished run (index order): run, dispersed values, outcomes, --set;
    downrange and crossrange on `planet` (the scenario's)."""
    nominal = done.get(NOMINAL)
    lim = limits()
    rows = []
    for i in sorted(k for k in done if k != NOMINAL):
        rec = done[i]
        row = _row(i, rec, dispersions, OUTCOME_COLUMNS)
        ok = "error" not in rec
        if ok and nominal is not None and "error" not in nominal:
            dr, cr = down_cross_nmi(nominal, planet, rec["end_lat_deg"], rec["end_lon_deg"])
            row["downrange_nmi"], row["crossrange_nmi"] = float(dr), float(cr)
        if ok:
            row["limits_crossed"] = "+".join(n for n, (c, lv) in lim.items() if rec[c] > lv)
        rows.append(_tail(row, rec))
    return rows


def write_table(path: str, rows: list[dict]) -> None:
    if not rows:
        return
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0].keys()))
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if v is None else v) for k, v in r.items()})


def covariance_ellipse(x, y) -> dict:
    """The 1-2-3 sigma dispersion ellipses of points (x, y): centre, covariance, semi-axes
    (in x's and y's units where they share one), the major axis' angle from x toward y (deg)
    and the fraction of the points inside each."""
    pts = np.column_stack([x, y])
    centre = pts.mean(axis=0)
    cov = np.cov(pts, rowvar=False) if len(pts) > 1 else np.zeros((2, 2))
    w, v = np.linalg.eigh(cov)
    major = v[:, 1]
    out = {"centre": [float(centre[0]), float(centre[1])], "cov": cov.tolist(),
           "major_axis_deg": float(math.degrees(math.atan2(major[1], major[0]))), "sigma": {}}
    try:
        inv = np.linalg.inv(cov)
        d2 = np.einsum("ij,jk,ik->i", pts - centre, inv, pts - centre)
    except np.linalg.LinAlgError:
        d2 = None
    for k in ELLIPSE_SIGMAS:
        out["sigma"][str(k)] = {
            "semi_major": float(k * math.sqrt(max(w[1], 0.0))),
            "semi_minor": float(k * math.sqrt(max(w[0], 0.0))),
            "normal_fraction": 1.0 - math.exp(-k * k / 2.0),
            "fraction_inside": None if d2 is None else float(np.mean(d2 <= k * k))}
    return out


def ellipse(dr, cr) -> dict:
    """The footprint's dispersion ellipse: centre, 1-2-3 sigma semi-axes (nmi), the major
    axis' angle from downrange toward crossrange (deg), and the fraction of runs inside each."""
    e = covariance_ellipse(dr, cr)
    return {"centre_downrange_nmi": e["centre"][0], "centre_crossrange_nmi": e["centre"][1],
            "cov_nmi2": e["cov"], "major_axis_deg": e["major_axis_deg"],
            "sigma": {k: {"semi_major_nmi": a["semi_major"], "semi_minor_nmi": a["semi_minor"],
                          "normal_fraction": a["normal_fraction"],
                          "fraction_inside": a["fraction_inside"]}
                      for k, a in e["sigma"].items()}}


def _counts_and_statistics(rows: list[dict], planned: int, columns) -> tuple[dict, list]:
    good = [r for r in rows if r["end_reason"] != "error"]
    s = {"runs_planned": planned, "runs_finished": len(rows), "runs_failed": len(rows) - len(good),
         "end_reasons": {}, "statistics": {}}
    for r in rows:
        s["end_reasons"][r["end_reason"]] = s["end_reasons"].get(r["end_reason"], 0) + 1
    for c in columns:
        x = np.array([r[c] for r in good if finite(r.get(c))], float)
        if len(x) == 0:
            continue
        s["statistics"][c] = {"n": int(len(x)), "mean": float(x.mean()),
                              "sigma": float(x.std(ddof=1)) if len(x) > 1 else 0.0,
                              "min": float(x.min()), "max": float(x.max()),
                              **{f"p{p}": float(np.percentile(x, p)) for p in PERCENTILES}}
    return s, good


def boost_summarize(rows: list[dict], planned: int) -> dict:
    """A boost campaign's summary: counts, statistics, the fraction reaching orbit and the a-e
    dispersion ellipse of the runs that did."""
    s, good = _counts_and_statistics(rows, planned, BOOST_STAT_COLUMNS)
    orbit = [r for r in good if r["end_reason"] == "orbit"]
    s["orbit_fraction"] = len(orbit) / len(good) if good else None
    if len(orbit) >= 3:
        s["ae_ellipse"] = covariance_ellipse(np.array([r["a_ft"] for r in orbit], float),
                                             np.array([r["e"] for r in orbit], float))
    return s


def summarize(rows: list[dict], planned: int) -> dict:
    s, good = _counts_and_statistics(rows, planned, STAT_COLUMNS)
    s["limits"] = {}
    for name, (col, value) in limits().items():
        n = sum(1 for r in good if r[col] > value)
        s["limits"][name] = {"limit": value, "column": col, "runs_over": n,
                             "fraction": n / len(good) if good else None}
    fp = [(r["downrange_nmi"], r["crossrange_nmi"]) for r in good
          if finite(r.get("downrange_nmi"))]
    if len(fp) >= 3:
        dr, cr = zip(*fp)
        s["footprint_ellipse"] = ellipse(np.array(dr), np.array(cr))
    return s


def summary_lines(s: dict) -> list[str]:
    lines = [f"runs: {s['runs_finished']} of {s['runs_planned']} finished, "
             f"{s['runs_failed']} failed; ended: "
             + ", ".join(f"{k} {v}" for k, v in sorted(s["end_reasons"].items()))]
    lines.append(f"{'':22}{'mean':>12}{'sigma':>12}{'p5':>12}{'p50':>12}{'p95':>12}")
    for c, st in s["statistics"].items():
        lines.append(f"{c:22}" + "".join(f"{st[k]:12.5g}" for k in
                                         ("mean", "sigma", "p5", "p50", "p95")))
    e = s.get("footprint_ellipse")
    if e:
        lines.append(f"footprint ellipse (nmi), major axis {e['major_axis_deg']:+.1f} deg from "
                     "downrange:")
        for k, a in e["sigma"].items():
            inside = "" if a["fraction_inside"] is None else \
                f", {100 * a['fraction_inside']:.1f} % of runs inside"
            lines.append(f"  {k} sigma: {a['semi_major_nmi']:.3f} x {a['semi_minor_nmi']:.3f}"
                         f" (normal {100 * a['normal_fraction']:.1f} %{inside})")
    e = s.get("ae_ellipse")
    if e:
        lines.append(f"a-e ellipse about a {e['centre'][0]:,.0f} ft, e {e['centre'][1]:.5f} "
                     f"(sigma a {math.sqrt(e['cov'][0][0]):,.0f} ft, e "
                     f"{math.sqrt(e['cov'][1][1]):.5f}, rho {_rho(e['cov']):+.3f}):")
        for k, a in e["sigma"].items():
            inside = "" if a["fraction_inside"] is None else \
                f"{100 * a['fraction_inside']:.1f} % of the orbits inside"
            lines.append(f"  {k} sigma: {inside} (normal {100 * a['normal_fraction']:.1f} %)")
    if s.get("orbit_fraction") is not None:
        lines.append(f"reached orbit: {100 * s['orbit_fraction']:.1f} % of the runs")
    for name, lim in s.get("limits", {}).items():
        if lim["fraction"] is not None:
            lines.append(f"over the {name} limit ({lim['limit']:g}): {lim['runs_over']} runs, "
                         f"{100 * lim['fraction']:.1f} %")
    return lines


def _rho(cov) -> float:
    d = math.sqrt(cov[0][0] * cov[1][1])
    return cov[0][1] / d if d > 0 else 0.0
