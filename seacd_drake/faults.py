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

import math
from typing import Any

from pydrake.systems.framework import (
    BasicVector,
    Context,
    DiagramBuilder,
    LeafSystem,
    OutputPort,
    State,
)

from seacd_drake.scenarios.faults import COMMAND_FAULTS, DAMPER_FAULTS

_NEVER = 1e12  # period of one-shot timed events, s


class CommandFault(LeafSystem):
    """Passes ``damper_command`` through until its faults start.

    * strategy fault ``nan``: outputs NaN from ``command_fault_time`` (the
      plant rejects it with :class:`~seacd_drake.plant.DamperCommandError`);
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
                period_sec=_NEVER, offset_sec=command_fault_time,
                update=self._on_strategy_fault,
            )
        if damper_fault != "none":
            self.DeclarePeriodicUnrestrictedUpdateEvent(
                period_sec=_NEVER, offset_sec=damper_fault_time,
                update=self._on_damper_fault,
            )
        # Recomputed only when the command or the fault state changes, not at
        # every derivative evaluation (the healthy command is piecewise constant).
        self._output_port = self.DeclareVectorOutputPort(
            "damper_command", BasicVector(1), self._calc_command,
            prerequisites_of_calc={
                self._input_port.ticket(), self.discrete_state_ticket(self._fault_index)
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
        strategy_broken, held, damper_broken = context.get_discrete_state(
            self._fault_index
        ).value()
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
) -> OutputPort:
    """The port to feed the damper: ``command_port`` itself when no command
    or damper fault is selected, else the output of a :class:`CommandFault`."""
    if faults is None or not faults.any_command_fault:
        return command_port
    fault = builder.AddNamedSystem(
        "command_fault",
        CommandFault(
            faults.command_fault, faults.command_fault_time,
            faults.damper_fault, faults.damper_fault_time, released_command,
        ),
    )
    builder.Connect(command_port, fault.get_damper_command_input_port())
    return fault.get_damper_command_output_port()
