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

__all__ = ["EXIT_BAD_INPUT", "EXIT_OK", "EXIT_RUN_FAILED", "OneLineParser", "UsageError",
           "add_scenario_args", "check_strategy", "json_safe", "print_json",
           "scenario_from_args"]


class UsageError(ValueError):
    """Bad command-line usage (argparse's complaints, as one line)."""


class OneLineParser(argparse.ArgumentParser):
    """An argparse parser whose complaints are one line, with no usage dump."""

    def error(self, message: str):
        raise UsageError(f"{self.prog}: {message}")


def print_json(obj: dict) -> None:
    """One JSON object on stdout, NaN and infinities as null."""
    print(json.dumps(json_safe(obj), allow_nan=False))


def add_scenario_args(p: argparse.ArgumentParser, strategy: bool = True) -> None:
    """``--scenario``, ``--strategy`` (unless ``strategy`` is false), ``--config``
    and ``--set``."""
    p.add_argument("--scenario", default="ideal", help="scenario kind (ideal, ...)")
    if strategy:
        p.add_argument("--strategy", default="bang-bang",
                       help="damper strategy: a name, FILE.py:FACTORY or module:FACTORY")
    p.add_argument("--config", help="YAML file of scenario fields over the defaults")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   metavar="KEY=VALUE",
                   help="set one scenario/strategy field by its leaf name "
                        "(SI units; names ending in _deg are degrees)")


def scenario_from_args(args: argparse.Namespace) -> Any:
    """The scenario the arguments of :func:`add_scenario_args` describe."""
    from seacd_drake.scenarios import make_scenario

    return make_scenario(args.scenario, args.config, args.overrides)


def check_strategy(name: str) -> None:
    """ValueError naming the accepted strategies unless ``name`` is one, or a
    ``FILE.py:FACTORY`` / ``module:FACTORY`` spec that loads (it is then
    registered under the factory's name)."""
    from seacd_drake.controllers import resolve_strategy

    resolve_strategy(name)
