"""`udoftt`: the one entry point. Each subcommand lives in its own module under sim_server.cli.

Exit codes (docs/design.md 7): 0 success, 1 a verification or replay mismatch, 2 bad input, 3 a
runtime failure the user can act on. Bad input never prints a traceback.
"""
from __future__ import annotations

import argparse
import sys

from sim_server.cli.errors import UserError
from sim_server.version import __version__


# one module per subcommand group, each with add_parser(sub); absent modules are skipped
SUBCOMMAND_MODULES = ("run_cmd", "verify_cmd", "serve_cmd", "console_cmd", "panel_cmd",
                      "replay_cmd", "demo_cmd", "certs_cmd", "montecarlo_cmd")


class _Parser(argparse.ArgumentParser):
    def error(self, message):          # usage errors: one line, exit 2
        self.print_usage(sys.stderr)
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    import importlib

    p = _Parser(prog="udoftt", description="Re-entry and boost flight-simulator server "
                "(NAVTRADEVCEN 801A, 1962; Martinsen, 1968).")
    p.add_argument("--version", action="version", version=f"udoftt {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in SUBCOMMAND_MODULES:
        try:
            mod = importlib.import_module(f"sim_server.cli.{name}")
        except ModuleNotFoundError as e:
            if e.name != f"sim_server.cli.{name}":
                raise
            continue
        mod.add_parser(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    from sim_server.scenario.loader import ScenarioError

    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    if hasattr(args, "kernel"):
        from sim_server import kernel
        try:
            kernel.select(args.kernel)
        except ValueError as e:           # $UDOFTT_KERNEL misspelt
            print(f"udoftt: {kernel.ENV}: {e}", file=sys.stderr)
            return 2
    try:
        return int(args.func(args) or 0)
    except ScenarioError as e:
        print(f"udoftt: {e}", file=sys.stderr)
        return 2
    except UserError as e:
        print(f"udoftt: {e}", file=sys.stderr)
        return e.code
    except KeyboardInterrupt:
        print("udoftt: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    raise SystemExit(main())
