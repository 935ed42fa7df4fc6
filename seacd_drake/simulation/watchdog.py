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
            return EventStatus.DidNothing()
        self.fired = True
        t = root_context.get_time()
        return EventStatus.ReachedTermination(
            self._system,
            f"wall-clock budget of {self._budget:g} s spent at t = {t:.6g} s of "
            f"{self._end_time:g} s (stalled: stiff, chattering or Zeno; see wall_time_limit)",
        )
