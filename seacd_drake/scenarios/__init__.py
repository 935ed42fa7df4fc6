"""Scenario configs: one dataclass per scenario kind, with documented
defaults, ranges and units (see :mod:`seacd_drake.scenarios.config`).

Adding a scenario kind is one module here (a ``@register``-ed dataclass) and
one import line below. Scenario modules do not use ``from __future__ import
annotations``: Drake's ``yaml_load_typed`` reads the field types at run time,
and string annotations make it fail on nested parts.
"""

from seacd_drake.scenarios import (
    ideal,  # noqa: F401  (registers "ideal")
    impact,  # noqa: F401  (registers "impact")
    mr,  # noqa: F401  (registers "mr")
    testbed,  # noqa: F401  (registers "testbed")
)
from seacd_drake.scenarios.base import Scenario
from seacd_drake.scenarios.config import (
    SCENARIOS,
    ConfigError,
    ControlConfig,
    MoveConfig,
    SimulationConfig,
    ViscousDamperConfig,
    apply_overrides,
    config_selection,
    describe_range,
    field_index,
    flat_dict,
    leaf_fields,
    load_yaml,
    make_scenario,
    param,
    parse_assignment,
    parse_yaml,
    register,
    scenario_class,
    validate,
)
from seacd_drake.scenarios.ideal import IdealScenario
from seacd_drake.scenarios.plugins import load_scenario_plugins
from seacd_drake.scenarios.testbed import TestbedScenario

#: the kinds of installed plugins (entry points of group seacd_drake.scenarios)
PLUGIN_SCENARIOS = tuple(load_scenario_plugins())

__all__ = [
    "PLUGIN_SCENARIOS",
    "SCENARIOS",
    "ConfigError",
    "Scenario",
    "ControlConfig",
    "IdealScenario",
    "MoveConfig",
    "SimulationConfig",
    "TestbedScenario",
    "ViscousDamperConfig",
    "apply_overrides",
    "config_selection",
    "describe_range",
    "field_index",
    "flat_dict",
    "leaf_fields",
    "load_yaml",
    "make_scenario",
    "param",
    "parse_yaml",
    "parse_assignment",
    "register",
    "scenario_class",
    "validate",
]
