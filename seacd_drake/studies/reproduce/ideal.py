"""The thesis' studies, reproduced: tables and figures from fresh runs.

``seacd reproduce ideal``: chapter 2. The passive SEA, then the strong-damper
cases ``b_high`` = 10, 20, 50, 100, 200 under control 1 (bang-bang) and
control 2 (trajectory-aware). Writes ``table.md``, ``table.csv`` and the
comparison figures into the output folder.
"""

from __future__ import annotations

from pathlib import Path

from seacd_drake.report.plots import plot_pairs, plot_response
from seacd_drake.scenarios import apply_overrides, make_scenario
from seacd_drake.simulation.experiment import RunResult
from seacd_drake.studies.reproduce.cases import run_case, write_tables

IDEAL_B_HIGH = (10.0, 20.0, 50.0, 100.0, 200.0)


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
        run = run_case(scenario, strategy, label, i, len(cases))
        runs.append(run)
        rows.append(
            {"case": label, "b_high": None if strategy == "passive" else b_high, **run.summary()}
        )
    out.mkdir(parents=True, exist_ok=True)
    t_max = base.move.move_start + 5.0
    passive, rest = runs[0], runs[1:]
    control1 = [r for r in rest if r.strategy == "bang-bang"]
    control2 = [r for r in rest if r.strategy == "trajectory-aware"]
    plot_response(
        [passive, *control1],
        out / "responses_control1.png",
        "Control 1 (bang-bang): all cases",
        t_max,
    )
    plot_response(
        [passive, *control2],
        out / "responses_control2.png",
        "Control 2 (trajectory-aware): all cases",
        t_max,
    )
    plot_response([passive], out / "passive.png", "Passive SEA", base.simulation.duration)
    plot_pairs(
        [
            (f"b_high = {b:g}", [c1, c2])
            for b, c1, c2 in zip(IDEAL_B_HIGH, control1, control2, strict=True)
        ],
        out / "control1_vs_control2.png",
        t_max,
    )
    return write_tables(out, rows, [("case", "case")])
