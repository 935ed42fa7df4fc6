"""A sampled strategy's default run against RK5 at accuracy 1e-11.

Every update period of a sampled strategy ends a step, so ``integrator:
auto`` takes RK3 there; this runs the default and the tight reference and
checks the error on the period grid, the crossings and the metrics
against the run's own 1e-6 accuracy target.
"""

from __future__ import annotations

import numpy as np
import pytest

from seacd_drake.scenarios import make_scenario
from seacd_drake.simulation.experiment import simulate
from seacd_drake.systems.recording import STEP_END


def check_against_tight_reference(
    strategy: str, duration: float, period: float, metrics: tuple[str, ...]
) -> None:
    """The ideal run of ``strategy`` on ``auto`` (RK3, three evaluations a
    step) within 1e-6 of RK5 at accuracy 1e-11: e on the ``period`` grid,
    every crossing time, and ``metrics`` (relative)."""
    short = [f"duration={duration}"]
    run = simulate(make_scenario("ideal", overrides=short), strategy)
    ref = simulate(
        make_scenario("ideal", overrides=[*short, "integrator=runge_kutta5", "accuracy=1e-11"]),
        strategy,
    )
    assert run.stats["integrator"] == "runge_kutta3" and run.status == ref.status == "ok"
    assert run.stats["derivative_evaluations"] < 3.1 * run.stats["integrator_steps"]
    ticks = np.arange(0.0, duration, period)

    def at_ticks(r, column: str) -> np.ndarray:
        ends = r.trace.kind == STEP_END
        return np.interp(ticks, r.trace.time[ends], r.trace[column][ends])

    assert np.max(np.abs(at_ticks(run, "e") - at_ticks(ref, "e"))) < 1e-6
    assert run.trace.crossing_times.size == ref.trace.crossing_times.size > 0
    np.testing.assert_allclose(run.trace.crossing_times, ref.trace.crossing_times, atol=1e-6)
    for key in metrics:
        assert ref.metrics[key] is not None, key
        assert run.metrics[key] == pytest.approx(ref.metrics[key], rel=1e-6), key
