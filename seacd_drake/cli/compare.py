"""``seacd compare``: every strategy on one scenario, one table, one overlay plot."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from seacd_drake.cli.common import EXIT_OK, add_scenario_args, scenario_from_args


def add_compare_parser(sub) -> None:
    p = sub.add_parser("compare", help="all strategies on one scenario: table and plot")
    add_scenario_args(p, strategy=False)
    p.add_argument("--out", default=None, help="output folder (default results/compare-NAME)")
    p.add_argument("--strategy", dest="strategies", action="append", metavar="NAME",
                   help="only this strategy: a name, FILE.py:FACTORY or module:FACTORY "
                        "(repeatable; default passive, locked, bang-bang, trajectory-aware, mpc)")
    p.add_argument("--no-optimal", action="store_true", help="skip the offline optimum")
    p.add_argument("--optimal-step", type=float, default=2e-3,
                   help="grid of the optimal schedule, s")
    p.set_defaults(func=_cmd_compare)


def _cmd_compare(args: argparse.Namespace) -> int:
    from seacd_drake.studies.compare import COMPARED, write_compare

    scenario = scenario_from_args(args)
    out = Path(args.out or Path("results") / f"compare-{scenario.kind}")
    table = write_compare(scenario, out, with_optimal=not args.no_optimal,
                          optimal_step=args.optimal_step,
                          strategies=args.strategies or COMPARED,
                          progress=lambda m: print(m, file=sys.stderr, flush=True))
    print(table, end="")
    print(f"wrote {out}/compare.md, compare.csv and compare.png", file=sys.stderr)
    return EXIT_OK
