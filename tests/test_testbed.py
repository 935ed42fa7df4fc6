"""The test bed's systems against hand computations and closed forms.

PID ticks against a sequence written out by hand; the servo's rate limit
against its exact arrival time; encoder quantization; the slack's dead
zone; a locked caliper making the joint one inertia (closed form); the
sampled bang-bang window; the sampled metrics; and one short run of the
whole diagram. All simulations are short.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from seacd_drake.controllers.pid import DiscretePid
from seacd_drake.controllers.sampled_switching import SampledBangBangController
from seacd_drake.diagrams.testbed import reference_source
from seacd_drake.metrics.sampled import sampled_metrics
from seacd_drake.scenarios import ConfigError, make_scenario
from seacd_drake.systems.encoders import QuantizedEncoder, quantize
from seacd_drake.systems.motion import MotionReference, PiecewiseLinearMotion
from seacd_drake.systems.plant import SeaPlant
from seacd_drake.systems.servo import CaliperServo, CompiledCaliperServo, LeverForceMap
from seacd_drake.systems.slack import CompiledSlackCoupling, SlackCoupling

T = 0.005
D = math.radians


def _pid_duties(
    pid: DiscretePid, reference: PiecewiseLinearMotion, measured: float, ticks: int
) -> list[float]:
    """The PID's duty right after each of its first ``ticks`` ticks."""
    builder = DiagramBuilder()
    builder.AddSystem(pid)
    ref = builder.AddSystem(MotionReference(reference))
    meas = builder.AddSystem(ConstantVectorSource([measured]))
    builder.Connect(ref.get_reference_output_port(), pid.get_reference_input_port())
    builder.Connect(meas.get_output_port(), pid.get_measured_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.Initialize()
    context = pid.GetMyContextFromRoot(simulator.get_context())
    duties = []
    for k in range(ticks):
        # Just after tick k (the tick itself is handled when time reaches it).
        simulator.AdvanceTo(k * T + 1e-9)
        duties.append(pid.get_duty_output_port().Eval(context)[0])
    return duties


def test_pid_matches_hand_computed_sequence():
    # Reference ramps at 20 deg/s from t = 0: error_k = 0.1 k deg at tick k.
    ramp = PiecewiseLinearMotion(times=(0.0, 1.0), angles=(0.0, D(20.0)))
    kp, ki, kd = 2.5, 10.0, 2.0
    duties = _pid_duties(DiscretePid(kp, ki, kd, T), ramp, 0.0, 5)
    # By hand: e_k = 0.1k; I_k = sum_{j<=k} 0.1 j * 0.005; D_k = 0.1/0.005 = 20
    # (0 at k = 0: the memory starts at the first error).
    expected = [
        0.0,
        2.5 * 0.1 + 10.0 * 0.0005 + 2.0 * 20.0,  # 40.255
        2.5 * 0.2 + 10.0 * 0.0015 + 2.0 * 20.0,  # 40.515
        2.5 * 0.3 + 10.0 * 0.0030 + 2.0 * 20.0,  # 40.78
        2.5 * 0.4 + 10.0 * 0.0050 + 2.0 * 20.0,  # 41.05
    ]
    assert duties == pytest.approx(expected, rel=1e-9, abs=1e-9)


def test_pid_saturates_and_slew_limits():
    step = PiecewiseLinearMotion(times=(0.0, 0.0), angles=(0.0, D(-30.0)))
    # Error -30 deg from the first tick: -75 % proportional alone, then the
    # derivative is 0 (memory = first error); saturation at -100 % needs ki.
    duties = _pid_duties(DiscretePid(2.5, 1000.0, 2.0, T), step, 0.0, 4)
    assert all(d == -100.0 for d in duties)
    # Unclipped, the first tick would be -75 - 1000 * 30 * 0.005 = -225 %.
    wide = DiscretePid(2.5, 1000.0, 2.0, T, output_limit=1e6)
    assert wide.step(-30.0, 0.0, -30.0, 0.0)[1] == pytest.approx(-225.0)
    # With the board's duty acceleration limit, 2000 %/s = 10 % per tick.
    duties = _pid_duties(DiscretePid(2.5, 0.0, 2.0, T, slew_rate=2000.0), step, 0.0, 9)
    assert duties == pytest.approx([-10.0, -20.0, -30.0, -40.0, -50.0, -60.0, -70.0, -75.0, -75.0])


def test_pid_one_encoder_line_is_full_duty():
    # The thesis' kd over one 5 ms tick: one 0.25 deg line = 2.0 * 0.25 / 0.005 = 100 %.
    pid = DiscretePid(2.5, 0.01, 2.0, T)
    _, duty = pid.step(error=0.25, integral=0.0, previous=0.0, duty=0.0)
    assert duty == 100.0


def _servo_run_of(
    dead_time: float,
    times: list[float],
    clock: float | None = None,
    phase: int = 0,
    make=CaliperServo,
    command_motion: PiecewiseLinearMotion | None = None,
    force: bool = False,
) -> list[float]:
    force_map = LeverForceMap(D(60.0), 400.0, 2.0)
    servo = make(
        D(60.0) / 0.2,
        force_map,
        frame_period=0.02,
        dead_time=dead_time,
        clock_period=clock,
        frame_phase=phase,
    )
    builder = DiagramBuilder()
    builder.AddSystem(servo)
    if command_motion is None:
        command_motion = PiecewiseLinearMotion(times=(0.013, 0.013), angles=(0.0, D(60.0)))
    command = builder.AddSystem(MotionReference(command_motion))
    builder.Connect(command.get_reference_output_port(), servo.get_lever_command_input_port())
    simulator = Simulator(builder.Build())
    simulator.get_mutable_context().SetAccuracy(1e-8)
    servo.set_initial_state(servo.GetMyMutableContextFromRoot(simulator.get_mutable_context()), 0.0)
    simulator.Initialize()
    context = servo.GetMyContextFromRoot(simulator.get_context())
    angles = []
    for t in times:
        simulator.AdvanceTo(t)
        angles.append(math.degrees(servo.get_lever_angle_output_port().Eval(context)[0]))
        if force:
            angles[-1] = (angles[-1], servo.get_normal_force_output_port().Eval(context)[0])
    return angles


@pytest.mark.parametrize("make", [CaliperServo, CompiledCaliperServo])
def test_servo_rate_limit_timing(make):
    # Command at 0.013 s; the servo takes it at its next frame (0.02 s) and
    # slews 60 deg in 0.2 s: 30 deg at 0.12 s, arrival at exactly 0.22 s.
    _servo_run = functools.partial(_servo_run_of, make=make)
    angles = _servo_run(0.0, [0.019, 0.07, 0.12, 0.2199, 0.2201, 0.5])
    assert angles[0] == 0.0
    assert angles[1] == pytest.approx(15.0, abs=1e-6)
    assert angles[2] == pytest.approx(30.0, abs=1e-6)
    assert angles[3] == pytest.approx(60.0 - 300.0 * 1e-4, abs=1e-5)
    assert angles[4] == pytest.approx(60.0, abs=1e-9)
    assert angles[5] == pytest.approx(60.0, abs=1e-9)
    # Two frames of dead time: the slew starts at 0.06 s.
    delayed = _servo_run(0.04, [0.059, 0.16, 0.26])
    assert delayed[0] == 0.0
    assert delayed[1] == pytest.approx(30.0, abs=1e-6)
    assert delayed[2] == pytest.approx(60.0, abs=1e-6)
    # On a 5 ms clock, frames on ticks 1 mod 4 (0.005, 0.025, ...): the command
    # at 0.013 s is taken at 0.025 s, and the full travel ends exactly on a
    # tick (0.225 s), which the arrival margin keeps isolable.
    clocked = _servo_run(0.0, [0.024, 0.125, 0.2249, 0.23], clock=0.005, phase=1)
    assert clocked[0] == 0.0
    assert clocked[1] == pytest.approx(30.0, abs=1e-6)
    assert clocked[2] == pytest.approx(60.0 - 300.0 * 1e-4, abs=1e-5)
    assert clocked[3] == pytest.approx(60.0, abs=1e-9)


@pytest.mark.parametrize("dead_time, clock, phase", [(0.0, None, 0), (0.04, 0.005, 1)])
def test_compiled_servo_is_the_servo_through_reversals(dead_time, clock, phase):
    """Commands that reverse the slew mid-way and stop it: the compiled servo
    (a straight line between events, in C++) against the integrated one."""
    commands = PiecewiseLinearMotion(
        times=(0.013, 0.013, 0.1, 0.1, 0.15, 0.15, 0.31, 0.31, 0.4, 0.4),
        angles=(0.0, D(60.0), D(60.0), D(20.0), D(20.0), D(45.0), D(45.0), D(-5.0), D(-5.0), 0.0),
    )
    times = list(np.linspace(0.0, 0.7, 141)[1:])
    runs = [
        _servo_run_of(dead_time, times, clock, phase, make, commands, force=True)
        for make in (CaliperServo, CompiledCaliperServo)
    ]
    moving = 0
    for (angle, force), (compiled_angle, compiled_force) in zip(*runs, strict=True):
        assert compiled_angle == pytest.approx(angle, abs=1e-9)
        assert compiled_force == pytest.approx(force, rel=1e-9, abs=1e-9)
        moving += 0.0 < angle < 60.0
    assert moving > 40  # mostly mid-slew, not only at rest


def test_lever_force_map():
    force_map = LeverForceMap(D(60.0), 400.0, 2.0)
    assert force_map(D(-5.0)) == 0.0
    assert force_map(0.0) == 0.0
    assert force_map(D(30.0)) == pytest.approx(100.0)
    assert force_map(D(60.0)) == pytest.approx(400.0)
    assert force_map(D(90.0)) == pytest.approx(400.0)


@pytest.mark.parametrize("exponent", [2.0, 1.75])
def test_compiled_lever_force_map_is_the_map(exponent):
    """The C++ force map the test bed wires: the closed forms of the map
    (clipped below 0 and above full travel), and the Python map at 301 angles."""
    force_map = LeverForceMap(D(60.0), 400.0, exponent)
    system = force_map.compiled_system()
    context = system.CreateDefaultContext()

    def force(angle: float) -> float:
        system.get_input_port().FixValue(context, [angle])
        return float(system.get_output_port().Eval(context)[0])

    assert force(D(-5.0)) == 0.0 and force(0.0) == 0.0
    assert force(D(30.0)) == pytest.approx(400.0 * 0.5**exponent, rel=1e-14)
    assert force(D(60.0)) == pytest.approx(400.0) and force(D(90.0)) == pytest.approx(400.0)
    for angle in np.linspace(D(-10.0), D(80.0), 301):
        assert force(angle) == pytest.approx(force_map(angle), rel=1e-12, abs=1e-12)


@pytest.mark.parametrize(
    "motion, compiled",
    [
        (PiecewiseLinearMotion(times=(1.0, 1.0), angles=(0.0, D(120.0))), True),
        (PiecewiseLinearMotion(times=(0.0, 0.0), angles=(0.0, 2.0)), True),
        (PiecewiseLinearMotion(times=(0.5, 0.5, 2.0, 2.0), angles=(0.0, 1.0, 1.0, -3.0)), True),
        (PiecewiseLinearMotion(times=(0.3,), angles=(1.5,)), True),
        (PiecewiseLinearMotion(times=(1.0, 1.5), angles=(0.0, 1.0)), False),
    ],
)
def test_reference_source_is_the_motion_right_continuous(motion, compiled):
    """The test bed's C++ reference of a move of steps reads exactly what
    MotionReference reads, at the steps (the new angle) and between them; a
    ramp keeps MotionReference."""
    source = reference_source(motion)
    assert isinstance(source, MotionReference) != compiled
    context = source.CreateDefaultContext()
    times = [-3.0, 0.0, 0.3, 0.5 - 1e-12, 0.5, 0.7, 1.0 - 1e-15, 1.0, 1.2, 1.5, 2.0, 5.0]
    for t in times:
        context.SetTime(t)
        assert source.get_output_port().Eval(context)[0] == motion.evaluate(t)[0], t


def test_quantization():
    res = D(0.25)
    rng = np.random.default_rng(3)
    for phase in (0.0, 0.5, 0.93):
        x = rng.uniform(-2.0, 2.0, 500)
        q = np.array([quantize(v, res, phase) for v in x])
        counts = q / res
        assert np.allclose(counts, np.round(counts), atol=1e-9)  # whole lines
        assert quantize(0.0, res, phase) == 0.0  # the count starts at zero
        # A reading lags the angle by less than one line (floor after the phase shift).
        offset = x - q
        assert np.all(offset > (math.floor(phase) - phase) * res - 1e-12)
        assert np.all(offset < (1.0 + math.floor(phase) - phase) * res + 1e-12)
    # Phase 0.5 rounds to the nearest line.
    assert quantize(D(0.12), res, 0.5) == 0.0
    assert quantize(D(0.13), res, 0.5) == pytest.approx(res)
    assert quantize(D(-0.13), res, 0.5) == pytest.approx(-res)
    # Noise is seeded per sample index: the same seed gives the same readings.
    a = QuantizedEncoder(res, T, 0.5, D(0.3), seed=7)
    b = QuantizedEncoder(res, T, 0.5, D(0.3), seed=7)
    c = QuantizedEncoder(res, T, 0.5, D(0.3), seed=8)
    ta = [a.read(0.1, k * T) for k in range(200)]
    assert ta == [b.read(0.1, k * T) for k in range(200)]
    assert ta != [c.read(0.1, k * T) for k in range(200)]
    assert len(set(ta)) > 1


def test_slack_dead_zone():
    slack = SlackCoupling(D(2.0), contact_stiffness=50.0, contact_dissipation=0.05)
    h = D(1.0)
    for delta in np.linspace(-h * 0.999, h * 0.999, 21):
        assert slack.torque(delta, 3.0) == 0.0
    # In contact, at rest: a spring on the penetration, either side.
    assert slack.torque(h + 0.01, 0.0) == pytest.approx(0.5)
    assert slack.torque(-h - 0.01, 0.0) == pytest.approx(-0.5)
    # Continuous at touch-down even when closing fast (Hunt-Crossley).
    assert abs(slack.torque(h + 1e-9, 5.0)) < 1e-6
    # Closing adds, opening removes force, and it never pulls.
    assert slack.torque(h + 0.01, 2.0) == pytest.approx(0.5 * (1 + 0.05 * 2.0))
    assert slack.torque(h + 0.01, -1000.0) == 0.0
    assert slack.torque(-h - 0.01, 1000.0) == 0.0


def _compiled_torque(slack: CompiledSlackCoupling, drive, driven) -> float:
    context = slack.CreateDefaultContext()
    slack.get_drive_state_input_port().FixValue(context, drive)
    slack.get_driven_state_input_port().FixValue(context, driven)
    return float(slack.get_torque_output_port().Eval(context)[0])


def test_compiled_slack_is_the_slack_law_in_every_region():
    """The C++ expression against the Python law: inside the gap, on each
    flank closing and opening, and where the dissipation would pull."""
    h = D(1.0)
    python = SlackCoupling(D(2.0), contact_stiffness=50.0, contact_dissipation=0.05)
    compiled = CompiledSlackCoupling(D(2.0), contact_stiffness=50.0, contact_dissipation=0.05)
    assert compiled.half_gap == python.half_gap
    rng = np.random.default_rng(7)
    deltas = np.concatenate([np.linspace(-3 * h, 3 * h, 61), rng.normal(0.0, 2 * h, 200)])
    rates = np.concatenate([[0.0, 2.0, -2.0, 1000.0, -1000.0], rng.normal(0.0, 30.0, 40)])
    nonzero = 0
    for delta in deltas:
        for rate in rates:
            theta_s, omega_s = 0.3, -1.5
            expected = python.torque(delta, rate)
            actual = _compiled_torque(
                compiled, [theta_s + delta, omega_s + rate], [theta_s, omega_s]
            )
            assert actual == pytest.approx(expected, rel=1e-9, abs=1e-12)
            nonzero += expected != 0.0
    assert nonzero > 1000  # the contact branches were exercised, not only the gap
    # the closed forms of test_slack_dead_zone, through the compiled system
    assert _compiled_torque(compiled, [h + 0.01, 2.0], [0.0, 0.0]) == pytest.approx(
        0.5 * (1 + 0.05 * 2.0)
    )
    assert _compiled_torque(compiled, [-h - 0.01, 1000.0], [0.0, 0.0]) == 0.0
    with pytest.raises(ValueError, match="contact_stiffness = 0.0 is out of range"):
        CompiledSlackCoupling(D(2.0), contact_stiffness=0.0, contact_dissipation=0.05)


def test_slack_dead_zone_in_a_diagram():
    # A gearbox output turning at 1 rad/s pushes a free shaft only after
    # crossing the remaining free play: from the centre, h / 1 rad/s.
    slack = SlackCoupling(D(2.0), contact_stiffness=50.0, contact_dissipation=0.0)
    builder = DiagramBuilder()
    builder.AddSystem(slack)
    context = slack.CreateDefaultContext()
    torques = []
    for t in (0.5 * D(1.0), 0.999 * D(1.0), 1.001 * D(1.0)):
        slack.get_drive_state_input_port().FixValue(context, [t * 1.0, 1.0])
        slack.get_driven_state_input_port().FixValue(context, [0.0, 0.0])
        torques.append(slack.get_torque_output_port().Eval(context)[0])
    assert torques[0] == 0.0 and torques[1] == 0.0
    assert torques[2] == pytest.approx(50.0 * 0.001 * D(1.0))


def test_locked_caliper_makes_the_joint_one_inertia():
    scenario = make_scenario("testbed")
    Jl, Jm, k = scenario.Jl, scenario.shaft_inertia, scenario.k
    plant = SeaPlant(scenario.damper_law(), Jl, k, Jm=Jm)
    builder = DiagramBuilder()
    builder.AddSystem(plant)
    tau = 1.0  # N·m on the shaft, far inside the clamped static limit (14 N·m)
    for port, value in (
        (plant.get_motor_torque_input_port(), tau),
        (plant.get_external_torque_input_port(), 0.0),
        (plant.get_damper_command_input_port(), scenario.caliper.Fn_max),
    ):
        source = builder.AddSystem(ConstantVectorSource([value]))
        builder.Connect(source.get_output_port(), port)
    simulator = Simulator(builder.Build())
    root = simulator.get_mutable_context()
    root.SetAccuracy(1e-8)
    simulator.get_mutable_integrator().set_target_accuracy(1e-8)
    plant.set_initial_state(plant.GetMyMutableContextFromRoot(root))
    simulator.AdvanceTo(0.5)
    e, wl, thm, wm = (
        plant.GetMyContextFromRoot(simulator.get_context())
        .get_continuous_state_vector()
        .CopyToVector()
    )
    t = 0.5
    assert plant.is_stuck(plant.GetMyContextFromRoot(simulator.get_context()))
    assert e == 0.0 and wl == wm
    # One body of inertia Jl + Jm under tau: closed form.
    assert thm == pytest.approx(tau * t**2 / (2 * (Jl + Jm)), rel=1e-9)
    assert wm == pytest.approx(tau * t / (Jl + Jm), rel=1e-9)


def _bang_bang_commands(error: PiecewiseLinearMotion, until: float) -> list[tuple]:
    controller = SampledBangBangController(
        0.0, 1.0, hold_window=0.4, arm_time=0.1, threshold=D(0.01), period=T
    )
    builder = DiagramBuilder()
    builder.AddSystem(controller)
    source = builder.AddSystem(MotionReference(error))
    builder.Connect(source.get_reference_output_port(), controller.get_measured_error_input_port())
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    context = controller.GetMyContextFromRoot(simulator.get_context())
    out = []
    for k in range(int(round(until / T)) + 1):
        simulator.AdvanceTo(k * T + 1e-9)
        out.append((round(k * T, 6), controller.get_damper_command_output_port().Eval(context)[0]))
    return out


def test_sampled_bang_bang_clamps_for_the_window_from_the_detecting_tick():
    # Error from -1 deg at 0.2 s to +1 deg at 0.3 s: zero at 0.25 s, the first
    # sample >= 0 is at 0.25 s exactly (e = 0 is not counted: below threshold),
    # the first positive one at 0.255 s: high from 0.255 to 0.655 s.
    error = PiecewiseLinearMotion(times=(0.0, 0.2, 0.3), angles=(D(-1.0), D(-1.0), D(1.0)))
    commands = dict(_bang_bang_commands(error, 0.8))
    assert commands[0.25] == 0.0
    assert commands[0.255] == 1.0
    assert commands[0.65] == 1.0
    assert commands[0.655] == 0.0
    assert all(v == 0.0 for t, v in commands.items() if t < 0.255 or t >= 0.655)
    # Crossings before the arm time are ignored.
    early = PiecewiseLinearMotion(times=(0.0, 0.05), angles=(D(-1.0), D(1.0)))
    assert all(v == 0.0 for _, v in _bang_bang_commands(early, 0.3))


def test_sampled_metrics_on_a_synthetic_record():
    t = np.arange(0.0, 6.0 + 1e-9, T)
    move = D(120.0)
    tau = t - 1.0
    error = np.where(tau < 0, 0.0, D(-50.0) * np.exp(-tau) * np.cos(2 * math.pi * tau))
    tracking = np.where(t < 5.0, D(-3.0), D(0.5) * np.sin(2 * math.pi * t))
    m = sampled_metrics(t, error, tracking, move_start=1.0, move=move, window=4.0)
    first_up = np.flatnonzero((error[:-1] < 0) & (error[1:] >= 0) & (t[1:] >= 1.0))[0] + 1
    assert m["crossing_time_s"] == pytest.approx(t[first_up] - 1.0)
    assert m["max_overshoot_deg"] == pytest.approx(math.degrees(error[first_up:].max()))
    outside = np.flatnonzero(np.abs(error) > 0.05 * move)
    assert m["ringing_time_s"] == pytest.approx(t[outside[-1]] - 1.0)
    late = t > 4.0 + 0.5 * T
    assert m["late_peak_to_peak_deg"] == pytest.approx(math.degrees(np.ptp(error[late])))
    # The tracking error of the last 2 s: -3 deg until 5 s, then a 0.5 deg sine
    # whose samples reach -0.5 deg (t = 5.75 s): from -3 to +0.5, 3.5 deg.
    assert m["late_tracking_peak_to_peak_deg"] == pytest.approx(3.5)
    assert m["ise_deg2s"] == pytest.approx(
        np.sum(np.degrees(error[(t >= 1.0) & (t < 5.0)]) ** 2) * T
    )
    # By hand: the extremes at tau = 0, 0.5, ..., 2.0 are -50, +30.3, -18.4,
    # +11.2, -6.8 deg (beyond the 6 deg band), then 4.1 (inside): -+-+- is
    # four swings across the band, two oscillations.
    assert m["oscillations"] == 2.0


def test_largest_error_is_the_whole_move_not_the_overshoot():
    # A hand-built record (5 ms samples, 120 deg move at 1 s): a -20 deg spike
    # before the move (outside the window), the lag reaching -14 deg at
    # 1.1 s, the crossing at 1.2 s, the overshoot peak +9.74 deg at 1.3 s,
    # then a swing back to -11 deg at 1.4 s and zero from 1.5 s on.
    knots_t = [0.0, 0.5, 0.505, 0.51, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 3.0]
    knots_e = [0.0, 0.0, -20.0, 0.0, 0.0, -14.0, 0.0, 9.74, -11.0, 0.0, 0.0]
    t = np.round(np.arange(0.0, 3.0 + 1e-9, T), 9)
    error = np.radians(np.interp(t, knots_t, knots_e))
    tracking = np.zeros_like(t)
    m = sampled_metrics(t, error, tracking, move_start=1.0, move=D(120.0), window=4.0)
    assert m["largest_error_deg"] == pytest.approx(14.0)
    assert m["max_overshoot_deg"] == pytest.approx(9.74)
    # A mirrored move (error of the other sign) gives the same numbers.
    mirrored = sampled_metrics(t, -error, tracking, move_start=1.0, move=-D(120.0), window=4.0)
    assert mirrored["largest_error_deg"] == pytest.approx(14.0)
    assert mirrored["max_overshoot_deg"] == pytest.approx(9.74)
    # Past the crossing on the lag side it counts too: a -16 deg swing back.
    error2 = np.radians(np.interp(t, knots_t, [*knots_e[:8], -16.0, 0.0, 0.0]))
    m2 = sampled_metrics(t, error2, tracking, move_start=1.0, move=D(120.0), window=4.0)
    assert m2["largest_error_deg"] == pytest.approx(16.0)
    assert m2["max_overshoot_deg"] == pytest.approx(9.74)
    # No sample after the move: no largest error.
    early = t < 1.0
    none = sampled_metrics(
        t[early], error[early], tracking[early], move_start=1.0, move=D(120.0), window=4.0
    )
    assert none["largest_error_deg"] is None


def test_oscillations_count_swings_across_the_band():
    # 120 deg move: the band is 6 deg. By hand, after the move: beyond -6,
    # inside, +10 (swing 1), back inside and out on the same side (+8: none),
    # -7 (swing 2), -5, +5 and +5.9 inside (none), -7 again (none), +6.5
    # (swing 3): 1.5 oscillations.
    before = [0.0, 0.0, 30.0]  # before the move: not counted
    after = [-50.0, -20.0, -3.0, 4.0, 10.0, 2.0, 8.0, -7.0, -5.0, 5.0, 5.9, -7.0, 6.5, 0.0]
    error = np.radians(before + after)
    t = 0.5 + T * np.arange(error.size)
    m = sampled_metrics(t, error, error, move_start=t[len(before)], move=D(120.0), window=4.0)
    assert m["oscillations"] == 1.5
    # A negative move counts the mirrored error the same.
    mirrored = sampled_metrics(
        t, -error, -error, move_start=t[len(before)], move=D(-120.0), window=4.0
    )
    assert mirrored["oscillations"] == 1.5
    # No sample after the move: no count (not zero).
    none = sampled_metrics(t, error, error, move_start=t[-1] + 1.0, move=D(120.0), window=4.0)
    assert none["oscillations"] is None


def test_scenario_fields_and_seeded_variation():
    scenario = make_scenario("testbed", overrides=["ki=0.5", "seed=3"])
    assert scenario.pid.ki == 0.5 and scenario.seed == 3
    assert scenario.variation() == make_scenario("testbed", overrides=["seed=3"]).variation()
    assert scenario.variation() != make_scenario("testbed").variation()
    half_gap = D(1.0)
    assert abs(scenario.variation().slack_offset) <= half_gap
    with pytest.raises(ConfigError, match="mu_s"):
        make_scenario("testbed", overrides=["mu_s=0.3"])


def test_whole_testbed_diagram_locked_short_run():
    from seacd_drake.simulation.experiment import simulate

    scenario = make_scenario("testbed", overrides=["duration=1.3"])
    run = simulate(scenario, "locked")
    assert run.status == "ok", run.error
    trace = run.trace
    # Clamped from the start and never slipping: arm and shaft are one body.
    assert np.all(trace["slipping"] == 0.0)
    assert np.all(trace["e"] == 0.0)
    assert np.all(trace["lever_angle"] == pytest.approx(D(60.0)))
    # The bench's view: one sample per 5 ms tick, quantized, error = arm - motor.
    s = trace.samples
    assert np.allclose(np.diff(s["t"]), T)
    assert np.allclose(s["measured_error"], s["arm_reading"] - s["motor_reading"])
    lines = s["arm_reading"] / D(0.25)
    assert np.allclose(lines, np.round(lines), atol=1e-9)
    after = s["t"] >= 1.0
    assert s["reference"][after] == pytest.approx(D(120.0))
    # A sample holds the duty applied over the preceding tick: the step's tick
    # at 1.0 s saturates the PID, seen from the 1.005 s sample on.
    first = int(np.argmax(after))
    assert s["duty"][first] == 0.0 and s["duty"][first + 1] == 100.0
    summary = run.summary()
    for key in (
        "crossing_time_s",
        "max_overshoot_deg",
        "largest_error_deg",
        "ringing_time_s",
        "settling_time_s",
        "ise_deg2s",
        "damping_effort_s",
        "damper_energy_j",
        "peak_spring_torque_nm",
        "peak_damper_torque_nm",
        "damper_switches",
        "energy_balance_error_j",
        "late_peak_to_peak_deg",
        "late_tracking_peak_to_peak_deg",
    ):
        assert key in summary


def test_reproduce_summary_mean_and_spread():
    from seacd_drake.studies.reproduce.testbed import summarize

    rows = [{"x": 1.0}, {"x": 2.0}, {"x": None}, {"x": 6.0}]
    mean, std, n = summarize(rows, "x")
    assert (mean, n) == (3.0, 3)
    assert std == pytest.approx(math.sqrt(((1 - 3) ** 2 + (2 - 3) ** 2 + (6 - 3) ** 2) / 2))
    assert summarize([{"x": None}], "x") == (None, None, 0)
