"""Trajectory 1 against Martinsen's Table 2 (docs/model/boost.md 11.2, 12(c), 14.4).

`compare(result)` returns rows (quantity, column, ours, thesis, error, tolerance, ok). The
155.6-s "perigee alt." column is compared at the moment of perigee-radius acquisition for
the shape quantities (altitude, relative wind, Mach, pitch, alpha; section 14.4) and at the
print time 155.6 s for the clock-driven weight and thrust.
"""
from __future__ import annotations

TABLE2 = {  # t: (alt ft, V_RW ft/s, thrust lb, weight lb, pitch deg, alpha deg, Mach)
    0.0: (0.0, 0.0, 125565.0, 100000.0, 0.0, 0.0, 0.0),
    27.0: (18900.0, 1900.0, 278288.0, 72285.0, 39.3, 0.351, 1.82),
    57.0: (95700.0, 6040.0, 74810.0, 36000.0, 50.0, 0.136, 6.11),
    90.0: (236000.0, 8150.0, 74999.0, 26522.0, 56.1, 0.121, 8.50),
    131.6: (450000.0, 12400.0, 40000.0, 14000.0, 61.3, 0.080, 14.0),
    155.6: (601000.0, 14600.0, 40000.0, 10461.0, 63.0, 0.018, 16.5),
    216.38: (879000.0, 28000.0, 20000.0, 1828.0, 97.6, -12.2, 31.7),
}
VGO_ACQ = 15540.0
VGO_CUT = 9.34


def compare(res):
    rows = []

    def add(q, col, ours, ref, kind, tol):
        if kind == "rel":
            err = ours / ref - 1.0
            ok = abs(err) <= tol
        elif kind == "abs":
            err = ours - ref
            ok = abs(err) <= tol
        else:  # report only
            err = ours - ref
            ok = None
        rows.append((q, col, ours, ref, err, (kind, tol), ok))

    for t, (alt, v, thr, w, th, al, mach) in TABLE2.items():
        if t == 216.38:
            p = res.cutoff_record
            col = f"injection ({p['t_s']:.2f} s)"
            add("weight_lb", col, p["weight_lb"], w, "abs", 150.0)
            add("thrust_lb", col, p["thrust_lb"], thr, "report", None)
            add("alt_ft", col, p["alt_ft"], alt, "rel", 0.05)
            add("v_rel_ft_s", col, p["v_rel_ft_s"], v, "rel", 0.01)
            add("mach", col, p["mach"], mach, "rel", 0.01)
            add("theta_from_vertical_deg", col, p["theta_from_vertical_deg"], th, "abs", 3.0)
            add("alpha_deg", col, p["alpha_deg"], al, "abs", 6.0)
            continue
        p = res.prints[t]
        col = f"{t:g} s"
        add("thrust_lb", col, p["thrust_lb"], thr, "rel", 0.01)
        add("weight_lb", col, p["weight_lb"], w, "rel", 0.01)
        if t == 0.0:
            continue
        if t == 155.6:
            p = res.acquisition
            col = f"perigee radius ({p['t_s']:.2f} s)"
        add("alt_ft", col, p["alt_ft"], alt, "rel", 0.07 if t == 27.0 else 0.05)
        add("v_rel_ft_s", col, p["v_rel_ft_s"], v, "rel", 0.05)
        add("mach", col, p["mach"], mach, "rel", 0.05)
        add("theta_from_vertical_deg", col, p["theta_from_vertical_deg"], th, "abs", 2.5)
        add("alpha_deg", col, p["alpha_deg"], al, "abs", 0.15)
    add("vgo_ft_s", "perigee radius", res.acquisition["vgo_ft_s"], VGO_ACQ, "rel", 0.10)
    add("t_s", "perigee radius", res.acquisition["t_s"], 155.6, "abs", 4.0)
    add("t_s", "cut-off", res.t_cutoff, 216.38, "abs", 3.0)
    return rows


def markdown(rows):
    lines = ["| quantity | column | ours | Table 2 | error | tolerance | pass |",
             "|---|---|---|---|---|---|---|"]
    for q, col, ours, ref, err, (kind, tol), ok in rows:
        if kind == "rel":
            e, tl = f"{100 * err:+.2f} %", f"±{100 * tol:g} %"
        elif kind == "abs":
            e, tl = f"{err:+.3f}", f"±{tol:g}"
        else:
            e, tl = f"{err:+.1f}", "report"
        lines.append(f"| {q} | {col} | {ours:,.3f} | {ref:,} | {e} | {tl} | "
                     f"{'yes' if ok else ('—' if ok is None else 'NO')} |")
    return "\n".join(lines)
