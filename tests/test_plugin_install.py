"""The example plugin installed as a user installs it, and run by ``seacd``.

``pip install --no-deps --no-build-isolation --no-index --target DIR
examples/plugin`` (offline; seacd-drake itself comes from this interpreter),
then ``seacd`` with ``PYTHONPATH=DIR``: its entry points register the
``skyhook`` strategy, the ``eddy-current`` damper law and the ``eddy``
scenario, and ``seacd bench`` lists the plugin's rows. A
``--strategy FILE.py:FACTORY`` controller runs through ``seacd run`` and
``seacd bench`` without any install.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from seacd_cli import seacd_command

ROOT = Path(__file__).resolve().parent.parent
PLUGIN = ROOT / "examples" / "plugin"
SKYHOOK_SPEC = f"{PLUGIN / 'seacd_plugin_example' / 'skyhook.py'}:make_skyhook"
SHORT = ["--set", "duration=3"]


@pytest.fixture(scope="module")
def plugin_env(tmp_path_factory) -> dict[str, str]:
    """The environment of a process that sees the installed plugin."""
    work = tmp_path_factory.mktemp("plugin")
    source = work / "src"
    # a copy, so the build leaves nothing in the repository's tree
    shutil.copytree(
        PLUGIN, source, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__")
    )
    target = work / "site"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--no-deps",
            "--no-build-isolation",
            "--no-index",
            "--quiet",
            "--target",
            str(target),
            str(source),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    if proc.returncode != 0 and "invalid command 'bdist_wheel'" in proc.stdout + proc.stderr:
        pytest.skip(
            "pip cannot build the plugin offline here: this setuptools needs the "
            "'wheel' package (pip install wheel)"
        )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    path = os.pathsep.join(p for p in (str(target), os.environ.get("PYTHONPATH")) if p)
    return {**os.environ, "PYTHONPATH": path}


def _seacd(*args: str, env=None, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*seacd_command(), *args], capture_output=True, text=True, timeout=300, env=env, cwd=cwd
    )


def _rows(folder: Path) -> list[dict]:
    with open(folder / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


def test_the_entry_points_register_a_strategy_a_damper_law_and_a_scenario(plugin_env, tmp_path):
    code = (
        "from seacd_drake.controllers import STRATEGIES\n"
        "from seacd_drake.scenarios import PLUGIN_SCENARIOS, SCENARIOS\n"
        "from seacd_drake.systems.damper_laws import damper_law_class\n"
        "print(list(STRATEGIES), PLUGIN_SCENARIOS, 'eddy' in SCENARIOS,\n"
        "      damper_law_class('eddy-current').__name__)\n"
    )
    # run outside the checkout: `python -c` puts the current folder first on
    # sys.path, and the checkout's seacd_drake/ (without controllers/, which
    # installs from its own folder) would shadow the installed package
    proc = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        env=plugin_env,
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split("] ")[0].endswith("'mpc', 'skyhook'")  # after the built-ins
    assert proc.stdout.strip().endswith("('eddy',) True EddyCurrentDamper")


def test_bench_lists_the_installed_strategy(plugin_env, tmp_path):
    out = tmp_path / "bench"
    proc = _seacd(
        "bench",
        "--scenario",
        "ideal",
        "--strategy",
        "skyhook",
        "--strategy",
        "passive",
        *SHORT,
        "--workers",
        "1",
        "--out",
        str(out),
        env=plugin_env,
    )
    assert proc.returncode == 0, proc.stderr
    assert "| ideal | skyhook |" in proc.stdout and "| ideal | passive |" in proc.stdout
    rows = {r["strategy"]: r for r in _rows(out)}
    assert rows["skyhook"]["status"] == "ok"
    # damping after the move: less ringing energy than the passive SEA
    assert float(rows["skyhook"]["ise_deg2s"]) < float(rows["passive"]["ise_deg2s"])


def test_the_plugin_scenario_runs_with_its_damper_law(plugin_env):
    proc = _seacd(
        "run", "--scenario", "eddy", "--strategy", "skyhook", *SHORT, "--json", env=plugin_env
    )
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert (out["scenario"], out["strategy"], out["status"]) == ("eddy", "skyhook", "ok")
    assert out["damper_switches"] >= 1


def test_a_file_spec_controller_runs_through_run_and_bench_uninstalled(tmp_path):
    proc = _seacd("run", "--scenario", "ideal", "--strategy", SKYHOOK_SPEC, *SHORT, "--json")
    assert proc.returncode == 0, proc.stderr
    run = json.loads(proc.stdout)
    assert (run["strategy"], run["status"]) == ("make_skyhook", "ok")
    out = tmp_path / "bench"
    proc = _seacd(
        "bench",
        "--scenario",
        "ideal",
        "--scenario",
        "testbed",
        "--strategy",
        SKYHOOK_SPEC,
        *SHORT,
        "--workers",
        "1",
        "--out",
        str(out),
    )
    assert proc.returncode == 0, proc.stderr
    assert "| ideal | make_skyhook |" in proc.stdout
    rows = {r["scenario"]: r for r in _rows(out)}
    assert rows["ideal"]["status"] == "ok"
    assert float(rows["ideal"]["ise_deg2s"]) == pytest.approx(run["ise_deg2s"], rel=1e-9)
    # the factory refuses the sampled test bed: a skipped row with its reason
    assert rows["testbed"]["status"] == "skipped"
    assert "skyhook needs the arm's velocity" in rows["testbed"]["error"]
