"""Third-party strategies, damper laws and scenarios, in-process.

``--strategy FILE.py:FACTORY`` and ``module:FACTORY`` specs resolve to the
factory's name and build as the built-ins do (the same runs, the same
numbers); every bad spec is one line, exit 2, naming the spec. The example
plugin's damper law is checked against its closed form, and its scenario
against the ideal scenario with the same viscous coefficient. The installed
package (entry points) is exercised in ``test_plugin_install.py``.
"""

from __future__ import annotations

import json
import math
import os
import sys
from pathlib import Path

import numpy as np
import pytest

from seacd_drake.cli.main import main
from seacd_drake.controllers import STRATEGIES, StrategySpecError, registry, resolve_strategy
from seacd_drake.scenarios import SCENARIOS, make_scenario, register
from seacd_drake.simulation.experiment import simulate
from seacd_drake.systems.recording import STEP_START

ROOT = Path(__file__).resolve().parent.parent
PLUGIN = ROOT / "examples" / "plugin"
SKYHOOK_FILE = PLUGIN / "seacd_plugin_example" / "skyhook.py"
SHORT = ["--set", "duration=3"]

FACTORIES = """
from pydrake.systems.framework import LeafSystem
from seacd_drake.controllers.switching import make_bang_bang


def my_bang_bang(setup):
    return make_bang_bang(setup)


def raises(setup):
    raise RuntimeError("boom")


def not_supported(setup):
    raise ValueError("needs a test bed")


def no_port(setup):
    return LeafSystem()


def not_a_system(setup):
    return 42


class TwoWide(LeafSystem):
    def __init__(self):
        super().__init__()
        self.DeclareVectorOutputPort("damper_command", 2,
                                     lambda context, out: out.SetFromVector([0.0, 0.0]))


def two_wide(setup):
    return TwoWide()


NOT_CALLABLE = 3
"""


@pytest.fixture(autouse=True)
def clean_registry(monkeypatch):
    """Each test starts from the registry as imported and leaves it so."""
    strategies = dict(STRATEGIES)
    specs = dict(registry.RESOLVED_SPECS)
    scenarios = dict(SCENARIOS)
    monkeypatch.delenv(registry.SPECS_ENV, raising=False)
    yield
    STRATEGIES.clear()
    STRATEGIES.update(strategies)
    registry.RESOLVED_SPECS.clear()
    registry.RESOLVED_SPECS.update(specs)
    SCENARIOS.clear()
    SCENARIOS.update(scenarios)


@pytest.fixture
def factories(tmp_path) -> Path:
    path = tmp_path / "factories.py"
    path.write_text(FACTORIES)
    return path


def _summary(run) -> dict:
    out = run.summary()
    for key in ("sim_wall_s",):
        out.pop(key, None)
    return out


def test_a_file_spec_is_the_factory_by_its_name_and_runs_as_the_builtin(factories):
    spec = f"{factories}:my_bang_bang"
    assert resolve_strategy(spec) == "my_bang_bang"
    assert resolve_strategy(spec) == "my_bang_bang"  # resolved once, then known
    assert "my_bang_bang" in STRATEGIES
    scenario = make_scenario("ideal", overrides=["duration=3"])
    mine, builtin = simulate(scenario, spec), simulate(scenario, "bang-bang")
    assert mine.status == builtin.status == "ok"
    assert mine.strategy == "my_bang_bang" and mine.built.diagram.get_name() == "ideal_my_bang_bang"
    a, b = _summary(mine), _summary(builtin)
    assert a.pop("strategy") == "my_bang_bang" and b.pop("strategy") == "bang-bang"
    assert a == b  # the same diagram: the same numbers, to the last bit


def test_a_module_spec_resolves_from_the_current_folder(factories, monkeypatch):
    monkeypatch.chdir(factories.parent)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", os.getcwd())])
    assert resolve_strategy("factories:my_bang_bang") == "my_bang_bang"
    sys.modules.pop("factories", None)


def test_a_worker_process_resolves_the_names_its_parent_resolved(factories):
    resolve_strategy(f"{factories}:my_bang_bang")
    inherited = os.environ[registry.SPECS_ENV]
    # a spawned worker: the environment, not the registry, is inherited
    del STRATEGIES["my_bang_bang"]
    registry.RESOLVED_SPECS.clear()
    assert json.loads(inherited) == {"my_bang_bang": f"{factories}:my_bang_bang"}
    assert resolve_strategy("my_bang_bang") == "my_bang_bang"


@pytest.mark.parametrize(
    ("attr", "expected"),
    [
        ("raises", "its factory raised RuntimeError: boom"),
        ("not_supported", "needs a test bed"),
        ("no_port", "has no 'damper_command' output port"),
        ("not_a_system", "returned int, not a Drake LeafSystem"),
        ("two_wide", "its 'damper_command' output has size 2: accepted 1"),
        (
            "nope",
            "has no attribute 'nope' (callables there: TwoWide, my_bang_bang, no_port, "
            "not_a_system, not_supported, raises, two_wide)",
        ),
        ("NOT_CALLABLE", "NOT_CALLABLE is not callable"),
    ],
)
def test_a_bad_file_spec_is_one_line_exit_2_naming_it(factories, capsys, attr, expected):
    spec = f"{factories}:{attr}"
    assert main(["run", "--scenario", "ideal", "--strategy", spec, *SHORT]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) <= 2 and "Traceback" not in "".join(err)  # progress line + the error
    assert err[-1].startswith(f"seacd: error: strategy = {spec!r}")
    assert expected in err[-1]


@pytest.mark.parametrize(
    ("spec", "expected"),
    [
        ("missing_file.py:f", "no such file missing_file.py"),
        ("no_such_module_xyz:f", "no module 'no_such_module_xyz'"),
        ("no-such-strategy", "is unknown: accepted passive, locked, bang-bang"),
    ],
)
def test_a_spec_that_does_not_load_is_one_line_exit_2(capsys, spec, expected):
    assert main(["run", "--scenario", "ideal", "--strategy", spec]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [err[0]] and err[0].startswith(f"seacd: error: strategy = {spec!r}")
    assert expected in err[0]


def test_a_file_that_raises_on_import_is_one_line(tmp_path, capsys):
    path = tmp_path / "broken.py"
    path.write_text("import no_such_module_xyz\n")
    spec = f"{path}:f"
    assert (
        main(["bench", "--scenario", "ideal", "--strategy", spec, "--out", str(tmp_path / "b")])
        == 2
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        f"seacd: error: strategy = {spec!r}: {path} raised ModuleNotFoundError: "
        "No module named 'no_such_module_xyz'"
    ]


def test_two_factories_of_one_name_are_refused(factories, tmp_path):
    other = tmp_path / "other"
    other.mkdir()
    (other / "factories.py").write_text(FACTORIES)
    resolve_strategy(f"{factories}:my_bang_bang")
    with pytest.raises(StrategySpecError, match="the name 'my_bang_bang' is taken by"):
        resolve_strategy(f"{other / 'factories.py'}:my_bang_bang")


def test_a_spec_in_bench_compare_and_sweep_is_named_by_its_factory(factories, tmp_path, capsys):
    from seacd_drake.studies.compare import compare
    from seacd_drake.studies.sweep import expand, parse_spec, run_task

    spec = f"{factories}:my_bang_bang"
    out = tmp_path / "bench"
    assert (
        main(
            [
                "bench",
                "--scenario",
                "ideal",
                "--strategy",
                spec,
                "--strategy",
                f"{factories}:not_supported",
                *SHORT,
                "--workers",
                "1",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    table = capsys.readouterr().out
    assert "| ideal | my_bang_bang |" in table
    csv_text = (out / "results.csv").read_text()
    assert "ideal,my_bang_bang," in csv_text and "ideal,not_supported," in csv_text
    assert "needs a test bed" in csv_text  # the factory's ValueError: a skipped row

    scenario = make_scenario("ideal", overrides=["duration=3"])
    runs = compare(scenario, strategies=("passive", spec), with_optimal=False)
    assert [r.label for r in runs] == ["passive", "my_bang_bang"]

    sweep = parse_spec(
        {
            "scenario": "ideal",
            "strategies": [spec],
            "set": {"duration": 3},
            "grid": {"b_high": [50.0]},
        }
    )
    assert sweep.strategies == ("my_bang_bang",)
    row = run_task(expand(sweep)[0])
    assert row["strategy"] == "my_bang_bang" and row["status"] == "ok"


# ----------------------------------------------------------- the example plugin


@pytest.fixture
def example(monkeypatch):
    """The example plugin's package, importable from its source folder."""
    monkeypatch.syspath_prepend(str(PLUGIN))
    yield
    for name in [m for m in sys.modules if m.startswith("seacd_plugin_example")]:
        del sys.modules[name]


def test_eddy_current_torque_is_field_squared_times_speed(example):
    from seacd_plugin_example.eddy_current import EddyCurrentDamper

    law = EddyCurrentDamper(
        sigma=5.8e7,
        thickness=8e-3,
        pole_area=6e-3,
        radius=0.15,
        shape_factor=0.5,
        field_max=1.2,
        b0=2.0,
    )
    per_tesla2 = 0.5 * 5.8e7 * 8e-3 * 6e-3 * 0.15**2  # sigma d A r^2, by hand: 31.32
    assert per_tesla2 == pytest.approx(31.32)
    for field, edot in [(0.0, 1.0), (0.6, -2.0), (1.2, 0.5), (2.0, 0.5), (-1.0, 3.0)]:
        clipped = min(max(field, 0.0), 1.2)
        expected = (2.0 + per_tesla2 * clipped**2) * edot
        assert law.slip_torque(edot, field, 1.0) == pytest.approx(expected, rel=1e-12)
        assert law.slip_torque(edot, field, 1.0) * edot >= 0  # only dissipates
    assert law.command_range == (0.0, 1.2) and not law.can_stick
    with pytest.raises(ValueError, match="shape_factor = 1.5 is out of range"):
        EddyCurrentDamper(shape_factor=1.5)


@pytest.mark.parametrize("strategy", ["passive", "locked"])
def test_eddy_scenario_is_the_ideal_one_with_the_same_coefficient(example, strategy):
    from seacd_plugin_example.eddy_current import EddyCurrentDamper
    from seacd_plugin_example.scenario import EddyScenario

    from seacd_drake.systems import damper_laws

    register(EddyScenario)
    damper_laws.DAMPER_LAWS.setdefault("eddy-current", EddyCurrentDamper)
    try:
        eddy = make_scenario("eddy", overrides=["duration=3"])
        law = eddy.damper_law()
        b_high = law.viscous_coefficient(1.2) - law.viscous_coefficient(0.0)
        ideal = make_scenario("ideal", overrides=["duration=3", "b0=2", f"b_high={b_high!r}"])
        a, b = _summary(simulate(eddy, strategy)), _summary(simulate(ideal, strategy))
    finally:
        if damper_laws.DAMPER_LAWS.get("eddy-current") is EddyCurrentDamper:
            del damper_laws.DAMPER_LAWS["eddy-current"]
    assert a.pop("scenario") == "eddy" and b.pop("scenario") == "ideal"
    # The balance error is the residual of energies of ~1e4 J (damper): the
    # two laws' formulas round differently, so it agrees to their round-off.
    residual = 1e-14 * abs(b["damper_energy_j"])
    for key in a.keys() | b.keys():
        x, y = a.get(key), b.get(key)
        if isinstance(x, float) and isinstance(y, float) and not key.startswith("command"):
            floor = residual if key == "energy_balance_error_j" else 1e-12
            assert math.isclose(x, y, rel_tol=1e-9, abs_tol=floor), key
        elif not key.startswith("command"):
            assert x == y, key


def test_skyhook_is_high_exactly_when_absolute_and_relative_speed_agree(example):
    from seacd_plugin_example.skyhook import PERIOD, make_skyhook

    scenario = make_scenario("ideal", overrides=["duration=2.5"])
    STRATEGIES["skyhook"] = make_skyhook
    run = simulate(scenario, "skyhook")
    assert run.status == "ok"
    c = run.trace.columns
    t, wl, wm, command = run.trace.time, c["wl"], c["wm"], c["command"]
    low, high = scenario.command_range()
    # each step that starts on a sample k*PERIOD starts with the command the
    # law sets from the state there (the record at a step's start is after
    # the sample's update; every sample ends a step)
    on_sample = np.abs(t / PERIOD - np.round(t / PERIOD)) < 1e-6
    starts = np.flatnonzero((run.trace.kind == STEP_START) & on_sample & (t > 0))
    s = wl[starts] * (wl[starts] - wm[starts])
    # not at the ramp's knots, where wm jumps: which side the update reads is
    # Drake's choice there (the next sample follows the law again)
    smooth = wm[starts] == wm[starts - 1]
    clear = (np.abs(s) > 1e-9) & smooth
    assert (~smooth).sum() <= 2
    np.testing.assert_array_equal(command[starts][clear], np.where(s[clear] > 0, high, low))
    checked = int(clear.sum())
    assert checked > 1000 and (s[clear] < 0).sum() > 5  # both branches taken
    assert command[-1] == high  # after the move the arm's ringing is damped


def test_the_documented_controller_file_runs_as_documented(tmp_path, capsys, monkeypatch):
    """docs/plugins.md's factory file, saved as it says, through ``seacd run``."""
    text = (ROOT / "docs" / "plugins.md").read_text()
    code = text.split("```python\n", 1)[1].split("```", 1)[0]
    (tmp_path / "my_controller.py").write_text(code)
    monkeypatch.chdir(tmp_path)
    assert (
        main(
            [
                "run",
                "--scenario",
                "ideal",
                "--strategy",
                "my_controller.py:make_diverging",
                *SHORT,
                "--json",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert (out["strategy"], out["status"]) == ("make_diverging", "ok")
    assert out["damper_switches"] > 2
    assert (
        main(["run", "--scenario", "testbed", "--strategy", "my_controller.py:make_diverging"]) == 2
    )
    assert "diverging reads the exact error" in capsys.readouterr().err


def test_a_factory_that_raises_is_an_error_row_in_bench_and_exit_2_in_compare(
    factories, tmp_path, capsys
):
    spec = f"{factories}:raises"
    assert (
        main(
            [
                "bench",
                "--scenario",
                "ideal",
                "--strategy",
                spec,
                *SHORT,
                "--workers",
                "1",
                "--out",
                str(tmp_path / "b"),
            ]
        )
        == 3
    )
    assert "1 failed" in capsys.readouterr().err
    row = (tmp_path / "b" / "results.csv").read_text().splitlines()[1]
    assert ",raises,,error," in row and "its factory raised RuntimeError: boom" in row
    assert (
        main(
            [
                "compare",
                "--scenario",
                "ideal",
                "--strategy",
                spec,
                "--no-optimal",
                *SHORT,
                "--out",
                str(tmp_path / "c"),
            ]
        )
        == 2
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == (f"seacd: error: strategy = {spec!r}: its factory raised RuntimeError: boom")


def _entry_point(name: str, value: str, group: str):
    from importlib.metadata import EntryPoint

    return EntryPoint(name=name, value=value, group=group)


def test_a_broken_strategy_entry_point_is_one_line_naming_it(capsys):
    ep = _entry_point("broken-plugin", "no_such_module_xyz:make", registry.ENTRY_POINT_GROUP)
    STRATEGIES["broken-plugin"] = registry.entry_point_factory(ep)
    assert main(["run", "--scenario", "ideal", "--strategy", "broken-plugin"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "seacd: error: strategy = 'broken-plugin' (entry point "
        "no_such_module_xyz:make) cannot be loaded: ModuleNotFoundError: "
        "No module named 'no_such_module_xyz'"
    ]


def test_plugin_scenarios_register_as_builtins_and_a_broken_one_says_why(monkeypatch, example):
    from seacd_drake.scenarios import ConfigError, config, plugins, scenario_class

    group = plugins.ENTRY_POINT_GROUP
    eps = [
        _entry_point("eddy", "seacd_plugin_example.scenario:EddyScenario", group),
        _entry_point("ideal", "no_such_module_xyz:Cls", group),  # a built-in's name
        _entry_point("gone", "no_such_module_xyz:Cls", group),
        _entry_point("misnamed", "seacd_plugin_example.scenario:EddyScenario", group),
    ]
    monkeypatch.setattr(plugins, "plugin_entry_points", lambda g: eps if g == group else [])
    monkeypatch.setattr(config, "FAILED_PLUGINS", {})
    monkeypatch.setattr(plugins, "FAILED_PLUGINS", config.FAILED_PLUGINS)
    assert plugins.load_scenario_plugins() == ["eddy"]
    assert scenario_class("eddy").__name__ == "EddyScenario"
    assert scenario_class("ideal").__name__ == "IdealScenario"  # the built-in stays
    with pytest.raises(
        ConfigError,
        match=r"^scenario = 'gone' \(entry point "
        r"no_such_module_xyz:Cls\) cannot be loaded: ModuleNotFoundError",
    ):
        scenario_class("gone")
    with pytest.raises(ConfigError, match="is not a scenario class whose kind is 'misnamed'"):
        scenario_class("misnamed")


def test_damper_laws_by_name_and_a_broken_entry_point(monkeypatch):
    from seacd_drake.systems import damper_laws
    from seacd_drake.systems.dampers import ViscousDamper

    law = damper_laws.make_damper_law("viscous", b0=1.0, b_high=4.0)
    assert isinstance(law, ViscousDamper) and law.command_range == (1.0, 5.0)
    monkeypatch.setitem(
        damper_laws.DAMPER_LAWS,
        "gone",
        _entry_point("gone", "no_such_module_xyz:Law", damper_laws.ENTRY_POINT_GROUP),
    )
    with pytest.raises(
        ValueError,
        match=r"damper law = 'gone' \(entry point "
        r"no_such_module_xyz:Law\) cannot be loaded",
    ):
        damper_laws.damper_law_class("gone")
    with pytest.raises(
        ValueError,
        match="damper law = 'nope' is unknown: accepted viscous, mr-bingham, mr-bouc-wen, caliper",
    ):
        damper_laws.damper_law_class("nope")
    monkeypatch.setitem(damper_laws.DAMPER_LAWS, "not-a-law", lambda: 3.0)
    with pytest.raises(ValueError, match="made a float, not a DamperLaw"):
        damper_laws.make_damper_law("not-a-law")
