"""``seacd reproduce testbed``: thesis chapter 4, the physical test bed.

Three cases, five runs each as the thesis did (seeds 0 to 4: where the
gearbox output starts in the free play, the encoders' line phases, the
servo frame's phase): SEA (caliper open, ``passive``), stiff (clamped from
the start, ``locked``) and SEA-CD (clamp 0.4 s at each zero crossing of the
measured error, ``bang-bang`` on the 5 ms controller). Then SEA-CD and the
SEA with a larger ``ki`` (``RESONANCE_KI``), the thesis' resonance test.
What this reproduces and what it does not (the clamps at the overshoot
peaks), with the evidence: ``docs/testbed_evidence.md`` §3-4.

Writes ``table.md`` / ``table.csv`` (mean and standard deviation over the
seeds per case), ``runs.csv`` (every run), one figure per case
(``sea.png``, ``stiff.png``, ``sea_cd.png``: encoder positions and error,
five runs overlaid), ``cases.png`` (the three cases, seed 0) and
``resonance.png``. All figures come from the 5 ms encoder samples.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np

from seacd_drake.report.labels import columns
from seacd_drake.report.tables import markdown, to_csv
from seacd_drake.report.testbed_plots import plot_encoder_runs
from seacd_drake.scenarios import apply_overrides, make_scenario
from seacd_drake.simulation.experiment import RunResult
from seacd_drake.studies.reproduce.cases import run_case

CASES = (("SEA", "passive", "sea"), ("stiff", "locked", "stiff"), ("SEA-CD", "bang-bang", "sea_cd"))
SEEDS = (0, 1, 2, 3, 4)
#: a larger ki that leaves a late oscillation in SEA-CD, the integral's and
#: not the thesis' clamp-at-the-peaks resonance (see module doc)
RESONANCE_KI = 6.0
#: metrics summarized over the seeds, with their headers
SUMMARY = columns(
    [
        "crossing_time_s",
        "max_overshoot_deg",
        "largest_error_deg",
        "ringing_time_s",
        "oscillations",
        "settling_time_s",
        "ise_deg2s",
        "late_peak_to_peak_deg",
        "late_tracking_peak_to_peak_deg",
        "damper_energy_j",
    ]
)


class Spread(NamedTuple):
    """A metric over the runs of a case: mean, sample standard deviation, count."""

    mean: float | None
    std: float | None
    count: int


def summarize(rows: list[dict], key: str) -> Spread:
    """The :class:`Spread` of a metric over runs; runs without it are skipped."""
    values = [r[key] for r in rows if r.get(key) is not None]
    if not values:
        return Spread(None, None, 0)
    std = float(np.std(values, ddof=1)) if len(values) > 1 else 0.0
    return Spread(float(np.mean(values)), std, len(values))


def _summary_rows(by_case: dict[str, list[dict]]) -> list[dict]:
    out = []
    for case, rows in by_case.items():
        row: dict = {"case": case, "runs": len(rows)}
        for key, _ in SUMMARY:
            mean, std, n = summarize(rows, key)
            row[key] = (
                None
                if mean is None
                else f"{mean:.3g} ± {std:.2g}" + (f" ({n}/{len(rows)})" if n < len(rows) else "")
            )
            row[f"{key}_mean"], row[f"{key}_std"] = mean, std
        out.append(row)
    return out


def reproduce_testbed(out: Path, overrides: list[str]) -> str:
    """Thesis chapter 4 (see module doc); returns the Markdown table."""
    base = make_scenario("testbed", overrides=overrides)
    out.mkdir(parents=True, exist_ok=True)
    total = len(CASES) * len(SEEDS) + 2
    runs: dict[str, list[RunResult]] = {}
    rows: dict[str, list[dict]] = {}
    i = 0
    for case, strategy, _ in CASES:
        runs[case], rows[case] = [], []
        for seed in SEEDS:
            i += 1
            run = run_case(
                apply_overrides(base, [f"seed={seed}"]), strategy, f"{case}, seed {seed}", i, total
            )
            run.label = f"seed {seed}"
            runs[case].append(run)
            rows[case].append({"case": case, "seed": seed, **run.summary()})
    i += 1
    resonance = run_case(
        apply_overrides(base, [f"ki={RESONANCE_KI}"]),
        "bang-bang",
        f"SEA-CD, ki {RESONANCE_KI:g}",
        i,
        total,
    )
    resonance.label = f"SEA-CD, ki = {RESONANCE_KI:g}"
    i += 1
    # the SEA at the same ki: does the late oscillation need the caliper?
    no_caliper = run_case(
        apply_overrides(base, [f"ki={RESONANCE_KI}"]),
        "passive",
        f"SEA, ki {RESONANCE_KI:g}",
        i,
        total,
    )
    no_caliper.label = f"SEA, ki = {RESONANCE_KI:g}"
    thesis_ki = runs["SEA-CD"][0]
    res_rows = [
        {"case": f"{case}, ki {RESONANCE_KI:g}", "seed": 0, **run.summary()}
        for case, run in (("SEA-CD", resonance), ("SEA", no_caliper))
    ]

    t_max = base.simulation.duration
    for case, _, stem in CASES:
        plot_encoder_runs(runs[case], out / f"{stem}.png", f"{case}: five runs (seeds 0-4)", t_max)
    firsts = []
    for case, _, _ in CASES:
        first = runs[case][0]
        first.label = case
        firsts.append(first)
    plot_encoder_runs(
        firsts, out / "cases.png", "SEA, stiff and SEA-CD (seed 0)", base.move.move_start + 4.0
    )
    thesis_ki.label = f"SEA-CD, ki = {base.pid.ki:g}"
    plot_encoder_runs(
        [thesis_ki, resonance, no_caliper],
        out / "resonance.png",
        f"ki = {RESONANCE_KI:g} against {base.pid.ki:g}: the late oscillation "
        "is the integral's, with or without caliper",
        t_max,
    )

    every = [r for case in rows.values() for r in case] + res_rows
    keys = [
        "case",
        "seed",
        *[k for k, _ in SUMMARY],
        "damping_effort_s",
        "damper_switches",
        "status",
    ]
    (out / "runs.csv").write_text(to_csv(every, keys))
    summary = _summary_rows(rows)
    summary_columns = [("case", "case"), ("runs", "runs"), *SUMMARY]
    table = markdown(summary, summary_columns)
    table += "\n" + markdown(
        res_rows, [("case", "case"), *SUMMARY[:5], *columns(["late_peak_to_peak_deg"])]
    )
    (out / "table.md").write_text(table)
    csv_keys = ["case", "runs"] + [f"{k}_{s}" for k, _ in SUMMARY for s in ("mean", "std")]
    (out / "table.csv").write_text(to_csv(summary, csv_keys))
    return table
