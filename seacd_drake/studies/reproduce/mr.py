"""``seacd reproduce mr``: thesis chapter 5, the rotary MR damper.

Runs the field off (0 kPa, the passive SEA with the fluid's viscosity), and
at each on-state yield stress (5 and 10 kPa, the thesis' figures) the
locked joint, control 1 (bang-bang) and control 2 (trajectory-aware).
Writes ``table.md`` / ``table.csv`` (the metrics plus stick time and mode
switches), ``stick_intervals.md`` (when the arm is locked to the motor),
one figure per yield stress (``mr_0kPa.png``, ``mr_5kPa.png``,
``mr_10kPa.png``: arm and motor position with the stick intervals shaded,
control 1 as in the thesis) and the overlays ``responses_control1.png`` and
``responses_control2.png``.

The thesis' observation, checked in ``stick_intervals.md``: with 10 kPa
the arm locks to the motor for a while after the first crossing, and moves
again when the hold window ends.
"""

from __future__ import annotations

from pathlib import Path

from seacd_drake.metrics.trace import stick_intervals
from seacd_drake.report.labels import columns
from seacd_drake.report.plots import plot_response
from seacd_drake.report.tables import markdown
from seacd_drake.scenarios import apply_overrides, make_scenario
from seacd_drake.simulation.experiment import RunResult
from seacd_drake.studies.reproduce.cases import report_progress, run_case, write_tables

#: on-state yield stresses of the thesis' chapter 5 figures, Pa
MR_YIELD_STRESSES = (5e3, 10e3)
MR_STRATEGIES = (
    ("locked", "locked"),
    ("bang-bang", "control 1"),
    ("trajectory-aware", "control 2"),
)

STICK_COLUMNS = [
    ("case", "case"),
    *columns(["stick_time_s", "mode_switches"]),
    ("intervals", "stick intervals after the move start (s)"),
]


def _kpa(stress: float) -> str:
    return f"{stress / 1e3:g} kPa"


def _intervals_text(run: RunResult, t_move: float) -> str:
    spans = [(a - t_move, b - t_move) for a, b in stick_intervals(run.trace) if b > t_move]
    if not spans:
        return "none"
    return ", ".join(f"{max(a, 0.0):.3f}–{b:.3f}" for a, b in spans)


def reproduce_mr(out: Path, overrides: list[str]) -> str:
    """Thesis chapter 5 (see module doc); returns the Markdown tables."""
    base = make_scenario("mr", overrides=overrides)
    cases = [(0.0, "passive", "field off")]
    cases += [
        (stress, strategy, name) for stress in MR_YIELD_STRESSES for strategy, name in MR_STRATEGIES
    ]
    runs: list[RunResult] = []
    rows: list[dict] = []
    for i, (stress, strategy, name) in enumerate(cases, start=1):
        scenario = apply_overrides(base, [f"yield_stress_on={stress}"])
        label = f"{name}, {_kpa(stress)}"
        run = run_case(scenario, strategy, label, i, len(cases))
        runs.append(run)
        rows.append({"case": label, "yield_stress_kpa": stress / 1e3, **run.summary()})
    out.mkdir(parents=True, exist_ok=True)
    report_progress(len(cases), len(cases), f"figures into {out}")
    t_move = base.move.move_start
    t_max = t_move + 6.0
    passive = runs[0]
    control1 = [r for r in runs[1:] if r.strategy == "bang-bang"]
    control2 = [r for r in runs[1:] if r.strategy == "trajectory-aware"]
    plot_response([passive], out / "mr_0kPa.png", "MR damper, field off (0 kPa)", t_max)
    for stress, run in zip(MR_YIELD_STRESSES, control1, strict=True):
        plot_response(
            [run],
            out / f"mr_{stress / 1e3:g}kPa.png",
            f"MR damper, control 1, {_kpa(stress)} on",
            t_max,
        )
    plot_response(
        [passive, *control1],
        out / "responses_control1.png",
        "MR damper, control 1 (bang-bang)",
        t_max,
    )
    plot_response(
        [passive, *control2],
        out / "responses_control2.png",
        "MR damper, control 2 (trajectory-aware)",
        t_max,
    )
    table = write_tables(
        out,
        rows,
        [("case", "case"), *columns(["stick_time_s", "mode_switches"])],
    )
    stick_rows = [
        {
            "case": row["case"],
            "stick_time_s": row.get("stick_time_s"),
            "mode_switches": row.get("mode_switches"),
            "intervals": _intervals_text(run, t_move),
        }
        for row, run in zip(rows, runs, strict=True)
    ]
    sticks = markdown(stick_rows, STICK_COLUMNS)
    (out / "stick_intervals.md").write_text(sticks)
    return table + "\n" + sticks
