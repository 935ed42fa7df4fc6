"""`DcGearmotor`: a 12 V brushed DC motor behind a back-drivable gearbox;
`SelfLockingGearmotor`: the same motor behind a self-locking worm stage
(``motor_backdrivable = false``, the thesis' "a non-backdriveable motor
should also help"; see its docstring).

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
from pydrake.systems.framework import (
    BasicVector,
    Context,
    Diagram,
    DiagramBuilder,
    EventStatus,
    LeafSystem,
    UnrestrictedUpdateEvent,
    WitnessFunctionDirection,
)
from pydrake.systems.primitives import LinearSystem, MatrixGain, Multiplexer, Saturation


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
        for name in (
            "supply_voltage",
            "resistance",
            "torque_constant",
            "gear_ratio",
            "coulomb_speed",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value} is out of range: accepted > 0")
        for name in ("rotor_inertia", "rotor_viscous", "output_inertia", "coulomb_friction"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} = {value} is out of range: accepted >= 0")
        if self.inertia <= 0:
            raise ValueError(
                "rotor_inertia and output_inertia are both 0: accepted a positive reflected inertia"
            )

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
        self._output_state_port = self.DeclareStateOutputPort("output_state", self._state_index)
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

    def set_initial_state(
        self, context: Context, angle: float = 0.0, velocity: float = 0.0
    ) -> None:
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


class LinearDcGearmotor(Diagram):
    """:class:`DcGearmotor` without Coulomb friction, carried by Drake's C++
    primitives: nothing of it runs in Python during a simulation.

    Without the ``tanh`` term the gearmotor is linear in its state and its
    inputs once the duty is clipped: ``Saturation`` (the ±100 % clip), a
    ``LinearSystem`` with state ``[angle, velocity]`` and input ``[duty,
    load_torque]``, and a ``MatrixGain`` for the armature current::

        d/dt [angle, omega] = [omega, (N kt (V - N ke omega) / R - b omega - tau_load) / J]
        i = (duty/100 * V_supply - N ke omega) / R

    Same ports and ``set_initial_state`` as :class:`DcGearmotor` (the test
    bed's Python system was a fifth of every derivative evaluation).
    ``output_state`` is the state itself (``C = I``, ``D = 0``: no
    feedthrough, as a state port).
    """

    DUTY_LIMIT = DcGearmotor.DUTY_LIMIT

    def __init__(self, params: GearmotorParameters) -> None:
        super().__init__()
        if params.coulomb_friction != 0.0:
            raise ValueError(
                f"coulomb_friction = {params.coulomb_friction} is out of range for the "
                "linear gearmotor: accepted 0 (use DcGearmotor)"
            )
        self.params = p = params
        emf = p.gear_ratio * p.torque_constant  # V·s/rad = N·m/A at the output
        volts_per_percent = p.supply_voltage / self.DUTY_LIMIT
        inv_r, inv_j = 1.0 / p.resistance, 1.0 / p.inertia
        builder = DiagramBuilder()
        clip = builder.AddNamedSystem(
            "duty_clip", Saturation([-self.DUTY_LIMIT], [self.DUTY_LIMIT])
        )
        inputs = builder.AddNamedSystem("inputs", Multiplexer([1, 1]))
        a = np.array([[0.0, 1.0], [0.0, -(emf * emf * inv_r + p.viscous) * inv_j]])
        b = np.array([[0.0, 0.0], [emf * volts_per_percent * inv_r * inv_j, -inv_j]])
        dynamics = builder.AddNamedSystem(
            "dynamics", LinearSystem(a, b, np.eye(2), np.zeros((2, 2)))
        )
        armature = builder.AddNamedSystem("armature_inputs", Multiplexer([1, 2]))
        current = builder.AddNamedSystem(
            "armature_current",
            MatrixGain(np.array([[volts_per_percent * inv_r, 0.0, -emf * inv_r]])),
        )
        builder.Connect(clip.get_output_port(), inputs.get_input_port(0))
        builder.Connect(inputs.get_output_port(), dynamics.get_input_port())
        builder.Connect(clip.get_output_port(), armature.get_input_port(0))
        builder.Connect(dynamics.get_output_port(), armature.get_input_port(1))
        builder.Connect(armature.get_output_port(), current.get_input_port())
        self._duty_port_index = builder.ExportInput(clip.get_input_port(), "duty")
        self._load_port_index = builder.ExportInput(inputs.get_input_port(1), "load_torque")
        self._state_port_index = builder.ExportOutput(dynamics.get_output_port(), "output_state")
        self._current_port_index = builder.ExportOutput(current.get_output_port(), "current")
        builder.BuildInto(self)

    def get_duty_input_port(self):
        return self.get_input_port(self._duty_port_index)

    def get_load_torque_input_port(self):
        return self.get_input_port(self._load_port_index)

    def get_output_state_output_port(self):
        return self.get_output_port(self._state_port_index)

    def get_current_output_port(self):
        return self.get_output_port(self._current_port_index)

    def set_initial_state(
        self, context: Context, angle: float = 0.0, velocity: float = 0.0
    ) -> None:
        context.SetContinuousState([angle, velocity])


def make_gearmotor(params: GearmotorParameters) -> DcGearmotor | LinearDcGearmotor:
    """The back-drivable gearmotor: all C++ (:class:`LinearDcGearmotor`)
    without Coulomb friction, else the Python :class:`DcGearmotor`."""
    if params.coulomb_friction == 0.0:
        return LinearDcGearmotor(params)
    return DcGearmotor(params)


# ---------------------------------------------------------------- self-locking


#: modes of the self-locking gear's output
LOCKED, MOVING = 0.0, 1.0
#: an output speed below this counts as at rest when a step starts, rad/s
REST_SPEED = 1e-9


@dataclass(frozen=True)
class WormGearParameters:
    """The self-locking (worm) stage: forward efficiency and holding limit.

    ``efficiency`` is the forward (motor-to-output) efficiency of the mesh;
    a worm whose forward efficiency is below 0.5 cannot be back-driven by
    any load torque (see :class:`SelfLockingGearmotor`). ``holding_torque``
    is the largest load torque the mesh carries (N·m, output side).
    """

    efficiency: float
    holding_torque: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.efficiency) and 0.0 < self.efficiency < 0.5):
            raise ValueError(
                f"efficiency = {self.efficiency} is out of range: accepted "
                "> 0 and < 0.5 (a self-locking mesh)"
            )
        if not (math.isfinite(self.holding_torque) and self.holding_torque > 0):
            raise ValueError(
                f"holding_torque = {self.holding_torque} is out of range: accepted > 0 N·m"
            )

    @property
    def friction_ratio(self) -> float:
        """Mesh friction per newton-metre of load torque, ``(1 - eta) / eta`` (> 1)."""
        return (1.0 - self.efficiency) / self.efficiency


class SelfLockingGearmotor(LeafSystem):
    """The bench's DC motor behind a self-locking worm gear: a hybrid system.

    The armature circuit is :class:`DcGearmotor`'s (``tau_m = N kt i`` at the
    output, ``i = (V - N ke omega) / R``), with the same reflected inertia
    and viscous friction. The mesh adds a Coulomb friction proportional to
    the load torque it carries (quasi-static: the mesh force is the load's
    ``tau_load``; the wheel's own inertia is left out of it)::

        F(tau_load) = tau_c + min(f |tau_load|, holding_torque),  f = (1 - eta) / eta

    Moving in ``direction`` s: ``J domega/dt = tau_m - b omega - s F - tau_load``,
    so in steady motion against a load the motor supplies ``tau_load / eta``
    (forward efficiency ``eta``), and lowering an aiding load it must still
    push with ``(f - 1) |tau_load|``: with ``eta < 0.5`` (``f > 1``) no load
    drives the gear. Locked (a true mode: ``omega = 0`` and the angle
    frozen, its derivatives exactly zero) while the torque that holds it,
    ``h = tau_m(0) - tau_load``, stays within ``F``; unpowered (``tau_m = 0``)
    that is ``|tau_load| <= f |tau_load|``, true for every load up to the
    holding torque (plus ``tau_c``). Above it the mesh is modelled as a
    clutch slipping at ``F`` (a real gear would be damaged); below
    ``holding_torque / f`` (6.7 N·m at the defaults; the bench loads it with
    at most 4.7 N·m) the saturation never acts.

    Events, as in :class:`~seacd_drake.plant.SeaPlant`'s stick/slip:
    witnesses ``h -/+ F`` (breakaway, locked) and ``omega * s`` (stop,
    moving; locks if ``|h| <= F`` there, else moves the other way), and a
    per-step discrete update for the duty, which jumps at the PID's ticks.

    Same ports as :class:`DcGearmotor`, plus ``mode`` ``[moving, direction]``.
    """

    DUTY_LIMIT = DcGearmotor.DUTY_LIMIT

    def __init__(self, params: GearmotorParameters, worm: WormGearParameters) -> None:
        super().__init__()
        self.params, self.worm = params, worm
        p = params
        self._volts_per_percent = p.supply_voltage / self.DUTY_LIMIT
        self._emf = p.gear_ratio * p.torque_constant
        self._inv_r = 1.0 / p.resistance
        self._inv_j = 1.0 / p.inertia
        self._viscous = p.viscous
        self._coulomb = p.coulomb_friction
        self._ratio = worm.friction_ratio
        self._hold_limit = worm.holding_torque

        self._state_index = self.DeclareContinuousState(1, 1, 0)
        self._mode_index = self.DeclareDiscreteState([LOCKED, 0.0])
        self._duty_port = self.DeclareVectorInputPort("duty", BasicVector(1))
        self._load_torque_port = self.DeclareVectorInputPort("load_torque", BasicVector(1))
        self._output_state_port = self.DeclareStateOutputPort("output_state", self._state_index)
        self._current_port = self.DeclareVectorOutputPort(
            "current", BasicVector(1), self._calc_current
        )
        self._mode_port = self.DeclareStateOutputPort("mode", self._mode_index)
        self.DeclarePerStepDiscreteUpdateEvent(self._on_step_reconcile)
        self._stop_witness = self.MakeWitnessFunction(
            "gear output stops",
            WitnessFunctionDirection.kPositiveThenNonPositive,
            self._calc_moving_speed,
            UnrestrictedUpdateEvent(self._on_stop),
        )
        self._break_positive = self.MakeWitnessFunction(
            "gear breaks away, positive",
            WitnessFunctionDirection.kPositiveThenNonPositive,
            lambda c: self._capacity(c) - self._holding(c),
            UnrestrictedUpdateEvent(self._on_breakaway),
        )
        self._break_negative = self.MakeWitnessFunction(
            "gear breaks away, negative",
            WitnessFunctionDirection.kPositiveThenNonPositive,
            lambda c: self._capacity(c) + self._holding(c),
            UnrestrictedUpdateEvent(self._on_breakaway),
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

    def get_mode_output_port(self):
        return self._mode_port

    def set_initial_state(
        self, context: Context, angle: float = 0.0, velocity: float = 0.0
    ) -> None:
        """Locked at rest (the first step's check frees it if it cannot hold)."""
        context.SetContinuousState([angle, velocity])
        if velocity == 0.0:
            context.SetDiscreteState(self._mode_index, [LOCKED, 0.0])
        else:
            context.SetDiscreteState(self._mode_index, [MOVING, math.copysign(1.0, velocity)])

    def is_locked(self, context: Context) -> bool:
        return context.get_discrete_state(self._mode_index).GetAtIndex(0) == LOCKED

    # ---- the law ----
    def _duty(self, context: Context) -> float:
        return min(max(self._duty_port.Eval(context)[0], -self.DUTY_LIMIT), self.DUTY_LIMIT)

    def _armature_current(self, context: Context, omega: float) -> float:
        return (self._duty(context) * self._volts_per_percent - self._emf * omega) * self._inv_r

    def _capacity(self, context: Context) -> float:
        """Mesh friction ``F`` for the present load torque, N·m."""
        load = abs(self._load_torque_port.Eval(context)[0])
        return self._coulomb + min(self._ratio * load, self._hold_limit)

    def _holding(self, context: Context) -> float:
        """Torque the mesh must hold to keep the output at rest, N·m."""
        drive = self._emf * self._armature_current(context, 0.0)
        return drive - self._load_torque_port.Eval(context)[0]

    def _can_hold(self, context: Context) -> tuple[bool, float]:
        hold = self._holding(context)
        return abs(hold) <= self._capacity(context), (1.0 if hold > 0 else -1.0)

    def _calc_moving_speed(self, context: Context) -> float:
        omega = context.get_continuous_state_vector().GetAtIndex(1)
        return omega * context.get_discrete_state(self._mode_index).GetAtIndex(1)

    def DoGetWitnessFunctions(self, context: Context):
        if self.is_locked(context):
            return [self._break_positive, self._break_negative]
        return [self._stop_witness]

    def DoCalcTimeDerivatives(self, context: Context, derivatives) -> None:
        _, omega = context.get_continuous_state_vector().CopyToVector()
        mode, direction = context.get_discrete_state(self._mode_index).value()
        if mode == LOCKED:
            holds, sign = self._can_hold(context)
            if holds:
                derivatives.get_mutable_vector().SetFromVector(np.zeros(2))
                return
            direction = sign  # the duty jumped before the per-step check ran
        torque = (
            self._emf * self._armature_current(context, omega)
            - self._viscous * omega
            - direction * self._capacity(context)
            - self._load_torque_port.Eval(context)[0]
        )
        derivatives.get_mutable_vector().SetFromVector(np.array([omega, torque * self._inv_j]))

    def _calc_current(self, context: Context, output) -> None:
        omega = context.get_continuous_state_vector().GetAtIndex(1)
        output.SetAtIndex(0, self._armature_current(context, omega))

    # ---- events ----
    def _on_stop(self, context: Context, event, state) -> None:
        """The output reached rest: lock if the mesh holds, else move back."""
        angle = context.get_continuous_state_vector().GetAtIndex(0)
        state.get_mutable_continuous_state().SetFromVector([angle, 0.0])
        holds, sign = self._can_hold(context)
        state.get_mutable_discrete_state(self._mode_index).SetFromVector(
            [LOCKED, 0.0] if holds else [MOVING, sign]
        )

    def _on_breakaway(self, context: Context, event, state) -> None:
        hold = self._holding(context)
        state.get_mutable_discrete_state(self._mode_index).SetFromVector(
            [MOVING, 1.0 if hold > 0 else -1.0]
        )

    def _on_step_reconcile(self, context: Context, discrete_state) -> EventStatus:
        """Make the mode agree with a duty that jumped at this instant."""
        omega = context.get_continuous_state_vector().GetAtIndex(1)
        mode, direction = context.get_discrete_state(self._mode_index).value()
        if mode == LOCKED:
            holds, sign = self._can_hold(context)
            if holds:
                return EventStatus.DidNothing()
            new = [MOVING, sign]
        elif abs(omega) <= REST_SPEED and omega * direction <= 0.0:
            holds, sign = self._can_hold(context)
            if holds:
                # at rest with a stale direction: the stop witness cannot fire
                new = [LOCKED, 0.0]
            else:
                new = [MOVING, sign]
        elif omega * direction < 0.0:
            new = [MOVING, 1.0 if omega > 0 else -1.0]
        else:
            return EventStatus.DidNothing()
        if new == [mode, direction]:
            return EventStatus.DidNothing()
        discrete_state.get_mutable_vector(self._mode_index).SetFromVector(new)
        return EventStatus.Succeeded()
