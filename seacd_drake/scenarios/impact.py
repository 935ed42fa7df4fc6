"""The impact scenario: the moving arm meets an obstacle (collision safety).

The ideal scenario's SEA (prescribed 120° motor move in 20 ms, Jl = 5,
k = 80, switchable viscous damper) with a stiff obstacle in the arm's way,
or an external torque pulse on the arm. It measures the thesis' premise:
a compliant joint limits what an obstacle feels; a damper that is high while
the motor moves couples the motor's (here: infinite, position-controlled)
impedance to the arm again.

Defaults and why:

* ``obstacle_deg = 60``: half the move. The arm meets it in mid-swing,
  before it first crosses the motor position (about 1.25 s passive, 1.07 s
  with b = 52): the strategies act as they would in free motion until the
  impact. ``obstacle_deg = 140`` puts it in the overshoot instead, where
  bang-bang is damping.
* ``contact_stiffness = 2e4`` N·m/rad: 250 times the SEA spring, a rigid
  object next to the joint, while the contact frequency sqrt(kc/Jl) =
  63 rad/s stays 16 times the SEA's 4 rad/s, which the error-controlled
  integrator resolves (the peak is rebuilt between steps by Hermite
  interpolation: 50 ms and 1 ms maximum steps give the same peak to 3e-7).
* ``contact_damping = 63`` N·m·s/rad: contact damping ratio
  bc / (2 sqrt(kc Jl)) = 0.1, a mostly elastic obstacle.
* impact time: set by the arm's own motion (the obstacle is there from
  t = 0); a torque pulse (``pulse_torque`` != 0) starts at ``pulse_start =
  1.5 s``, in the passive SEA's first overshoot, and lasts ``pulse_duration
  = 10 ms`` (a knock, shorter than the SEA's period of 1.6 s).
* ``collision_reflex``: off; when on, the damper is released
  ``reflex_delay = 5 ms`` after the contact begins (a 1 kHz detector with a
  few samples of filtering).
"""

import dataclasses as dc
import math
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
from seacd_drake.scenarios.lqr_config import LqrConfig
from seacd_drake.scenarios.mpc_config import MpcConfig, damper_torque_mpc
from seacd_drake.systems.dampers import DamperLaw


@dc.dataclass
class ObstacleConfig:
    """A stiff unilateral spring-damper at a set arm angle, and a torque pulse."""

    obstacle: bool = param(True, "", "an obstacle is in the arm's way")
    obstacle_deg: float = param(
        60.0, "deg", "arm angle of the obstacle's surface (on the move's side)", ge=-3600, le=3600
    )
    contact_stiffness: float = param(2e4, "N·m/rad", "contact spring rate", gt=0.0, le=1e9)
    contact_damping: float = param(63.0, "N·m·s/rad", "contact damping", ge=0.0, le=1e7)
    pulse_torque: float = param(
        0.0,
        "N·m",
        "external torque pulse on the arm (0: none; negative opposes a positive move)",
        ge=-1e6,
        le=1e6,
    )
    pulse_start: float = param(1.5, "s", "start of the torque pulse", ge=0.0)
    pulse_duration: float = param(0.01, "s", "length of the torque pulse", gt=0.0, le=100.0)


@dc.dataclass
class ReflexConfig:
    """Optional collision reflex: release the damper on a detected impact."""

    collision_reflex: bool = param(False, "", "release the damper once contact is detected")
    reflex_delay: float = param(
        0.005, "s", "detection latency from contact to release", ge=0.0, le=10.0
    )


def _impact_simulation() -> SimulationConfig:
    """5 s: the bounces are over, the arm presses on the obstacle, and the
    4 s metrics window after the move fits."""
    return SimulationConfig(duration=5.0)


@register
@dc.dataclass
class ImpactScenario(Scenario):
    """The ideal SEA-CD meeting an obstacle (see module doc for the defaults)."""

    kind: ClassVar[str] = "impact"
    Jl: float = param(5.0, "kg·m²", "arm (load) inertia", ge=1e-6, le=1e6)
    k: float = param(80.0, "N·m/rad", "spring rate", gt=0.0, le=1e9)
    damper: ViscousDamperConfig = dc.field(default_factory=ViscousDamperConfig)
    move: MoveConfig = dc.field(default_factory=MoveConfig)
    impact: ObstacleConfig = dc.field(default_factory=ObstacleConfig)
    reflex: ReflexConfig = dc.field(default_factory=ReflexConfig)
    control: ControlConfig = dc.field(default_factory=ControlConfig)
    lqr: LqrConfig = dc.field(default_factory=LqrConfig)
    mpc: MpcConfig = dc.field(default_factory=damper_torque_mpc)
    simulation: SimulationConfig = dc.field(default_factory=_impact_simulation)

    def damper_law(self) -> DamperLaw:
        return self.damper.law()

    def command_range(self) -> tuple[float, float]:
        """(released, damping) commands of the switching strategies."""
        return self.damper_law().command_range

    def side(self) -> float:
        """+1 if the move (and the obstacle) is towards positive angles."""
        return 1.0 if self.move.move_deg >= 0 else -1.0

    def obstacle_angle(self) -> float | None:
        """The obstacle's surface angle, rad (None: no obstacle)."""
        return math.radians(self.impact.obstacle_deg) if self.impact.obstacle else None

    def check(self) -> None:
        """Cross-field checks beyond the per-field ranges."""
        end = self.move.move_start + self.move.move_time
        if self.simulation.duration <= end:
            raise ConfigError(
                f"duration = {self.simulation.duration:g} is out of range: "
                f"accepted > move_start + move_time = {end:g} s"
            )
        if self.impact.obstacle and not self.side() * self.impact.obstacle_deg > 0:
            raise ConfigError(
                f"obstacle_deg = {self.impact.obstacle_deg:g} is out of range: accepted "
                "on the move's side of the start (same sign as move_deg, not 0)"
            )
