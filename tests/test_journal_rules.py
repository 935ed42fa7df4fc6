"""The sweep journal's rules (docs/sweep.md), one by one, on hand-made files.

Each refusal is checked by its whole one-line message (the file named, the
line and the reason); each rule on the bytes it leaves: a garbled last
line cut to the byte, the rest untouched, text columns read back as text,
the latest row per run id, one line per row with ``\\n`` ends, the Parquet
journal beside its file, the lock file beside the output. Found by
mutation testing (benchmarks/mutation.py): tests/test_sweep_journal.py
matched parts of the messages only and never met these edges.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from seacd_drake.scenarios import ConfigError
from seacd_drake.scenarios.config import shown
from seacd_drake.studies import sweep

COLUMNS = sweep.ID_COLUMNS + ("b_high", "preview") + sweep.TIMING_COLUMNS
HEADER = ",".join(COLUMNS) + "\n"
NOT_OUR_HEADER = "its header is not run_id, params_hash, ... worker"


def _line(run_id: str, params_hash: str = "abc", status: str = "ok", error: str = "") -> str:
    return f"{run_id},{params_hash},0,,ideal,passive,{status},{error},10,True,0.1,0.1,h:1\n"


def _row(run_id: str, **extra) -> dict:
    return {
        "run_id": run_id,
        "params_hash": "abc",
        "grid_point": 0,
        "sample": None,
        "scenario": "ideal",
        "strategy": "passive",
        "status": "ok",
        "error": None,
        "b_high": 10,
        **extra,
        "run_wall_s": 0.1,
        "sim_wall_s": 0.1,
        "worker": "h:1",
    }


def _not_ours(path: Path, why: str) -> str:
    return (
        f"--out {str(path)!r} is not a sweep file of this project ({why}): "
        "it is left as it is; use another --out"
    )


def _refused(path: Path, open_it=sweep.open_rows) -> str:
    before = path.read_bytes()
    with pytest.raises(ConfigError) as err:
        open_it(path)
    assert path.read_bytes() == before
    return str(err.value)


# ---- CSV: what is refused, with its whole message ----


@pytest.mark.parametrize(
    "content, why",
    [
        (b"run_id,params_hash", "no complete header line"),
        (HEADER.encode(), "a header with no rows"),
        (
            b"\n" + _line("g000-passive").encode(),
            NOT_OUR_HEADER,
        ),
        (
            # the right leading columns, not the timing columns last
            (",".join(sweep.ID_COLUMNS + ("b_high",)) + "\n" + "g0,abc,0,,i,p,ok,,1\n").encode(),
            NOT_OUR_HEADER,
        ),
        (
            # the timing columns last, not the leading columns first
            (",".join(("b_high",) + sweep.ID_COLUMNS[1:] + sweep.TIMING_COLUMNS) + "\n").encode()
            + b"1,abc,0,,i,p,ok,,0.1,0.1,h:1\n",
            NOT_OUR_HEADER,
        ),
        (
            # every column in place, one twice
            (
                ",".join(sweep.ID_COLUMNS + ("b_high", "b_high") + sweep.TIMING_COLUMNS) + "\n"
            ).encode()
            + b"g0,abc,0,,i,p,ok,,1,1,0.1,0.1,h:1\n",
            NOT_OUR_HEADER,
        ),
        (b"\xff\xfe,run_id\n" + _line("g000-passive").encode(), "line 1 is not UTF-8 text"),
        (
            (HEADER + "\n" + _line("g001-passive")).encode(),
            "line 2: 0 cells where its header has 13",
        ),
        (
            (HEADER + "g0,abc,ok\n" + _line("g001-passive")).encode(),
            "line 2: 3 cells where its header has 13",
        ),
        (
            (HEADER + _line("g000-passive", params_hash="") + _line("g001-passive")).encode(),
            "line 2 has no params_hash",
        ),
        (
            (HEADER + _line("g000-passive", status="done") + _line("g001-passive")).encode(),
            "line 2 has status 'done', not one of ok, error, skipped",
        ),
    ],
)
def test_a_csv_that_is_not_a_sweep_file_is_refused_by_name_line_and_reason(tmp_path, content, why):
    out = tmp_path / "rows.csv"
    out.write_bytes(content)
    assert _refused(out) == _not_ours(out, why)


def test_a_csv_header_line_that_is_not_csv_is_refused(tmp_path):
    out = tmp_path / "rows.csv"
    out.write_bytes(b"run_id," + b"x" * 200_000 + b"\n" + _line("g000-passive").encode())
    why = "line 1 is not a CSV header: field larger than field limit (131072)"
    assert _refused(out) == _not_ours(out, why)


def test_an_unreadable_csv_is_one_line_naming_it(tmp_path):
    out = tmp_path / "rows.csv"
    out.mkdir()  # exists, but reading it fails
    with pytest.raises(ConfigError) as err:
        sweep.CsvRows(out)
    assert str(err.value) == f"--out {str(out)!r} cannot be read: Is a directory"


# ---- CSV: what is read, and how ----


def test_cells_read_back_typed_and_text_columns_as_text(tmp_path):
    out = tmp_path / "rows.csv"
    out.write_text(
        HEADER
        + "g000-passive,0012,3,,ideal,passive,ok,1e5,2.5,True,0.1,0.1,h:1\n"
        + "g001-passive,1e5,,7,ideal,passive,error,x,text,False,0.1,0.1,007\n"
        + "g002-passive,e,0,,ideal,passive,ok,,10,true,0.1,0.1,h:1\n"
    )
    a, b, c = sweep.read_rows(out)
    assert a["params_hash"] == "0012" and a["error"] == "1e5"  # text stays text
    assert a["grid_point"] == 3 and type(a["grid_point"]) is int
    assert a["sample"] is None  # an empty cell
    assert a["b_high"] == 2.5
    assert a["preview"] is True and b["preview"] is False  # Python's own spelling ...
    assert c["preview"] == "true"  # ... only
    assert b["params_hash"] == "1e5" and b["worker"] == "007" and b["b_high"] == "text"


def test_the_latest_row_of_a_run_id_wins_and_is_last(tmp_path):
    out = tmp_path / "rows.csv"
    out.write_text(
        HEADER
        + _line("g000-passive", status="error", error="boom")
        + _line("g001-passive")
        + _line("g000-passive")
    )
    store = sweep.open_rows(out)
    assert list(store.rows) == ["g001-passive", "g000-passive"]  # in the order they finished
    assert store.rows["g000-passive"]["status"] == "ok"


@pytest.mark.parametrize(
    "last",
    [b"garbage\n", b"g002-passive,abc,0\n", b"\x00\x00\x00\n", b"g002-passive,ab"],
)
def test_a_garbled_last_line_is_cut_to_the_byte_and_its_run_redone(tmp_path, last):
    out = tmp_path / "rows.csv"
    good = (HEADER + _line("g000-passive") + _line("g001-passive")).encode()
    out.write_bytes(good + last)
    assert len(sweep.read_rows(out)) == 2
    assert out.read_bytes() == good + last  # reading changes nothing
    store = sweep.CsvRows(out)  # repairs by default
    assert list(store.rows) == ["g000-passive", "g001-passive"]
    assert out.read_bytes() == good


def test_an_intact_file_is_left_byte_for_byte(tmp_path):
    out = tmp_path / "rows.csv"
    good = (HEADER + _line("g000-passive")).encode()
    out.write_bytes(good)
    sweep.CsvRows(out)
    assert out.read_bytes() == good


def test_a_header_and_a_torn_first_row_is_ours_and_repaired(tmp_path):
    out = tmp_path / "rows.csv"
    out.write_bytes(HEADER.encode() + b"g000-pass")
    store = sweep.open_rows(out)
    assert store.rows == {} and out.read_bytes() == HEADER.encode()
    store.add(_row("g000-passive"))
    assert sweep.read_rows(out)[0]["run_id"] == "g000-passive"


def test_an_empty_or_missing_file_is_a_new_one(tmp_path):
    out = tmp_path / "rows.csv"
    assert sweep.open_rows(out).rows == {}
    out.write_bytes(b"")
    assert sweep.open_rows(out).rows == {}


# ---- CSV: what is written ----


def test_rows_are_one_line_each_with_newline_ends(tmp_path):
    out = tmp_path / "rows.csv"
    store = sweep.open_rows(out)
    store.add(_row("g000-passive", status="error", error="Boom: one\r\ntwo\nthree\rfour"))
    store.add(_row("g001-passive", error="ok\nagain"))
    data = out.read_bytes()
    assert b"\r" not in data and data.count(b"\n") == 3  # header + one line a row
    rows = sweep.read_rows(out)
    assert rows[0]["error"] == "Boom: one  two three four"
    assert rows[1]["error"] == "ok again"
    store.finish(rows)
    assert b"\r" not in out.read_bytes() and out.read_bytes().count(b"\n") == 3
    assert not (tmp_path / "rows.csv.tmp").exists()


def test_a_row_with_a_new_column_widens_the_header_once_keeping_the_finish_order(tmp_path):
    out = tmp_path / "rows.csv"
    store = sweep.open_rows(out)
    store.add(_row("g000-passive"))
    store.add(_row("g001-passive"))
    store.add(_row("g000-passive", status="error", error="again", extra_metric=1.5))
    lines = out.read_text().splitlines()
    assert lines[0].split(",") == list(
        sweep.ID_COLUMNS + ("b_high", "extra_metric") + sweep.TIMING_COLUMNS
    )
    assert [line.split(",")[0] for line in lines[1:]] == ["g001-passive", "g000-passive"]
    rows = sweep.read_rows(out)
    assert rows[0]["extra_metric"] == 1.5 and rows[1]["extra_metric"] is None
    store.add(_row("g002-passive", extra_metric=2.0))  # the wide header: appended
    assert out.read_text().count("\n") == 4


def test_the_columns_are_ids_first_then_first_seen_then_timing(tmp_path):
    out = tmp_path / "rows.csv"
    store = sweep.open_rows(out)
    rows = [
        {"worker": "h:1", "z": 1, "run_id": "g0", "a": 2, "params_hash": "x", "status": "ok"},
        {"run_id": "g1", "params_hash": "y", "status": "ok", "m": 3, "a": 4, "sim_wall_s": 1.0},
    ]
    store.finish(rows)
    header = out.read_text().splitlines()[0].split(",")
    assert header == list(sweep.ID_COLUMNS) + ["z", "a", "m"] + list(sweep.TIMING_COLUMNS)


# ---- Parquet and its journal ----


def _parquet(path: Path, rows: list[dict]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    pq.write_table(pa.Table.from_pylist(rows), path)


def test_the_parquet_journal_is_beside_its_file():
    assert sweep.journal_path(Path("out/rows.parquet")) == Path("out/rows.parquet.partial.jsonl")


def test_a_parquet_file_is_written_at_the_end_and_its_journal_removed(tmp_path):
    pytest.importorskip("pyarrow")
    out = tmp_path / "rows.parquet"
    store = sweep.open_rows(out)
    store.add(_row("g001-passive"))
    store.add(_row("g000-passive", error="é"))
    journal = tmp_path / "rows.parquet.partial.jsonl"
    assert [json.loads(line)["run_id"] for line in journal.read_text("utf-8").splitlines()] == [
        "g001-passive",
        "g000-passive",
    ]
    store.finish(sweep.read_rows(out))
    assert not journal.exists() and not (tmp_path / "rows.parquet.tmp").exists()
    assert [r["run_id"] for r in sweep.read_rows(out)] == ["g000-passive", "g001-passive"]
    assert sweep.read_rows(out)[0]["error"] == "é"


def test_a_journal_row_overrides_the_parquet_row_and_is_last(tmp_path):
    pytest.importorskip("pyarrow")
    out = tmp_path / "rows.parquet"
    _parquet(out, [_row("g000-passive", status="error"), _row("g001-passive")])
    sweep.journal_path(out).write_text(json.dumps(_row("g000-passive")) + "\n")
    store = sweep.open_rows(out)
    assert list(store.rows) == ["g001-passive", "g000-passive"]
    assert store.rows["g000-passive"]["status"] == "ok"


def test_the_latest_journal_row_wins(tmp_path):
    pytest.importorskip("pyarrow")
    out = tmp_path / "rows.parquet"
    lines = [_row("g000-passive", status="error"), _row("g001-passive"), _row("g000-passive")]
    sweep.journal_path(out).write_text("".join(json.dumps(r) + "\n" for r in lines))
    store = sweep.ParquetRows(out)
    assert list(store.rows) == ["g001-passive", "g000-passive"]
    assert store.rows["g000-passive"]["status"] == "ok"


@pytest.mark.parametrize("last", [b'{"run_id": "g002', b'{"run_id": 1}\n', b"\x00\x00\n"])
def test_a_garbled_last_journal_line_is_cut_to_the_byte(tmp_path, last):
    pytest.importorskip("pyarrow")
    out = tmp_path / "rows.parquet"
    journal = sweep.journal_path(out)
    good = "".join(json.dumps(_row(f"g00{i}-passive")) + "\n" for i in range(2)).encode()
    journal.write_bytes(good + last)
    assert len(sweep.read_rows(out)) == 2
    assert journal.read_bytes() == good + last  # reading changes nothing
    assert len(sweep.ParquetRows(out).rows) == 2  # repairs by default
    assert journal.read_bytes() == good


def test_an_intact_journal_is_left_byte_for_byte(tmp_path):
    pytest.importorskip("pyarrow")
    out = tmp_path / "rows.parquet"
    journal = sweep.journal_path(out)
    good = (json.dumps(_row("g000-passive")) + "\n").encode()
    journal.write_bytes(good)
    sweep.ParquetRows(out)
    assert journal.read_bytes() == good


def _json_error(line: bytes) -> str:
    """The first line of the JSON decoder's own reason for ``line``."""
    try:
        json.loads(line)
    except ValueError as err:
        return str(err).splitlines()[0]
    raise AssertionError("valid JSON")


@pytest.mark.parametrize(
    "bad, why",
    [
        (b'{"run_id": "g000-passive"', None),
        (b'{"params_hash": "x", "status": "ok"}', "has no run_id"),
        (b"[" * 100_000 + b"]" * 100_000, "is not JSON: nested too deeply"),
        (b'"a row?"', "is not a row"),
    ],
)
def test_a_bad_inner_journal_line_is_refused_by_name_line_and_reason(tmp_path, bad, why):
    pytest.importorskip("pyarrow")
    out = tmp_path / "rows.parquet"
    journal = sweep.journal_path(out)
    good = (json.dumps(_row("g000-passive")) + "\n").encode()
    journal.write_bytes(good + good + bad + b"\n" + good)
    if why is None:  # the decoder's words, shortened as every message shows input
        why = f"is not JSON: {shown(_json_error(bad))[1:-1]}"
    message = _refused(journal, lambda _: sweep.open_rows(out))
    assert message == _not_ours(out, f"journal rows.parquet.partial.jsonl line 3 {why}")


def test_an_unreadable_journal_is_one_line_naming_the_output(tmp_path):
    pytest.importorskip("pyarrow")
    out = tmp_path / "rows.parquet"
    sweep.journal_path(out).mkdir()
    with pytest.raises(ConfigError) as err:
        sweep.open_rows(out)
    assert str(err.value) == f"--out {str(out)!r}: its journal cannot be read: Is a directory"


def test_a_parquet_out_that_is_not_parquet_is_refused_with_arrows_reason(tmp_path):
    pytest.importorskip("pyarrow")
    import pyarrow.parquet as pq

    out = tmp_path / "rows.parquet"
    out.write_bytes(b"x")  # one byte: not an empty (new) file
    try:
        pq.read_table(out)
    except Exception as err:  # the reason, as Arrow words it
        reason = str(err).splitlines()[0]
    message = _refused(out)
    assert message == _not_ours(out, f"not readable as Parquet: {shown(reason)[1:-1]}")


def test_an_empty_parquet_out_is_a_new_one(tmp_path):
    pytest.importorskip("pyarrow")
    out = tmp_path / "rows.parquet"
    out.write_bytes(b"")
    assert sweep.open_rows(out).rows == {}


@pytest.mark.parametrize(
    "columns",
    [
        sweep.ID_COLUMNS + ("b_high",),  # no timing columns last
        ("b_high",) + sweep.ID_COLUMNS + sweep.TIMING_COLUMNS[:-1],  # no ids first
    ],
)
def test_a_parquet_file_of_other_columns_is_refused(tmp_path, columns):
    pytest.importorskip("pyarrow")
    out = tmp_path / "rows.parquet"
    _parquet(out, [{c: _row("g0").get(c, 1) for c in columns}])
    why = "its columns are not run_id, params_hash, ... worker"
    assert _refused(out) == _not_ours(out, why)


def test_a_parquet_row_without_an_id_is_refused_by_its_number(tmp_path):
    pytest.importorskip("pyarrow")
    out = tmp_path / "rows.parquet"
    _parquet(out, [_row("g000-passive", params_hash=""), _row("g001-passive")])
    assert _refused(out) == _not_ours(out, "row 1 has no params_hash")


# ---- resume: rows of another spec ----


def _spec():
    return sweep.parse_spec(
        {
            "scenario": "ideal",
            "strategies": ["passive"],
            "set": {"duration": 1.6, "metrics_window": 0.5},
            "grid": {"b_high": [10, 40]},
        }
    )


def _ok_row(task: sweep.SweepTask) -> dict:
    return {**_row(task.run_id), "params_hash": task.params_hash}


@pytest.mark.parametrize("which", ["another hash", "another run id"])
def test_a_file_of_another_spec_is_refused_by_run(tmp_path, monkeypatch, which):
    monkeypatch.setattr(sweep, "run_task", _ok_row)
    out = tmp_path / "rows.csv"
    spec = _spec()
    sweep.run_sweep(spec, out, workers=1, progress=False)
    lines = out.read_text().splitlines(keepends=True)
    first = lines[1].split(",")
    if which == "another hash":
        first[1] = "0" * len(first[1])
    else:
        first[0] = "g009-passive"
    out.write_text(lines[0] + ",".join(first) + "".join(lines[2:]))
    before = out.read_bytes()
    with pytest.raises(ConfigError) as err:
        sweep.run_sweep(spec, out, workers=1, progress=False)
    assert str(err.value) == (
        f"--out {str(out)!r} holds rows of another spec (run {first[0]!r} differs from "
        "this spec's): use another --out or remove the file"
    )
    assert out.read_bytes() == before


# ---- the lock ----


def test_the_lock_file_is_beside_the_output_names_its_holder_and_goes_with_it(tmp_path):
    out = tmp_path / "new" / "deeper" / "rows.csv"  # its folders are made
    lock = sweep.OutputLock(out)
    assert lock.path == tmp_path / "new" / "deeper" / "rows.csv.lock"
    lock.acquire()
    try:
        text = lock.path.read_text()
        assert text == f"pid {os.getpid()} on host {socket.gethostname()}\n"
        assert lock.holder() == text.strip()
        umask = os.umask(0)
        os.umask(umask)
        assert lock.path.stat().st_mode & 0o777 == 0o644 & ~umask  # not executable
    finally:
        lock.release()
    assert not lock.path.exists()
    lock.release()  # twice: nothing
    lock.acquire()  # and again
    lock.release()


def test_a_lock_never_taken_releases_nothing(tmp_path):
    out = tmp_path / "rows.csv"
    holder = sweep.OutputLock(out)
    holder.acquire()
    try:
        sweep.OutputLock(out).release()
        assert holder.path.exists()
    finally:
        holder.release()


def test_the_holder_of_a_lock_file_that_is_not_text_or_not_there(tmp_path):
    lock = sweep.OutputLock(tmp_path / "rows.csv")
    assert lock.holder() == "a process that has not written its pid yet"
    lock.path.write_bytes(b"pid 7 \xff\n")
    assert lock.holder() == "pid 7 \ufffd"


def test_a_second_lock_in_this_process_names_this_process(tmp_path):
    out = tmp_path / "rows.csv"
    with sweep.OutputLock(out):
        with pytest.raises(ConfigError) as err:
            sweep.OutputLock(out).acquire()
    assert str(err.value) == (
        f"--out {str(out)!r} is in use by another sweep (pid {os.getpid()} on host "
        f"{socket.gethostname()}, this process): wait for it or use another --out"
    )


def test_a_lock_held_by_another_process_names_it_and_its_lock_file(tmp_path):
    out = tmp_path / "rows.csv"
    lock_file = tmp_path / "rows.csv.lock"
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            textwrap.dedent(
                """
                import fcntl, os, sys, time
                fd = os.open(sys.argv[1], os.O_RDWR | os.O_CREAT)
                fcntl.lockf(fd, fcntl.LOCK_EX)
                os.write(fd, b"pid 12345 on host elsewhere\\n")
                print("held", flush=True)
                time.sleep(60)
                """
            ),
            str(lock_file),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline() == "held\n"
        with pytest.raises(ConfigError) as err:
            sweep.OutputLock(out).acquire()
        assert str(err.value) == (
            f"--out {str(out)!r} is in use by another sweep (pid 12345 on host elsewhere, "
            f"lock file {str(lock_file)!r}): wait for it or use another --out"
        )
    finally:
        holder.kill()
        holder.wait()
    with sweep.OutputLock(out):  # a dead holder blocks nobody
        pass


def test_an_output_that_cannot_be_locked_is_one_line(tmp_path):
    (tmp_path / "file").write_text("")
    cases = [
        (tmp_path / "file" / "rows.csv", "a part of its folder is a file, not a directory"),
        (tmp_path / "file" / "sub" / "rows.csv", "Not a directory"),
    ]
    (tmp_path / "rows.csv.lock").mkdir()
    cases.append((tmp_path / "rows.csv", "Is a directory"))
    for out, why in cases:
        with pytest.raises(ConfigError) as err:
            sweep.OutputLock(out).acquire()
        assert str(err.value) == f"--out {str(out)!r} cannot be written: {why}"


# ---- edges found by the second mutation run ----


def test_a_file_with_no_rows_yet_takes_the_header_of_its_first_row(tmp_path):
    """A header with a torn first row holds no row: the first row written
    rewrites the file under that row's own columns."""
    out = tmp_path / "rows.csv"
    out.write_bytes(HEADER.encode() + b"g000-pass")  # HEADER has a `preview` column
    store = sweep.open_rows(out)
    store.add(_row("g000-passive"))
    header = out.read_text().splitlines()[0].split(",")
    assert header == list(sweep.ID_COLUMNS + ("b_high",) + sweep.TIMING_COLUMNS)


def test_a_duplicated_parquet_row_keeps_the_latest_last(tmp_path):
    pytest.importorskip("pyarrow")
    out = tmp_path / "rows.parquet"
    _parquet(
        out,
        [_row("g000-passive", status="error"), _row("g001-passive"), _row("g000-passive")],
    )
    store = sweep.open_rows(out)
    assert list(store.rows) == ["g001-passive", "g000-passive"]
    assert store.rows["g000-passive"]["status"] == "ok"


def test_a_parquet_row_added_again_is_the_latest_and_last(tmp_path):
    pytest.importorskip("pyarrow")
    store = sweep.open_rows(tmp_path / "rows.parquet")
    store.add(_row("g000-passive", status="error"))
    store.add(_row("g001-passive"))
    store.add(_row("g000-passive"))
    assert list(store.rows) == ["g001-passive", "g000-passive"]
    assert store.rows["g000-passive"]["status"] == "ok"


def test_a_parquet_reader_error_without_words_still_makes_one_line(tmp_path, monkeypatch):
    pq = pytest.importorskip("pyarrow.parquet")

    def fails(path):
        raise OSError("")

    monkeypatch.setattr(pq, "read_table", fails)
    out = tmp_path / "rows.parquet"
    out.write_bytes(b"PAR1")
    assert _refused(out) == _not_ours(out, "not readable as Parquet: ")


def test_parquet_without_pyarrow_is_one_line_naming_the_extra(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "pyarrow", None)  # import pyarrow: ImportError
    with pytest.raises(ConfigError) as err:
        sweep.open_rows(tmp_path / "rows.parquet")
    assert str(err.value) == (
        "writing Parquet needs pyarrow: pip install 'seacd-drake[sweep]' (or use a .csv output)"
    )


def test_a_lock_file_removed_between_open_and_lock_is_made_again(tmp_path, monkeypatch):
    """The holder may remove its lock file just as another sweep opens it:
    the lock taken must be on the file that is there, not on the removed one."""
    import fcntl

    real, calls = fcntl.lockf, []

    def removed_first(fd, flags):
        calls.append(fd)
        if len(calls) == 1:
            os.unlink(tmp_path / "rows.csv.lock")
        return real(fd, flags)

    monkeypatch.setattr(fcntl, "lockf", removed_first)
    lock = sweep.OutputLock(tmp_path / "rows.csv")
    lock.acquire()
    try:
        assert len(calls) == 2
        assert lock.path.read_text() == f"pid {os.getpid()} on host {socket.gethostname()}\n"
    finally:
        lock.release()
