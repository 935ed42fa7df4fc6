"""Scenario config machinery: fields with units and ranges, shared parts,
validation, YAML loading and ``--set`` overrides.

One dataclass per scenario kind (the ``examples/hardware_sim`` idiom), made
of small shared parts (move, strategy fields, simulation settings). YAML
files load through Drake's ``yaml_load_typed`` layered on the defaults;
``--set KEY=VALUE`` takes the *leaf* field names, unique within a scenario,
and writes them through the same validation. SI units and radians inside,
except names ending in ``_deg``.

Every field carries its unit and accepted range in its metadata; a bad
value raises :class:`ConfigError` (a ``ValueError``) whose one-line message
names the field, the value and the range.
"""

from __future__ import annotations

import dataclasses as dc
import math
import typing
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import yaml
from pydrake.common.yaml import yaml_load_typed

from seacd_drake.dampers import ViscousDamper
from seacd_drake.motion import PiecewiseLinearMotion, ramp_move


class ConfigError(ValueError):
    """A scenario or strategy field, file or name that cannot be accepted."""


INTEGRATORS = (
    "runge_kutta2",
    "runge_kutta3",
    "runge_kutta5",
    "bogacki_shampine3",
    "implicit_euler",
    "radau1",
    "radau3",
    "velocity_implicit_euler",
)


def param(
    default: Any,
    unit: str,
    doc: str,
    *,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    choices: tuple[str, ...] | None = None,
) -> Any:
    """A dataclass field with its unit, range and one-line meaning."""
    meta = {"unit": unit, "doc": doc, "gt": gt, "ge": ge, "lt": lt, "le": le,
            "choices": choices}
    return dc.field(default=default, metadata=meta)


def describe_range(meta: dict) -> str:
    """Human form of a field's accepted range, e.g. ``> 0`` or ``0 to 60000``."""
    if meta.get("choices"):
        return "one of " + ", ".join(meta["choices"])
    parts = []
    if meta.get("gt") is not None:
        parts.append(f"> {meta['gt']:g}")
    if meta.get("ge") is not None:
        parts.append(f">= {meta['ge']:g}")
    if meta.get("lt") is not None:
        parts.append(f"< {meta['lt']:g}")
    if meta.get("le") is not None:
        parts.append(f"<= {meta['le']:g}")
    text = " and ".join(parts) if parts else "any finite number"
    return f"{text} {meta['unit']}".strip() if meta.get("unit") else text


def _check_field(name: str, value: Any, meta: dict) -> None:
    if meta.get("choices"):
        if value not in meta["choices"]:
            raise ConfigError(
                f"{name} = {value!r} is not accepted: {describe_range(meta)}"
            )
        return
    if isinstance(value, bool):
        return
    if isinstance(value, int | float):
        accepted = describe_range(meta)
        if not math.isfinite(value):
            raise ConfigError(f"{name} = {value} is not accepted: a finite number, {accepted}")
        bad = (
            (meta.get("gt") is not None and not value > meta["gt"])
            or (meta.get("ge") is not None and not value >= meta["ge"])
            or (meta.get("lt") is not None and not value < meta["lt"])
            or (meta.get("le") is not None and not value <= meta["le"])
        )
        if bad:
            raise ConfigError(f"{name} = {value:g} is out of range: accepted {accepted}")


# ---------------------------------------------------------------- parts


@dc.dataclass
class ViscousDamperConfig:
    """Switchable viscous damper of thesis chapter 2."""

    b0: float = param(2.0, "N·m·s/rad", "baseline (released) damping", ge=0.0, le=1e9)
    b_high: float = param(
        50.0, "N·m·s/rad", "damping added to b0 when high", ge=0.0, le=1e9
    )

    def law(self) -> ViscousDamper:
        return ViscousDamper(self.b0, self.b_high)


@dc.dataclass
class MoveConfig:
    """The commanded move: a ramp of ``move_deg`` over ``move_time``."""

    move_deg: float = param(120.0, "deg", "amplitude of the move", ge=-3600, le=3600)
    move_start: float = param(1.0, "s", "start of the move", ge=0.0)
    move_time: float = param(
        0.02, "s", "ramp duration (the thesis' stand-in for a step)", ge=0.0, le=10.0
    )

    def motion(self) -> PiecewiseLinearMotion:
        return ramp_move(math.radians(self.move_deg), self.move_start, self.move_time)


@dc.dataclass
class ControlConfig:
    """Fields of the switching strategies (used by those that need them)."""

    hold_window: float = param(
        0.4, "s", "high-damping window after each zero crossing", gt=0.0, le=100.0
    )
    arm_delay: float = param(
        0.1, "s", "crossings before move_start + arm_delay are ignored", ge=0.0
    )
    pre_step_lead: float = param(
        0.01, "s", "trajectory-aware: damping on this long before the move", ge=0.0
    )
    post_step_window: float = param(
        0.2, "s", "trajectory-aware: damping held this long after the move starts",
        ge=0.0,
    )
    crossing_hysteresis_deg: float = param(
        0.01, "deg", "|e| must exceed this between two counted zero crossings",
        gt=0.0, le=10.0,
    )


@dc.dataclass
class SimulationConfig:
    """Simulator settings. ``accuracy`` sets both the integrator's error
    control and the context's witness isolation."""

    duration: float = param(20.0, "s", "simulated time from t = 0", gt=0.0, le=1e5)
    integrator: str = param(
        "runge_kutta5", "", "Drake integration scheme", choices=INTEGRATORS
    )
    accuracy: float = param(
        1e-6, "", "integrator target accuracy and witness isolation", gt=0.0, le=0.1
    )
    max_step: float = param(0.05, "s", "largest integration step", gt=0.0, le=10.0)
    sample_period: float = param(
        1e-3, "s", "period of the resampled traces (plots, metrics)", gt=0.0, le=1.0
    )
    metrics_window: float = param(
        4.0, "s", "ISE and damping effort span this long after the move starts",
        gt=0.0,
    )


# ---------------------------------------------------------------- access


def _is_dataclass_type(tp: Any) -> bool:
    return isinstance(tp, type) and dc.is_dataclass(tp)


def leaf_fields(obj_or_cls: Any, prefix: tuple[str, ...] = ()) -> Iterator[
    tuple[str, tuple[str, ...], dc.Field, Any]
]:
    """(leaf name, path, field, type) of every scalar field, depth first."""
    cls = obj_or_cls if isinstance(obj_or_cls, type) else type(obj_or_cls)
    hints = typing.get_type_hints(cls)
    for f in dc.fields(cls):
        tp = hints[f.name]
        if _is_dataclass_type(tp):
            yield from leaf_fields(tp, prefix + (f.name,))
        else:
            yield f.name, prefix + (f.name,), f, tp


def field_index(cls: type) -> dict[str, tuple[tuple[str, ...], dc.Field, Any]]:
    """Flat name -> (path, field, type); raises if a leaf name repeats."""
    index: dict[str, tuple[tuple[str, ...], dc.Field, Any]] = {}
    for name, path, f, tp in leaf_fields(cls):
        if name in index:
            raise AssertionError(f"field name {name!r} is not unique in {cls.__name__}")
        index[name] = (path, f, tp)
    return index


def get_value(obj: Any, path: Iterable[str]) -> Any:
    for part in path:
        obj = getattr(obj, part)
    return obj


def _replace_path(obj: Any, path: tuple[str, ...], value: Any) -> Any:
    if len(path) == 1:
        return dc.replace(obj, **{path[0]: value})
    child = getattr(obj, path[0])
    return dc.replace(obj, **{path[0]: _replace_path(child, path[1:], value)})


def validate(scenario: Any) -> Any:
    """Check every field's range and the cross-field rules; return it."""
    for name, path, f, _ in leaf_fields(scenario):
        _check_field(name, get_value(scenario, path), f.metadata)
    scenario.check()
    return scenario


#: scenario kind -> dataclass; each scenario module registers itself
SCENARIOS: dict[str, type] = {}


def register(cls: type) -> type:
    """Class decorator: make a scenario dataclass known by its ``kind``."""
    SCENARIOS[cls.kind] = cls
    return cls


def scenario_class(kind: str) -> type:
    try:
        return SCENARIOS[kind]
    except KeyError:
        known = ", ".join(SCENARIOS)
        raise ConfigError(f"scenario = {kind!r} is unknown: accepted {known}") from None


def _coerce(name: str, text: str, tp: Any, meta: dict) -> Any:
    """Parse ``--set`` text for a field of type ``tp``."""
    if tp is bool:
        lowered = text.strip().lower()
        if lowered in ("true", "1", "yes", "on"):
            return True
        if lowered in ("false", "0", "no", "off"):
            return False
        raise ConfigError(f"{name} = {text!r} is not accepted: true or false")
    if tp is int:
        try:
            return int(text)
        except ValueError:
            raise ConfigError(
                f"{name} = {text!r} is not accepted: an integer, {describe_range(meta)}"
            ) from None
    if tp is float:
        try:
            return float(text)
        except ValueError:
            raise ConfigError(
                f"{name} = {text!r} is not accepted: a number, {describe_range(meta)}"
            ) from None
    return text.strip()


def parse_assignment(text: str) -> tuple[str, str]:
    """``KEY=VALUE`` -> (key, value); ConfigError for anything else."""
    key, sep, value = text.partition("=")
    key = key.strip()
    if not sep or not key or not value.strip():
        raise ConfigError(f"--set {text!r} is malformed: expected KEY=VALUE")
    return key, value


def apply_overrides(scenario: Any, assignments: Iterable[str]) -> Any:
    """Apply ``KEY=VALUE`` texts by leaf name, then validate."""
    index = field_index(type(scenario))
    for text in assignments:
        key, value = parse_assignment(text)
        if key not in index:
            raise ConfigError(
                f"--set {key} is unknown for scenario {type(scenario).kind!r}: "
                f"accepted {', '.join(sorted(index))}"
            )
        path, f, tp = index[key]
        coerced = _coerce(key, value, tp, f.metadata)
        _check_field(key, coerced, f.metadata)
        scenario = _replace_path(scenario, path, coerced)
    return validate(scenario)


def load_yaml(kind: str, path: str | Path) -> Any:
    """A scenario of ``kind`` with the YAML file's fields over the defaults."""
    cls = scenario_class(kind)
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise ConfigError(f"config file {str(path)!r} cannot be read: {err.strerror}") from None
    try:
        parsed = yaml.safe_load(text)
    except yaml.YAMLError as err:
        first = str(err).splitlines()[0]
        raise ConfigError(f"config file {str(path)!r} is not valid YAML: {first}") from None
    if parsed is None:
        return validate(cls())
    if not isinstance(parsed, dict):
        raise ConfigError(f"config file {str(path)!r} must hold a mapping of fields")
    try:
        scenario = yaml_load_typed(schema=cls, data=text, defaults=cls())
    except Exception as err:  # Drake raises RuntimeError with a long message
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise ConfigError(f"config file {str(path)!r}: {first}") from None
    return validate(scenario)


def make_scenario(
    kind: str, config: str | Path | None = None, overrides: Iterable[str] = ()
) -> Any:
    """Defaults of ``kind``, then the YAML file, then ``--set`` overrides."""
    scenario = load_yaml(kind, config) if config else validate(scenario_class(kind)())
    return apply_overrides(scenario, overrides)


def flat_dict(scenario: Any) -> dict[str, Any]:
    """Leaf name -> value, for tables and JSON."""
    return {name: get_value(scenario, path) for name, path, _, _ in leaf_fields(scenario)}
