"""Run one scenario with one strategy: build, simulate, record, measure.

The one-way flow of the project in one function::

    scenario -> diagrams.build -> Drake Simulator -> Trace -> metrics

A run that fails inside the simulation (a NaN command, a Zeno stop, a
solver error) still returns what was recorded, with ``status`` and
``error`` set, so nothing computed so far is lost.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from pydrake.systems.analysis import (
    ApplySimulatorConfig,
    Simulator,
    SimulatorConfig,
    SimulatorStatus,
)

from seacd_drake.controllers import resolve_strategy
from seacd_drake.diagrams import BuiltDiagram, build
from seacd_drake.scenarios import validate
from seacd_drake.scenarios.base import Scenario
from seacd_drake.simulation.isolation import (
    Monitor,
    WitnessStepLimiter,
    chain_monitors,
    stop_sources,
)
from seacd_drake.simulation.stiffness import resolve_integrator
from seacd_drake.simulation.watchdog import StepBudget, WallClockWatchdog
from seacd_drake.systems.recording import Trace


@dataclass
class RunResult:
    """Everything one run produced."""

    scenario: Scenario
    strategy: str
    built: BuiltDiagram
    trace: Trace
    metrics: dict[str, Any]
    status: str = "ok"
    error: str | None = None
    stats: dict[str, Any] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """The JSON object of ``seacd run --json``."""
        out: dict[str, Any] = {
            "scenario": self.scenario.kind,
            "strategy": self.strategy,
            "status": self.status,
        }
        if self.error is not None:
            out["error"] = self.error
        out.update(self.metrics)
        out.update(self.stats)
        return out


def integrator_of(built: BuiltDiagram, scenario: Scenario) -> str:
    """The integration scheme of a run: the scenario's, with ``auto``
    resolved from the plant's stiffness and the strategy's
    ``update_period`` (s; a sampled strategy's, see
    :func:`~seacd_drake.simulation.stiffness.resolve_integrator`)."""
    period = getattr(built.strategy, "update_period", None)
    return resolve_integrator(scenario.simulation.integrator, built.plant, period)


def make_simulator(
    built: BuiltDiagram, scenario: Scenario, monitors: Sequence[Monitor] = ()
) -> Simulator:
    """A simulator with the scenario's integrator; accuracy set on both the
    integrator (error control) and the root context (witness isolation).
    ``integrator: auto`` is resolved by :func:`integrator_of`. Its monitor
    runs a :class:`~seacd_drake.simulation.isolation.WitnessStepLimiter` (cheap witness
    isolation), then ``monitors``.

    The monitor refers back to the simulator (the limiter drives its
    integrator) from inside Drake's C++, where Python's garbage collector
    cannot see the cycle: call ``simulator.clear_monitor()`` once the run is
    over, or the simulator, its context and its diagram live as long as the
    process (:func:`simulate` does)."""
    sim_cfg = scenario.simulation
    simulator = Simulator(built.diagram)
    ApplySimulatorConfig(
        SimulatorConfig(
            integration_scheme=integrator_of(built, scenario),
            max_step_size=sim_cfg.max_step,
            accuracy=sim_cfg.accuracy,
            use_error_control=sim_cfg.error_control,
        ),
        simulator,
    )
    context = simulator.get_mutable_context()
    context.SetAccuracy(sim_cfg.accuracy)
    if sim_cfg.error_control:
        simulator.get_mutable_integrator().set_target_accuracy(sim_cfg.accuracy)
    built.set_initial_state(context)
    limiter = WitnessStepLimiter(simulator, stop_sources(built.diagram))
    simulator.set_monitor(chain_monitors([limiter, *monitors]))
    return simulator


def simulate(scenario: Scenario, strategy: str) -> RunResult:
    """Build and run ``scenario`` with ``strategy``; never raises for a
    failure inside the simulation (see :attr:`RunResult.status`).

    Bad input raises :class:`~seacd_drake.scenarios.ConfigError` (a
    ``ValueError``) before anything is built. A run longer than the
    scenario's ``wall_time_limit`` stops with status ``error``."""
    validate(scenario)
    strategy = resolve_strategy(strategy)  # a FILE.py:FACTORY spec: the factory's name
    built = build(scenario, strategy)
    watchdog = None
    if scenario.simulation.wall_time_limit > 0:
        watchdog = WallClockWatchdog(
            built.diagram, scenario.simulation.wall_time_limit, scenario.simulation.duration
        )
    monitors: list[Monitor] = [StepBudget(built.diagram, scenario.simulation.max_steps)]
    if watchdog is not None:
        monitors.append(watchdog)
    simulator = make_simulator(built, scenario, monitors)
    status, error = "ok", None
    wall = 0.0
    try:
        simulator.Initialize()
        if watchdog is not None:
            watchdog.start()
        start = time.perf_counter()
        try:
            result = simulator.AdvanceTo(scenario.simulation.duration)
        finally:
            wall = time.perf_counter() - start
        if result.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition:
            status, error = "error", result.message()
    except (ValueError, RuntimeError) as err:
        status, error = "error", str(err).strip().splitlines()[0]
    except SystemExit as err:  # pydrake reports a failed internal check this way
        text = str(err).strip().splitlines()[0] if str(err).strip() else "SystemExit"
        status, error = "error", f"Drake stopped the simulation: {text}"
    finally:
        simulator.clear_monitor()  # the run is over: release the cycle (see make_simulator)
    trace = built.trace()
    integrator = simulator.get_integrator()
    stats = {
        "integrator": integrator_of(built, scenario),
        "sim_wall_s": wall,
        "simulated_s": float(simulator.get_context().get_time()),
        "integrator_steps": int(integrator.get_num_steps_taken()),
        "derivative_evaluations": int(integrator.get_num_derivative_evaluations()),
        "unrestricted_updates": int(simulator.get_num_unrestricted_updates()),
    }
    # A strategy may report its own figures (e.g. the MPC's solve times).
    statistics = getattr(built.strategy, "statistics", None)
    if callable(statistics):
        stats.update(statistics())
    metrics = built.metrics(trace) if trace.time.size > 2 else {}
    return RunResult(scenario, strategy, built, trace, metrics, status, error, stats)
