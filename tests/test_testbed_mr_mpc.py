"""The test-bed MPC with the MR damper (``testbed_damper = mr``).

The coil model of the prediction against the coil driver's closed form;
the prediction against the simulated bench over a short open-loop horizon
(the same yield-stress commands played to both); the MPC on the MR bench
with either gear: runs, no fallback, commands within range, and the
plant's yield stress is the driver's lag of those commands.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from seacd_drake.controllers.mpc.qp import SolverSettings
from seacd_drake.controllers.mpc.servo_qp import CoilQp, LeverWeights
from seacd_drake.controllers.mpc.testbed_model import STUCK, CoilLag
from seacd_drake.controllers.mpc.testbed_model import TestbedPrediction as Prediction
from seacd_drake.controllers.playback import registered_strategy, schedule_factory
from seacd_drake.scenarios import make_scenario
from seacd_drake.simulation.experiment import simulate
from seacd_drake.systems.coil_driver import CoilDriver

T = 0.005
#: the step of the commanded arm angle, between two ticks
STEP_TIME = 0.0525


@pytest.mark.parametrize("time_constant", [0.0, 0.002, 0.010, 0.05])
def test_coil_lag_is_the_coil_drivers_closed_form(time_constant):
    """Per tick, the level at the next tick is the driver's closed form, the
    step's mean level its integral over the tick (quadrature), and the
    matrices give the same means as the recursion."""
    coil = CoilLag.of_time_constant(time_constant, T)
    driver = CoilDriver(time_constant, T)
    rng = np.random.default_rng(3)
    commands = rng.uniform(0.0, 1.0, 30)
    level = 0.4
    means = coil.mean_levels(level, commands)
    for k, u in enumerate(commands):
        mean, end = coil.advance(level, float(u))
        assert end == pytest.approx(driver.level(level, u, T), abs=1e-14)
        if time_constant > 0:
            integral = quad(lambda t, s=level, v=u: driver.level(s, v, t), 0.0, T, epsabs=1e-14)[0]
            assert mean == pytest.approx(integral / T, abs=1e-12)
        else:
            assert mean == u
        assert means[k] == pytest.approx(mean, abs=1e-14)
        level = end
    M, m = coil.matrices(len(commands))
    np.testing.assert_allclose(M @ commands + m * 0.4, means, atol=1e-13)
    np.testing.assert_allclose(M.sum(axis=1) + m, 1.0, atol=1e-13)
    assert np.all(np.triu(M, 1) == 0.0)


def _open_loop(overrides: list[str], commands: np.ndarray):
    """The bench and the prediction, both played ``commands`` (levels of
    ``yield_stress_on``, one a tick from t = 0; the 120° step at STEP_TIME):
    the error thl - thm at the ticks (simulated, predicted) and the rollout."""
    scenario = make_scenario(
        "testbed",
        overrides=[
            "testbed_damper=mr",
            f"move_start={STEP_TIME}",
            f"duration={T * (len(commands) + 2)}",
            *overrides,
        ],
    )
    high = scenario.mr.yield_stress_on
    with registered_strategy("schedule", schedule_factory(0.0, T, commands * high)):
        result = simulate(scenario, "schedule")
    assert result.status == "ok", result.error
    ticks = T * np.arange(len(commands) + 1)
    trace = result.trace
    simulated = np.interp(ticks, trace.time, trace["e"])
    model = Prediction(scenario, T)
    levels = CoilLag.of_scenario(scenario, T).mean_levels(0.0, commands)
    refs = np.where(ticks[:-1] > STEP_TIME, math.radians(120.0), 0.0)
    roll = model.rollout(np.zeros(6), levels, refs)
    return scenario, simulated, roll.x[:, 0] - roll.x[:, 2], roll


#: released while the PID drives (the error builds), full field (the joint
#: clamps), then a field too weak to hold the motor (slips against it)
COMMANDS = np.concatenate([np.zeros(22), np.ones(6), np.full(12, 0.12)])


@pytest.mark.parametrize("ideal_drive", [True, False])
def test_prediction_matches_the_bench_open_loop(ideal_drive):
    """Over 40 ticks (0.2 s, the MPC's horizon) the predicted arm-motor error
    is within a stated tolerance of the simulated bench's, and both clamp
    in the same tick and stay clamped while the field is on.

    The model differences, and the tolerance each one earns:

    * the friction of a step is held at the step's mean yield stress; the
      real one rises through the step as 1 - exp(-t/T), its impulse later
      in the tick, so at the clamp the bench's error runs on for a fraction
      of a tick: a quarter of the largest relative travel in one tick;
    * ``ideal_drive = false`` (the bench's defaults): the model also drops
      the 2° free play (the shaft starts later, up to the whole free play)
      and the flank's compliance (at most the stall torque over the contact
      stiffness), and its PID reads the exact arm angle, not the 0.25° lines
      (the duty kicks of one line act on the motor side, whose angle the
      free play and flank already bound); each adds its full size.
    """
    overrides = (
        [
            "slack_deg=0",
            "contact_stiffness=1e5",
            "arm_encoder_deg=0.001",
            "motor_encoder_deg=0.001",
        ]
        if ideal_drive
        else []
    )
    scenario, simulated, predicted, roll = _open_loop(overrides, COMMANDS)
    travel = np.max(np.abs(np.diff(simulated)))
    tolerance = 0.25 * travel
    if not ideal_drive:
        stall = scenario.gearmotor.parameters().stall_torque
        tolerance += math.radians(scenario.slack.slack_deg) + stall / (
            scenario.slack.contact_stiffness
        )
    assert np.max(np.abs(predicted - simulated)) < tolerance
    # the error built up (tens of degrees' worth of travel) and is compared
    assert math.degrees(np.max(np.abs(simulated))) > 8.0
    # clamped: stuck in the prediction, frozen on the bench, from the same tick
    on = np.flatnonzero(COMMANDS == 1.0)
    stuck = np.flatnonzero(roll.modes == STUCK)
    first = on[0] + 1  # the field builds within the first tick of the clamp
    assert set(range(first, on[-1] + 1)) <= set(stuck.tolist())
    assert roll.modes[on[0] - 1] != STUCK  # slipping before
    held = simulated[first + 1 : on[-1] + 2]
    assert np.ptp(held) < math.radians(0.05)
    assert abs(simulated[on[0]] - simulated[first + 1]) > math.radians(0.3)  # still moving
    # the weak field slips in both, in the same direction (the error grows)
    assert simulated[-1] < simulated[on[-1] + 1] - math.radians(0.3)
    assert predicted[-1] < predicted[on[-1] + 1] - math.radians(0.3)
    assert roll.modes[-1] != STUCK


def test_coil_qp_keeps_the_commands_in_range_and_never_costs_more():
    """From states along an open-loop run: the planned commands are in
    [0, 1] and the plan's hybrid cost is never above the released plan's."""
    scenario, _, _, roll = _open_loop([], COMMANDS)
    model = Prediction(scenario, T, kick_margin=True)
    qp = CoilQp(
        model,
        CoilLag.of_scenario(scenario, T),
        40,
        LeverWeights(damping=500.0),
        SolverSettings(backend="daqp-direct", max_iter=400),
    )
    refs = np.full(41, math.radians(120.0))
    for k in range(12, 40, 3):
        x0 = roll.x[k]
        solution = qp.solve(x0, 0.3, np.zeros(0), refs, None, np.zeros(40))
        assert solution.ok
        assert np.all((solution.levels >= 0.0) & (solution.levels <= 1.0))
        released = np.zeros(40)
        start = qp.cost(qp._roll(x0, 0.3, released, refs, None), released, refs)
        assert solution.objective <= start + 1e-9


@pytest.mark.parametrize("backdrivable", ["true", "false"])
def test_mr_bench_mpc_runs_within_range_through_the_coil_lag(backdrivable):
    """The MPC on the MR bench, with either gear: status ok, no fallback,
    the commands within [0, yield_stress_on], and the plant's yield stress
    at each tick the coil driver's lag of the commands sent (the recursion
    the prediction uses)."""
    scenario = make_scenario(
        "testbed",
        overrides=[
            "testbed_damper=mr",
            f"motor_backdrivable={backdrivable}",
            "duration=1.5",
            "move_start=0.3",
        ],
    )
    result = simulate(scenario, "mpc")
    assert result.status == "ok", result.error
    assert result.stats["mpc_fallbacks"] == 0
    high = scenario.mr.yield_stress_on
    samples = result.trace.samples
    commands = samples["command"]
    assert np.all((commands >= 0.0) & (commands <= high))
    assert np.count_nonzero(commands > 0.5 * high) > 5  # it damps
    assert np.count_nonzero(commands == 0.0) > 5  # and releases
    # the 5 ms log holds at each tick the command of the period that ends
    # there (SampleRecorder): the yield stress at a tick is that one's lag
    a = math.exp(-T / scenario.mr.coil_time_constant)
    level, expected = 0.0, []
    for u in commands:
        level = a * level + (1.0 - a) * u
        expected.append(level)
    trace = result.trace
    actual = np.interp(samples["t"], trace.time, trace["yield_stress"])
    np.testing.assert_allclose(actual, expected, atol=1e-9 * high)
    assert result.metrics["largest_error_deg"] < 20.0
