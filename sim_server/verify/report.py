"""Markdown copies of a verification run, with plots of ours against the published points."""
from __future__ import annotations

import datetime as _dt
from pathlib import Path

from sim_server.verify import published as pub
from sim_server.verify.checks import markdown_table
from sim_server.version import __version__


def _plot_case(rep, case: str, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), dpi=80)
    styles = (("reference", "reference (12-state, flag set)", "C0", "-"),
              ("production", "production (dt 0.1 s)", "C1", "--"),
              ("complete12", "complete 12-state (dt 0.1 s)", "C2", ":"))
    for key, label, color, ls in styles:
        fl = rep.flights.get((key, case))
        if fl is None:
            continue
        h = fl.history
        t = [o["t_s"] for o in h]
        alt = [o["alt_ft"] / 1000 for o in h]
        v = [o["v_rel_ft_s"] / 1000 for o in h]
        axes[0].plot(t, alt, ls, color=color, label=label, lw=1.2)
        axes[1].plot(v, alt, ls, color=color, lw=1.2)
        axes[2].plot([o["lon_deg"] for o in h], [o["lat_deg"] for o in h], ls, color=color, lw=1.2)
    tab = pub.TABLE_5_1.get(case) or pub.TABLE_6_1.get(case)
    if tab:
        pts = [tab[r] for r in ("min", "max", "end")]
        axes[0].plot([p["t_s"] for p in pts], [p["h_ft"] / 1000 for p in pts], "kx", ms=8,
                     label="published (Table 5.1)")
        axes[1].plot([p["v_ft_s"] / 1000 for p in pts], [p["h_ft"] / 1000 for p in pts], "kx", ms=8)
        e = tab["end"]
        axes[2].plot([0.0, e["lon_deg"]], [30.0 if case != "case1" else 0.0, e["lat_deg"]], "kx", ms=8)
    axes[0].set(xlabel="t, s", ylabel="h, 1000 ft", title=f"{case}: altitude")
    axes[1].set(xlabel="V_E, 1000 ft/s", ylabel="h, 1000 ft", title="h-V")
    axes[1].invert_xaxis()
    axes[2].set(xlabel="longitude, deg", ylabel="latitude, deg", title="ground track")
    axes[0].legend(fontsize=7)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _plot_roll(rep, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.5), dpi=80)
    for key, label, color, ls in (("reference", "reference", "C0", "-o"),
                                  ("production", "production", "C1", "--")):
        fl = rep.flights.get((key, "case3"))
        if fl is None:
            continue
        w = fl.window
        t = [o["t_s"] for o in w]
        for ax, k in zip(axes, ("alpha_deg", "beta_deg", "p_deg_s")):
            ax.plot(t, [o[k] for o in w], ls, color=color, label=label, ms=3, lw=1.2)
    t62 = pub.TABLE_6_2["case3"]
    axes[0].plot([t62["alpha_min"][1], t62["alpha_max"][1]], [t62["alpha_min"][0], t62["alpha_max"][0]],
                 "kx", ms=9, label="Table 6.2")
    axes[1].plot([t62["beta_max"][1], t62["beta_min"][1]], [t62["beta_max"][0], t62["beta_min"][0]], "kx", ms=9)
    axes[2].plot([t62["p_max"][1]], [t62["p_max"][0]], "kx", ms=9)
    for ax, title in zip(axes, ("alpha, deg", "beta, deg", "p, deg/s")):
        ax.set(xlabel="t, s", title=f"Case III roll transient: {title}")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _reproduced_section(checks) -> list[str]:
    """The evidence for the cells reported as the report's own numbers."""
    rows = [c for c in checks if c.status == "reported" and "independent reproduction" in c.note]
    if not rows:
        return []
    out = ["## Reported: the report's own numbers", "",
           "In these cells the report prints a value that the model it describes does not give. "
           "An independent reproduction of that model, written from the report alone (the "
           "12-state Euler/lat/lon equations with RK4 on the report's 5-s grid, 1-s steps from "
           "185 to 206 s), gives the same value as ours to the printed digit (it is the reproduction that "
           "confirmed the report's readings, docs/model/reentry.md 9). The printed numbers are "
           "therefore the report's (a misprint, or what its program did), not misses of the "
           "model: they are reported, not failed. They stay reported only while ours equals "
           "the reproduction to the printed digit; any other value is judged by the bar and "
           "fails if outside it (tests/test_seed_tables.py).", "",
           "| group | case | item | printed | reproduction | ours |", "|---|---|---|---:|---:|---:|"]
    for c in rows:
        repro = c.note.split("gives ", 1)[1].split(" ", 1)[0]
        out.append(f"| {c.group} | {c.case} | {c.item} | {_fmt_cell(c.published, repro)} | "
                   f"{repro} | {_fmt_cell(c.ours, repro)} |")
    return out + [""]


def _fmt_cell(x: float, like: str) -> str:
    """x with as many decimals as `like` (the printed digit)."""
    d = len(like.split(".", 1)[1]) if "." in like else 0
    return f"{x:,.{d}f}"


def write_seed_report(rep, docs: Path, plots: bool = True) -> Path:
    docs.mkdir(parents=True, exist_ok=True)
    images = []
    if plots:
        try:
            for case in ("case1", "case2", "case3"):
                p = docs / f"seed_{case}.png"
                _plot_case(rep, case, p)
                images.append(p.name)
            _plot_roll(rep, docs / "seed_roll_transient.png")
            images.append("seed_roll_transient.png")
        except ImportError:
            images = []
    no_plots = ["(No plots: matplotlib is not installed.)", ""] if plots and not images else []
    n_fail = sum(c.failed for c in rep.checks)
    n_rep = sum(c.status == "reported" for c in rep.checks)
    lines = [
        "# Validation: NAVTRADEVCEN 801A (1962) tables",
        "",
        f"Generated by `udoftt verify seed` (udoftt {__version__}, "
        f"{_dt.datetime.now(_dt.timezone.utc).strftime('%Y-%m-%d')}). "
        f"{len(rep.checks)} numbers: {n_fail} failed, {n_rep} reported (cells the specification "
        "marks as misprinted, reconstructed or hand-calculated, and known misses with their cause).",
        "",
        "Two formulations, two sets of bars (docs/model/reentry.md 13.5): the *reference* is the report's "
        "12-state Euler/lat/lon form with `omit_transport_vertical` on the report's 5-s grid "
        "(1-s steps for 185-206 s in Case III-type runs), judged with tight bars; *production* is "
        "the quaternion/Cartesian form with the complete transport rate at dt = 0.1 s, judged with "
        "the work item's wider bars and against the complete 12-state form (13.4). Reference "
        "ranges are compared with Eq. 5.10 applied to the printed latitude and longitude, since the "
        "printed ranges were computed by hand.",
        "",
        "Heating is Q = K sqrt(rho/R_N) V^3 with K = 2.50e-8 and R_N = 0.5 ft (Lees's correlation "
        "as read in docs/model/reentry.md 7).",
        "",
    ]
    lines += _reproduced_section(rep.checks)
    lines += no_plots
    for img in images:
        lines += [f"![{img}]({img})", ""]
    lines += markdown_table(rep.checks)
    from sim_server.verify.seed import mach_floor_notes
    notes = mach_floor_notes(rep.flights)
    if notes:
        lines += ["", "**Mach-2 coefficient floor** (docs/model/reentry.md 13.4.12) engaged "
                  "in:", ""] + [f"- {n}" for n in notes]
    path = docs / "seed.md"
    path.write_text("\n".join(lines) + "\n")
    return path
