"""`udoftt run missionNN`: a whole mission (boost, orbit, de-orbit, re-entry) in fast time."""
from __future__ import annotations

import math
import sys
import time


def run_mission_args(args) -> int:
    """`udoftt run` for a mission scenario (sim_server/vehicles.py)."""
    from sim_server.cli.errors import UserError
    from sim_server.cli.run_cmd import step_override
    from sim_server.cli.run_outputs import fly_to_outputs
    from sim_server.mission.scenario import MissionScenarioError
    from sim_server.mission.serving import served_mission

    if args.every <= 0 or not math.isfinite(args.every):
        raise UserError(f"--every: expected a positive number of seconds, got {args.every}")
    out = args.out
    if out and not (out.endswith(".csv") or out.endswith(".msgpack")):
        raise UserError(f"--out {out}: expected a file name ending in .csv or .msgpack")
    script = None
    if getattr(args, "script", None):
        from sim_server.script import ScriptError, read_script
        try:
            script = read_script(args.script)
        except ScriptError as e:
            raise UserError(str(e)) from None
    try:
        face, sim = served_mission(args.scenario, list(args.set) + step_override(args.dt))
    except MissionScenarioError as e:
        raise UserError(str(e)) from None
    from sim_server import schema
    from sim_server.cli.boost_run import _csv_row

    t0 = time.perf_counter()
    fly_to_outputs(sim, face, face.doc, out, script, args.every, lambda s: _csv_row(s.outputs()),
                   header_extra={"vehicle": schema.VEHICLE_MISSION})
    wall = time.perf_counter() - t0
    ms = sim.scenario
    print(f"{ms.name}: {ms.title}")
    print(f"phases: {' -> '.join(f'{p.name} ({p.core}, until {p.end_event})' for p in ms.phases)}")
    print(f"dt {ms.dt_s:g} s, {sim.frame:,} frames, {sim.t_s:,.2f} s sim in {wall:.2f} s wall "
          f"({sim.kernel} kernel); ended: {sim.end_reason} in phase {sim.phase.name}")
    print()
    print(f"{'t, s':>10}  event")
    for ev in sim.events:
        text = describe(ev)
        if text is not None:
            print(f"{ev.t_s:10.2f}  {ev.kind}" + (f": {text}" if text else ""))
    sys.stdout.flush()
    ok = sim.end_reason == "altitude_below" and sim.phase_index == len(ms.phases) - 1
    return 0 if ok else 3


def describe(ev) -> str | None:
    """One line of a mission event (None: not printed)."""
    from sim_server.event_text import MISSION_EVENTS, mission_event_text

    d = ev.data or {}
    k = ev.kind
    if k in MISSION_EVENTS:
        return mission_event_text(k, d)
    if k == "command_applied":
        return f"{d.get('kind')} {d.get('mode') or d.get('op')} ({d.get('origin') or 'script'})"
    if k == "end":
        c = d.get("crossing") or {}
        s = f"{d.get('reason')} in phase {d.get('phase')}"
        if c:
            s += (f" at {c.get('alt_ft', 0):,.0f} ft, lat {c.get('lat_deg', 0):+.2f}, "
                  f"lon {c.get('lon_deg', 0):+.2f}, range from entry {c.get('range_nmi', 0):,.0f} n.mi.")
        if d.get("note"):
            s += f"; {d['note']}"
        return s
    if k in ("first_altitude_minimum", "first_altitude_maximum"):
        return f"{d.get('alt_ft', 0):,.0f} ft, {d.get('v_rel_ft_s', 0):,.0f} ft/s"
    return str(d.get("detail", "")) if "detail" in d else ""
