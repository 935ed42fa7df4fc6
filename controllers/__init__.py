"""Damper strategies, each a Drake system with a ``damper_command`` output.

A strategy is chosen by name from :data:`STRATEGIES` (built-ins, entry points
of group ``seacd_drake.strategies``, and ``FILE.py:FACTORY`` or
``module:FACTORY`` specs once resolved; see
:mod:`~seacd_drake.controllers.registry`): adding a built-in is one module and
one line there. A :class:`StrategyFactory` takes a
:class:`~seacd_drake.controllers.strategy_setup.StrategySetup` and returns a
LeafSystem whose input ports are named after the signals it reads
(``arm_motor_error``, ``joint_state``, ``plant_state``, ``motor_motion``);
the diagram builder connects them by name.
"""

from __future__ import annotations

from seacd_drake.controllers.registry import (
    BUILTIN_STRATEGIES,
    STRATEGIES,
    StrategyFactory,
    StrategySpecError,
    deferred,
    make_strategy,
    resolve_strategy,
)
from seacd_drake.controllers.strategy_setup import StrategySetup

__all__ = [
    "BUILTIN_STRATEGIES",
    "STRATEGIES",
    "StrategyFactory",
    "StrategySetup",
    "StrategySpecError",
    "deferred",
    "make_strategy",
    "resolve_strategy",
]
