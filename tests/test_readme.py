"""The README keeps its promises: every Python snippet runs, and CI runs the
two set-up commands exactly as the README gives them."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def _blocks(language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", README, flags=re.S)


@pytest.mark.parametrize(
    "snippet", _blocks("python"), ids=lambda code: code.strip().splitlines()[-1][:40]
)
def test_every_python_snippet_of_the_readme_runs(snippet, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    exec(compile(snippet, "README.md", "exec"), {"__name__": "__readme__"})
    if "print(" in snippet:
        assert capsys.readouterr().out.strip()  # what it prints is there


def test_the_readme_has_python_snippets():
    assert len(_blocks("python")) >= 3


def test_ci_runs_the_two_setup_commands_exactly():
    first = _blocks("bash")[0].strip().splitlines()
    commands = [line.split("#")[0].strip() for line in first[:2]]
    assert commands == ["pip install . && seacd bench", "pip install '.[test]' && pytest -q"]
    ci = (ROOT / ".ci" / "run").read_text()
    for command in commands:
        assert re.search(rf"^\s*{re.escape(command)}\s*(#.*)?$", ci, flags=re.M), command
