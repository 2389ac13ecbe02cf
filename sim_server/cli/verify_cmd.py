"""`udoftt verify seed|nesc|boost|all`: compare against published results."""
from __future__ import annotations

import sys
from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser("verify", help="compare against the published tables",
                       description="Fly the published cases and print ours / published / "
                       "tolerance / pass for every number; write docs/validation/*.md with plots. "
                       "Exit 1 on any failure.")
    p.add_argument("what", choices=["seed", "nesc", "boost", "all"],
                   help="seed: the 1962 report's tables; nesc: NASA's check cases; boost: Martinsen")
    p.add_argument("--docs", default="docs/validation", metavar="DIR",
                   help="where to write the markdown report and plots (default docs/validation)")
    p.add_argument("--no-plots", action="store_true", help="skip the plots")
    p.add_argument("--data", metavar="DIR",
                   help="nesc: folder of the NESC reference trajectories (default: "
                   "$UDOFTT_NESC_DATA, else the repository's 1-s copy in tests/data/nesc)")
    p.set_defaults(func=run)


def run(args) -> int:
    failed = False
    todo = ["seed", "nesc", "boost"] if args.what == "all" else [args.what]
    for what in todo:
        if what == "seed":
            failed |= _seed(args)
        elif what == "nesc":
            failed |= _nesc(args)
        else:
            from sim_server.cli.boost_run import verify_boost
            failed |= verify_boost(Path(args.docs))
    return 1 if failed else 0


def _seed(args) -> bool:
    from sim_server.verify.checks import format_table
    from sim_server.verify.report import write_seed_report
    from sim_server.verify.seed import run_seed

    tty = sys.stderr.isatty()
    rep = run_seed(progress=(lambda m: print(f"\r{m:40}", end="", file=sys.stderr)) if tty else None)
    if tty:
        print("\r" + " " * 40 + "\r", end="", file=sys.stderr)
    for line in format_table(rep.checks):
        print(line)
    n_fail = sum(c.failed for c in rep.checks)
    n_rep = sum(c.status == "reported" for c in rep.checks)
    from sim_server.verify.seed import mach_floor_notes
    for note in mach_floor_notes(rep.flights):
        print(f"mach floor: {note}")
    print(f"\nseed: {len(rep.checks)} numbers, {n_fail} failed, {n_rep} reported (suspect cells)")
    md = write_seed_report(rep, Path(args.docs), plots=not args.no_plots)
    print(f"wrote {md}")
    return n_fail > 0


def _nesc(args) -> bool:
    from sim_server.cli.errors import UserError
    from sim_server.verify import nesc

    data = getattr(args, "data", None)
    if data is not None and not nesc.cases_with_data(Path(data)):
        raise UserError(f"--data {data}: no NESC case folders (Atmos_NN_*/Atmos_NN_sim_KK.csv) "
                        "found there")
    tty = sys.stderr.isatty()
    try:
        rep = nesc.run_nesc(data, progress=(lambda m: print(f"\r{m:40}", end="", file=sys.stderr))
                            if tty else None)
    except FileNotFoundError as e:
        raise UserError(f"verify nesc: {e}; pass --data DIR", code=3) from None
    if tty:
        print("\r" + " " * 40 + "\r", end="", file=sys.stderr)
    for line in nesc.format_lines(rep):
        print(line)
    n_fail = sum(not c.passed for c in rep.cases)
    print(f"\nnesc: {len(rep.cases)} cases with data ({rep.data_dir}), {n_fail} failed")
    md = nesc.write_nesc_report(rep, Path(args.docs), plots=not args.no_plots)
    print(f"wrote {md}")
    return rep.failed
