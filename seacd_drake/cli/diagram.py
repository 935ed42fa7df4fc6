"""``seacd diagram``: the built Drake Diagram as Graphviz DOT (and SVG/PNG)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from seacd_drake.cli.common import EXIT_OK, add_scenario_args, check_strategy, scenario_from_args


def add_diagram_parser(sub) -> None:
    p = sub.add_parser("diagram", help="the Drake Diagram as Graphviz DOT (and SVG/PNG)")
    add_scenario_args(p)
    p.add_argument("--out", required=True, help="output file (.dot, .svg or .png)")
    p.add_argument("--depth", type=int, default=2, help="subsystem depth to draw")
    p.set_defaults(func=_cmd_diagram)


def _cmd_diagram(args: argparse.Namespace) -> int:
    from seacd_drake.diagrams import build
    from seacd_drake.report.drawing import write_diagram

    scenario = scenario_from_args(args)
    check_strategy(args.strategy)
    written = write_diagram(build(scenario, args.strategy), Path(args.out), args.depth)
    if len(written) == 1:
        print("graphviz `dot` not found: wrote DOT only "
              "(apt-get install graphviz for SVG/PNG)", file=sys.stderr)
    for path in written:
        print(path)
    return EXIT_OK
