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
        ax.axvspan(a, b, color="tab:green", alpha=0.15, lw=0,
                   label="damper stuck" if i == 0 else None)


def run_label(run) -> str:
    """A run's legend text: its label, else its strategy."""
    return getattr(run, "label", None) or run.strategy


def plot_response(runs: Sequence, path: str | Path, title: str = "",
                  t_max: float | None = None) -> Path:
    """The thesis' two figures: arm and motor position, and arm-motor error."""
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    motor_drawn = False
    for run in runs:
        c = _curves(run)
        keep = c["t"] <= (t_max if t_max is not None else c["t"][-1])
        t = c["t"][keep]
        if not motor_drawn:
            ax1.plot(t, np.degrees(c["thm"][keep]), "k--", lw=1.2, label="motor")
            motor_drawn = True
            if len(runs) == 1:
                _shade_stick(ax1, run.trace, t[-1])
        ax1.plot(t, np.degrees(c["thl"][keep]), lw=1.3, label=f"arm, {run_label(run)}")
        ax2.plot(t, np.degrees(c["e"][keep]), lw=1.3, label=run_label(run))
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


def plot_pairs(pairs: Sequence[tuple[str, Sequence]], path: str | Path,
               t_max: float | None = None) -> Path:
    """One error panel per case, overlaying its runs (e.g. control 1 vs 2)."""
    n = len(pairs)
    cols = 2 if n > 1 else 1
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.5 * cols, 2.8 * rows), squeeze=False)
    for ax, (title, runs) in zip(axes.ravel(), pairs, strict=False):
        for run in runs:
            c = _curves(run)
            keep = c["t"] <= (t_max if t_max is not None else c["t"][-1])
            ax.plot(c["t"][keep], np.degrees(c["e"][keep]), lw=1.2, label=run_label(run))
        ax.axhline(0, color="k", lw=0.6)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("error (deg)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    return save_figure(fig, path)
