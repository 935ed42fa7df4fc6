"""`seacd bench`: files written, rows per (scenario, strategy), skipped and
failed pairs reported as rows, best values marked. Tiny runs (2 s)."""

from __future__ import annotations

import csv
import sys

import pytest
from pydrake.systems.framework import BasicVector, LeafSystem

from seacd_drake.cli.main import main
from seacd_drake.controllers import STRATEGIES
from seacd_drake.report.tables import mark_best
from seacd_drake.studies import bench

TINY = ["--set", "duration=2", "--set", "metrics_window=0.8"]


class _ReadsUnknownSignal(LeafSystem):
    """A strategy reading a signal no diagram provides: builders reject it."""

    def __init__(self) -> None:
        super().__init__()
        self.DeclareVectorInputPort("no_such_signal", BasicVector(1))
        self.DeclareVectorOutputPort(
            "damper_command", 1, lambda context, out: out.SetAtIndex(0, 2.0)
        )


def _broken_factory(setup):
    raise RuntimeError("factory exploded")


def _exiting_factory(setup):
    # what pydrake does on a failed DRAKE_DEMAND: SystemExit, not an Exception
    raise SystemExit("Failure at simulator.cc:838 in IntegrateContinuousState()")


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_bench_writes_its_files_with_two_workers(tmp_path, capsys):
    out = tmp_path / "bench"
    code = main(
        [
            "bench",
            "--out",
            str(out),
            "--scenario",
            "ideal",
            "--strategy",
            "passive",
            "--strategy",
            "bang-bang",
            "--workers",
            "2",
            *TINY,
        ]
    )
    assert code == 0
    rows = _rows(out / "results.csv")
    assert [(r["scenario"], r["strategy"], r["status"]) for r in rows] == [
        ("ideal", "passive", "ok"),
        ("ideal", "bang-bang", "ok"),
    ]
    # ISE and effort side by side in every row; passive uses no damping
    assert all(r["ise_deg2s"] and r["damping_effort_s"] for r in rows)
    assert float(rows[0]["damping_effort_s"]) == 0.0
    assert float(rows[1]["damping_effort_s"]) > 0.0
    for name in [
        "results.md",
        "figures/ideal_response.png",
        "figures/ideal_bars.png",
        "figures/tradeoff.png",
        "diagrams/ideal_passive.dot",
        "diagrams/ideal_bang-bang.dot",
    ]:
        assert (out / name).stat().st_size > 0, name
    assert "digraph" in (out / "diagrams/ideal_bang-bang.dot").read_text()
    table = (out / "results.md").read_text()
    printed = capsys.readouterr()
    assert table in printed.out  # the table is printed at the end, progress on stderr
    assert "bench: 2 runs, about" in printed.err and "bench 2/2 [" in printed.err
    # the passive SEA has the lowest effort (0), marked in bold
    passive_line = next(line for line in table.splitlines() if "| passive |" in line)
    assert "**0**" in passive_line


def test_rejected_and_failing_pairs_are_rows_not_crashes(tmp_path, monkeypatch):
    monkeypatch.setitem(STRATEGIES, "reads-unknown", lambda setup: _ReadsUnknownSignal())
    monkeypatch.setitem(STRATEGIES, "broken", _broken_factory)
    monkeypatch.setitem(STRATEGIES, "exits", _exiting_factory)
    report = bench.run_bench(
        tmp_path,
        scenarios=["ideal"],
        strategies=["passive", "reads-unknown", "broken", "exits"],
        overrides=["duration=1.5", "metrics_window=0.4"],
        workers=1,
        progress=False,
    )
    status = {o.case.strategy: o.status for o in report.outcomes}
    assert status == {
        "passive": "ok",
        "reads-unknown": "skipped",
        "broken": "error",
        "exits": "error",
    }
    skipped = next(o for o in report.outcomes if o.status == "skipped")
    assert "no_such_signal" in skipped.row["error"]
    errors = [o.row["error"] for o in report.outcomes if o.status == "error"]
    assert "factory exploded" in errors[0] and errors[1].startswith("SystemExit: Failure at")
    assert "Skipped" in report.table and "Failed" in report.table
    assert [r["status"] for r in _rows(tmp_path / "results.csv")] == [
        "ok",
        "skipped",
        "error",
        "error",
    ]


def test_bad_bench_input_exits_2(tmp_path, capsys):
    assert main(["bench", "--out", str(tmp_path), "--set", "nope=1"]) == 2
    assert main(["bench", "--out", str(tmp_path), "--set", "b_high=-1"]) == 2
    assert main(["bench", "--out", str(tmp_path), "--strategy", "nope"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and "b_high" in err[1] and "nope" in err[2]


def test_plan_covers_every_registered_pair():
    from seacd_drake.scenarios import SCENARIOS

    cases = bench.plan()
    assert {(c.scenario, c.strategy) for c in cases} == {
        (kind, name) for kind in SCENARIOS for name in STRATEGIES
    }


def test_mark_best_marks_lowest_per_group_ties_and_skips_missing():
    rows = [
        {"g": "a", "ise_deg2s": 3.0, "damper_energy_j": 1.0, "ringing_time_s": None},
        {"g": "a", "ise_deg2s": 1.0, "damper_energy_j": 9.0, "ringing_time_s": 2.0},
        {"g": "a", "ise_deg2s": 1.0, "damper_energy_j": 5.0, "ringing_time_s": 3.0},
        {"g": "b", "ise_deg2s": 7.0, "damper_energy_j": 5.0, "ringing_time_s": None},
    ]
    marked = mark_best(rows, ["ise_deg2s", "damper_energy_j", "ringing_time_s"], group="g")
    assert [r["ise_deg2s"] for r in marked] == [3.0, "**1**", "**1**", "**7**"]
    assert [r["damper_energy_j"] for r in marked] == [1.0, 9.0, 5.0, 5.0]  # no direction
    assert [r["ringing_time_s"] for r in marked] == [None, "**2**", 3.0, None]
    assert rows[1]["ise_deg2s"] == 1.0  # the input is not modified


if __name__ == "__main__":
    raise SystemExit(pytest.main([__file__, "-q"]))


def test_full_adds_the_offline_optimum_curve_when_its_module_exists(tmp_path, monkeypatch):
    """A stand-in optimal module (the real one is slow): bench --full asks it
    for one point per budget and writes optimum.csv; every budget is a row,
    a failing one says why."""
    import types

    from seacd_drake.scenarios import field_index, scenario_class

    calls = []

    class _Result:
        def __init__(self, budget):
            self.budget = budget

        def summary(self):
            return {"damping_effort_s": self.budget, "ise_deg2s": 1000.0 / (1 + self.budget)}

    def optimal_schedule(scenario):
        from seacd_drake.scenarios import flat_dict

        calls.append(flat_dict(scenario).get("effort_budget"))
        return _Result(calls[-1])

    fake = types.ModuleType("seacd_drake.studies.optimal")
    fake.optimal_schedule = optimal_schedule
    monkeypatch.setitem(sys.modules, "seacd_drake.studies.optimal", fake)
    # once imported, the real module is also an attribute of the package
    import seacd_drake.studies

    monkeypatch.setattr(seacd_drake.studies, "optimal", fake, raising=False)
    assert bench.optimum_available()
    bench.run_bench(
        tmp_path,
        scenarios=["ideal"],
        strategies=["passive"],
        overrides=["duration=1.5", "metrics_window=0.4"],
        full=True,
        workers=1,
        progress=False,
    )
    rows = _rows(tmp_path / "optimum.csv")
    assert [float(r["budget_s"]) for r in rows] == list(bench.OPTIMUM_BUDGETS)
    if "effort_budget" in field_index(scenario_class("ideal")):
        assert all(r["status"] == "ok" for r in rows)
        assert [float(r["damping_effort_s"]) for r in rows] == list(bench.OPTIMUM_BUDGETS)
    else:  # the field arrives with the MPC: until then each budget is an error row
        assert all(r["status"] == "error" and "effort_budget" in r["error"] for r in rows)
    assert (tmp_path / "figures" / "tradeoff.png").stat().st_size > 0
