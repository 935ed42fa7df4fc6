"""The impact study's plan and its generated section (the runs themselves are
the study command's job; each kind of run is tested in test_impact.py)."""

from __future__ import annotations

from pathlib import Path

from seacd_drake.controllers import STRATEGIES
from seacd_drake.scenarios import make_scenario
from seacd_drake.studies.reproduce import STUDIES
from seacd_drake.studies.reproduce.impact import CASES, EXTRA_ROWS, _section, rows_plan


def test_plan_covers_every_case_strategy_and_extra_row():
    plan = rows_plan(["b0=3"])
    labels = {label for _, label, _, _ in plan}
    for name in ("passive", "locked", "bang-bang", "trajectory-aware", "clipped-lqr"):
        assert name in labels
    if "mpc" in STRATEGIES:
        assert "mpc" in labels
    assert {label for label, _, _ in EXTRA_ROWS} <= labels
    assert {case for case, _, _, _ in plan} == {c for c, _ in CASES}
    for _, _, strategy, overrides in plan:
        assert strategy in STRATEGIES and overrides[-1] == "b0=3"
        make_scenario("impact", overrides=overrides)  # every row is valid input
    assert "impact" in STUDIES


def test_section_reports_ratios_from_the_rows(tmp_path: Path):
    rows = []
    for case, _ in CASES:
        for label, peak in (
            ("passive", 100.0),
            ("locked", 150.0),
            ("locked, b_high 200", 400.0),
            ("trajectory-aware", 150.0),
            ("stiff joint (k = 1e6)", 2000.0),
            ("locked + reflex", 120.0),
            ("trajectory-aware + reflex", 150.0),
        ):
            rows.append({"case": case, "label": label, "peak_contact_torque_nm": peak})
    text = _section(rows, "| modal |\n", tmp_path, still=False)
    assert (tmp_path / "analysis.md").read_text() == text
    assert f"| {CASES[0][0]} | 1.50 | 4.00 | 1.50 | 20.00 |" in text
    assert f"| {CASES[0][0]} | 0.80 | 1.00 |" in text
    assert "animation.png" not in text
