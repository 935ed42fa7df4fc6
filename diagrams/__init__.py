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
from seacd_drake.scenarios.base import Scenario

BUILDERS: dict[str, Callable[[Any, str], BuiltDiagram]] = {
    "ideal": build_prescribed,
    "mr": build_prescribed,
    "impact": build_impact,
    "testbed": build_testbed,
}

__all__ = ["BUILDERS", "BuiltDiagram", "build"]


def build(scenario: Scenario, strategy_name: str) -> BuiltDiagram:
    """Wire ``scenario`` with the strategy called ``strategy_name``.

    Simulate it with :func:`seacd_drake.simulation.experiment.make_simulator`:
    a plain ``Simulator`` also needs ``context.SetAccuracy(...)`` on its root
    context, since the diagram locates its events with witness functions.

    ``diagram.ToAutoDiffXd()`` and ``ToSymbolic()`` work where every system
    converts: the ``ideal`` and ``mr`` scenarios with ``passive`` or ``locked``
    (a constant command). They raise for the other strategies, which keep
    Python state in float (crossing detectors, hold timers, QP solvers,
    schedules), and for the ``impact`` and ``testbed`` diagrams (contact
    reflex, encoders, PID, servo and free play are float-only systems).
    The plant alone converts in every scenario. A scenario without a builder
    of its own kind names one in ``diagram_kind`` (a plugin scenario reusing a
    built-in diagram); ``strategy_name`` may be a plugin spec
    (:func:`seacd_drake.controllers.resolve_strategy`).
    """
    kind = scenario.kind if scenario.kind in BUILDERS else (scenario.diagram_kind or scenario.kind)
    try:
        builder = BUILDERS[kind]
    except KeyError:
        raise ValueError(
            f"no diagram builder for scenario kind {scenario.kind!r}: "
            f"accepted {', '.join(BUILDERS)} (or a diagram_kind naming "
            f"one)"
        ) from None
    return builder(scenario, resolve_strategy(strategy_name))
