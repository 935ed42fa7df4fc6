"""``seacd reproduce STUDY``: one of the thesis' studies from fresh runs."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from seacd_drake.cli.checks import output_dir
from seacd_drake.cli.common import EXIT_OK


def add_reproduce_parser(sub) -> None:
    from seacd_drake.studies.reproduce import STUDIES

    p = sub.add_parser(
        "reproduce",
        help="rerun one of the thesis' studies: its tables and figures",
        description="rerun one of the thesis' studies: its table and figures",
    )
    p.add_argument("study", metavar="STUDY", help=f"which study: {', '.join(STUDIES)}")
    p.add_argument("--out", default=None, help="output folder (default results/STUDY)")
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a field for every case",
    )
    p.set_defaults(func=_cmd_reproduce)


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from seacd_drake.studies.reproduce import STUDIES

    if args.study not in STUDIES:
        raise ValueError(f"study = {args.study!r} is unknown: accepted {', '.join(STUDIES)}")
    out = output_dir("--out", args.out or Path("results") / args.study)
    from seacd_drake.report.progress import TYPICAL_STUDY_S, format_duration
    from seacd_drake.scenarios import SCENARIOS, make_scenario

    if args.study in SCENARIOS:  # each study is named after its scenario: check --set now
        make_scenario(args.study, overrides=args.overrides)
    if args.study in TYPICAL_STUDY_S:
        print(
            f"reproduce {args.study}: typically {format_duration(TYPICAL_STUDY_S[args.study])} "
            f"in all at the defaults (runs, figures, tables; 2 cores)",
            file=sys.stderr,
            flush=True,
        )
    table = STUDIES[args.study](out, args.overrides)
    print(table, end="")
    print(f"wrote {out}/table.md, table.csv and figures", file=sys.stderr)
    return EXIT_OK
