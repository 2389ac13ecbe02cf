"""`udoftt verify seed|nesc|boost|all`: compare against published results."""
from __future__ import annotations

import sys
from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser("verify", help="compare against the published tables",
                       description="Fly the published cases and print ours / published / "
                       "tolerance / pass for every number. Writes nothing unless --report DIR "
                       "is given (the repository's own docs/validation pages are made with "
                       "--report docs/validation from its root). Exit 1 on any failure.")
    p.add_argument("what", choices=["seed", "nesc", "boost", "all"],
                   help="seed: the 1962 report's tables; nesc: NASA's check cases; boost: Martinsen")
    p.add_argument("--report", "--docs", dest="report", metavar="DIR", default=None,
                   help="also write the markdown report (seed.md, nesc.md) and its plots to DIR "
                   "(created if missing); plots need matplotlib (pip install 'udoftt[docs]')")
    p.add_argument("--no-plots", action="store_true", help="with --report: skip the plots")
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
            failed |= verify_boost()
    return 1 if failed else 0


def _report_dir(args) -> Path | None:
    """The --report folder, or None; the matplotlib check is said once, not hidden."""
    if args.report is None:
        return None
    if not args.no_plots and not plotting_available():
        print("verify: matplotlib is not installed, so the report has no plots "
              "(pip install 'udoftt[docs]', or pass --no-plots to silence this)", file=sys.stderr)
    return Path(args.report)


def plotting_available() -> bool:
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return False
    return True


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
    where = _report_dir(args)
    if where is not None:
        md = write_seed_report(rep, where, plots=not args.no_plots)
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
    where = _report_dir(args)
    if where is not None:
        md = nesc.write_nesc_report(rep, where, plots=not args.no_plots)
        print(f"wrote {md}")
    return rep.failed
