"""The thesis' switching strategies against signals with known zeros.

The bang-bang controller is driven by a C++ harmonic oscillator standing in
for the arm-motor error, ``e = A sin(w t)``, ``edot = A w cos(w t)``, whose
zero crossings are exactly ``n pi / w``. A TraceRecorder logs the command
per step and locates the crossings with its own witness, so every window
is checked against exact times. The scenario runs then check the round-off
stall trap and control 2's scheduled window on the real plant.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LinearSystem, Multiplexer

from seacd_drake.controllers.switching import BangBangDamperController
from seacd_drake.scenarios import make_scenario
from seacd_drake.simulation.experiment import simulate
from seacd_drake.simulation.isolation import WitnessStepLimiter, stop_sources
from seacd_drake.systems.recording import TraceRecorder

LOW, HIGH = 2.0, 52.0
ACCURACY = 1e-8
#: event times are isolated to 0.01 * accuracy; plus the oscillator's error
TIME_TOL = 1e-7


def crossing_tol(zeros, omega, amplitude=1.0, decay=0.0):
    """Isolation window plus the state error (10 * accuracy, as in
    test_ideal_closed_form) over the crossing speed ``|edot|``."""
    speed = amplitude * omega * np.exp(-decay * np.asarray(zeros))
    return 0.01 * ACCURACY + 10 * ACCURACY / speed


def run_oscillator(
    omega: float,
    hold_window: float,
    arm_time: float,
    t_end: float,
    amplitude: float = 1.0,
    scheduled=(),
    threshold=1e-4,
    decay=0.0,
    exact_stops: bool = False,
    share: bool = False,
):
    """Simulate the controller on ``e = amplitude * exp(-decay t) sin(omega t)``
    (zeros at ``n pi / omega``); return (rise times, fall times, trace)."""
    builder = DiagramBuilder()
    omega0_sq = omega**2 + decay**2
    osc = builder.AddSystem(
        LinearSystem(
            A=np.array([[0.0, 1.0], [-omega0_sq, -2 * decay]]),
            B=np.zeros((2, 0)),
            C=np.eye(2),
            D=np.zeros((2, 0)),
        )
    )
    ctrl = builder.AddSystem(
        BangBangDamperController(LOW, HIGH, hold_window, arm_time, threshold, scheduled)
    )
    builder.Connect(osc.get_output_port(), ctrl.get_arm_motor_error_input_port())
    mux = builder.AddSystem(Multiplexer([1, 2]))
    builder.Connect(ctrl.get_damper_command_output_port(), mux.get_input_port(0))
    builder.Connect(osc.get_output_port(), mux.get_input_port(1))
    rec = builder.AddSystem(
        TraceRecorder(
            ["command", "e", "edot"],
            threshold,
            shared_detector=ctrl.crossing_detector if share else None,
        )
    )
    builder.Connect(mux.get_output_port(), rec.get_signals_input_port())
    if not share:
        builder.Connect(osc.get_output_port(), rec.get_arm_motor_error_input_port())
    diagram = builder.Build()
    sim = Simulator(diagram)
    ApplySimulatorConfig(
        SimulatorConfig(
            integration_scheme="runge_kutta5",
            max_step_size=0.05,
            accuracy=ACCURACY,
            use_error_control=True,
        ),
        sim,
    )
    context = sim.get_mutable_context()
    context.SetAccuracy(ACCURACY)
    sim.get_mutable_integrator().set_target_accuracy(ACCURACY)
    osc.GetMyMutableContextFromRoot(context).SetContinuousState([0.0, amplitude * omega])
    sim.set_monitor(WitnessStepLimiter(sim, stop_sources(diagram) if exact_stops else ()))
    sim.Initialize()
    sim.AdvanceTo(t_end)
    tr = rec.trace()
    high = tr["command"] > 0.5 * (LOW + HIGH)
    rises = tr.time[1:][high[1:] & ~high[:-1]]
    falls = tr.time[1:][~high[1:] & high[:-1]]
    return rises, falls, tr


def test_a_recorder_sharing_the_controllers_detector_records_the_exact_zeros():
    """One witness instead of two: the same crossings, at the exact times."""
    omega = 2 * math.pi / 1.3
    _, _, own = run_oscillator(omega, 0.2, 0.0, 6.0)
    _, _, shared = run_oscillator(omega, 0.2, 0.0, 6.0, share=True)
    zeros = np.arange(1, 50) * math.pi / omega
    zeros = zeros[zeros < 6.0]
    assert shared.crossing_times.size == own.crossing_times.size == zeros.size
    assert np.all(np.abs(shared.crossing_times - zeros) < crossing_tol(zeros, omega))
    np.testing.assert_array_equal(shared.crossing_rising, own.crossing_rising)


def test_the_ideal_bang_bang_recorder_shares_the_strategys_detector():
    from seacd_drake.diagrams import build

    scenario = make_scenario("ideal")
    assert build(scenario, "bang-bang").recorder.get_arm_motor_error_input_port() is None
    # a strategy without a detector: the recorder locates the crossings itself
    assert build(scenario, "passive").recorder.get_arm_motor_error_input_port() is not None
    with pytest.raises(ValueError, match="shared_detector threshold"):
        TraceRecorder(
            ["e"], 2e-4, shared_detector=build(scenario, "bang-bang").strategy.crossing_detector
        )


def test_recorder_locates_the_exact_zeros():
    omega = 2 * math.pi / 1.3
    _, _, tr = run_oscillator(omega, 0.2, 0.0, 6.0)
    zeros = np.arange(1, 50) * math.pi / omega
    zeros = zeros[zeros < 6.0]
    np.testing.assert_allclose(tr.crossing_times, zeros, atol=TIME_TOL)
    np.testing.assert_array_equal(tr.crossing_rising, np.arange(1, zeros.size + 1) % 2 == 0)


def test_window_is_high_exactly_hold_window_after_each_crossing():
    omega = 2 * math.pi / 1.3  # zeros every 0.65 s, windows of 0.4 s never overlap
    rises, falls, tr = run_oscillator(omega, 0.4, 0.0, 6.0)
    zeros = tr.crossing_times
    assert zeros.size == 9
    np.testing.assert_array_equal(rises, zeros)  # the very event instant
    np.testing.assert_allclose(falls, zeros[: falls.size] + 0.4, atol=TIME_TOL)
    assert falls.size == zeros.size - 1  # the last window (5.85 + 0.4) ends after 6 s
    # the command is low between windows
    between = (tr.time > zeros[0] + 0.4 + 1e-6) & (tr.time < zeros[1] - 1e-6)
    assert np.all(tr["command"][between] == LOW)


def test_with_exact_stops_a_window_ends_exactly_at_crossing_plus_hold_window():
    """Landing a step on next_stop_time() closes the window at t_c + W itself
    (without it, the fallback witness closes it WINDOW_END_SLACK later)."""
    omega = 2 * math.pi / 1.3
    rises, falls, tr = run_oscillator(omega, 0.4, 0.0, 6.0, exact_stops=True)
    assert falls.size == 8
    for rise, fall in zip(rises, falls, strict=False):
        assert fall == rise + 0.4


def test_a_crossing_inside_an_open_window_restarts_it():
    """Zeros every 0.3 s < hold window 0.4 s, on a decaying oscillation: one
    window, restarted at every counted crossing, released 0.4 s after the
    last one (once the amplitude is below the hysteresis)."""
    omega_d, decay = 2 * math.pi / 0.6, 6.0  # e ~ exp(-6 t) sin(omega_d t)
    rises, falls, tr = run_oscillator(omega_d, 0.4, 0.0, 3.0, decay=decay)
    zeros = tr.crossing_times
    assert 3 <= zeros.size <= 8
    exact = np.arange(1, zeros.size + 1) * math.pi / omega_d
    assert np.all(np.abs(zeros - exact) <= crossing_tol(exact, omega_d, decay=decay))
    np.testing.assert_array_equal(rises, zeros[:1])  # one window ...
    np.testing.assert_allclose(falls, [zeros[-1] + 0.4], atol=TIME_TOL)  # ... restarted


def test_crossings_before_the_arm_time_are_ignored():
    omega = 2 * math.pi / 1.3
    arm_time = 1.5  # zeros at 0.65 and 1.3 are before it
    rises, falls, tr = run_oscillator(omega, 0.4, arm_time, 4.0)
    zeros = tr.crossing_times
    counted = zeros[zeros >= arm_time]
    assert counted.size < zeros.size
    np.testing.assert_array_equal(rises, counted)
    assert np.all(tr["command"][tr.time < counted[0]] == LOW)


def test_crossings_below_the_hysteresis_are_not_counted():
    """An oscillation smaller than the threshold never arms the detector (it
    starts armed only if |e| >= threshold): no crossing counts, no window."""
    omega = 2 * math.pi / 1.3
    rises, falls, tr = run_oscillator(omega, 0.4, 0.0, 4.0, amplitude=5e-5, threshold=1e-4)
    assert tr.crossing_times.size == 0
    assert rises.size == 0


def test_scheduled_window_is_exact_and_not_shortened_by_crossings():
    omega = 2 * math.pi / 1.3
    rises, falls, tr = run_oscillator(omega, 0.2, 0.0, 3.0, scheduled=[(0.5, 0.75)])
    zeros = tr.crossing_times  # 0.65 falls inside the scheduled window
    assert rises[0] == 0.5
    # the crossing at 0.65 extends the window to 0.85 (restart, never shorten)
    np.testing.assert_allclose(falls[0], zeros[0] + 0.2, atol=TIME_TOL)


@pytest.mark.parametrize("b_high", [200.0, 50.0])
def test_decay_to_round_off_does_not_stall(b_high):
    """The probe's trap: e decays to ~1e-10 rad (b_high 200) or one ulp of the
    angle (b_high 50) and a bare zero witness fires without end. With the
    hysteresis the 20 s run finishes with a handful of events."""
    scenario = make_scenario("ideal", overrides=[f"b_high={b_high}"])
    run = simulate(scenario, "bang-bang")
    assert run.status == "ok", run.error
    assert run.stats["simulated_s"] == 20.0
    assert run.trace.crossing_times.size < 20
    assert run.stats["unrestricted_updates"] < 100
    assert run.stats["integrator_steps"] < 3000


def test_trajectory_aware_window_is_exactly_the_planned_one():
    scenario = make_scenario("ideal")
    run = simulate(scenario, "trajectory-aware")
    tr = run.trace
    high = tr["command"] > 0.5 * (scenario.damper.b0 * 2 + scenario.damper.b_high)
    rises = tr.time[1:][high[1:] & ~high[:-1]]
    falls = tr.time[1:][~high[1:] & high[:-1]]
    c, start = scenario.control, scenario.move.move_start
    assert rises[0] == start - c.pre_step_lead  # a timed event: exact
    first_crossing = tr.crossing_times[tr.crossing_times >= start + c.arm_delay][0]
    assert first_crossing > start + c.post_step_window  # so the window is not extended
    assert falls[0] == pytest.approx(start + c.post_step_window, abs=1e-7)
    assert rises[1] == first_crossing  # then control 1 takes over
