"""Figures from result rows (no traces): the benchmark's bars and its
precision/compliance plane, and the sweeps' distributions.

Rows are the dicts of ``results.csv`` / a sweep file: ``strategy`` plus
metric keys; a missing metric (``None``: no crossing, still ringing at the
end) is drawn as an empty slot marked "n/a", never as zero.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from seacd_drake.report.labels import columns, label  # noqa: E402
from seacd_drake.report.plots import save_figure  # noqa: E402

#: (key, axis label) of the bar panels
BAR_METRICS = columns(["max_overshoot_deg", "ringing_time_s", "ise_deg2s"])


def _number(value) -> float | None:
    if value is None or value == "":
        return None
    try:
        x = float(value)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def _color_of(name: str, i: int, order: Sequence[str] | None) -> str:
    """One color per strategy, the same in every figure when ``order`` (the
    registry's order) is given; else by position."""
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    base = name.split(" [")[0]
    if order and base in order:
        i = list(order).index(base)
    return colors[i % len(colors)]


def plot_metric_bars(rows: Sequence[Mapping], path: str | Path, title: str = "",
                     metrics: Sequence[tuple[str, str]] = BAR_METRICS,
                     order: Sequence[str] | None = None) -> Path:
    """One panel per metric, one bar per strategy (row)."""
    names = [str(r["strategy"]) for r in rows]
    fig, axes = plt.subplots(1, len(metrics), figsize=(4.2 * len(metrics), 3.8),
                             squeeze=False)
    x = np.arange(len(rows))
    for ax, (key, axis_label) in zip(axes.ravel(), metrics, strict=True):
        values = [_number(r.get(key)) for r in rows]
        heights = [v if v is not None else 0.0 for v in values]
        bars = ax.bar(x, heights, color=[_color_of(n, i, order) for i, n in enumerate(names)])
        top = max([v for v in values if v is not None], default=1.0) or 1.0
        for bar, v in zip(bars, values, strict=True):
            text = "n/a" if v is None else f"{v:.3g}"
            ax.text(bar.get_x() + bar.get_width() / 2, (v or 0.0) + 0.01 * top, text,
                    ha="center", va="bottom", fontsize=7)
        ax.set_xticks(x, names, rotation=35, ha="right", fontsize=8)
        ax.set_ylabel(axis_label)
        ax.set_ylim(0, 1.15 * top)
        ax.grid(axis="y", alpha=0.3)
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)


def plot_tradeoff(rows_by_scenario: Mapping[str, Sequence[Mapping]], path: str | Path,
                  optimum: Mapping[str, Sequence[tuple[float, float]]] | None = None,
                  order: Sequence[str] | None = None) -> Path:
    """Each strategy as a point (damping effort, ISE), one panel per scenario:
    the precision/compliance trade-off (down-left is better). ``optimum``
    adds a curve of (effort, ISE) points for a scenario."""
    kinds = list(rows_by_scenario)
    n = max(len(kinds), 1)
    cols = min(n, 2)
    nrows = math.ceil(n / cols)
    fig, axes = plt.subplots(nrows, cols, figsize=(5.6 * cols, 4.2 * nrows), squeeze=False)
    markers = "osD^vP*Xh<>"
    for ax, kind in zip(axes.ravel(), kinds, strict=False):
        for i, row in enumerate(rows_by_scenario[kind]):
            effort, ise = _number(row.get("damping_effort_s")), _number(row.get("ise_deg2s"))
            if effort is None or ise is None:
                continue
            name = str(row["strategy"])
            ax.plot(effort, ise, markers[i % len(markers)], color=_color_of(name, i, order),
                    ms=8, label=name)
        curve = sorted((optimum or {}).get(kind, []))
        if curve:
            ax.plot(*zip(*curve, strict=True), "k--", lw=1.2, marker=".",
                    label="offline optimum")
        ax.set_title(kind)
        ax.set_xlabel(label("damping_effort_s"))
        ax.set_ylabel(label("ise_deg2s"))
        ax.set_yscale("log")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    for ax in axes.ravel()[len(kinds):]:
        ax.set_visible(False)
    fig.suptitle("Precision (ISE of the arm-motor error) against compliance "
                 "(damping effort: s of full damping)")
    return save_figure(fig, path)


#: (key, axis label) of the distribution panels
DISTRIBUTION_METRICS = [*BAR_METRICS, *columns(["damping_effort_s"])]


def plot_distributions(rows: Sequence[Mapping], path: str | Path,
                       metrics: Sequence[tuple[str, str]] = DISTRIBUTION_METRICS,
                       title: str = "", order: Sequence[str] | None = None) -> Path:
    """Box plots of each metric per strategy over many runs (e.g. a
    Monte Carlo sweep), strategies in ``order`` (else as they come); runs
    where a metric is missing are counted in the tick label (``n/a k``)."""
    rows = [r for r in rows if r.get("status", "ok") != "skipped"]
    present = list(dict.fromkeys(str(r["strategy"]) for r in rows))
    strategies = [s for s in (order or []) if s in present] + \
        [s for s in present if s not in (order or [])]
    fig, axes = plt.subplots(1, len(metrics), figsize=(4.4 * len(metrics), 4.0),
                             squeeze=False)
    for ax, (key, axis_label) in zip(axes.ravel(), metrics, strict=True):
        data, ticks = [], []
        for name in strategies:
            values = [_number(r.get(key)) for r in rows if str(r["strategy"]) == name
                      and r.get("status", "ok") == "ok"]
            present = [v for v in values if v is not None]
            data.append(present or [np.nan])
            missing = len(values) - len(present)
            ticks.append(f"{name}\n(n/a {missing})" if missing else name)
        ax.boxplot(data, showfliers=True)
        ax.set_xticks(range(1, len(strategies) + 1), ticks, rotation=30, ha="right",
                      fontsize=8)
        ax.set_ylabel(axis_label)
        ax.grid(axis="y", alpha=0.3)
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)
