"""The thesis' switching strategies: bang-bang (control 1) and trajectory-aware (control 2).

Bang-bang: the damper is low except for a hold window ``W`` after each zero
crossing of the arm-motor error, when it is high: damp while arm and motor
diverge (from the crossing to the overshoot peak), release while they
converge. Crossings before the arm time are ignored (the error starts at
zero); a crossing inside an open window restarts it.

Trajectory-aware: it knows the planned move, so it also holds the damper
high from ``pre_step_lead`` before the move until ``post_step_window`` after
it starts, with control 1's crossing logic running alongside.

Crossings are located by witnesses (:mod:`seacd_drake.systems.crossings`), the end of
a window by a witness on time, scheduled windows by timed events: every
change of the command happens at an event, as an unrestricted update.
When the builder sets ``StrategySetup.sample_period`` (a digital test bed),
both factories return the sampled version instead
(:mod:`~seacd_drake.controllers.sampled_switching`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from pydrake.systems.framework import (
    BasicVector,
    Context,
    EventStatus,
    LeafSystem,
    State,
    UnrestrictedUpdateEvent,
    WitnessFunctionDirection,
)

from seacd_drake.controllers.sampled_switching import SampledBangBangController
from seacd_drake.controllers.strategy_setup import StrategySetup
from seacd_drake.systems.crossings import ErrorCrossingDetector
from seacd_drake.systems.signals import ArmMotorError
from seacd_drake.systems.status import DID_NOTHING

_NEVER = 1e12
#: the window-end witness fires this long after the end, s: only when no
#: step landed on the end itself (then the per-step check closes it exactly)
WINDOW_END_SLACK = 1e-9


class BangBangDamperController(LeafSystem):
    """Hold the damper high for ``hold_window`` after each crossing of ``e``.

    Input ``arm_motor_error`` = ``[e, edot]``; output ``damper_command``.
    ``scheduled_windows`` are extra ``(start, end)`` intervals of high damping
    known in advance (trajectory-aware control).
    """

    def __init__(
        self,
        command_low: float,
        command_high: float,
        hold_window: float,
        arm_time: float,
        crossing_threshold: float,
        scheduled_windows: Sequence[tuple[float, float]] = (),
    ) -> None:
        super().__init__()
        if not hold_window > 0:
            raise ValueError(f"hold_window = {hold_window} is out of range: accepted > 0 s")
        self._low, self._high = float(command_low), float(command_high)
        self._hold_window = float(hold_window)
        self._arm_time = float(arm_time)
        self._scheduled = tuple((float(a), float(b)) for a, b in scheduled_windows)
        self._error_port = self.DeclareVectorInputPort(
            "arm_motor_error", BasicVector(ArmMotorError.size)
        )
        self._command_index = self.DeclareDiscreteState([self._low])
        self._window_end_index = self.DeclareDiscreteState([-math.inf])
        self._damper_command_port = self.DeclareStateOutputPort(
            "damper_command", self._command_index
        )
        # its re-arm runs in this system's own per-step update (below)
        self._detector = ErrorCrossingDetector(
            self, self._error_port, crossing_threshold, self._on_crossing, per_step_rearm=False
        )
        self._window_witness = self.MakeWitnessFunction(
            "hold window ends",
            WitnessFunctionDirection.kPositiveThenNonPositive,
            self._calc_window_remaining,
            UnrestrictedUpdateEvent(self._on_window_end),
        )
        # A window end is a known time: a simulator that lands a step on
        # next_stop_time() (WitnessStepLimiter) has it closed here, exactly
        # and without witness isolation; the witness, WINDOW_END_SLACK later,
        # is the fallback for a plain Simulator. The detector's re-arm shares
        # this per-step update: one Python callback a step, not two.
        self.DeclarePerStepUnrestrictedUpdateEvent(self._on_step)
        for index, (start, _) in enumerate(self._scheduled):
            self.DeclarePeriodicUnrestrictedUpdateEvent(
                period_sec=_NEVER,
                offset_sec=max(0.0, start),
                update=lambda c, s, i=index: self._on_scheduled_start(c, s, i),
            )

    def get_arm_motor_error_input_port(self):
        return self._error_port

    @property
    def crossing_detector(self) -> ErrorCrossingDetector:
        """Its crossing detector, which a recorder may share."""
        return self._detector

    def get_damper_command_output_port(self):
        return self._damper_command_port

    def DoGetWitnessFunctions(self, context: Context):
        witnesses = self._detector.witnesses(context)
        if math.isfinite(self._window_end(context)):
            witnesses.append(self._window_witness)
        return witnesses

    def _window_end(self, context: Context) -> float:
        return context.get_discrete_state(self._window_end_index).GetAtIndex(0)

    def _calc_window_remaining(self, context: Context) -> float:
        return self._window_end(context) + WINDOW_END_SLACK - context.get_time()

    def next_stop_time(self, context: Context) -> float:
        """The end of the open window, or the detector's approach to a zero
        if sooner (``inf`` if neither): the simulator should end a step
        exactly there (see :mod:`seacd_drake.simulation.isolation`)."""
        end = self._window_end(context)
        end = end if math.isfinite(end) else math.inf
        return min(end, self._detector.next_stop_time(context))

    def _on_step(self, context: Context, state: State) -> EventStatus:
        """Per step: close a window that has ended, re-arm the crossing
        witness. Both read the context and write different entries of
        ``state``, as two separate per-step events would."""
        closed = self._close_window_if_due(context, state)
        if self._detector.rearm(context, state) or closed:
            return EventStatus.Succeeded()
        return DID_NOTHING

    def _close_window_if_due(self, context: Context, state: State) -> bool:
        end = self._window_end(context)
        if math.isfinite(end) and context.get_time() >= end:
            self._on_window_end(context, None, state)
            return True
        return False

    def _open_until(self, context: Context, state: State, end: float) -> None:
        end = max(end, self._window_end(context))
        state.get_mutable_discrete_state(self._window_end_index).SetAtIndex(0, end)
        state.get_mutable_discrete_state(self._command_index).SetAtIndex(0, self._high)

    def _on_crossing(self, context: Context, state: State, rising: bool) -> None:
        t = context.get_time()
        if t >= self._arm_time:
            # A crossing restarts the window, but never shortens a scheduled one.
            self._open_until(context, state, t + self._hold_window)

    def _on_scheduled_start(self, context: Context, state: State, index: int) -> None:
        self._open_until(context, state, self._scheduled[index][1])

    def _on_window_end(self, context: Context, event, state: State) -> None:
        state.get_mutable_discrete_state(self._window_end_index).SetAtIndex(0, -math.inf)
        state.get_mutable_discrete_state(self._command_index).SetAtIndex(0, self._low)


def _crossing_threshold(setup: StrategySetup) -> float:
    return math.radians(setup.params.crossing_hysteresis_deg)


def _sampled(setup: StrategySetup, scheduled=()) -> SampledBangBangController:
    """The same law on sampled measurements (digital test bed)."""
    p = setup.params
    return SampledBangBangController(
        setup.command_low,
        setup.command_high,
        hold_window=p.hold_window,
        arm_time=setup.move_start + p.arm_delay,
        threshold=_crossing_threshold(setup),
        period=setup.sample_period,
        scheduled_windows=scheduled,
    )


def make_bang_bang(setup: StrategySetup) -> BangBangDamperController | SampledBangBangController:
    """Thesis control 1."""
    p = setup.params
    if setup.sample_period is not None:
        return _sampled(setup)
    return BangBangDamperController(
        setup.command_low,
        setup.command_high,
        hold_window=p.hold_window,
        arm_time=setup.move_start + p.arm_delay,
        crossing_threshold=_crossing_threshold(setup),
    )


def make_trajectory_aware(
    setup: StrategySetup,
) -> BangBangDamperController | SampledBangBangController:
    """Thesis control 2: control 1 plus a high window around the planned move."""
    p = setup.params
    window = (setup.move_start - p.pre_step_lead, setup.move_start + p.post_step_window)
    if setup.sample_period is not None:
        return _sampled(setup, [window])
    return BangBangDamperController(
        setup.command_low,
        setup.command_high,
        hold_window=p.hold_window,
        arm_time=setup.move_start + p.arm_delay,
        crossing_threshold=_crossing_threshold(setup),
        scheduled_windows=[window],
    )
