"""What a damper strategy may know when it is built.

The diagram builder fills one :class:`StrategySetup` per run and hands it to
the strategy's factory, so a strategy never reaches into a scenario or a
diagram. ``params`` carries the strategy fields of the scenario
(``hold_window``, ``arm_delay``, ...), ``scenario`` the whole scenario for
model-based strategies. ``sample_period`` is set by builders of digital
test beds: the strategy then acts every ``sample_period`` on the sampled
``measured_error`` (quantized encoders) instead of the exact error.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from seacd_drake.scenarios.base import Scenario
from seacd_drake.systems.dampers import DamperLaw
from seacd_drake.systems.motion import PiecewiseLinearMotion


@dataclass(frozen=True)
class StrategySetup:
    """Inputs to a strategy factory."""

    #: the damper law the plant enforces (bounds, prediction)
    damper: DamperLaw
    #: command while released (e.g. ``b0``, field off, caliper open)
    command_low: float
    #: command while damping (e.g. ``b0 + b_high``, ``yield_stress_on``)
    command_high: float
    #: the planned move (what trajectory-aware strategies may preview)
    motion: PiecewiseLinearMotion
    #: start of the commanded move, s
    move_start: float
    #: strategy fields of the scenario (hold_window, arm_delay, ...)
    params: Any
    #: the whole scenario (for model-based strategies)
    scenario: Scenario | None = None
    #: controller period, s, when the strategy sees only sampled measurements
    #: (input ``measured_error``); None: continuous signals, exact events
    sample_period: float | None = None
