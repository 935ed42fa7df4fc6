"""Fault selections of a scenario: what breaks, and when.

A scenario that supports fault injection holds one of these parts as its
``faults`` field; the diagram builder reads it and inserts the matching
fault systems (:mod:`seacd_drake.systems.faults`). Every fault is off by default,
so a scenario without a selected fault wires exactly the healthy diagram.

* ``command_fault``: the damper strategy breaks at ``command_fault_time``:
  ``nan`` (it outputs NaN; the plant rejects it and the run stops with
  status ``error``) or ``frozen`` (its output stays at the value it had).
* ``damper_fault``: the damper loses its field (``field_loss``) at
  ``damper_fault_time``: it ignores its command and stays at its released
  setting (MR field off, caliper open, viscous ``b0``).
* ``qp_fault: fail`` (the ``mpc`` strategy): each QP solve fails with
  probability ``qp_failure_rate`` (seeded per solve); the controller then
  applies its fallback (control 1) and counts it (``mpc_fallbacks``). An
  exhausted iteration budget needs no injection: ``--set max_iter=1``.
"""

import dataclasses as dc

from seacd_drake.scenarios.config import param
from seacd_drake.systems.faults import (
    COMMAND_FAULTS,
    DAMPER_FAULTS,
    DRIVER_FAULTS,
    ENCODERS,
    QP_FAULTS,
    SENSOR_FAULTS,
    SERVO_FAULTS,
)


@dc.dataclass
class CommandFaultsConfig:
    """Faults of the damper command path (strategy and damper)."""

    command_fault: str = param(
        "none", "", "strategy fault from command_fault_time", choices=COMMAND_FAULTS
    )
    command_fault_time: float = param(1.5, "s", "when the strategy fault starts", ge=0.0, le=1e5)
    damper_fault: str = param(
        "none", "", "damper fault from damper_fault_time", choices=DAMPER_FAULTS
    )
    damper_fault_time: float = param(1.5, "s", "when the damper fault starts", ge=0.0, le=1e5)
    qp_fault: str = param("none", "", "MPC: QP solves fail at qp_failure_rate", choices=QP_FAULTS)
    qp_failure_rate: float = param(
        0.5, "", "MPC: probability that one QP solve fails (qp_fault)", ge=0.0, le=1.0
    )

    @property
    def any_command_fault(self) -> bool:
        return self.command_fault != "none" or self.damper_fault != "none"


@dc.dataclass
class TestbedFaultsConfig(CommandFaultsConfig):
    """Faults of the test bed: the command path, plus its sensors and actuators.

    * ``damper_fault: field_loss``: the caliper cable snaps (no normal force).
    * ``sensor_fault`` on the ``sensor_fault_encoder`` from ``sensor_fault_time``:
      ``noise`` (seeded Gaussian, ``sensor_noise_deg`` per sample, on top of
      the encoders' own ``encoder_noise_deg``), ``dropout`` (each sample is
      lost with probability ``sensor_dropout_rate``; the reader keeps the
      last value it got) or ``stuck`` (the reading stays at its value then).
    * ``servo_fault: stuck``: from ``servo_fault_time`` the lever does not
      move: the caliper's normal force stays at its value then.
    * ``driver_fault: saturation``: from ``driver_fault_time`` the motor
      board delivers at most ``driver_duty_limit`` percent duty.
    """

    sensor_fault: str = param(
        "none", "", "encoder fault from sensor_fault_time", choices=SENSOR_FAULTS
    )
    sensor_fault_encoder: str = param(
        "arm", "", "which encoder the sensor fault hits", choices=ENCODERS
    )
    sensor_fault_time: float = param(1.2, "s", "when the sensor fault starts", ge=0.0, le=1e5)
    sensor_noise_deg: float = param(
        1.0, "deg", "std of the noise fault per sample", ge=0.0, le=90.0
    )
    sensor_dropout_rate: float = param(
        0.5, "", "probability that a sample is lost (dropout fault)", ge=0.0, le=1.0
    )
    sensor_fault_seed: int = param(0, "", "seed of the noise and dropout draws", ge=0, le=2**31 - 1)
    servo_fault: str = param("none", "", "servo fault from servo_fault_time", choices=SERVO_FAULTS)
    servo_fault_time: float = param(1.2, "s", "when the servo sticks", ge=0.0, le=1e5)
    driver_fault: str = param(
        "none", "", "motor driver fault from driver_fault_time", choices=DRIVER_FAULTS
    )
    driver_fault_time: float = param(
        0.0, "s", "when the motor driver starts to saturate", ge=0.0, le=1e5
    )
    driver_duty_limit: float = param(
        30.0, "%", "largest duty the saturating driver delivers", ge=0.0, le=100.0
    )
