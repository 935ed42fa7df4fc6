"""``seacd compare``: every strategy on one scenario, one table, one overlay plot."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from seacd_drake.cli.checks import number, output_dir
from seacd_drake.cli.common import EXIT_OK, add_scenario_args, scenario_from_args


def add_compare_parser(sub) -> None:
    p = sub.add_parser(
        "compare",
        help="every strategy and the optimum on one scenario: table, plot",
        description="every strategy (and the offline optimum) on "
        "one scenario: table and overlay plot",
    )
    add_scenario_args(p, strategy=False)
    p.add_argument("--out", default=None, help="output folder (default results/compare-NAME)")
    p.add_argument(
        "--strategy",
        dest="strategies",
        action="append",
        metavar="NAME",
        help="only this strategy: a name, FILE.py:FACTORY or module:FACTORY "
        "(repeatable; default passive, locked, bang-bang, trajectory-aware, mpc)",
    )
    p.add_argument("--no-optimal", action="store_true", help="skip the offline optimum")
    p.add_argument(
        "--optimal-step",
        type=number(ge=1e-4, le=0.5, unit="s"),
        default=2e-3,
        help="grid of the optimal schedule, s, 0.0001 to 0.5 (default 0.002)",
    )
    p.set_defaults(func=_cmd_compare)


def _cmd_compare(args: argparse.Namespace) -> int:
    from seacd_drake.report.progress import ProgressBar, typical_run_s
    from seacd_drake.studies.compare import COMPARED, planned_runs, write_compare

    scenario = scenario_from_args(args)
    out = output_dir("--out", args.out or Path("results") / f"compare-{scenario.kind}")
    strategies = args.strategies or COMPARED
    names = planned_runs(scenario, strategies, with_optimal=not args.no_optimal)
    duration = scenario.simulation.duration
    bar = ProgressBar(
        len(names),
        f"compare {scenario.kind}",
        expected_s=sum(typical_run_s(scenario.kind, name, duration) for name in names),
    )
    try:
        table = write_compare(
            scenario,
            out,
            with_optimal=not args.no_optimal,
            optimal_step=args.optimal_step,
            progress=bar,
            strategies=strategies,
        )
    finally:
        bar.close()
    print(table, end="")
    print(f"wrote {out}/compare.md, compare.csv and compare.png", file=sys.stderr)
    return EXIT_OK
