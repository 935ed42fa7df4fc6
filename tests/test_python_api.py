"""The Drake-native Python API: build, simulate, convert and linearize a
whole diagram, checked against independent truth (the closed-form solution
of the linear passive SEA, the analytic A matrix)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

import seacd_drake as s
from seacd_drake.analysis.closed_form import solve_scenario
from seacd_drake.analysis.linearization import linearize_diagram

#: the pairs whose every system converts to AutoDiffXd and Expression
CONVERTIBLE = {(kind, strategy) for kind in ("ideal", "mr") for strategy in ("passive", "locked")}
SCENARIOS = ("ideal", "mr", "impact", "testbed")
STRATEGIES = ("passive", "locked", "bang-bang", "trajectory-aware", "clipped-lqr", "mpc")


def test_the_documented_snippet_runs_and_matches_the_closed_form():
    sc = s.make_scenario("ideal")
    built = s.build(sc, "passive")
    sim = s.make_simulator(built, sc)
    sim.AdvanceTo(2.0)
    e = built.plant.get_arm_motor_error_output_port().Eval(
        built.plant.GetMyContextFromRoot(sim.get_context())
    )[0]
    exact = float(solve_scenario(sc, "passive").e(np.array([2.0]))[0])
    assert abs(e - exact) < 10 * sc.simulation.accuracy
    assert abs(e) > math.radians(1)  # the arm still swings at 2 s: a real comparison


def test_top_level_names_resolve_and_dir_lists_them():
    for name in s.__all__:
        assert getattr(s, name) is not None
    assert {"make_scenario", "build", "make_simulator", "simulate", "STRATEGIES"} <= set(dir(s))
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        _ = s.nope


def test_a_plain_simulator_needs_the_accuracy_that_make_simulator_sets():
    """Witness isolation reads the root context's accuracy: Drake says so."""
    sc = s.make_scenario("ideal")
    with pytest.raises(RuntimeError, match="accuracy is not set in the context"):
        Simulator(s.build(sc, "bang-bang").diagram).AdvanceTo(3.0)
    sim = Simulator(s.build(sc, "bang-bang").diagram)
    sim.get_mutable_context().SetAccuracy(sc.simulation.accuracy)
    sim.AdvanceTo(3.0)


@pytest.mark.parametrize("kind", SCENARIOS)
@pytest.mark.parametrize("strategy", STRATEGIES)
def test_scalar_conversion_of_the_built_diagram(kind, strategy):
    """Convertible: the constant strategies on the prescribed-motion scenarios.
    Not: every strategy with Python state (crossing detectors, solvers,
    schedules) and every diagram with a test-bed or contact system."""
    sc = s.make_scenario(kind)
    try:
        built = s.build(sc, strategy)
    except ValueError:
        pytest.skip(f"{kind} does not offer {strategy}")
    if (kind, strategy) in CONVERTIBLE:
        assert (
            built.diagram.ToAutoDiffXd().num_continuous_states()
            == built.diagram.num_continuous_states()
        )
        assert built.diagram.ToSymbolic() is not None
    else:
        with pytest.raises(RuntimeError, match="does not support scalar conversion"):
            built.diagram.ToAutoDiffXd()


@pytest.mark.parametrize("strategy", ["passive", "locked"])
def test_linearize_the_whole_diagram_gives_the_analytic_spring_damper(strategy):
    sc = s.make_scenario("ideal")
    built = s.build(sc, strategy)
    sim = s.make_simulator(built, sc)
    sim.AdvanceTo(sc.move.move_start + 0.5)  # the motor holds: an equilibrium family
    A = linearize_diagram(built.diagram, sim.get_context())
    n = built.diagram.num_continuous_states()
    assert A.shape == (n, n)
    # the plant is the diagram's first system: its [e, wl] lead the state
    assert built.diagram.GetSystems()[0] is built.plant
    b = sc.damper.b0 + (sc.damper.b_high if strategy == "locked" else 0.0)
    block = A[:2, :2]
    np.testing.assert_allclose(block, [[0.0, 1.0], [-sc.k / sc.Jl, -b / sc.Jl]], atol=1e-12)
