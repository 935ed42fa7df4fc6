"""Scenario ``eddy``: the ideal scenario (thesis chapter 2) with an eddy-current damper.

The prescribed move, spring and arm of ``ideal``; the damper is the
``eddy-current`` law, looked up by name in the damper-law registry (where
this plugin's entry point put it). Its command is the air-gap field: released
0 T, damping ``field_max``. The diagram is the ideal one (``diagram_kind``).
No ``from __future__ import annotations`` here: Drake's YAML loader reads the
field types at run time.
"""

import dataclasses as dc
from typing import ClassVar

from seacd_drake.scenarios.config import param
from seacd_drake.scenarios.ideal import IdealScenario
from seacd_drake.systems.damper_laws import make_damper_law
from seacd_drake.systems.dampers import DamperLaw


@dc.dataclass
class EddyDamperConfig:
    """Eddy-current brake: disc, poles and field (see ``eddy_current``)."""

    conductivity: float = param(5.8e7, "S/m", "disc conductivity (copper)", gt=0.0, le=1e9)
    disc_thickness: float = param(8e-3, "m", "disc thickness", gt=0.0, le=1.0)
    pole_area: float = param(6e-3, "m²", "area of all poles together", gt=0.0, le=10.0)
    pole_radius: float = param(0.15, "m", "radius of the pole centres", gt=0.0, le=10.0)
    shape_factor: float = param(0.5, "", "return-path factor of the eddy currents", gt=0.0, le=1.0)
    field_max: float = param(
        1.2, "T", "air-gap field when damping (iron saturates ~1.5 T)", gt=0.0, le=3.0
    )
    b0: float = param(2.0, "N·m·s/rad", "bearing damping, field off", ge=0.0, le=1e9)

    def law(self) -> DamperLaw:
        return make_damper_law(
            "eddy-current",
            sigma=self.conductivity,
            thickness=self.disc_thickness,
            pole_area=self.pole_area,
            radius=self.pole_radius,
            shape_factor=self.shape_factor,
            field_max=self.field_max,
            b0=self.b0,
        )


@dc.dataclass
class EddyScenario(IdealScenario):
    """The ideal scenario with an eddy-current damper; command = field, T."""

    kind: ClassVar[str] = "eddy"
    diagram_kind: ClassVar[str] = "ideal"
    # a new damper config in place of the ideal one's (the diagram reads only
    # damper_law() and command_range(), which the base class derives from it)
    damper: EddyDamperConfig = dc.field(  # type: ignore[assignment]
        default_factory=EddyDamperConfig
    )
