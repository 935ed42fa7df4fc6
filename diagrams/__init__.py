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
    The plant alone converts in every scenario.
    """
    try:
        builder = BUILDERS[scenario.kind]
    except KeyError:
        raise ValueError(f"no diagram builder for scenario kind {scenario.kind!r}") from None
    return builder(scenario, strategy_name)
