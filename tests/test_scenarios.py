"""Scenario configs: Drake's YAML idiom, layering, ``--set`` coercion, units.

Range and message checks of every field live in ``test_validation.py``
(including unique leaf names and the unit/doc/range audit of every
registered scenario); this file checks that the dataclasses stay Drake
``yaml_load_typed`` schemas and that every way in gives the same scenario.
"""

from __future__ import annotations

import dataclasses as dc
import math

import pytest
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from seacd_drake.scenarios import (
    SCENARIOS,
    ConfigError,
    flat_dict,
    make_scenario,
    parse_yaml,
    scenario_class,
)

NESTED = "damper:\n  b_high: 120.0\nmove:\n  move_deg: -45.0\nsimulation:\n  duration: 6.0\n"


def test_drake_yaml_load_typed_reads_the_same_scenario():
    cls = scenario_class("ideal")
    drake = yaml_load_typed(schema=cls, data=NESTED, defaults=cls())
    ours = parse_yaml("ideal", NESTED)
    assert drake == ours
    assert ours.damper.b_high == 120.0 and ours.move.move_deg == -45.0


@pytest.mark.parametrize("kind", sorted(SCENARIOS))
def test_drake_yaml_dump_round_trips_through_our_loader(kind):
    """Every registered scenario is a Drake YAML schema both ways."""
    cls = scenario_class(kind)
    scenario = cls()
    text = yaml_dump_typed(scenario)
    assert parse_yaml(kind, text) == scenario
    assert yaml_load_typed(schema=cls, data=text, defaults=cls()) == scenario


def test_a_yaml_file_layers_over_the_defaults(tmp_path):
    path = tmp_path / "case.yaml"
    path.write_text(NESTED)
    scenario = make_scenario("ideal", path)
    changed = {
        k for k, v in flat_dict(scenario).items() if v != flat_dict(scenario_class("ideal")())[k]
    }
    assert changed == {"b_high", "move_deg", "duration"}
    # --set applies after the file
    assert make_scenario("ideal", path, ["b_high=7"]).damper.b_high == 7.0


@pytest.mark.parametrize(
    ("kind", "text", "path", "value"),
    [
        ("ideal", "b_high=1e2", ("damper", "b_high"), 100.0),
        ("ideal", "Jl=5", ("Jl",), 5.0),
        ("ideal", "integrator=radau3", ("simulation", "integrator"), "radau3"),
        ("mr", "faces=4", ("damper", "faces"), 4),
        ("impact", "obstacle=false", ("impact", "obstacle"), False),
    ],
)
def test_set_coerces_text_to_the_field_type(kind, text, path, value):
    if kind not in SCENARIOS:
        pytest.skip(f"{kind} is not registered")
    scenario = make_scenario(kind, overrides=[text])
    got = scenario
    for part in path:
        got = getattr(got, part)
    assert got == value and type(got) is type(value)


def test_an_integer_field_refuses_a_fraction():
    if "mr" not in SCENARIOS:
        pytest.skip("mr is not registered")
    with pytest.raises(ConfigError, match="faces"):
        make_scenario("mr", overrides=["faces=2.5"])


def test_deg_names_are_degrees_and_everything_inside_is_radians():
    scenario = make_scenario("ideal", overrides=["move_deg=90", "crossing_hysteresis_deg=0.5"])
    motion = scenario.move.motion()
    assert motion.final_angle == pytest.approx(math.pi / 2, rel=1e-15)
    assert scenario.control.crossing_hysteresis_deg == 0.5  # kept in degrees at the edge


@pytest.mark.parametrize("kind", sorted(SCENARIOS))
def test_every_field_can_be_set_back_to_its_default_by_name(kind):
    """The flat names are the --set keys of every leaf, nested or not."""
    default = scenario_class(kind)()
    texts = []
    for name, value in flat_dict(default).items():
        if dc.is_dataclass(value):
            continue
        texts.append(f"{name}={str(value).lower() if isinstance(value, bool) else value}")
    assert make_scenario(kind, overrides=texts) == default
