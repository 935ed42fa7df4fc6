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

import dataclasses as dc
import math
import reprlib
import typing
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import yaml

from seacd_drake.systems.dampers import ViscousDamper
from seacd_drake.systems.motion import PiecewiseLinearMotion, ramp_move


class ConfigError(ValueError):
    """A scenario or strategy field, file or name that cannot be accepted."""


#: top-level keys of a config file that choose what runs rather than set a
#: field: read by :func:`config_selection`, skipped by :func:`parse_yaml`
SELECTION_KEYS = ("scenario", "strategy")


#: ``auto`` picks an explicit or an implicit method from the plant's
#: stiffness (:mod:`seacd_drake.simulation.stiffness`)
INTEGRATORS = (
    "auto",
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
    meta = {"unit": unit, "doc": doc, "gt": gt, "ge": ge, "lt": lt, "le": le, "choices": choices}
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
            raise ConfigError(f"{name} = {shown(value)} is not accepted: {describe_range(meta)}")
        return
    if isinstance(value, bool):
        return
    if isinstance(value, int | float):
        accepted = describe_range(meta)
        # an integer is compared exactly: a huge one need not fit a float
        if not isinstance(value, int) and not math.isfinite(value):
            raise ConfigError(f"{name} = {value} is not accepted: a finite number, {accepted}")
        bad = (
            (meta.get("gt") is not None and not value > meta["gt"])
            or (meta.get("ge") is not None and not value >= meta["ge"])
            or (meta.get("lt") is not None and not value < meta["lt"])
            or (meta.get("le") is not None and not value <= meta["le"])
        )
        if bad:
            value_text = shown(value) if isinstance(value, int) else f"{value:g}"
            raise ConfigError(f"{name} = {value_text} is out of range: accepted {accepted}")


def _check_type(name: str, value: Any, tp: Any, meta: dict) -> None:
    """A float field holds a real number, an int field an integer, and so on
    (a Python user may have built the dataclass by hand)."""
    number = isinstance(value, int | float) and not isinstance(value, bool)
    ok = {
        float: number,
        int: number and isinstance(value, int),
        bool: isinstance(value, bool),
        str: isinstance(value, str),
    }.get(tp, True)
    if not ok:
        raise ConfigError(f"{name} = {shown(value)} is not accepted: {_expected(tp, meta)}")


# ---------------------------------------------------------------- parts


@dc.dataclass
class ViscousDamperConfig:
    """Switchable viscous damper of thesis chapter 2."""

    b0: float = param(2.0, "N·m·s/rad", "baseline (released) damping", ge=0.0, le=1e9)
    b_high: float = param(50.0, "N·m·s/rad", "damping added to b0 when high", ge=0.0, le=1e9)

    def law(self) -> ViscousDamper:
        return ViscousDamper(self.b0, self.b_high)


@dc.dataclass
class MoveConfig:
    """The commanded move: a ramp of ``move_deg`` over ``move_time``."""

    move_deg: float = param(120.0, "deg", "amplitude of the move", ge=-3600, le=3600)
    move_start: float = param(1.0, "s", "start of the move", ge=0.0)
    move_time: float = param(
        0.02, "s", "ramp duration (the thesis' stand-in for a step)", gt=0.0, le=10.0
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
        0.2,
        "s",
        "trajectory-aware: damping held this long after the move starts",
        ge=0.0,
    )
    crossing_hysteresis_deg: float = param(
        0.01,
        "deg",
        "|e| must exceed this between two counted zero crossings",
        gt=0.0,
        le=10.0,
    )


@dc.dataclass
class SimulationConfig:
    """Simulator settings. ``accuracy`` sets both the integrator's error
    control and the context's witness isolation."""

    duration: float = param(20.0, "s", "simulated time from t = 0", gt=0.0, le=1e5)
    integrator: str = param(
        "auto",
        "",
        "Drake integration scheme (auto: by the plant's stiffness and the strategy's "
        "update period)",
        choices=INTEGRATORS,
    )
    accuracy: float = param(
        1e-6, "", "integrator target accuracy and witness isolation", gt=0.0, le=0.1
    )
    max_step: float = param(0.05, "s", "largest integration step", gt=0.0, le=10.0)
    error_control: bool = param(
        True,
        "",
        "error-controlled steps; false: fixed steps of max_step (witnesses "
        "are still isolated to accuracy)",
    )
    sample_period: float = param(
        1e-3, "s", "period of the resampled traces (plots, metrics)", gt=0.0, le=1.0
    )
    metrics_window: float = param(
        4.0,
        "s",
        "ISE and damping effort span this long after the move starts",
        gt=0.0,
    )
    wall_time_limit: float = param(
        300.0,
        "s",
        "stop the run with status error after this much wall time (0: none)",
        ge=0.0,
        le=1e6,
    )
    max_steps: int = param(
        2_000_000,
        "",
        "stop the run with status error past this many integration steps "
        "(the trace holds two samples per step, ~0.3 kB each)",
        gt=0,
        le=10**9,
    )
    max_samples: int = param(
        10_000_000,
        "",
        "largest duration / sample_period accepted (resampled traces, 8 bytes a sample per signal)",
        gt=0,
        le=10**10,
    )

    def check_resources(self) -> None:
        """Refuse, before anything runs, a run that must exceed its memory caps."""
        samples = self.duration / self.sample_period
        if samples > self.max_samples:
            raise ConfigError(
                f"duration / sample_period = {self.duration:g} / {self.sample_period:g} = "
                f"{samples:.3g} samples is over max_samples = {self.max_samples:g}: "
                "raise sample_period, shorten duration, or raise max_samples"
            )
        fewest_steps = self.duration / self.max_step
        if fewest_steps > self.max_steps:
            raise ConfigError(
                f"duration / max_step = {self.duration:g} / {self.max_step:g} = "
                f"{fewest_steps:.3g} steps at the least is over max_steps = "
                f"{self.max_steps:g}: raise max_step, shorten duration, or raise max_steps"
            )


# ---------------------------------------------------------------- access


def _is_dataclass_type(tp: Any) -> bool:
    return isinstance(tp, type) and dc.is_dataclass(tp)


def leaf_fields(
    obj_or_cls: Any, prefix: tuple[str, ...] = ()
) -> Iterator[tuple[str, tuple[str, ...], dc.Field, Any]]:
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


def _check_parts(obj: Any, cls: type) -> None:
    """Every dataclass part is an instance of its declared type (a Python user
    may have set one to None): ConfigError naming the part."""
    hints = typing.get_type_hints(cls)
    for f in dc.fields(cls):
        tp = hints[f.name]
        if _is_dataclass_type(tp):
            part = getattr(obj, f.name)
            if not isinstance(part, tp):
                raise ConfigError(
                    f"{f.name} = {shown(part)} is not accepted: a "
                    f"{tp.__name__} (the scenario's {f.name} part)"
                )
            _check_parts(part, tp)


def validate(scenario: Any) -> Any:
    """Check every field's type and range and the cross-field rules; return it."""
    _check_parts(scenario, type(scenario))
    for name, path, f, tp in leaf_fields(scenario):
        value = get_value(scenario, path)
        _check_type(name, value, tp, f.metadata)
        _check_field(name, value, f.metadata)
    scenario.simulation.check_resources()
    scenario.check()
    return scenario


#: scenario kind -> dataclass; each scenario module registers itself
SCENARIOS: dict[str, type] = {}
#: plugin scenario kind -> why it could not be loaded (seacd_drake.scenarios.plugins)
FAILED_PLUGINS: dict[str, str] = {}


def register(cls: type) -> type:
    """Class decorator: make a scenario dataclass known by its ``kind``."""
    SCENARIOS[cls.kind] = cls
    return cls


def scenario_class(kind: str) -> type:
    try:
        return SCENARIOS[kind]
    except (KeyError, TypeError):
        if isinstance(kind, str) and kind in FAILED_PLUGINS:
            raise ConfigError(FAILED_PLUGINS[kind]) from None
        known = ", ".join(SCENARIOS)
        raise ConfigError(f"scenario = {shown(kind)} is unknown: accepted {known}") from None


_SHOWN = reprlib.Repr()
_SHOWN.maxstring = _SHOWN.maxother = 40
_SHOWN.maxlevel, _SHOWN.maxlist, _SHOWN.maxdict = 2, 4, 4


def shown(value: Any) -> str:
    """A short one-line repr of user input, for error messages (bounded
    even for huge or deeply nested values)."""
    return _SHOWN.repr(value)


def _expected(tp: Any, meta: dict) -> str:
    """What a field of type ``tp`` accepts, in words."""
    if meta.get("choices"):
        return describe_range(meta)
    if tp is bool:
        return "true or false"
    if tp is int:
        return f"an integer, {describe_range(meta)}"
    if tp is float:
        return f"a number, {describe_range(meta)}"
    return describe_range(meta)


def _coerce(name: str, text: str, tp: Any, meta: dict) -> Any:
    """Parse ``--set`` text for a field of type ``tp``."""
    if tp is bool:
        lowered = text.strip().lower()
        if lowered in ("true", "1", "yes", "on"):
            return True
        if lowered in ("false", "0", "no", "off"):
            return False
    elif tp is int and "_" not in text:  # Python reads 5_0 as 50: refused
        try:
            return int(text)
        except ValueError:
            pass
    elif tp is float and "_" not in text:
        try:
            return float(text)
        except ValueError:
            pass
    else:
        return text.strip()
    raise ConfigError(f"{name} = {shown(text)} is not accepted: {_expected(tp, meta)}")


def _typed_value(name: str, value: Any, tp: Any, meta: dict) -> Any:
    """A parsed YAML value as the field's type; strings parse like ``--set``."""
    if isinstance(value, str):
        return _coerce(name, value, tp, meta)
    number = isinstance(value, int | float) and not isinstance(value, bool)
    if tp is float and number:
        try:
            return float(value)
        except OverflowError:  # a YAML integer beyond float range
            raise ConfigError(
                f"{name} = {shown(value)} is out of range: {_expected(tp, meta)}"
            ) from None
    if (tp is int and number and isinstance(value, int)) or (
        tp is bool and isinstance(value, bool)
    ):
        return value
    if tp not in (float, int, bool, str):  # another type: validate() judges it
        return value
    raise ConfigError(f"{name} = {shown(value)} is not accepted: {_expected(tp, meta)}")


def parse_assignment(text: str) -> tuple[str, str]:
    """``KEY=VALUE`` -> (key, value); ConfigError for anything else."""
    key, sep, value = text.partition("=")
    key = key.strip()
    if not sep or not key or not value.strip():
        raise ConfigError(f"--set {shown(text)} is malformed: expected KEY=VALUE")
    return key, value


def apply_overrides(scenario: Any, assignments: Iterable[str]) -> Any:
    """Apply ``KEY=VALUE`` texts by leaf name, then validate."""
    index = field_index(type(scenario))
    for text in assignments:
        key = text.partition("=")[0].strip()
        if key in index and not text.partition("=")[2].strip():
            f = index[key][1]
            raise ConfigError(
                f"--set {shown(text.strip())} has no value: expected {key}=VALUE, "
                f"accepted {describe_range(f.metadata)}"
            )
        key, value = parse_assignment(text)
        if key not in index:
            raise ConfigError(
                f"--set {shown(key)} is unknown for scenario {type(scenario).kind!r}: "
                f"accepted {', '.join(sorted(index))}"
            )
        path, f, tp = index[key]
        coerced = _coerce(key, value, tp, f.metadata)
        _check_field(key, coerced, f.metadata)
        scenario = _replace_path(scenario, path, coerced)
    return validate(scenario)


def _mapping_assignments(
    cls: type, mapping: dict, prefix: tuple[str, ...], index: dict, source: str
) -> Iterator[tuple[tuple[str, ...], Any]]:
    """(path, value) of every entry: nested parts by field name, and at the
    top level also leaf names (the ``--set`` keys) and ``kind``."""
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dc.fields(cls)]
    for key, value in mapping.items():
        if key in names:
            tp = hints[key]
            if not _is_dataclass_type(tp):
                yield prefix + (key,), value
                continue
            if not isinstance(value, dict):
                parts = ", ".join(f.name for f in dc.fields(tp))
                raise ConfigError(
                    f"{source}: {key} = {shown(value)} is not accepted: a mapping of {parts}"
                )
            yield from _mapping_assignments(tp, value, prefix + (key,), index, source)
        elif not prefix and key in SELECTION_KEYS:
            continue  # chooses the scenario or strategy: config_selection
        elif not prefix and key == "kind":
            if value != cls.kind:
                raise ConfigError(
                    f"{source}: kind = {shown(value)} is not accepted: "
                    f"this file is read as scenario {cls.kind!r}"
                )
        elif not prefix and isinstance(key, str) and key in index:
            yield index[key][0], value
        else:
            where = ".".join(prefix) or f"scenario {cls.kind!r}"
            accepted = ", ".join(names if prefix else sorted(index))
            raise ConfigError(f"{source}: {shown(key)} is unknown for {where}: accepted {accepted}")


def _load(text: str, source: str) -> Any:
    """The YAML document in ``text``; ConfigError in one line if it is not YAML."""
    try:
        return yaml.safe_load(text)
    except RecursionError:
        raise ConfigError(f"{source} is not valid YAML: nested too deeply") from None
    except Exception as err:  # YAMLError, and ValueError from bad timestamps
        lines = str(err).strip().splitlines() or [type(err).__name__]
        raise ConfigError(f"{source} is not valid YAML: {shown(lines[0])[1:-1]}") from None


def parse_yaml(kind: str, text: str, source: str = "config", check: bool = True) -> Any:
    """A scenario of ``kind`` with the YAML ``text``'s fields over the defaults.

    Fields may be nested as in the dataclasses (``damper: {b_high: 100}``)
    or given by their leaf names at the top (``b_high: 100``, like
    ``--set``). Values go through the same checks as ``--set``; strings
    parse as ``--set`` text (so ``1e6``, which YAML reads as a string, is a
    number). The top-level ``scenario`` and ``strategy`` keys choose what
    runs (:func:`config_selection`, read by the command line) and are not
    fields: here ``kind`` decides. Every failure is a one-line
    :class:`ConfigError`. With
    ``check=False`` the cross-field rules wait (for ``--set`` to come).
    """
    cls = scenario_class(kind)
    parsed = _load(text, source)
    if parsed is None:
        return validate(cls())
    if not isinstance(parsed, dict):
        raise ConfigError(f"{source} must hold a mapping of fields, not {shown(parsed)}")
    index = field_index(cls)
    scenario = cls()
    for path, value in _mapping_assignments(cls, parsed, (), index, source):
        _, f, tp = index[path[-1]]
        try:
            typed = _typed_value(path[-1], value, tp, f.metadata)
            _check_field(path[-1], typed, f.metadata)
        except ConfigError as err:
            raise ConfigError(f"{source}: {err}") from None
        scenario = _replace_path(scenario, path, typed)
    if not check:
        return scenario
    try:
        return validate(scenario)
    except ConfigError as err:
        raise ConfigError(f"{source}: {err}") from None


def load_yaml(kind: str, path: str | Path, check: bool = True) -> Any:
    """A scenario of ``kind`` with the YAML file's fields over the defaults
    (see :func:`parse_yaml`)."""
    scenario_class(kind)
    text, source = _read(path)
    return parse_yaml(kind, text, source, check)


def _read(path: str | Path) -> tuple[str, str]:
    """A config file's text and its name for messages."""
    path = Path(path)
    source = f"config file {shown(str(path))}"
    try:
        return path.read_text(encoding="utf-8"), source
    except UnicodeDecodeError:
        raise ConfigError(f"{source} is not UTF-8 text") from None
    except OSError as err:
        raise ConfigError(f"{source} cannot be read: {err.strerror or err}") from None


def config_selection(path: str | Path) -> dict[str, str]:
    """The :data:`SELECTION_KEYS` a config file gives (``scenario: mr``,
    ``strategy: mpc``), each a name; the keys it lacks are left out.

    The command line reads these before the fields, and its own
    ``--scenario`` and ``--strategy`` win over them.
    """
    text, source = _read(path)
    parsed = _load(text, source)
    if not isinstance(parsed, dict):
        return {}  # parse_yaml says what is wrong with it
    chosen = {}
    for key in SELECTION_KEYS:
        if key in parsed:
            value = parsed[key]
            if not isinstance(value, str) or not value.strip():
                raise ConfigError(f"{source}: {key} = {shown(value)} is not accepted: a {key} name")
            chosen[key] = value.strip()
    return chosen


def make_scenario(
    kind: str, config: str | Path | None = None, overrides: Iterable[str] = ()
) -> Any:
    """Defaults of ``kind``, then the YAML file, then ``--set`` overrides."""
    scenario = load_yaml(kind, config, check=False) if config else scenario_class(kind)()
    return apply_overrides(scenario, overrides)


def flat_dict(scenario: Any) -> dict[str, Any]:
    """Leaf name -> value, for tables and JSON."""
    return {name: get_value(scenario, path) for name, path, _, _ in leaf_fields(scenario)}
