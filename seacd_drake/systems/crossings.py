"""Zero crossings of the arm-motor error, located by Drake witnesses.

A crossing of ``e = thl - thm`` is located exactly (witness isolation), but
an error that decays to round-off would make a bare zero-crossing witness
fire without end. So a crossing counts only once ``|e|`` has exceeded a
threshold since the previous one (sensor-resolution hysteresis): after each
crossing the zero witness is disarmed, and a per-step check re-arms it at
the first step that starts with ``|e| >= threshold``. Re-arming needs no
exact time, so it costs no witness isolation (each isolation re-integrates
a step a dozen times).

The re-arm is a per-step *unrestricted* update on purpose: Drake's
Simulator asks the systems for their active witnesses again only after an
unrestricted update; a discrete update that re-arms would go unseen until
some other unrestricted event happens (the passive SEA would then record
only its first crossing).

:class:`ErrorCrossingDetector` adds this to any LeafSystem that has an
``arm_motor_error`` input ``[e, edot]``; the owner returns
:meth:`ErrorCrossingDetector.witnesses` from ``DoGetWitnessFunctions``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from pydrake.systems.framework import (
    Context,
    EventStatus,
    InputPort,
    LeafSystem,
    State,
    UnrestrictedUpdateEvent,
    WitnessFunctionDirection,
)

from seacd_drake.systems.status import DID_NOTHING

#: steps approaching a predicted zero land this fraction of the way there
#: (Newton's estimate is good to O(distance^2); a miss only costs bisection)
APPROACH = 0.99
#: nearer than this (s), the step lands just past the predicted zero: three
#: witness isolation windows at the default accuracy (0.01 * 1e-6 s)
FINAL_BRACKET = 3e-8

#: ``on_crossing(context, state, rising)`` may also write the owner's state
CrossingCallback = Callable[[Context, State, bool], EventStatus | None]
#: ``listener(t, rising)``: told of each crossing, changes no state
CrossingListener = Callable[[float, bool], None]


class ErrorCrossingDetector:
    """Hysteretic zero-crossing detection of ``e`` on ``owner`` (see module doc)."""

    def __init__(
        self,
        owner: LeafSystem,
        error_port: InputPort,
        threshold: float,
        on_crossing: CrossingCallback,
        per_step_rearm: bool = True,
    ) -> None:
        """``per_step_rearm=False``: the owner calls :meth:`rearm` from its own
        per-step unrestricted update (one Python callback a step, not two)."""
        if not threshold > 0:
            raise ValueError(f"crossing threshold = {threshold} must be > 0 rad")
        self._owner = owner
        self._error_port = error_port
        self._threshold = float(threshold)
        self._on_crossing_callback = on_crossing
        self._listeners: list[CrossingListener] = []
        self._armed_index = owner.DeclareDiscreteState([0.0])
        owner.DeclareInitializationUnrestrictedUpdateEvent(self._on_initialize)
        self._zero_witness = owner.MakeWitnessFunction(
            "arm-motor error crosses zero",
            WitnessFunctionDirection.kCrossesZero,
            self._calc_error,
            UnrestrictedUpdateEvent(self._on_crossing),
        )
        if per_step_rearm:
            owner.DeclarePerStepUnrestrictedUpdateEvent(self._on_step_rearm)

    @property
    def threshold(self) -> float:
        return self._threshold

    @property
    def error_port(self) -> InputPort:
        return self._error_port

    def add_listener(self, listener: CrossingListener) -> None:
        """Also tell ``listener(t, rising)`` of each crossing (e.g. a recorder,
        so that one witness, not two, locates each crossing)."""
        self._listeners.append(listener)

    def witnesses(self, context: Context) -> list:
        """The witnesses in force: the zero witness while armed, else none."""
        if context.get_discrete_state(self._armed_index).GetAtIndex(0) > 0.5:
            return [self._zero_witness]
        return []

    def next_stop_time(self, context: Context) -> float:
        """Where a step should end so that the zero is isolated cheaply.

        While armed and closing in on zero, a Newton prediction of the zero
        (``t - e/edot``): steps land ``APPROACH`` of the way there, then, once
        it is nearer than ``FINAL_BRACKET``, just past it, so the witness's
        bisection starts from a bracket of a few isolation windows, not a step
        (see :mod:`seacd_drake.simulation.isolation`). ``inf`` when no zero is near.
        """
        if context.get_discrete_state(self._armed_index).GetAtIndex(0) < 0.5:
            return math.inf
        e, edot = self._error_port.Eval(context).tolist()
        if e * edot >= 0.0:  # at zero, at rest, or moving away from it
            return math.inf
        distance = -e / edot
        t = context.get_time()
        if distance < FINAL_BRACKET:  # a bracket no smaller than FINAL_BRACKET
            return t + max(2.0 * distance, FINAL_BRACKET)
        return t + APPROACH * distance

    def _calc_error(self, context: Context) -> float:
        return self._error_port.Eval(context)[0]

    def _set_armed(self, state: State, armed: bool) -> None:
        state.get_mutable_discrete_state(self._armed_index).SetAtIndex(0, 1.0 if armed else 0.0)

    def _on_initialize(self, context: Context, state: State) -> None:
        self._set_armed(state, abs(self._calc_error(context)) >= self._threshold)

    def rearm(self, context: Context, state: State) -> bool:
        """The per-step re-arm: arms the witness in ``state`` if disarmed and
        ``|e| >= threshold`` now; True if it did."""
        if (
            context.get_discrete_state(self._armed_index).GetAtIndex(0) < 0.5
            and abs(self._calc_error(context)) >= self._threshold
        ):
            self._set_armed(state, True)
            return True
        return False

    def _on_step_rearm(self, context: Context, state: State) -> EventStatus:
        return EventStatus.Succeeded() if self.rearm(context, state) else DID_NOTHING

    def _on_crossing(self, context: Context, event, state: State):
        self._set_armed(state, False)
        e, edot = self._error_port.Eval(context)
        rising = bool(edot > 0 if edot != 0 else e >= 0)
        for listener in self._listeners:
            listener(context.get_time(), rising)
        return self._on_crossing_callback(context, state, rising)
