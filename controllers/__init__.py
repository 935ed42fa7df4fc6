"""Damper strategies, each a Drake system with a ``damper_command`` output.

A strategy is chosen by name from :data:`STRATEGIES`: adding one is one
module and one line here. A factory takes a
:class:`~seacd_drake.controllers.strategy_setup.StrategySetup` and returns a
LeafSystem whose input ports are named after the signals it reads
(``arm_motor_error``, ``joint_state``, ``plant_state``, ``motor_motion``);
the diagram builder connects them by name.
"""

from __future__ import annotations

from collections.abc import Callable

from pydrake.systems.framework import LeafSystem
from seacd_drake.controllers.clipped_lqr import make_clipped_lqr
from seacd_drake.controllers.constant import make_locked, make_passive
from seacd_drake.controllers.mpc import make_mpc
from seacd_drake.controllers.strategy_setup import StrategySetup
from seacd_drake.controllers.switching import make_bang_bang, make_trajectory_aware

StrategyFactory = Callable[[StrategySetup], LeafSystem]

STRATEGIES: dict[str, StrategyFactory] = {
    "passive": make_passive,
    "locked": make_locked,
    "bang-bang": make_bang_bang,
    "trajectory-aware": make_trajectory_aware,
    "clipped-lqr": make_clipped_lqr,
    "mpc": make_mpc,
}

__all__ = ["STRATEGIES", "StrategySetup", "make_strategy"]


def make_strategy(name: str, setup: StrategySetup) -> LeafSystem:
    """Build the strategy called ``name``; ValueError names the known ones."""
    try:
        factory = STRATEGIES[name]
    except KeyError:
        known = ", ".join(STRATEGIES)
        raise ValueError(f"strategy = {name!r} is unknown: accepted {known}") from None
    return factory(setup)
