"""Collision-safety study: is the SEA-CD as safe as an SEA?

``seacd reproduce impact --out DIR``: the impact scenario (an obstacle in the
arm's way, :mod:`seacd_drake.scenarios.impact`) in three cases,

* mid-swing: obstacle at 60°, the thesis' 20 ms move (motor at rest when
  the arm arrives; the damper decides how fast the arm is flung at it);
* overshoot: obstacle at 140°, past the motor's 120° (bang-bang damps here);
* slow move: obstacle at 60°, a 0.5 s move (the motor still drives into it),

for every damper strategy, a locked damper at ``b_high = 200``, the locked
and the trajectory-aware strategies with the collision reflex, and a stiff
joint (``k = 1e6``: the spring made rigid) as the reference the thesis
compares with. Writes ``impact_table.md`` / ``.csv``, ``impact.png``, the
linear analysis of the ideal scenario (``bode.png``) and ``analysis.md``, a
README section with every figure produced here.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from seacd_drake.report.labels import columns
from seacd_drake.report.tables import markdown, to_csv

CASES: list[tuple[str, tuple[str, ...]]] = [
    ("mid-swing (60°, 20 ms move)", ("obstacle_deg=60",)),
    ("overshoot (140°, 20 ms move)", ("obstacle_deg=140",)),
    ("slow move (60°, 0.5 s move)", ("obstacle_deg=60", "move_time=0.5")),
]

#: strategies in this order when registered (mpc joins when it exists)
STRATEGY_ORDER = ("passive", "bang-bang", "trajectory-aware", "clipped-lqr", "mpc", "locked")

#: extra rows: (label, strategy, overrides)
EXTRA_ROWS: list[tuple[str, str, tuple[str, ...]]] = [
    ("locked, b_high 200", "locked", ("b_high=200",)),
    ("locked + reflex", "locked", ("collision_reflex=true",)),
    ("trajectory-aware + reflex", "trajectory-aware", ("collision_reflex=true",)),
    ("stiff joint (k = 1e6)", "locked", ("k=1e6",)),
]

COLUMNS = [
    ("case", "case"),
    ("label", "strategy"),
    *columns(
        [
            "impact_speed_deg_s",
            "peak_contact_torque_nm",
            "contact_energy_j",
            "press_torque_nm",
            "contacts",
            "peak_joint_torque_nm",
            "damping_effort_s",
        ]
    ),
]

COMMAND = "seacd reproduce impact --out docs/analysis"


def rows_plan(overrides: Sequence[str] = ()) -> list[tuple[str, str, str, tuple[str, ...]]]:
    """(case, label, strategy, overrides) of every run."""
    from seacd_drake.controllers import STRATEGIES

    strategies = [s for s in STRATEGY_ORDER if s in STRATEGIES]
    plan = []
    for case, case_overrides in CASES:
        for name in strategies:
            plan.append((case, name, name, (*case_overrides, *overrides)))
        for label, name, extra in EXTRA_ROWS:
            if name in STRATEGIES:
                plan.append((case, label, name, (*case_overrides, *extra, *overrides)))
    return plan


def run_study(overrides: Sequence[str] = (), workers: int = 2):
    """Every run of the study: (rows, outcomes) in plan order."""
    from seacd_drake.report.progress import ProgressBar, estimate_s, typical_run_s
    from seacd_drake.studies.bench import BenchCase, execute

    plan = rows_plan(overrides)
    cases = [
        BenchCase("impact", strategy, over, variant=f"{case} / {label}")
        for case, label, strategy, over in plan
    ]
    bar = ProgressBar(
        len(cases),
        "reproduce impact",
        workers=workers,
        expected_s=estimate_s([typical_run_s("impact", c.strategy) for c in cases], workers),
    )

    def progress(outcome) -> None:
        bar.advance(f"{outcome.case.variant}: {outcome.status}")

    try:
        outcomes = execute(cases, workers, progress)
    finally:
        bar.close()
    rows = []
    for (case, label, _, _), outcome in zip(plan, outcomes, strict=True):
        rows.append({"case": case, "label": label, **outcome.row})
    return rows, outcomes


def _ratio(rows, case: str, label: str, reference: str = "passive") -> float | None:
    def peak(name):
        for r in rows:
            if r["case"] == case and r["label"] == name:
                return r.get("peak_contact_torque_nm")
        return None

    a, b = peak(label), peak(reference)
    return None if a is None or not b else a / b


def plot_impact(rows, outcomes, path: Path) -> Path:
    """Contact torque over time in the mid-swing case, and peaks per case."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from seacd_drake.metrics.trace import resample
    from seacd_drake.report.labels import label
    from seacd_drake.report.plots import save_figure
    from seacd_drake.report.styles import styles_for

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.6))
    first = CASES[0][0]
    shown = (
        "passive",
        "bang-bang",
        "trajectory-aware",
        "clipped-lqr",
        "mpc",
        "locked",
        "locked, b_high 200",
        "locked + reflex",
    )
    drawn = [
        (row, outcome)
        for row, outcome in zip(rows, outcomes, strict=True)
        if row["case"] == first and row["label"] in shown and outcome.trace is not None
    ]
    # each line in its strategy's style ("locked, b_high 200" is a locked shade)
    bases = [row["label"].split(",")[0].split(" +")[0] for row, _ in drawn]
    for (row, outcome), style in zip(drawn, styles_for(bases), strict=True):
        c = resample(outcome.trace, ["contact_torque"], 2e-4)
        keep = (c["t"] >= 1.0) & (c["t"] <= 1.6)
        ax1.plot(c["t"][keep], c["contact_torque"][keep], **style.line(), label=row["label"])
    ax1.set_title(f"{first}: torque on the obstacle")
    ax1.set_xlabel("time (s)")
    ax1.set_ylabel("contact torque (N·m)")  # a trace, not a metric key
    ax1.grid(alpha=0.3)
    ax1.legend(fontsize=7)
    labels = list(dict.fromkeys(r["label"] for r in rows))
    width = 0.8 / len(CASES)
    x = np.arange(len(labels))
    marks = []
    for i, (case, _) in enumerate(CASES):
        peaks = [
            next(
                (
                    r.get("peak_contact_torque_nm")
                    for r in rows
                    if r["case"] == case and r["label"] == lab
                ),
                None,
            )
            for lab in labels
        ]
        at = x + (i - (len(CASES) - 1) / 2) * width
        ax2.bar(at, [p if p else np.nan for p in peaks], width, label=case)
        # a log axis cannot draw 0 (no contact) or a missing run: say which
        marks += [(a, "0" if p == 0 else "n/a") for a, p in zip(at, peaks, strict=True) if not p]
    ax2.set_yscale("log")
    for a, text in marks:
        ax2.annotate(text, (a, 0.01), xycoords=("data", "axes fraction"), ha="center", fontsize=6)
    ax2.set_xticks(x, labels, rotation=35, ha="right", fontsize=8)
    ax2.set_ylabel(f"{label('peak_contact_torque_nm')}, log scale")
    ax2.set_title("peak contact torque per strategy")
    ax2.grid(alpha=0.3, axis="y")
    ax2.legend(fontsize=7)
    return save_figure(fig, path, dpi=90)


def _value(rows, case: str, label: str, key: str):
    for row in rows:
        if row["case"] == case and row["label"] == label:
            return row.get(key)
    return None


def _findings(rows) -> list[str]:
    """What the table says about the thesis' claim, numbers from the rows."""
    first, overshoot, slow = (c for c, _ in CASES)

    def v(case, label, key, fmt="{:.0f}"):
        value = _value(rows, case, label, key)
        return "-" if value is None else fmt.format(value)

    def ratio(case, label, ref="passive"):
        value = _ratio(rows, case, label, ref)
        return "-" if value is None else f"{value:.2f}"

    stiff = "stiff joint (k = 1e6)"
    return [
        "What this measures (every number from the table above):",
        "",
        f"- {first}: the damper decides how fast the arm is flung at the obstacle. "
        f"Impact speed {v(first, 'passive', 'impact_speed_deg_s')} deg/s passive, "
        f"{v(first, 'locked', 'impact_speed_deg_s')} locked (b = b0 + 50), "
        f"{v(first, 'locked, b_high 200', 'impact_speed_deg_s')} at b0 + 200, "
        f"{v(first, stiff, 'impact_speed_deg_s')} for the stiff joint; peak contact "
        f"torque {ratio(first, 'locked')}x, {ratio(first, 'locked, b_high 200')}x and "
        f"{ratio(first, stiff)}x the SEA's: high damping moves the joint towards the "
        "stiff one as b grows.",
        f"- The static press afterwards is the spring's: "
        f"{v(first, 'passive', 'press_torque_nm')} N·m with any damper "
        f"(k times the 60° the motor is past the obstacle), "
        f"{v(first, stiff, 'press_torque_nm')} N·m for the stiff joint.",
        f"- {slow}: the arm is dragged at the motor's speed either way; damping "
        f"changes the peak by {ratio(slow, 'locked')}x (b0 + 50) and "
        f"{ratio(slow, 'locked, b_high 200')}x (b0 + 200); the stiff joint: "
        f"{ratio(slow, stiff)}x.",
        f"- {overshoot}: bang-bang damps after the crossing, towards a motor at "
        f"rest, which brakes the arm: {ratio(overshoot, 'bang-bang')}x the SEA's peak.",
        f"- Reflex: releasing the damper 5 ms into the contact gives "
        f"{ratio(first, 'locked + reflex', 'locked')}x (mid-swing) and "
        f"{ratio(slow, 'locked + reflex', 'locked')}x (slow move) the locked "
        "damper's peak. In mid-swing the motor is at rest when the arm arrives, so "
        "the damper was braking the arm; and the first peak comes within a quarter "
        "contact period (about 25 ms) of the impact, little later than the release.",
    ]


def _section(rows, modal_table: str, out: Path, still: bool = False) -> str:
    first, overshoot, slow = (c for c, _ in CASES)

    def r(case, label, ref="passive"):
        value = _ratio(rows, case, label, ref)
        if value is None:
            return "-"
        return "no contact" if value == 0 else f"{value:.2f}"

    lines = [
        "## Linear analysis and collision safety",
        "",
        f"Produced by `{COMMAND}` (every number and figure below).",
        "",
        "### Modes of the ideal scenario (`seacd analyze --scenario ideal`)",
        "",
        "Drake `Linearize` of the plant in slip, damper fixed. Natural frequency",
        "sqrt(λ1·λ2), damping ratio −(λ1+λ2)/(2ωn); peaks of motor motion → arm-motor",
        "error and external torque → arm angle.",
        "",
        modal_table.rstrip(),
        "",
        "![Bode](bode.png)",
        "",
        "### Impact (`seacd run --scenario impact`)",
        "",
        "An obstacle (contact spring 2e4 N·m/rad, damping 63 N·m·s/rad, a witness-",
        "located contact mode) in the arm's way. Peak contact torque is rebuilt",
        "between integration steps (Hermite); contact energy is the work the arm does",
        "on the obstacle while pressing into it.",
        "",
        markdown(rows, COLUMNS).rstrip(),
        "",
        "![impact](impact.png)",
        "",
        "Peak contact torque relative to the passive SEA:",
        "",
        "| case | locked (b0+50) | locked (b0+200) | trajectory-aware | stiff joint |",
        "|---|---|---|---|---|",
    ]
    for case in (first, overshoot, slow):
        lines.append(
            f"| {case} | {r(case, 'locked')} | {r(case, 'locked, b_high 200')} | "
            f"{r(case, 'trajectory-aware')} | {r(case, 'stiff joint (k = 1e6)')} |"
        )
    lines += [
        "",
        "Collision reflex (release the damper 5 ms after contact), peak relative to",
        "the same strategy without it:",
        "",
        "| case | locked + reflex / locked | trajectory-aware + reflex / trajectory-aware |",
        "|---|---|---|",
    ]
    for case in (first, overshoot, slow):
        lines.append(
            f"| {case} | {r(case, 'locked + reflex', 'locked')} | "
            f"{r(case, 'trajectory-aware + reflex', 'trajectory-aware')} |"
        )
    lines += ["", *_findings(rows)]
    lines += [
        "",
        "### Animation (`seacd animate`)",
        "",
        "`seacd animate --scenario impact --strategy passive --out impact.html` writes",
        "a self-contained Meshcat page (motor hub and marker, spring coils along the",
        "arc from motor to arm, arm, obstacle with a red marker during contact).",
    ]
    if still:
        lines += ["", "![animation still, 1.4 s into the page](animation.png)"]
    text = "\n".join(lines) + "\n"
    (out / "analysis.md").write_text(text)
    return text


def reproduce_impact(out: Path, overrides: list[str]) -> str:
    """The study (see module doc); returns the Markdown impact table."""
    from seacd_drake.analysis.linearization import analyze
    from seacd_drake.report.frequency_plots import plot_bode
    from seacd_drake.report.modes_table import modes_markdown as modal_markdown
    from seacd_drake.scenarios import make_scenario

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    analysis = analyze(make_scenario("ideal"))
    plot_bode(analysis, out / "bode.png")
    rows, outcomes = run_study(overrides)
    table = markdown(rows, COLUMNS)
    (out / "impact_table.md").write_text(table)
    (out / "impact_table.csv").write_text(to_csv(rows, [k for k, _ in COLUMNS]))
    plot_impact(rows, outcomes, out / "impact.png")
    shot = _animation_still(out / "animation.png")
    _section(rows, modal_markdown(analysis), out, shot is not None)
    return table


def _animation_still(png: Path) -> Path | None:
    """A still of ``seacd animate --scenario impact --strategy passive`` 1.4 s
    into its page (headless Chromium, if installed)."""
    import tempfile

    from seacd_drake.report.animation import record_html, screenshot
    from seacd_drake.scenarios import make_scenario
    from seacd_drake.simulation.experiment import simulate

    run = simulate(make_scenario("impact", overrides=["duration=3"]), "passive")
    with tempfile.TemporaryDirectory() as tmp:
        html, _ = record_html(run, Path(tmp) / "impact.html")
        return screenshot(html, png, at_seconds=1.4)
