"""seacd-drake: a Drake model of a series elastic actuator with controllable
damping (SEA-CD), and a benchmark of the controllers that drive its damper.

The Python API, in the order a run uses it::

    import seacd_drake as s
    sc = s.make_scenario("ideal")                 # a scenario dataclass
    built = s.build(sc, "bang-bang")              # the wired Drake Diagram
    sim = s.make_simulator(built, sc)             # integrator and accuracy set
    sim.AdvanceTo(2.0)
    run = s.simulate(sc, "bang-bang")             # the whole run, with metrics

Names are imported on first use, so ``import seacd_drake`` stays cheap.
The model is described in ``docs/model.md``.
"""

from __future__ import annotations

from importlib import import_module
from importlib.metadata import PackageNotFoundError, version
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from seacd_drake.controllers import STRATEGIES, StrategySetup
    from seacd_drake.diagrams import BuiltDiagram, build
    from seacd_drake.scenarios import ConfigError, make_scenario
    from seacd_drake.simulation.experiment import RunResult, make_simulator, simulate
    from seacd_drake.systems.plant import SeaPlant

#: public name -> the module that defines it
_EXPORTS = {
    "make_scenario": "seacd_drake.scenarios",
    "ConfigError": "seacd_drake.scenarios",
    "build": "seacd_drake.diagrams",
    "BuiltDiagram": "seacd_drake.diagrams",
    "make_simulator": "seacd_drake.simulation.experiment",
    "simulate": "seacd_drake.simulation.experiment",
    "RunResult": "seacd_drake.simulation.experiment",
    "STRATEGIES": "seacd_drake.controllers",
    "StrategySetup": "seacd_drake.controllers",
    "SeaPlant": "seacd_drake.systems.plant",
}

try:
    __version__ = version("seacd-drake")
except PackageNotFoundError:  # pragma: no cover - running from a bare checkout
    __version__ = "0+unknown"

__all__ = [
    "STRATEGIES",
    "BuiltDiagram",
    "ConfigError",
    "RunResult",
    "SeaPlant",
    "StrategySetup",
    "__version__",
    "build",
    "make_scenario",
    "make_simulator",
    "simulate",
]
assert set(__all__) == {*_EXPORTS, "__version__"}


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        value = getattr(import_module(_EXPORTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'seacd_drake' has no attribute {name!r}")


def __dir__() -> list[str]:
    return __all__
