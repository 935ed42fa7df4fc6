"""Diagram builders: the only place that wires systems together.

``build(scenario, strategy_name)`` picks the builder for the scenario's kind
and returns a :class:`BuiltDiagram` (diagram, plant, strategy, recorder and
the metrics spec). Adding a scenario kind is one module and one line here;
a plugin scenario kind names the built-in builder it reuses in its
``diagram_kind`` class attribute.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from seacd_drake.controllers import resolve_strategy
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
    kind = scenario.kind if scenario.kind in BUILDERS else getattr(
        type(scenario), "diagram_kind", scenario.kind)
    try:
        builder = BUILDERS[kind]
    except KeyError:
        raise ValueError(f"no diagram builder for scenario kind {scenario.kind!r}: "
                         f"accepted {', '.join(BUILDERS)} (or a diagram_kind naming "
                         f"one)") from None
    return builder(scenario, resolve_strategy(strategy_name))
