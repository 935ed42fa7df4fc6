"""Clipped-LQR strategy: the gain against an independent Riccati solve, the
semi-active clip against brute force, and a run that keeps the damper's set."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.linalg import solve_continuous_are

from seacd_drake.cli.main import main
from seacd_drake.controllers.clipped_lqr import lqr_gain, semi_active_command
from seacd_drake.scenarios import make_scenario
from seacd_drake.scenarios.lqr_config import LqrConfig
from seacd_drake.systems.dampers import MrDamper, ViscousDamper


@pytest.mark.parametrize("kind", ["ideal", "mr"])
def test_gain_is_the_riccati_solution_of_the_analytic_model(kind):
    scenario = make_scenario(kind)
    cfg = LqrConfig()
    K, A, B = lqr_gain(scenario, cfg)
    b = scenario.damper_law().viscous_coefficient(scenario.command_range()[0])
    Jl, k = scenario.Jl, scenario.k
    A_true = np.array([[0.0, 1.0], [-k / Jl, -b / Jl]])
    B_true = np.array([[0.0], [-1.0 / Jl]])
    np.testing.assert_allclose(A, A_true, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(B, B_true, rtol=1e-12, atol=1e-12)
    Q = np.diag([cfg.lqr_error_weight, cfg.lqr_rate_weight])
    R = np.array([[cfg.lqr_torque_weight]])
    S = solve_continuous_are(A_true, B_true, Q, R)
    # two Riccati solvers: agreement to a conditioning-limited 1e-8
    np.testing.assert_allclose(K, np.linalg.solve(R, B_true.T @ S), rtol=1e-8)


@pytest.mark.parametrize(
    "law",
    [
        ViscousDamper(2.0, 50.0),
        MrDamper(R1=0.02, R2=0.08, h=2e-4, n=2, eta=0.28, yield_stress_max=60e3),
    ],
)
@pytest.mark.parametrize("edot", [-3.0, -0.01, 0.4, 7.0])
@pytest.mark.parametrize("desired", [-500.0, -1.0, 0.0, 0.3, 5.0, 80.0, 1e4])
def test_clip_picks_the_nearest_feasible_torque(law, edot, desired):
    command = semi_active_command(law, desired, edot)
    low, high = law.command_range
    assert low <= command <= high

    def torque(c):
        return float(law.slip_torque(edot, c, np.sign(edot)))

    grid = np.linspace(low, high, 2001)
    best = min(abs(torque(c) - desired) for c in grid)
    # the clip is exact; the grid's best is within one grid cell of it
    cell = abs(torque(high) - torque(low)) / 2000
    assert abs(torque(command) - desired) <= best + 1e-9
    assert abs(torque(command) - desired) >= best - cell - 1e-9


def test_run_keeps_the_command_in_range_and_changes_only_on_ticks(capsys):
    assert (
        main(
            [
                "run",
                "--scenario",
                "ideal",
                "--strategy",
                "clipped-lqr",
                "--json",
                "--set",
                "duration=2.0",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "ok" and out["damping_effort_s"] > 0
    from seacd_drake.simulation.experiment import simulate

    run = simulate(make_scenario("ideal", overrides=["duration=1.5"]), "clipped-lqr")
    command, t = run.trace["command"], run.trace.time
    assert np.all((command >= 2.0) & (command <= 52.0))
    changed = np.flatnonzero(np.diff(command) != 0) + 1
    ticks = t[changed] / 2e-3
    np.testing.assert_allclose(ticks, np.round(ticks), atol=1e-6)


@pytest.mark.parametrize(
    "law",
    [
        ViscousDamper(2.0, 50.0),
        MrDamper(R1=0.02, R2=0.08, h=2e-4, n=2, eta=0.28, yield_stress_max=60e3),
    ],
)
def test_clip_at_rest_is_compliant_and_a_nan_stays_nan(law):
    low = law.command_range[0]
    assert semi_active_command(law, 80.0, 0.0) == low
    assert semi_active_command(law, -80.0, -0.0) == low
    # a NaN reaches the plant as a NaN, which stops the run with a clear error
    assert np.isnan(semi_active_command(law, float("nan"), 0.4))
    assert np.isnan(semi_active_command(law, 5.0, float("nan")))


def test_auto_takes_rk3_for_a_fast_sampled_strategy_only():
    from seacd_drake.diagrams import build
    from seacd_drake.simulation.stiffness import (
        EXPLICIT,
        IMPLICIT,
        SAMPLED,
        SAMPLED_PERIOD,
        resolve_integrator,
    )

    plant = build(make_scenario("ideal"), "passive").plant
    assert resolve_integrator("auto", plant, 2e-3) == SAMPLED
    assert resolve_integrator("auto", plant, SAMPLED_PERIOD) == SAMPLED
    assert resolve_integrator("auto", plant, 1.01 * SAMPLED_PERIOD) == EXPLICIT
    assert resolve_integrator("auto", plant, None) == EXPLICIT
    stiff = build(make_scenario("ideal", overrides=["b_high=1e6"]), "passive").plant
    assert resolve_integrator("auto", stiff, 2e-3) == IMPLICIT
    assert resolve_integrator("runge_kutta5", plant, 2e-3) == "runge_kutta5"


def test_sampled_run_on_rk3_matches_a_tight_reference():
    """The default (auto: RK3, every 2 ms tick ends a step) against RK5 at
    accuracy 1e-11 over the move, its ringing and settling (3 s). Measured:
    e within 2.6e-8 rad on the tick grid, the crossing 1.1e-8 s off, the
    metrics within 8e-8 relative. The bounds are the run's accuracy target
    (1e-6), which a second-order method at these steps misses (RK2, fixed
    2 ms: e off by 2.5e-5 rad, the crossing by 1.6e-5 s, ISE by 3e-5)."""
    from tight_reference import check_against_tight_reference

    check_against_tight_reference(
        "clipped-lqr",
        duration=3.0,
        period=2e-3,
        metrics=(
            "ise_deg2s",
            "damper_energy_j",
            "settling_time_s",
            "ringing_time_s",
            "max_overshoot_deg",
        ),
    )
