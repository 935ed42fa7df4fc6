"""Validation at the door: every bad input is one line, exit 2, no traceback.

The CLI cases are the issue's list, run as a user runs them (a subprocess
of the installed ``seacd``). The field audit walks every registered
scenario, so a field added later without a documented range fails here.
"""

from __future__ import annotations

import dataclasses as dc
import math
import re

import pytest
from seacd_cli import run_cli

from seacd_drake.analysis.linearization import NotLinearizableError
from seacd_drake.controllers import STRATEGIES
from seacd_drake.diagrams import build
from seacd_drake.scenarios import (
    SCENARIOS,
    ConfigError,
    IdealScenario,
    apply_overrides,
    field_index,
    leaf_fields,
    make_scenario,
    parse_yaml,
    scenario_class,
    validate,
)
from seacd_drake.simulation.experiment import simulate

# (extra args, the field or name the message must name, the value it must show)
ISSUE_CASES = [
    (["--set", "b_high=-5"], "b_high", "-5"),
    (["--set", "Jl=nan"], "Jl", "nan"),
    (["--scenario", "nope"], "scenario", "nope"),
    (["--strategy", "nope"], "strategy", "nope"),
    (["--set", "nope=1"], "nope", "nope"),
    (["--set", "b_high"], "b_high", "b_high"),
    (["--set", "duration=-1"], "duration", "-1"),
]
MR_CASE = (["--scenario", "mr", "--set", "yield_stress_on=1e9"], "yield_stress_on", "1e+09")


def _cli_args(extra: list[str]) -> list[str]:
    args = ["run", "--scenario", "ideal", "--strategy", "bang-bang", "--json"]
    for flag in ("--scenario", "--strategy"):
        if flag in extra:  # the case replaces the default
            i = args.index(flag)
            del args[i : i + 2]
    return args + extra


@pytest.mark.parametrize(
    "extra, field, value",
    ISSUE_CASES
    + [
        pytest.param(
            *MR_CASE,
            marks=pytest.mark.skipif(
                "mr" not in SCENARIOS, reason="the mr scenario has not landed yet"
            ),
        ),
    ],
    ids=lambda x: " ".join(x) if isinstance(x, list) else None,
)
def test_issue_bad_inputs_exit_2_with_one_line(extra, field, value):
    proc = run_cli(*_cli_args(extra))
    assert proc.returncode == 2, proc.stderr
    assert proc.stdout == ""  # no partial JSON for bad input
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    message = lines[0]
    assert field in message and value in message, message
    # an accepted range or the accepted names
    assert "accepted" in message or "expected" in message, message


def test_bad_config_file_exits_2_with_one_line(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("damper:\n  b_high: -5\n")
    proc = run_cli("run", "--config", str(path), "--json")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr
    assert "b_high = -5" in lines[0] and "bad.yaml" in lines[0]


# ---------------------------------------------------------------- Python API


def test_python_api_raises_value_error_with_the_cli_message():
    with pytest.raises(ConfigError) as info:
        make_scenario("ideal", overrides=["b_high=-5"])
    assert isinstance(info.value, ValueError)
    proc = run_cli(*_cli_args(["--set", "b_high=-5"]))
    assert proc.stderr.strip() == f"seacd: error: {info.value}"


def test_simulate_validates_a_hand_built_scenario():
    bad = IdealScenario(Jl=-1.0)
    with pytest.raises(ConfigError, match=r"Jl = -1 is out of range"):
        simulate(bad, "passive")
    wrong_type = IdealScenario(k="80")
    with pytest.raises(ConfigError, match=r"k = '80' is not accepted: a number"):
        simulate(wrong_type, "passive")


def test_unknown_strategy_is_a_value_error():
    with pytest.raises(ValueError, match=r"strategy = 'nope' is unknown: accepted .*passive"):
        simulate(make_scenario("ideal", overrides=["duration=1.5"]), "nope")


def test_unknown_scenario_is_a_config_error():
    with pytest.raises(ConfigError, match=r"scenario = 'nope' is unknown: accepted .*ideal"):
        scenario_class("nope")


@pytest.mark.parametrize(
    "text, expected",
    [
        ("b_high", r"--set 'b_high' has no value: expected b_high=VALUE, accepted >= 0"),
        ("b_high=", r"has no value"),
        ("=5", r"--set '=5' is malformed: expected KEY=VALUE"),
        ("Jl=abc", r"Jl = 'abc' is not accepted: a number, >= 1e-06"),
        ("Jl=1=2", r"Jl = '1=2' is not accepted: a number"),
        ("Jl=inf", r"Jl = inf is not accepted: a finite number"),
        ("Jl=0", r"Jl = 0 is out of range: accepted >= 1e-06"),
        ("k=-80", r"k = -80 is out of range: accepted > 0"),
        ("b0=-1", r"b0 = -1 is out of range: accepted >= 0"),
        ("integrator=euler", r"integrator = 'euler' is not accepted: one of auto"),
        ("move_time=0", r"move_time = 0 is out of range: accepted > 0"),
        ("duration=1.0", r"duration = 1 is out of range: accepted > move_start \+ move_time"),
        ("hold_window=0", r"hold_window = 0 is out of range: accepted > 0"),
        ("command_fault=boom", r"command_fault = 'boom' is not accepted: one of none, nan"),
    ],
)
def test_set_messages(text, expected):
    with pytest.raises(ConfigError, match=expected) as info:
        make_scenario("ideal", overrides=[text])
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    "text, expected",
    [
        ("nope: 1", r"'nope' is unknown for scenario 'ideal': accepted"),
        ("damper: {nope: 1}", r"'nope' is unknown for damper: accepted b0, b_high"),
        ("damper: 5", r"damper = 5 is not accepted: a mapping of b0, b_high"),
        ("damper: {b_high: -5}", r"b_high = -5 is out of range"),
        ("Jl: abc", r"Jl = 'abc' is not accepted: a number"),
        ("Jl: .nan", r"Jl = nan is not accepted: a finite number"),
        ("Jl: true", r"Jl = True is not accepted: a number"),
        ("Jl: [1, 2]", r"Jl = \[1, 2\] is not accepted: a number"),
        ("Jl: ~", r"Jl = None is not accepted"),
        ("simulation: {integrator: 3}", r"integrator = 3 is not accepted: one of"),
        ("kind: mr", r"kind = 'mr' is not accepted"),
        ("[1, 2]", r"must hold a mapping of fields"),
        ("{", r"is not valid YAML"),
        ("x: 2001-02-30", r"is not valid YAML: day is out of range"),
        ("a: !!python/object:os.system x", r"is not valid YAML"),
        ("[" * 5000, r"is not valid YAML"),
    ],
)
def test_yaml_messages(text, expected):
    with pytest.raises(ConfigError, match=expected) as info:
        parse_yaml("ideal", text, "config file 'x.yaml'")
    assert "\n" not in str(info.value)


def test_yaml_accepts_nested_and_leaf_names_like_set():
    nested = parse_yaml("ideal", "damper: {b_high: 1e6}\nsimulation:\n  duration: 3\n")
    flat = parse_yaml("ideal", "b_high: 1000000\nduration: 3.0\nkind: ideal\n")
    by_set = make_scenario("ideal", overrides=["b_high=1e6", "duration=3"])
    assert nested == flat == by_set


def test_yaml_cross_field_rules_wait_for_set(tmp_path):
    path = tmp_path / "short.yaml"
    path.write_text("duration: 0.5\nmove_start: 0.1\n")  # fine only together
    scenario = make_scenario("ideal", path)
    assert scenario.simulation.duration == 0.5
    path.write_text("duration: 0.5\n")
    with pytest.raises(ConfigError, match="duration = 0.5 is out of range"):
        make_scenario("ideal", path)
    assert make_scenario("ideal", path, ["move_start=0.2"]).move.move_start == 0.2


def test_unreadable_config_files(tmp_path):
    with pytest.raises(ConfigError, match="cannot be read"):
        make_scenario("ideal", tmp_path / "missing.yaml")
    with pytest.raises(ConfigError, match="cannot be read"):
        make_scenario("ideal", tmp_path)  # a directory
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"\xff\xfe\x00b_high: 1")
    with pytest.raises(ConfigError, match="is not UTF-8 text"):
        make_scenario("ideal", binary)


# ---------------------------------------------------------------- audit

#: leaf-name patterns and the bound each must document: (kind, bound)
#: "gt0" strictly positive; "ge0" non-negative; "ge1" at least one.
PHYSICAL_RULES = [
    (r"^J[a-z]*$", "gt0"),  # inertias
    (r"^k(_[a-z]+)?$|stiffness|spring_rate", "gt0"),  # spring rates
    (r"^b(0|m|_[a-z]+)?$|damping|viscosity", "ge0"),  # damping
    (r"period", "gt0"),
    (r"horizon", "ge1"),
    (r"yield_stress", "ge0"),
    (r"duration|_time$|window|delay|lead|_start$", "ge0"),
]


def _lower_bound(meta: dict) -> tuple[float, bool] | None:
    """(bound, strict) of a field's lower limit, if any."""
    if meta.get("gt") is not None:
        return meta["gt"], True
    if meta.get("ge") is not None:
        return meta["ge"], False
    return None


def _all_fields():
    for kind, cls in sorted(SCENARIOS.items()):
        for name, path, f, tp in leaf_fields(cls):
            yield kind, name, path, f, tp


@pytest.mark.parametrize("kind", sorted(SCENARIOS))
def test_defaults_validate_and_names_are_unique(kind):
    cls = SCENARIOS[kind]
    field_index(cls)  # raises if a leaf name repeats
    validate(cls())


@pytest.mark.parametrize(
    "kind, name, path, f, tp", list(_all_fields()), ids=lambda x: x if isinstance(x, str) else ""
)
def test_every_field_documents_unit_meaning_and_range(kind, name, path, f, tp):
    meta = f.metadata
    assert meta.get("doc"), f"{kind}.{name} has no doc"
    assert "unit" in meta, f"{kind}.{name} has no unit"
    if tp is str:
        assert meta.get("choices"), f"{kind}.{name}: a text field needs its choices"
        return
    if tp is bool:
        return
    assert tp in (int, float), f"{kind}.{name}: type {tp} cannot be set from text"
    lower = _lower_bound(meta)
    upper = meta.get("le") if meta.get("le") is not None else meta.get("lt")
    assert lower is not None or upper is not None, f"{kind}.{name} has no range"
    for pattern, rule in PHYSICAL_RULES:
        if re.search(pattern, name):
            assert lower is not None, f"{kind}.{name} needs a lower bound ({rule})"
            bound, strict = lower
            if rule == "gt0":
                assert bound > 0 or (bound == 0 and strict), f"{kind}.{name} must be > 0"
            elif rule == "ge0":
                assert bound >= 0, f"{kind}.{name} must be >= 0"
            elif rule == "ge1":
                assert bound >= 1 or (bound > 0 and tp is int), f"{kind}.{name} must be >= 1"
            break
    if "yield_stress" in name:  # MR fluid: 0 to 60 kPa
        assert meta.get("le") is not None and meta["le"] <= 60e3 * _pa_per(meta["unit"])


def _pa_per(unit: str) -> float:
    """How many of ``unit`` make one pascal's worth (Pa: 1, kPa: 1e-3)."""
    return {"Pa": 1.0, "kPa": 1e-3, "MPa": 1e-6}[unit]


def _outside(meta: dict, integer: bool) -> list[float]:
    """Values just outside each documented bound (integers for int fields)."""
    values = []
    for key in ("gt", "ge", "lt", "le"):
        bound = meta.get(key)
        if bound is None:
            continue
        if integer:
            values.append(
                {
                    "gt": math.floor(bound),
                    "ge": math.ceil(bound) - 1,
                    "lt": math.ceil(bound),
                    "le": math.floor(bound) + 1,
                }[key]
            )
        else:
            step = max(abs(bound) * 1e-6, 1e-9)
            values.append({"gt": bound, "ge": bound - step, "lt": bound, "le": bound + step}[key])
    return values


@pytest.mark.parametrize(
    "kind, name, path, f, tp", list(_all_fields()), ids=lambda x: x if isinstance(x, str) else ""
)
def test_every_bound_and_non_finite_value_is_rejected_with_one_line(kind, name, path, f, tp):
    if tp not in (int, float):
        return
    scenario = SCENARIOS[kind]()
    bad = _outside(f.metadata, integer=tp is int)
    if tp is float:
        bad += [math.nan, math.inf, -math.inf]
    for value in bad:
        with pytest.raises(ConfigError) as info:
            apply_overrides(scenario, [f"{name}={value!r}"])
        message = str(info.value)
        assert name in message and "\n" not in message, message


@pytest.mark.parametrize("kind", sorted(SCENARIOS))
@pytest.mark.parametrize("strategy", sorted(STRATEGIES))
def test_every_registered_pair_builds_from_its_defaults(kind, strategy):
    try:
        built = build(SCENARIOS[kind](), strategy)
    except NotLinearizableError as err:
        # A model-based strategy may refuse a plant it cannot linearize (the
        # test bed's free play), but only with a one-line reason (exit 2).
        assert "\n" not in str(err) and repr(kind) in str(err)
        return
    assert built.diagram.num_input_ports() == 0


def test_every_choice_field_rejects_an_unknown_choice():
    for kind, name, _, _f, tp in _all_fields():
        if tp is str:
            with pytest.raises(ConfigError, match=rf"{name} = 'no-such-choice' is not accepted"):
                apply_overrides(SCENARIOS[kind](), [f"{name}=no-such-choice"])


def test_a_field_part_replaced_by_hand_is_still_checked():
    scenario = make_scenario("ideal")
    broken = dc.replace(scenario, damper=dc.replace(scenario.damper, b_high=-1.0))
    with pytest.raises(ConfigError, match="b_high = -1"):
        validate(broken)


# ---- values the field ranges used to let through (issue: one line naming the field)


@pytest.mark.parametrize(
    ("assignment", "message"),
    [
        ("Jl=5e-324", "Jl = 4.94066e-324 is out of range: accepted >= 1e-06"),
        ("Jl=5_0", "Jl = '5_0' is not accepted: a number"),
        ("Jl=1e400", "Jl = inf is not accepted: a finite number"),
    ],
)
def test_edge_numbers_are_one_line_naming_the_field(assignment, message, capsys):
    from seacd_drake.cli.main import main

    assert main(["run", "--scenario", "ideal", "--set", assignment, "--json"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


def test_analyze_refuses_a_tiny_inertia_naming_it(capsys):
    from seacd_drake.cli.main import main

    assert main(["analyze", "--set", "Jl=1e-300"]) == 2
    assert "Jl = 1e-300 is out of range" in capsys.readouterr().err


def test_analyze_of_a_vanishing_spring_has_no_resonance_rather_than_a_math_error(capsys):
    """k = 1e-300 N·m/rad: the natural frequency underflows; no peak, no crash."""
    import json

    from seacd_drake.cli.main import main

    assert main(["analyze", "--set", "k=1e-300", "--json"]) == 0
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    assert out["natural_frequency_rad_s"] == [0.0, 0.0]
    assert all(level["error_peak_frequency_rad_s"] is None for level in out["bode"])
    assert "Warning" not in captured.err


def test_a_yaml_integer_beyond_float_range_is_one_line(tmp_path, capsys):
    from seacd_drake.cli.main import main

    config = tmp_path / "big.yaml"
    config.write_text("Jl: 1" + "0" * 400 + "\n")
    assert main(["run", "--config", str(config), "--json"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Jl = 1000" in err[0] and "is out of range" in err[0]


def test_a_part_set_to_none_in_python_is_a_config_error():
    from seacd_drake.scenarios import ConfigError, make_scenario, validate

    scenario = make_scenario("ideal")
    scenario.damper = None
    with pytest.raises(ConfigError, match="damper = None is not accepted: a ViscousDamperConfig"):
        validate(scenario)
