"""``seacd design``: the smallest MR damper that meets targets (:mod:`seacd_drake.studies.design`).

Exit status: 0 a design meets every target; 2 bad input (one line); 3 no
design found meets them (the JSON still printed, with the closest design and
the targets it misses).
"""

from __future__ import annotations

import math
import os
import sys
from typing import Any

from seacd_drake.cli.checks import MAX_WORKERS, integer, output_dir
from seacd_drake.cli.common import EXIT_OK, EXIT_RUN_FAILED, check_strategy, print_json
from seacd_drake.scenarios import ConfigError, make_scenario
from seacd_drake.studies.design import MIN_EVALUATIONS


def add_design_parser(sub) -> None:
    p = sub.add_parser(
        "design",
        help="the smallest MR damper that meets metric targets",
        description="search the mr damper's geometry and field for the "
        "smallest damper that meets every --target",
    )
    p.add_argument(
        "--scenario", default="mr", help="scenario kind (only mr has the searched damper)"
    )
    p.add_argument(
        "--strategy",
        default="mpc",
        help="damper strategy: a name, FILE.py:FACTORY or module:FACTORY",
    )
    p.add_argument(
        "--target",
        dest="targets",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="upper bound on a key of seacd run --json (repeatable)",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="fix another scenario field during the search",
    )
    p.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="FIELD=V1,V2,...",
        help="coarse-grid values of a searched field (SI), replacing its default",
    )
    p.add_argument(
        "--size",
        default="max_torque_nm",
        choices=("max_torque_nm", "volume_m3"),
        help="the size to minimize (the other breaks ties)",
    )
    p.add_argument(
        "--starts",
        type=integer(ge=0, le=8),
        default=3,
        help="refinements (one per number of faces), 0: coarse grid only",
    )
    p.add_argument(
        "--max-evaluations",
        type=integer(ge=MIN_EVALUATIONS, le=10_000),
        default=30,
        help="designs run by each refinement, at most",
    )
    p.add_argument("--out", metavar="DIR", help="write design.md, designs.csv, pareto.png")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--workers",
        type=integer(ge=1, le=MAX_WORKERS),
        default=None,
        help="worker processes (default one per core; 1 runs in this process)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run the coarse grid on Dask: tcp://HOST:PORT, or local",
    )
    p.set_defaults(func=_cmd_design)


def parse_grid(texts: list[str]) -> Any:
    """``FIELD=V1,V2`` texts to a :class:`~seacd_drake.studies.design.DesignSpace`;
    each value within the field's manufacturable bounds."""
    import dataclasses as dc

    from seacd_drake.studies.design import BOUNDS, DESIGN_FIELDS, DesignSpace

    units = {"R1": "m", "R2": "m", "gap": "m", "faces": "", "yield_stress_on": "Pa"}
    lists: dict[str, Any] = {}
    for text in texts:
        key, sep, values = text.partition("=")
        key = key.strip()
        if key not in DESIGN_FIELDS:
            raise ConfigError(
                f"--grid {key or text!r} is not accepted: a searched field, "
                f"{', '.join(DESIGN_FIELDS)}"
            )
        kind = int if key == "faces" else float
        try:
            parsed = tuple(kind(v) for v in values.split(",") if v.strip())
        except ValueError:
            parsed = ()
        if not sep or not parsed or not all(math.isfinite(v) for v in parsed):
            raise ConfigError(
                f"--grid {key} = {values!r} is not accepted: a comma-separated "
                f"list of {'integers' if kind is int else 'numbers'}"
            )
        low, high = getattr(BOUNDS, key)
        for v in parsed:
            if not low <= v <= high:
                raise ConfigError(
                    f"--grid {key} = {v:g} is out of range: accepted {low:g} "
                    f"to {high:g} {units[key]} (manufacturable bounds)".rstrip()
                )
        lists[key] = parsed
    return dc.replace(DesignSpace(), **lists)


def _cmd_design(args) -> int:
    from seacd_drake.studies.design import parse_targets, search
    from seacd_drake.studies.sweep import check_scheduler

    if args.scenario != "mr":
        raise ConfigError(
            f"--scenario {args.scenario!r} is not accepted: mr (the scenario "
            f"whose MR damper is searched)"
        )
    check_strategy(args.strategy)
    make_scenario("mr", overrides=args.overrides)  # a bad --set is one line, before anything
    targets = parse_targets(args.targets)
    space = parse_grid(args.grid)
    if args.out:
        output_dir("--out", args.out)
    if args.scheduler:
        check_scheduler(args.scheduler)
    workers = args.workers or os.cpu_count() or 1
    print(
        f"design: mr / {args.strategy}, {len(space.grid())} coarse designs, then "
        f"{args.starts} refinement(s) of at most {args.max_evaluations} ...",
        file=sys.stderr,
        flush=True,
    )
    result = search(
        args.strategy,
        targets,
        base=args.overrides,
        space=space,
        workers=workers,
        scheduler=args.scheduler,
        starts=args.starts,
        max_evaluations=args.max_evaluations,
        size=args.size,
        progress=True,
    )
    summary = result.summary()
    walls = summary["stage_wall_s"]
    print(
        f"design: {summary['evaluations']} designs in {result.wall_s:.1f} s (thesis run "
        f"{walls['thesis_run']:.2f} s, coarse grid {walls['coarse']:.1f} s, refinements "
        f"{walls['refine']:.1f} s)",
        file=sys.stderr,
    )
    if args.out:
        from seacd_drake.report.design_figures import write_outputs

        for path in write_outputs(summary, args.out):
            print(f"wrote {path}", file=sys.stderr)
    if args.json:
        print_json(summary)
    else:
        from seacd_drake.report.design_figures import summary_table

        print(summary_table(summary), end="")
    if summary["smallest"] is None:
        closest = summary["closest"]
        if closest is None:
            print("seacd: design: no design ran (every run failed)", file=sys.stderr)
        else:
            missed = "; ".join(
                f"{m['key']} = {m['value']} > {m['target']:g}" for m in closest["misses"]
            )
            print(
                f"seacd: design: no design meets every target; the closest "
                f"({' '.join('--set ' + s for s in closest['set'])}) misses {missed}",
                file=sys.stderr,
            )
        return EXIT_RUN_FAILED
    return EXIT_OK
