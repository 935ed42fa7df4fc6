"""Fault injection: systems the diagram builders insert when a scenario
selects a fault (:mod:`seacd_drake.scenarios.faults`), and nothing otherwise.

A builder calls one hook per signal path, e.g.::

    command_port = insert_command_faults(builder, command_port, scenario.faults,
                                         released_command=low)

and connects the returned port where it would have connected the healthy
one. Faults switch on at timed *unrestricted* events (the project's hybrid
timing convention), so the plant's per-step mode check sees them at the
same instant and a fault time is hit exactly, not somewhere inside a step.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
from pydrake.systems.framework import (
    BasicVector,
    Context,
    DiagramBuilder,
    LeafSystem,
    OutputPort,
    State,
)

#: the faults each signal path can take (the scenario's fault fields choose one)
COMMAND_FAULTS = ("none", "nan", "frozen")
DAMPER_FAULTS = ("none", "field_loss")
QP_FAULTS = ("none", "fail")
SENSOR_FAULTS = ("none", "noise", "dropout", "stuck")
ENCODERS = ("arm", "motor")
SERVO_FAULTS = ("none", "stuck")
DRIVER_FAULTS = ("none", "saturation")

_NEVER = 1e12  # period of one-shot timed events, s


class CommandFault(LeafSystem):
    """Passes ``damper_command`` through until its faults start.

    * strategy fault ``nan``: outputs NaN from ``command_fault_time`` (the
      plant rejects it with :class:`~seacd_drake.systems.plant.DamperCommandError`);
    * strategy fault ``frozen``: outputs the command it had at that time;
    * damper fault ``field_loss``: from ``damper_fault_time`` the command is
      ignored and the damper stays at ``released_command``.
    """

    def __init__(
        self,
        command_fault: str,
        command_fault_time: float,
        damper_fault: str,
        damper_fault_time: float,
        released_command: float,
    ) -> None:
        super().__init__()
        if command_fault not in COMMAND_FAULTS:
            raise ValueError(f"command_fault = {command_fault!r} is not one of {COMMAND_FAULTS}")
        if damper_fault not in DAMPER_FAULTS:
            raise ValueError(f"damper_fault = {damper_fault!r} is not one of {DAMPER_FAULTS}")
        self._command_fault = command_fault
        self._damper_fault = damper_fault
        self._released = float(released_command)
        self._input_port = self.DeclareVectorInputPort("damper_command", BasicVector(1))
        # [strategy broken, command frozen at, damper broken]
        self._fault_index = self.DeclareDiscreteState([0.0, math.nan, 0.0])
        if command_fault != "none":
            self.DeclarePeriodicUnrestrictedUpdateEvent(
                period_sec=_NEVER,
                offset_sec=command_fault_time,
                update=self._on_strategy_fault,
            )
        if damper_fault != "none":
            self.DeclarePeriodicUnrestrictedUpdateEvent(
                period_sec=_NEVER,
                offset_sec=damper_fault_time,
                update=self._on_damper_fault,
            )
        # Recomputed only when the command or the fault state changes, not at
        # every derivative evaluation (the healthy command is piecewise constant).
        self._output_port = self.DeclareVectorOutputPort(
            "damper_command",
            BasicVector(1),
            self._calc_command,
            prerequisites_of_calc={
                self._input_port.ticket(),
                self.discrete_state_ticket(self._fault_index),
            },
        )

    def get_damper_command_input_port(self):
        return self._input_port

    def get_damper_command_output_port(self):
        return self._output_port

    def _on_strategy_fault(self, context: Context, state: State) -> None:
        held = self._input_port.Eval(context)[0]
        state.get_mutable_discrete_state(self._fault_index).SetAtIndex(0, 1.0)
        state.get_mutable_discrete_state(self._fault_index).SetAtIndex(1, held)

    def _on_damper_fault(self, context: Context, state: State) -> None:
        state.get_mutable_discrete_state(self._fault_index).SetAtIndex(2, 1.0)

    def _calc_command(self, context: Context, output) -> None:
        strategy_broken, held, damper_broken = context.get_discrete_state(self._fault_index).value()
        if damper_broken > 0.5:
            command = self._released
        elif strategy_broken > 0.5:
            command = math.nan if self._command_fault == "nan" else held
        else:
            command = self._input_port.Eval(context)[0]
        output.SetAtIndex(0, command)


def insert_command_faults(
    builder: DiagramBuilder,
    command_port: OutputPort,
    faults: Any,
    released_command: float,
    damper: bool = True,
) -> OutputPort:
    """The port to feed the damper: ``command_port`` itself when no command
    or damper fault is selected, else the output of a :class:`CommandFault`.
    ``damper=False`` injects only the strategy's faults (a builder that puts
    the damper's own faults further down the path)."""
    if faults is None:
        return command_port
    damper_fault = faults.damper_fault if damper else "none"
    if faults.command_fault == "none" and damper_fault == "none":
        return command_port
    fault = builder.AddNamedSystem(
        "command_fault",
        CommandFault(
            faults.command_fault,
            faults.command_fault_time,
            damper_fault,
            faults.damper_fault_time,
            released_command,
        ),
    )
    builder.Connect(command_port, fault.get_damper_command_input_port())
    return fault.get_damper_command_output_port()


def insert_actuator_faults(
    builder: DiagramBuilder, force_port: OutputPort, faults: Any
) -> OutputPort:
    """Test bed: a stuck servo (the caliper force stays at its value at
    ``servo_fault_time``) and a snapped cable (``damper_fault``: no force)
    on the servo-to-caliper path."""
    if faults is None or (faults.servo_fault == "none" and faults.damper_fault == "none"):
        return force_port
    fault = builder.AddNamedSystem(
        "actuator_fault",
        CommandFault(
            "frozen" if faults.servo_fault == "stuck" else "none",
            faults.servo_fault_time,
            faults.damper_fault,
            faults.damper_fault_time,
            0.0,
        ),
    )
    builder.Connect(force_port, fault.get_damper_command_input_port())
    return fault.get_damper_command_output_port()


class DutySaturation(LeafSystem):
    """A motor board that, from ``start``, delivers at most ``limit`` percent."""

    def __init__(self, limit: float, start: float) -> None:
        super().__init__()
        if not (math.isfinite(limit) and limit >= 0):
            raise ValueError(f"driver_duty_limit = {limit} is out of range: accepted >= 0 %")
        self._limit = float(limit)
        self._duty_port = self.DeclareVectorInputPort("duty", BasicVector(1))
        self._active_index = self.DeclareDiscreteState([0.0])
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            period_sec=_NEVER, offset_sec=start, update=self._on_start
        )
        self._output_port = self.DeclareVectorOutputPort(
            "duty",
            BasicVector(1),
            self._calc_duty,
            prerequisites_of_calc={
                self._duty_port.ticket(),
                self.discrete_state_ticket(self._active_index),
            },
        )

    def get_duty_input_port(self):
        return self._duty_port

    def get_duty_output_port(self):
        return self._output_port

    def _on_start(self, context: Context, state: State) -> None:
        state.get_mutable_discrete_state(self._active_index).SetAtIndex(0, 1.0)

    def _calc_duty(self, context: Context, output) -> None:
        duty = self._duty_port.Eval(context)[0]
        if context.get_discrete_state(self._active_index).GetAtIndex(0) > 0.5:
            duty = min(max(duty, -self._limit), self._limit)
        output.SetAtIndex(0, duty)


def insert_driver_fault(builder: DiagramBuilder, duty_port: OutputPort, faults: Any) -> OutputPort:
    """Test bed: the duty the motor receives (saturated after the fault time)."""
    if faults is None or faults.driver_fault == "none":
        return duty_port
    if faults.driver_fault not in DRIVER_FAULTS:
        raise ValueError(f"driver_fault = {faults.driver_fault!r} is not one of {DRIVER_FAULTS}")
    fault = builder.AddNamedSystem(
        "driver_fault", DutySaturation(faults.driver_duty_limit, faults.driver_fault_time)
    )
    builder.Connect(duty_port, fault.get_duty_input_port())
    return fault.get_duty_output_port()


class EncoderFault(LeafSystem):
    """An encoder reading that fails from ``start`` (noise, dropout, stuck).

    The test bed's encoders are stateless and read at the controllers'
    ticks (``period``); so is this: its output is the reading as the
    readers get it at a tick. It remembers what it delivered at every tick
    (a periodic update at the same instants, which Drake computes from the
    pre-update state, so no tick is delayed): a dropped sample hands out
    that last value, a stuck encoder the value it had at ``start``. Draws
    are seeded per tick index, so a run is reproducible.
    """

    def __init__(
        self,
        kind: str,
        start: float,
        period: float,
        noise_std: float = 0.0,
        dropout_rate: float = 0.0,
        seed: int = 0,
    ) -> None:
        super().__init__()
        if kind not in SENSOR_FAULTS or kind == "none":
            raise ValueError(f"sensor_fault = {kind!r} is not one of {SENSOR_FAULTS[1:]}")
        self._kind, self._start, self._period = kind, float(start), float(period)
        self._noise_std, self._dropout_rate = float(noise_std), float(dropout_rate)
        self._seed = int(seed)
        self._reading_port = self.DeclareVectorInputPort("reading", BasicVector(1))
        #: [last delivered reading, stuck (0/1)]
        self._memory_index = self.DeclareDiscreteState([0.0, 0.0])
        self.DeclareInitializationUnrestrictedUpdateEvent(self._on_tick)
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            period_sec=self._period, offset_sec=0.0, update=self._on_tick
        )
        if kind == "stuck":
            self.DeclarePeriodicUnrestrictedUpdateEvent(
                period_sec=_NEVER, offset_sec=self._start, update=self._on_stuck
            )
        self._output_port = self.DeclareVectorOutputPort(
            "reading", BasicVector(1), self._calc_reading
        )

    def get_reading_input_port(self):
        return self._reading_port

    def get_reading_output_port(self):
        return self._output_port

    def _draw(self, k: int) -> tuple[float, float]:
        """(uniform, normal) of tick ``k``."""
        rng = np.random.default_rng([self._seed, k])
        return float(rng.random()), float(rng.standard_normal())

    def _delivered(self, context: Context) -> float:
        last, stuck = context.get_discrete_state(self._memory_index).value()
        reading = self._reading_port.Eval(context)[0]
        t = context.get_time()
        if stuck > 0.5:
            return last
        if t < self._start:
            return reading
        k = int(round(t / self._period))
        uniform, normal = self._draw(k)
        if self._kind == "noise":
            return reading + self._noise_std * normal
        if self._kind == "dropout" and uniform < self._dropout_rate:
            return last
        return reading

    def _calc_reading(self, context: Context, output) -> None:
        output.SetAtIndex(0, self._delivered(context))

    def _on_tick(self, context: Context, state: State) -> None:
        state.get_mutable_discrete_state(self._memory_index).SetAtIndex(0, self._delivered(context))

    def _on_stuck(self, context: Context, state: State) -> None:
        memory = state.get_mutable_discrete_state(self._memory_index)
        memory.SetAtIndex(0, self._reading_port.Eval(context)[0])
        memory.SetAtIndex(1, 1.0)


def insert_sensor_fault(
    builder: DiagramBuilder, reading_port: OutputPort, faults: Any, encoder: str, period: float
) -> OutputPort:
    """Test bed: the reading of ``encoder`` (``arm`` or ``motor``) as the
    controllers and the logger get it."""
    if faults is None or faults.sensor_fault == "none" or faults.sensor_fault_encoder != encoder:
        return reading_port
    fault = builder.AddNamedSystem(
        f"{encoder}_encoder_fault",
        EncoderFault(
            faults.sensor_fault,
            faults.sensor_fault_time,
            period,
            noise_std=math.radians(faults.sensor_noise_deg),
            dropout_rate=faults.sensor_dropout_rate,
            seed=faults.sensor_fault_seed,
        ),
    )
    builder.Connect(reading_port, fault.get_reading_input_port())
    return fault.get_reading_output_port()


class FailingQp:
    """Wraps an MPC's QP so that each solve fails with probability ``rate``.

    The solve still runs (its time and iterations are counted); only its
    result is reported as failed, so the controller takes its fallback.
    Draws are seeded per solve index: a run is reproducible.
    """

    def __init__(self, qp: Any, rate: float, seed: int = 0) -> None:
        if not (0.0 <= rate <= 1.0):
            raise ValueError(f"qp_failure_rate = {rate} is out of range: accepted 0 to 1")
        self._qp, self._rate, self._seed = qp, float(rate), int(seed)
        self.solves = 0
        self.injected = 0

    def __getattr__(self, name: str) -> Any:  # everything else is the real QP's
        return getattr(self._qp, name)

    def solve(self, *args, **kwargs):
        solution = self._qp.solve(*args, **kwargs)
        index, self.solves = self.solves, self.solves + 1
        if np.random.default_rng([self._seed, index]).random() < self._rate:
            self.injected += 1
            return dataclasses.replace(solution, ok=False, status="injected failure")
        return solution


def wrap_qp_faults(qp: Any, faults: Any) -> Any:
    """The MPC's QP, failing as ``faults.qp_fault`` selects (or itself)."""
    if faults is None or getattr(faults, "qp_fault", "none") == "none":
        return qp
    return FailingQp(qp, faults.qp_failure_rate)
