"""Bang-bang damper logic as the test bed's 5 ms controller ran it.

The real controller saw the arm-motor error only as quantized encoder
samples every ``period``: it noticed a zero crossing at the first sample
whose sign differs from the previous counted one, and clamped the caliper
for ``hold_window`` from that tick (a crossing inside an open window
restarts it). Crossings before the arm time are ignored. So, unlike
:mod:`~seacd_drake.controllers.switching` (which locates crossings of the
true error exactly with witnesses), this one sees a crossing up to one
period late and through the encoders' quantization and noise, which is the
thesis' test-bed behaviour.

A crossing counts only once ``|e|`` has reached ``threshold`` since the
previous one (the same hysteresis as the witness version; with quantized
samples any threshold below one encoder line means "the error left zero").
``scheduled_windows`` (trajectory-aware control) are extra high intervals.

Input ``measured_error`` (rad); output ``damper_command`` (a state port).
The tick is a periodic unrestricted update (project convention).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from pydrake.systems.framework import BasicVector, Context, LeafSystem, State


def advance_sampled_window(
    side: float,
    window_end: float,
    e: float,
    t: float,
    threshold: float,
    arm_time: float,
    hold_window: float,
) -> tuple[float, float]:
    """The sampled crossing rule of the module doc, one sample ``e`` at ``t``:
    the new (sign of the last counted side, window end). A sample counts
    once ``|e| >= threshold``; one on the other side from the last counted
    one, at or after ``arm_time``, opens the window for ``hold_window``."""
    if abs(e) >= threshold:
        now = 1.0 if e > 0 else -1.0
        if side != 0.0 and now != side and t >= arm_time:
            window_end = t + hold_window
        side = now
    return side, window_end


class SampledBangBangController(LeafSystem):
    """Hold the command high for ``hold_window`` after each sampled crossing."""

    def __init__(
        self,
        command_low: float,
        command_high: float,
        hold_window: float,
        arm_time: float,
        threshold: float,
        period: float,
        scheduled_windows: Sequence[tuple[float, float]] = (),
    ) -> None:
        super().__init__()
        if not hold_window > 0:
            raise ValueError(f"hold_window = {hold_window} is out of range: accepted > 0 s")
        if not period > 0:
            raise ValueError(f"period = {period} is out of range: accepted > 0 s")
        if not threshold > 0:
            raise ValueError(f"threshold = {threshold} is out of range: accepted > 0 rad")
        self._low, self._high = float(command_low), float(command_high)
        self._hold_window = float(hold_window)
        self._arm_time = float(arm_time)
        self._threshold = float(threshold)
        self._scheduled = tuple((float(a), float(b)) for a, b in scheduled_windows)
        self._error_port = self.DeclareVectorInputPort("measured_error", BasicVector(1))
        #: [sign of the last counted side (+1/-1, 0 none yet), window end (s)]
        self._memory_index = self.DeclareDiscreteState([0.0, -math.inf])
        self._command_index = self.DeclareDiscreteState([self._low])
        self._damper_command_port = self.DeclareStateOutputPort(
            "damper_command", self._command_index
        )
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            period_sec=float(period), offset_sec=0.0, update=self._on_tick
        )

    def get_measured_error_input_port(self):
        return self._error_port

    def get_damper_command_output_port(self):
        return self._damper_command_port

    def _on_tick(self, context: Context, state: State) -> None:
        t = context.get_time()
        side, window_end = context.get_discrete_state(self._memory_index).value()
        e = self._error_port.Eval(context)[0]
        side, window_end = advance_sampled_window(
            side, window_end, e, t, self._threshold, self._arm_time, self._hold_window
        )
        high = t < window_end or any(a <= t < b for a, b in self._scheduled)
        state.get_mutable_discrete_state(self._memory_index).SetFromVector([side, window_end])
        state.get_mutable_discrete_state(self._command_index).SetAtIndex(
            0, self._high if high else self._low
        )
