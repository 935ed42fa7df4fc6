"""`seacd`: simulate a series elastic actuator with controllable damping and
benchmark the controllers of its damper.

Each command is one module of this package with an ``add_*_parser``; adding a
command is one module and one line in :data:`COMMANDS`. Exit status and
output conventions: :mod:`seacd_drake.cli.common`.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

from seacd_drake.cli.analyze import add_analyze_parser
from seacd_drake.cli.animate import add_animate_parser
from seacd_drake.cli.bench import add_bench_parser
from seacd_drake.cli.common import EXIT_BAD_INPUT, EXIT_OK, OneLineParser, UsageError
from seacd_drake.cli.compare import add_compare_parser
from seacd_drake.cli.diagram import add_diagram_parser
from seacd_drake.cli.optimal import add_optimal_parser
from seacd_drake.cli.reproduce import add_reproduce_parser
from seacd_drake.cli.run import add_run_parser
from seacd_drake.cli.sweep import add_sweep_parser

COMMANDS: list[Callable] = [add_run_parser, add_reproduce_parser, add_diagram_parser,
                            add_analyze_parser, add_bench_parser, add_sweep_parser,
                            add_animate_parser, add_optimal_parser, add_compare_parser]


def make_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="seacd", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    for add in COMMANDS:
        add(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    try:
        args = make_parser().parse_args(argv)
        return args.func(args)
    except UsageError as err:
        print(str(err), file=sys.stderr)
        return EXIT_BAD_INPUT
    except ValueError as err:  # ConfigError and friends: bad input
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
