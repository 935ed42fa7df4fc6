"""Result tables: rows of metrics as Markdown and CSV (numbers, not prose).

``None`` (a metric that does not exist for a run) prints as ``-`` in
Markdown and as an empty cell in CSV.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from typing import Any

from seacd_drake.report.labels import columns

#: default columns of a comparison table, with their labels (report.labels)
METRIC_COLUMNS: list[tuple[str, str]] = columns(
    [
        "crossing_time_s",
        "max_overshoot_deg",
        "ringing_time_s",
        "settling_time_s",
        "ise_deg2s",
        "damping_effort_s",
        "damper_energy_j",
        "peak_spring_torque_nm",
        "peak_damper_torque_nm",
        "damper_switches",
    ]
)


def _fmt(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if value != 0 and (abs(value) >= 1e5 or abs(value) < 1e-3):
            return f"{value:.3g}"
        return f"{value:.4g}" if abs(value) < 100 else f"{value:.1f}"
    return str(value)


def markdown(rows: Sequence[dict], columns: Sequence[tuple[str, str]]) -> str:
    """A GitHub Markdown table of ``rows`` over ``(key, header)`` columns."""
    header = "| " + " | ".join(h for _, h in columns) + " |"
    rule = "|" + "|".join("---" for _ in columns) + "|"
    body = ["| " + " | ".join(_fmt(row.get(k)) for k, _ in columns) + " |" for row in rows]
    return "\n".join([header, rule, *body]) + "\n"


def to_csv(rows: Sequence[dict], keys: Sequence[str]) -> str:
    """CSV with one column per key; ``None`` is an empty cell."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(keys)
    for row in rows:
        writer.writerow(["" if row.get(k) is None else row.get(k) for k in keys])
    return out.getvalue()


#: metrics for which lower is better (what :func:`mark_best` marks)
LOWER_IS_BETTER = frozenset(
    {
        "crossing_time_s",
        "max_overshoot_deg",
        "ringing_time_s",
        "settling_time_s",
        "ise_deg2s",
        "damping_effort_s",
        "peak_spring_torque_nm",
        "peak_damper_torque_nm",
        "damper_switches",
        "largest_error_deg",
        "late_peak_to_peak_deg",
        "late_tracking_peak_to_peak_deg",
        "peak_contact_torque_nm",
        "contact_energy_j",
    }
)


def mark_best(rows: Sequence[dict], keys: Sequence[str], group: str | None = None) -> list[dict]:
    """Copies of ``rows`` with the lowest value of each key in
    :data:`LOWER_IS_BETTER` in bold (Markdown), within each ``group`` value
    (e.g. per scenario); ties are all marked, missing values never."""
    out = [dict(row) for row in rows]
    groups: dict[Any, list[dict]] = {}
    for row in out:
        groups.setdefault(row.get(group) if group else None, []).append(row)
    for members in groups.values():
        for key in keys:
            if key not in LOWER_IS_BETTER:
                continue
            values = [
                r[key]
                for r in members
                if isinstance(r.get(key), int | float) and not isinstance(r.get(key), bool)
            ]
            if not values:
                continue
            best = min(values)
            for r in members:
                if r.get(key) == best:
                    r[key] = f"**{_fmt(best)}**"
    return out
