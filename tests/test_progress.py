"""Long jobs say how long: the run count and estimate before the first run,
then a tqdm bar (terminal) or one line per run (logs) with elapsed,
remaining and the run's name (issue 14, item 7)."""

from __future__ import annotations

import io
import os
import re
import subprocess
import sys

import pytest
from seacd_cli import run_cli, seacd_command

from seacd_drake.cli.main import main
from seacd_drake.controllers import STRATEGIES
from seacd_drake.report import progress
from seacd_drake.report.progress import ProgressBar, estimate_s, format_duration
from seacd_drake.scenarios import SCENARIOS


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_log_lines_give_count_estimate_elapsed_and_remaining():
    stream = io.StringIO()
    bar = ProgressBar(4, "bench", stream=stream, expected_s=125.0, workers=2)
    for name in ("a / x", "b / y", "c / z", "d / w"):
        bar.advance(name)
    bar.close()
    lines = stream.getvalue().splitlines()
    assert lines[0] == "bench: 4 runs, about 2 min on 2 workers"
    assert len(lines) == 5
    for i, (line, name) in enumerate(
        zip(lines[1:], ("a / x", "b / y", "c / z", "d / w"), strict=True), start=1
    ):
        assert re.fullmatch(rf"bench {i}/4 \[\d\d:\d\d<\d\d:\d\d\]  {re.escape(name)}", line)


def test_remaining_is_the_pace_so_far(monkeypatch):
    clock = iter([100.0, 110.0, 110.0])  # start, then 10 s after one run of four
    monkeypatch.setattr(progress.time, "perf_counter", lambda: next(clock))
    bar = ProgressBar(4, "sweep", stream=io.StringIO())
    bar.done = 1
    assert bar.remaining_s() == pytest.approx(30.0)  # 10 s a run, three to go


def test_terminal_gets_a_tqdm_bar_with_the_run_now_going():
    stream = Terminal()
    bar = ProgressBar(3, "reproduce ideal", stream=stream, expected_s=5.0)
    bar.now("control 1, b_high 10")
    seen_now = stream.getvalue()
    bar.advance("passive")
    bar.note("  a note above the bar")
    bar.advance("x")
    bar.advance("y")
    bar.close()
    text = stream.getvalue()
    assert text.startswith("reproduce ideal: 3 runs, about 5 s\n")
    assert "\r" in text and "3/3" in text  # redrawn in place, to the end
    assert re.search(r"\[\d\d:\d\d<\d\d:\d\d\]", text)  # elapsed < remaining
    assert "a note above the bar" in text
    assert "now: control 1, b_high 10" in seen_now or "now: control 1" in text


@pytest.mark.parametrize(
    ("times", "workers", "expected"),
    [
        ([1.0, 1.0, 1.0, 1.0], 2, 2.0),  # shared out
        ([5.0, 1.0], 2, 5.0),  # never below the longest run
        ([2.0, 2.0], 8, 2.0),  # more workers than runs
        ([], 4, 0.0),
    ],
)
def test_estimate_shares_runs_out_on_the_workers(times, workers, expected):
    assert estimate_s(times, workers) == pytest.approx(expected)


@pytest.mark.parametrize(
    ("seconds", "text"),
    [(0.2, "1 s"), (44.6, "45 s"), (130, "2 min"), (3 * 3600 + 5 * 60, "3 h 05 min")],
)
def test_format_duration(seconds, text):
    assert format_duration(seconds) == text


def test_typical_table_names_only_registered_scenarios_and_strategies():
    for scenario, row in progress.TYPICAL_RUN_S.items():
        assert scenario in SCENARIOS
        assert set(row) <= {*STRATEGIES, "optimal"}, scenario
        assert all(t > 0 for t in row.values())


def test_typical_study_table_names_only_studies():
    from seacd_drake.studies.reproduce import STUDIES

    assert set(progress.TYPICAL_STUDY_S) <= set(STUDIES)


def test_typical_run_scales_up_with_a_longer_duration_only():
    base = progress.typical_run_s("ideal", "passive")
    default = SCENARIOS["ideal"]().simulation.duration
    assert progress.typical_run_s("ideal", "passive", 2 * default) == pytest.approx(2 * base)
    assert progress.typical_run_s("ideal", "passive", default / 4) == pytest.approx(base)
    assert progress.typical_run_s("nope", "nope") == progress.UNLISTED_RUN_S


def test_bench_says_runs_and_estimate_before_the_first_run(tmp_path):
    # without Graphviz on PATH: the bench also says so, once, and what it wrote
    env = {**os.environ, "PATH": os.path.dirname(sys.executable)}
    out = tmp_path / "b"
    proc = subprocess.run(
        [
            *seacd_command(),
            "bench",
            "--scenario",
            "ideal",
            "--strategy",
            "passive",
            "--strategy",
            "locked",
            "--set",
            "duration=2",
            "--workers",
            "1",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.splitlines()
    notes = [line for line in lines if "Graphviz" in line]
    assert notes == [
        f"bench: Graphviz `dot` not found: wrote 2 diagrams as DOT source only "
        f"in {out}/diagrams/, no SVG (apt-get install graphviz)"
    ]
    assert sorted(p.name for p in (out / "diagrams").iterdir()) == [
        "ideal_locked.dot",
        "ideal_passive.dot",
    ]
    first = next(i for i, line in enumerate(lines) if line.startswith("bench"))
    assert re.fullmatch(r"bench: 2 runs, about \d+ s on 1 worker", lines[first])
    runs = [line for line in lines if re.match(r"bench \d/2 \[", line)]
    assert sorted(line.split("]  ")[1] for line in runs) == ["ideal / locked", "ideal / passive"]


def test_reproduce_says_runs_and_estimate_then_each_case(tmp_path, capsys):
    assert main(["reproduce", "mr", "--set", "duration=1.5", "--out", str(tmp_path)]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err[0] == (
        f"reproduce mr: typically {format_duration(progress.TYPICAL_STUDY_S['mr'])}"
        f" in all at the defaults (runs, figures, tables; 2 cores)"
    )
    err = err[1:]
    assert re.fullmatch(r"reproduce mr: 7 runs, about \d+ s", err[0])
    cases = [line for line in err if re.match(r"reproduce mr \d/7 \[", line)]
    assert len(cases) == 7 and cases[0].endswith("field off, 0 kPa")


def test_sweep_says_runs_and_estimate(tmp_path):
    spec = tmp_path / "s.yaml"
    spec.write_text(
        "scenario: ideal\nstrategies: [passive]\ngrid: {b_high: [10, 20]}\nset: {duration: 1.5}\n"
    )
    proc = run_cli("sweep", str(spec), "--out", str(tmp_path / "s.csv"), "--workers", "1")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.splitlines()
    assert re.fullmatch(r"sweep: 2 runs, about \d+ s on 1 worker", lines[0])
    assert sum(bool(re.match(r"sweep \d/2 \[\d\d:\d\d", line)) for line in lines) == 2
