"""``seacd diagram``: the built Drake Diagram as Graphviz DOT (and SVG/PNG)."""

from __future__ import annotations

import argparse
import sys

from seacd_drake.cli.checks import integer, output_file
from seacd_drake.cli.common import EXIT_OK, add_scenario_args, check_strategy, scenario_from_args

#: what ``--out`` may end in
DIAGRAM_SUFFIXES = (".dot", ".svg", ".png")


def add_diagram_parser(sub) -> None:
    p = sub.add_parser(
        "diagram",
        help="draw a scenario's block diagram (Graphviz DOT, SVG, PNG)",
        description="draw the block diagram of a scenario and strategy (Graphviz DOT, SVG, PNG)",
    )
    add_scenario_args(p)
    p.add_argument(
        "--out",
        required=True,
        metavar="FILE",
        help="output file: .dot, .svg or .png (SVG and PNG need Graphviz; "
        "the DOT source is written beside them)",
    )
    p.add_argument(
        "--depth",
        type=integer(ge=1, le=10),
        default=2,
        help="subsystem depth to draw, 1 to 10 (default 2)",
    )
    p.set_defaults(func=_cmd_diagram)


def _cmd_diagram(args: argparse.Namespace) -> int:
    from seacd_drake.diagrams import build
    from seacd_drake.report.drawing import graphviz_available, write_diagram

    out = output_file("--out", args.out, DIAGRAM_SUFFIXES)
    scenario = scenario_from_args(args)
    check_strategy(args.strategy)
    written = write_diagram(build(scenario, args.strategy), out, args.depth)
    if out.suffix.lower() != ".dot" and not graphviz_available():
        print(
            f"Graphviz `dot` not found: wrote {written[0]} (the DOT source) instead of "
            f"{out} (apt-get install graphviz for SVG/PNG)",
            file=sys.stderr,
        )
    for path in written:
        print(path)
    return EXIT_OK
