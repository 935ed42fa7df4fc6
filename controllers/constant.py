"""Constant damper commands: the passive SEA and the locked (stiff) joint."""

from __future__ import annotations

from pydrake.systems.framework import LeafSystem
from seacd_drake.controllers.strategy_setup import StrategySetup


class ConstantDamperCommand(LeafSystem):
    """Outputs one fixed ``damper_command`` (N·m·s/rad, Pa or N)."""

    def __init__(self, command: float) -> None:
        super().__init__()
        self._command_index = self.DeclareDiscreteState([float(command)])
        self._damper_command_port = self.DeclareStateOutputPort(
            "damper_command", self._command_index
        )

    def get_damper_command_output_port(self):
        return self._damper_command_port


def make_passive(setup: StrategySetup) -> ConstantDamperCommand:
    """The SEA: the damper stays at its lowest setting."""
    return ConstantDamperCommand(setup.command_low)


def make_locked(setup: StrategySetup) -> ConstantDamperCommand:
    """The stiff joint: the damper stays at its highest setting."""
    return ConstantDamperCommand(setup.command_high)
