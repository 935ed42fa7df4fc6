"""What every scenario offers the layers above: the base class of the
scenario dataclasses, with the hooks the builders, controllers and analyses
call, and their defaults.

A scenario dataclass subclasses :class:`Scenario` and is ``@register``-ed
(:mod:`seacd_drake.scenarios.config`). Its optional parts (``faults``,
``mpc``, ``lqr``) are dataclass fields where the scenario has them; the
class-level ``None`` below stands in where it does not, so callers read
``scenario.faults`` without probing. Not a dataclass itself: Drake's
``yaml_load_typed`` reads only the subclass' fields.
"""

from typing import Any, ClassVar

from seacd_drake.scenarios.config import ControlConfig, MoveConfig, SimulationConfig
from seacd_drake.systems.dampers import DamperLaw


class Scenario:
    """A scenario kind's parameters and hooks (see module doc)."""

    #: the scenario's name on the command line and in tables
    kind: ClassVar[str]
    #: the built-in diagram a scenario without a builder of its own uses
    #: (e.g. a plugin scenario wired like ``ideal``), or None
    diagram_kind: ClassVar[str | None] = None
    #: arm (load) inertia, kg·m², and spring rate, N·m/rad
    Jl: float
    k: float
    move: MoveConfig
    control: ControlConfig
    simulation: SimulationConfig
    #: motor inertia, kg·m², where the motor is integrated (None: prescribed motion)
    Jm: ClassVar[float | None] = None
    #: optional parts; a scenario that has one declares it as a field
    faults: Any = None
    mpc: Any = None
    lqr: Any = None

    def damper_law(self) -> DamperLaw:
        """The damper law the plant integrates."""
        raise NotImplementedError(f"scenario {self.kind!r} defines no damper_law()")

    def command_range(self) -> tuple[float, float]:
        """The damper command's ``(low, high)``: released and fully on."""
        raise NotImplementedError(f"scenario {self.kind!r} defines no command_range()")

    def damper_lag(self) -> float:
        """Time constant of the damper's field after its command, s (0: none)."""
        return 0.0

    def obstacle_angle(self) -> float | None:
        """Angle of an obstacle in the arm's way, rad, or None."""
        return None

    def linearization_obstacle(self) -> str | None:
        """Why the plant cannot be linearized in slip, or None if it can."""
        return None

    def check(self) -> None:
        """Cross-field checks after loading; raise ConfigError naming the fields."""
