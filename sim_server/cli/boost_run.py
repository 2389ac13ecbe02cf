"""`udoftt run boostNN` and `udoftt verify boost`: Martinsen's boost vehicle in fast time."""
from __future__ import annotations

import math
import tomllib
from pathlib import Path


def is_boost(name_or_path: str) -> bool:
    from sim_server.boost.scenario import is_boost_document
    from sim_server.scenario.loader import ScenarioError, resolve_scenario_path

    try:
        path = resolve_scenario_path(name_or_path)
        with open(path, "rb") as fh:
            return is_boost_document(tomllib.load(fh))
    except (ScenarioError, OSError, tomllib.TOMLDecodeError):
        return False          # the general loader reports it properly


def run_boost(name_or_path: str) -> int:
    from sim_server.boost import scenario as bs
    from sim_server.cli.errors import UserError

    try:
        scn = bs.load(name_or_path)
        res = bs.run(scn)
    except bs.BoostScenarioError as e:
        raise UserError(str(e)) from None
    print(f"{scn.name}: boost to a = {scn.a_ft:,.0f} ft, e = {scn.e:g}, i = {scn.inc_deg:g} deg "
          f"from {scn.site} (Martinsen 1968)")
    print(f"{'t, s':>10}  event")
    for t, kind, text in res.events:
        print(f"{t:10.2f}  {kind}" + (f": {text}" if text else ""))
    if res.status != "orbit":
        print(f"\nno orbit: {res.status} {res.reason}")
        return 3
    a, e, i = res.elements[:3]
    print(f"\ncut-off at {res.t_cutoff:.2f} s, |V_go| {res.vgo_cutoff:.2f} ft/s")
    print(f"achieved a {a:,.0f} ft ({100 * (a / scn.a_ft - 1):+.3f} %), e {e:.5f} "
          f"({e - scn.e:+.5f}), i {math.degrees(i):.4f} deg ({math.degrees(i) - scn.inc_deg:+.4f})")
    q, alt, t = res.max_q
    print(f"max q {q:,.0f} psf at {alt:,.0f} ft, t {t:.1f} s")
    return 0


def verify_boost(docs: Path) -> bool:
    """Trajectory 1 against Table 2 and the Table 3 cases; True if anything failed."""
    from sim_server.boost import scenario as bs
    from sim_server.boost import table2, table3

    res = bs.run(bs.load("boost01"))
    rows2 = table2.compare(res)
    print("Table 2, trajectory 1 (ours / thesis / error / tolerance / pass):")
    print(table2.markdown(rows2))
    failed2 = [r for r in rows2 if r[6] is False]
    rows3 = [table3.run_case(n) for n in table3.NAMES]
    print("\nTable 3 (achieved orbits):")
    print(table3.markdown(rows3))
    failed3 = [r for r in rows3 if r["status"] == "orbit" and not r["ok"]]
    print(f"\nboost: Table 2 {len(rows2)} numbers, {len(failed2)} failed; Table 3 "
          f"{sum(r['status'] == 'orbit' for r in rows3)} orbits, {len(failed3)} outside the "
          f"terminal box, {sum(r['status'] != 'orbit' for r in rows3)} refused or not reachable")
    print(f"(the full write-up with the model and its decisions: {docs / 'boost.md'})")
    return bool(failed2 or failed3)
