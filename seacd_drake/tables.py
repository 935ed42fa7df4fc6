"""Result tables: rows of metrics as Markdown and CSV (numbers, not prose).

``None`` (a metric that does not exist for a run) prints as ``-`` in
Markdown and as an empty cell in CSV.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from typing import Any

#: default columns of a comparison table, with their headers
METRIC_COLUMNS: list[tuple[str, str]] = [
    ("crossing_time_s", "crossing (s)"),
    ("max_overshoot_deg", "overshoot (deg)"),
    ("ringing_time_s", "ringing (s)"),
    ("settling_time_s", "settling (s)"),
    ("ise_deg2s", "ISE (deg²·s)"),
    ("damping_effort_s", "effort (s)"),
    ("damper_energy_j", "damper energy (J)"),
    ("peak_spring_torque_nm", "peak spring (N·m)"),
    ("peak_damper_torque_nm", "peak damper (N·m)"),
    ("damper_switches", "switches"),
]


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
