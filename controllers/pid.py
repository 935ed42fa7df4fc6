"""The test bed's discrete PID: arm position error to PWM duty, every 5 ms.

Exactly the thesis' controller (docs/model.md §5.4). At each tick
``k`` (period ``T``), with the error in degrees
``e_k = reference - measured``::

    I_k = I_{k-1} + e_k * T                 (running sum, no anti-windup)
    D_k = (e_k - e_{k-1}) / T               (backward difference)
    u_k = clip(kp*e_k + ki*I_k + kd*D_k, -100, 100)   percent duty

Gains are per degree (kp %/deg, ki %/(deg·s), kd %/(deg/s)). The memory
(``I``, ``e_{k-1}``) is reset at initialization, with ``e_{k-1}`` set to the
first error so the first tick has no derivative kick: the thesis reset the
integrator between tests. With ``kd = 2`` and ``T = 5 ms``, one 0.25° tick
of the arm encoder moves the duty by 100 %: that jitter is the real test
bed's and is kept.

Optionally the motor board's *duty acceleration* limit (the Phidgets board
was set to one, value not given) is applied at each tick: the duty that
reaches the motor moves towards ``u_k`` by at most ``slew_rate * T``.

The tick is a periodic *unrestricted* update (project convention): a plant
that reconciles its mode in a per-step discrete update then sees the new
duty at the same instant. Output ``duty`` is a state port (no feedthrough).
"""

from __future__ import annotations

import math
from typing import Any

from pydrake.systems.framework import BasicVector, Context, LeafSystem, State


class DiscretePid(LeafSystem):
    """Inputs ``reference`` and ``measured`` (rad); output ``duty`` (percent)."""

    def __init__(
        self,
        kp: float,
        ki: float,
        kd: float,
        period: float,
        output_limit: float = 100.0,
        slew_rate: float | None = None,
        offset: float = 0.0,
    ) -> None:
        super().__init__()
        for name, value in (("kp", kp), ("ki", ki), ("kd", kd)):
            if not math.isfinite(value):
                raise ValueError(f"{name} = {value} is not accepted: a finite number")
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"period = {period} is out of range: accepted > 0 s")
        if not (math.isfinite(output_limit) and output_limit > 0):
            raise ValueError(f"output_limit = {output_limit} is out of range: accepted > 0")
        if slew_rate is not None and not slew_rate > 0:
            raise ValueError(f"slew_rate = {slew_rate} is out of range: accepted > 0 %/s")
        self.kp, self.ki, self.kd = float(kp), float(ki), float(kd)
        self.period = float(period)
        self.output_limit = float(output_limit)
        self.slew_rate = None if slew_rate is None else float(slew_rate)
        self._reference_port = self.DeclareVectorInputPort("reference", BasicVector(1))
        self._measured_port = self.DeclareVectorInputPort("measured", BasicVector(1))
        #: [integral (deg·s), previous error (deg)]
        self._memory_index = self.DeclareDiscreteState(2)
        self._duty_index = self.DeclareDiscreteState(1)
        self._duty_port = self.DeclareStateOutputPort("duty", self._duty_index)
        self.DeclareInitializationUnrestrictedUpdateEvent(self._on_initialize)
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            period_sec=self.period, offset_sec=offset, update=self._on_tick
        )

    def get_reference_input_port(self):
        return self._reference_port

    def get_measured_input_port(self):
        return self._measured_port

    @classmethod
    def of_config(cls, config: Any) -> DiscretePid:
        """The bench's PID from a scenario's ``pid`` fields (``PidConfig``):
        its gains, period and the board's duty slew limit (0 = none)."""
        slew = config.duty_slew_rate if config.duty_slew_rate > 0 else None
        return cls(config.kp, config.ki, config.kd, config.control_period, slew_rate=slew)

    def get_duty_output_port(self):
        return self._duty_port

    def _error_deg(self, context: Context) -> float:
        return math.degrees(
            self._reference_port.Eval(context)[0] - self._measured_port.Eval(context)[0]
        )

    def _on_initialize(self, context: Context, state: State) -> None:
        state.get_mutable_discrete_state(self._memory_index).SetFromVector(
            [0.0, self._error_deg(context)]
        )
        state.get_mutable_discrete_state(self._duty_index).SetAtIndex(0, 0.0)

    def step(
        self, error: float, integral: float, previous: float, duty: float
    ) -> tuple[float, float]:
        """One tick from the error in degrees: (new integral, new duty)."""
        integral = integral + error * self.period
        u = self.kp * error + self.ki * integral + self.kd * (error - previous) / self.period
        u = min(max(u, -self.output_limit), self.output_limit)
        if self.slew_rate is not None:
            limit = self.slew_rate * self.period
            u = duty + min(max(u - duty, -limit), limit)
        return integral, u

    def _on_tick(self, context: Context, state: State) -> None:
        integral, previous = context.get_discrete_state(self._memory_index).value()
        duty = context.get_discrete_state(self._duty_index).GetAtIndex(0)
        error = self._error_deg(context)
        integral, duty = self.step(error, integral, previous, duty)
        state.get_mutable_discrete_state(self._memory_index).SetFromVector([integral, error])
        state.get_mutable_discrete_state(self._duty_index).SetAtIndex(0, duty)
