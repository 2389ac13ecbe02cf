"""Run Martinsen's Table 3 cases from their scenario files and tabulate the achieved orbits.

``python -m sim_server.boost.table3`` prints the markdown table of docs/validation/boost.md.
Terminal box (docs/model/boost.md 12(d)): |da|/a <= 0.3 %, |de| <= 0.0015, |di| <= 0.05 deg,
|V_go| < 10 ft/s at cut-off.
"""
from __future__ import annotations

import math

from sim_server.boost import scenario as bs

NAMES = [f"boost{n:02d}" for n in range(1, 17)] + ["boost03_as_printed", "boost14_as_printed"]


def run_case(name):
    scn = bs.load(name)
    row = dict(name=name, case=scn.table3_case, site=scn.site, a=scn.a_ft, e=scn.e,
               i=scn.inc_deg)
    try:
        res = bs.run(scn)
    except bs.NotReachable as exc:
        row.update(status="refused", reason=str(exc).split(": ", 1)[1])
        return row
    row.update(status=res.status, reason=res.reason, t=res.t_cutoff)
    if res.status == "orbit":
        a, e, i = res.elements[:3]
        i = math.degrees(i)
        da, de, di = a / scn.a_ft - 1.0, e - scn.e, i - scn.inc_deg
        row.update(a_ach=a, e_ach=e, i_ach=i, da=da, de=de, di=di, vgo=res.vgo_cutoff,
                   ok=abs(da) <= 0.003 and abs(de) <= 0.0015 and abs(di) <= 0.05
                   and res.vgo_cutoff < 10.0, t_acq=res.acquisition.get("t_s"))
    return row


def markdown(rows):
    out = ["| scenario | site | target a 10⁶ ft | e | i ° | result | cut-off s "
           "| achieved a 10⁶ ft | e | i ° | Δa/a | Δe | Δi ° | \\|V_go\\| ft/s | in box |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        head = f"| {r['name']} | {r['site']} | {r['a'] / 1e6:g} | {r['e']:g} | {r['i']:g} |"
        if r["status"] == "orbit":
            out.append(head + f" orbit | {r['t']:.2f} | {r['a_ach'] / 1e6:.4f} | "
                       f"{r['e_ach']:.5f} | {r['i_ach']:.4f} | {100 * r['da']:+.3f} % | "
                       f"{r['de']:+.5f} | {r['di']:+.4f} | {r['vgo']:.2f} | "
                       f"{'yes' if r['ok'] else 'NO'} |")
        else:
            t = f"{r['t']:.2f}" if "t" in r else "—"
            out.append(head + f" **{r['status'].replace('_', ' ')}**: {r['reason']} | {t} | "
                       "— | — | — | — | — | — | — | — |")
    return "\n".join(out)


def main():
    rows = [run_case(n) for n in NAMES]
    print(markdown(rows))


if __name__ == "__main__":
    main()
