"""``seacd optimal``: the offline optimal damping schedule, measured like a run.

Transcribes the whole metrics window (full knowledge, least ISE within
``effort_budget``), then simulates the best schedule through the real
diagram and prints the same keys as ``seacd run`` (see
:mod:`seacd_drake.studies.optimal`).
"""

from __future__ import annotations

import sys

from seacd_drake.cli.checks import FIGURE_SUFFIXES, number, output_file
from seacd_drake.cli.common import (
    EXIT_OK,
    EXIT_RUN_FAILED,
    add_scenario_args,
    print_json,
    scenario_from_args,
)


def add_optimal_parser(sub) -> None:

    p = sub.add_parser(
        "optimal",
        help="the best damping schedule knowing the whole run (a bound)",
        description="the best damping schedule with full "
        "knowledge of the run (a bound for every strategy)",
    )
    add_scenario_args(p, strategy=False)
    p.add_argument(
        "--step",
        type=number(ge=1e-4, le=0.5, unit="s"),
        default=2e-3,
        help="schedule grid, s, 0.0001 to 0.5 (default 0.002)",
    )
    p.add_argument(
        "--solver",
        choices=("ipopt", "snopt"),
        default="ipopt",
        help="nonlinear solver of the transcription",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--plot",
        metavar="FILE.png",
        help="figure of arm/motor position and error (.png, .pdf or .svg)",
    )
    p.add_argument("--schedule", metavar="FILE.csv", help="write the schedule (t, command)")
    p.set_defaults(func=_cmd_optimal)


def _cmd_optimal(args) -> int:
    from seacd_drake.report.tables import METRIC_COLUMNS, markdown
    from seacd_drake.studies.optimal import optimal_schedule

    if args.plot:
        output_file("--plot", args.plot, FIGURE_SUFFIXES)
    if args.schedule:
        output_file("--schedule", args.schedule, (".csv",))
    scenario = scenario_from_args(args)
    print(
        f"optimal schedule for {scenario.kind}, budget {scenario.mpc.effort_budget:g} s ...",
        file=sys.stderr,
        flush=True,
    )
    result = optimal_schedule(
        scenario, args.step, args.solver, progress=lambda m: print(m, file=sys.stderr, flush=True)
    )
    summary = result.summary()
    if args.schedule:
        import numpy as np

        t = scenario.move.move_start + args.step * np.arange(result.best.levels.size)
        low, high = scenario.command_range()
        command = low + (high - low) * result.best.levels
        with open(args.schedule, "w") as f:
            f.write("t_s,command\n")
            for ti, ci in zip(t, command, strict=True):
                f.write(f"{ti:.6f},{ci:.9g}\n")
        print(f"wrote {args.schedule}", file=sys.stderr)
    if args.plot:
        from seacd_drake.report.plots import plot_response

        result.run.label = "optimal"
        plot_response([result.run], args.plot, f"{scenario.kind}: optimal schedule")
        print(f"wrote {args.plot}", file=sys.stderr)
    if args.json:
        print_json(summary)
    else:
        print(markdown([summary], [("strategy", "strategy"), *METRIC_COLUMNS]), end="")
    return EXIT_OK if result.run.status == "ok" else EXIT_RUN_FAILED
