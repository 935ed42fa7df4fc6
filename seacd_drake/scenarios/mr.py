"""The mr scenario (thesis chapter 5): prescribed motor, rotary MR damper."""

import dataclasses as dc
import math
from typing import ClassVar

from seacd_drake.scenarios.base import Scenario
from seacd_drake.scenarios.config import (
    ConfigError,
    ControlConfig,
    MoveConfig,
    SimulationConfig,
    param,
    register,
)
from seacd_drake.scenarios.faults import CommandFaultsConfig
from seacd_drake.scenarios.lqr_config import LqrConfig
from seacd_drake.scenarios.mpc_config import MpcConfig
from seacd_drake.systems.dampers import BoucWenMrDamper, DamperLaw, MrDamper

#: the fluid's yield-stress range (LORD MRF-140CG, thesis table 5), Pa
MRF_140CG_MAX_YIELD_STRESS = 60e3


@dc.dataclass
class MrDamperConfig:
    """Rotary Bingham MR damper: geometry and fluid of thesis table 5."""

    yield_stress_on: float = param(
        10e3,
        "Pa",
        "yield stress with the field on (the damping command)",
        ge=0.0,
        le=MRF_140CG_MAX_YIELD_STRESS,
    )
    R1: float = param(0.020, "m", "inner radius of the shear faces", ge=0.0, le=10.0)
    R2: float = param(0.080, "m", "outer radius of the shear faces", gt=0.0, le=10.0)
    gap: float = param(0.2e-3, "m", "fluid gap h of each face", gt=0.0, le=0.1)
    faces: int = param(2, "", "number of shear faces n", gt=0, le=1000)
    eta: float = param(0.280, "Pa·s", "post-yield (plastic) viscosity", ge=0.0, le=1e3)
    mr_model: str = param(
        "bingham",
        "",
        "bingham: stick/slip mode; bouc-wen: hysteretic state (Spencer 1997)",
        choices=("bingham", "bouc-wen"),
    )
    bouc_wen_yield_deg: float = param(
        0.05,
        "deg",
        "bouc-wen: deflection at which the hysteresis saturates (yield)",
        gt=0.0,
        le=10.0,
    )
    field_lag: float = param(
        0.0,
        "s",
        "first-order lag of the yield stress behind the command (0: off)",
        ge=0.0,
        le=1.0,
    )

    def law(self) -> DamperLaw:
        bingham = MrDamper(
            R1=self.R1,
            R2=self.R2,
            h=self.gap,
            n=self.faces,
            eta=self.eta,
            yield_stress_max=MRF_140CG_MAX_YIELD_STRESS,
        )
        if self.mr_model == "bouc-wen":
            return BoucWenMrDamper(bingham, yield_angle=math.radians(self.bouc_wen_yield_deg))
        return bingham


def _chapter5_control() -> ControlConfig:
    """Chapter 5 arms the crossing logic 0.2 s after the move; window 0.4 s."""
    return ControlConfig(arm_delay=0.2, hold_window=0.4)


def _chapter5_mpc() -> MpcConfig:
    """5 ms periods, so the 40-step horizon (200 ms) spans a whole braking
    (the arm at 3 rad/s stops in about 0.15 s at 10 kPa); DAQP, an active-set
    solver, since the optimum sits on the yield-torque bounds, where OSQP
    needs hundreds to thousands of iterations."""
    return MpcConfig(mpc_period=5e-3, qp_solver="daqp-direct")


@register
@dc.dataclass
class MrScenario(Scenario):
    """Thesis chapter 5: prescribed motor motion, rotary MR damper.

    The damper command is the yield stress (Pa): released = field off (0),
    damping = ``yield_stress_on``. With the field on, the damper sticks
    (the arm locks to the motor) while the torque needed to hold it stays
    within the yield torque.
    """

    kind: ClassVar[str] = "mr"
    Jl: float = param(1.0, "kg·m²", "arm (load) inertia", ge=1e-6, le=1e6)
    k: float = param(2.0, "N·m/rad", "spring rate", gt=0.0, le=1e9)
    damper: MrDamperConfig = dc.field(default_factory=MrDamperConfig)
    move: MoveConfig = dc.field(default_factory=MoveConfig)
    control: ControlConfig = dc.field(default_factory=_chapter5_control)
    lqr: LqrConfig = dc.field(default_factory=LqrConfig)
    mpc: MpcConfig = dc.field(default_factory=_chapter5_mpc)
    simulation: SimulationConfig = dc.field(default_factory=SimulationConfig)
    faults: CommandFaultsConfig = dc.field(default_factory=CommandFaultsConfig)

    def damper_law(self) -> DamperLaw:
        return self.damper.law()

    def command_range(self) -> tuple[float, float]:
        """(released, damping) commands: field off, field at ``yield_stress_on``."""
        return (0.0, self.damper.yield_stress_on)

    def damper_lag(self) -> float:
        """Time constant of the field's first-order lag, s (0: none)."""
        return self.damper.field_lag

    def check(self) -> None:
        """Cross-field checks beyond the per-field ranges."""
        if not self.damper.R2 > self.damper.R1:
            raise ConfigError(
                f"R2 = {self.damper.R2:g} is out of range: accepted > R1 = {self.damper.R1:g} m"
            )
        end = self.move.move_start + self.move.move_time
        if self.simulation.duration <= end:
            raise ConfigError(
                f"duration = {self.simulation.duration:g} is out of range: "
                f"accepted > move_start + move_time = {end:g} s"
            )
