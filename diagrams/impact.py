"""The impact diagram: the prescribed-motion SEA with an obstacle in the way.

    ... prescribed diagram ... SeaPlant --plant_state--> ObstacleContact
                                  ^                        |
                                  +----external_torque-----+
    strategy --damper_command--> [CollisionReflex] --> SeaPlant

The contact reads the plant's state port (no direct feedthrough), so the
loop through the external torque is not algebraic.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pydrake.systems.framework import DiagramBuilder, OutputPort

from seacd_drake.diagrams.built import BuiltDiagram
from seacd_drake.diagrams.prescribed import LoadWiring, build_prescribed
from seacd_drake.scenarios.base import Scenario
from seacd_drake.systems.contact import CONTACT_COLUMNS, CollisionReflex, ObstacleContact


def _obstacle_load(
    builder: DiagramBuilder, plant, motor, scenario: Scenario, command_port: OutputPort
) -> LoadWiring:
    cfg = scenario.impact
    pulse = None
    if cfg.pulse_torque != 0.0:
        pulse = (cfg.pulse_start, cfg.pulse_duration, cfg.pulse_torque)
    contact = builder.AddNamedSystem(
        "obstacle",
        ObstacleContact(
            scenario.obstacle_angle(),
            scenario.side(),
            cfg.contact_stiffness,
            cfg.contact_damping,
            plant.num_continuous_states(),
            pulse=pulse,
        ),
    )
    builder.Connect(plant.get_state_output_port(), contact.get_plant_state_input_port())
    builder.Connect(motor.get_motor_motion_output_port(), contact.get_motor_motion_input_port())
    command = command_port
    systems: dict[str, Any] = {"obstacle": contact}
    if scenario.reflex.collision_reflex:
        low, _ = scenario.command_range()
        reflex = builder.AddNamedSystem(
            "collision_reflex", CollisionReflex(low, scenario.reflex.reflex_delay)
        )
        builder.Connect(command_port, reflex.get_damper_command_input_port())
        builder.Connect(contact.get_contact_output_port(), reflex.get_contact_input_port())
        command = reflex.get_damper_command_output_port()
        systems["collision_reflex"] = reflex
    # the command the damper gets is recorded as "field" (prescribed builder)
    groups = [(contact.get_contact_output_port(), CONTACT_COLUMNS)]
    return LoadWiring(contact.get_external_torque_output_port(), command, groups, systems)


def derive_contact_columns(columns: dict, scenario: Scenario) -> None:
    """Arm acceleration and contact torque rate (for Hermite peaks) from the
    logged state, damper torque and contact (after the prescribed columns)."""
    side = scenario.side()
    external = -side * columns["contact_torque"] + columns["pulse_torque"]
    accel = (external - scenario.k * columns["e"] - columns["damper_torque"]) / scenario.Jl
    columns["arm_acceleration"] = accel
    pushing = (columns["in_contact"] > 0.5) & (columns["contact_torque"] > 0.0)
    cfg = scenario.impact
    rate = cfg.contact_stiffness * columns["penetration_rate"] + cfg.contact_damping * side * accel
    columns["contact_torque_rate"] = np.where(pushing, rate, 0.0)


def build_impact(scenario: Scenario, strategy_name: str) -> BuiltDiagram:
    """Wire the impact ``scenario`` with the strategy ``strategy_name``."""
    built = build_prescribed(scenario, strategy_name, load=_obstacle_load)
    prescribed_columns = built.derive_columns

    def derive(columns: dict) -> None:
        prescribed_columns(columns)
        derive_contact_columns(columns, scenario)

    built.derive_columns = derive
    return built
