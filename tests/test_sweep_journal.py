"""The sweep file as a journal: ids and hashes read back as text, a file
that is not a sweep file refused and left as it is, one sweep at a time per
file (a lock), one row per run id, the file rewritten in run order.

Most tests replace ``run_task`` by a pure function of the task, so they
cost no simulation; the hash test runs the real one once."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from seacd_drake.cli.main import main
from seacd_drake.scenarios import ConfigError
from seacd_drake.studies import sweep

TINY = {"duration": 1.6, "metrics_window": 0.5}


def _spec(grid=None, strategies=("passive", "bang-bang")):
    return sweep.parse_spec(
        {
            "scenario": "ideal",
            "strategies": list(strategies),
            "set": dict(TINY),
            "grid": grid or {"b_high": [10, 40, 160]},
        }
    )


def fake_run(task: sweep.SweepTask) -> dict:
    """A row as ``run_task`` makes one, from the task alone: ``b_high`` < 0
    is an error row, the metric a function of the parameters."""
    params = dict(task.params)
    bad = params.get("b_high", 0) < 0
    return {
        "run_id": task.run_id,
        "params_hash": task.params_hash,
        "grid_point": task.grid_point,
        "sample": task.sample,
        "scenario": task.scenario,
        "strategy": task.strategy,
        "status": "error" if bad else "ok",
        "error": "ConfigError: b_high = -1 is not accepted" if bad else None,
        **params,
        "ise_deg2s": None if bad else 1.5 * params.get("b_high", 1) + len(task.strategy),
        "run_wall_s": 0.01,
        "worker": f"host:{os.getpid()}",
    }


@pytest.fixture
def fake(monkeypatch):
    monkeypatch.setattr(sweep, "run_task", fake_run)


def _reproducible(rows):
    return [{k: v for k, v in r.items() if k not in sweep.TIMING_COLUMNS} for r in rows]


def _numeric_looking_hash_value() -> tuple[int, str]:
    """A b_high whose run has a ``params_hash`` that a reader could take for
    a number: all digits, or digits with one ``e`` (1 in about 100)."""
    values = list(range(1, 3001))
    for task in sweep.expand(_spec(grid={"b_high": values}, strategies=("passive",))):
        h = task.params_hash
        if h.isdigit() or (
            h.count("e") == 1 and h.replace("e", "").isdigit() and not h.startswith("e")
        ):
            return dict(task.params)["b_high"], h
    raise AssertionError("no numeric-looking hash among 3000 runs")


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_a_hash_of_digits_reads_back_as_text_and_the_sweep_resumes(tmp_path, suffix):
    if suffix == ".parquet":
        pytest.importorskip("pyarrow")
    value, digits = _numeric_looking_hash_value()
    spec = _spec(grid={"b_high": [value]}, strategies=("passive",))
    out = tmp_path / f"rows{suffix}"
    first = sweep.run_sweep(spec, out, workers=1, progress=False)  # the real run_task
    assert first.ran == 1 and first.rows[0]["status"] == "ok"
    rows = sweep.read_rows(out)
    assert rows[0]["params_hash"] == digits and isinstance(rows[0]["run_id"], str)
    again = sweep.run_sweep(spec, out, workers=1, progress=False)
    assert (again.resumed, again.ran, again.held) == (1, 0, 1)


HEADER = ",".join(sweep.ID_COLUMNS + ("b_high",) + sweep.TIMING_COLUMNS) + "\n"
ROW = "g000-passive,{h},0,,ideal,passive,ok,,10,0.1,0.1,h:1\n"


@pytest.mark.parametrize(
    "content, why",
    [
        (b"time,angle\n0.0,1.0\n0.1,1.1\n0.2,1.2\n", "its header is not"),
        (b"a,b,c\n1,2\n3,4,5,6\n7\n", "its header is not"),
        (HEADER.encode(), "a header with no rows"),
        (b"run_id,params_hash", "no complete header line"),
        ((HEADER + "garbage\n" + ROW).encode(), "line 2"),
        (
            (HEADER + "g000-passive,,0,,ideal,passive,ok,,10,0.1,0.1,h:1\n" + ROW).encode(),
            "line 2 has no params_hash",
        ),
        (
            (HEADER + "g000-passive,abc,0,,ideal,passive,done,,10,0.1,0.1,h:1\n" + ROW).encode(),
            "line 2 has status 'done'",
        ),
        (HEADER.encode() + b"\xff\xfe,1\n" + ROW.encode(), "line 2: not UTF-8 text"),
        (b"\xff\xfe\x00r\x00u\x00n\n" + ROW.encode(), "line 1 is not UTF-8 text"),
    ],
)
def test_a_file_that_is_not_a_sweep_file_is_refused_and_left_as_it_is(tmp_path, fake, content, why):
    out = tmp_path / "rows.csv"
    out.write_bytes(content)
    with pytest.raises(ConfigError, match="is not a sweep file of this project") as err:
        sweep.run_sweep(_spec(), out, workers=1, progress=False)
    assert why in str(err.value) and "\n" not in str(err.value)
    assert out.read_bytes() == content
    assert not (tmp_path / "rows.csv.lock").exists()


def test_the_cli_refuses_a_foreign_out_with_one_line(tmp_path, capsys):
    spec = tmp_path / "spec.yaml"
    spec.write_text("scenario: ideal\nstrategies: [passive]\ngrid: {b_high: [10]}\n")
    out = tmp_path / "data.csv"
    out.write_text("time,angle\n0.0,1.0\n")
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a sweep file" in err[0] and str(out) in err[0]
    assert out.read_text() == "time,angle\n0.0,1.0\n"


@pytest.mark.parametrize(
    "content, why",
    [
        (b"not parquet at all\n", "not readable as Parquet"),
    ],
)
def test_a_parquet_out_that_is_not_ours_is_refused(tmp_path, fake, content, why):
    pytest.importorskip("pyarrow")
    out = tmp_path / "rows.parquet"
    out.write_bytes(content)
    with pytest.raises(ConfigError, match=why):
        sweep.run_sweep(_spec(), out, workers=1, progress=False)
    assert out.read_bytes() == content


@pytest.mark.parametrize(
    "bad, why",
    [
        (b'{"run_id": "g000-passive"', "is not JSON"),
        (b'{"params_hash": "x", "status": "ok"}', "has no run_id"),
        (b"[" * 100_000 + b"]" * 100_000, "nested too deeply"),
        (b'["a row?"]', "is not a row"),
    ],
)
def test_a_parquet_journal_with_a_bad_inner_line_is_refused(tmp_path, fake, bad, why):
    pytest.importorskip("pyarrow")
    out = tmp_path / "rows.parquet"
    spec = _spec()
    sweep.run_sweep(spec, out, workers=1, progress=False)
    import json

    good = json.dumps(fake_run(sweep.expand(spec)[0])).encode() + b"\n"
    journal = sweep.journal_path(out)
    journal.write_bytes(good + bad + b"\n" + good)
    before = (out.read_bytes(), journal.read_bytes())
    with pytest.raises(ConfigError, match=why):
        sweep.run_sweep(spec, out, workers=1, progress=False)
    assert (out.read_bytes(), journal.read_bytes()) == before
    # the same bad line last is what an interruption leaves: cut, run redone
    journal.write_bytes(good + bad + b"\n")
    report = sweep.run_sweep(spec, out, workers=1, progress=False)
    assert report.complete and report.ran == 0 and not journal.exists()


def test_csv_rows_beyond_the_csv_modules_field_limit_are_one_line(tmp_path, fake):
    out = tmp_path / "rows.csv"
    spec = _spec()
    sweep.run_sweep(spec, out, workers=1, progress=False)
    lines = out.read_text().splitlines(keepends=True)
    huge = lines[1].replace(",ok,,", ",ok," + "x" * 200_000 + ",", 1)
    out.write_text(lines[0] + huge + "".join(lines[2:]))
    with pytest.raises(ConfigError, match="line 2: field larger than field limit"):
        sweep.run_sweep(spec, out, workers=1, progress=False)


def _hold_lock(out: Path) -> subprocess.Popen:
    code = (
        "import sys, time; from pathlib import Path; from seacd_drake.studies.sweep import "
        "OutputLock; lock = OutputLock(Path(sys.argv[1])); lock.acquire(); "
        "print('held', flush=True); time.sleep(60)"
    )
    proc = subprocess.Popen(  # outside the checkout: see CONCURRENT's runs
        [sys.executable, "-c", code, str(out)],
        stdout=subprocess.PIPE,
        text=True,
        cwd=out.parent,
    )
    assert proc.stdout.readline().strip() == "held"
    return proc


def test_a_second_sweep_on_a_locked_file_exits_2_naming_the_holder(tmp_path, fake, capsys):
    out = tmp_path / "rows.csv"
    holder = _hold_lock(out)
    try:
        with pytest.raises(
            ConfigError, match=f"in use by another sweep \\(pid {holder.pid} on host "
        ):
            sweep.run_sweep(_spec(), out, workers=1, progress=False)
        assert not out.exists()
        spec = tmp_path / "spec.yaml"
        spec.write_text("scenario: ideal\nstrategies: [passive]\ngrid: {b_high: [10]}\n")
        assert main(["sweep", str(spec), "--out", str(out), "--workers", "1"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and f"pid {holder.pid}" in err[0]
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait()
    # the holder died without a word: its stale lock file blocks nobody
    assert (tmp_path / "rows.csv.lock").exists()
    report = sweep.run_sweep(_spec(), out, workers=1, progress=False)
    assert report.complete and not (tmp_path / "rows.csv.lock").exists()


def test_a_sigkilled_sweep_resumes_to_the_uninterrupted_rows_over_its_stale_lock(tmp_path):
    """The real thing, no pure stand-in: a `seacd sweep` process killed with
    SIGKILL (no handler runs, the lock file stays) resumes to the rows of an
    uninterrupted run, one per run id."""
    spec_file = tmp_path / "spec.yaml"
    spec_file.write_text(
        "scenario: ideal\nstrategies: [passive]\n"
        "set: {duration: 1.6, metrics_window: 0.5}\n"
        "random: {count: 12, seed: 5, fields: {k: {scale: [0.8, 1.2]}}}\n"
    )
    spec = sweep.load_spec(spec_file)
    reference = sweep.run_sweep(spec, tmp_path / "reference.csv", workers=1, progress=False)
    out = tmp_path / "rows.csv"
    seacd = os.path.join(os.path.dirname(sys.executable), "seacd")
    proc = subprocess.Popen(
        [seacd, "sweep", str(spec_file), "--out", str(out), "--workers", "2"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 60
    while not (out.exists() and out.read_bytes().count(b"\n") >= 3):
        assert time.monotonic() < deadline and proc.poll() is None
        time.sleep(0.02)
    proc.kill()
    proc.wait()
    assert (tmp_path / "rows.csv.lock").read_text().startswith(f"pid {proc.pid} on host ")
    kept = len(sweep.read_rows(out))
    resumed = sweep.run_sweep(spec, out, workers=2, progress=False)
    assert (resumed.resumed, resumed.ran, resumed.held) == (kept, 12 - kept, 12)
    assert _reproducible(sweep.read_rows(out)) == _reproducible(reference.rows)
    assert not (tmp_path / "rows.csv.lock").exists()


def test_two_sweeps_in_one_process_on_one_file_are_kept_apart(tmp_path, fake):
    out = tmp_path / "rows.csv"
    with sweep.OutputLock(out):  # a POSIX lock alone does not exclude its own process
        with pytest.raises(ConfigError, match=f"pid {os.getpid()} .*this process"):
            sweep.run_sweep(_spec(), out, workers=1, progress=False)
    assert sweep.run_sweep(_spec(), out, workers=1, progress=False).complete


def test_an_unwritable_out_is_one_line(tmp_path, fake):
    (tmp_path / "file").write_text("x")
    with pytest.raises(ConfigError, match="cannot be written: a part of its folder is a file"):
        sweep.run_sweep(_spec(), tmp_path / "file" / "rows.csv", workers=1, progress=False)
    with pytest.raises(ConfigError, match="cannot be written: "):
        sweep.run_sweep(_spec(), Path("/proc/seacd/rows.csv"), workers=1, progress=False)
    long = tmp_path / ("r" * 240 + ".csv")  # fits, but its .partial.jsonl beside it would not
    with pytest.raises(ConfigError, match="the name is too long"):
        sweep.run_sweep(_spec(), long.with_suffix(".parquet"), workers=1, progress=False)
    assert sweep.run_sweep(_spec(), long, workers=1, progress=False).complete  # .lock fits
    (tmp_path / "dir.csv").mkdir()
    with pytest.raises(ConfigError, match="is a directory"):
        sweep.run_sweep(_spec(), tmp_path / "dir.csv", workers=1, progress=False)


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_an_interrupted_retry_keeps_one_row_per_run_the_latest(tmp_path, monkeypatch, suffix):
    if suffix == ".parquet":
        pytest.importorskip("pyarrow")
    spec = _spec(grid={"b_high": [10, -1, -1.5]}, strategies=("passive",))
    out = tmp_path / f"rows{suffix}"
    monkeypatch.setattr(sweep, "run_task", fake_run)
    first = sweep.run_sweep(spec, out, workers=1, progress=False)
    assert (first.ran, first.failed, first.errors, first.held) == (3, 2, 2, 3)

    calls = []

    def fixed_then_interrupted(task):  # the cause is fixed: the retry succeeds
        calls.append(task.run_id)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return {**fake_run(task), "status": "ok", "error": None, "ise_deg2s": 7.0}

    monkeypatch.setattr(sweep, "run_task", fixed_then_interrupted)
    with pytest.raises(KeyboardInterrupt):
        sweep.run_sweep(spec, out, workers=1, progress=False, retry_errors=True)
    rows = sweep.read_rows(out)
    assert [(r["run_id"], r["status"]) for r in rows] == [
        ("g000-passive", "ok"),
        ("g001-passive", "ok"),
        ("g002-passive", "error"),
    ]
    if suffix == ".csv":  # the old error row is still in the file, before the new one
        assert out.read_text().count("g001-passive") == 2

    calls.clear()
    resumed = sweep.run_sweep(spec, out, workers=1, progress=False, retry_errors=True)
    assert calls == ["g002-passive"]
    assert (resumed.resumed, resumed.retried, resumed.ran, resumed.failed) == (2, 1, 1, 0)
    assert (resumed.held, resumed.errors, resumed.complete) == (3, 0, True)
    rows = sweep.read_rows(out)
    assert [r["run_id"] for r in rows] == ["g000-passive", "g001-passive", "g002-passive"]
    assert [r["ise_deg2s"] for r in rows] == [
        fake_run(sweep.expand(spec)[0])["ise_deg2s"],
        7.0,
        7.0,
    ]
    if suffix == ".csv":
        assert out.read_text().count("\n") == 4  # header + one line per run, rewritten


def test_duplicated_rows_are_kept_once_and_the_file_rewritten_in_run_order(tmp_path, fake, capsys):
    spec_file = tmp_path / "spec.yaml"
    spec_file.write_text(
        "scenario: ideal\nstrategies: [passive, bang-bang]\n"
        "set: {duration: 1.6, metrics_window: 0.5}\n"
        "grid: {b_high: [10, 40, 160]}\n"
    )
    out = tmp_path / "rows.csv"
    spec = sweep.load_spec(spec_file)
    sweep.run_sweep(spec, out, workers=1, progress=False)
    lines = out.read_text().splitlines(keepends=True)
    # what two sweeps on one file used to leave: every row twice, out of order
    out.write_text(lines[0] + "".join(reversed(lines[1:])) + "".join(lines[1:]))
    assert main(["sweep", str(spec_file), "--out", str(out), "--workers", "1"]) == 0
    err = capsys.readouterr().err
    assert "sweep: 0 runs in " in err and "6 already done" in err
    assert "the file holds 6 of the 6 runs in the spec, 0 with errors" in err
    assert out.read_text().splitlines(keepends=True) == lines


def test_the_cli_summary_counts_retried_error_rows(tmp_path, fake, capsys):
    spec = tmp_path / "spec.yaml"
    spec.write_text("scenario: ideal\nstrategies: [passive]\ngrid: {b_high: [10, -1]}\n")
    out = tmp_path / "rows.csv"
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1"]) == 0
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1", "--retry-errors"]) == 0
    first, second = [
        line
        for line in capsys.readouterr().err.splitlines()
        if line.startswith("sweep: ") and " runs in " in line
    ]  # the summaries
    assert "2 runs in" in first and "1 failed; 0 already done" in first
    assert "1 runs in" in second and "1 failed (1 error rows retried); 1 already done" in second
    assert "the file holds 2 of the 2 runs in the spec, 1 with errors" in second


def test_reading_a_sweep_file_does_not_change_it(tmp_path, fake):
    out = tmp_path / "rows.csv"
    sweep.run_sweep(_spec(), out, workers=1, progress=False)
    torn = out.read_bytes() + b"g002-bang-bang,12ab"
    out.write_bytes(torn)
    assert len(sweep.read_rows(out)) == 6
    assert out.read_bytes() == torn  # a running sweep may be writing that line


def test_timing_columns_aside_the_rerun_file_equals_the_first(tmp_path, fake):
    out = tmp_path / "rows.csv"
    spec = _spec()
    sweep.run_sweep(spec, out, workers=1, progress=False)
    first = sweep.read_rows(out)
    out.unlink()
    time.sleep(0.01)
    sweep.run_sweep(spec, out, workers=1, progress=False)
    assert _reproducible(sweep.read_rows(out)) == _reproducible(first)


# ------------------------------------------------- properties (hypothesis)


#: derandomized, no database, no shrinking (as tests/test_properties.py);
#: each example is two to four sweeps of six pure runs: milliseconds
JOURNAL = settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    database=None,
    phases=(Phase.explicit, Phase.generate),
    suppress_health_check=[HealthCheck.too_slow],
)
PROPERTY_SPEC = _spec(grid={"b_high": [10, -1, 40]})  # 6 runs, 2 of them error rows
NO_NEWLINE = st.binary(min_size=1, max_size=40).filter(lambda b: b"\n" not in b)
#: what an interruption can leave after the last complete line: that line
#: torn (cut short, its newline lost), bytes of a partial write, a garbled
#: line, NUL bytes (a file extended but not written)
DAMAGE = st.one_of(
    st.just(("none", None)),
    st.tuples(st.just("torn"), st.integers(0, 300)),
    st.tuples(st.just("partial"), NO_NEWLINE),
    st.tuples(st.just("garbled"), NO_NEWLINE),
    st.tuples(st.just("nul"), st.integers(1, 64)),
)


def _damage(path: Path, how: tuple) -> None:
    kind, arg = how
    if kind == "none" or not path.exists():
        return
    data = path.read_bytes()
    if kind == "torn":
        start = data.rstrip(b"\n").rfind(b"\n") + 1
        if start == 0:  # the header (written with the first row, atomically)
            return
        data = data[:start] + data[start:-1][:arg]
    elif kind == "partial":
        data += arg
    elif kind == "garbled":
        data += arg + b"\n"
    else:
        data += b"\0" * arg
    path.write_bytes(data)


def _without_timing(path: Path) -> list[list[str]]:
    """A CSV's cells, the timing columns (the last three) blanked."""
    import csv

    with open(path, newline="") as f:
        return [cells[: -len(sweep.TIMING_COLUMNS)] for cells in csv.reader(f)]


_REFERENCE: dict[str, tuple] = {}


def _reference(tmp: Path, suffix: str) -> tuple:
    if suffix not in _REFERENCE:
        out = tmp / f"reference{suffix}"
        sweep.run_sweep(PROPERTY_SPEC, out, workers=1, progress=False)
        _REFERENCE[suffix] = (
            _reproducible(sweep.read_rows(out)),
            _without_timing(out) if suffix == ".csv" else None,
        )
    return _REFERENCE[suffix]


@JOURNAL
@given(
    suffix=st.sampled_from([".csv", ".parquet"]),
    stops=st.lists(st.tuples(st.integers(1, 6), DAMAGE), max_size=3),
    retry=st.booleans(),
)
def test_any_interruption_and_damaged_last_line_resume_to_the_uninterrupted_file(
    monkeypatch_module, tmp_path_factory, suffix, stops, retry
):
    """Interrupt a sweep at random runs (Ctrl-C inside a run), damage the
    last line as a kill mid-write would, resume (with or without
    --retry-errors): the final file is the uninterrupted run's, timing
    columns aside, and nothing is left beside it."""
    if suffix == ".parquet":
        pytest.importorskip("pyarrow")
    tmp = tmp_path_factory.mktemp("journal")
    monkeypatch_module.setattr(sweep, "run_task", fake_run)
    rows, cells = _reference(tmp, suffix)
    out = tmp / f"rows{suffix}"
    damaged = sweep.journal_path(out) if suffix == ".parquet" else out
    for stop, how in stops:
        calls = []

        def interrupted(task, stop=stop, calls=calls):
            calls.append(task.run_id)
            if len(calls) == stop:
                raise KeyboardInterrupt
            return fake_run(task)

        monkeypatch_module.setattr(sweep, "run_task", interrupted)
        try:
            sweep.run_sweep(PROPERTY_SPEC, out, workers=1, progress=False, retry_errors=retry)
        except KeyboardInterrupt:
            pass
        _damage(damaged, how)
    monkeypatch_module.setattr(sweep, "run_task", fake_run)
    report = sweep.run_sweep(PROPERTY_SPEC, out, workers=1, progress=False, retry_errors=retry)
    assert report.complete and report.held == 6
    assert _reproducible(sweep.read_rows(out)) == rows
    if suffix == ".csv":
        assert _without_timing(out) == cells
    assert sorted(p.name for p in tmp.iterdir() if p.name.startswith("rows")) == [out.name]


@pytest.fixture(scope="module")
def monkeypatch_module():
    with pytest.MonkeyPatch.context() as patch:
        yield patch


CONCURRENT = """
import sys, time
from pathlib import Path
from seacd_drake.studies import sweep

def run(task):  # pure, slow enough that two sweeps overlap
    time.sleep(0.05)
    return {"run_id": task.run_id, "params_hash": task.params_hash,
            "grid_point": task.grid_point, "sample": task.sample, "scenario": task.scenario,
            "strategy": task.strategy, "status": "ok", "error": None, **dict(task.params),
            "ise_deg2s": float(dict(task.params)["b_high"]), "run_wall_s": 0.05,
            "worker": "w"}

sweep.run_task = run
time.sleep(float(sys.argv[2]))
spec = sweep.parse_spec({"scenario": "ideal", "strategies": ["passive", "bang-bang"],
                         "grid": {"b_high": [10, 20, 40, 80, 160, 320]}})
try:
    report = sweep.run_sweep(spec, Path(sys.argv[1]), workers=1, progress=False)
except sweep.ConfigError as err:
    print("refused", err)
    sys.exit(2)
print("ran", report.ran)
"""


@pytest.mark.parametrize("delay", [0.0, 0.3])
def test_two_sweeps_started_together_run_each_run_once(tmp_path, delay):
    out = tmp_path / "rows.csv"
    procs = [
        # run outside the checkout: `python -c` puts the current folder first on
        # sys.path, and the checkout's seacd_drake/ (without controllers/, which
        # installs from its own folder) would shadow a non-editable install
        subprocess.Popen(
            [sys.executable, "-c", CONCURRENT, str(out), str(d)],
            stdout=subprocess.PIPE,
            text=True,
            cwd=tmp_path,
        )
        for d in (0.0, delay)
    ]
    results = [(p.wait(timeout=60), p.stdout.read().split()) for p in procs]
    ran = sum(int(words[1]) for code, words in results if code == 0)
    refused = [words for code, words in results if code == 2]
    assert ran == 12 and len(refused) + sum(code == 0 for code, _ in results) == 2
    for words in refused:
        assert "in use by another sweep" in " ".join(words)
    rows = sweep.read_rows(out)
    assert [r["run_id"] for r in rows] == sorted({r["run_id"] for r in rows}) and len(rows) == 12
    assert out.read_text().count("\n") == 13 and not (tmp_path / "rows.csv.lock").exists()
