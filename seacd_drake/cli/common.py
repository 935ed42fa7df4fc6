"""What every ``seacd`` command shares: exit codes, the one-line parser, the
scenario arguments and JSON printing.

Exit status: 0 success; 2 bad input (one line on stderr naming the field,
the value and the accepted range, no traceback); 3 a run that failed
inside the simulation (its JSON still printed, with ``status`` and
``error``). Progress and logs go to stderr, results to stdout.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from seacd_drake.report.serialize import json_safe

EXIT_OK, EXIT_BAD_INPUT, EXIT_RUN_FAILED = 0, 2, 3

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_OK",
    "EXIT_RUN_FAILED",
    "OneLineParser",
    "UsageError",
    "DEFAULT_SCENARIO",
    "DEFAULT_STRATEGY",
    "SCENARIO_HELP",
    "STRATEGY_HELP",
    "add_scenario_args",
    "check_strategy",
    "choices_text",
    "json_safe",
    "print_json",
    "resolve_selection",
    "scenario_from_args",
]


class UsageError(ValueError):
    """Bad command-line usage (argparse's complaints, as one line)."""


class OneLineParser(argparse.ArgumentParser):
    """An argparse parser whose complaints are one line, with no usage dump."""

    def error(self, message: str):
        raise UsageError(f"{self.prog}: {message}")


def print_json(obj: dict) -> None:
    """One JSON object on stdout, NaN and infinities as null."""
    print(json.dumps(json_safe(obj), allow_nan=False))


#: what runs when neither the command line nor a ``--config`` file says
DEFAULT_SCENARIO, DEFAULT_STRATEGY = "ideal", "bang-bang"

#: one user-facing line per scenario kind and strategy, for ``--help``
#: (a name registered later falls back to its docstring's first line)
SCENARIO_HELP = {
    "ideal": "thesis ch. 2: prescribed motor ramp, switchable viscous damper",
    "impact": "the ideal SEA-CD meeting an obstacle during the move",
    "mr": "thesis ch. 5: prescribed motor ramp, rotary MR (yield-stress) damper",
    "testbed": "thesis ch. 3-4: the physical bench (gearmotor, free play, "
    "servo-pulled caliper, encoders, 5 ms PID)",
}
STRATEGY_HELP = {
    "passive": "the damper stays low (a plain SEA)",
    "locked": "the damper stays high (a stiff joint)",
    "bang-bang": "thesis control 1: damp after each zero crossing of the arm-motor error",
    "trajectory-aware": "thesis control 2: control 1 plus damping around the planned move",
    "clipped-lqr": "LQR on the linearized plant, clipped to the damper's range",
    "mpc": "model-predictive damping within an effort budget",
}


def _first_doc_line(obj: Any) -> str:
    return ((getattr(obj, "__doc__", None) or "").strip().splitlines() or [""])[0]


def choices_text(kind: str, mark_default: bool = True) -> str:
    """Every registered scenario (``kind="scenario"``) or strategy with its
    one-line description (and ``(default)`` on the default one unless
    ``mark_default`` is false), for ``--help`` epilogs."""
    from seacd_drake.controllers import STRATEGIES
    from seacd_drake.scenarios import SCENARIOS

    registry: dict[str, Any] = SCENARIOS if kind == "scenario" else STRATEGIES
    lines = SCENARIO_HELP if kind == "scenario" else STRATEGY_HELP
    default = DEFAULT_SCENARIO if kind == "scenario" else DEFAULT_STRATEGY
    width = max(len(name) for name in registry)
    rows = [
        f"  {name:<{width}}  {lines.get(name) or _first_doc_line(registry[name])}"
        + (" (default)" if mark_default and name == default else "")
        for name in registry
    ]
    return ("scenarios" if kind == "scenario" else "strategies") + ":\n" + "\n".join(rows)


def add_scenario_args(p: argparse.ArgumentParser, strategy: bool = True) -> None:
    """``--scenario``, ``--strategy`` (unless ``strategy`` is false), ``--config``
    and ``--set``; the registered scenarios (and strategies) in the epilog."""
    p.add_argument(
        "--scenario",
        default=None,
        metavar="NAME",
        help=f"scenario to simulate (listed below; default {DEFAULT_SCENARIO}, "
        f"or the config file's scenario:)",
    )
    if strategy:
        p.add_argument(
            "--strategy",
            default=None,
            metavar="NAME",
            help=f"damper strategy: a name listed below, FILE.py:FACTORY or "
            f"module:FACTORY (default {DEFAULT_STRATEGY}, or the config "
            f"file's strategy:)",
        )
    p.add_argument(
        "--config",
        metavar="FILE.yaml",
        help="YAML file of fields over the defaults; it may also name the "
        "scenario: and strategy: (the command line wins)",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="set one field by its name (SI units and radians; names ending "
        "in _deg are degrees); seacd fields --scenario NAME lists them",
    )
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.epilog = "\n\n".join(
        [choices_text("scenario")] + ([choices_text("strategy")] if strategy else [])
    )


def resolve_selection(args: argparse.Namespace) -> None:
    """Fill ``args.scenario`` (and ``args.strategy``) left unset on the command
    line from the ``--config`` file's ``scenario:`` / ``strategy:``, else
    the defaults."""
    from seacd_drake.scenarios import config_selection

    chosen = config_selection(args.config) if getattr(args, "config", None) else {}
    if getattr(args, "scenario", None) is None:
        args.scenario = chosen.get("scenario", DEFAULT_SCENARIO)
    if hasattr(args, "strategy") and args.strategy is None:
        args.strategy = chosen.get("strategy", DEFAULT_STRATEGY)


def scenario_from_args(args: argparse.Namespace) -> Any:
    """The scenario the arguments of :func:`add_scenario_args` describe
    (after :func:`resolve_selection`, which it calls)."""
    from seacd_drake.scenarios import make_scenario

    resolve_selection(args)
    return make_scenario(args.scenario, args.config, args.overrides)


def check_strategy(name: str) -> None:
    """ValueError naming the accepted strategies unless ``name`` is one, or a
    ``FILE.py:FACTORY`` / ``module:FACTORY`` spec that loads (it is then
    registered under the factory's name)."""
    from seacd_drake.controllers import resolve_strategy

    resolve_strategy(name)
