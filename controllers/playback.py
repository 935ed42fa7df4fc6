"""Play back a damper command schedule: piecewise constant on a uniform grid.

Used to measure an offline schedule (e.g. ``seacd optimal``) through the
same diagram, simulator and metrics as every causal strategy. The command
changes at a periodic unrestricted update on the schedule's grid (the
project's timing convention), and is ``command_low`` outside it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager

import numpy as np
from pydrake.systems.framework import Context, LeafSystem, State

from seacd_drake.controllers.strategy_setup import StrategySetup


class ScheduledDamperCommand(LeafSystem):
    """``commands[i]`` on ``[start + i*step, start + (i+1)*step)``; output
    ``damper_command``."""

    def __init__(
        self, start: float, step: float, commands: Sequence[float], command_low: float
    ) -> None:
        super().__init__()
        if not step > 0:
            raise ValueError(f"schedule step = {step} is out of range: accepted > 0 s")
        self._start, self._step = float(start), float(step)
        self._commands = np.asarray(commands, dtype=float)
        self._low = float(command_low)
        self._command_index = self.DeclareDiscreteState([self._low])
        self._damper_command_port = self.DeclareStateOutputPort(
            "damper_command", self._command_index
        )
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            period_sec=self._step, offset_sec=max(self._start, 0.0), update=self._on_knot
        )

    def get_damper_command_output_port(self):
        return self._damper_command_port

    def command_at(self, t: float) -> float:
        i = int(np.floor((t - self._start) / self._step + 1e-9))
        if 0 <= i < self._commands.size:
            return float(self._commands[i])
        return self._low

    def _on_knot(self, context: Context, state: State) -> None:
        state.get_mutable_discrete_state(self._command_index).SetAtIndex(
            0, self.command_at(context.get_time())
        )


def schedule_factory(
    start: float, step: float, commands: Sequence[float]
) -> Callable[[StrategySetup], ScheduledDamperCommand]:
    """A strategy factory that plays back ``commands``."""

    def factory(setup: StrategySetup) -> ScheduledDamperCommand:
        return ScheduledDamperCommand(start, step, commands, setup.command_low)

    return factory


@contextmanager
def registered_strategy(name: str, factory: Callable) -> Iterator[None]:
    """Make ``factory`` known as strategy ``name`` for the ``with`` block
    (a schedule is data, so it cannot be a permanent registry entry)."""
    from seacd_drake.controllers import STRATEGIES

    if name in STRATEGIES:
        raise ValueError(f"strategy {name!r} is already registered")
    STRATEGIES[name] = factory
    try:
        yield
    finally:
        del STRATEGIES[name]
