"""Cheaper witness isolation: keep the step short while an event is bracketed.

Drake's Simulator isolates a witness zero by bisection, re-integrating from
the step start ``t0`` to each midpoint ``c``. When the zero is not in
``[t0, c]`` it returns at ``c`` and the next step is attempted with the
integrator's full ideal step size (a step cut short to land on ``c`` does
not shrink it), so the zero is bracketed again from far away: each event
costs ``O(log²(h/window))`` re-integrations (measured: ~150 integrator steps
per zero crossing of the ideal scenario, 85 % of a bang-bang run).

After such an early return the zero lies in ``(c, c + (c - t0)]``, so
:class:`WitnessStepLimiter` caps the next step at about ``c - t0``: every
bisection level then costs one short step, ``O(log(h/window))`` per event
(~30 steps). It is a simulator monitor (called after every step): a step in
which the integrator took more than one step re-integrated, i.e. isolated a
witness; the cap is lifted after the first step that did not. The located
event times and the trajectory are those of plain Drake within the
isolation window; only the work changes.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context, EventStatus

#: the capped step is this much longer than the last bisection interval, so
#: that round-off in the re-integration cannot leave the zero just outside
CAP_MARGIN = 1.05


class WitnessStepLimiter:
    """Simulator monitor that shortens steps during a witness isolation."""

    def __init__(self, simulator: Simulator) -> None:
        self._integrator = simulator.get_mutable_integrator()
        self._max_step = self._integrator.get_maximum_step_size()
        self._steps = 0
        self._time = simulator.get_context().get_time()
        self._capped = False

    def __call__(self, root_context: Context) -> EventStatus:
        steps = self._integrator.get_num_steps_taken()
        t = root_context.get_time()
        taken, elapsed = steps - self._steps, t - self._time
        if taken < 0:  # statistics were reset (a new Initialize)
            taken = 1
        if taken > 1 and elapsed > 0:
            self._integrator.set_maximum_step_size(min(self._max_step, CAP_MARGIN * elapsed))
            self._capped = True
        elif self._capped:
            self._integrator.set_maximum_step_size(self._max_step)
            self._capped = False
        self._steps, self._time = steps, t
        return EventStatus.DidNothing()


Monitor = Callable[[Context], EventStatus]


def chain_monitors(monitors: Sequence[Monitor]) -> Monitor:
    """One monitor calling each of ``monitors``; the most severe status wins."""

    def monitor(root_context: Context) -> EventStatus:
        worst = EventStatus.DidNothing()
        for m in monitors:
            worst.KeepMoreSevere(m(root_context))
        return worst

    return monitor
