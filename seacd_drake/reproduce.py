"""The thesis' studies, reproduced: tables and figures from fresh runs.

``seacd reproduce ideal``: chapter 2. The passive SEA, then the strong-damper
cases ``b_high`` = 10, 20, 50, 100, 200 under control 1 (bang-bang) and
control 2 (trajectory-aware). Writes ``table.md``, ``table.csv`` and the
comparison figures into the output folder.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

from seacd_drake.experiment import RunResult, simulate
from seacd_drake.impact_study import reproduce_impact
from seacd_drake.plots import plot_pairs, plot_response
from seacd_drake.scenarios import apply_overrides, make_scenario
from seacd_drake.tables import METRIC_COLUMNS, markdown, to_csv

IDEAL_B_HIGH = (10.0, 20.0, 50.0, 100.0, 200.0)


def _progress(i: int, n: int, text: str) -> None:
    print(f"[{i}/{n}] {text}", file=sys.stderr, flush=True)


def _run(scenario, strategy: str, label: str, i: int, n: int) -> RunResult:
    _progress(i, n, label)
    run = simulate(scenario, strategy)
    run.label = label
    if run.status != "ok":
        print(f"  {label}: {run.error}", file=sys.stderr)
    return run


def _write_tables(out: Path, rows: list[dict], lead: list[tuple[str, str]]) -> str:
    columns = lead + METRIC_COLUMNS
    table = markdown(rows, columns)
    (out / "table.md").write_text(table)
    (out / "table.csv").write_text(to_csv(rows, [k for k, _ in columns]))
    return table


def reproduce_ideal(out: Path, overrides: list[str]) -> str:
    """Thesis chapter 2 (see module doc); returns the Markdown table."""
    base = make_scenario("ideal", overrides=overrides)
    cases = [("passive", "passive", base.damper.b_high)]
    for b_high in IDEAL_B_HIGH:
        cases += [("bang-bang", "control 1", b_high), ("trajectory-aware", "control 2", b_high)]
    runs: list[RunResult] = []
    rows: list[dict] = []
    for i, (strategy, name, b_high) in enumerate(cases, start=1):
        scenario = apply_overrides(base, [f"b_high={b_high}"])
        label = "passive SEA" if strategy == "passive" else f"{name}, b_high {b_high:g}"
        run = _run(scenario, strategy, label, i, len(cases))
        runs.append(run)
        rows.append({"case": label, "b_high": None if strategy == "passive" else b_high,
                     **run.summary()})
    out.mkdir(parents=True, exist_ok=True)
    t_max = base.move.move_start + 5.0
    passive, rest = runs[0], runs[1:]
    control1 = [r for r in rest if r.strategy == "bang-bang"]
    control2 = [r for r in rest if r.strategy == "trajectory-aware"]
    plot_response([passive, *control1], out / "responses_control1.png",
                  "Control 1 (bang-bang): all cases", t_max)
    plot_response([passive, *control2], out / "responses_control2.png",
                  "Control 2 (trajectory-aware): all cases", t_max)
    plot_response([passive], out / "passive.png", "Passive SEA", base.simulation.duration)
    plot_pairs([(f"b_high = {b:g}", [c1, c2])
                for b, c1, c2 in zip(IDEAL_B_HIGH, control1, control2, strict=True)],
               out / "control1_vs_control2.png", t_max)
    return _write_tables(out, rows, [("case", "case")])


def _reproduce_mr(out: Path, overrides: list[str]) -> str:
    from seacd_drake.reproduce_mr import reproduce_mr  # its own module

    return reproduce_mr(out, overrides)


def _reproduce_testbed(out: Path, overrides: list[str]) -> str:
    from seacd_drake.reproduce_testbed import reproduce_testbed  # its own module

    return reproduce_testbed(out, overrides)


def _reproduce_future(out: Path, overrides: list[str]) -> str:
    from seacd_drake.reproduce_future import reproduce_future_testbed  # its own module

    return reproduce_future_testbed(out, overrides)


STUDIES: dict[str, Callable[[Path, list[str]], str]] = {
    "ideal": reproduce_ideal,
    "mr": _reproduce_mr,
    "impact": reproduce_impact,
    "testbed": _reproduce_testbed,
    "future-testbed": _reproduce_future,
}
