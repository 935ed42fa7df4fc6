"""Constant damper commands: the passive SEA and the locked (stiff) joint."""

from __future__ import annotations

from pydrake.systems.framework import Diagram, DiagramBuilder, OutputPort
from pydrake.systems.primitives import ConstantVectorSource

from seacd_drake.controllers.strategy_setup import StrategySetup


class ConstantDamperCommand(Diagram):
    """Outputs one fixed ``damper_command`` (N·m·s/rad, Pa or N).

    A C++ ``ConstantVectorSource`` under the strategy's port name: no state and
    no Python on the hot path, and it converts to AutoDiffXd and Expression, so
    a diagram driven by it can be differentiated and written symbolically.
    """

    def __init__(self, command: float) -> None:
        super().__init__()
        builder = DiagramBuilder()
        source = builder.AddNamedSystem("command", ConstantVectorSource([float(command)]))
        self._damper_command_index = builder.ExportOutput(
            source.get_output_port(), "damper_command"
        )
        builder.BuildInto(self)

    def get_damper_command_output_port(self) -> OutputPort:
        return self.get_output_port(self._damper_command_index)


def make_passive(setup: StrategySetup) -> ConstantDamperCommand:
    """The SEA: the damper stays at its lowest setting."""
    return ConstantDamperCommand(setup.command_low)


def make_locked(setup: StrategySetup) -> ConstantDamperCommand:
    """The stiff joint: the damper stays at its highest setting."""
    return ConstantDamperCommand(setup.command_high)
