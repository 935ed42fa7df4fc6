"""``seacd run``: one scenario with one strategy; a table, or one JSON object."""

from __future__ import annotations

import argparse
import sys

from seacd_drake.cli.checks import FIGURE_SUFFIXES, output_file
from seacd_drake.cli.common import (
    EXIT_OK,
    EXIT_RUN_FAILED,
    add_scenario_args,
    check_strategy,
    print_json,
    scenario_from_args,
)


def add_run_parser(sub) -> None:
    p = sub.add_parser(
        "run",
        help="simulate one scenario with one strategy (table, JSON, plot)",
        description="simulate one scenario with one strategy: metrics "
        "as a table or JSON, optionally a plot",
    )
    add_scenario_args(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--plot",
        metavar="FILE.png",
        help="figure of arm/motor position and error (.png, .pdf or .svg)",
    )
    p.set_defaults(func=_cmd_run)


def _cmd_run(args: argparse.Namespace) -> int:
    from seacd_drake.report.tables import METRIC_COLUMNS, markdown
    from seacd_drake.simulation.experiment import simulate

    if args.plot:
        output_file("--plot", args.plot, FIGURE_SUFFIXES)
    scenario = scenario_from_args(args)
    check_strategy(args.strategy)
    print(
        f"running {scenario.kind} / {args.strategy} for {scenario.simulation.duration:g} s ...",
        file=sys.stderr,
        flush=True,
    )
    run = simulate(scenario, args.strategy)
    summary = run.summary()
    if args.plot:
        from seacd_drake.report.plots import plot_response

        path = plot_response([run], args.plot, f"{scenario.kind}: {args.strategy}")
        print(f"wrote {path}", file=sys.stderr)
    if args.json:
        print_json(summary)
    else:
        print(markdown([summary], [("strategy", "strategy"), *METRIC_COLUMNS]), end="")
        print(f"simulated in {summary['sim_wall_s']:.3f} s wall", file=sys.stderr)
    if run.status != "ok":
        print(f"seacd: run failed: {run.error}", file=sys.stderr)
        return EXIT_RUN_FAILED
    return EXIT_OK
