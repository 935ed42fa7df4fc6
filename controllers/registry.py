"""The strategy registry: built-ins, entry points and ``FILE.py:FACTORY`` specs.

Every strategy is a :class:`StrategyFactory` known by a name in
:data:`STRATEGIES`. The built-ins come first; then each entry point of group
``seacd_drake.strategies`` of the installed distributions (its name is the
strategy's; it is imported when first built, so listing costs no import; a
name taken by a built-in stays the built-in's). A ``--strategy`` value that is
not a name may be a spec, ``path/to/file.py:FACTORY`` or
``package.module:FACTORY``: :func:`resolve_strategy` loads the factory and
registers it under its ``__name__``, which is then the name in every table.

The names a process resolved from specs are also kept in the environment
variable :data:`SPECS_ENV` (name -> spec, JSON), so a worker process it
spawns resolves the same names.

A factory takes the :class:`StrategySetup` and returns a Drake system with a
``damper_command`` output port of size 1; its input ports are named after the
signals it reads (``arm_motor_error`` = ``[e, de/dt]``, ``joint_state``,
``plant_state``, ``motor_motion``; on the test bed ``measured_error``,
``arm_reading``, ``motor_reading``), which the diagram builders connect by
name. A factory raises ``ValueError`` for a scenario it does not support (the
pair is then skipped by bench, sweep and compare).
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import sys
from collections.abc import Callable
from importlib import import_module
from importlib.metadata import EntryPoint
from pathlib import Path
from types import ModuleType
from typing import Protocol

from pydrake.systems.framework import LeafSystem, System

from seacd_drake.controllers.constant import make_locked, make_passive
from seacd_drake.controllers.strategy_setup import StrategySetup
from seacd_drake.controllers.switching import make_bang_bang, make_trajectory_aware
from seacd_drake.entry_points import first_line, plugin_entry_points

#: entry-point group of third-party strategies
ENTRY_POINT_GROUP = "seacd_drake.strategies"
#: environment variable: the strategies resolved from specs, name -> spec (JSON)
SPECS_ENV = "SEACD_STRATEGY_SPECS"


class StrategyFactory(Protocol):
    """Builds a damper strategy for one run."""

    def __call__(self, setup: StrategySetup, /) -> LeafSystem:
        """A system with a ``damper_command`` output (see the module doc)."""
        ...


class StrategySpecError(ValueError):
    """A strategy spec or plugin that cannot be loaded or built (one line)."""


def deferred(module: str, factory: str) -> StrategyFactory:
    """The factory ``module.factory``, imported when first called: a run of
    one strategy does not pay for importing the others (the MPC's scipy and
    OSQP cost ~0.3 s, a quarter of a ``seacd run``)."""

    def make(setup: StrategySetup) -> LeafSystem:
        return getattr(import_module(module), factory)(setup)

    make.__name__ = make.__qualname__ = factory
    return make


#: the strategies of this package, by name
BUILTIN_STRATEGIES: dict[str, StrategyFactory] = {
    "passive": make_passive,
    "locked": make_locked,
    "bang-bang": make_bang_bang,
    "trajectory-aware": make_trajectory_aware,
    "clipped-lqr": deferred("seacd_drake.controllers.clipped_lqr", "make_clipped_lqr"),
    # the ideal/mr MPC (controllers/mpc/controller.py), or the test bed's (testbed.py)
    "mpc": deferred("seacd_drake.controllers.mpc.testbed", "make_mpc_strategy"),
}


def entry_point_factory(ep: EntryPoint) -> StrategyFactory:
    """The factory behind ``ep``, loaded when first called."""

    def make(setup: StrategySetup) -> LeafSystem:
        return load_entry_point(ep)(setup)

    make.__name__ = make.__qualname__ = ep.name
    make.entry_point = ep  # type: ignore[attr-defined]
    return make


def load_entry_point(ep: EntryPoint) -> StrategyFactory:
    """Import the object ``ep`` names; StrategySpecError if it cannot be."""
    try:
        factory = ep.load()
    except Exception as err:  # noqa: BLE001 (any failure of third-party code)
        raise StrategySpecError(
            f"strategy = {ep.name!r} (entry point {ep.value}) cannot be "
            f"loaded: {type(err).__name__}: {first_line(err)}"
        ) from None
    if not callable(factory):
        raise StrategySpecError(
            f"strategy = {ep.name!r} (entry point {ep.value}) is not "
            f"callable: accepted a factory taking a StrategySetup"
        )
    return factory


#: every known strategy, by name: built-ins, entry points, resolved specs
STRATEGIES: dict[str, StrategyFactory] = dict(BUILTIN_STRATEGIES)
for _ep in plugin_entry_points(ENTRY_POINT_GROUP):
    STRATEGIES.setdefault(_ep.name, entry_point_factory(_ep))
#: name -> the spec it was resolved from (``FILE.py:FACTORY``, ``module:FACTORY``)
RESOLVED_SPECS: dict[str, str] = {}


def is_spec(text: str) -> bool:
    """True if ``text`` has the ``SOURCE:FACTORY`` form of a spec."""
    source, sep, attr = text.rpartition(":")
    return bool(sep and source and attr)


def _load_source(spec: str, source: str) -> ModuleType:
    """The module a spec's ``source`` names: a ``.py`` file or a module path."""
    if source.endswith(".py") or "/" in source or os.sep in source:
        path = Path(source).expanduser()
        if not path.is_file():
            raise StrategySpecError(f"strategy = {spec!r}: no such file {source}")
        path = path.resolve()
        digest = hashlib.sha1(str(path).encode()).hexdigest()[:10]
        name = f"seacd_strategy_{path.stem}_{digest}"
        if name in sys.modules:
            return sys.modules[name]
        module_spec = importlib.util.spec_from_file_location(name, path)
        if module_spec is None or module_spec.loader is None:
            raise StrategySpecError(f"strategy = {spec!r}: {source} is not a Python file")
        module = importlib.util.module_from_spec(module_spec)
        sys.modules[name] = module  # dataclasses and pickling look modules up
        try:
            module_spec.loader.exec_module(module)
        except Exception as err:  # noqa: BLE001 (any failure of the user's file)
            del sys.modules[name]
            raise StrategySpecError(
                f"strategy = {spec!r}: {source} raised {type(err).__name__}: {first_line(err)}"
            ) from None
        return module
    cwd = os.getcwd()
    if cwd not in sys.path and "" not in sys.path:
        sys.path.append(cwd)  # as ``python -m`` would find a module of the current folder
    try:
        return import_module(source)
    except ModuleNotFoundError as err:
        raise StrategySpecError(
            f"strategy = {spec!r}: no module {err.name!r} "
            f"(accepted an importable module or a .py file)"
        ) from None
    except Exception as err:  # noqa: BLE001
        raise StrategySpecError(
            f"strategy = {spec!r}: importing {source} raised "
            f"{type(err).__name__}: {first_line(err)}"
        ) from None


def _factory_name(factory: Callable, attr: str) -> str:
    name = getattr(factory, "__name__", "")
    return name if isinstance(name, str) and name.isidentifier() else attr


def _remember(name: str, spec: str) -> None:
    RESOLVED_SPECS[name] = spec
    known = json.loads(os.environ.get(SPECS_ENV) or "{}")
    known[name] = spec
    os.environ[SPECS_ENV] = json.dumps(known)


def _resolve_spec(spec: str) -> str:
    source, _, attr = spec.rpartition(":")
    module = _load_source(spec, source)
    if not hasattr(module, attr):
        defined = sorted(
            n
            for n, v in vars(module).items()
            if callable(v)
            and not n.startswith("_")
            and getattr(v, "__module__", None) == module.__name__
        )
        raise StrategySpecError(
            f"strategy = {spec!r}: {source} has no attribute {attr!r} "
            f"(callables there: {', '.join(defined) or 'none'})"
        )
    factory = getattr(module, attr)
    if not callable(factory):
        raise StrategySpecError(
            f"strategy = {spec!r}: {attr} is not callable: accepted a "
            f"factory taking a StrategySetup"
        )
    name = _factory_name(factory, attr)
    taken = STRATEGIES.get(name)
    if taken is not None and taken is not factory:
        owner = RESOLVED_SPECS.get(name, "a registered strategy")
        raise StrategySpecError(
            f"strategy = {spec!r}: the name {name!r} is taken by {owner}; rename the factory"
        )
    STRATEGIES[name] = factory
    _remember(name, spec)
    return name


def resolve_strategy(spec: str) -> str:
    """The registered name of ``spec``: a name as it is (an entry point's is
    loaded now, so a broken plugin fails here), or a ``SOURCE:FACTORY`` spec,
    loaded and registered under the factory's ``__name__``.

    Raises StrategySpecError (a ValueError) with one line naming the spec.
    """
    if not isinstance(spec, str) or not spec:
        raise StrategySpecError(
            f"strategy = {spec!r} is unknown: accepted "
            f"{', '.join(STRATEGIES)}, FILE.py:FACTORY or module:FACTORY"
        )
    for name, known in RESOLVED_SPECS.items():
        if known == spec:
            return name
    if spec in STRATEGIES:
        ep = getattr(STRATEGIES[spec], "entry_point", None)
        if ep is not None:
            load_entry_point(ep)
        return spec
    inherited = json.loads(os.environ.get(SPECS_ENV) or "{}")
    if spec in inherited:  # a name the parent process resolved
        return _resolve_spec(inherited[spec])
    if is_spec(spec):
        return _resolve_spec(spec)
    raise StrategySpecError(
        f"strategy = {spec!r} is unknown: accepted "
        f"{', '.join(STRATEGIES)}, FILE.py:FACTORY or module:FACTORY"
    )


def check_strategy_system(system: object, name: str) -> None:
    """StrategySpecError unless ``system`` is a Drake system with a
    ``damper_command`` output port of size 1."""
    if not isinstance(system, System):
        raise StrategySpecError(
            f"strategy = {name!r}: its factory returned "
            f"{type(system).__name__}, not a Drake LeafSystem"
        )
    if not system.HasOutputPort("damper_command"):
        ports = [system.get_output_port(i).get_name() for i in range(system.num_output_ports())]
        raise StrategySpecError(
            f"strategy = {name!r}: its system has no 'damper_command' "
            f"output port (it has: {', '.join(ports) or 'none'})"
        )
    size = system.GetOutputPort("damper_command").size()
    if size != 1:
        raise StrategySpecError(
            f"strategy = {name!r}: its 'damper_command' output has size {size}: accepted 1"
        )


def make_strategy(name: str, setup: StrategySetup) -> LeafSystem:
    """Build the strategy ``name`` (a registered name or a spec).

    A built-in's errors pass through unchanged. A third-party factory's
    ``ValueError`` (a scenario it does not support) comes back as a
    ``ValueError`` naming the strategy; any other exception, or a system
    without a ``damper_command`` output, as a :class:`StrategySpecError`.
    """
    name = resolve_strategy(name)
    factory = STRATEGIES[name]
    if name in BUILTIN_STRATEGIES and factory is BUILTIN_STRATEGIES[name]:
        return factory(setup)
    shown = RESOLVED_SPECS.get(name, name)
    try:
        system = factory(setup)
    except StrategySpecError:
        raise
    except ValueError as err:
        raise ValueError(f"strategy = {shown!r}: {first_line(err)}") from None
    except Exception as err:  # noqa: BLE001 (any failure of third-party code)
        raise StrategySpecError(
            f"strategy = {shown!r}: its factory raised {type(err).__name__}: {first_line(err)}"
        ) from None
    check_strategy_system(system, shown)
    return system
