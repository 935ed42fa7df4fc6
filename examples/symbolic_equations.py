"""Lesson: the SEA's equations of motion as symbolic expressions (ToSymbolic).

A Drake system written once for every scalar type can be converted to
``Expression`` and evaluated on symbolic variables: the derivatives it
returns *are* its equations of motion. This prints them for

* the ideal scenario's viscous damper (``tau_d = b * edot``), and
* the MR damper in slip: the yield torque times the slip direction plus the
  viscous term, in the mode the plant's discrete state selects.

    python examples/symbolic_equations.py
"""

from __future__ import annotations

from pydrake.symbolic import Variable

from seacd_drake.systems.dampers import MrDamper, ViscousDamper
from seacd_drake.systems.plant import SeaPlant


def equations(plant, slip_direction=None) -> list:
    """xdot of ``plant`` on symbolic state and inputs."""
    sym = plant.ToSymbolic()
    context = sym.CreateDefaultContext()
    e, wl = Variable("e"), Variable("wl")
    thm, wm, am = Variable("thm"), Variable("wm"), Variable("am")
    context.SetContinuousState([e, wl])
    sym.get_motor_motion_input_port().FixValue(context, [thm, wm, am])
    sym.get_external_torque_input_port().FixValue(context, [Variable("tau_ext")])
    sym.get_damper_command_input_port().FixValue(context, [Variable("u")])
    if slip_direction is not None:  # a stick/slip plant: choose its mode
        sym.set_slip_mode(context, slip_direction)
    return list(sym.EvalTimeDerivatives(context).CopyToVector())


def main() -> None:
    print("viscous damper, b = u clipped to [b0, b0 + b_high] = [2, 52]:")
    for name, expr in zip(
        ("de/dt", "dwl/dt"), equations(SeaPlant(ViscousDamper(2.0, 50.0), 5.0, 80.0)), strict=True
    ):
        print(f"  {name} = {expr}")
    mr = MrDamper(R1=0.02, R2=0.08, h=0.2e-3, n=2, eta=0.28, yield_stress_max=60e3)
    print("MR damper in slip, direction +1 (u = yield stress in Pa):")
    for name, expr in zip(
        ("de/dt", "dwl/dt"), equations(SeaPlant(mr, 1.0, 2.0), slip_direction=1.0), strict=True
    ):
        print(f"  {name} = {expr}")


if __name__ == "__main__":
    main()
