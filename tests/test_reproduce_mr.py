"""``seacd reproduce mr`` and the stick-interval bookkeeping behind it."""

from __future__ import annotations

import numpy as np
import pytest

from seacd_drake.metrics.trace import DenseTrace, stick_intervals
from seacd_drake.scenarios import make_scenario
from seacd_drake.simulation.experiment import simulate
from seacd_drake.studies.reproduce import STUDIES


@pytest.mark.parametrize("strategy", ["trajectory-aware", "bang-bang", "locked"])
def test_stick_time_and_mode_switches_are_counted_from_the_move_start(strategy):
    """Control 2 locks the arm 10 ms before the move (field on at rest):
    that stick is before the move start and counts in neither metric."""
    scenario = make_scenario("mr", overrides=["duration=5"])
    run = simulate(scenario, strategy)
    t_move = scenario.move.move_start
    intervals = stick_intervals(run.trace)
    end = DenseTrace(run.trace).t_end
    stuck = sum(max(0.0, b - max(a, t_move)) for a, b in intervals)
    edges = [t for a, b in intervals for t in (a, b) if t_move <= t < end]
    assert run.metrics["stick_time_s"] == pytest.approx(stuck, abs=1e-12)
    assert run.metrics["mode_switches"] == len(edges)
    if strategy == "trajectory-aware":
        lead = scenario.control.pre_step_lead
        assert intervals[0][0] == pytest.approx(t_move - lead, abs=1e-12)
        assert intervals[0][1] == pytest.approx(t_move, abs=1e-12)  # the motor jumps away
    # the arm is locked exactly inside every interval
    for a, b in intervals:
        inside = (run.trace.time > a) & (run.trace.time < b)
        if inside.any():
            assert np.ptp(run.trace.columns["e"][inside]) == 0.0


def test_reproduce_mr_writes_the_chapter5_figures_and_tables(tmp_path):
    text = STUDIES["mr"](tmp_path, ["duration=4"])
    for name in (
        "table.md",
        "table.csv",
        "stick_intervals.md",
        "mr_0kPa.png",
        "mr_5kPa.png",
        "mr_10kPa.png",
        "responses_control1.png",
        "responses_control2.png",
    ):
        assert (tmp_path / name).stat().st_size > 0, name
    lines = (tmp_path / "table.csv").read_text().strip().splitlines()
    assert len(lines) == 1 + 7  # field off, then 3 strategies x 2 yield stresses
    assert "stick_time_s" in lines[0] and "mode_switches" in lines[0]
    assert "control 1, 10 kPa" in text
    # the thesis' observation: at 10 kPa control 1 locks the arm after the
    # first crossing, for a while, and it moves again
    row = next(
        line
        for line in (tmp_path / "stick_intervals.md").read_text().splitlines()
        if line.startswith("| control 1, 10 kPa")
    )
    first = row.split("|")[4].split(",")[0].strip()
    a, b = (float(v) for v in first.split("–"))
    assert b - a > 0.1 and b < 3.0
