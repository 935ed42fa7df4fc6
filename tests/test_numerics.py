"""Numerics: stiff settings, stalls and the wall-clock budget.

* ``integrator: auto`` reads the plant's fastest linear rate; checked
  against the closed-form eigenvalues of the prescribed SEA and the
  two-inertia SEA, and against the exact solution of a stiff run.
* A run that cannot finish within ``wall_time_limit`` stops with status
  ``error`` and a message saying where; the CLI exits 3.
* The issue's Zeno-prone configuration (mr, tiny hold window, highest
  yield stress) ends within its budget.

Wall times are not asserted as speed targets (``benchmarks/stiff_integrator.py``
measures those); the budget tests assert that the watchdog bounds a run.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from seacd_cli import run_cli

from seacd_drake.analysis.closed_form import solve_scenario
from seacd_drake.diagrams import build
from seacd_drake.scenarios import make_scenario
from seacd_drake.simulation.experiment import simulate
from seacd_drake.simulation.stiffness import (
    EXPLICIT,
    IMPLICIT,
    STIFF_RATE,
    fastest_rate,
    resolve_integrator,
)
from seacd_drake.systems.dampers import ViscousDamper
from seacd_drake.systems.plant import SeaPlant
from seacd_drake.systems.recording import STEP_END


def balance_bound(run) -> float:
    """Worst case of the energy balance error, J: every step's local error
    on each energy counter is within the accuracy in counter units, so the
    sum over the steps bounds their drift (the stored energies are exact
    functions of the state)."""
    acc = run.scenario.simulation.accuracy
    return 4 * run.stats["integrator_steps"] * acc * run.built.plant.energy_unit


def _prescribed_rate(Jl, k, c):
    """max |root| of Jl s^2 + c s + k = 0."""
    return max(abs(r) for r in np.roots([Jl, c, k]))


@pytest.mark.parametrize("b0, b_high", [(2.0, 50.0), (2.0, 1e6), (0.0, 0.0), (30.0, 1.0)])
def test_fastest_rate_of_the_prescribed_plant_is_its_characteristic_root(b0, b_high):
    plant = SeaPlant(ViscousDamper(b0, b_high), 5.0, 80.0)
    expected = max(_prescribed_rate(5.0, 80.0, b0), _prescribed_rate(5.0, 80.0, b0 + b_high))
    assert fastest_rate(plant) == pytest.approx(expected, rel=1e-9)


def test_fastest_rate_of_the_two_inertia_plant():
    Jl, Jm, k, c, bm = 2.0, 0.5, 40.0, 1e3, 0.1
    plant = SeaPlant(ViscousDamper(0.0, c), Jl, k, Jm=Jm, bm=bm)
    # Relative motion with bm = 0 is a spring-damper of reduced inertia; bm
    # only perturbs it, so the exact rate is within bm/Jm of that root.
    reduced = Jl * Jm / (Jl + Jm)
    assert fastest_rate(plant) == pytest.approx(_prescribed_rate(reduced, k, c), abs=bm / Jm)


def test_auto_picks_implicit_only_for_a_stiff_plant():
    def chosen(kind, *overrides):
        scenario = make_scenario(kind, overrides=list(overrides))
        return resolve_integrator("auto", build(scenario, "passive").plant)

    assert chosen("ideal") == EXPLICIT
    assert chosen("mr") == EXPLICIT
    assert chosen("ideal", "b_high=1e6") == IMPLICIT
    # the rule is the rate: just below and above STIFF_RATE (b/Jl dominates)
    assert chosen("ideal", f"b_high={0.9 * STIFF_RATE * 5.0 - 2.0}") == EXPLICIT
    assert chosen("ideal", f"b_high={1.1 * STIFF_RATE * 5.0}") == IMPLICIT
    assert resolve_integrator("runge_kutta3", None) == "runge_kutta3"


@pytest.mark.parametrize("strategy", ["bang-bang", "locked"])
def test_stiff_run_with_default_settings_matches_the_exact_solution(strategy):
    """b_high = 1e6 (decay rate 2e5 /s) with everything else default.

    Tolerance: Radau IIA (3rd order) controls an embedded error estimate
    that is less conservative than RK5's, so its global error is not ten
    local tolerances but more: measured 1.8e-10 rad (locked) and 7.9e-6 rad
    (bang-bang, whose crossing at 1.39 s it places 1e-6 s early). 1e-4 rad
    (0.006 deg, below any metric's resolution) bounds both with margin, and
    still fails if the implicit run were wrong by a visible amount. wl is
    not compared inside the 5 us boundary layers, where a 1e-6 s shift in
    the switching time is a large velocity difference.
    """
    scenario = make_scenario("ideal", overrides=["b_high=1e6", "duration=1.6"])
    run = simulate(scenario, strategy)
    assert run.status == "ok", run.error
    assert run.stats["integrator"] == IMPLICIT
    exact = solve_scenario(scenario, strategy)
    trace = run.trace
    ends = trace.kind == STEP_END
    assert np.max(np.abs(trace["e"][ends] - exact.e(trace.time[ends]))) < 1e-4
    assert abs(run.metrics["energy_balance_error_j"]) < balance_bound(run)


def test_energy_counters_are_reported_in_joules_whatever_their_unit():
    scenario = make_scenario("ideal", overrides=["duration=3"])
    run = simulate(scenario, "passive")
    plant = run.built.plant
    assert plant.energy_unit == pytest.approx(0.5 * 80.0 * math.radians(120.0) ** 2)
    exact = solve_scenario(scenario, "passive")
    t_end = float(run.trace.time[-1])
    assert run.metrics["damper_energy_j"] == pytest.approx(exact.dissipated(0.0, t_end), rel=1e-5)


# ---------------------------------------------------------------- budgets


def test_a_stalled_run_stops_at_its_wall_clock_budget():
    # A 1 us step cap makes 20 s of simulation take 2e7 steps: a stall.
    scenario = make_scenario(
        "ideal", overrides=["max_step=1e-6", "wall_time_limit=1", "max_steps=100000000"]
    )  # past the trace cap
    run = simulate(scenario, "bang-bang")
    assert run.status == "error"
    assert run.error.startswith("wall-clock budget of 1 s spent at t = ")
    assert run.stats["simulated_s"] < scenario.simulation.duration
    # the watchdog checks after every step; one step of this run is microseconds
    assert run.stats["sim_wall_s"] < 1.5
    assert run.trace.time[-1] == pytest.approx(run.stats["simulated_s"])


def test_cli_reports_a_spent_budget_with_exit_3():
    proc = run_cli(
        "run",
        "--json",
        "--set",
        "max_step=1e-6",
        "--set",
        "wall_time_limit=0.5",
        "--set",
        "max_steps=100000000",
    )
    assert proc.returncode == 3, proc.stderr
    out = json.loads(proc.stdout)
    assert out["status"] == "error" and "wall-clock budget of 0.5 s" in out["error"]
    assert "Traceback" not in proc.stderr


def test_wall_time_limit_zero_means_no_limit():
    scenario = make_scenario("ideal", overrides=["wall_time_limit=0", "duration=1.5"])
    run = simulate(scenario, "bang-bang")
    assert run.status == "ok"


def test_zeno_prone_configuration_ends_within_its_budget():
    """The issue's Zeno-prone case: a hold window of 1 us (the damper
    switches on and off at once at every crossing) and the fluid's highest
    yield stress, with the crossing hysteresis at its smallest. The model
    does not chatter (the hysteresis re-arms a crossing only after |e|
    grows, and the stick mode holds instead of bouncing), so the run must
    finish; the budget guarantees it ends either way."""
    budget = 30.0
    scenario = make_scenario(
        "mr",
        overrides=[
            "hold_window=1e-6",
            "yield_stress_on=60000",
            "crossing_hysteresis_deg=1e-9",
            "duration=6",
            f"wall_time_limit={budget}",
        ],
    )
    run = simulate(scenario, "bang-bang")
    assert run.stats["sim_wall_s"] < budget + 1.0
    if run.status == "ok":
        assert run.stats["simulated_s"] == 6.0
        assert abs(run.metrics["energy_balance_error_j"]) < balance_bound(run)
    else:
        assert "Zeno" in run.error or "wall-clock budget" in run.error


def test_a_run_stopped_before_the_move_reports_no_settling():
    scenario = make_scenario(
        "ideal", overrides=["max_step=1e-6", "wall_time_limit=0.3", "max_steps=100000000"]
    )
    run = simulate(scenario, "bang-bang")
    assert run.status == "error" and run.stats["simulated_s"] < scenario.move.move_start
    assert run.metrics["ringing_time_s"] is None
    assert run.metrics["settling_time_s"] is None
