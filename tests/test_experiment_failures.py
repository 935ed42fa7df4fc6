"""A simulation that Drake aborts with SystemExit still returns what it recorded."""

from __future__ import annotations

from seacd_drake.scenarios import make_scenario
from seacd_drake.simulation.experiment import simulate


def test_system_exit_inside_the_simulation_becomes_an_error_status(monkeypatch):
    scenario = make_scenario("ideal", overrides=["duration=3"])
    from pydrake.systems.analysis import Simulator

    real_advance = Simulator.AdvanceTo

    def failing_advance(self, t):
        real_advance(self, 1.5)  # record part of the run, then fail like pydrake does
        raise SystemExit("Failure at systems/analysis/integrator_base.cc: condition 't0 < ti'")

    monkeypatch.setattr(Simulator, "AdvanceTo", failing_advance)
    run = simulate(scenario, "passive")
    assert run.status == "error"
    assert "Drake stopped the simulation" in run.error
    assert run.trace.time.size > 2 and run.trace.time[-1] >= 1.5
