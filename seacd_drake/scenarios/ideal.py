"""The ideal scenario (thesis chapter 2): prescribed motor, switchable viscous damper."""

import dataclasses as dc
from typing import ClassVar

from seacd_drake.scenarios.base import Scenario
from seacd_drake.scenarios.config import (
    ConfigError,
    ControlConfig,
    MoveConfig,
    SimulationConfig,
    ViscousDamperConfig,
    param,
    register,
)
from seacd_drake.scenarios.faults import CommandFaultsConfig
from seacd_drake.scenarios.lqr_config import LqrConfig
from seacd_drake.scenarios.mpc_config import MpcConfig, damper_torque_mpc
from seacd_drake.systems.dampers import DamperLaw


def _ideal_simulation() -> SimulationConfig:
    """20 s with steps up to 0.2 s. The ramp knots are timed events and every
    switch a witness or a timed event, so a long step skips nothing; error
    control sets the step while the arm rings, and at rest the cap alone
    does (at 0.05 s, a third of a bang-bang run's steps were the cap's)."""
    return SimulationConfig(max_step=0.2)


@register
@dc.dataclass
class IdealScenario(Scenario):
    """Thesis chapter 2: prescribed motor motion, switchable viscous damper.

    The thesis writes its parameters per degree; the equation is linear and
    homogeneous in the angle, so the same numbers as SI values give the
    same motion in degrees.
    """

    kind: ClassVar[str] = "ideal"
    Jl: float = param(5.0, "kg·m²", "arm (load) inertia", ge=1e-6, le=1e6)
    k: float = param(80.0, "N·m/rad", "spring rate", gt=0.0, le=1e9)
    damper: ViscousDamperConfig = dc.field(default_factory=ViscousDamperConfig)
    move: MoveConfig = dc.field(default_factory=MoveConfig)
    control: ControlConfig = dc.field(default_factory=ControlConfig)
    lqr: LqrConfig = dc.field(default_factory=LqrConfig)
    mpc: MpcConfig = dc.field(default_factory=damper_torque_mpc)
    simulation: SimulationConfig = dc.field(default_factory=_ideal_simulation)
    faults: CommandFaultsConfig = dc.field(default_factory=CommandFaultsConfig)

    def damper_law(self) -> DamperLaw:
        return self.damper.law()

    def command_range(self) -> tuple[float, float]:
        """(released, damping) commands of the switching strategies."""
        return self.damper_law().command_range

    def check(self) -> None:
        """Cross-field checks beyond the per-field ranges."""
        end = self.move.move_start + self.move.move_time
        if self.simulation.duration <= end:
            raise ConfigError(
                f"duration = {self.simulation.duration:g} is out of range: "
                f"accepted > move_start + move_time = {end:g} s"
            )
