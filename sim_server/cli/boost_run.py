"""`udoftt run boostNN` and `udoftt verify boost`: Martinsen's boost vehicle in fast time."""
from __future__ import annotations

import math
from pathlib import Path


def run_boost_args(args) -> int:
    """`udoftt run` for a boost scenario (sim_server/vehicles.py)."""
    from sim_server.cli.errors import UserError

    if args.every <= 0 or not math.isfinite(args.every):
        raise UserError(f"--every: expected a positive number of seconds, got {args.every}")
    from sim_server.cli.run_cmd import step_override
    return run_boost(args.scenario, getattr(args, "script", None), args.out, args.every,
                     list(args.set) + step_override(args.dt))


def run_boost(name_or_path: str, script_path: str | None = None, out: str | None = None,
              every_s: float = 1.0, overrides=()) -> int:
    """Fly a boost in fast time and print its events and orbit. With a pilot script or an
    output file it is flown through the frame-stepping core the server uses
    (BoostSimulation at 100 Hz), so `run --script` and a console's script agree frame for
    frame and a `.msgpack` output replays with `udoftt replay --verify`."""
    from sim_server.boost import scenario as bs
    from sim_server.cli.errors import UserError

    if out and not (out.endswith(".csv") or out.endswith(".msgpack")):
        raise UserError(f"--out {out}: expected a file name ending in .csv or .msgpack")
    script = None
    if script_path:
        from sim_server.script import ScriptError, read_script
        try:
            script = read_script(script_path)
        except ScriptError as e:
            raise UserError(str(e)) from None
        for c in script.commands:
            if c.at_event is not None:
                raise UserError(f"{script_path}:{c.line}: {c.at_event.replace('_', ' ')}: a "
                                "re-entry event; a boost script uses times and waits")
            if c.kind == "burn":
                raise UserError(f"{script_path}:{c.line}: burn: the boost flies its own engines "
                                "(a mission's glider phases have the retro-rockets)")
            if c.kind == "mode" and c.mode not in ("auto", "manual"):
                raise UserError(f"{script_path}:{c.line}: mode {c.mode}: a boost flies auto or "
                                "manual (abort is a command of its own)")
    try:
        from sim_server.boost.serving import fly_to_end, served_boost

        face, sim = served_boost(name_or_path, overrides=overrides)
        scn = sim.scenario
        if script is None and out is None:
            res = fly_to_end(sim)
            events = [(t, kind, text) for t, kind, text in res.events]
        else:
            res, events = _fly_core(face, sim, script, out, every_s)
    except bs.BoostScenarioError as e:
        raise UserError(str(e)) from None
    print(f"{scn.name}: boost to a = {scn.a_ft:,.0f} ft, e = {scn.e:g}, i = {scn.inc_deg:g} deg "
          f"from {scn.site} (Martinsen 1968)")
    print(f"{'t, s':>10}  event")
    for t, kind, text in events:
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


def _fly_core(face, sim, script, out, every_s):
    """(BoostResult, printable events) of a flight through BoostSimulation, with the script
    fed at frame boundaries and the session or CSV written as it flies."""
    from sim_server import schema
    from sim_server.cli.run_outputs import fly_to_outputs

    fly_to_outputs(sim, face, face.doc, out, script, every_s, lambda s: _csv_row(s.outputs()),
                   header_extra={"vehicle": schema.VEHICLE_BOOST})
    events = []
    for ev in sim.events:
        d = ev.data or {}
        if ev.kind == "command_applied":
            text = f"{d.get('kind')} {d.get('mode') or d.get('op')}" + (
                f" {d.get('value_deg', 0.0):g} deg" if d.get("kind") in ("alpha", "beta", "bank")
                else "") + f" ({d.get('origin') or 'script'})"
        elif ev.kind == "end":
            text = str(d.get("reason", ""))
        else:
            text = str(d.get("detail", ""))
        events.append((ev.t_s, ev.kind, text))
    return sim.flight.res, events


def _csv_row(o: dict) -> dict:
    """The scalar fields of a boost frame (vectors and the quaternion as _x/_y/_z columns)."""
    row = {}
    for k, v in o.items():
        if isinstance(v, (list, tuple)):
            for i, c in enumerate(v):
                row[f"{k}_{'wxyz'[i] if len(v) == 4 else 'xyz'[i]}"] = c
        elif v is not None and not isinstance(v, dict):
            row[k] = v
        else:
            row[k] = ""
    return row


def verify_boost() -> bool:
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
    print("(the full write-up with the model and its decisions: docs/validation/boost.md in "
          "the repository)")
    return bool(failed2 or failed3)
