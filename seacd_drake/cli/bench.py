"""``seacd bench``: every strategy on every scenario: table, plots, diagrams."""

from __future__ import annotations

import argparse
import sys

from seacd_drake.cli.checks import MAX_WORKERS, integer, output_dir
from seacd_drake.cli.common import EXIT_OK, EXIT_RUN_FAILED, choices_text


def add_bench_parser(sub) -> None:
    p = sub.add_parser(
        "bench",
        help="the main job: every strategy on every scenario, all outputs",
        description="the main job: every strategy on every scenario; "
        "table, CSV, figures and diagrams",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=choices_text("scenario", False) + "\n\n" + choices_text("strategy", False),
    )
    p.add_argument("--out", default="results/bench", help="output folder (default results/bench)")
    p.add_argument(
        "--full",
        action="store_true",
        help="also the slow parts: five seeds where a scenario has a seed, "
        "the offline optimum's curve on ideal",
    )
    p.add_argument(
        "--scenario",
        dest="scenarios",
        action="append",
        metavar="KIND",
        help="only this scenario (repeatable; default all)",
    )
    p.add_argument(
        "--strategy",
        dest="strategies",
        action="append",
        metavar="NAME",
        help="only this strategy: a name, FILE.py:FACTORY or module:FACTORY "
        "(repeatable; default all)",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="set a field in every scenario that has it (e.g. duration=8)",
    )
    p.add_argument(
        "--workers",
        type=integer(ge=1, le=MAX_WORKERS),
        default=None,
        help=f"worker processes, 1 to {MAX_WORKERS} (default: one per core; 1 runs in-process)",
    )
    p.set_defaults(func=_cmd_bench)


def _cmd_bench(args: argparse.Namespace) -> int:
    from seacd_drake.studies.bench import run_bench
    from seacd_drake.studies.workers import terminate_as_interrupt

    output_dir("--out", args.out)
    terminate_as_interrupt()
    report = run_bench(
        args.out,
        scenarios=args.scenarios,
        strategies=args.strategies,
        overrides=args.overrides,
        full=args.full,
        workers=args.workers,
    )
    print(report.table, end="")
    from seacd_drake.report.drawing import graphviz_available

    if not graphviz_available():
        dots = sum(p.suffix == ".dot" for p in report.files)
        print(
            f"bench: Graphviz `dot` not found: wrote {dots} diagrams as DOT source only "
            f"in {args.out}/diagrams/, no SVG (apt-get install graphviz)",
            file=sys.stderr,
        )
    counts = {s: sum(o.status == s for o in report.outcomes) for s in ("ok", "skipped", "error")}
    print(
        f"bench: {counts['ok']} runs ok, {counts['skipped']} skipped, "
        f"{counts['error']} failed in {report.wall_s:.1f} s; wrote {args.out}/results.md, "
        f"results.csv, figures/, diagrams/",
        file=sys.stderr,
    )
    return EXIT_OK if counts["error"] == 0 else EXIT_RUN_FAILED
