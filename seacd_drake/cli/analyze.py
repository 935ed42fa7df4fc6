"""``seacd analyze``: modes and frequency responses of a scenario's plant.

Drake ``Linearize`` of the plant in slip with a fixed damping
(:mod:`seacd_drake.analysis.linearization`). A scenario that cannot be linearized
(Coulomb friction, free play) exits 2 with the reason.
"""

from __future__ import annotations

import sys

from seacd_drake.cli.checks import FIGURE_SUFFIXES, output_file
from seacd_drake.cli.common import EXIT_OK, add_scenario_args, print_json, scenario_from_args
from seacd_drake.report.modes_table import modes_markdown


def add_analyze_parser(sub) -> None:
    p = sub.add_parser(
        "analyze",
        help="vibration modes and Bode plots of a scenario's plant",
        description="the plant's vibration modes and frequency "
        "response (Bode plots) at several damping levels",
    )
    add_scenario_args(p, strategy=False)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--plot",
        metavar="FILE.png",
        help="Bode figure of several damping levels (.png, .pdf or .svg)",
    )
    p.set_defaults(func=_cmd_analyze)


def _cmd_analyze(args) -> int:
    from seacd_drake.analysis.linearization import analyze

    if args.plot:
        output_file("--plot", args.plot, FIGURE_SUFFIXES)
    analysis = analyze(scenario_from_args(args))
    if args.plot:
        from seacd_drake.report.frequency_plots import plot_bode

        print(f"wrote {plot_bode(analysis, args.plot)}", file=sys.stderr)
    if args.json:
        print_json(analysis.summary())
    else:
        print(modes_markdown(analysis), end="")
    return EXIT_OK
