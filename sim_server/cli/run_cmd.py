"""`udoftt run SCENARIO`: fly as fast as possible and print the Table 5.1 event table."""
from __future__ import annotations

import math
import sys

from sim_server import schema
from sim_server.scenario.loader import load_scenario, resolved_document
from sim_server.scenario.model import GenericVehicle
from sim_server.simulation import Simulation


def add_parser(sub) -> None:
    p = sub.add_parser("run", help="fly a scenario as fast as possible and print its events",
                       description="Fly a scenario in fast time. Prints the Table 5.1 events: "
                       "first altitude minimum and maximum and the end (last point above the "
                       "stop altitude, and the interpolated crossing).")
    p.add_argument("scenario", help="shipped scenario name (case3) or path to a .toml file")
    p.add_argument("--dt", type=float, metavar="S", help="integration step in seconds "
                   "(the frame rate becomes 1/dt if the scenario's rate does not fit)")
    p.add_argument("--out", metavar="FILE", help="write the time history (.csv or .msgpack)")
    p.add_argument("--every", type=float, default=1.0, metavar="S",
                   help="time-history sample interval for --out .csv (default 1 s)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value, e.g. --set model.rotation=false")
    p.add_argument("--kernel", choices=("python", "numba"),
                   help="stepping kernel (default: $UDOFTT_KERNEL, else numba when installed)")
    p.add_argument("--script", metavar="FILE", help="fly a pilot script (the console's script "
                   "language, sim_server.script): `at 185 s bank step 45 deg`, ...")
    p.set_defaults(func=run)


EVENT_COLUMNS = (("h, ft", "alt_ft", "{:,.0f}"), ("V_E, ft/s", "v_rel_ft_s", "{:,.0f}"),
                 ("gamma, deg", "gamma_deg", "{:+.4f}"), ("q, psf", "qbar_psf", "{:.1f}"),
                 ("Q, BTU/ft2 s", "heat_btu_ft2_s", "{:.0f}"), ("lat, deg", "lat_deg", "{:+.2f}"),
                 ("lon, deg", "lon_deg", "{:+.2f}"), ("psi_T, deg", "heading_deg", "{:.2f}"),
                 ("t, s", "t_s", "{:,.1f}"), ("range, n.mi.", "range_nmi", "{:,.0f}"))


def event_table(sim: Simulation) -> list[str]:
    rows = []
    for label, kind in (("first minimum", "first_altitude_minimum"),
                        ("first maximum", "first_altitude_maximum")):
        e = sim.event(kind)
        if e is not None:
            rows.append((label, e.data))
    if sim.end_last_above is not None:
        rows.append(("end (last above)", sim.end_last_above))
        rows.append(("end (crossing)", sim.end_crossing))
    else:
        rows.append((f"end ({sim.end_reason})", sim.outputs()))
    head = f"{'':18}" + "".join(f"{c[0]:>14}" for c in EVENT_COLUMNS)
    lines = [head]
    for label, o in rows:
        lines.append(f"{label:18}" + "".join(f"{fmt.format(o[key]):>14}" for _, key, fmt in EVENT_COLUMNS))
    return lines


def _flatten(o: dict) -> dict:
    flat = {}
    for k, v in o.items():
        if isinstance(v, (list, tuple)):
            suffixes = ("x", "y", "z") if len(v) == 3 else tuple(str(i) for i in range(len(v)))
            for s, x in zip(suffixes, v):
                flat[f"{k}_{s}"] = x
        elif isinstance(v, (int, float, str)):
            flat[k] = v
    return flat


def _csv_row(sim: Simulation) -> dict:
    """One CSV row; NESC (generic-vehicle) scenarios also get the S-119 columns of
    docs/model/nesc-cases.md 9.4 (altitudeMsl_ft, ...), so the file compares column for column."""
    o = sim.outputs()
    row = _flatten(o)
    if isinstance(sim.scenario.vehicle, GenericVehicle):
        from sim_server.verify.nesc_columns import nesc_columns
        row.update(nesc_columns(o))
    return row


def dt_overrides(scenario: str, overrides, dt: float | None) -> list[str]:
    """The `--set` items `--dt S` stands for: the step, and a frame rate of 1/dt when the
    scenario's rate is not a whole number of steps."""
    from sim_server.cli.errors import UserError

    if dt is None:
        return []
    if not (math.isfinite(dt) and 1e-4 <= dt <= 10.0):
        raise UserError(f"--dt: expected 1e-4 .. 10 s, got {dt}")
    rate = load_scenario(scenario, list(overrides)).integration.frame_rate_hz
    spf = 1.0 / (rate * dt)
    items = [f'integration.dt="{dt!r} s"']
    if not (abs(spf - round(spf)) < 1e-9 and round(spf) >= 1):
        items.append(f'integration.frame_rate="{1.0 / dt!r} Hz"')
    return items


def step_override(dt: float | None) -> list[str]:
    """`--dt S` as the `--set` item it stands for on a vehicle with a fixed frame rate (the
    boost, a mission): the integration step alone; the scenario's loader checks its range."""
    from sim_server.cli.errors import UserError

    if dt is None:
        return []
    if not (math.isfinite(dt) and dt > 0.0):
        raise UserError(f"--dt: expected a positive number of seconds, got {dt}")
    return [f'integration.dt="{dt!r} s"']


def run(args) -> int:
    from sim_server import vehicles

    _check_out(args.out)
    return vehicles.for_scenario(args.scenario).call("run", args)


def _check_out(out) -> None:
    """--out is checked before flying: a run of a minute must not end with "cannot write"."""
    import os

    from sim_server.cli.errors import UserError
    if not out:
        return
    folder = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(folder):
        raise UserError(f"--out {out}: no folder {folder} to write into", 3)
    if os.path.isdir(out):
        raise UserError(f"--out {out}: is a folder (give a file name ending in .csv or "
                        ".msgpack)", 3)


def run_glider(args) -> int:
    """`udoftt run` for the re-entry glider (and the NESC rigid body)."""
    from sim_server.cli.errors import UserError
    from sim_server.cli.run_outputs import fly_to_outputs

    overrides = list(args.set) + dt_overrides(args.scenario, args.set, args.dt)
    script = None
    if args.script:
        from sim_server.script import ScriptError, read_script
        try:
            script = read_script(args.script)      # a bad line: exit 2 before anything flies
        except ScriptError as e:
            raise UserError(str(e)) from None
        for c in script.commands:
            if c.kind == "mode" and c.mode not in Simulation.GUIDANCE_MODES:
                raise UserError(f"{args.script}:{c.line}: mode {c.mode}: a re-entry flies "
                                f"{' or '.join(Simulation.GUIDANCE_MODES)}")
            if c.kind == "burn":
                raise UserError(f"{args.script}:{c.line}: burn: a re-entry glider has no "
                                "retro-rockets (a mission's glider phases do)")
            if c.at_event is not None and c.at_event not in schema.EVENT_NAMES:
                raise UserError(f"{args.script}:{c.line}: {c.at_event.replace('_', ' ')}: a "
                                "mission's event; a re-entry raises first altitude minimum "
                                "and first altitude maximum")
    sc = load_scenario(args.scenario, overrides)
    doc = resolved_document(args.scenario, overrides)
    out = args.out
    if out and not (out.endswith(".csv") or out.endswith(".msgpack")):
        raise UserError(f"--out {out}: expected a file name ending in .csv or .msgpack")
    if args.every <= 0 or not math.isfinite(args.every):
        raise UserError(f"--every: expected a positive number of seconds, got {args.every}")

    try:
        sim = Simulation(sc)
    except ValueError as e:
        raise UserError(f"{sc.source_path or sc.name}: {e}") from None
    fly_to_outputs(sim, sc, doc, out, script, args.every, _csv_row)

    m = sc.model
    print(f"{sc.name}: {sc.title}")
    shape = "wgs84" if m.shape == "wgs84" else f"{m.shape} R0 {m.radius_ft:,.0f} ft"
    print(f"model: {m.formulation}, {shape}, rotation "
          f"{'on' if m.rotation else 'off'}, gravity {m.gravity}, atmosphere {m.atmosphere}"
          + (f", simplifications {', '.join(m.simplifications)}" if m.simplifications else "")
          + (", omit_transport_vertical" if m.omit_transport_vertical else ""))
    print(f"dt {sc.integration.dt_s:g} s, {sim.step_index:,} steps, ended: {sim.end_reason}")
    print()
    for line in event_table(sim):
        print(line)
    for line in mach_floor_lines(sim):
        print(line)
    sys.stdout.flush()
    return 0


def mach_floor_lines(sim) -> list[str]:
    """A note per `mach_floor` event: below it the glider's coefficients are held, not the
    report's (docs/model/reentry.md 13.4.12)."""
    return [f"note: Mach {e.data['mach']:.4f} < {e.data['floor']:g} at t {e.t_s:,.2f} s, "
            f"{e.data['alt_ft']:,.0f} ft: the trimmed aerodynamics are held at M = "
            f"{e.data['floor']:g} from here on" for e in sim.events if e.kind == "mach_floor"]
