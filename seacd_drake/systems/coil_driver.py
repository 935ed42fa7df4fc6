"""`CoilDriver`: the MR damper's coil current driver on the test bed.

The bench's 5 ms loop writes a yield-stress command to a current-mode coil
driver once per tick; the coil current, and with it the fluid's yield
stress, follows each command as a first-order lag of time constant ``T``::

    sigma(t) = u_k + (sigma(t_k) - u_k) * exp(-(t - t_k) / T),   t_k <= t < t_k + period

with ``u_k`` the command read at tick ``t_k``. This is the exact solution
of ``T dsigma/dt = u - sigma`` for a command held over the period, so the
system needs no continuous state: a periodic discrete update stores
``(sigma(t_k), u_k, t_k)`` and the output is the closed form at the
context's time (continuous in time; only its slope changes at a tick).
Drake runs discrete updates after the unrestricted updates of the same
instant, so the driver reads the command a strategy wrote at that very
tick. The yield stress is taken proportional to the current (the MR
fluid's saturation curve is left out): the command is the yield stress.
``T = 0``: the yield stress steps to each command at its tick.

Input ``command`` (Pa); output ``yield_stress`` (Pa).
"""

from __future__ import annotations

import math

from pydrake.systems.framework import BasicVector, Context, EventStatus, LeafSystem


class CoilDriver(LeafSystem):
    """First-order coil current driver sampled at ``period`` (see module doc)."""

    def __init__(self, time_constant: float, period: float) -> None:
        super().__init__()
        if not (math.isfinite(time_constant) and time_constant >= 0):
            raise ValueError(
                f"coil_time_constant = {time_constant} is out of range: accepted >= 0 s"
            )
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"period = {period} is out of range: accepted > 0 s")
        self.time_constant, self.period = float(time_constant), float(period)
        self._command_port = self.DeclareVectorInputPort("command", BasicVector(1))
        #: [yield stress at the last tick, command of the last tick, its time]
        self._memory_index = self.DeclareDiscreteState([0.0, 0.0, 0.0])
        self._output_port = self.DeclareVectorOutputPort(
            "yield_stress",
            BasicVector(1),
            self._calc_yield_stress,
            prerequisites_of_calc={self.time_ticket(), self.xd_ticket()},
        )
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self.period, offset_sec=0.0, update=self._on_tick
        )

    def get_command_input_port(self):
        return self._command_port

    def get_yield_stress_output_port(self):
        return self._output_port

    def set_initial_state(self, context: Context, level: float, time: float = 0.0) -> None:
        """Settled at ``level`` (Pa) at ``time``."""
        context.SetDiscreteState(self._memory_index, [level, level, time])

    def level(self, start: float, target: float, elapsed: float) -> float:
        """The closed form: yield stress ``elapsed`` s after a command ``target``
        was read with the yield stress at ``start``."""
        if self.time_constant == 0.0:
            return target
        return target + (start - target) * math.exp(-elapsed / self.time_constant)

    def _calc_yield_stress(self, context: Context, output) -> None:
        start, target, t0 = context.get_discrete_state(self._memory_index).value()
        output.SetAtIndex(0, self.level(start, target, context.get_time() - t0))

    def _on_tick(self, context: Context, discrete_state) -> EventStatus:
        start, target, t0 = context.get_discrete_state(self._memory_index).value()
        t = context.get_time()
        now = self.level(start, target, t - t0)
        command = self._command_port.Eval(context)[0]
        discrete_state.get_mutable_vector(self._memory_index).SetFromVector([now, command, t])
        return EventStatus.Succeeded()
