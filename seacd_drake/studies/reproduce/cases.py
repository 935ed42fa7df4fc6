"""What every thesis study does per case: run it with a progress line, and
write its table as Markdown and CSV."""

from __future__ import annotations

import sys
from pathlib import Path

from seacd_drake.report.tables import METRIC_COLUMNS, markdown, to_csv
from seacd_drake.simulation.experiment import RunResult, simulate


def report_progress(i: int, n: int, text: str) -> None:
    """``[i/n] text`` on stderr."""
    print(f"[{i}/{n}] {text}", file=sys.stderr, flush=True)


def run_case(scenario, strategy: str, label: str, i: int, n: int) -> RunResult:
    """Simulate one case of a study, labelled; a failed run is said on stderr."""
    report_progress(i, n, label)
    run = simulate(scenario, strategy)
    run.label = label
    if run.status != "ok":
        print(f"  {label}: {run.error}", file=sys.stderr)
    return run


def write_tables(out: Path, rows: list[dict], lead: list[tuple[str, str]]) -> str:
    """``table.md`` and ``table.csv`` of ``rows`` into ``out``; returns the Markdown."""
    columns = lead + METRIC_COLUMNS
    table = markdown(rows, columns)
    (out / "table.md").write_text(table)
    (out / "table.csv").write_text(to_csv(rows, [k for k, _ in columns]))
    return table
