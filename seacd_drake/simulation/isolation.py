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

Events at known times (a hold window's end) need no witness at all if a
step ends exactly there: systems that know such a time offer
``next_stop_time(context)``, and the limiter caps the step to land on it.
A system can also steer steps toward a state event it can predict: the
crossing detector (:mod:`seacd_drake.systems.crossings`) lands steps short of the
Newton estimate of the zero, then just past it, so the witness bisects a
microsecond bracket instead of a whole step. Where the steps land changes
only the work: every event is still located by its witness (or ends a
step at its exact time).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context, EventStatus

from seacd_drake.systems.status import DID_NOTHING

#: the capped step is this much longer than the last bisection interval, so
#: that round-off in the re-integration cannot leave the zero just outside
CAP_MARGIN = 1.05
#: a requested stop nearer than this (s) is ignored: a step that short is
#: round-off, and the requesting system has a fallback (a witness)
MIN_CAP = 1e-10


class WitnessStepLimiter:
    """Simulator monitor that shortens steps during a witness isolation, and
    lands a step exactly on each time the diagram's systems ask to stop at
    (``next_stop_time(context)``, e.g. the end of a hold window)."""

    def __init__(self, simulator: Simulator, stop_sources: Sequence = ()) -> None:
        self._integrator = simulator.get_mutable_integrator()
        self._max_step = self._integrator.get_maximum_step_size()
        self._steps = 0
        self._time = simulator.get_context().get_time()
        self._cap = math.inf
        self._sources = list(stop_sources)
        self._root: Context | None = None
        self._contexts: list[Context] = []
        # Drake bisects no further than its isolation window (simulator.cc,
        # GetCurrentWitnessTimeIsolation): an isolation cap below it only
        # shortens the next steps further and further, towards t + h == t,
        # where Drake aborts (measured on the testbed scenario).
        accuracy = simulator.get_context().get_accuracy() or 0.0
        scale = self._max_step if self._integrator.get_fixed_step_mode() else 1.0
        self._min_cap = 0.01 * accuracy * scale

    def __call__(self, root_context: Context) -> EventStatus:
        steps = self._integrator.get_num_steps_taken()
        t = root_context.get_time()
        taken, elapsed = steps - self._steps, t - self._time
        if taken < 0:  # statistics were reset (a new Initialize)
            taken = 1
        # A step no longer than the isolation window that re-integrated ended
        # on a located witness (Drake bisects no further): nothing to bracket.
        cap = (
            max(CAP_MARGIN * elapsed, self._min_cap)
            if taken > 1 and elapsed > self._min_cap
            else math.inf
        )
        if root_context is not self._root:  # subcontexts, looked up once
            self._root = root_context
            self._contexts = [s.GetMyContextFromRoot(root_context) for s in self._sources]
        for system, context in zip(self._sources, self._contexts, strict=True):
            stop = system.next_stop_time(context)
            if stop - t > MIN_CAP:
                # t + (stop - t) == stop exactly once t >= stop / 2 (Sterbenz)
                cap = min(cap, stop - t)
        cap = min(cap, self._max_step)
        if cap != self._cap:
            self._integrator.set_maximum_step_size(cap)
            self._cap = cap
        self._steps, self._time = steps, t
        return DID_NOTHING


def stop_sources(diagram) -> list:
    """The systems of ``diagram`` that ask for exact step ends."""
    return [s for s in diagram.GetSystems() if hasattr(s, "next_stop_time")]


Monitor = Callable[[Context], EventStatus]


def chain_monitors(monitors: Sequence[Monitor]) -> Monitor:
    """One monitor calling each of ``monitors``; the most severe status wins.
    A monitor that returns the shared :data:`DID_NOTHING` costs no status
    object and no merge (the usual case, every step)."""
    monitors = tuple(monitors)

    def monitor(root_context: Context) -> EventStatus:
        worst = DID_NOTHING
        for m in monitors:
            status = m(root_context)
            if status is not DID_NOTHING:
                if worst is DID_NOTHING:
                    worst = EventStatus.DidNothing()
                worst.KeepMoreSevere(status)
        return worst

    return monitor
