"""Prescribed-motor-motion diagrams (thesis chapters 2 and 5).

    PrescribedMotorMotion --motor_motion--> SeaPlant <--damper_command-- strategy
                                               |                            ^
                                               +------arm_motor_error-------+
    plant + strategy signals --Multiplexer--> TraceRecorder

The motor follows the commanded move exactly; only the arm is integrated.
"""

from __future__ import annotations

import dataclasses as dc
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.primitives import (
    ConstantVectorSource,
    FirstOrderLowPassFilter,
    Multiplexer,
)

from seacd_drake.controllers import StrategySetup, make_strategy
from seacd_drake.diagrams.built import BuiltDiagram, connect_by_name, metrics_spec
from seacd_drake.scenarios.base import Scenario
from seacd_drake.systems.dampers import DamperLaw
from seacd_drake.systems.faults import insert_command_faults
from seacd_drake.systems.motion import PrescribedMotorMotion
from seacd_drake.systems.plant import CompiledSeaPlant, make_plant
from seacd_drake.systems.recording import TraceRecorder
from seacd_drake.systems.signals import MotorMotion

#: recorded columns of the plant's state port (with energy accounting)
STATE_COLUMNS = ["e", "wl", "motor_work", "damper_energy", "external_work", "friction_energy"]
MOTION_COLUMNS = ["thm", "wm", "am"]
#: energy counters among STATE_COLUMNS, recorded in units of the plant's energy_unit
ENERGY_COLUMNS = STATE_COLUMNS[2:]


def energy_unit(scenario: Scenario) -> float:
    """The plant's energy counter unit, J: the spring energy at the full move
    (at least 1 J), so the counters' absolute error target is relative to the
    energies of the run (see ``SeaPlant``'s ``energy_unit``)."""
    return max(1.0, 0.5 * scenario.k * math.radians(scenario.move.move_deg) ** 2)


def derive_columns(
    columns: dict,
    Jl: float,
    k: float,
    unit: float = 1.0,
    damper: DamperLaw | None = None,
    order: Sequence[str] = (),
) -> None:
    """Angles, rates and stored energy from the recorded state and motion;
    the energy counters rescaled to J. With ``damper`` (a law without
    state), also the damper torque the plant made at each sample, from the
    command it read (``field``, else ``command``: clipped to the law's range
    as the plant does) and ``edot``; the recorded columns are then put in
    ``order``, the derived ones after them."""
    if damper is not None:
        low, high = damper.command_range
        realized = columns["field"] if "field" in columns else columns["command"]
        realized = np.minimum(np.maximum(realized, low), high)
        columns["damper_torque"] = damper.slip_torques(columns["wl"] - columns["wm"], realized)
        recorded = {name: columns.pop(name) for name in order}
        rest = dict(columns)
        columns.clear()
        columns.update(recorded)
        columns.update(rest)
    for name in ENERGY_COLUMNS:
        columns[name] = columns[name] * unit
    columns["thl"] = columns["thm"] + columns["e"]
    columns["edot"] = columns["wl"] - columns["wm"]
    columns["reference"] = columns["thm"]
    columns["reference_rate"] = columns["wm"]
    columns["arm_kinetic"] = 0.5 * Jl * columns["wl"] ** 2
    columns["motor_kinetic"] = np.zeros_like(columns["wl"])
    columns["spring"] = 0.5 * k * columns["e"] ** 2


def _set_initial_state(root_context, plant, motor) -> None:
    """Everything at rest at the move's initial angle (the thesis' zero state)."""
    plant.set_initial_state(plant.GetMyMutableContextFromRoot(root_context))
    motor.set_initial_state(root_context)


@dc.dataclass
class LoadWiring:
    """What a load on the arm (an obstacle, a torque pulse) adds to the diagram."""

    #: drives the plant's ``external_torque`` input
    external_torque: OutputPort
    #: the damper command after the load's own logic (e.g. a collision reflex)
    damper_command: OutputPort
    #: extra recorded ``(port, column names)``
    groups: list = dc.field(default_factory=list)
    systems: dict = dc.field(default_factory=dict)


#: ``load(builder, plant, motor, scenario, damper_command) -> LoadWiring``
LoadFactory = Callable[[DiagramBuilder, Any, Any, Any, OutputPort], LoadWiring]


def build_prescribed(
    scenario: Scenario, strategy_name: str, load: LoadFactory | None = None
) -> BuiltDiagram:
    """Wire ``scenario`` (ideal or mr) with the strategy ``strategy_name``.

    ``load`` replaces the zero external torque (see :class:`LoadWiring`).
    """
    builder = DiagramBuilder()
    damper = scenario.damper_law()
    plant = builder.AddNamedSystem(
        "sea_plant",
        make_plant(
            damper,
            scenario.Jl,
            scenario.k,
            energy_accounting=True,
            energy_unit=energy_unit(scenario),
        ),
    )
    motion = scenario.move.motion()
    motor = builder.AddNamedSystem("motor_motion", PrescribedMotorMotion(motion))
    low, high = scenario.command_range()
    setup = StrategySetup(
        damper=damper,
        command_low=low,
        command_high=high,
        motion=motion,
        move_start=scenario.move.move_start,
        params=scenario.control,
        scenario=scenario,
    )
    strategy = builder.AddNamedSystem(strategy_name, make_strategy(strategy_name, setup))

    builder.Connect(motor.get_motor_motion_output_port(), plant.get_motor_motion_input_port())
    command_port = strategy.GetOutputPort("damper_command")
    if load is None:
        external = builder.AddNamedSystem("external_torque", ConstantVectorSource([0.0]))
        wiring = LoadWiring(external.get_output_port(), command_port)
    else:
        wiring = load(builder, plant, motor, scenario, command_port)
    builder.Connect(wiring.external_torque, plant.get_external_torque_input_port())
    # Faults (if the scenario selects any) act on the command the strategy
    # (and a load's reflex) sends; the field lag, part of the damper, follows.
    command_port_to_damper = insert_command_faults(
        builder, wiring.damper_command, scenario.faults, low
    )
    # A damper whose field lags its command (MR coil L/R): a first-order
    # low-pass, a continuous state, between the strategy and the plant.
    lag = scenario.damper_lag()
    field_port = command_port_to_damper
    if lag > 0.0:
        field = builder.AddNamedSystem("damper_field", FirstOrderLowPassFilter(lag, 1))
        builder.Connect(command_port_to_damper, field.get_input_port())
        field_port = field.get_output_port()
    builder.Connect(field_port, plant.get_damper_command_input_port())
    signals = {
        "arm_motor_error": plant.get_arm_motor_error_output_port(),
        "joint_state": plant.get_joint_state_output_port(),
        "plant_state": plant.get_state_output_port(),
        "motor_motion": motor.get_motor_motion_output_port(),
    }
    connect_by_name(builder, strategy, signals, scenario.kind)

    # The compiled plant's damper torque is a Python output (a product of
    # the command and edot, not a C++ gain): recorded, it costs a Python call
    # a sample, two a step under a sampled controller. Its law has no state
    # here, so the torque is rebuilt after the run from the recorded command
    # the plant reads and edot, by the same law on the same floats.
    torque_after_run = isinstance(plant, CompiledSeaPlant) and plant.num_damper_states == 0
    # a damper law with its own state (hysteresis) records it after the energies
    state_columns = STATE_COLUMNS + list(damper.state_names)
    groups = [
        (plant.get_state_output_port(), state_columns),
        (motor.get_motor_motion_output_port(), MOTION_COLUMNS),
        (command_port, ["command"]),
        *([(field_port, ["field"])] if field_port is not command_port else []),
        *([] if torque_after_run else [(plant.get_damper_torque_output_port(), ["damper_torque"])]),
        *wiring.groups,
    ]
    if plant.get_damper_mode_output_port() is not None:
        groups.append((plant.get_damper_mode_output_port(), ["slipping", "direction"]))
    assert len(state_columns) == plant.num_continuous_states()
    assert len(MOTION_COLUMNS) == MotorMotion.size
    mux = builder.AddNamedSystem("signals", Multiplexer([len(c) for _, c in groups]))
    for i, (port, _) in enumerate(groups):
        builder.Connect(port, mux.get_input_port(i))
    columns = [name for _, cols in groups for name in cols]
    # the trace's column order, the damper torque where it was recorded
    order = [name for _, cols in groups for name in cols]
    if torque_after_run:
        order.insert(
            order.index("field" if field_port is not command_port else "command") + 1,
            "damper_torque",
        )
    window_end = scenario.move.move_start + scenario.simulation.metrics_window
    threshold = math.radians(scenario.control.crossing_hysteresis_deg)
    # A strategy that detects the crossings of the plant's error (its input of
    # that name, wired above) with the same threshold, as bang-bang and
    # trajectory-aware do, lends the recorder its detector: one witness.
    detector = getattr(strategy, "crossing_detector", None)
    if detector is not None and (
        detector.threshold != threshold or detector.error_port.get_name() != "arm_motor_error"
    ):
        detector = None
    recorder = builder.AddNamedSystem(
        "recorder",
        TraceRecorder(columns, threshold, marker_times=[window_end], shared_detector=detector),
    )
    builder.Connect(mux.get_output_port(), recorder.get_signals_input_port())
    if recorder.get_arm_motor_error_input_port() is not None:
        builder.Connect(
            plant.get_arm_motor_error_output_port(), recorder.get_arm_motor_error_input_port()
        )
    diagram = builder.Build()
    diagram.set_name(f"{scenario.kind}_{strategy_name}")
    spec = metrics_spec(scenario, low, high)
    return BuiltDiagram(
        diagram,
        plant,
        strategy,
        recorder,
        spec,
        derive_columns=lambda columns: derive_columns(
            columns,
            scenario.Jl,
            scenario.k,
            plant.energy_unit,
            damper=damper if torque_after_run else None,
            order=order,
        ),
        set_initial_state=lambda root: _set_initial_state(root, plant, motor),
        systems={"motor_motion": motor, **wiring.systems},
    )
