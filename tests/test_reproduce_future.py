"""``seacd reproduce future-testbed``: the gap arithmetic by hand, and one
short run of the whole study (one seed, 1.6 s test-bed runs)."""

from __future__ import annotations

import pytest

from seacd_drake.studies.reproduce.future_testbed import BENCHES, gap_rows, reproduce_future_testbed


def _means(values: dict[str, tuple[float, float, float, float]]) -> dict:
    """bench -> (SEA error, SEA ringing, SEA-CD error, SEA-CD ringing)."""
    out = {}
    for label, (se, sr, ce, cr) in values.items():
        out[(label, "SEA")] = {"max_overshoot_deg": se, "ringing_time_s": sr}
        out[(label, "SEA-CD")] = {"max_overshoot_deg": ce, "ringing_time_s": cr}
    return out


def test_gap_rows_by_hand():
    labels = [b[0] for b in BENCHES]
    means = _means(
        {
            labels[0]: (60.0, 4.0, 30.0, 2.0),  # cuts 50 %, 50 %
            labels[1]: (40.0, 4.0, 16.0, 1.6),  # 60 %, 60 %
            labels[2]: (20.0, 2.0, 4.0, 0.2),  # 80 %, 90 %
            labels[3]: (60.0, 4.0, 36.0, 2.4),
        }
    )  # 40 %, 40 %
    chapter2 = {
        "sea_overshoot": 100.0,
        "cd_overshoot": 30.0,  # 70 %
        "sea_ringing": 10.0,
        "cd_ringing": 1.0,
    }  # 90 %
    rows = {r["bench"]: r for r in gap_rows(means, chapter2)}
    assert rows[labels[0]]["error_gap_closed"] == pytest.approx(0.0)
    assert rows[labels[1]]["error_reduction"] == pytest.approx(0.6)
    assert rows[labels[1]]["error_gap_closed"] == pytest.approx(0.5)  # 10 of 20 points
    assert rows[labels[1]]["ringing_gap_closed"] == pytest.approx(0.25)  # 10 of 40
    assert rows[labels[2]]["error_gap_closed"] == pytest.approx(1.5)
    assert rows[labels[2]]["error_vs_thesis_sea"] == pytest.approx(1 - 4.0 / 60.0)
    assert rows[labels[2]]["ringing_vs_thesis_sea"] == pytest.approx(1 - 0.2 / 4.0)
    assert rows[labels[3]]["error_gap_closed"] == pytest.approx(-0.5)
    measured = rows["thesis, measured (chapter 4)"]
    assert measured["error_reduction"] == pytest.approx(1 - 40 / 65)
    assert measured["ringing_reduction"] == pytest.approx(0.75)


def test_the_study_writes_its_tables_report_and_figure(tmp_path):
    table = reproduce_future_testbed(tmp_path, ["duration=1.6", "move_start=0.3"], seeds=(0,))
    for name in (
        "table.md",
        "table.csv",
        "runs.csv",
        "gap.md",
        "gap.csv",
        "report.md",
        "future_testbed.png",
    ):
        assert (tmp_path / name).stat().st_size > 0
    runs = (tmp_path / "runs.csv").read_text().splitlines()
    assert len(runs) == 1 + len(BENCHES) * 3  # header + bench x case
    assert all(",ok," in line for line in runs[1:])
    for label, _, _ in BENCHES:
        assert f"| {label} | SEA-CD |" in table
    assert "closes" in (tmp_path / "report.md").read_text()
