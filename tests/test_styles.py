"""One style per strategy in every figure; log panels, zero labels, overlaps."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from seacd_drake.controllers import STRATEGIES
from seacd_drake.report import bench_plots
from seacd_drake.report.plots import same_as
from seacd_drake.report.styles import STRATEGY_STYLES, strategy_style, styles_for


def test_every_registered_strategy_has_its_own_colour_line_and_marker():
    assert set(STRATEGIES) <= set(STRATEGY_STYLES)
    styles = [STRATEGY_STYLES[n] for n in STRATEGIES]
    for field in ("color", "linestyle", "marker"):
        values = [str(getattr(s, field)) for s in styles]
        assert len(set(values)) == len(values), field


def test_unknown_names_get_a_style_fixed_by_the_name_across_processes():
    here = strategy_style("my-plugin")
    code = "from seacd_drake.report.styles import strategy_style as s; print(repr(s('my-plugin')))"
    other = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        env={"PYTHONHASHSEED": "123"},
    ).stdout.strip()
    assert other == repr(here)
    assert strategy_style("bang-bang [seed=3]") == STRATEGY_STYLES["bang-bang"]


def test_repeats_of_a_strategy_keep_its_line_and_marker_in_distinct_shades():
    styles = styles_for(["passive", "bang-bang", "bang-bang", "bang-bang"])
    assert styles[0] == STRATEGY_STYLES["passive"]
    assert len({s.color for s in styles[1:]}) == 3
    assert {(str(s.linestyle), s.marker) for s in styles[1:]} == {
        (str(STRATEGY_STYLES["bang-bang"].linestyle), "^")
    }


def test_identical_curves_are_named_in_the_legend():
    a = np.linspace(0.0, 1.0, 50)
    assert same_as([a, a.copy(), a + 1e-3], ["passive", "bang-bang", "mpc"]) == [
        None,
        "passive",
        None,
    ]


@pytest.fixture
def figures(monkeypatch):
    """The figures the bench plots would write, kept open for inspection."""
    kept = []
    monkeypatch.setattr(bench_plots, "save_figure", lambda fig, path: kept.append(fig))
    return kept


def test_a_dwarfing_strategy_puts_the_panel_on_a_log_axis_and_zeros_are_written(figures):
    rows = [
        {
            "strategy": "passive",
            "ise_deg2s": 14000.0,
            "max_overshoot_deg": 100.0,
            "ringing_time_s": 0.0,
        },
        {"strategy": "mpc", "ise_deg2s": 100.0, "max_overshoot_deg": 50.0, "ringing_time_s": 1.0},
    ]
    bench_plots.plot_metric_bars(rows, "unused.png")
    (fig,) = figures
    overshoot, ringing, ise = fig.axes
    assert ise.get_yscale() == "log" and "log" in ise.get_ylabel()
    assert overshoot.get_yscale() == "linear"  # a ratio of 2 stays linear
    assert ringing.get_yscale() == "linear"  # one value only: nothing to span
    texts = [t.get_text() for t in ise.texts]
    assert texts == ["1.4e+04", "100"]
    rows[1]["ise_deg2s"] = 0.0
    rows.append({"strategy": "locked", "ise_deg2s": 200.0})
    bench_plots.plot_metric_bars(rows, "unused.png")
    ise = figures[1].axes[2]
    assert ise.get_yscale() == "log"
    assert [t.get_text() for t in ise.texts] == ["1.4e+04", "0", "200"]


def test_box_plots_go_log_and_count_zero_runs(figures):
    rows = [
        {"strategy": "passive", "ise_deg2s": v, "damping_effort_s": 0.0}
        for v in (13000.0, 14000.0, 15000.0)
    ] + [
        {"strategy": "mpc", "ise_deg2s": v, "damping_effort_s": e}
        for v, e in ((100.0, 1.0), (120.0, 1.2), (0.0, 0.01))
    ]
    bench_plots.plot_distributions(
        rows, "unused.png", metrics=[("ise_deg2s", "ISE"), ("damping_effort_s", "E")]
    )
    ise, effort = figures[0].axes
    assert ise.get_yscale() == "log"
    ticks = [t.get_text() for t in ise.get_xticklabels()]
    assert ticks == ["passive", "mpc\n(0: 1)"]
    assert effort.get_yscale() == "log"  # 1.2 / 0.01 > 30
    assert [t.get_text() for t in effort.texts] == ["all 0"]  # passive


def test_trade_off_keeps_each_strategy_marker_in_every_panel(figures):
    def rows(order):
        return [
            {"strategy": n, "damping_effort_s": 1.0 + i, "ise_deg2s": 10.0 + i}
            for i, n in enumerate(order)
        ]

    bench_plots.plot_tradeoff(
        {"ideal": rows(["passive", "mpc"]), "mr": rows(["locked", "bang-bang", "mpc"])},
        "unused.png",
    )
    markers = {}
    for ax in figures[0].axes:
        for line in ax.get_lines():
            markers.setdefault(line.get_label(), set()).add((line.get_marker(), line.get_color()))
    assert markers["mpc"] == {("*", STRATEGY_STYLES["mpc"].color)}
