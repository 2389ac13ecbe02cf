"""Pictures of a Monte Carlo campaign: the footprint scatter with its 1-2-3 sigma ellipses on a
map, histograms of the outcomes, and every run's h-V trace over the corridor (the panel's
instruments.corridor lines): matplotlib PNGs (matplotlib is optional) and one .rrd.
"""
from __future__ import annotations

import math
import os

import numpy as np

from instruments import corridor, geo
from instruments.models import FlightModel
from sim_server.dynamics.production import glider_planet

HISTOGRAMS = (("downrange_nmi", "downrange from nominal, nmi"),
              ("crossrange_nmi", "crossrange from nominal, nmi (+ right)"),
              ("max_heat_btu_ft2_s", "max heating rate, BTU/ft2 s"),
              ("total_heat_btu_ft2", "total heat, BTU/ft2"),
              ("max_qbar_psf", "max dynamic pressure, psf"),
              ("max_load_g", "max load factor, g"),
              ("first_min_alt_ft", "first skip minimum, ft"),
              ("flight_time_s", "flight time, s"))
CORRIDOR_LINES = ("glide_clmax", "glide_alpha", "heating", "qbar", "load_factor", "circular")


def _good(rows):
    return [r for r in rows if r["end_reason"] != "error" and isinstance(r.get("downrange_nmi"),
                                                                        float)]


def ellipse_lat_lon(nominal: dict, planet, ell: dict, k: int, n: int = 181):
    """The k-sigma footprint ellipse as (lat_deg, lon_deg) arrays: drawn in the nominal end
    point's downrange/crossrange plane, mapped back with instruments.geo.from_local_xy on the
    scenario's planet (the inverse of sim_server.montecarlo.summary.down_cross_nmi)."""
    from sim_server.outputs import NMI_FT

    cov = np.array(ell["cov_nmi2"])
    w, v = np.linalg.eigh(cov)
    t = np.linspace(0.0, 2.0 * math.pi, n)
    circle = np.stack([np.cos(t), np.sin(t)])
    pts = v @ (k * np.sqrt(np.maximum(w, 0.0))[:, None] * circle)
    dr = pts[0] + ell["centre_downrange_nmi"]
    cr = pts[1] + ell["centre_crossrange_nmi"]
    psi = math.radians(nominal["end_heading_deg"])
    lat0 = math.radians(nominal["end_lat_deg"])
    n_ft, m_ft = planet.local_radii_ft(lat0)
    x = (dr * math.sin(psi) + cr * math.cos(psi)) * NMI_FT / n_ft
    y = (dr * math.cos(psi) - cr * math.sin(psi)) * NMI_FT / m_ft
    lat, lon = geo.from_local_xy(lat0, math.radians(nominal["end_lon_deg"]), x, y)
    return np.degrees(lat), np.degrees(lon)


def corridor_lines(scenario):
    model = FlightModel.from_scenario(scenario)
    alpha = math.degrees(scenario.initial.alpha_rad)
    c = corridor.compute(model, alpha, with_recovery=False)
    return {n: (c.lines[n], c.labels[n]) for n in CORRIDOR_LINES if n in c.lines}


def write_histograms(path: str, rows, nominal, histograms) -> str:
    """A 2 x 4 grid of outcome histograms, (column, title) each, with the nominal's value."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 4, figsize=(13, 5.5), dpi=80)
    for ax, (col, label) in zip(axes.flat, histograms):
        x = [r[col] for r in rows if isinstance(r.get(col), float)]
        if x:
            ax.hist(x, bins=min(40, max(5, int(math.sqrt(len(x))))), color="tab:blue")
            if isinstance(nominal.get(col), float):
                ax.axvline(nominal[col], color="k", lw=1)
        ax.set_title(label, fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def write_pngs(out_dir: str, rows, summary, nominal, traces, scenario) -> list[str]:
    """footprint.png, histograms.png, hv.png; ImportError when matplotlib is missing."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    good = _good(rows)
    planet = glider_planet(scenario.model)
    paths = []
    # footprint on a map: lon/lat with the aspect of the latitude, ellipses, nominal point
    fig, ax = plt.subplots(figsize=(6.4, 5.2), dpi=90)
    ax.scatter([r["end_lon_deg"] for r in good], [r["end_lat_deg"] for r in good], s=6,
               color="tab:blue", alpha=0.6, label=f"{len(good)} runs")
    ell = summary.get("footprint_ellipse")
    if ell:
        for k, style in zip((1, 2, 3), ("-", "--", ":")):
            la, lo = ellipse_lat_lon(nominal, planet, ell, k)
            ax.plot(lo, la, style, color="tab:red", lw=1.2, label=f"{k} sigma")
    ax.plot([nominal["end_lon_deg"]], [nominal["end_lat_deg"]], "k+", ms=12, mew=2,
            label="nominal")
    ax.set_aspect(1.0 / math.cos(math.radians(nominal["end_lat_deg"])), adjustable="datalim")
    ax.grid(True, lw=0.4, alpha=0.6)
    ax.set_xlabel("longitude, deg")
    ax.set_ylabel("latitude, deg")
    ax.set_title(f"{scenario.name}: footprint at {scenario.stop.altitude_below_ft or 0:,.0f} ft")
    ax.legend(fontsize=8, loc="best")
    paths.append(os.path.join(out_dir, "footprint.png"))
    fig.tight_layout()
    fig.savefig(paths[-1])
    plt.close(fig)
    paths.append(write_histograms(os.path.join(out_dir, "histograms.png"), good, nominal,
                                  HISTOGRAMS))
    # h-V traces over the corridor
    fig, ax = plt.subplots(figsize=(7, 5), dpi=90)
    for name, ((v, h), label) in corridor_lines(scenario).items():
        ax.plot(v, h / 1000.0, lw=1.0, label=label)
    for v, h in traces:
        ax.plot(v, np.asarray(h) / 1000.0, color="0.3", lw=0.4, alpha=0.35)
    ax.set_xlim(0, 27_000)
    ax.set_ylim(80, 360)
    ax.set_xlabel("V relative, ft/s")
    ax.set_ylabel("h, 1000 ft")
    ax.set_title(f"{scenario.name}: {len(traces)} h-V traces over the corridor")
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(True, lw=0.4, alpha=0.6)
    fig.tight_layout()
    paths.append(os.path.join(out_dir, "hv.png"))
    fig.savefig(paths[-1])
    plt.close(fig)
    return paths


def write_rrd(path: str, rows, summary, nominal, traces, scenario) -> None:
    """campaign.rrd: footprint points and ellipses (lon, lat), h-V traces and corridor."""
    import rerun as rr

    rec = rr.RecordingStream("udoftt_montecarlo")
    rec.save(path)
    good = _good(rows)
    rec.log("footprint/runs", rr.Points2D([[r["end_lon_deg"], -r["end_lat_deg"]] for r in good],
                                          radii=0.01, colors=[[60, 120, 220]]), static=True)
    rec.log("footprint/nominal", rr.Points2D([[nominal["end_lon_deg"], -nominal["end_lat_deg"]]],
                                             radii=0.03, colors=[[0, 0, 0]]), static=True)
    ell = summary.get("footprint_ellipse")
    if ell:
        for k in (1, 2, 3):
            la, lo = ellipse_lat_lon(nominal, glider_planet(scenario.model), ell, k)
            rec.log(f"footprint/ellipse_{k}sigma",
                    rr.LineStrips2D([np.column_stack([lo, -la])], colors=[[220, 40, 40]]),
                    static=True)
    if traces:
        rec.log("hv/runs", rr.LineStrips2D([np.column_stack([v, -np.asarray(h) / 1000.0])
                                            for v, h in traces], colors=[[80, 80, 80]]),
                static=True)
    for name, ((v, h), label) in corridor_lines(scenario).items():
        ok = np.isfinite(h) & np.isfinite(v)
        if ok.sum() > 1:
            rec.log(f"hv/corridor/{name}", rr.LineStrips2D([np.column_stack([v[ok],
                                                                             -h[ok] / 1000.0])],
                                                           labels=[label]), static=True)
    rec.flush()
    rec.disconnect()
