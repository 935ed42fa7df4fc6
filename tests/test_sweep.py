"""`seacd sweep`: the same rows on every backend, resume after an
interruption, failures as rows, deterministic sampling, spec checking.
Runs are tiny (1.6 s simulated, about 0.3 s wall each)."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

from seacd_drake.cli.main import main
from seacd_drake.scenarios import ConfigError
from seacd_drake.studies import sweep

TINY = {"duration": 1.6, "metrics_window": 0.5}


def _spec(grid=None, random=None, strategies=("bang-bang",)):
    data = {"scenario": "ideal", "strategies": list(strategies), "set": dict(TINY)}
    if grid:
        data["grid"] = grid
    if random:
        data["random"] = random
    return sweep.parse_spec(data)


def _reproducible(rows):
    """Rows without the timing columns, sorted by run id."""
    return sorted(
        ({k: v for k, v in r.items() if k not in sweep.TIMING_COLUMNS} for r in rows),
        key=lambda r: r["run_id"],
    )


def test_two_point_sweep_gives_the_same_rows_locally_with_processes_and_on_dask(tmp_path):
    pytest.importorskip("distributed")  # in the test extra: installed in CI
    spec = _spec(grid={"b_high": [20, 100]})
    local = sweep.run_sweep(spec, tmp_path / "local.csv", workers=1, progress=False)
    procs = sweep.run_sweep(spec, tmp_path / "procs.csv", workers=2, progress=False)
    dask = sweep.run_sweep(
        spec, tmp_path / "dask.csv", workers=2, scheduler="local", progress=False
    )
    assert local.ran == procs.ran == dask.ran == 2 and local.complete
    files = [sweep.read_rows(tmp_path / f"{name}.csv") for name in ("local", "procs", "dask")]
    assert [r["run_id"] for r in files[0]] == ["g000-bang-bang", "g001-bang-bang"]
    assert all(r["status"] == "ok" for r in files[0])
    assert [r["b_high"] for r in files[0]] == [20, 100]
    # a stronger damper changes the run: the rows are not trivially equal
    assert files[0][0]["ise_deg2s"] != files[0][1]["ise_deg2s"]
    assert _reproducible(files[0]) == _reproducible(files[1]) == _reproducible(files[2])
    # the files themselves are identical outside the timing columns
    assert _reproducible(local.rows) == _reproducible(files[0])


def test_interrupted_sweep_resumes_without_repeating_or_losing_rows(tmp_path, monkeypatch):
    spec = _spec(grid={"b_high": [10, 40, 160]}, strategies=("passive", "bang-bang"))
    reference = sweep.run_sweep(spec, tmp_path / "reference.csv", workers=1, progress=False)
    assert reference.ran == 6

    out = tmp_path / "interrupted.csv"
    real_run_task = sweep.run_task
    calls = []

    def interrupted_on_third(task):
        calls.append(task.run_id)
        if len(calls) == 3:
            raise KeyboardInterrupt  # what Ctrl-C does in the middle of a run
        return real_run_task(task)

    monkeypatch.setattr(sweep, "run_task", interrupted_on_third)
    with pytest.raises(KeyboardInterrupt):
        sweep.run_sweep(spec, out, workers=1, progress=False)
    monkeypatch.setattr(sweep, "run_task", real_run_task)
    assert len(sweep.read_rows(out)) == 2  # the two finished rows were kept

    # an interruption in the middle of writing a row leaves a torn last line
    text = out.read_text()
    out.write_text(text[: text.rstrip("\n").rfind("\n") + 1] + text.splitlines()[-1][:25])
    resumed = sweep.run_sweep(spec, out, workers=2, progress=False)
    assert (resumed.resumed, resumed.ran, resumed.total) == (1, 5, 6)
    rows = sweep.read_rows(out)
    assert [r["run_id"] for r in rows] == sorted({r["run_id"] for r in rows})  # no repeats
    assert _reproducible(rows) == _reproducible(reference.rows)  # none lost or changed

    again = sweep.run_sweep(spec, out, workers=2, progress=False)
    assert (again.resumed, again.ran) == (6, 0)


def test_a_run_that_raises_becomes_an_error_row(tmp_path, monkeypatch):
    # out of range at run time (a bad grid value) ...
    spec = _spec(grid={"b_high": [50, -5]})
    report = sweep.run_sweep(spec, tmp_path / "bad.csv", workers=2, progress=False)
    rows = {r["b_high"]: r for r in report.rows}
    assert rows[50]["status"] == "ok" and rows[50]["error"] is None
    assert rows[-5]["status"] == "error" and "b_high = -5" in rows[-5]["error"]
    assert report.complete and report.failed == 1

    # ... and an exception from inside the simulation
    import seacd_drake.simulation.experiment as experiment

    def boom(scenario, strategy):
        if scenario.damper.b_high > 60:
            raise RuntimeError("solver exploded")
        return real_simulate(scenario, strategy)

    real_simulate = experiment.simulate
    monkeypatch.setattr(experiment, "simulate", boom)
    report = sweep.run_sweep(
        _spec(grid={"b_high": [50, 70]}), tmp_path / "boom.csv", workers=1, progress=False
    )
    assert [(r["status"], r["error"]) for r in report.rows] == [
        ("ok", None),
        ("error", "RuntimeError: solver exploded"),
    ]
    retried = sweep.run_sweep(
        _spec(grid={"b_high": [50, 70]}),
        tmp_path / "boom.csv",
        workers=1,
        progress=False,
        retry_errors=True,
    )
    assert (retried.resumed, retried.ran) == (1, 1)


def test_random_samples_are_seeded_paired_and_independent_of_count():
    fields = {
        "Jl": {"scale": [0.8, 1.2]},
        "k": {"range": [64.0, 96.0]},
        "hold_window": {"choices": [0.2, 0.4]},
        "b_high": {"log_range": [10, 200]},
    }
    small = sweep.expand(
        _spec(random={"count": 3, "seed": 7, "fields": fields}, strategies=("passive", "bang-bang"))
    )
    large = sweep.expand(
        _spec(random={"count": 5, "seed": 7, "fields": fields}, strategies=("passive", "bang-bang"))
    )
    other = sweep.expand(
        _spec(random={"count": 3, "seed": 8, "fields": fields}, strategies=("passive", "bang-bang"))
    )
    assert small == large[:6]  # sample i does not depend on the count
    assert [t.params for t in small] != [t.params for t in other]
    assert small[0].params == small[1].params  # strategies share each sample
    for task in large:
        p = dict(task.params)
        assert 4.0 <= p["Jl"] <= 6.0 and 64.0 <= p["k"] <= 96.0  # Jl default 5
        assert p["hold_window"] in (0.2, 0.4) and 10 <= p["b_high"] <= 200
    assert [t.run_id for t in small[:2]] == ["s0000-bang-bang", "s0000-passive"]


def test_a_file_of_another_spec_is_refused(tmp_path):
    out = tmp_path / "rows.csv"
    sweep.run_sweep(_spec(grid={"b_high": [20]}), out, workers=1, progress=False)
    with pytest.raises(ConfigError, match="another spec"):
        sweep.run_sweep(_spec(grid={"b_high": [30]}), out, workers=1, progress=False)


def test_parquet_output_and_its_missing_dependency_message(tmp_path, monkeypatch):
    pytest.importorskip("pyarrow")
    report = sweep.run_sweep(
        _spec(grid={"b_high": [20]}), tmp_path / "rows.parquet", workers=1, progress=False
    )
    rows = sweep.read_rows(tmp_path / "rows.parquet")
    assert _reproducible(rows) == _reproducible(report.rows)
    assert not (tmp_path / "rows.parquet.partial.jsonl").exists()
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    with pytest.raises(ConfigError, match=r"pip install 'seacd-drake\[sweep\]'"):
        sweep.open_rows(tmp_path / "other.parquet")


@pytest.mark.parametrize(
    "data, message",
    [
        ({"scenario": "nope", "grid": {"b_high": [1]}}, "scenario = 'nope' is unknown"),
        ({"scenario": "ideal", "grid": {"nope": [1]}}, "grid field 'nope' is unknown"),
        (
            {"scenario": "ideal", "strategies": ["nope"], "grid": {"b_high": [1]}},
            "strategy = 'nope' is unknown",
        ),
        ({"scenario": "ideal"}, "needs a grid or a random sample"),
        ({"scenario": "ideal", "grid": {"b_high": []}}, "non-empty list"),
        (
            {"scenario": "ideal", "random": {"count": 0, "fields": {"k": {"range": [1, 2]}}}},
            "count = 0 is out of range",
        ),
        (
            {"scenario": "ideal", "random": {"count": 2, "fields": {"k": {"range": [3, 2]}}}},
            "low <= high",
        ),
        (
            {"scenario": "ideal", "random": {"count": 2, "fields": {"k": {"gauss": [3, 2]}}}},
            "one of range, scale",
        ),
        ({"scenario": "ideal", "set": {"b_high": -1}, "grid": {"k": [1]}}, "b_high = -1"),
    ],
)
def test_bad_specs_name_what_is_wrong(data, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace("[", r"\[")):
        sweep.parse_spec(data)


def test_cli_sweep_writes_rows_and_box_plots(tmp_path, capsys):
    spec = tmp_path / "spec.yaml"
    spec.write_text(
        "scenario: ideal\nstrategies: [passive]\n"
        "set: {duration: 1.6, metrics_window: 0.5}\n"
        "random: {count: 2, seed: 1, fields: {k: {scale: [0.8, 1.2]}}}\n"
    )
    out = tmp_path / "rows.csv"
    assert (
        main(
            [
                "sweep",
                str(spec),
                "--out",
                str(out),
                "--workers",
                "1",
                "--plot",
                str(tmp_path / "box.png"),
            ]
        )
        == 0
    )
    captured = capsys.readouterr()
    assert f"wrote {out}" in captured.err and "runs/s" in captured.err
    # the summary table: one line per strategy, median [5 %, 95 %] of 2 runs
    table = captured.out.strip().splitlines()
    assert len(table) == 3 and table[0].startswith("| strategy | runs | failed | ISE")
    assert table[2].startswith("| passive | 2 | 0 | ") and " [" in table[2]
    assert len(sweep.read_rows(out)) == 2 and (tmp_path / "box.png").stat().st_size > 0
    assert main(["sweep", str(tmp_path / "missing.yaml")]) == 2
    assert main(["sweep", str(spec), "--out", str(tmp_path / "rows.txt")]) == 2
    assert main(["sweep", str(spec), "--out", str(out), "--scheduler", "udp://x"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 3 and "cannot be read" in lines[0] and ".csv or .parquet" in lines[1]


def test_shipped_example_specs_are_valid():
    from pathlib import Path

    specs = sorted((Path(__file__).parents[1] / "examples" / "sweeps").glob("*.yaml"))
    assert specs
    for path in specs:
        assert sweep.expand(sweep.load_spec(path)), path


def test_an_existing_dask_cluster_by_address_gives_the_same_rows(tmp_path):
    distributed = pytest.importorskip("distributed")
    spec = _spec(grid={"b_high": [20, 100]})
    local = sweep.run_sweep(spec, tmp_path / "local.csv", workers=1, progress=False)
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://127.0.0.1:")
        remote = sweep.run_sweep(spec, tmp_path / "remote.csv", scheduler=address, progress=False)
    assert remote.complete
    assert _reproducible(sweep.read_rows(tmp_path / "remote.csv")) == _reproducible(local.rows)


def test_a_pair_the_builder_rejects_is_a_skipped_row(tmp_path, monkeypatch):
    from pydrake.systems.framework import BasicVector, LeafSystem

    from seacd_drake.controllers import STRATEGIES

    class ReadsUnknown(LeafSystem):
        def __init__(self):
            super().__init__()
            self.DeclareVectorInputPort("no_such_signal", BasicVector(1))
            self.DeclareVectorOutputPort(
                "damper_command", 1, lambda context, out: out.SetAtIndex(0, 2.0)
            )

    monkeypatch.setitem(STRATEGIES, "reads-unknown", lambda setup: ReadsUnknown())
    spec = _spec(grid={"b_high": [20]}, strategies=("passive", "reads-unknown"))
    report = sweep.run_sweep(spec, tmp_path / "rows.csv", workers=1, progress=False)
    status = {r["strategy"]: (r["status"], r["error"]) for r in report.rows}
    assert status["passive"] == ("ok", None)
    assert status["reads-unknown"][0] == "skipped"
    assert "no_such_signal" in status["reads-unknown"][1]
    assert report.failed == 0 and report.complete
    assert "reads-unknown" not in sweep.summarize(report.rows, spec)


def test_sigterm_stops_a_sweep_like_ctrl_c_and_it_resumes(tmp_path):
    import os
    import signal
    import subprocess
    import time

    spec = tmp_path / "spec.yaml"
    spec.write_text(
        "scenario: ideal\nstrategies: [passive]\n"
        "set: {duration: 1.6, metrics_window: 0.5}\n"
        "random: {count: 16, seed: 3, fields: {k: {scale: [0.8, 1.2]}}}\n"
    )
    out = tmp_path / "rows.csv"
    seacd = os.path.join(os.path.dirname(sys.executable), "seacd")
    proc = subprocess.Popen(
        [seacd, "sweep", str(spec), "--out", str(out), "--workers", "2"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    deadline = time.monotonic() + 60
    while not (out.exists() and out.read_text().count("\n") >= 3):
        assert time.monotonic() < deadline and proc.poll() is None
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and b"interrupted" in err
    kept = sweep.read_rows(out)
    assert 2 <= len(kept) < 16
    resumed = sweep.run_sweep(sweep.load_spec(spec), out, workers=2, progress=False)
    assert (resumed.resumed, resumed.ran) == (len(kept), 16 - len(kept))
    ids = [r["run_id"] for r in sweep.read_rows(out)]
    assert ids == [f"s{i:04d}-passive" for i in range(16)]


@pytest.mark.parametrize(
    "spec_path",
    sorted((Path(__file__).resolve().parents[1] / "examples" / "sweeps").glob("*.yaml")),
    ids=lambda p: p.name,
)
def test_every_shipped_spec_is_valid_and_every_run_builds_a_scenario(spec_path):
    """The example specs parse, and every run's overrides (fixed, grid and
    sampled values) make a valid scenario of the spec's kind."""
    from seacd_drake.scenarios import make_scenario

    spec = sweep.load_spec(spec_path)
    tasks = sweep.expand(spec)
    points = math.prod(len(values) for _, values in spec.grid)
    assert len(tasks) == len(spec.strategies) * max(spec.count, 1) * points
    for task in tasks[:: max(1, len(tasks) // 50)]:
        make_scenario(task.scenario, overrides=list(task.overrides))
