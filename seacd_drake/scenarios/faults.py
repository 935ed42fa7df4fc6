"""Fault selections of a scenario: what breaks, and when.

A scenario that supports fault injection holds one of these parts as its
``faults`` field; the diagram builder reads it and inserts the matching
fault systems (:mod:`seacd_drake.faults`). Every fault is off by default,
so a scenario without a selected fault wires exactly the healthy diagram.

* ``command_fault``: the damper strategy breaks at ``command_fault_time``:
  ``nan`` (it outputs NaN; the plant rejects it and the run stops with
  status ``error``) or ``frozen`` (its output stays at the value it had).
* ``damper_fault``: the damper loses its field (``field_loss``) at
  ``damper_fault_time``: it ignores its command and stays at its released
  setting (MR field off, caliper open, viscous ``b0``).
"""


import dataclasses as dc

from seacd_drake.scenarios.config import param

COMMAND_FAULTS = ("none", "nan", "frozen")
DAMPER_FAULTS = ("none", "field_loss")


@dc.dataclass
class CommandFaultsConfig:
    """Faults of the damper command path (strategy and damper)."""

    command_fault: str = param(
        "none", "", "strategy fault from command_fault_time", choices=COMMAND_FAULTS
    )
    command_fault_time: float = param(
        1.5, "s", "when the strategy fault starts", ge=0.0, le=1e5
    )
    damper_fault: str = param(
        "none", "", "damper fault from damper_fault_time", choices=DAMPER_FAULTS
    )
    damper_fault_time: float = param(
        1.5, "s", "when the damper fault starts", ge=0.0, le=1e5
    )

    @property
    def any_command_fault(self) -> bool:
        return self.command_fault != "none" or self.damper_fault != "none"
