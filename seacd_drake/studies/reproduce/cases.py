"""What every thesis study does per case: run it with a progress line, and
write its table as Markdown and CSV."""

from __future__ import annotations

import logging
from pathlib import Path

from seacd_drake.report.progress import ProgressBar, typical_run_s
from seacd_drake.report.tables import METRIC_COLUMNS, markdown, to_csv
from seacd_drake.simulation.experiment import RunResult, simulate

#: the study's notes when no bar is up (the CLI prints them on stderr)
_log = logging.getLogger(__name__)


class _Study:
    """The progress bar of the study now running (one at a time per process)."""

    bar: ProgressBar | None = None


def report_progress(i: int, n: int, text: str) -> None:
    """A note above the study's bar (``[i/n] text`` when no bar is up)."""
    if _Study.bar is not None:
        _Study.bar.note(text)
    else:
        _log.info("[%d/%d] %s", i, n, text)


def run_case(scenario, strategy: str, label: str, i: int, n: int) -> RunResult:
    """Simulate case ``i`` of the ``n`` of a study, labelled, on the study's
    progress bar (started with the first case: the number of runs and an
    estimate from :data:`~seacd_drake.report.progress.TYPICAL_RUN_S`); a
    failed run is said above the bar."""
    if i == 1 or _Study.bar is None:
        if _Study.bar is not None:
            _Study.bar.close()
        guess = typical_run_s(scenario.kind, strategy, scenario.simulation.duration)
        _Study.bar = ProgressBar(
            n - i + 1, f"reproduce {scenario.kind}", expected_s=guess * (n - i + 1)
        )
    bar = _Study.bar
    bar.now(label)
    run = simulate(scenario, strategy)
    run.label = label
    bar.advance(label if run.status == "ok" else f"{label} ({run.status})")
    if run.status != "ok":
        bar.note(f"  {label}: {run.error}")
    if i >= n:
        bar.close()
        _Study.bar = None
    return run


def write_tables(out: Path, rows: list[dict], lead: list[tuple[str, str]]) -> str:
    """``table.md`` and ``table.csv`` of ``rows`` into ``out``; returns the Markdown."""
    columns = lead + METRIC_COLUMNS
    table = markdown(rows, columns)
    (out / "table.md").write_text(table)
    (out / "table.csv").write_text(to_csv(rows, [k for k, _ in columns]))
    return table
