"""Diagram builders: the only place that wires systems together.

``build(scenario, strategy_name)`` picks the builder for the scenario's kind
and returns a :class:`BuiltDiagram` (diagram, plant, strategy, recorder and
the metrics spec). Adding a scenario kind is one module and one line here.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from seacd_drake.diagrams.built import BuiltDiagram
from seacd_drake.diagrams.impact import build_impact
from seacd_drake.diagrams.prescribed import build_prescribed
from seacd_drake.diagrams.testbed import build_testbed

BUILDERS: dict[str, Callable[[Any, str], BuiltDiagram]] = {
    "ideal": build_prescribed,
    "mr": build_prescribed,
    "impact": build_impact,
    "testbed": build_testbed,
}

__all__ = ["BUILDERS", "BuiltDiagram", "build"]


def build(scenario: Any, strategy_name: str) -> BuiltDiagram:
    """Wire ``scenario`` with the strategy called ``strategy_name``."""
    try:
        builder = BUILDERS[scenario.kind]
    except KeyError:
        raise ValueError(f"no diagram builder for scenario kind {scenario.kind!r}") from None
    return builder(scenario, strategy_name)
