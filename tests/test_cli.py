"""The `seacd` command as a user runs it (subprocesses of the installed CLI).

The issue's bad-input cases (exit 2, one line, no traceback) are run in
``test_validation.py``; this file checks the successful contract: one JSON
object with the issue's keys and no NaN, the DOT diagram, and a short
``reproduce`` study.
"""

from __future__ import annotations

import csv
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ISSUE_KEYS = {
    "scenario",
    "strategy",
    "crossing_time_s",
    "max_overshoot_deg",
    "ringing_time_s",
    "settling_time_s",
    "ise_deg2s",
    "damping_effort_s",
    "damper_energy_j",
    "peak_spring_torque_nm",
    "peak_damper_torque_nm",
    "damper_switches",
    "sim_wall_s",
}


def seacd(*args: str, cwd=None) -> subprocess.CompletedProcess:
    exe = shutil.which("seacd", path=str(Path(sys.executable).parent))
    cmd = [exe] if exe else [sys.executable, "-m", "seacd_drake.cli.main"]
    return subprocess.run([*cmd, *args], capture_output=True, text=True, timeout=300, cwd=cwd)


def _no_nan(text: str):
    def refuse(name):
        raise AssertionError(f"{name} in the JSON")

    return json.loads(text, parse_constant=refuse)


@pytest.mark.parametrize(
    ("strategy", "extra"),
    [
        ("bang-bang", []),
        ("passive", ["--set", "duration=3"]),  # still ringing: metrics that do not exist
    ],
)
def test_run_json_prints_one_object_with_the_issue_keys(strategy, extra):
    proc = seacd("run", "--scenario", "ideal", "--strategy", strategy, "--json", *extra)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 1  # exactly one object; progress went to stderr
    out = _no_nan(lines[0])
    assert ISSUE_KEYS <= out.keys()
    assert out["scenario"] == "ideal" and out["strategy"] == strategy
    assert out["sim_wall_s"] > 0
    for key, value in out.items():
        assert value is None or not isinstance(value, float) or math.isfinite(value), key
    if strategy == "passive":
        assert out["ringing_time_s"] is None and out["settling_time_s"] is None
        assert out["damping_effort_s"] == 0.0 and out["damper_switches"] == 0
    else:
        assert out["damper_switches"] > 0 and out["ringing_time_s"] is not None


def test_diagram_writes_dot(tmp_path):
    out = tmp_path / "bb.dot"
    proc = seacd("diagram", "--scenario", "ideal", "--strategy", "bang-bang", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    text = out.read_text()
    assert text.lstrip().startswith("digraph")
    for name in ("sea_plant", "motor_motion", "bang-bang", "recorder"):
        assert name in text
    assert str(out) in proc.stdout


def test_reproduce_ideal_writes_the_table_and_figures(tmp_path):
    out = tmp_path / "ideal"
    proc = seacd("reproduce", "ideal", "--out", str(out), "--set", "duration=2.5")
    assert proc.returncode == 0, proc.stderr
    with open(out / "table.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    # the passive SEA, then b_high 10..200 under control 1 and control 2
    assert len(rows) == 11
    assert rows[0]["case"] == "passive SEA"
    assert (out / "table.md").read_text() == proc.stdout
    for figure in (
        "responses_control1.png",
        "responses_control2.png",
        "passive.png",
        "control1_vs_control2.png",
    ):
        assert (out / figure).stat().st_size > 1000


def test_reproduce_testbed_writes_its_tables_and_figures(tmp_path):
    """The whole study on short runs: every case, the summary and the
    resonance table, every figure (the study's shape, not its numbers)."""
    out = tmp_path / "testbed"
    proc = seacd("reproduce", "testbed", "--out", str(out), "--set", "duration=2")
    assert proc.returncode == 0, proc.stderr
    with open(out / "runs.csv", newline="") as f:
        runs = list(csv.DictReader(f))
    assert len(runs) == 17  # three cases x five seeds, then SEA-CD and SEA at a larger ki
    assert all(r["status"] == "ok" for r in runs)
    table = (out / "table.md").read_text()
    assert table == proc.stdout and "SEA-CD" in table and "late" in table
    for figure in ("sea.png", "stiff.png", "sea_cd.png", "cases.png", "resonance.png"):
        assert (out / figure).stat().st_size > 0
