"""Figures (matplotlib, Agg backend: no display needed). Angles in degrees.

Each function takes finished runs and a file name; none simulates.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from seacd_drake.metrics.trace import resample, stick_intervals  # noqa: E402
from seacd_drake.report.styles import styles_for  # noqa: E402


def save_figure(fig, path: str | Path, dpi: int = 120) -> Path:
    """Lay out, write (making the folder) and close a figure; its path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def _curves(run, period: float = 1e-3) -> dict[str, np.ndarray]:
    names = ["thl", "thm", "e", "command"]
    if "slipping" in run.trace.columns:
        names.append("slipping")
    return resample(run.trace, names, period)


def _shade_stick(ax, trace, t_max: float | None = None) -> None:
    """Shade the intervals where the damper sticks (exact, from the per-step mode)."""
    for i, (a, b) in enumerate(stick_intervals(trace)):
        if t_max is not None:
            if a >= t_max:
                break
            b = min(b, t_max)
        ax.axvspan(
            a, b, color="tab:green", alpha=0.15, lw=0, label="damper stuck" if i == 0 else None
        )


def run_label(run) -> str:
    """A run's legend text: its label, else its strategy."""
    return getattr(run, "label", None) or run.strategy


def _strategy(run) -> str:
    return str(getattr(run, "strategy", None) or run_label(run))


def same_as(
    curves: Sequence[np.ndarray], names: Sequence[str], atol: float = 1e-6
) -> list[str | None]:
    """For each curve, the name of an earlier curve it equals (within
    ``atol``), else None: what a legend says when one line hides another."""
    out: list[str | None] = []
    for i, c in enumerate(curves):
        match = next(
            (
                names[j]
                for j in range(i)
                if curves[j].shape == c.shape and np.allclose(curves[j], c, rtol=0.0, atol=atol)
            ),
            None,
        )
        out.append(match)
    return out


def plot_response(
    runs: Sequence, path: str | Path, title: str = "", t_max: float | None = None
) -> Path:
    """The thesis' two figures: arm and motor position, and arm-motor error.
    Each strategy in its style (report.styles); a curve identical to an
    earlier one says so in the legend ("= passive")."""
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    styles = styles_for([_strategy(r) for r in runs])
    curves, names, times = [], [], []
    for run in runs:
        c = _curves(run)
        keep = c["t"] <= (t_max if t_max is not None else c["t"][-1])
        times.append(c["t"][keep])
        curves.append(
            (np.degrees(c["thm"][keep]), np.degrees(c["thl"][keep]), np.degrees(c["e"][keep]))
        )
        names.append(run_label(run))
    twins = same_as(
        [np.concatenate([t, e]) for t, (_, _, e) in zip(times, curves, strict=True)],
        names,
        atol=1e-4,
    )
    for i, (run, style) in enumerate(zip(runs, styles, strict=True)):
        t, (thm, thl, e) = times[i], curves[i]
        if i == 0:
            ax1.plot(t, thm, "k--", lw=1.0, label="motor", zorder=1.5)
            if len(runs) == 1:
                _shade_stick(ax1, run.trace, t[-1])
        name = names[i] + (f" (= {twins[i]}, drawn over it)" if twins[i] else "")
        ax1.plot(t, thl, **style.line(), label=f"arm, {name}")
        ax2.plot(t, e, **style.line(), label=name)
    ax1.set_ylabel("position (deg)")
    ax1.legend(fontsize=8, loc="lower right")
    ax1.grid(alpha=0.3)
    ax2.axhline(0, color="k", lw=0.6)
    ax2.set_ylabel("arm - motor error (deg)")
    ax2.set_xlabel("time (s)")
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=8, loc="upper right")
    if title:
        ax1.set_title(title)
    return save_figure(fig, path)


def plot_pairs(
    pairs: Sequence[tuple[str, Sequence]], path: str | Path, t_max: float | None = None
) -> Path:
    """One error panel per case, overlaying its runs (e.g. control 1 vs 2)."""
    n = len(pairs)
    cols = 2 if n > 1 else 1
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.5 * cols, 2.8 * rows), squeeze=False)
    for ax, (title, runs) in zip(axes.ravel(), pairs, strict=False):
        for run, style in zip(runs, styles_for([_strategy(r) for r in runs]), strict=True):
            c = _curves(run)
            keep = c["t"] <= (t_max if t_max is not None else c["t"][-1])
            ax.plot(c["t"][keep], np.degrees(c["e"][keep]), **style.line(), label=run_label(run))
        ax.axhline(0, color="k", lw=0.6)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("error (deg)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    return save_figure(fig, path)
