"""``seacd reproduce future-testbed``: the thesis' three cases on the improved bench.

The thesis closes (future work) with a new platform: a non-backdriveable
motor and an MR damper in place of the servo-pulled caliper. This study
runs the chapter 4 cases (SEA: ``passive``; stiff: ``locked``; SEA-CD:
``bang-bang`` on the 5 ms controller), seeds 0-4, on four benches: the
thesis bench (scenario defaults), with the self-locking motor
(``motor_backdrivable = false``), with the MR damper (``testbed_damper =
mr``), and with both.

The gap it measures: chapter 2 simulated SEA-CD cutting the SEA's overshoot
and ringing far more than chapter 4 measured. The chapter 2 figures come
from two fresh runs of the ideal scenario at its defaults (``passive``
and ``bang-bang``, ``b_high = 50``); the chapter 4 ones from each bench's
own SEA and SEA-CD runs. For each bench, the reduction ``1 - SEA-CD / SEA``
of the largest error and of the ringing time, and the share of the gap
between the thesis bench's reduction and chapter 2's that the change
closes: ``(R_bench - R_thesis_bench) / (R_chapter2 - R_thesis_bench)``
(1: as good as the simulation, 0: no better than today's bench, < 0:
worse). A change can also move the bench's SEA itself (the MR damper's
field-off viscous torque damps it; the self-locking gear removes the
back-EMF damping of a back-driven motor), so the cuts against the thesis
bench's SEA are given too. The thesis' own measurements (about 65° and 4 s for the SEA,
40° and 1 s for SEA-CD) are quoted beside them.

Writes ``table.md`` / ``table.csv`` (mean ± standard deviation per bench
and case), ``runs.csv`` (every run), ``gap.md`` / ``gap.csv`` (the
reductions and the shares of the gap closed), ``future_testbed.png``
(measured error of the three cases per bench, seed 0) and ``report.md``
(all of it with a short generated analysis). Runs go to a local process
pool (two workers).
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from seacd_drake.report.tables import markdown, to_csv
from seacd_drake.scenarios import apply_overrides, make_scenario
from seacd_drake.simulation.experiment import simulate
from seacd_drake.studies.reproduce.testbed import summarize

#: (label, stem, overrides) of the four benches
BENCHES = (
    ("thesis bench", "thesis", ()),
    ("self-locking motor", "self_locking", ("motor_backdrivable=false",)),
    ("MR damper", "mr", ("testbed_damper=mr",)),
    ("both", "both", ("motor_backdrivable=false", "testbed_damper=mr")),
)
CASES = (("SEA", "passive"), ("stiff", "locked"), ("SEA-CD", "bang-bang"))
SEEDS = (0, 1, 2, 3, 4)
#: the thesis' chapter 4 measurements (its text: SEA about 65° and 4 s of
#: ringing, SEA-CD about 40° and 1 s), quoted beside the model's
THESIS_MEASURED = {"SEA": (65.0, 4.0), "SEA-CD": (40.0, 1.0)}
SUMMARY = [
    ("max_overshoot_deg", "largest error (deg)"),
    ("ringing_time_s", "ringing (s)"),
    ("oscillations", "oscillations"),
    ("settling_time_s", "settling (s)"),
    ("late_peak_to_peak_deg", "late p-p (deg)"),
    ("damping_effort_s", "damping effort (s)"),
    ("damper_energy_j", "damper energy (J)"),
]
WORKERS = 2


def _one_run(job: tuple[str, tuple[str, ...], str, bool]) -> dict[str, Any]:
    """One run in a worker: its summary, and the 5 ms samples if asked."""
    kind, overrides, strategy, keep_samples = job
    run = simulate(make_scenario(kind, overrides=list(overrides)), strategy)
    out: dict[str, Any] = {"summary": run.summary()}
    if keep_samples:
        s = run.trace.samples
        out["samples"] = {k: np.asarray(s[k]) for k in ("t", "measured_error")}
    return out


def _reduction(sea: float | None, cd: float | None) -> float | None:
    if sea is None or cd is None or sea == 0:
        return None
    return 1.0 - cd / sea


def _share(value: float | None, base: float | None, target: float | None) -> float | None:
    if value is None or base is None or target is None or target == base:
        return None
    return (value - base) / (target - base)


def gap_rows(
    means: dict[tuple[str, str], dict[str, float | None]], chapter2: dict[str, float]
) -> list[dict]:
    """Per bench: SEA-CD's reductions of largest error and ringing against the
    bench's SEA, and the share of the chapter 2 / thesis-bench gap closed."""
    r2_err = _reduction(chapter2["sea_overshoot"], chapter2["cd_overshoot"])
    r2_ring = _reduction(chapter2["sea_ringing"], chapter2["cd_ringing"])
    rows = []
    base_err = base_ring = None
    thesis_sea = means[(BENCHES[0][0], "SEA")]
    for label, _, _ in BENCHES:
        sea, cd = means[(label, "SEA")], means[(label, "SEA-CD")]
        r_err = _reduction(sea["max_overshoot_deg"], cd["max_overshoot_deg"])
        r_ring = _reduction(sea["ringing_time_s"], cd["ringing_time_s"])
        if label == BENCHES[0][0]:
            base_err, base_ring = r_err, r_ring
        rows.append(
            {
                "bench": label,
                "error_reduction": r_err,
                "ringing_reduction": r_ring,
                "error_vs_thesis_sea": _reduction(
                    thesis_sea["max_overshoot_deg"], cd["max_overshoot_deg"]
                ),
                "ringing_vs_thesis_sea": _reduction(
                    thesis_sea["ringing_time_s"], cd["ringing_time_s"]
                ),
                "error_gap_closed": _share(r_err, base_err, r2_err),
                "ringing_gap_closed": _share(r_ring, base_ring, r2_ring),
            }
        )
    m_sea, m_cd = THESIS_MEASURED["SEA"], THESIS_MEASURED["SEA-CD"]
    rows.append(
        {
            "bench": "thesis, measured (chapter 4)",
            "error_reduction": _reduction(m_sea[0], m_cd[0]),
            "ringing_reduction": _reduction(m_sea[1], m_cd[1]),
        }
    )
    rows.append(
        {
            "bench": "chapter 2 simulation (ideal, b_high 50)",
            "error_reduction": r2_err,
            "ringing_reduction": r2_ring,
            "error_gap_closed": 1.0,
            "ringing_gap_closed": 1.0,
        }
    )
    return rows


GAP_COLUMNS = [
    ("bench", "bench"),
    ("error_reduction", "largest error cut by SEA-CD"),
    ("ringing_reduction", "ringing cut by SEA-CD"),
    ("error_vs_thesis_sea", "error cut against the thesis bench's SEA"),
    ("ringing_vs_thesis_sea", "ringing cut against the thesis bench's SEA"),
    ("error_gap_closed", "error gap closed"),
    ("ringing_gap_closed", "ringing gap closed"),
]


def _percent(value: float | None) -> str:
    return "n/a" if value is None else f"{100.0 * value:.0f} %"


def _num(value: float | None, unit: str, digits: int) -> str:
    return "n/a" if value is None else f"{value:.{digits}f}{unit}"


def analysis(gaps: list[dict], means: dict, chapter2: dict[str, float]) -> str:
    """A short generated reading of the gap table."""
    lines = [
        f"Chapter 2's simulation (ideal scenario, b_high 50) has SEA-CD cut the "
        f"SEA's largest error by {_percent(gaps[-1]['error_reduction'])} "
        f"({_num(chapter2['sea_overshoot'], '°', 1)} to "
        f"{_num(chapter2['cd_overshoot'], '°', 1)}) and its "
        f"ringing by {_percent(gaps[-1]['ringing_reduction'])}; the thesis measured "
        f"{_percent(gaps[-2]['error_reduction'])} and {_percent(gaps[-2]['ringing_reduction'])} "
        f"on its bench, and the model of that bench gives "
        f"{_percent(gaps[0]['error_reduction'])} and {_percent(gaps[0]['ringing_reduction'])}.",
        "",
    ]
    for row in gaps[1 : len(BENCHES)]:
        label = row["bench"]
        sea, cd = means[(label, "SEA")], means[(label, "SEA-CD")]
        lines.append(
            f"* {label}: SEA {_num(sea['max_overshoot_deg'], '°', 1)} / "
            f"{_num(sea['ringing_time_s'], ' s', 2)}, SEA-CD "
            f"{_num(cd['max_overshoot_deg'], '°', 1)} / {_num(cd['ringing_time_s'], ' s', 2)}: the "
            f"error cut {_percent(row['error_reduction'])} closes "
            f"{_percent(row['error_gap_closed'])} of the gap, the ringing cut "
            f"{_percent(row['ringing_reduction'])} closes "
            f"{_percent(row['ringing_gap_closed'])}."
        )
    return "\n".join(lines) + "\n"


def _plot(samples: dict[tuple[str, str], dict], path: Path, t_max: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(BENCHES), 1, figsize=(8, 9), sharex=True, sharey=True)
    for ax, (label, _, _) in zip(axes, BENCHES, strict=True):
        for case, _ in CASES:
            s = samples[(label, case)]
            keep = s["t"] <= t_max
            ax.plot(s["t"][keep], np.degrees(s["measured_error"][keep]), lw=1.1, label=case)
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_title(label, fontsize=9)
        ax.set_ylabel("arm - motor (deg)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("time (s)")
    fig.suptitle("Measured error (5 ms encoder samples), seed 0")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def reproduce_future_testbed(
    out: Path, overrides: list[str], seeds: tuple[int, ...] = SEEDS
) -> str:
    """The study of the module doc (``seeds``: the runs per case); returns
    the Markdown tables."""
    base = make_scenario("testbed", overrides=overrides)  # bad --set fails here, once
    jobs, keys = [], []
    for label, _, bench in BENCHES:
        apply_overrides(base, list(bench))  # validate each bench before running
        for case, strategy in CASES:
            for seed in seeds:
                jobs.append(
                    ("testbed", (*overrides, *bench, f"seed={seed}"), strategy, seed == seeds[0])
                )
                keys.append((label, case, seed))
    jobs += [("ideal", (), "passive", False), ("ideal", (), "bang-bang", False)]
    with ProcessPoolExecutor(WORKERS) as pool:
        results = list(pool.map(_one_run, jobs))
    ideal_sea, ideal_cd = (r["summary"] for r in results[-2:])
    chapter2 = {
        "sea_overshoot": ideal_sea["max_overshoot_deg"],
        "cd_overshoot": ideal_cd["max_overshoot_deg"],
        "sea_ringing": ideal_sea["ringing_time_s"],
        "cd_ringing": ideal_cd["ringing_time_s"],
    }

    runs: list[dict] = []
    by_case: dict[tuple[str, str], list[dict]] = {}
    samples: dict[tuple[str, str], dict] = {}
    for (label, case, seed), result in zip(keys, results[: len(keys)], strict=True):
        run_row = {"bench": label, "case": case, "seed": seed, **result["summary"]}
        runs.append(run_row)
        by_case.setdefault((label, case), []).append(run_row)
        if "samples" in result:
            samples[(label, case)] = result["samples"]

    table_rows: list[dict] = []
    means: dict[tuple[str, str], dict[str, float | None]] = {}
    for (label, case), rows in by_case.items():
        row: dict[str, Any] = {
            "bench": label,
            "case": case,
            "runs": len(rows),
            "ok": sum(r["status"] == "ok" for r in rows),
        }
        means[(label, case)] = {}
        for key, _ in SUMMARY:
            mean, std, n = summarize(rows, key)
            row[key] = None if mean is None else f"{mean:.3g} ± {std:.2g}"
            row[f"{key}_mean"], row[f"{key}_std"] = mean, std
            means[(label, case)][key] = mean
        table_rows.append(row)

    out.mkdir(parents=True, exist_ok=True)
    columns = [("bench", "bench"), ("case", "case"), ("ok", "ok runs"), *SUMMARY]
    table = markdown(table_rows, columns)
    (out / "table.md").write_text(table)
    csv_keys = ["bench", "case", "runs", "ok"] + [
        f"{k}_{s}" for k, _ in SUMMARY for s in ("mean", "std")
    ]
    (out / "table.csv").write_text(to_csv(table_rows, csv_keys))
    run_keys = [
        "bench",
        "case",
        "seed",
        "status",
        *[k for k, _ in SUMMARY],
        "crossing_time_s",
        "ise_deg2s",
    ]
    (out / "runs.csv").write_text(to_csv(runs, run_keys))
    gaps = gap_rows(means, chapter2)
    shown = [{k: (_percent(v) if isinstance(v, float) else v) for k, v in g.items()} for g in gaps]
    gap_table = markdown(shown, GAP_COLUMNS)
    (out / "gap.md").write_text(gap_table)
    (out / "gap.csv").write_text(to_csv(gaps, [k for k, _ in GAP_COLUMNS]))
    _plot(samples, out / "future_testbed.png", base.move.move_start + 4.0)
    report = (
        "# The improved test bed: the thesis' three cases on four benches\n\n"
        "Produced by `seacd reproduce future-testbed --out DIR` (seeds "
        f"{', '.join(map(str, seeds))} per case, mean ± standard deviation; metrics from "
        "the 5 ms encoder samples).\n\n"
        + table
        + "\n"
        + gap_table
        + "\n"
        + analysis(gaps, means, chapter2)
        + "\n![measured error per bench](future_testbed.png)\n"
    )
    (out / "report.md").write_text(report)
    return table + "\n" + gap_table
