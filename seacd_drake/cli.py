"""`seacd`: the command line. It only composes; the work is elsewhere.

Commands: ``run``, ``reproduce``, ``diagram`` (more join through
:data:`COMMANDS`: one function that adds a subparser, one line here).

Exit status: 0 success; 2 bad input (one line on stderr naming the field,
the value and the accepted range, no traceback); 3 a run that failed
inside the simulation (its JSON still printed, with ``status`` and
``error``). Progress and logs go to stderr, results to stdout.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from seacd_drake.drawing import write_diagram  # noqa: F401  (kept importable from here)

EXIT_OK, EXIT_BAD_INPUT, EXIT_RUN_FAILED = 0, 2, 3


class UsageError(ValueError):
    """Bad command-line usage (argparse's complaints, as one line)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, no usage dump
        raise UsageError(f"{self.prog}: {message}")


def json_safe(value: Any) -> Any:
    """NaN and infinities become null; numpy scalars become Python numbers."""
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if hasattr(value, "item") and not isinstance(value, str | bytes):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def print_json(obj: dict) -> None:
    print(json.dumps(json_safe(obj), allow_nan=False))


def _add_scenario_args(p: argparse.ArgumentParser, strategy: bool = True) -> None:
    p.add_argument("--scenario", default="ideal", help="scenario kind (ideal, ...)")
    if strategy:
        p.add_argument("--strategy", default="bang-bang", help="damper strategy name")
    p.add_argument("--config", help="YAML file of scenario fields over the defaults")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   metavar="KEY=VALUE",
                   help="set one scenario/strategy field by its leaf name "
                        "(SI units; names ending in _deg are degrees)")


def _scenario(args):
    from seacd_drake.scenarios import make_scenario

    return make_scenario(args.scenario, args.config, args.overrides)


def _check_strategy(name: str) -> None:
    from seacd_drake.controllers import STRATEGIES

    if name not in STRATEGIES:
        raise ValueError(f"strategy = {name!r} is unknown: accepted {', '.join(STRATEGIES)}")


# ---------------------------------------------------------------- run


def _add_run(sub) -> None:
    p = sub.add_parser("run", help="simulate one scenario with one strategy")
    _add_scenario_args(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FILE.png", help="arm/motor position and error")
    p.set_defaults(func=_cmd_run)


def _cmd_run(args) -> int:
    from seacd_drake.experiment import simulate
    from seacd_drake.tables import METRIC_COLUMNS, markdown

    scenario = _scenario(args)
    _check_strategy(args.strategy)
    print(f"running {scenario.kind} / {args.strategy} for "
          f"{scenario.simulation.duration:g} s ...", file=sys.stderr, flush=True)
    run = simulate(scenario, args.strategy)
    summary = run.summary()
    if args.plot:
        from seacd_drake.plots import plot_response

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


# ---------------------------------------------------------------- reproduce


def _add_reproduce(sub) -> None:
    p = sub.add_parser("reproduce", help="the thesis' study of a scenario")
    p.add_argument("study", help="which study (ideal, ...)")
    p.add_argument("--out", default=None, help="output folder (default results/STUDY)")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   metavar="KEY=VALUE", help="override a field for every case")
    p.set_defaults(func=_cmd_reproduce)


def _cmd_reproduce(args) -> int:
    from seacd_drake.reproduce import STUDIES

    if args.study not in STUDIES:
        raise ValueError(f"study = {args.study!r} is unknown: accepted {', '.join(STUDIES)}")
    out = Path(args.out or Path("results") / args.study)
    table = STUDIES[args.study](out, args.overrides)
    print(table, end="")
    print(f"wrote {out}/table.md, table.csv and figures", file=sys.stderr)
    return EXIT_OK


# ---------------------------------------------------------------- diagram


def _add_diagram(sub) -> None:
    p = sub.add_parser("diagram", help="the Drake Diagram as Graphviz DOT (and SVG/PNG)")
    _add_scenario_args(p)
    p.add_argument("--out", required=True, help="output file (.dot, .svg or .png)")
    p.add_argument("--depth", type=int, default=2, help="subsystem depth to draw")
    p.set_defaults(func=_cmd_diagram)


def _cmd_diagram(args) -> int:
    from seacd_drake.diagrams import build

    scenario = _scenario(args)
    _check_strategy(args.strategy)
    written = write_diagram(build(scenario, args.strategy), Path(args.out), args.depth)
    if len(written) == 1:
        print("graphviz `dot` not found: wrote DOT only "
              "(apt-get install graphviz for SVG/PNG)", file=sys.stderr)
    for path in written:
        print(path)
    return EXIT_OK


# ---------------------------------------------------------------- main

from seacd_drake.analyze_command import add_analyze_parser  # noqa: E402
from seacd_drake.animate_command import add_animate_parser  # noqa: E402
from seacd_drake.bench import add_bench_parser  # noqa: E402
from seacd_drake.compare import add_compare_parser  # noqa: E402
from seacd_drake.design_command import add_design_parser  # noqa: E402
from seacd_drake.optimal_command import add_optimal_parser  # noqa: E402
from seacd_drake.sweep import add_sweep_parser  # noqa: E402

COMMANDS: list[Callable] = [_add_run, _add_reproduce, _add_diagram, add_analyze_parser,
                            add_bench_parser, add_sweep_parser, add_animate_parser,
                            add_optimal_parser, add_compare_parser, add_design_parser]


def make_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="seacd", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for add in COMMANDS:
        add(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    try:
        args = make_parser().parse_args(argv)
        return args.func(args)
    except UsageError as err:
        print(str(err), file=sys.stderr)
        return EXIT_BAD_INPUT
    except ValueError as err:  # ConfigError and friends: bad input
        print(f"seacd: error: {str(err).splitlines()[0]}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("seacd: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # stdout closed early (e.g. piped into head)
        sys.stderr.close()
        return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
