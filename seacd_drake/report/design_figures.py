"""Tables and the Pareto figure of a damper design search (``seacd design --out``).

Inside, SI; at the edges (tables, figure) millimetres, kilopascals, cm³ and
degrees, as a drawing gives them.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from seacd_drake.report.tables import markdown, to_csv

#: the figure's panels: (metric key, axis label, y scale); overshoot spans
#: 1e-3 to 100 deg, so it is linear below 0.01 deg and logarithmic above
PARETO_PANELS = (
    ("max_overshoot_deg", "overshoot (deg)", "symlog"),
    ("ringing_time_s", "ringing (s)", "linear"),
)
#: each size measure: (its label, its axis label, factor to the axis unit)
SIZE_AXES = {
    "max_torque_nm": ("max torque", "max torque at 60 kPa (N·m)", 1.0),
    "volume_m3": ("stack volume", "shear stack volume (cm³)", 1e6),
}


def _row(entry: dict[str, Any], label: str, targets: Sequence[str]) -> dict[str, Any]:
    metrics = entry.get("metrics") or {}
    row = {
        # drawing units, rounded off the float noise of the conversion
        "design": label,
        "R1_mm": round(entry["R1"] * 1e3, 6),
        "R2_mm": round(entry["R2"] * 1e3, 6),
        "gap_mm": round(entry["gap"] * 1e3, 6),
        "faces": entry["faces"],
        "field_kpa": round(entry["yield_stress_on"] * 1e-3, 6),
        "max_torque_nm": entry["max_torque_nm"],
        "volume_cm3": entry["volume_m3"] * 1e6,
        "meets": "yes"
        if entry["meets_targets"]
        else "no: " + ", ".join(m["key"] for m in entry["misses"]),
        "stage": entry["stage"],
        "status": entry["status"],
    }
    for key in targets:
        row[key] = metrics.get(key)
    return row


def _columns(targets: Sequence[str]) -> list[tuple[str, str]]:
    return [
        ("design", "design"),
        ("R1_mm", "R1 (mm)"),
        ("R2_mm", "R2 (mm)"),
        ("gap_mm", "gap (mm)"),
        ("faces", "faces"),
        ("field_kpa", "field (kPa)"),
        ("max_torque_nm", "max torque (N·m)"),
        ("volume_cm3", "volume (cm³)"),
        *[(k, k) for k in targets],
        ("meets", "meets targets"),
    ]


def summary_table(summary: dict[str, Any]) -> str:
    """Markdown: the smallest (or closest) design against the thesis damper,
    then the Pareto designs of each target."""
    targets = list(summary["targets"])
    rows = []
    if summary["smallest"] is not None:
        rows.append(_row(summary["smallest"], "smallest", targets))
    elif summary["closest"] is not None:
        rows.append(_row(summary["closest"], "closest (no design meets every target)", targets))
    rows.append(_row(summary["thesis"], "thesis", targets))
    text = markdown(rows, _columns(targets))
    for key, front in summary["pareto"].items():
        text += f"\nPareto designs, {SIZE_AXES[summary['size']][0]} against {key}:\n\n"
        text += markdown(
            [_row(e, f"pareto {i + 1}", targets) for i, e in enumerate(front)], _columns(targets)
        )
    return text


def designs_csv(summary: dict[str, Any]) -> str:
    """CSV: every design evaluated (and the thesis damper), one row each."""
    targets = list(summary["targets"])
    entries = [("thesis", summary["thesis"])] + [
        (f"d{i:03d}", e) for i, e in enumerate(summary["designs"])
    ]
    rows = [_row(e, label, targets) for label, e in entries]
    keys = [k for k, _ in _columns(targets)] + ["stage", "status"]
    return to_csv(rows, keys)


def plot_pareto(summary: dict[str, Any], path: str | Path) -> Path:
    """Size (the search's measure, log) against overshoot and ringing: every design, the
    Pareto front, the smallest design and the thesis damper marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    fig, axes = plt.subplots(1, len(PARETO_PANELS), figsize=(11, 4.2))
    ok = [e for e in summary["designs"] if e["status"] == "ok"]
    size = summary["size"]
    _, size_label, factor = SIZE_AXES[size]
    for ax, (key, label, scale) in zip(axes, PARETO_PANELS, strict=True):

        def points(entries, key=key):
            pts = [(e[size] * factor, e["metrics"].get(key)) for e in entries]
            return [p for p in pts if p[1] is not None]

        meets = points([e for e in ok if e["meets_targets"]])
        misses = points([e for e in ok if not e["meets_targets"]])
        for pts, style in (
            (misses, dict(color="0.7", label="misses a target")),
            (meets, dict(color="tab:blue", label="meets the targets")),
        ):
            if pts:
                ax.scatter(*zip(*pts, strict=True), s=14, **style)
        front = summary["pareto"].get(key) or _front(ok, key, size)
        pts = points(front)
        if pts:
            ax.step(
                *zip(*pts, strict=True), where="post", color="tab:blue", lw=1, label="Pareto front"
            )
        for entry, style in (
            (summary["thesis"], dict(marker="s", color="tab:red", label="thesis damper")),
            (summary["smallest"], dict(marker="*", color="tab:green", label="smallest")),
        ):
            if entry is not None and entry["metrics"].get(key) is not None:
                ax.scatter([entry[size] * factor], [entry["metrics"][key]], s=90, zorder=5, **style)
        if key in summary["targets"]:
            ax.axhline(summary["targets"][key], color="k", ls="--", lw=0.8, label="target")
        ax.set_xscale("log")
        if scale == "symlog":
            ax.set_yscale("symlog", linthresh=1e-2)
            ax.set_ylim(bottom=0.0)
        ax.set_xlabel(size_label)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    if axes[0].get_legend_handles_labels()[0]:
        axes[0].legend(fontsize=8)
    fig.suptitle(f"mr / {summary['strategy']}: damper size against stop quality")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _front(entries: Sequence[dict], key: str, size: str) -> list[dict]:
    """Non-dominated (``size``, ``key``) entries, for a panel that is not a target."""
    pts = sorted(
        (e for e in entries if e["metrics"].get(key) is not None),
        key=lambda e: (e[size], e["metrics"][key]),
    )
    front, best = [], float("inf")
    for e in pts:
        if e["metrics"][key] < best:
            front.append(e)
            best = e["metrics"][key]
    return front


def write_outputs(summary: dict[str, Any], out: str | Path) -> list[Path]:
    """``design.md``, ``designs.csv`` and ``pareto.png`` in ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    md, csv_path = out / "design.md", out / "designs.csv"
    md.write_text(summary_table(summary))
    csv_path.write_text(designs_csv(summary))
    return [md, csv_path, plot_pareto(summary, out / "pareto.png")]
