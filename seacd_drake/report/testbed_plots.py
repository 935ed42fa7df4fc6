"""Test-bed figures from the 5 ms encoder samples (thesis chapter 4 style).

The thesis plotted what its encoders logged: arm and motor (gearbox output)
position, and their difference. These figures draw the same from each
run's ``trace.samples``; several runs of one case overlay (its seeds), in
their strategy's style (report.styles), repeats in shades of its colour.
Matplotlib Agg, angles in degrees. Nothing here simulates.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from seacd_drake.report.plots import run_label, save_figure  # noqa: E402
from seacd_drake.report.styles import styles_for  # noqa: E402


def plot_encoder_runs(
    runs: Sequence, path: str | Path, title: str = "", t_max: float | None = None
) -> Path:
    """Arm and motor encoder positions (top) and measured error (bottom)."""
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    styles = styles_for([str(getattr(r, "strategy", None) or run_label(r)) for r in runs])
    for i, (run, style) in enumerate(zip(runs, styles, strict=True)):
        s = run.trace.samples
        keep = s["t"] <= (t_max if t_max is not None else s["t"][-1])
        t = s["t"][keep]
        if i == 0:
            ax1.plot(t, np.degrees(s["reference"][keep]), "k:", lw=1.0, label="command")
        ax1.plot(
            t, np.degrees(s["arm_reading"][keep]), **style.line(), label=f"arm, {run_label(run)}"
        )
        # the motor in the arm's colour, thin and faint: the arm's line style
        # stays the strategy's
        ax1.plot(
            t,
            np.degrees(s["motor_reading"][keep]),
            color=style.color,
            lw=0.8,
            ls=(0, (1, 1)),
            alpha=0.7,
            zorder=1.5,
            label=f"motor, {run_label(run)}" if len(runs) <= 3 else None,
        )
        ax2.plot(t, np.degrees(s["measured_error"][keep]), **style.line(), label=run_label(run))
    ax1.set_ylabel("encoder position (deg)")
    ax1.legend(fontsize=7, loc="lower right", ncol=2)
    ax1.grid(alpha=0.3)
    ax2.axhline(0, color="k", lw=0.6)
    ax2.set_ylabel("arm - motor (deg)")
    ax2.set_xlabel("time (s)")
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=7, loc="upper right", ncol=2)
    if title:
        ax1.set_title(title)
    return save_figure(fig, path)
