"""Bode figure of the linear analysis (matplotlib, Agg). Angles in degrees.

Two responses side by side, one curve per damping level: motor motion ->
arm-motor error (deg per deg) and external load torque -> arm angle
(deg per N·m), gain in dB over phase.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from seacd_drake.analysis.linearization import Analysis, bode_curves  # noqa: E402
from seacd_drake.report.plots import save_figure  # noqa: E402


def plot_bode(analysis: Analysis, path: str | Path) -> Path:
    """Draw every Bode level of ``analysis`` into ``path``."""
    wn = analysis.levels[0].modes.natural_frequency
    w = np.logspace(math.log10(wn) - 2, math.log10(wn) + 2, 800)
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5), sharex=True)
    for level in analysis.bode:
        c = bode_curves(level, w)
        label = f"b = {level.modes.damping:g} N·m·s/rad (ζ = {level.modes.damping_ratio:.3g})"
        axes[0, 0].semilogx(w, 20 * np.log10(c["error_gain"]), lw=1.2, label=label)
        axes[1, 0].semilogx(w, c["error_phase_deg"], lw=1.2)
        # rad per N·m -> deg per N·m
        axes[0, 1].semilogx(w, 20 * np.log10(np.degrees(c["arm_gain"])), lw=1.2)
        axes[1, 1].semilogx(w, c["arm_phase_deg"], lw=1.2)
    axes[0, 0].set_title("motor motion → arm-motor error")
    axes[0, 1].set_title("external torque → arm angle (motor held)")
    axes[0, 0].set_ylabel("gain (dB, deg/deg)")
    axes[0, 1].set_ylabel("gain (dB re 1 deg/(N·m))")
    for ax in axes[1]:
        ax.set_ylabel("phase (deg)")
        ax.set_xlabel("frequency (rad/s)")
    for ax in axes.ravel():
        ax.axvline(wn, color="k", lw=0.6, ls=":")
        ax.grid(alpha=0.3, which="both")
    axes[0, 0].legend(fontsize=7, loc="lower right")
    fig.suptitle(
        f"{analysis.scenario.kind}: Jl = {analysis.scenario.Jl:g}, "
        f"k = {analysis.scenario.k:g}, ωn = {wn:.3g} rad/s (dotted)"
    )
    return save_figure(fig, path, dpi=110)
