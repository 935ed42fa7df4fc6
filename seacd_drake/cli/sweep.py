"""``seacd sweep SPEC.yaml``: a grid or random sample of runs, one row each
(CSV or Parquet), on worker processes or a Dask cluster; resumable
(:mod:`seacd_drake.studies.sweep`)."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from seacd_drake.cli.checks import check_sweep_args
from seacd_drake.cli.common import EXIT_OK
from seacd_drake.scenarios import ConfigError
from seacd_drake.studies.sweep import (
    MAX_RUNS,
    load_spec,
    run_sweep,
    summarize,
)
from seacd_drake.studies.workers import terminate_as_interrupt


def add_sweep_parser(sub) -> None:
    p = sub.add_parser(
        "sweep",
        help="a grid or random sample of runs, one row each",
        description="a grid or random sample of runs, one row each "
        "(CSV/Parquet; worker processes or Dask); resumable",
    )
    p.add_argument("spec", help="sweep spec, YAML (see docs/sweep.md)")
    p.add_argument("--out", help="output .csv or .parquet (default results/sweeps/SPEC.csv)")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="worker processes (default one per core; 1 runs in this process)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on Dask: tcp://HOST:PORT, or local for an embedded LocalCluster",
    )
    p.add_argument(
        "--retry-errors",
        action="store_true",
        help="rerun the rows whose run failed instead of keeping them",
    )
    p.add_argument(
        "--max-runs",
        type=int,
        default=None,
        metavar="N",
        help=f"refuse a spec of more than N runs (default {MAX_RUNS:,})",
    )
    p.add_argument(
        "--plot", metavar="FILE.png", help="box plots of overshoot, ringing and ISE per strategy"
    )
    p.set_defaults(func=_cmd_sweep)


def _cmd_sweep(args: argparse.Namespace) -> int:
    check_sweep_args(args)
    if args.max_runs is not None and args.max_runs < 1:
        raise ConfigError(f"--max-runs = {args.max_runs} is out of range: accepted >= 1")
    terminate_as_interrupt()
    spec = load_spec(args.spec)
    out = Path(args.out or Path("results") / "sweeps" / f"{Path(args.spec).stem}.csv")
    report = run_sweep(
        spec,
        out,
        workers=args.workers,
        scheduler=args.scheduler,
        retry_errors=args.retry_errors,
        max_runs=args.max_runs,
    )
    where = (
        f"Dask {args.scheduler}"
        if args.scheduler
        else f"{args.workers or os.cpu_count() or 1} worker(s)"
    )
    skipped = sorted({r["strategy"] for r in report.rows if r.get("status") == "skipped"})
    retried = f" ({report.retried} error rows retried)" if report.retried else ""
    print(
        f"sweep: {report.ran} runs in {report.wall_s:.1f} s ({report.runs_per_s:.2f} runs/s "
        f"on {where}), {report.failed} failed{retried}; {report.resumed} already done; the file "
        f"holds {report.held} of the {report.total} runs in the spec, {report.errors} "
        f"with errors",
        file=sys.stderr,
    )
    if skipped:
        print(
            f"sweep: the {spec.scenario} builder rejects {', '.join(skipped)} "
            f"(rows with status skipped)",
            file=sys.stderr,
        )
    if args.plot:
        from seacd_drake.report.bench_plots import plot_distributions

        path = plot_distributions(
            report.rows,
            args.plot,
            order=spec.strategies,
            title=f"{spec.scenario}: {len(report.rows)} runs",
        )
        print(f"wrote {path}", file=sys.stderr)
    if spec.has_random:
        print("median [5 %, 95 %] over the samples:", file=sys.stderr)
    print(summarize(report.rows, spec), end="")
    print(f"wrote {report.path}", file=sys.stderr)
    return EXIT_OK
