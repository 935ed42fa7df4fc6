"""Every option of every ``seacd`` command, given a bad value: exit 2, one
line on stderr that names the option (or field) and what is accepted, no
traceback, nothing run (issue 15, item 5). Output paths are refused before
the first run.

The cases run in-process (``main([...])``) to keep the suite fast; a few run
as subprocesses, as a user would. :func:`test_every_option_has_a_bad_case`
fails when a command gains an option that no case here walks.
"""

from __future__ import annotations

import argparse
import os
import stat
from pathlib import Path

import pytest
from seacd_cli import run_cli

from seacd_drake.cli import checks
from seacd_drake.cli.main import main, make_parser

LONG = "a" * 300  # a file name longer than any file system takes
SPEC = "spec.yaml"  # a valid sweep spec, written by the fixture

#: (command line, text the one line must hold); {file} is a regular file,
#: {dir} a folder, {pngdir} a folder named like a figure, all existing;
#: relative paths are inside a fresh folder
CASES: list[tuple[list[str], str]] = [
    # run
    (["run", "--scenario", "nope"], "scenario = 'nope' is unknown: accepted"),
    (["run", "--strategy", "nope"], "strategy = 'nope' is unknown: accepted"),
    (["run", "--config", "missing.yaml"], "config file 'missing.yaml' cannot be read"),
    (["run", "--config", "{dir}"], "cannot be read"),
    (["run", "--set", "Jl=-1"], "Jl = -1 is out of range: accepted >= 1e-06"),
    (["run", "--set", "nope=1"], "--set 'nope' is unknown"),
    (["run", "--set", "Jl"], "--set 'Jl' has no value"),
    (
        ["run", "--plot", "r.xyz"],
        "--plot 'r.xyz' is not accepted: a file name ending in .png, .pdf or .svg",
    ),
    (["run", "--plot", "/proc/r.png"], "--plot '/proc/r.png' cannot be created"),
    (["run", "--plot", "{file}/r.png"], "is not a folder"),
    (["run", "--plot", "{pngdir}"], "is a folder: expected a file"),
    (["run", "--plot", f"{LONG}.png"], "has a name longer than 255 bytes"),
    # fields
    (["fields", "--scenario", "nope"], "scenario = 'nope' is unknown"),
    # reproduce
    (["reproduce", "nope"], "study = 'nope' is unknown: accepted ideal"),
    (["reproduce", "ideal", "--out", "{file}"], "--out"),
    (["reproduce", "ideal", "--out", "/proc/study"], "--out '/proc/study' cannot be created"),
    (["reproduce", "ideal", "--set", "b_high=-5"], "b_high = -5 is out of range"),
    # diagram
    (
        ["diagram", "--out", "d.xyz"],
        "--out 'd.xyz' is not accepted: a file name ending in .dot, .svg or .png",
    ),
    (["diagram", "--out", "/proc/d.dot"], "--out '/proc/d.dot' cannot be created"),
    (["diagram", "--out", "{file}/d.dot"], "is not a folder"),
    (["diagram", "--out", "d.dot", "--depth", "0"], "--depth: 0 is out of range: accepted 1 to 10"),
    (["diagram", "--out", "d.dot", "--depth", "11"], "--depth: 11 is out of range"),
    (["diagram", "--out", "d.dot", "--depth", "-3"], "--depth: -3 is out of range"),
    (["diagram", "--out", "d.dot", "--depth", "99999999999999999999"], "--depth"),
    (["diagram", "--out", "d.dot", "--depth", "two"], "--depth: 'two' is not accepted: an integer"),
    (["diagram", "--out", "d.dot", "--scenario", "nope"], "scenario = 'nope'"),
    (["diagram", "--out", "d.dot", "--strategy", "nope"], "strategy = 'nope'"),
    (["diagram", "--out", "d.dot", "--config", "missing.yaml"], "cannot be read"),
    (["diagram", "--out", "d.dot", "--set", "k=0"], "k = 0 is out of range"),
    # analyze
    (["analyze", "--scenario", "nope"], "scenario = 'nope'"),
    (["analyze", "--config", "missing.yaml"], "cannot be read"),
    (["analyze", "--set", "k=nan"], "k = nan is not accepted"),
    (["analyze", "--plot", "{dir}"], "--plot"),
    (["analyze", "--plot", "/proc/b.png"], "cannot be created"),
    # bench
    (["bench", "--out", "{file}"], "--out"),
    (["bench", "--out", "/proc/bench"], "--out '/proc/bench' cannot be created"),
    (["bench", "--out", "b", "--scenario", "nope"], "scenario = 'nope'"),
    (["bench", "--out", "b", "--strategy", "nope"], "strategy = 'nope'"),
    (["bench", "--out", "b", "--set", "nope=1"], "--set nope"),
    (
        ["bench", "--out", "b", "--workers", "0"],
        f"--workers: 0 is out of range: accepted 1 to {4 * (os.cpu_count() or 1)}",
    ),
    (["bench", "--out", "b", "--workers", "-2"], "--workers: -2 is out of range"),
    (["bench", "--out", "b", "--workers", "many"], "--workers"),
    # sweep
    (["sweep", "missing.yaml"], "sweep spec 'missing.yaml' cannot be read"),
    (
        ["sweep", SPEC, "--out", "s.txt"],
        "--out 's.txt' is not accepted: a file name ending in .csv or .parquet",
    ),
    (["sweep", SPEC, "--out", "/proc/s.csv"], "--out '/proc/s.csv' cannot be created"),
    (["sweep", SPEC, "--out", "{file}/s.csv"], "is not a folder"),
    (["sweep", SPEC, "--out", "s.csv", "--workers", "0"], "--workers = 0 is out of range"),
    (["sweep", SPEC, "--out", "s.csv", "--max-runs", "0"], "--max-runs = 0 is out of range"),
    (["sweep", SPEC, "--out", "s.csv", "--workers", "x"], "--workers"),
    (["sweep", SPEC, "--out", "s.csv", "--scheduler", "nowhere"], "--scheduler = 'nowhere'"),
    (["sweep", SPEC, "--out", "s.csv", "--plot", "p.xyz"], "--plot 'p.xyz' is not accepted"),
    # animate
    (["animate", "--out", "a.png"], "--out 'a.png' is not accepted: a file name ending in .html"),
    (["animate", "--out", "/proc/a.html"], "--out '/proc/a.html' cannot be created"),
    (["animate", "--out", "a.html", "--fps", "0"], "--fps: 0 is out of range: accepted 1 to 1000"),
    (["animate", "--out", "a.html", "--fps", "5000"], "--fps: 5000 is out of range"),
    (["animate", "--out", "a.html", "--fps", "nan"], "--fps: nan is out of range"),
    (["animate", "--out", "a.html", "--fps", "inf"], "--fps: inf is out of range"),
    (["animate", "--out", "a.html", "--t-start", "-1"], "--t-start: -1 is out of range"),
    (
        ["animate", "--out", "a.html", "--t-start", "1e9"],
        "--t-start = 1e+09 is out of range: accepted 0 to 20 s",
    ),
    (["animate", "--out", "a.html", "--t-end", "0"], "--t-end: 0 is out of range"),
    (["animate", "--out", "a.html", "--max-frames", "0"], "--max-frames: 0 is out of range"),
    (
        [
            "animate",
            "--out",
            "a.html",
            "--set",
            "duration=200",
            "--t-start",
            "0",
            "--t-end",
            "1e9",
            "--fps",
            "1000",
        ],
        "the window [0, 200] s at --fps 1000 is 200,001 frames: accepted up to --max-frames "
        "100,000",
    ),
    (
        ["animate", "--out", "a.html", "--fps", "10", "--max-frames", "40"],
        "the window [0.7, 5] s at --fps 10 is 44 frames: accepted up to --max-frames 40",
    ),
    (
        ["animate", "--out", "a.html", "--t-start", "2", "--t-end", "1.5"],
        "--t-end = 1.5 is out of range: accepted > --t-start",
    ),
    (
        ["animate", "--out", "a.html", "--t-start", "10"],
        "--t-start = 10 is not before the window's default end (5 s",
    ),
    (["animate", "--out", "a.html", "--scenario", "nope"], "scenario = 'nope'"),
    (["animate", "--out", "a.html", "--strategy", "nope"], "strategy = 'nope'"),
    (["animate", "--out", "a.html", "--config", "missing.yaml"], "cannot be read"),
    (["animate", "--out", "a.html", "--set", "duration=0"], "duration = 0 is out of range"),
    # optimal
    (["optimal", "--step", "0"], "--step: 0 is out of range: accepted 0.0001 to 0.5 s"),
    (["optimal", "--step", "-1"], "--step: -1 is out of range"),
    (["optimal", "--step", "nan"], "--step: nan is out of range"),
    (["optimal", "--solver", "nope"], "--solver: invalid choice: 'nope'"),
    (["optimal", "--plot", "o.xyz"], "--plot 'o.xyz' is not accepted"),
    (
        ["optimal", "--schedule", "s.png"],
        "--schedule 's.png' is not accepted: a file name ending in .csv",
    ),
    (["optimal", "--schedule", "/proc/s.csv"], "cannot be created"),
    (["optimal", "--scenario", "nope"], "scenario = 'nope'"),
    (["optimal", "--config", "missing.yaml"], "cannot be read"),
    (["optimal", "--set", "effort_budget=-1"], "effort_budget = -1 is out of range"),
    # compare
    (["compare", "--out", "{file}"], "--out"),
    (["compare", "--out", "/proc/cmp"], "--out '/proc/cmp' cannot be created"),
    (["compare", "--optimal-step", "0"], "--optimal-step: 0 is out of range"),
    (["compare", "--strategy", "missing_file.py:make"], "missing_file.py"),
    (["design", "--scenario", "ideal"], "--scenario 'ideal' is not accepted"),
    (["design", "--strategy", "nope"], "strategy = 'nope' is unknown"),
    (["design", "--target", "foo"], "--target 'foo' is not accepted"),
    (["design", "--target", "max_overshoot_deg=1", "--set", "nope=1"], "--set 'nope' is unknown"),
    (
        ["design", "--target", "max_overshoot_deg=1", "--grid", "R1=5"],
        "--grid R1 = 5 is out of range",
    ),
    (["design", "--size", "big"], "--size: invalid choice"),
    (["design", "--starts", "-1"], "--starts: -1 is out of range"),
    (["design", "--max-evaluations", "1"], "--max-evaluations: 1 is out of range"),
    (
        ["design", "--target", "max_overshoot_deg=1", "--out", "/proc/x"],
        "--out '/proc/x' cannot be created",
    ),
    (
        ["design", "--target", "max_overshoot_deg=1", "--scheduler", "tls://x:1"],
        "--scheduler = 'tls://x:1' is not accepted",
    ),
    (["design", "--workers", "0"], "--workers: 0 is out of range"),
    (["compare", "--scenario", "nope"], "scenario = 'nope'"),
    (["compare", "--config", "missing.yaml"], "cannot be read"),
    (["compare", "--set", "b0=-1"], "b0 = -1 is out of range"),
]


@pytest.fixture
def places(tmp_path, monkeypatch) -> dict[str, str]:
    """A fresh working folder with a regular file, a folder and a sweep spec."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "plain.txt").write_text("not a folder\n")
    (tmp_path / "folder").mkdir()
    (tmp_path / "shot.png").mkdir()
    (tmp_path / SPEC).write_text("scenario: ideal\nstrategies: [passive]\ngrid: {b_high: [10]}\n")
    return {
        "file": str(tmp_path / "plain.txt"),
        "dir": str(tmp_path / "folder"),
        "pngdir": str(tmp_path / "shot.png"),
    }


def _filled(argv: list[str], places: dict[str, str]) -> list[str]:
    return [a.format(**places) for a in argv]


@pytest.mark.parametrize(("argv", "expected"), CASES, ids=[" ".join(c[0]) for c in CASES])
def test_bad_option_is_one_line_and_exit_2(argv, expected, places, capsys):
    before = sorted(os.listdir("."))
    assert main(_filled(argv, places)) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert "Traceback" not in captured.err
    assert expected in lines[0], lines[0]
    assert "running" not in captured.err and captured.out == ""  # nothing ran
    assert sorted(os.listdir(".")) == before  # nothing written


def _options() -> set[tuple[str, str]]:
    parser = make_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    found = set()
    for name, command in sub.choices.items():
        for action in command._actions:
            if isinstance(action, argparse._HelpAction | argparse._StoreTrueAction):
                continue
            found.add((name, action.option_strings[0] if action.option_strings else action.dest))
    return found


def test_every_option_has_a_bad_case():
    walked = set()
    for argv, _ in CASES:
        for i, arg in enumerate(argv[1:], start=1):
            if arg.startswith("--") and i + 1 <= len(argv):
                walked.add((argv[0], arg))
        positional = [a for a in argv[1:2] if not a.startswith("--")]
        if positional:
            walked.add((argv[0], {"reproduce": "study", "sweep": "spec"}[argv[0]]))
    missing = _options() - walked
    assert not missing, f"options without a bad-value case: {sorted(missing)}"


@pytest.mark.parametrize(
    "argv",
    [
        ["diagram", "--out", "d.xyz"],
        ["animate", "--out", "/proc/a.html"],
        ["bench", "--workers", "0"],
    ],
)
def test_bad_option_in_a_subprocess(argv, tmp_path):
    proc = run_cli(*argv)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr


# ---------------------------------------------------------------- the checks


def test_output_file_accepts_new_and_existing_files(tmp_path):
    assert (
        checks.output_file("--out", tmp_path / "new" / "deeper" / "f.png", (".png",))
        == tmp_path / "new" / "deeper" / "f.png"
    )
    assert not (tmp_path / "new").exists()  # checking creates nothing
    existing = tmp_path / "f.PNG"
    existing.write_bytes(b"x")
    assert checks.output_file("--out", existing, (".png",)) == existing
    assert existing.read_bytes() == b"x"  # probing does not touch the content


def test_output_dir_accepts_existing_and_creatable_folders(tmp_path):
    assert checks.output_dir("--out", tmp_path) == tmp_path
    assert checks.output_dir("--out", tmp_path / "a" / "b") == tmp_path / "a" / "b"
    assert list(tmp_path.iterdir()) == []  # no probe file left behind


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_folder_is_refused(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(stat.S_IRUSR | stat.S_IXUSR)
    try:
        with pytest.raises(checks.PathError, match="is not writable"):
            checks.output_dir("--out", folder)
        with pytest.raises(checks.PathError, match="is not writable"):
            checks.output_file("--out", folder / "f.png", (".png",))
    finally:
        folder.chmod(stat.S_IRWXU)


def test_read_only_file_is_refused_where_the_kernel_refuses(tmp_path):
    target = Path("/proc/version")  # a file nobody, root included, may write
    if not target.exists():
        pytest.skip("no /proc here")
    with pytest.raises(checks.PathError, match="is not writable"):
        checks.output_file("--out", target.with_name("version"), ("",))


@pytest.mark.parametrize(
    ("bounds", "text", "ok"),
    [
        ({"gt": 0.0}, "1e-300", True),
        ({"gt": 0.0}, "0", False),
        ({"ge": 1.0, "le": 2.0}, "2", True),
        ({"ge": 1.0, "le": 2.0}, "2.0000001", False),
        ({}, "nan", False),
        ({}, "-inf", False),
        ({}, "1e400", False),
        ({}, "12abc", False),
    ],
)
def test_number_type_refuses_exactly_outside_its_range(bounds, text, ok):
    parse = checks.number(**bounds)
    if ok:
        assert parse(text) == float(text)
    else:
        with pytest.raises(argparse.ArgumentTypeError):
            parse(text)
