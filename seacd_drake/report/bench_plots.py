"""Figures from result rows (no traces): the benchmark's bars and its
precision/compliance plane, and the sweeps' distributions.

Rows are the dicts of ``results.csv`` / a sweep file: ``strategy`` plus
metric keys; a missing metric (``None``: no crossing, still ringing at the
end) is drawn as an empty slot marked "n/a", never as zero. Strategies keep
their style (report.styles) and metrics their label (report.labels) in every
figure. A panel whose values span more than :data:`LOG_SPAN` switches to a
log axis, so one strategy cannot flatten the rest; a zero there (which a log
axis cannot draw) is written "0" at the bottom of the panel.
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
from seacd_drake.report.styles import styles_for  # noqa: E402

#: (key, axis label) of the bar panels
BAR_METRICS = columns(["max_overshoot_deg", "ringing_time_s", "ise_deg2s"])
#: largest / smallest positive value above which a panel is drawn on a log axis
LOG_SPAN = 30.0


def _number(value) -> float | None:
    if value is None or value == "":
        return None
    try:
        x = float(value)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def wants_log(values: Sequence[float | None], span: float = LOG_SPAN) -> bool:
    """Whether a panel of ``values`` needs a log axis: all present values
    non-negative and the positive ones spanning more than ``span``."""
    present = [v for v in values if v is not None]
    positive = [v for v in present if v > 0]
    if not positive or any(v < 0 for v in present):
        return False
    return max(positive) / min(positive) > span


def plot_metric_bars(
    rows: Sequence[Mapping],
    path: str | Path,
    title: str = "",
    metrics: Sequence[tuple[str, str]] = BAR_METRICS,
    order: Sequence[str] | None = None,
) -> Path:
    """One panel per metric, one bar per strategy (row); a panel spanning
    more than :data:`LOG_SPAN` is on a log axis, its zero bars written "0"."""
    names = [str(r["strategy"]) for r in rows]
    styles = styles_for(names)
    fig, axes = plt.subplots(1, len(metrics), figsize=(4.2 * len(metrics), 3.8), squeeze=False)
    x = np.arange(len(rows))
    for ax, (key, axis_label) in zip(axes.ravel(), metrics, strict=True):
        values = [_number(r.get(key)) for r in rows]
        log = wants_log(values)
        positive = [v for v in values if v is not None and v > 0]
        top = max([v for v in values if v is not None], default=1.0) or 1.0
        floor = min(positive, default=1.0) / 3.0 if log else 0.0
        heights = [v if v is not None and (v > 0 or not log) else 0.0 for v in values]
        bars = ax.bar(x, heights, color=[st.color for st in styles], edgecolor="k", linewidth=0.4)
        for bar, v in zip(bars, values, strict=True):
            if v is None:
                text, y = "n/a", floor if log else 0.0
            elif log and v <= 0:
                text, y = "0", floor
            else:
                text, y = f"{v:.3g}", v * (1.05 if log else 1.0) + (0 if log else 0.01 * top)
            ax.text(
                bar.get_x() + bar.get_width() / 2, y, text, ha="center", va="bottom", fontsize=7
            )
        ax.set_xticks(x, names, rotation=35, ha="right", fontsize=8)
        if log:
            ax.set_yscale("log")
            ax.set_ylim(floor, top * 3.0)
            ax.set_ylabel(f"{axis_label}, log scale")
        else:
            ax.set_ylim(0, 1.15 * top)
            ax.set_ylabel(axis_label)
        ax.grid(axis="y", alpha=0.3, which="both" if log else "major")
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)


def plot_tradeoff(
    rows_by_scenario: Mapping[str, Sequence[Mapping]],
    path: str | Path,
    optimum: Mapping[str, Sequence[tuple[float, float]]] | None = None,
    order: Sequence[str] | None = None,
) -> Path:
    """Each strategy as a point (damping effort, ISE), one panel per scenario:
    the precision/compliance trade-off (down-left is better). Every strategy
    keeps its colour and marker in every panel. ``optimum`` adds a curve of
    (effort, ISE) points for a scenario."""
    kinds = list(rows_by_scenario)
    n = max(len(kinds), 1)
    cols = min(n, 2)
    nrows = math.ceil(n / cols)
    fig, axes = plt.subplots(nrows, cols, figsize=(5.6 * cols, 4.2 * nrows), squeeze=False)
    for ax, kind in zip(axes.ravel(), kinds, strict=False):
        rows = rows_by_scenario[kind]
        names = [str(r["strategy"]) for r in rows]
        zeros = []
        for row, name, style in zip(rows, names, styles_for(names), strict=True):
            effort, ise = _number(row.get("damping_effort_s")), _number(row.get("ise_deg2s"))
            if effort is None or ise is None:
                continue
            if ise <= 0:
                zeros.append(name)
                continue
            ax.plot(
                effort,
                ise,
                linestyle="none",
                marker=style.marker,
                color=style.color,
                ms=9 if style.marker == "*" else 7,
                mec="k",
                mew=0.5,
                zorder=style.zorder,
                label=name,
            )
        curve = sorted((optimum or {}).get(kind, []))
        if curve:
            ax.plot(*zip(*curve, strict=True), "k--", lw=1.2, marker=".", label="offline optimum")
        if zeros:
            ax.annotate(
                "ISE 0: " + ", ".join(zeros), (0.02, 0.02), xycoords="axes fraction", fontsize=7
            )
        ax.set_title(kind)
        ax.set_xlabel(label("damping_effort_s"))
        ax.set_ylabel(f"{label('ise_deg2s')}, log scale")
        ax.set_yscale("log")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    for ax in axes.ravel()[len(kinds) :]:
        ax.set_visible(False)
    fig.suptitle(
        "Precision (ISE of the arm-motor error) against compliance "
        "(damping effort: s of full damping)"
    )
    return save_figure(fig, path)


#: (key, axis label) of the distribution panels
DISTRIBUTION_METRICS = [*BAR_METRICS, *columns(["damping_effort_s"])]


def plot_distributions(
    rows: Sequence[Mapping],
    path: str | Path,
    metrics: Sequence[tuple[str, str]] = DISTRIBUTION_METRICS,
    title: str = "",
    order: Sequence[str] | None = None,
) -> Path:
    """Box plots of each metric per strategy over many runs (e.g. a
    Monte Carlo sweep), strategies in ``order`` (else as they come), boxes in
    their strategy's colour. Each metric has its own panel and scale; a panel
    spanning more than :data:`LOG_SPAN` is on a log axis, where runs at 0
    are counted in the tick label (``0: k``) and an all-zero strategy is
    written "all 0". Runs where a metric is missing are counted too
    (``n/a k``)."""
    rows = [r for r in rows if r.get("status", "ok") != "skipped"]
    present = list(dict.fromkeys(str(r["strategy"]) for r in rows))
    strategies = [s for s in (order or []) if s in present] + [
        s for s in present if s not in (order or [])
    ]
    styles = styles_for(strategies)
    fig, axes = plt.subplots(1, len(metrics), figsize=(4.4 * len(metrics), 4.0), squeeze=False)
    for ax, (key, axis_label) in zip(axes.ravel(), metrics, strict=True):
        per_strategy = []
        for name in strategies:
            values = [
                _number(r.get(key))
                for r in rows
                if str(r["strategy"]) == name and r.get("status", "ok") == "ok"
            ]
            per_strategy.append(values)
        log = wants_log([v for values in per_strategy for v in values])
        data, ticks, all_zero = [], [], []
        for name, values in zip(strategies, per_strategy, strict=True):
            kept = [v for v in values if v is not None]
            missing = len(values) - len(kept)
            zeros = sum(1 for v in kept if v <= 0) if log else 0
            if log:
                kept = [v for v in kept if v > 0]
            data.append(kept or [np.nan])
            all_zero.append(log and not kept and zeros > 0)
            notes = ([f"n/a {missing}"] if missing else []) + (
                [f"0: {zeros}"] if zeros and kept else []
            )
            ticks.append(f"{name}\n({', '.join(notes)})" if notes else name)
        box = ax.boxplot(data, showfliers=True, patch_artist=True, medianprops={"color": "k"})
        for patch, style in zip(box["boxes"], styles, strict=True):
            patch.set_facecolor(style.color)
            patch.set_alpha(0.75)
        ax.set_xticks(range(1, len(strategies) + 1), ticks, rotation=30, ha="right", fontsize=8)
        if log:
            ax.set_yscale("log")
            ax.set_ylabel(f"{axis_label}, log scale")
            for i, flag in enumerate(all_zero):
                if flag:
                    ax.annotate(
                        "all 0",
                        (i + 1, 0.03),
                        xycoords=("data", "axes fraction"),
                        ha="center",
                        fontsize=8,
                    )
        else:
            ax.set_ylabel(axis_label)
        ax.grid(axis="y", alpha=0.3, which="both" if log else "major")
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)
