"""`seacd`: simulate a series elastic actuator with controllable damping
(SEA-CD) and compare the controllers of its damper.

Each command is one module of this package with an ``add_*_parser``; adding a
command is one module and one line in :data:`COMMANDS`. Exit status and
output conventions: :mod:`seacd_drake.cli.common`; option checks:
:mod:`seacd_drake.cli.checks`.
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Callable

from seacd_drake.cli.analyze import add_analyze_parser
from seacd_drake.cli.animate import add_animate_parser
from seacd_drake.cli.bench import add_bench_parser
from seacd_drake.cli.common import EXIT_BAD_INPUT, EXIT_OK, OneLineParser, UsageError
from seacd_drake.cli.compare import add_compare_parser
from seacd_drake.cli.design import add_design_parser
from seacd_drake.cli.diagram import add_diagram_parser
from seacd_drake.cli.fields import add_fields_parser
from seacd_drake.cli.optimal import add_optimal_parser
from seacd_drake.cli.reproduce import add_reproduce_parser
from seacd_drake.cli.run import add_run_parser
from seacd_drake.cli.sweep import add_sweep_parser

COMMANDS: list[Callable] = [
    add_run_parser,
    add_fields_parser,
    add_reproduce_parser,
    add_diagram_parser,
    add_analyze_parser,
    add_bench_parser,
    add_sweep_parser,
    add_animate_parser,
    add_optimal_parser,
    add_compare_parser,
    add_design_parser,
]

BLURB = """\
Simulate a series elastic actuator whose damper can change strength during
motion (SEA-CD), and compare the strategies that drive its damper: passive,
locked, the thesis' bang-bang and trajectory-aware controls, a clipped LQR
and an MPC, on four scenarios (an ideal joint, an impact, an MR damper and
the physical test bed). Results are tables, JSON, CSV and figures.
"""

EPILOG = """\
start with:  seacd run --scenario ideal --strategy bang-bang
             seacd run --help          (the scenarios and strategies)
             seacd fields --scenario ideal   (every --set field)
exit status: 0 ok, 2 bad input (one line on stderr), 3 a run failed
"""


def version() -> str:
    """The installed distribution's version (``unknown`` when run from a
    source tree that was never installed)."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as dist_version

    try:
        return dist_version("seacd-drake")
    except PackageNotFoundError:
        return "unknown"


class _WideHelp(argparse.RawDescriptionHelpFormatter):
    """Help text as written, the command names in a column wide enough for
    ``reproduce`` (so each command's summary stays on its line)."""

    def __init__(self, prog: str) -> None:
        super().__init__(prog, max_help_position=16, width=80)
        self._action_max_length = 14


def make_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="seacd", description=BLURB, epilog=EPILOG, formatter_class=_WideHelp
    )
    parser.add_argument("--version", action="version", version=f"seacd {version()}")
    parser.add_argument(
        "--verbose", action="store_true", help="also print Drake's informational log lines"
    )
    sub = parser.add_subparsers(
        dest="command", required=True, parser_class=OneLineParser, metavar="COMMAND"
    )
    for add in COMMANDS:
        add(sub)
    return parser


def configure_logging(verbose: bool) -> None:
    """Drake's INFO lines only under ``--verbose``; its warnings always. The
    package's own notes (studies and reports log, never print) go to stderr
    as plain lines."""
    logging.getLogger("drake").setLevel(logging.INFO if verbose else logging.WARNING)
    package = logging.getLogger("seacd_drake")
    if not package.handlers:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(message)s"))
        package.addHandler(handler)
        package.propagate = False
    package.setLevel(logging.INFO)


def main(argv: list[str] | None = None) -> int:
    try:
        args = make_parser().parse_args(argv)
        configure_logging(args.verbose)
        return args.func(args)
    except UsageError as err:
        print(str(err).splitlines()[0], file=sys.stderr)
        return EXIT_BAD_INPUT
    except ValueError as err:  # ConfigError, PathError and friends: bad input
        print(f"seacd: error: {str(err).splitlines()[0]}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("seacd: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # stdout closed early (e.g. piped into head)
        sys.stderr.close()
        return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
