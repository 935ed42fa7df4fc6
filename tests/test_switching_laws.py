"""The switching laws' rules at their edges, against signals with exact zeros.

The crossing rule of sampled bang-bang (a sample counts once ``|e| >=
threshold``; one on the other side of the last counted one, at or after the
arm time, opens the window), the controllers' bounds on their parameters,
and the factories' wiring of the scenario fields (arm time ``move_start +
arm_delay``, control 2's window ``[move_start - pre_step_lead, move_start +
post_step_window)``) in both the witness and the sampled form. The error
signals are ramps and steps whose zero crossings are known exactly; the
sampled controller runs on binary-exact periods, so every tick time is
exact. Found by mutation testing (benchmarks/mutation.py).
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LinearSystem

from seacd_drake.controllers.sampled_switching import (
    SampledBangBangController,
    advance_sampled_window,
)
from seacd_drake.controllers.strategy_setup import StrategySetup
from seacd_drake.controllers.switching import (
    BangBangDamperController,
    make_bang_bang,
    make_trajectory_aware,
)
from seacd_drake.scenarios import make_scenario
from seacd_drake.simulation.experiment import simulate
from seacd_drake.simulation.isolation import WitnessStepLimiter, stop_sources
from seacd_drake.systems.crossings import ErrorCrossingDetector
from seacd_drake.systems.motion import MotionReference, PiecewiseLinearMotion

LOW, HIGH = 2.0, 52.0
#: a binary-exact controller period: tick k is at exactly k * PERIOD
PERIOD = 1.0 / 64


# ---- the sampled crossing rule, one sample at a time ----


def test_a_sample_at_exactly_the_threshold_counts():
    side, end = advance_sampled_window(-1.0, -math.inf, 0.25, 2.0, 0.25, 1.0, 0.5)
    assert (side, end) == (1.0, 2.5)
    side, end = advance_sampled_window(1.0, -math.inf, -0.25, 2.0, 0.25, 1.0, 0.5)
    assert (side, end) == (-1.0, 2.5)


def test_a_sample_below_the_threshold_changes_nothing():
    assert advance_sampled_window(-1.0, 7.0, 0.2499, 2.0, 0.25, 1.0, 0.5) == (-1.0, 7.0)


def test_the_side_is_the_sign_of_the_counted_sample():
    """The memory is +1 / -1 exactly (a side that is not +-1 would count
    every later sample as a crossing)."""
    assert advance_sampled_window(0.0, -math.inf, 3.0, 0.0, 0.25, 1.0, 0.5)[0] == 1.0
    assert advance_sampled_window(0.0, -math.inf, -3.0, 0.0, 0.25, 1.0, 0.5)[0] == -1.0
    # the same side again is no crossing, whichever side
    for side in (1.0, -1.0):
        assert advance_sampled_window(side, 4.0, 3.0 * side, 2.0, 0.25, 1.0, 0.5) == (side, 4.0)


def test_the_first_counted_sample_is_no_crossing():
    """With no side counted yet (0) the first sample past the threshold only
    sets the side, on either side."""
    for e in (3.0, -3.0):
        side, end = advance_sampled_window(0.0, -math.inf, e, 5.0, 0.25, 1.0, 0.5)
        assert side == math.copysign(1.0, e) and end == -math.inf


def test_a_crossing_at_exactly_the_arm_time_counts():
    assert advance_sampled_window(-1.0, -math.inf, 1.0, 1.0, 0.25, 1.0, 0.5) == (1.0, 1.5)
    # and one just before it does not (its side is still taken)
    assert advance_sampled_window(-1.0, -math.inf, 1.0, 0.999, 0.25, 1.0, 0.5) == (
        1.0,
        -math.inf,
    )


# ---- parameter bounds: zero is out of range, the message says so ----


@pytest.mark.parametrize(
    "field, kwargs",
    [
        ("hold_window", {"hold_window": 0.0}),
        ("period", {"period": 0.0}),
        ("threshold", {"threshold": 0.0}),
    ],
)
def test_sampled_controller_refuses_zero_parameters(field, kwargs):
    args = {"hold_window": 0.5, "arm_time": 0.0, "threshold": 0.01, "period": PERIOD}
    args.update(kwargs)
    unit = "rad" if field == "threshold" else "s"
    with pytest.raises(ValueError, match=rf"^{field} = 0\.0 is out of range: accepted > 0 {unit}$"):
        SampledBangBangController(LOW, HIGH, **args)


def test_witness_controller_refuses_a_zero_hold_window():
    with pytest.raises(ValueError, match=r"^hold_window = 0\.0 is out of range: accepted > 0 s$"):
        BangBangDamperController(LOW, HIGH, 0.0, 0.0, 1e-4)


def test_port_names_are_the_ones_builders_connect_by():
    sampled = SampledBangBangController(LOW, HIGH, 0.5, 0.0, 0.01, PERIOD)
    assert sampled.get_measured_error_input_port().get_name() == "measured_error"
    assert sampled.get_damper_command_output_port().get_name() == "damper_command"
    exact = BangBangDamperController(LOW, HIGH, 0.5, 0.0, 1e-4)
    assert exact.get_arm_motor_error_input_port().get_name() == "arm_motor_error"
    assert exact.get_damper_command_output_port().get_name() == "damper_command"


def test_no_stop_is_due_while_no_window_is_open_and_the_error_is_still():
    """``next_stop_time`` is ``inf`` with no window open and no zero ahead,
    and the window's end while one is open."""
    ctrl = BangBangDamperController(LOW, HIGH, 0.5, 0.0, 1e-4)
    context = ctrl.CreateDefaultContext()
    ctrl.get_arm_motor_error_input_port().FixValue(context, [0.3, 0.0])
    assert ctrl.next_stop_time(context) == math.inf


# ---- the sampled controller in time ----


def _sampled_commands(ctrl: SampledBangBangController, error, until: float) -> dict[float, float]:
    """The command held after each tick ``k * PERIOD`` (read just after it)."""
    builder = DiagramBuilder()
    builder.AddSystem(ctrl)
    source = builder.AddSystem(MotionReference(error))
    builder.Connect(source.get_reference_output_port(), ctrl.get_measured_error_input_port())
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    context = ctrl.GetMyContextFromRoot(simulator.get_context())
    out = {}
    for k in range(int(round(until / PERIOD)) + 1):
        simulator.AdvanceTo(k * PERIOD + PERIOD / 4)
        out[k * PERIOD] = ctrl.get_damper_command_output_port().Eval(context)[0]
    return out


def _high_ticks(commands: dict[float, float]) -> list[float]:
    return [t for t, v in commands.items() if v == HIGH]


def test_sampled_scheduled_window_is_high_from_its_start_tick_to_before_its_end_tick():
    """A scheduled window ``[a, b)`` on ticks: high at ``a``, low at ``b``."""
    ctrl = SampledBangBangController(
        LOW, HIGH, 0.5, 0.0, 0.01, PERIOD, scheduled_windows=[(0.25, 0.5)]
    )
    still = PiecewiseLinearMotion(times=(0.0, 1.0), angles=(0.0, 0.0))
    high = _high_ticks(_sampled_commands(ctrl, still, 1.0))
    assert high == list(np.arange(16, 32) * PERIOD)


def test_sampled_controller_starts_with_no_side_counted():
    """An error that starts on one side and stays there never opens a
    window (the first counted sample only sets the side)."""
    ctrl = SampledBangBangController(LOW, HIGH, 0.5, 0.0, 0.01, PERIOD)
    below = PiecewiseLinearMotion(times=(0.0, 1.0), angles=(-0.1, -0.1))
    assert _high_ticks(_sampled_commands(ctrl, below, 0.5)) == []


# ---- the factories: the scenario fields in both forms ----


def _setup(sample_period=None) -> StrategySetup:
    params = SimpleNamespace(
        hold_window=0.25,
        arm_delay=0.5,
        crossing_hysteresis_deg=math.degrees(0.01),
        pre_step_lead=0.125,
        post_step_window=0.25,
    )
    return StrategySetup(
        damper=None,
        command_low=LOW,
        command_high=HIGH,
        motion=None,
        move_start=1.0,
        params=params,
        sample_period=sample_period,
    )


#: an error from -0.1 to +0.1 rad between 1.25 s and 1.375 s (zero at 1.3125 s,
#: after move_start 1.0 but before the arm time 1.5) and back to -0.1 at 1.625 s
#: (zero at 1.5625 s, after the arm time)
_TWO_ZEROS = PiecewiseLinearMotion(
    times=(0.0, 1.25, 1.375, 1.5, 1.625, 2.5), angles=(-0.1, -0.1, 0.1, 0.1, -0.1, -0.1)
)


def test_sampled_bang_bang_factory_arms_at_move_start_plus_arm_delay():
    ctrl = make_bang_bang(_setup(PERIOD))
    assert isinstance(ctrl, SampledBangBangController)
    high = _high_ticks(_sampled_commands(ctrl, _TWO_ZEROS, 2.5))
    # the first sample at or past -0.01 rad after the zero at 1.5625 s is at
    # 1.578125 s (e = -0.025, |e| >= 0.01): high for hold_window 0.25 s
    first = 1.578125
    assert high == list(first + np.arange(16) * PERIOD)


def test_sampled_trajectory_aware_factory_adds_the_planned_window():
    ctrl = make_trajectory_aware(_setup(PERIOD))
    assert isinstance(ctrl, SampledBangBangController)
    high = _high_ticks(_sampled_commands(ctrl, _TWO_ZEROS, 2.5))
    planned = list(0.875 + np.arange(24) * PERIOD)  # [1.0 - 0.125, 1.0 + 0.25)
    crossing = list(1.578125 + np.arange(16) * PERIOD)
    assert high == planned + crossing


def _witness_high(
    ctrl: BangBangDamperController, e0: float, t_end: float, crossings: list | None = None
) -> list[float]:
    """Drive the witness controller with the ramp ``e = e0 + t`` (one zero,
    at ``-e0``, exact stops on); return the midpoints ``(k + 1/2) / 64``
    of the grid at which the command is high (and append the located
    crossing times to ``crossings``)."""
    if crossings is not None:
        ctrl.crossing_detector.add_listener(lambda t, rising: crossings.append(t))
    builder = DiagramBuilder()
    ramp = builder.AddSystem(
        LinearSystem(
            A=np.array([[0.0, 1.0], [0.0, 0.0]]),
            B=np.zeros((2, 0)),
            C=np.eye(2),
            D=np.zeros((2, 0)),
        )
    )
    builder.AddSystem(ctrl)
    builder.Connect(ramp.get_output_port(), ctrl.get_arm_motor_error_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    context.SetAccuracy(1e-8)
    simulator.get_mutable_integrator().set_maximum_step_size(0.05)
    ramp.GetMyMutableContextFromRoot(context).SetContinuousState([e0, 1.0])
    simulator.set_monitor(WitnessStepLimiter(simulator, stop_sources(diagram)))
    simulator.Initialize()
    ctrl_context = ctrl.GetMyContextFromRoot(context)
    command = ctrl.get_damper_command_output_port()
    high = []
    for t in (np.arange(int(t_end * 64)) + 0.5) / 64:
        simulator.AdvanceTo(t)
        if command.Eval(ctrl_context)[0] == HIGH:
            high.append(t)
    return high


def _midpoints(start: float, end: float) -> list[float]:
    """The grid midpoints ``(k + 1/2) / 64`` inside ``[start, end)``."""
    return [t for t in (np.arange(int(end * 64) + 1) + 0.5) / 64 if start <= t < end]


def test_witness_bang_bang_factory_ignores_a_crossing_before_move_start_plus_arm_delay():
    """A zero at 1.25 s: after move_start (1.0) but before the arm time 1.5."""
    assert _witness_high(make_bang_bang(_setup()), -1.25, 2.0) == []


def test_witness_bang_bang_factory_counts_a_crossing_after_the_arm_time():
    """A zero at 1.75 s opens the window until 2.0 s."""
    assert _witness_high(make_bang_bang(_setup()), -1.75, 2.5) == _midpoints(1.75, 2.0)


def test_witness_trajectory_aware_factory_arms_at_move_start_plus_arm_delay():
    """The planned window [0.875, 1.25) only: the zero at 1.375 s is before 1.5 s."""
    high = _witness_high(make_trajectory_aware(_setup()), -1.375, 2.0)
    assert high == _midpoints(0.875, 1.25)


def test_witness_crossing_at_exactly_the_arm_time_counts():
    """Crossings before the arm time are ignored, so one located at the arm
    time itself opens the window. The crossing time is found by a first
    run (the same deterministic simulation locates it at the same time)."""
    crossings: list[float] = []
    _witness_high(BangBangDamperController(LOW, HIGH, 0.25, 0.0, 0.01), -1.5, 1.6, crossings)
    (t_c,) = crossings
    assert abs(t_c - 1.5) < 1e-9
    again: list[float] = []
    high = _witness_high(BangBangDamperController(LOW, HIGH, 0.25, t_c, 0.01), -1.5, 2.0, again)
    assert again == [t_c]
    assert high == _midpoints(t_c, t_c + 0.25)
    # one ulp later an arm time ignores it
    late = BangBangDamperController(LOW, HIGH, 0.25, math.nextafter(t_c, 2.0), 0.01)
    assert _witness_high(late, -1.5, 2.0) == []


def test_bang_bang_re_arms_its_crossing_witness_in_its_own_per_step_update(monkeypatch):
    """One Python callback a step: bang-bang's detector leaves the re-arm to
    bang-bang's own per-step update (which also closes the window), while a
    strategy without a detector gets the recorder's, which re-arms itself."""
    calls = {"own": 0, "rearm": 0}
    own, rearm = ErrorCrossingDetector._on_step_rearm, ErrorCrossingDetector.rearm

    def counted_own(self, context, state):
        calls["own"] += 1
        return own(self, context, state)

    def counted_rearm(self, context, state):
        calls["rearm"] += 1
        return rearm(self, context, state)

    monkeypatch.setattr(ErrorCrossingDetector, "_on_step_rearm", counted_own)
    monkeypatch.setattr(ErrorCrossingDetector, "rearm", counted_rearm)
    scenario = make_scenario("ideal", overrides=["duration=1.5"])
    run = simulate(scenario, "bang-bang")
    assert run.status == "ok" and calls["own"] == 0 and calls["rearm"] > 0
    calls.update(own=0, rearm=0)
    simulate(scenario, "passive")
    assert calls["own"] > 0
