"""`udoftt montecarlo SCENARIO --runs N --dispersions FILE --seed S --out DIR`: a dispersion
campaign in fast time on a local process pool or a dask.distributed cluster (docs/dispersion-campaigns.md).
"""
from __future__ import annotations

import json
import os
import sys


def add_parser(sub) -> None:
    p = sub.add_parser("montecarlo", help="fly a Monte Carlo dispersion campaign",
                       description="Fly N runs of a scenario with dispersed values (a TOML "
                       "dispersion file keyed by --set keys), on a local process pool or a dask "
                       "cluster; writes the outcome table, the summary and pictures to --out.")
    p.add_argument("scenario", nargs="?", help="shipped scenario name (case3) or a .toml file "
                   "(with --resume DIR: taken from the campaign)")
    p.add_argument("--runs", type=int, metavar="N", help="number of dispersed runs")
    p.add_argument("--dispersions", metavar="FILE", help="TOML dispersion file")
    p.add_argument("--seed", type=int, metavar="S", help="campaign seed (run i's draws come from "
                   "the seed and i only)")
    p.add_argument("--dt", type=float, metavar="S", help="integration step in seconds, as for run "
                   "(a boost: integration.dt, at most 0.1 s)")
    p.add_argument("--workers", type=int, metavar="K", help="local worker processes "
                   "(default: the number of CPUs)")
    p.add_argument("--cluster", metavar="tcp://HOST:8786", help="a dask.distributed scheduler "
                   "(pip install 'udoftt[cluster]')")
    p.add_argument("--out", metavar="DIR", help="campaign folder")
    p.add_argument("--resume", nargs="?", const=True, default=None, metavar="DIR",
                   help="continue the campaign in DIR (or in --out) without redoing its runs")
    p.add_argument("--sample-every", type=float, default=1.0, metavar="S",
                   help="sim-time interval of the samples the peaks are taken from (default 1 s)")
    p.add_argument("--kernel", choices=("python", "numba"),
                   help="stepping kernel in every worker (default: $UDOFTT_KERNEL, else numba "
                   "when installed; the same bits either way)")
    p.add_argument("--no-pictures", action="store_true", help="skip the PNGs and the .rrd")
    p.set_defaults(func=run)


def _campaign_from(args):
    """The Campaign this command asks for (with --resume DIR alone, the folder's)."""
    from sim_server.cli.errors import UserError
    from sim_server.montecarlo.campaign import Campaign

    if isinstance(args.resume, str):
        if args.out and os.path.abspath(args.out) != os.path.abspath(args.resume):
            raise UserError(f"--resume {args.resume} and --out {args.out}: two folders")
        args.out = args.resume
        cfg_path = os.path.join(args.out, "campaign.json")
        if args.scenario is None:
            try:
                with open(cfg_path) as fh:
                    old = json.load(fh)
            except (OSError, json.JSONDecodeError):
                raise UserError(f"{cfg_path}: no campaign to resume") from None
            old["base_items"] = tuple(old["base_items"])
            if args.runs is not None:
                old["runs"] = args.runs
            return Campaign(**old), True
    resume = args.resume is not None
    for opt, value in (("SCENARIO", args.scenario), ("--runs", args.runs),
                       ("--dispersions", args.dispersions), ("--seed", args.seed),
                       ("--out", args.out)):
        if value is None:
            raise UserError(f"montecarlo: {opt} is required")
    if args.runs < 1:
        raise UserError(f"--runs: expected at least 1, got {args.runs}")
    if args.seed < 0:
        raise UserError(f"--seed: expected a non-negative integer, got {args.seed}")
    if not args.sample_every > 0:
        raise UserError(f"--sample-every: expected a positive number of seconds, got "
                        f"{args.sample_every}")
    from sim_server import vehicles
    from sim_server.cli.run_cmd import dt_overrides

    try:
        with open(args.dispersions) as fh:
            text = fh.read()
    except OSError as e:
        raise UserError(f"{args.dispersions}: {e.strerror}") from None
    except UnicodeDecodeError:
        raise UserError(f"{args.dispersions}: not a text file") from None
    if vehicles.for_scenario(args.scenario) is vehicles.BOOST:
        # the boost steps one step a frame: --dt is its integration.dt alone
        base = () if args.dt is None else (f'integration.dt="{args.dt!r} s"',)
    else:
        base = tuple(dt_overrides(args.scenario, (), args.dt))
    return Campaign(args.scenario, args.runs, args.seed, args.dispersions, text, base,
                    float(args.sample_every)), resume


def _load_dispersions(campaign):
    """The campaign's dispersions, checked against its scenario (exit 2 on any problem)."""
    import tempfile

    from sim_server.cli.errors import UserError
    from sim_server.montecarlo.dispersions import DispersionError, load_dispersions

    path = campaign.dispersions_path
    try:
        with open(path) as fh:
            same = fh.read() == campaign.dispersions_text
    except OSError:
        same = False
    try:
        if same:
            return load_dispersions(path, campaign.scenario)
        # resumed from the folder: the text recorded there, under the file's name
        with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as fh:
            fh.write(campaign.dispersions_text)
        try:
            d = load_dispersions(fh.name, campaign.scenario)
            return type(d)(path, d.items, d.cholesky)
        finally:
            os.unlink(fh.name)
    except DispersionError as e:
        raise UserError(str(e)) from None


def run(args) -> int:
    from sim_server.cli.errors import UserError
    from sim_server.montecarlo import campaign as mc
    from sim_server.scenario.loader import load_scenario

    camp, resume = _campaign_from(args)
    if args.workers is not None and args.workers < 1:
        raise UserError(f"--workers: expected at least 1, got {args.workers}")
    if args.workers is not None and args.cluster:
        raise UserError("--workers and --cluster: the cluster has its own workers")
    from sim_server import vehicles

    boost = vehicles.for_scenario(camp.scenario) is vehicles.BOOST
    if boost:
        from sim_server.boost.scenario import BoostScenarioError
        from sim_server.boost.serving import boost_scenario

        try:
            scenario = boost_scenario(camp.scenario, list(camp.base_items))[1]
        except BoostScenarioError as e:
            raise UserError(str(e)) from None
    else:
        scenario = load_scenario(camp.scenario, list(camp.base_items))   # exit 2 if bad
    dispersions = _load_dispersions(camp)
    try:
        done = mc.prepare_folder(args.out, camp, resume)
    except mc.CampaignMismatch as e:
        raise UserError(str(e)) from None
    except OSError as e:
        raise UserError(f"--out {args.out}: {e.strerror}", code=3) from None

    if args.cluster:
        try:
            executor, close, workers = mc.dask_executor(args.cluster)
        except ImportError:
            raise UserError("--cluster needs dask.distributed: pip install 'udoftt[cluster]'",
                            code=3) from None
        except OSError as e:
            raise UserError(f"--cluster {args.cluster}: {e}", code=3) from None
        where = f"dask scheduler {args.cluster}"
    else:
        workers = args.workers or os.cpu_count() or 1
        executor = mc.local_executor(workers)
        close = None
        where = f"{workers} local worker{'s' if workers != 1 else ''}"
    already = sum(1 for i in done if i != mc.NOMINAL and i < camp.runs)
    print(f"{camp.scenario}: {camp.runs} runs, seed {camp.seed}, {len(dispersions.items)} "
          f"dispersed values, on {where}" + (f" ({already} already done)" if already else ""))
    sys.stdout.flush()
    progress = mc.Progress(camp.runs, already)

    def stop_note(n):
        progress.close()
        print(f"udoftt: stopping: finishing the {n} run(s) in flight (Ctrl-C again to drop "
              "them)", file=sys.stderr)

    interrupted = False
    try:
        completed = mc.fly_campaign(camp, dispersions, executor, args.out, done, progress,
                                    stop_note, kernel=args.kernel, workers=workers)
        interrupted = not completed
    finally:
        if interrupted:
            mc.drop_workers(executor)
        else:
            executor.shutdown(wait=True)
        if close is not None:
            close()
    progress.close()
    (_write_boost_results if boost else _write_results)(args, camp, dispersions, done, scenario)
    if interrupted:
        n = sum(1 for i in done if i != mc.NOMINAL)
        print(f"udoftt: interrupted: {n} of {camp.runs} runs kept in {args.out}; continue "
              f"with: udoftt montecarlo --resume {args.out}", file=sys.stderr)
        return 130
    return 0


def _write_tables(args, camp, done, rows, summary):
    """runs.csv, summary.json and summary.txt, and the lines printed after a campaign; the
    nominal run (None when it failed)."""
    from sim_server.montecarlo import campaign as mc
    from sim_server.montecarlo import summary as sm

    nominal = done.get(mc.NOMINAL)
    if nominal is not None and "error" in nominal:
        print(f"udoftt: the nominal run failed: {nominal['error']}", file=sys.stderr)
    table = os.path.join(args.out, "runs.csv")
    sm.write_table(table, rows)
    with open(os.path.join(args.out, "summary.json"), "w") as fh:
        json.dump(summary, fh, indent=1)
    lines = sm.summary_lines(summary)
    with open(os.path.join(args.out, "summary.txt"), "w") as fh:
        fh.write("\n".join(lines) + "\n")
    for line in lines:
        print(line)
    print(f"table: {table}")
    failed = [r for r in rows if r["end_reason"] == "error"]
    for r in failed[:5]:
        print(f"run {r['run']} failed: {r['error']}")
    if rows:
        r = rows[0]
        print(f"re-fly run {r['run']} alone: udoftt run {camp.scenario} {r['set']}")
    return None if nominal is None or "error" in nominal else nominal


def _write_boost_results(args, camp, dispersions, done, scenario) -> None:
    from sim_server.montecarlo import summary as sm

    rows = [r for r in sm.boost_table_rows(done, dispersions) if r["run"] < camp.runs]
    summary = sm.boost_summarize(rows, camp.runs)
    nominal = _write_tables(args, camp, done, rows, summary)
    if args.no_pictures or not rows or nominal is None:
        return
    from instruments import montecarlo_boost_pictures as pics

    try:
        paths = pics.write_pngs(args.out, rows, summary, nominal, scenario)
        print("pictures: " + ", ".join(paths))
    except ImportError:
        print("pictures: matplotlib is not installed, no PNGs (pip install 'udoftt[plots]')")
    rrd = os.path.join(args.out, "campaign.rrd")
    pics.write_rrd(rrd, rows, summary, nominal, scenario)
    print(f"rerun: {rrd} (rerun {rrd})")


def _write_results(args, camp, dispersions, done, scenario) -> None:
    from sim_server.dynamics.production import glider_planet
    from sim_server.montecarlo import summary as sm

    rows = [r for r in sm.table_rows(done, dispersions, glider_planet(scenario.model))
            if r["run"] < camp.runs]
    summary = sm.summarize(rows, camp.runs)
    nominal = _write_tables(args, camp, done, rows, summary)
    if args.no_pictures or not rows or nominal is None:
        return
    from instruments import montecarlo_pictures as pics

    traces = [done[r["run"]]["trace"] for r in rows if "trace" in done[r["run"]]]
    try:
        paths = pics.write_pngs(args.out, rows, summary, nominal, traces, scenario)
        print("pictures: " + ", ".join(paths))
    except ImportError:
        print("pictures: matplotlib is not installed, no PNGs (pip install 'udoftt[plots]')")
    rrd = os.path.join(args.out, "campaign.rrd")
    pics.write_rrd(rrd, rows, summary, nominal, traces, scenario)
    print(f"rerun: {rrd} (rerun {rrd})")
