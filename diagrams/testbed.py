"""The test-bed diagram (thesis chapters 3-4): everything the bench had.

::

    MotionReference --reference--> DiscretePid --duty--> DcGearmotor
          arm encoder --measured-->     |                    | output_state
                                        |                    v
       SeaPlant <--motor_torque-- SlackCoupling <--------+   (load_torque back
       (shaft = "motor",            ^ driven_state          |    to the gearmotor)
        arm = load,                 +--- [thm, wm] of SeaPlant
        caliper = damper) <--normal_force-- CaliperServo <--lever_command-- strategy
            |                                                         ^
            +--> arm encoder, motor encoder (gearbox output) --measured_error

The plant is :class:`~seacd_drake.systems.plant.SeaPlant` unchanged, in its
two-inertia form: its "motor" is the shaft that carries the springs and
the rotor, its damper the caliper between shaft and arm. Every controller
(PID, damper logic) acts every ``control_period`` on quantized encoder
readings; the strategy's command is the servo's lever angle.

The improved bench (thesis' future work) as two fields: ``motor_backdrivable
= false`` puts :class:`~seacd_drake.systems.gearmotor.SelfLockingGearmotor` in the
gearmotor's place (same ports; its mode is recorded as ``gear_moving``,
``gear_direction``), and ``testbed_damper = mr`` the MR damper in the
caliper's: the strategy's command (a yield stress) goes through a
:class:`~seacd_drake.systems.coil_driver.CoilDriver` (recorded as ``yield_stress``)
instead of the servo. The test-bed MPC plans the caliper's lever, or with
the MR damper the yield stress through the coil driver's lag. Systems that
feed back (gearmotor, plant, servo, PID, strategy) output only state, so
there is no algebraic loop.

What the plant reads at every derivative evaluation runs in C++: the
gearmotor without Coulomb friction (:class:`~seacd_drake.systems.gearmotor.LinearDcGearmotor`),
the slack (:class:`~seacd_drake.systems.slack.CompiledSlackCoupling`) and the
servo's lever angle and force (:class:`~seacd_drake.systems.servo.CompiledCaliperServo`),
so the only Python left per evaluation is the plant's.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, MatrixGain, Multiplexer, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from seacd_drake.controllers import StrategySetup, make_strategy
from seacd_drake.controllers.pid import DiscretePid
from seacd_drake.diagrams.built import BuiltDiagram, connect_by_name, metrics_spec
from seacd_drake.metrics.sampled import sampled_metrics
from seacd_drake.metrics.trace import MetricsSpec, compute_metrics
from seacd_drake.scenarios.base import Scenario
from seacd_drake.systems.coil_driver import CoilDriver
from seacd_drake.systems.encoders import QuantizedEncoder
from seacd_drake.systems.faults import (
    insert_actuator_faults,
    insert_command_faults,
    insert_driver_fault,
    insert_sensor_fault,
)
from seacd_drake.systems.gearmotor import SelfLockingGearmotor, make_gearmotor
from seacd_drake.systems.motion import MotionReference, PiecewiseLinearMotion
from seacd_drake.systems.plant import SeaPlant
from seacd_drake.systems.recording import SampleRecorder, Trace, TraceRecorder
from seacd_drake.systems.servo import CompiledCaliperServo, LeverForceMap
from seacd_drake.systems.slack import CompiledSlackCoupling

#: recorded columns of the plant's state port (two-inertia, energy accounting)
STATE_COLUMNS = [
    "e",
    "wl",
    "thm",
    "wm",
    "motor_work",
    "damper_energy",
    "external_work",
    "friction_energy",
]
#: what the 5 ms logger records (what the bench's PC saw and sent)
SAMPLE_COLUMNS = ["reference", "arm_reading", "motor_reading", "measured_error", "duty", "command"]


def reference_source(motion: PiecewiseLinearMotion):
    """The commanded arm angle as a system of time: for a move made of steps
    (the test bed's), Drake's C++ ``TrajectorySource`` of a zero-order hold
    with the same right-continuous values (the recorder reads it at every
    step, where the Python :class:`MotionReference` cost a callback); for a
    move with a ramp, :class:`MotionReference` itself."""
    times, angles = motion.times, motion.angles
    flat = all(
        t1 == t0 or a1 == a0
        for t0, t1, a0, a1 in zip(times, times[1:], angles, angles[1:], strict=False)
    )
    if not flat:
        return MotionReference(motion)
    # a hold takes the value of its segment's start and ignores its last
    # sample: one segment before the first break, one after the last
    breaks = [motion.breaks[0] - 1.0, *motion.breaks, motion.breaks[-1] + 1.0]
    values = [motion.evaluate(t)[0] for t in breaks]
    return TrajectorySource(PiecewisePolynomial.ZeroOrderHold(breaks, np.array([values])))


def derive_columns(columns: dict, scenario: Scenario) -> None:
    """Angles, rates and stored energy from the recorded plant state."""
    columns["thl"] = columns["thm"] + columns["e"]
    columns["edot"] = columns["wl"] - columns["wm"]
    columns["arm_kinetic"] = 0.5 * scenario.Jl * columns["wl"] ** 2
    columns["motor_kinetic"] = 0.5 * scenario.shaft_inertia * columns["wm"] ** 2
    columns["spring"] = 0.5 * scenario.k * columns["e"] ** 2
    columns["reference_rate"] = np.zeros_like(columns["e"])  # a step: flat between events


def _measure(trace: Trace, spec: MetricsSpec, late_span: float) -> dict:
    """Physics metrics from the trace, the thesis' figures from the samples."""
    metrics = compute_metrics(trace, spec)
    s = trace.samples
    metrics.update(
        sampled_metrics(
            s["t"],
            s["measured_error"],
            s["arm_reading"] - s["reference"],
            spec.move_start,
            spec.move,
            spec.window,
            late_span=late_span,
        )
    )
    return metrics


def build_testbed(scenario: Scenario, strategy_name: str) -> BuiltDiagram:
    """Wire the test bed of ``scenario`` with the strategy ``strategy_name``."""
    builder = DiagramBuilder()
    chance = scenario.variation()
    period = scenario.pid.control_period
    damper = scenario.damper_law()

    plant = builder.AddNamedSystem(
        "sea_plant",
        SeaPlant(
            damper,
            scenario.Jl,
            scenario.k,
            Jm=scenario.shaft_inertia,
            bm=scenario.shaft_friction,
            energy_accounting=True,
        ),
    )
    gear_cfg = scenario.gearmotor
    gearmotor = builder.AddNamedSystem(
        "gearmotor",
        (
            make_gearmotor(gear_cfg.parameters())
            if gear_cfg.motor_backdrivable
            else SelfLockingGearmotor(gear_cfg.parameters(), gear_cfg.worm())
        ),
    )
    slack = builder.AddNamedSystem(
        "slack",
        CompiledSlackCoupling(
            math.radians(scenario.slack.slack_deg),
            scenario.slack.contact_stiffness,
            scenario.slack.contact_dissipation,
        ),
    )
    mr_damper = scenario.testbed_damper == "mr"
    if mr_damper:
        # the MR damper's field through its coil current driver (no servo)
        actuator = builder.AddNamedSystem(
            "coil_driver", CoilDriver(scenario.mr.coil_time_constant, period)
        )
        actuator_in = actuator.get_command_input_port()
        actuator_out = actuator.get_yield_stress_output_port()
        actuator_groups = [(actuator_out, ["yield_stress"])]
    else:
        servo_cfg = scenario.servo
        actuator = builder.AddNamedSystem(
            "servo",
            CompiledCaliperServo(
                servo_cfg.rate,
                LeverForceMap(
                    math.radians(servo_cfg.lever_full_deg),
                    scenario.caliper.Fn_max,
                    servo_cfg.lever_exponent,
                ),
                frame_period=servo_cfg.servo_frame_period,
                dead_time=servo_cfg.servo_dead_time,
                clock_period=period,
                frame_phase=chance.servo_frame_phase,
            ),
        )
        actuator_in = actuator.get_lever_command_input_port()
        actuator_out = actuator.get_normal_force_output_port()
        actuator_groups = [
            (actuator.get_lever_angle_output_port(), ["lever_angle"]),
            (actuator_out, ["normal_force"]),
        ]
    pid = builder.AddNamedSystem("pid", DiscretePid.of_config(scenario.pid))
    motion = scenario.move.motion()
    reference = builder.AddNamedSystem("commanded_arm_angle", reference_source(motion))
    reference_port = reference.get_output_port()
    enc = scenario.encoders
    noise = math.radians(enc.encoder_noise_deg)
    arm_encoder = builder.AddNamedSystem(
        "arm_encoder",
        QuantizedEncoder(
            math.radians(enc.arm_encoder_deg),
            period,
            chance.arm_encoder_phase,
            noise,
            chance.arm_noise_seed,
        ),
    )
    motor_encoder = builder.AddNamedSystem(
        "motor_encoder",
        QuantizedEncoder(
            math.radians(enc.motor_encoder_deg),
            period,
            chance.motor_encoder_phase,
            noise,
            chance.motor_noise_seed,
        ),
    )
    # What the controllers and the logger read (through a sensor fault, if any).
    faults = scenario.faults
    arm_reading = insert_sensor_fault(
        builder, arm_encoder.get_reading_output_port(), faults, "arm", period
    )
    motor_reading = insert_sensor_fault(
        builder, motor_encoder.get_reading_output_port(), faults, "motor", period
    )

    # Plant state [e, wl, thm, wm, energies...] -> pieces, all C++.
    n = plant.num_continuous_states()
    pieces = builder.AddNamedSystem("plant_state_split", Demultiplexer([2, 2, n - 4]))
    builder.Connect(plant.get_state_output_port(), pieces.get_input_port())
    arm_angle = np.zeros((1, n))
    arm_angle[0, 0] = arm_angle[0, 2] = 1.0  # thl = e + thm
    arm_angle_gain = builder.AddNamedSystem("arm_angle", MatrixGain(arm_angle))
    builder.Connect(plant.get_state_output_port(), arm_angle_gain.get_input_port())
    arm_drag = builder.AddNamedSystem(
        "arm_bearing", MatrixGain(np.array([[0.0, -scenario.arm_friction]]))
    )
    builder.Connect(pieces.get_output_port(0), arm_drag.get_input_port())
    builder.Connect(arm_drag.get_output_port(), plant.get_external_torque_input_port())
    gear_angle = builder.AddNamedSystem("gear_angle", MatrixGain(np.array([[1.0, 0.0]])))
    builder.Connect(gearmotor.get_output_state_output_port(), gear_angle.get_input_port())

    # Drive train: duty -> gearmotor -> slack -> shaft, reaction back.
    builder.Connect(
        insert_driver_fault(builder, pid.get_duty_output_port(), faults),
        gearmotor.get_duty_input_port(),
    )
    builder.Connect(gearmotor.get_output_state_output_port(), slack.get_drive_state_input_port())
    builder.Connect(pieces.get_output_port(1), slack.get_driven_state_input_port())
    builder.Connect(slack.get_torque_output_port(), plant.get_motor_torque_input_port())
    builder.Connect(slack.get_torque_output_port(), gearmotor.get_load_torque_input_port())

    # Sensors and the PID.
    builder.Connect(arm_angle_gain.get_output_port(), arm_encoder.get_angle_input_port())
    builder.Connect(gear_angle.get_output_port(), motor_encoder.get_angle_input_port())
    builder.Connect(reference_port, pid.get_reference_input_port())
    builder.Connect(arm_reading, pid.get_measured_input_port())
    readings = builder.AddNamedSystem("readings", Multiplexer([1, 1]))
    builder.Connect(arm_reading, readings.get_input_port(0))
    builder.Connect(motor_reading, readings.get_input_port(1))
    measured_error = builder.AddNamedSystem("measured_error", MatrixGain(np.array([[1.0, -1.0]])))
    builder.Connect(readings.get_output_port(), measured_error.get_input_port())

    # Damper logic -> servo -> caliper normal force (or -> coil driver -> yield stress).
    low, high = scenario.command_range()
    setup = StrategySetup(
        damper=damper,
        command_low=low,
        command_high=high,
        motion=motion,
        move_start=scenario.move.move_start,
        params=scenario.control,
        scenario=scenario,
        sample_period=period,
    )
    strategy = builder.AddNamedSystem(strategy_name, make_strategy(strategy_name, setup))
    command_port = strategy.GetOutputPort("damper_command")
    builder.Connect(
        insert_command_faults(builder, command_port, faults, low, damper=False), actuator_in
    )
    builder.Connect(
        insert_actuator_faults(builder, actuator_out, faults), plant.get_damper_command_input_port()
    )
    signals = {
        "measured_error": measured_error.get_output_port(),
        "arm_reading": arm_reading,
        "motor_reading": motor_reading,
        "arm_motor_error": plant.get_arm_motor_error_output_port(),
        "joint_state": plant.get_joint_state_output_port(),
        "plant_state": plant.get_state_output_port(),
    }
    connect_by_name(builder, strategy, signals, "testbed")

    # Recorders: the physics per integration step, the bench's view every tick.
    groups = [
        (plant.get_state_output_port(), STATE_COLUMNS),
        (gearmotor.get_output_state_output_port(), ["gear_angle", "gear_velocity"]),
        (slack.get_torque_output_port(), ["coupling_torque"]),
        *actuator_groups,
        *(
            []
            if gear_cfg.motor_backdrivable
            else [(gearmotor.get_mode_output_port(), ["gear_moving", "gear_direction"])]
        ),
        (pid.get_duty_output_port(), ["duty"]),
        (gearmotor.get_current_output_port(), ["current"]),
        (command_port, ["command"]),
        (plant.get_damper_torque_output_port(), ["damper_torque"]),
        (plant.get_damper_mode_output_port(), ["slipping", "direction"]),
        (reference_port, ["reference"]),
    ]
    assert len(STATE_COLUMNS) == n
    mux = builder.AddNamedSystem("signals", Multiplexer([len(c) for _, c in groups]))
    for i, (port, _) in enumerate(groups):
        builder.Connect(port, mux.get_input_port(i))
    columns = [name for _, cols in groups for name in cols]
    # No marker at the end of the metrics window: every timed event of this
    # diagram is on the one controller clock (see CaliperServo).
    threshold = math.radians(scenario.control.crossing_hysteresis_deg)
    recorder = builder.AddNamedSystem("recorder", TraceRecorder(columns, threshold))
    builder.Connect(mux.get_output_port(), recorder.get_signals_input_port())
    builder.Connect(
        plant.get_arm_motor_error_output_port(), recorder.get_arm_motor_error_input_port()
    )

    sample_groups = [
        reference_port,
        arm_reading,
        motor_reading,
        measured_error.get_output_port(),
        pid.get_duty_output_port(),
        command_port,
    ]
    sample_mux = builder.AddNamedSystem("samples", Multiplexer([1] * len(sample_groups)))
    for i, port in enumerate(sample_groups):
        builder.Connect(port, sample_mux.get_input_port(i))
    sampler = builder.AddNamedSystem(
        "sample_recorder", SampleRecorder(SAMPLE_COLUMNS, period)
    )  # the bench's 5 ms log
    builder.Connect(sample_mux.get_output_port(), sampler.get_signals_input_port())

    diagram = builder.Build()
    diagram.set_name(f"{scenario.kind}_{strategy_name}")
    spec = metrics_spec(scenario, low, high)

    def set_initial_state(root) -> None:
        """At rest; gearbox output somewhere in the slack; servo at its command."""
        plant.set_initial_state(plant.GetMyMutableContextFromRoot(root))
        gearmotor.set_initial_state(
            gearmotor.GetMyMutableContextFromRoot(root), angle=chance.slack_offset
        )
        command = command_port.Eval(strategy.GetMyContextFromRoot(root))[0]
        actuator.set_initial_state(actuator.GetMyMutableContextFromRoot(root), command)

    return BuiltDiagram(
        diagram,
        plant,
        strategy,
        recorder,
        spec,
        derive_columns=lambda columns: derive_columns(columns, scenario),
        set_initial_state=set_initial_state,
        systems={
            "gearmotor": gearmotor,
            "slack": slack,
            actuator.get_name(): actuator,
            "pid": pid,
            "arm_encoder": arm_encoder,
            "motor_encoder": motor_encoder,
            "commanded_arm_angle": reference,
        },
        sample_recorder=sampler,
        measure=lambda trace: _measure(trace, spec, late_span=2.0),
    )
