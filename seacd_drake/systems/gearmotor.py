"""`DcGearmotor`: a 12 V brushed DC motor behind a back-drivable gearbox.

The test bed's motor (thesis chapter 3: a Globe Motors 415A832 with an
encoder, "easily back-driven") is driven by a PWM motor board. The model is
the average (PWM-period-averaged) armature circuit with the inductance
neglected, and the rotor reflected through the gear ratio ``N`` to the
gearbox output, where its state lives::

    V = duty/100 * V_supply
    i = (V - ke * N * omega) / R
    J_out * domega/dt = N*kt*i - b_out*omega - tau_c*tanh(omega/omega_c) - tau_load

with ``J_out = J_gear + N^2 J_rotor`` and ``b_out = N^2 b_rotor``. Why these
simplifications hold:

* Inductance: a motor of this size has ``L/R`` of a few tenths of a
  millisecond, far below the 5 ms control period and the ~1 s mechanics, so
  the current follows the voltage.
* PWM: the board switches at kHz; the mechanics only see the average. The
  average model assumes a drive that brakes through the bridge at zero duty
  (back-EMF always closes through ``R``), which is how such boards drive.
* Back-drivability: the gearbox passes torque both ways (no self-locking
  worm); its losses are a viscous part (reflected rotor and bearing friction)
  and a Coulomb part, smoothed with ``tanh`` over ``omega_c`` so that the
  dynamics stay smooth. ``tau_load`` is the torque the output delivers to
  its load (the slack coupling), so it enters with a minus sign.

State ``[angle, velocity]`` of the gearbox output, rad and rad/s (output
``output_state``, a C++ state port, so nothing downstream sees feedthrough).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem


@dataclass(frozen=True)
class GearmotorParameters:
    """Electrical and mechanical constants, SI units (see module doc)."""

    #: supply voltage of the motor board, V
    supply_voltage: float
    #: armature resistance, ohm
    resistance: float
    #: torque constant = back-EMF constant, N·m/A = V·s/rad
    torque_constant: float
    #: rotor inertia, kg·m² (motor side)
    rotor_inertia: float
    #: rotor viscous friction, N·m·s/rad (motor side)
    rotor_viscous: float
    #: gear ratio, motor turns per output turn
    gear_ratio: float
    #: inertia of the gearbox output and its gears, kg·m² (output side)
    output_inertia: float
    #: Coulomb friction of the gearbox at the output, N·m
    coulomb_friction: float
    #: speed over which the Coulomb friction is smoothed, rad/s (output side)
    coulomb_speed: float

    def __post_init__(self) -> None:
        for name in ("supply_voltage", "resistance", "torque_constant", "gear_ratio",
                     "coulomb_speed"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value} is out of range: accepted > 0")
        for name in ("rotor_inertia", "rotor_viscous", "output_inertia", "coulomb_friction"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} = {value} is out of range: accepted >= 0")
        if self.inertia <= 0:
            raise ValueError("rotor_inertia and output_inertia are both 0: "
                             "accepted a positive reflected inertia")

    @property
    def inertia(self) -> float:
        """Inertia at the gearbox output, kg·m²."""
        return self.output_inertia + self.gear_ratio**2 * self.rotor_inertia

    @property
    def viscous(self) -> float:
        """Mechanical viscous friction at the output, N·m·s/rad."""
        return self.gear_ratio**2 * self.rotor_viscous

    @property
    def back_emf_damping(self) -> float:
        """Electrical damping at the output through the bridge, N·m·s/rad."""
        return (self.gear_ratio * self.torque_constant) ** 2 / self.resistance

    @property
    def stall_torque(self) -> float:
        """Output torque at 100 % duty and zero speed, N·m."""
        return self.gear_ratio * self.torque_constant * self.supply_voltage / self.resistance

    @property
    def no_load_speed(self) -> float:
        """Output speed at 100 % duty without load or friction, rad/s."""
        return self.supply_voltage / (self.gear_ratio * self.torque_constant)


class DcGearmotor(LeafSystem):
    """Brushed DC gearmotor (see module doc).

    Inputs: ``duty`` (percent, clipped to ±100) and ``load_torque`` (N·m,
    what the output delivers to its load). Outputs: ``output_state``
    ``[angle, velocity]`` and ``current`` (A, armature).
    """

    DUTY_LIMIT = 100.0

    def __init__(self, params: GearmotorParameters) -> None:
        super().__init__()
        self.params = params
        p = params
        # Constants of the hot path, computed once.
        self._volts_per_percent = p.supply_voltage / self.DUTY_LIMIT
        self._emf = p.gear_ratio * p.torque_constant  # V·s/rad at the output
        self._torque_per_amp = p.gear_ratio * p.torque_constant  # N·m/A at the output
        self._inv_r = 1.0 / p.resistance
        self._inv_j = 1.0 / p.inertia
        self._viscous = p.viscous
        self._coulomb = p.coulomb_friction
        self._inv_coulomb_speed = 1.0 / p.coulomb_speed

        self._state_index = self.DeclareContinuousState(1, 1, 0)
        self._duty_port = self.DeclareVectorInputPort("duty", BasicVector(1))
        self._load_torque_port = self.DeclareVectorInputPort("load_torque", BasicVector(1))
        self._output_state_port = self.DeclareStateOutputPort(
            "output_state", self._state_index
        )
        self._current_port = self.DeclareVectorOutputPort(
            "current", BasicVector(1), self._calc_current
        )

    # ---- ports ----
    def get_duty_input_port(self):
        return self._duty_port

    def get_load_torque_input_port(self):
        return self._load_torque_port

    def get_output_state_output_port(self):
        return self._output_state_port

    def get_current_output_port(self):
        return self._current_port

    def set_initial_state(self, context: Context, angle: float = 0.0,
                          velocity: float = 0.0) -> None:
        context.SetContinuousState([angle, velocity])

    # ---- dynamics ----
    def _armature_current(self, context: Context, omega: float) -> float:
        duty = min(max(self._duty_port.Eval(context)[0], -self.DUTY_LIMIT), self.DUTY_LIMIT)
        return (duty * self._volts_per_percent - self._emf * omega) * self._inv_r

    def DoCalcTimeDerivatives(self, context: Context, derivatives) -> None:
        _, omega = context.get_continuous_state_vector().CopyToVector()
        current = self._armature_current(context, omega)
        torque = (
            self._torque_per_amp * current
            - self._viscous * omega
            - self._coulomb * math.tanh(omega * self._inv_coulomb_speed)
            - self._load_torque_port.Eval(context)[0]
        )
        derivatives.get_mutable_vector().SetFromVector(np.array([omega, torque * self._inv_j]))

    def _calc_current(self, context: Context, output) -> None:
        omega = context.get_continuous_state_vector().GetAtIndex(1)
        output.SetAtIndex(0, self._armature_current(context, omega))
