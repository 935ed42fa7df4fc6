"""An eddy-current damper law: torque proportional to field squared times speed.

A conducting disc (conductivity ``sigma``, thickness ``thickness``) turns at
the relative speed ``edot`` through the air gap of electromagnet poles of
total area ``pole_area`` at radius ``radius``. Below the brake's critical
speed the induced current density under a pole is ``sigma * edot * radius *
B``; its Joule loss over the pole volume, divided by the speed, gives the
torque (the low-speed law of eddy-current brakes, e.g. J. H. Wouterse,
"Critical torque and speed of eddy current brake with widely separated soft
iron poles", IEE Proceedings B 138(4), 153-158, 1991):

    tau_d = (b0 + shape_factor * sigma * thickness * pole_area * radius**2 * B**2) * edot

``shape_factor`` (0, 1] takes the current's return path outside the poles
into account (0.5 is typical of a pole much smaller than the disc); ``b0``
is the bearings' viscous loss. The command is the air-gap field ``B`` in
tesla, ``0`` to ``field_max`` (the iron's saturation, about 1.5 T; the coil
current sets ``B`` in proportion below saturation). Like a viscous damper it
cannot stick and only dissipates. Above the critical speed the real torque
falls off; this law does not model that.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from seacd_drake.systems.dampers import DamperLaw, Scalar


def _positive(name: str, value: float, upper: float | None = None) -> None:
    if not (math.isfinite(value) and value > 0 and (upper is None or value <= upper)):
        accepted = f"> 0 and <= {upper:g}" if upper is not None else "> 0"
        raise ValueError(f"{name} = {value} is out of range: accepted {accepted}")


@dataclass(frozen=True)
class EddyCurrentDamper(DamperLaw):
    """Eddy-current brake; the command is the air-gap field, T (see the module doc)."""

    sigma: float = 5.8e7  # S/m, copper
    thickness: float = 8e-3  # m, disc
    pole_area: float = 6e-3  # m², all poles together
    radius: float = 0.15  # m, pole centre to axis
    shape_factor: float = 0.5
    field_max: float = 1.2  # T
    b0: float = 2.0  # N·m·s/rad, bearings
    command_name = "field"
    command_unit = "T"

    #: viscous coefficient per tesla squared, N·m·s/(rad·T²); from the geometry
    c_field: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("sigma", "thickness", "pole_area", "radius", "field_max"):
            _positive(name, getattr(self, name))
        _positive("shape_factor", self.shape_factor, upper=1.0)
        if not (math.isfinite(self.b0) and self.b0 >= 0):
            raise ValueError(f"b0 = {self.b0} is out of range: accepted >= 0")
        object.__setattr__(
            self,
            "c_field",
            self.shape_factor * self.sigma * self.thickness * self.pole_area * self.radius**2,
        )

    @property
    def command_range(self) -> tuple[float, float]:
        return (0.0, self.field_max)

    @property
    def can_stick(self) -> bool:
        return False

    def yield_torque(self, command: Scalar) -> Scalar:
        return 0.0 * command

    def viscous_coefficient(self, command: Scalar) -> Scalar:
        b = self.clip_command(command)
        return self.b0 + self.c_field * b * b

    def static_limit(self, command: Scalar) -> Scalar:
        return 0.0 * command
