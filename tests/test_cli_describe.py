"""A CLI that describes itself and stays quiet: ``--version``, ``--help``,
``seacd fields``, ``--config`` choosing the scenario and strategy, Drake's
log lines, the Graphviz notice (issue 14, items 3 and 4)."""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
from importlib.metadata import version

import pytest
from seacd_cli import run_cli, seacd_command

from seacd_drake.cli.main import COMMANDS, configure_logging, main, make_parser
from seacd_drake.controllers import STRATEGIES
from seacd_drake.scenarios import SCENARIOS, field_index, scenario_class
from seacd_drake.scenarios.config import describe_range, get_value

#: timing fields differ between two runs of the same case
TIMING = ("sim_wall_s", "wall_s", "cpu_s")


def _drop_timing(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in TIMING and "wall" not in k}


def test_version_is_the_installed_distributions():
    proc = run_cli("--version")
    assert proc.returncode == 0
    assert proc.stdout.strip() == f"seacd {version('seacd-drake')}"


def test_help_has_one_line_per_command_and_a_users_blurb():
    text = make_parser().format_help()
    sub = next(a for a in make_parser()._actions if a.dest == "command")
    assert len(sub.choices) == len(COMMANDS) == len(sub._choices_actions)
    for action in sub._choices_actions:
        assert action.dest in text and action.help, action.dest
    assert "composes" not in text and "SEA-CD" in text
    assert "--version" in text and "--verbose" in text


@pytest.mark.parametrize("command", ["run", "animate", "diagram", "bench"])
def test_help_lists_every_scenario_and_strategy(command, capsys):
    with pytest.raises(SystemExit) as exit_:
        main([command, "--help"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    for name in [*SCENARIOS, *STRATEGIES]:
        assert any(line.split()[:1] == [name] for line in lines), name
    if command != "bench":
        assert "default ideal" in out and "default bang-bang" in out
    else:  # the bench runs them all by default
        assert "(default)" not in out


@pytest.mark.parametrize("kind", sorted(SCENARIOS))
def test_fields_json_is_every_field_with_its_default_unit_range(kind, capsys):
    assert main(["fields", "--scenario", kind, "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert listed["scenario"] == kind
    index = field_index(scenario_class(kind))
    rows = {r["name"]: r for r in listed["fields"]}
    assert list(rows) == list(index)  # every field, once, in declaration order
    defaults = scenario_class(kind)()
    for name, (path, f, tp) in index.items():
        row = rows[name]
        assert row["default"] == get_value(defaults, path), name
        assert row["unit"] == f.metadata["unit"] and row["doc"] == f.metadata["doc"]
        if tp in (int, float):
            # the listed range is the one the checks refuse by
            assert describe_range({**f.metadata, "unit": ""}) in row["accepted"]


def test_fields_table_names_each_field_once(capsys):
    assert main(["fields", "--scenario", "ideal"]) == 0
    out = capsys.readouterr().out
    lines = [line for line in out.splitlines() if line.startswith("| ")][1:]
    assert [line.split("|")[1].strip() for line in lines] == list(
        field_index(scenario_class("ideal"))
    )
    assert "| Jl | 5 | kg·m² | >= 1e-06 and <= 1e+06 | arm (load) inertia |" in out
    for line in lines:  # five cells in every row: a "|" in a doc is escaped
        assert len(line.replace("\\|", "").split("|")) == 7, line


def test_fields_refuses_an_unknown_scenario(capsys):
    assert main(["fields", "--scenario", "nope"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "scenario = 'nope' is unknown: accepted" in err[0]


def _run_json(capsys, *args: str) -> dict:
    code = main(["run", "--json", *args])
    out = capsys.readouterr().out
    assert code == 0, out
    return json.loads(out)


def test_config_file_chooses_scenario_and_strategy(tmp_path, capsys):
    config = tmp_path / "c.yaml"
    config.write_text("scenario: mr\nstrategy: passive\nduration: 2\n")
    from_file = _run_json(capsys, "--config", str(config))
    assert (from_file["scenario"], from_file["strategy"]) == ("mr", "passive")
    spelled = _run_json(capsys, "--scenario", "mr", "--strategy", "passive", "--set", "duration=2")
    assert _drop_timing(from_file) == _drop_timing(spelled)  # the file's field applied too


def test_command_line_wins_over_the_config_file(tmp_path, capsys):
    config = tmp_path / "c.yaml"
    config.write_text("scenario: mr\nstrategy: passive\nduration: 2\n")
    won = _run_json(capsys, "--config", str(config), "--scenario", "ideal", "--strategy", "locked")
    spelled = _run_json(
        capsys, "--scenario", "ideal", "--strategy", "locked", "--set", "duration=2"
    )
    assert (won["scenario"], won["strategy"]) == ("ideal", "locked")
    assert _drop_timing(won) == _drop_timing(spelled)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("scenario: 3\n", "scenario = 3 is not accepted: a scenario name"),
        ("strategy: [a]\n", "strategy = ['a'] is not accepted: a strategy name"),
        ("scenario: nope\n", "scenario = 'nope' is unknown: accepted"),
        ("strategy: nope\nduration: 2\n", "strategy = 'nope' is unknown: accepted"),
    ],
)
def test_bad_selection_in_a_config_file_is_one_line(tmp_path, capsys, text, message):
    config = tmp_path / "c.yaml"
    config.write_text(text)
    assert main(["run", "--config", str(config)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


def test_drake_info_lines_only_under_verbose(caplog):
    from pydrake.geometry import Meshcat, MeshcatParams

    caplog.set_level(logging.DEBUG, logger="")  # the handler takes all; the logger filters
    try:
        for verbose in (False, True):
            configure_logging(verbose)
            caplog.clear()
            Meshcat(MeshcatParams(host="localhost"))  # Drake logs "listening" at INFO
            said = any("listening" in r.getMessage() for r in caplog.records if r.name == "drake")
            assert said == verbose
    finally:
        configure_logging(False)


def test_animate_says_no_listening_line_even_verbose(tmp_path):
    out = tmp_path / "a.html"
    proc = run_cli(
        "--verbose",
        "animate",
        "--scenario",
        "ideal",
        "--strategy",
        "passive",
        "--set",
        "duration=1.5",
        "--t-end",
        "1.2",
        "--fps",
        "10",
        "--out",
        str(out),
    )
    assert proc.returncode == 0, proc.stderr
    assert out.stat().st_size > 0
    assert "listening for connections" not in proc.stderr and "INFO" not in proc.stderr


def _without_graphviz(*args: str, cwd) -> subprocess.CompletedProcess:
    env = {**os.environ, "PATH": os.path.dirname(sys.executable)}  # no `dot` on it
    return subprocess.run(
        [*seacd_command(), *args], capture_output=True, text=True, timeout=120, env=env, cwd=cwd
    )


def test_missing_graphviz_is_said_once_with_what_was_written(tmp_path):
    proc = _without_graphviz("diagram", "--scenario", "ideal", "--out", "d.svg", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    notes = [line for line in proc.stderr.splitlines() if "Graphviz" in line]
    assert len(notes) == 1
    assert str(tmp_path / "d.dot") in notes[0] or "d.dot" in notes[0]
    assert "d.svg" in notes[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.dot"]


def test_diagram_dot_writes_only_the_dot(tmp_path):
    proc = _without_graphviz("diagram", "--scenario", "ideal", "--out", "d.dot", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "Graphviz" not in proc.stderr  # nothing missing: DOT was asked for
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.dot"]


def test_selection_keys_are_not_fields(tmp_path):
    from seacd_drake.scenarios import config_selection, parse_yaml

    scenario = parse_yaml("ideal", "scenario: mr\nstrategy: mpc\nb_high: 7\n")
    assert scenario.kind == "ideal" and scenario.damper.b_high == 7.0
    path = tmp_path / "c.yaml"
    path.write_text("scenario: mr\nb_high: 7\n")
    assert config_selection(path) == {"scenario": "mr"}
    path.write_text("b_high: 7\n")
    assert config_selection(path) == {}
