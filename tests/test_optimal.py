"""Offline optimal schedule: playback, the transcription against brute force
and against the simulated run, and the budget."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from seacd_drake.controllers.playback import registered_strategy, schedule_factory
from seacd_drake.scenarios import make_scenario
from seacd_drake.simulation.experiment import simulate
from seacd_drake.studies import optimal as opt
from seacd_drake.systems.recording import STEP_START


def _scenario(window, budget, b_high=50.0):
    return make_scenario(
        "ideal",
        overrides=[
            f"metrics_window={window}",
            f"effort_budget={budget}",
            f"b_high={b_high}",
            f"duration={1.0 + window + 0.2}",
        ],
    )


def test_playback_applies_each_command_on_its_interval():
    scenario = _scenario(0.1, 0.0)
    commands = [10.0, 52.0, 2.0, 30.0, 52.0]
    with registered_strategy("schedule", schedule_factory(1.0, 0.02, commands)):
        run = simulate(scenario, "schedule")
    assert run.status == "ok", run.error
    # the recorder samples the start of every step, after the updates there
    starts = run.trace.kind == STEP_START
    t, command = run.trace.time[starts], run.trace["command"][starts]
    for i, c in enumerate(commands):
        inside = (t >= 1.0 + 0.02 * i) & (t < 1.0 + 0.02 * (i + 1) - 1e-9)
        assert inside.any() and np.all(command[inside] == c)
    assert np.all(command[t < 1.0 - 1e-9] == 2.0)
    assert np.all(command[t >= 1.1] == 2.0)


def test_registered_strategy_is_removed_afterwards():
    from seacd_drake.controllers import STRATEGIES

    with registered_strategy("schedule", schedule_factory(0.0, 1.0, [1.0])):
        assert "schedule" in STRATEGIES
    assert "schedule" not in STRATEGIES


def test_transcription_finds_the_brute_force_optimum():
    """Three 20 ms intervals (the ramp, then the start of the approach),
    budget 0.03 s: IPOPT against a 0.05-grid search over the same dynamics."""
    p = opt._problem(_scenario(0.06, 0.03), 0.02)
    levels, ise, ok, _, _ = opt.transcribe(p, np.full(p.n, 0.5))
    assert ok
    grid = np.linspace(0.0, 1.0, 21)
    best = min(
        opt._ise(p, opt._simulate_levels(p, np.array(c))[:, 0])
        for c in itertools.product(grid, repeat=3)
        if 0.02 * sum(c) <= 0.03 + 1e-12
    )
    assert p.step * levels.sum() <= 0.03 + 1e-9
    # the continuous optimum is at least as good as the grid's, and close to it
    assert ise <= best + 1e-9 * best
    assert ise >= 0.97 * best


def test_transcription_dynamics_converge_at_second_order():
    """The same schedule (ramp, release, brake) through the trapezoid rule at
    h and h/2 against the simulated run (RK5, accuracy 1e-6): the ISE error
    falls ~4x when the step halves (trapezoidal collocation and quadrature
    are both second order)."""
    scenario = _scenario(0.3, 0.0)
    coarse = np.array([1.0] * 4 + [0.0] * 20 + [1.0] * 20 + [0.3] * 16)  # 5 ms
    low, high = scenario.command_range()
    with registered_strategy("schedule", schedule_factory(1.0, 5e-3, low + (high - low) * coarse)):
        measured = simulate(scenario, "schedule").metrics["ise_deg2s"]
    errors = []
    for step, levels in ((5e-3, coarse), (2.5e-3, np.repeat(coarse, 2))):
        p = opt._problem(scenario, step)
        errors.append(abs(opt._ise(p, opt._simulate_levels(p, levels)[:, 0]) - measured))
    assert 3.0 < errors[0] / errors[1] < 5.0, errors


def test_optimal_run_is_measured_within_budget_and_matches_the_transcription():
    """0.3 s window at 5 ms: the played-back schedule keeps the budget, its
    measured ISE agrees with the transcribed one to the second-order
    discretization error (0.4 % here, 0.07 % at 2 ms; 1 % allowed), and it
    beats the passive SEA and control 1."""
    scenario = _scenario(0.3, 0.1)
    result = opt.optimal_schedule(scenario, step=5e-3)
    measured = result.run.metrics
    assert measured["damping_effort_s"] <= 0.1 + 1e-9
    assert measured["ise_deg2s"] == pytest.approx(result.best.ise, rel=1e-2)
    for strategy in ("passive", "bang-bang"):
        other = simulate(scenario, strategy).metrics
        assert measured["ise_deg2s"] < other["ise_deg2s"]
    summary = result.summary()
    assert summary["strategy"] == "optimal"
    assert summary["optimal_starts"] == len(result.starts) >= 3


def test_optimal_rejects_a_scenario_without_transcription():
    with pytest.raises(ValueError, match="no optimal transcription"):
        opt._problem(make_scenario("mr"), 2e-3)
