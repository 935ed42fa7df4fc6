"""A wall-clock budget for one simulation.

A hybrid model can stall (a Zeno burst of events the plant's own guard does
not catch, a stiff stretch taken in tiny steps): the simulated time then
creeps while the wall clock runs. :class:`WallClockWatchdog` is a simulator
monitor (``Simulator.set_monitor``) called after every step; once the
budget is spent it stops the run with a termination status whose message
says where it stopped, which :func:`seacd_drake.simulation.experiment.simulate`
reports as ``status: error``.
"""

from __future__ import annotations

import time

from pydrake.systems.framework import Context, EventStatus, System

from seacd_drake.systems.status import DID_NOTHING


class WallClockWatchdog:
    """Stop ``system``'s simulation after ``budget`` seconds of wall time."""

    def __init__(self, system: System, budget: float, end_time: float) -> None:
        if not budget > 0:
            raise ValueError(f"wall-clock budget = {budget} is out of range: accepted > 0 s")
        self._system = system
        self._budget = float(budget)
        self._end_time = float(end_time)
        self._deadline = time.perf_counter() + self._budget
        self.fired = False

    def start(self) -> None:
        """Start the clock now (call right before ``AdvanceTo``)."""
        self._deadline = time.perf_counter() + self._budget
        self.fired = False

    def __call__(self, root_context: Context) -> EventStatus:
        if time.perf_counter() <= self._deadline:
            return DID_NOTHING
        self.fired = True
        t = root_context.get_time()
        return EventStatus.ReachedTermination(
            self._system,
            f"wall-clock budget of {self._budget:g} s spent at t = {t:.6g} s of "
            f"{self._end_time:g} s (stalled: stiff, chattering or Zeno; see wall_time_limit)",
        )


class StepBudget:
    """Stop ``system``'s simulation after ``max_steps`` integration steps.

    The trace grows by two samples a step; this bounds its memory where the
    step count cannot be known before the run (error control, events). A
    simulator monitor, called after every step.
    """

    def __init__(self, system: System, max_steps: int) -> None:
        if not max_steps > 0:
            raise ValueError(f"max_steps = {max_steps} is out of range: accepted > 0")
        self._system = system
        self._max_steps = int(max_steps)
        self.steps = 0

    def __call__(self, root_context: Context) -> EventStatus:
        self.steps += 1
        if self.steps <= self._max_steps:
            return DID_NOTHING
        return EventStatus.ReachedTermination(
            self._system,
            f"max_steps = {self._max_steps} integration steps reached at "
            f"t = {root_context.get_time():.6g} s (the trace's memory cap; raise max_steps "
            "or max_step)",
        )
