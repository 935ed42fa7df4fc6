"""Fix every input of a ``SeaPlant`` on a context, for tests that evaluate it directly."""

from __future__ import annotations


def fix_inputs(
    plant, context, command: float, tau_ext: float = 0.0, motion=(0.0, 0.0, 0.0), tau_m: float = 0.0
) -> None:
    """The damper command and external torque, then the prescribed motor
    motion (angle, velocity, acceleration) or the motor torque."""
    plant.get_damper_command_input_port().FixValue(context, [command])
    plant.get_external_torque_input_port().FixValue(context, [tau_ext])
    if plant.prescribed:
        plant.get_motor_motion_input_port().FixValue(context, list(motion))
    else:
        plant.get_motor_torque_input_port().FixValue(context, [tau_m])
