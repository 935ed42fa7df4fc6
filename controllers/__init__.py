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
from importlib import import_module

from pydrake.systems.framework import LeafSystem
from seacd_drake.controllers.constant import make_locked, make_passive
from seacd_drake.controllers.strategy_setup import StrategySetup
from seacd_drake.controllers.switching import make_bang_bang, make_trajectory_aware

StrategyFactory = Callable[[StrategySetup], LeafSystem]


def deferred(module: str, factory: str) -> StrategyFactory:
    """The factory ``module.factory``, imported when first called: a run of
    one strategy does not pay for importing the others (the MPC's scipy and
    OSQP cost ~0.3 s, a quarter of a ``seacd run``)."""

    def make(setup: StrategySetup) -> LeafSystem:
        return getattr(import_module(module), factory)(setup)

    make.__name__ = make.__qualname__ = factory
    return make


STRATEGIES: dict[str, StrategyFactory] = {
    "passive": make_passive,
    "locked": make_locked,
    "bang-bang": make_bang_bang,
    "trajectory-aware": make_trajectory_aware,
    "clipped-lqr": deferred("seacd_drake.controllers.clipped_lqr", "make_clipped_lqr"),
    # the ideal/mr MPC (controllers/mpc/controller.py), or the test bed's (testbed_mpc.py)
    "mpc": deferred("seacd_drake.controllers.mpc.testbed", "make_mpc_strategy"),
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
