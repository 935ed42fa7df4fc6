"""What a diagram builder hands back: the diagram and handles into it."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from pydrake.systems.framework import Diagram, LeafSystem

from seacd_drake.metrics.trace import MetricsSpec, compute_metrics
from seacd_drake.scenarios.base import Scenario
from seacd_drake.systems.recording import SampleRecorder, Trace, TraceRecorder


def metrics_spec(scenario: Scenario, command_low: float, command_high: float) -> MetricsSpec:
    """What the metrics need from a scenario with a ``move`` and a spring ``k``."""
    return MetricsSpec(
        move_start=scenario.move.move_start,
        move=math.radians(scenario.move.move_deg),
        command_low=command_low,
        command_high=command_high,
        spring_rate=scenario.k,
        window=scenario.simulation.metrics_window,
        sample_period=scenario.simulation.sample_period,
    )


def connect_by_name(builder, system, signals: dict, diagram_name: str) -> None:
    """Connect each input port of ``system`` to the signal of the same name.

    Strategies name their inputs after the signals they read; a name the
    diagram does not offer is a one-line ValueError listing what it offers.
    """
    for i in range(system.num_input_ports()):
        port = system.get_input_port(i)
        if port.get_name() not in signals:
            raise ValueError(
                f"strategy {system.get_name()!r} reads {port.get_name()!r}, which the "
                f"{diagram_name} diagram does not provide ({', '.join(signals)})"
            )
        builder.Connect(signals[port.get_name()], port)


@dataclass
class BuiltDiagram:
    """A wired diagram with the systems callers need to reach."""

    diagram: Diagram
    plant: Any
    strategy: LeafSystem
    recorder: TraceRecorder
    metrics_spec: MetricsSpec
    #: adds the columns the metrics read (thl, edot, stored energy, ...)
    #: to the recorded ones; the builder knows how its plant is laid out
    derive_columns: Callable[[dict], None] = lambda columns: None
    #: sets the diagram's initial state in a root context
    set_initial_state: Callable[[Any], None] = lambda root_context: None
    #: extra systems by name (motor motion source, ...)
    systems: dict[str, Any] = field(default_factory=dict)
    #: fixed-period logger of sampled signals (digital test beds), or None
    sample_recorder: SampleRecorder | None = None
    #: metrics of a finished trace; None: :func:`~seacd_drake.metrics.trace.compute_metrics`
    measure: Callable[[Trace], dict] | None = None

    def trace(self) -> Trace:
        """The recorder's trace with the derived columns (and samples) added."""
        trace = self.recorder.trace()
        if trace.time.size:
            self.derive_columns(trace.columns)
        if self.sample_recorder is not None:
            trace.samples = self.sample_recorder.samples()
        return trace

    def clear_records(self) -> None:
        """Drop what the recorders hold, once the run's trace was taken.

        A run's diagram can outlive it: pydrake keeps a Python system that
        declares events alive for the process's life (its C++ callbacks hold
        it), and the diagram with it. A batch worker calls this after each
        run so that what stays behind is small (a 20 s ideal MPC run's
        samples: about 3 MB)."""
        self.recorder.clear()
        if self.sample_recorder is not None:
            self.sample_recorder.clear()

    def metrics(self, trace: Trace) -> dict:
        """The run's metrics: the builder's ``measure`` or the default ones."""
        if self.measure is not None:
            return self.measure(trace)
        return compute_metrics(trace, self.metrics_spec)
