"""``seacd bench``: every strategy on every scenario: table, plots, diagrams."""

from __future__ import annotations

import argparse
import sys

from seacd_drake.cli.common import EXIT_OK, EXIT_RUN_FAILED


def add_bench_parser(sub) -> None:
    p = sub.add_parser("bench", help="every strategy on every scenario: table, plots, diagrams")
    p.add_argument("--out", default="results/bench", help="output folder (default results/bench)")
    p.add_argument("--full", action="store_true",
                   help="also the slow parts: five seeds where a scenario has a seed, "
                        "the offline optimum's curve on ideal")
    p.add_argument("--scenario", dest="scenarios", action="append", metavar="KIND",
                   help="only this scenario (repeatable; default all)")
    p.add_argument("--strategy", dest="strategies", action="append", metavar="NAME",
                   help="only this strategy: a name, FILE.py:FACTORY or module:FACTORY "
                        "(repeatable; default all)")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   metavar="KEY=VALUE",
                   help="set a field in every scenario that has it (e.g. duration=8)")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes (default: one per core; 1 runs in-process)")
    p.set_defaults(func=_cmd_bench)


def _cmd_bench(args: argparse.Namespace) -> int:
    from seacd_drake.studies.bench import run_bench
    from seacd_drake.studies.workers import terminate_as_interrupt

    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers = {args.workers} is out of range: accepted >= 1")
    terminate_as_interrupt()
    report = run_bench(args.out, scenarios=args.scenarios, strategies=args.strategies,
                       overrides=args.overrides, full=args.full, workers=args.workers)
    print(report.table, end="")
    counts = {s: sum(o.status == s for o in report.outcomes) for s in ("ok", "skipped", "error")}
    print(f"bench: {counts['ok']} runs ok, {counts['skipped']} skipped, "
          f"{counts['error']} failed in {report.wall_s:.1f} s; wrote {args.out}/results.md, "
          f"results.csv, figures/, diagrams/", file=sys.stderr)
    return EXIT_OK if counts["error"] == 0 else EXIT_RUN_FAILED

