"""Memory caps of one run: refused before it starts where the fields alone
imply too much, stopped with status error where the step count grows past
``max_steps`` (the trace holds two samples a step)."""

from __future__ import annotations

import pytest

from seacd_drake.scenarios import ConfigError, make_scenario
from seacd_drake.simulation.experiment import simulate
from seacd_drake.systems.recording import STEP_END


def test_a_tiny_sample_period_is_refused_before_anything_runs():
    with pytest.raises(
        ConfigError,
        match=r"duration / sample_period = 20 / 1e-09 = 2e\+10 "
        r"samples is over max_samples",
    ):
        make_scenario("ideal", overrides=["sample_period=1e-9"])


def test_a_long_run_with_a_small_step_is_refused_naming_the_fields():
    with pytest.raises(
        ConfigError,
        match=r"duration / max_step = 5000 / 0.0001 = 5e\+07 "
        r"steps at the least is over max_steps",
    ):
        make_scenario("ideal", overrides=["duration=5000", "max_step=1e-4", "sample_period=1"])


def test_the_caps_can_be_raised_explicitly():
    sc = make_scenario(
        "ideal", overrides=["sample_period=1e-7", "max_samples=1000000000", "duration=2"]
    )
    sc.simulation.check_resources()  # 2e7 samples: within the raised cap
    assert sc.simulation.max_samples == 10**9


def test_max_steps_stops_a_run_with_status_error_and_a_bounded_trace():
    sc = make_scenario("ideal", overrides=["max_steps=300", "duration=6"])
    run = simulate(sc, "mpc")  # ~1000 steps a second
    assert run.status == "error" and "max_steps = 300" in run.error
    steps = int((run.trace.kind == STEP_END).sum())
    assert 295 <= steps <= 301
    assert run.stats["simulated_s"] < 1.0


def test_a_default_run_is_not_touched_by_the_caps():
    run = simulate(make_scenario("ideal", overrides=["duration=3"]), "bang-bang")
    assert run.status == "ok"
