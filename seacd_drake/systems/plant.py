"""`SeaPlant`: a series elastic actuator with a semi-active damper.

Two bodies, motor (after the gearbox, angle ``thm``) and arm (``thl``),
joined by a torsion spring ``k`` and, in parallel, a damper whose torque
``tau_d`` opposes the relative velocity ``edot = wl - wm``::

    Jl * dwl/dt = tau_ext - k*e - tau_d
    Jm * dwm/dt = tau_motor - bm*wm + k*e + tau_d          (e = thl - thm)

Two forms:

* **prescribed** (``Jm=None``, thesis chapter 2): the motor follows
  ``motor_motion = [thm, wm, am]`` exactly; state ``[e, wl]``.
* **two-inertia**: both bodies integrated; state ``[e, wl, thm, wm]``.

The arm-motor error ``e`` is integrated directly (not ``thl - thm``), so a
decaying error reaches round-off at the scale of ``e``, not of the angle.

**Damper physics.** The damper law (:mod:`seacd_drake.systems.dampers`) is called
with the command clipped to what the device can realize, so no controller
gets a torque the damper cannot make. A law with a yield part adds a true
stick/slip mode (numeric discrete state ``[slipping, direction]``, so the
plant stays scalar convertible):

* slip -> stick: witness ``edot * direction`` reaches 0; the state is
  projected onto ``edot = 0`` and, if the holding torque is within the
  static limit, the damper sticks; otherwise the slip reverses.
* stick -> slip: witnesses ``T_static -/+ tau_hold`` reach 0.
* Inputs that jump at event times (a knot of the motor motion, a new damper
  command) are reconciled by a per-step *discrete* update, which Drake runs
  after the unrestricted updates of the same instant: controllers and motion
  sources therefore change their outputs with unrestricted updates. (Drake
  re-determines the active witnesses only after unrestricted updates, too.)
  A source that jumps with a *discrete* update is seen one step late by that
  check; the dynamics guard it: stuck with a holding torque beyond the
  static limit, the damper slips at once, so it never holds more than
  ``T_static``.

With ``energy_accounting=True`` four more continuous states integrate the
power flows (motor work, damper dissipation, external work, motor friction),
so the energy balance closes to integrator accuracy. Leave it off to
``Linearize`` the bare plant.
"""

from __future__ import annotations

import copy
import functools
import math
import sys
from typing import Any

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.symbolic import (
    DecomposeAffineExpressions,
    Expression,
    MakeVectorVariable,
    if_then_else,
)
from pydrake.systems.framework import (
    BasicVector_,
    Diagram,
    DiagramBuilder,
    EventStatus,
    LeafSystem_,
    UnrestrictedUpdateEvent_,
    WitnessFunctionDirection,
)
from pydrake.systems.primitives import MatrixGain, Multiplexer, Saturation, SymbolicVectorSystem
from pydrake.systems.scalar_conversion import TemplateSystem

from seacd_drake.systems.dampers import DamperLaw
from seacd_drake.systems.signals import (
    ArmMotorError,
    JointState,
    PowerFlows,
    StoredEnergy,
)
from seacd_drake.systems.templates import fast_template_scope

SLIP, STICK = 1.0, 0.0
#: relative speed below which a stuck damper counts as still stuck, rad/s
STICK_SPEED_TOLERANCE = 1e-9
#: a stop witness that fires with a relative speed above this, rad/s, was not
#: a stop (only a stale direction); a true stop is isolated to ~accel * 1e-8 s
STOP_SPEED_TOLERANCE = 1e-4
#: mode switches closer than this count towards the Zeno guard, s
ZENO_INTERVAL = 1e-9
#: this many consecutive fast switches stop the run
ZENO_MAX_BURST = 200


class DamperCommandError(ValueError):
    """The damper command input is not a number."""


def to_float(value: Any) -> float:
    """The double value of a float, AutoDiffXd or constant Expression."""
    if type(value) is float:
        return value
    if isinstance(value, AutoDiffXd):
        return float(value.value())
    if isinstance(value, Expression):
        return float(value.Evaluate())
    return float(value)


def is_constant(value: Expression) -> bool:
    """True if a symbolic expression has no variables."""
    return len(value.GetVariables()) == 0


def _sign(value: float) -> float:
    return 1.0 if value > 0 else (-1.0 if value < 0 else 0.0)


_restore_template_scope = fast_template_scope()


@TemplateSystem.define("SeaPlant_", scope=sys.modules[__name__])
def SeaPlant_(T):  # noqa: N802 (Drake template naming)
    class Impl(LeafSystem_[T]):
        """Series elastic actuator with a semi-active damper (see module doc)."""

        def _construct(
            self,
            damper: DamperLaw,
            Jl: float,
            k: float,
            Jm: float | None = None,
            bm: float = 0.0,
            energy_accounting: bool = False,
            energy_unit: float = 1.0,
            converter=None,
        ) -> None:
            LeafSystem_[T].__init__(self, converter=converter)
            if not (math.isfinite(energy_unit) and energy_unit > 0):
                raise ValueError(f"energy_unit = {energy_unit} is out of range: accepted > 0 J")
            for name, value in (("Jl", Jl), ("k", k)):
                if not (math.isfinite(value) and value > 0):
                    raise ValueError(f"{name} = {value} is out of range: accepted > 0")
            if Jm is not None and not (math.isfinite(Jm) and Jm > 0):
                raise ValueError(f"Jm = {Jm} is out of range: accepted > 0")
            if not (math.isfinite(bm) and bm >= 0):
                raise ValueError(f"bm = {bm} is out of range: accepted >= 0")
            self.damper = damper
            self.Jl, self.k, self.Jm, self.bm = float(Jl), float(k), Jm, float(bm)
            self.prescribed = Jm is None
            self.energy_accounting = energy_accounting
            #: J per unit of the energy counter states (see _power_flows)
            self.energy_unit = float(energy_unit)
            self.num_physical_states = 2 if self.prescribed else 4
            num_states = self.num_physical_states + (PowerFlows.size if energy_accounting else 0)
            # A law with its own state (hysteresis) adds it last.
            self.num_damper_states = int(damper.num_states)
            if self.num_damper_states and damper.can_stick:
                raise ValueError("a damper law with its own state cannot also stick")
            self._damper_state_offset = num_states
            num_states += self.num_damper_states
            self._state_index = self.DeclareContinuousState(num_states)

            # Inputs.
            self._damper_command_port = self.DeclareVectorInputPort(
                "damper_command", BasicVector_[T](1)
            )
            self._external_torque_port = self.DeclareVectorInputPort(
                "external_torque", BasicVector_[T](1)
            )
            if self.prescribed:
                self._motor_motion_port = self.DeclareVectorInputPort(
                    "motor_motion", BasicVector_[T](3)
                )
                self._motor_torque_port = None
            else:
                self._motor_torque_port = self.DeclareVectorInputPort(
                    "motor_torque", BasicVector_[T](1)
                )
                self._motor_motion_port = None

            # Stick/slip mode only where the damper can stick.
            self._mode_index = None
            self._zeno_index = None
            self._witnesses = []
            if damper.can_stick:
                self._mode_index = self.DeclareDiscreteState(2)
                self._zeno_index = self.DeclareDiscreteState(2)
                self.DeclarePerStepDiscreteUpdateEvent(self._on_step_reconcile_mode)
                self._stop_witness = self.MakeWitnessFunction(
                    "relative motion stops",
                    WitnessFunctionDirection.kPositiveThenNonPositive,
                    self._calc_slip_speed,
                    UnrestrictedUpdateEvent_[T](self._on_relative_stop),
                )
                self._break_positive_witness = self.MakeWitnessFunction(
                    "breakaway, positive holding torque",
                    WitnessFunctionDirection.kPositiveThenNonPositive,
                    self._calc_positive_margin,
                    UnrestrictedUpdateEvent_[T](self._on_breakaway),
                )
                self._break_negative_witness = self.MakeWitnessFunction(
                    "breakaway, negative holding torque",
                    WitnessFunctionDirection.kPositiveThenNonPositive,
                    self._calc_negative_margin,
                    UnrestrictedUpdateEvent_[T](self._on_breakaway),
                )

            # Outputs.
            # The whole continuous state (physical states, then the energy
            # counters when accounting): a C++ state port, cheap to read.
            self._state_port = self.DeclareStateOutputPort("state", self._state_index)
            self._joint_state_port = self.DeclareVectorOutputPort(
                "joint_state", BasicVector_[T](JointState.size), self._calc_joint_state
            )
            self._arm_motor_error_port = self.DeclareVectorOutputPort(
                "arm_motor_error",
                BasicVector_[T](ArmMotorError.size),
                self._calc_arm_motor_error,
            )
            # These two branch on the stick/slip mode, which Drake's symbolic
            # feedthrough analysis cannot evaluate: declare what they read.
            reads_all = {
                self.all_state_ticket(),
                self.all_input_ports_ticket(),
            }
            self._damper_torque_port = self.DeclareVectorOutputPort(
                "damper_torque",
                BasicVector_[T](1),
                self._calc_damper_torque,
                prerequisites_of_calc=reads_all,
            )
            self._power_port = self.DeclareVectorOutputPort(
                "power",
                BasicVector_[T](PowerFlows.size),
                self._calc_power,
                prerequisites_of_calc=reads_all,
            )
            self._stored_energy_port = self.DeclareVectorOutputPort(
                "stored_energy",
                BasicVector_[T](StoredEnergy.size),
                self._calc_stored_energy,
            )
            self._energy_port = None
            if energy_accounting:
                self._energy_port = self.DeclareVectorOutputPort(
                    "energy", BasicVector_[T](PowerFlows.size), self._calc_energy
                )
            self._mode_port = None
            if self._mode_index is not None:
                self._mode_port = self.DeclareStateOutputPort("damper_mode", self._mode_index)

        def _construct_copy(self, other, converter=None) -> None:
            Impl._construct(
                self,
                other.damper,
                other.Jl,
                other.k,
                other.Jm,
                other.bm,
                other.energy_accounting,
                other.energy_unit,
                converter=converter,
            )

        # ---- port accessors (callers never index ports by number) ----
        def get_damper_command_input_port(self):
            return self._damper_command_port

        def get_external_torque_input_port(self):
            return self._external_torque_port

        def get_motor_motion_input_port(self):
            if self._motor_motion_port is None:
                raise RuntimeError("the two-inertia plant has no motor_motion input")
            return self._motor_motion_port

        def get_motor_torque_input_port(self):
            if self._motor_torque_port is None:
                raise RuntimeError("the prescribed-motion plant has no motor_torque input")
            return self._motor_torque_port

        def get_state_output_port(self):
            return self._state_port

        def get_joint_state_output_port(self):
            return self._joint_state_port

        def get_arm_motor_error_output_port(self):
            return self._arm_motor_error_port

        def get_damper_torque_output_port(self):
            return self._damper_torque_port

        def get_power_output_port(self):
            return self._power_port

        def get_stored_energy_output_port(self):
            return self._stored_energy_port

        def get_energy_output_port(self):
            return self._energy_port

        def get_damper_mode_output_port(self):
            return self._mode_port

        # ---- context helpers ----
        def set_initial_state(self, context, e=0.0, wl=0.0, thm=0.0, wm=0.0) -> None:
            """Physical initial state (zero energy counters); stuck if at rest."""
            x = [e, wl] if self.prescribed else [e, wl, thm, wm]
            if self.energy_accounting:
                x = x + [0.0] * PowerFlows.size
            if self.num_damper_states:
                x = x + list(self.damper.initial_state())
            context.SetContinuousState(x)
            if self._mode_index is not None:
                context.SetDiscreteState(self._mode_index, [STICK, 0.0])
                context.SetDiscreteState(self._zeno_index, [-math.inf, 0.0])

        def set_slip_mode(self, context, direction: float = 1.0) -> None:
            """Put a stick/slip plant in slip in ``direction`` (+1 / -1), e.g. to
            linearize it there; nothing for a damper that cannot stick."""
            if self._mode_index is not None:
                context.SetDiscreteState(self._mode_index, [SLIP, direction])

        def is_stuck(self, context) -> bool:
            if self._mode_index is None:
                return False
            mode = context.get_discrete_state(self._mode_index)
            return to_float(mode.GetAtIndex(0)) == STICK

        def _direction(self, context) -> float:
            """The slip direction (a plant with a mode: only its witness and
            per-step check read it)."""
            return to_float(context.get_discrete_state(self._mode_index).GetAtIndex(1))

        def _x(self, context):
            # Not the state output port's Eval: its cache entry was seen stale
            # at event times inside DoCalcTimeDerivatives (Drake 1.51.1).
            return context.get_continuous_state_vector().CopyToVector()

        def _command(self, context):
            """The raw damper command; every law clips it to its range."""
            command = self._damper_command_port.Eval(context).item(0)
            if isinstance(command, float) and command != command:  # NaN
                raise DamperCommandError(_nan_command_message(context.get_time()))
            return command

        def _motor(self, context, x=None):
            """(thm, wm, am or None, tau_motor or None) from state or input."""
            if self.prescribed:
                thm, wm, am = self._motor_motion_port.Eval(context)
                return thm, wm, am, None
            if x is None:
                x = self._x(context)
            return x[2], x[3], None, self._motor_torque_port.Eval(context)[0]

        def _evaluate(self, context, stuck: bool | None = None):
            """Everything the dynamics and outputs need, read once.

            Returns ``(x, wm, tau_m, tau_ext, edot, tau_d, dwl, dwm)`` in the
            given mode (default: the context's); ``dwm`` is None when prescribed.
            This is the hot path of every simulation: keep it lean.
            """
            # Python scalars (tolist / item), not numpy ones: arithmetic on
            # numpy scalars is ~10x slower, and this runs per derivative.
            # Each port read is a pybind call of ~2 us: read each once.
            x = context.get_continuous_state_vector().CopyToVector().tolist()
            e = x[0]
            if self.prescribed:
                _, wm, am = self._motor_motion_port.Eval(context).tolist()
                tau_m = None
            else:
                wm, am = x[3], None
                tau_m = self._motor_torque_port.Eval(context).item(0)
            tau_ext = self._external_torque_port.Eval(context).item(0)
            command = self._damper_command_port.Eval(context).item(0)
            if type(command) is float and command != command:
                self._command(context)  # raises the NaN error
            guard_hold = False
            if self._mode_index is None:
                # no mode: slipping, unless the stuck motion is asked for
                # (holding_torque: what would keep edot = 0)
                stuck, direction = stuck is True, 0.0
            else:
                mode = context.get_discrete_state(self._mode_index)
                flag, direction = mode.GetAtIndex(0), mode.GetAtIndex(1)
                if stuck is None and isinstance(flag, Expression) and not is_constant(flag):
                    # A fully symbolic context (Drake's feedthrough analysis,
                    # ToSymbolic): both modes, selected by the mode variable.
                    return self._evaluate_symbolic_mode(context, flag)
                guard_hold = stuck is None
                if stuck is None:
                    stuck = to_float(flag) == STICK
                if not isinstance(direction, Expression):
                    direction = to_float(direction)
            spring = self.k * e
            if stuck:
                if self.prescribed:
                    a = am
                else:
                    a = (tau_m - self.bm * wm + tau_ext) / (self.Jl + self.Jm)
                tau_d = tau_ext - spring - self.Jl * a
                dwm = None if self.prescribed else a
                hold = to_float(tau_d) if guard_hold else 0.0
                if not guard_hold or abs(hold) <= to_float(self.damper.static_limit(command)):
                    return x, wm, tau_m, tau_ext, 0.0 * e, tau_d, a, dwm
                # Stuck, but the damper cannot hold: an input jumped at an
                # instant whose discrete updates ran before it changed (a
                # source that updates with a *discrete* event), so neither the
                # per-step check nor a breakaway witness saw it. Slip in the
                # holding torque's direction now; the per-step check makes the
                # mode agree at the next step.
                direction = _sign(hold)
            edot, tau_d, dwl, dwm = self._slip(x, wm, tau_m, tau_ext, command, direction)
            return x, wm, tau_m, tau_ext, edot, tau_d, dwl, dwm

        def _slip(self, x, wm, tau_m, tau_ext, command, direction):
            """``(edot, tau_d, dwl, dwm)`` while slipping (or for a law that
            cannot stick) from values; ``dwm`` is None when prescribed."""
            edot = x[1] - wm
            if self.num_damper_states:
                tau_d = self.damper.hysteretic_torque(edot, command, x[self._damper_state_offset :])
            else:
                tau_d = self.damper.slip_torque(edot, command, direction)
            spring = self.k * x[0]
            dwl = (tau_ext - spring - tau_d) / self.Jl
            dwm = None
            if not self.prescribed:
                dwm = (tau_m - self.bm * wm + spring + tau_d) / self.Jm
            return edot, tau_d, dwl, dwm

        def _evaluate_symbolic_mode(self, context, flag):
            """:meth:`_evaluate` with a symbolic mode: ``if_then_else`` per result."""
            stuck = self._evaluate(context, stuck=True)
            slipping = self._evaluate(context, stuck=False)
            is_stuck = flag == STICK
            blended = list(slipping)
            for i in (4, 5, 6, 7):  # edot, tau_d, dwl, dwm
                if slipping[i] is not None:
                    blended[i] = if_then_else(
                        is_stuck, Expression(0.0) + stuck[i], Expression(0.0) + slipping[i]
                    )
            return tuple(blended)

        def holding_torque(self, context, wm=None):
            """Damper torque that would keep ``edot = 0`` right now.

            ``wm`` overrides the motor velocity of the two-inertia form (the
            common velocity after projecting onto ``edot = 0``); the
            prescribed form's holding torque does not depend on velocities.
            """
            if wm is None:
                return self._evaluate(context, stuck=True)[5]
            tau_ext = self._external_torque_port.Eval(context)[0]
            tau_m = self._motor_torque_port.Eval(context)[0]
            a = (tau_m - self.bm * wm + tau_ext) / (self.Jl + self.Jm)
            return tau_ext - self.k * self._x(context)[0] - self.Jl * a

        # ---- dynamics ----
        def DoCalcTimeDerivatives(self, context, derivatives) -> None:
            x, wm, tau_m, tau_ext, edot, tau_d, dwl, dwm = self._evaluate(context)
            xdot = [edot, dwl] if self.prescribed else [edot, dwl, wm, dwm]
            if self.energy_accounting:
                # The counters are in units of energy_unit: Drake's error
                # control is absolute per state, and counters in J that gain
                # kJ within microseconds (a stiff damper meeting a jump of the
                # motor velocity) would force micro-steps for a 1e-6 J target.
                motor, damper, external, friction = self._power_flows(
                    x, wm, tau_m, tau_ext, edot, tau_d
                )
                unit = self.energy_unit
                xdot += (motor / unit, damper / unit, external / unit, friction / unit)
            if self.num_damper_states:
                xdot.extend(
                    self.damper.state_derivatives(
                        edot, self._command(context), x[self._damper_state_offset :]
                    )
                )
            derivatives.SetFromVector(xdot)

        def _power_flows(self, x, wm, tau_m, tau_ext, edot, tau_d):
            """(motor, damper, external, friction) power, W."""
            if self.prescribed:
                motor = -(self.k * x[0] + tau_d) * wm
                friction = 0.0 * wm
            else:
                motor = tau_m * wm
                friction = self.bm * wm * wm
            return motor, tau_d * edot, tau_ext * x[1], friction

        # ---- outputs ----
        def _calc_joint_state(self, context, output) -> None:
            x = self._x(context)
            thm, wm, _, _ = self._motor(context)
            output.SetFromVector([thm + x[0], x[1], thm, wm])

        def _calc_arm_motor_error(self, context, output) -> None:
            # Read by every crossing witness at every step: Python scalars.
            x = context.get_continuous_state_vector().CopyToVector().tolist()
            wm = self._motor_motion_port.Eval(context).item(1) if self.prescribed else x[3]
            output.SetFromVector([x[0], x[1] - wm])

        def _calc_damper_torque(self, context, output) -> None:
            output.SetAtIndex(0, self._evaluate(context)[5])

        def _calc_power(self, context, output) -> None:
            x, wm, tau_m, tau_ext, edot, tau_d, _, _ = self._evaluate(context)
            output.SetFromVector(self._power_flows(x, wm, tau_m, tau_ext, edot, tau_d))

        def _calc_stored_energy(self, context, output) -> None:
            x = self._x(context)
            _, wm, _, _ = self._motor(context)
            output.SetFromVector(self._stored(x, wm))

        def _stored(self, x, wm) -> list:
            """(arm kinetic, motor kinetic, spring) energy, J."""
            wl = x[1]
            motor_kinetic = 0.0 * wm if self.prescribed else 0.5 * self.Jm * wm * wm
            return [0.5 * self.Jl * wl * wl, motor_kinetic, 0.5 * self.k * x[0] * x[0]]

        def _calc_energy(self, context, output) -> None:
            """The energy counters in J."""
            n = self.num_physical_states
            counters = self._x(context)[n : n + PowerFlows.size]
            output.SetFromVector([c * self.energy_unit for c in counters])

        # ---- stick/slip ----
        def DoGetWitnessFunctions(self, context):
            if self._mode_index is None:
                return []
            # Drake re-determines the active witnesses only after unrestricted
            # updates, so this list may depend on the mode but not on inputs.
            if self.is_stuck(context):
                return [self._break_positive_witness, self._break_negative_witness]
            return [self._stop_witness]

        def _calc_slip_speed(self, context):
            """``edot * direction``; a positive constant while the damper has
            neither a yield nor a static torque (field off, caliper open):
            then a stop changes nothing, and locating it would cost a dozen
            re-integrations. The per-step check keeps the direction current
            meanwhile, and a command that rises again from exactly zero does
            so at an event or from a step's start, where that check has run."""
            command = self._command(context)
            if (
                to_float(self.damper.yield_torque(command)) == 0.0
                and to_float(self.damper.static_limit(command)) == 0.0
            ):
                return 1.0
            x = self._x(context)
            _, wm, _, _ = self._motor(context)
            return (x[1] - wm) * self._direction(context)

        def _static_limit(self, context):
            return self.damper.static_limit(self._command(context))

        def _calc_positive_margin(self, context):
            return self._static_limit(context) - self.holding_torque(context)

        def _calc_negative_margin(self, context):
            return self._static_limit(context) + self.holding_torque(context)

        def _can_hold(self, context, wm=None) -> tuple[bool, float]:
            """(static limit holds the load, sign of the holding torque)."""
            limit = to_float(self._static_limit(context))
            hold = to_float(self.holding_torque(context, wm))
            return (limit > 0.0 and abs(hold) <= limit), _sign(hold)

        def _switch(self, context, state, mode: float, direction: float):
            """Write a new mode, count fast switching, stop a Zeno run."""
            t = context.get_time()
            last, burst = (
                to_float(v) for v in context.get_discrete_state(self._zeno_index).CopyToVector()
            )
            burst = burst + 1.0 if t - last < ZENO_INTERVAL else 0.0
            state.get_mutable_discrete_state(self._mode_index).SetFromVector([mode, direction])
            state.get_mutable_discrete_state(self._zeno_index).SetFromVector([t, burst])
            if burst >= ZENO_MAX_BURST:
                return EventStatus.ReachedTermination(
                    self,
                    f"Zeno: {ZENO_MAX_BURST} stick/slip switches within "
                    f"{ZENO_INTERVAL:g} s of each other at t = {t:.9f} s",
                )
            return EventStatus.Succeeded()

        def _on_relative_stop(self, context, event, state):
            """Slip reached edot = 0: stick if the damper can hold, else reverse."""
            x = self._x(context)
            _, wm, _, _ = self._motor(context)
            edot = to_float(x[1] - wm)
            if abs(edot) > STOP_SPEED_TOLERANCE:
                # Not a stop: the yield torque rose from zero inside a step in
                # which edot had changed sign (see _calc_slip_speed). Only
                # the direction was stale.
                return self._switch(context, state, SLIP, _sign(edot))
            xs = x.copy()
            if self.prescribed:
                xs[1] = wm
                holds, direction = self._can_hold(context)
            else:
                common = (self.Jl * x[1] + self.Jm * x[3]) / (self.Jl + self.Jm)
                xs[1], xs[3] = common, common
                holds, direction = self._can_hold(context, common)
            if holds:
                state.get_mutable_continuous_state().SetFromVector(xs)
                return self._switch(context, state, STICK, 0.0)
            stuck_slip = self._neither_stick_nor_slip(context, direction)
            if stuck_slip is not None:
                return stuck_slip
            return self._switch(context, state, SLIP, direction)

        def _neither_stick_nor_slip(self, context, direction: float):
            """A termination status if slipping in ``direction`` cannot start.

            Slip accelerates ``edot`` in ``direction`` only if the holding
            torque exceeds the sliding torque; a law whose static limit lies
            below its sliding torque leaves a gap where the damper can
            neither stick nor slip and would chatter forever (docs/model.md
            §3.2): stop the run there with a clear message.
            """
            sliding = to_float(self.damper.yield_torque(self._command(context)))
            limit = to_float(self._static_limit(context))
            hold = to_float(self.holding_torque(context))
            if limit >= sliding or direction * hold > sliding:
                return None
            return EventStatus.ReachedTermination(
                self,
                f"Zeno: the damper can neither stick nor slip at t = "
                f"{context.get_time():.9f} s: holding torque {abs(hold):.6g} N·m "
                f"exceeds the static limit {limit:.6g} N·m but not the sliding "
                f"torque {sliding:.6g} N·m ({type(self.damper).__name__}'s static "
                "limit must not be below its sliding torque)",
            )

        def _on_breakaway(self, context, event, state):
            """Holding torque reached the static limit: slip in its direction."""
            holds, direction = self._can_hold(context)
            if holds:  # isolated just before the limit; the margin is ~0
                direction = _sign(to_float(self.holding_torque(context)))
            stuck_slip = self._neither_stick_nor_slip(context, direction)
            if stuck_slip is not None:
                return stuck_slip
            return self._switch(context, state, SLIP, direction)

        def _switched_now(self, context) -> bool:
            """True if a witness event switched the mode at this instant."""
            last = to_float(context.get_discrete_state(self._zeno_index).GetAtIndex(0))
            return last == to_float(context.get_time())

        def _on_step_reconcile_mode(self, context, discrete_state):
            """Make the mode consistent with inputs that jumped at this instant."""
            x = self._x(context)
            _, wm, _, _ = self._motor(context)
            edot = to_float(x[1] - wm)
            stuck = self.is_stuck(context)
            direction = self._direction(context)
            if stuck:
                holds, hold_sign = self._can_hold(context)
                if abs(edot) > STICK_SPEED_TOLERANCE:  # the motor jumped
                    new = (SLIP, _sign(edot))
                elif not holds:  # the command dropped
                    new = (SLIP, hold_sign)
                else:
                    return EventStatus.DidNothing()
            elif edot == 0.0:
                holds, hold_sign = self._can_hold(context)
                new = (STICK, 0.0) if holds else (SLIP, hold_sign)
            elif edot * direction <= 0.0 and (
                abs(edot) > STOP_SPEED_TOLERANCE or not self._switched_now(context)
            ):  # a velocity jump reversed the slip, or the direction went
                # stale while the stop witness idled. Kept: a direction that
                # a breakaway set at this very instant (the step that ends
                # there leaves |edot| ~ 1e-9 of either sign).
                new = (SLIP, _sign(edot))
            else:
                return EventStatus.DidNothing()
            if new == (STICK if stuck else SLIP, direction):
                return EventStatus.DidNothing()
            if new[0] == SLIP and abs(edot) <= STICK_SPEED_TOLERANCE:
                stuck_slip = self._neither_stick_nor_slip(context, new[1])
                if stuck_slip is not None:
                    return stuck_slip
            discrete_state.get_mutable_vector(self._mode_index).SetFromVector(list(new))
            return EventStatus.Succeeded()

    return Impl


SeaPlant = SeaPlant_[None]


def _nan_command_message(t: float) -> str:
    return f"damper_command is NaN at t = {t:.6f} s: the strategy produced no number"


@TemplateSystem.define("DamperCommandCheck_", scope=sys.modules[__name__])
def DamperCommandCheck_(T):  # noqa: N802 (Drake template naming)
    class Impl(LeafSystem_[T]):
        """Passes the damper command on; a NaN raises :class:`DamperCommandError`.

        In front of :class:`CompiledSeaPlant`, whose C++ equations would carry
        a NaN into the state without a word. The output depends on the input
        alone, so Drake recomputes it when the command changes (a strategy's
        discrete state), not at every derivative evaluation.
        """

        def _construct(self, converter=None) -> None:
            LeafSystem_[T].__init__(self, converter=converter)
            self._input = self.DeclareVectorInputPort("damper_command", BasicVector_[T](1))
            self.DeclareVectorOutputPort(
                "damper_command",
                BasicVector_[T](1),
                self._calc_command,
                prerequisites_of_calc={self.input_port_ticket(self._input.get_index())},
            )

        def _construct_copy(self, other, converter=None) -> None:
            Impl._construct(self, converter=converter)

        def _calc_command(self, context, output) -> None:
            command = self._input.Eval(context)
            value = command.item(0)
            if type(value) is float and value != value:
                raise DamperCommandError(_nan_command_message(context.get_time()))
            output.SetFromVector(command)

    return Impl


DamperCommandCheck = DamperCommandCheck_[None]


@TemplateSystem.define("SeaPlantOutputs_", scope=sys.modules[__name__])
def SeaPlantOutputs_(T):  # noqa: N802 (Drake template naming)
    class Impl(LeafSystem_[T]):
        """Damper torque, power and stored energy of ``SeaPlant_[T](*plant_args)``
        (a law that cannot stick): the outputs of :class:`CompiledSeaPlant`
        that are not affine. The Python plant's own functions, evaluated only
        where something reads them, never inside a derivative. Inputs: the
        state, then each plant input that some output reads, under its own
        name; each output depends on the state and the inputs it reads alone
        (Drake's feedthrough is exact without a symbolic analysis), and no
        multiplexer sits in front (one system fewer to notify at every
        integrator stage)."""

        def _construct(self, plant_args: tuple, outputs: tuple, converter=None) -> None:
            """``outputs``: ``(name, names of the plant inputs it reads)`` pairs."""
            LeafSystem_[T].__init__(self, converter=converter)
            self._args, self._outputs = plant_args, outputs
            model = SeaPlant_[T](*plant_args)
            self._model = model
            n = model.num_continuous_states()
            self._state_port = self.DeclareVectorInputPort("state", BasicVector_[T](n))
            self._ports = {}
            for i in range(model.num_input_ports()):
                name = model.get_input_port(i).get_name()
                if any(name in reads for _, reads in outputs):
                    self._ports[name] = self.DeclareVectorInputPort(
                        name, BasicVector_[T](model.get_input_port(i).size())
                    )
            calcs = {
                "damper_torque": self._calc_damper_torque,
                "power": self._calc_power,
                "stored_energy": self._calc_stored_energy,
            }
            for name, reads in outputs:
                ports = [self._state_port] + [self._ports[r] for r in reads]
                self.DeclareVectorOutputPort(
                    name,
                    BasicVector_[T](model.GetOutputPort(name).size()),
                    lambda context, output, calc=calcs[name], reads=reads: calc(
                        self._read(context, reads), output
                    ),
                    prerequisites_of_calc={self.input_port_ticket(p.get_index()) for p in ports},
                )

        def _construct_copy(self, other, converter=None) -> None:
            Impl._construct(self, other._args, other._outputs, converter=converter)

        def _read(self, context, reads: tuple):
            """(x, wm, tau_m, tau_ext, edot, tau_d) in slip; an input the
            output does not read is 0 (it does not enter)."""
            model = self._model
            x = self._state_port.Eval(context).tolist()

            def part(name, index=0):
                return self._ports[name].Eval(context).tolist()[index] if name in reads else 0.0

            command, tau_ext = part("damper_command"), part("external_torque")
            if model.prescribed:
                wm, tau_m = part("motor_motion", 1), None
            else:
                wm, tau_m = x[3], part("motor_torque")
            edot, tau_d, _, _ = model._slip(x, wm, tau_m, tau_ext, command, 0.0)
            return x, wm, tau_m, tau_ext, edot, tau_d

        def _calc_damper_torque(self, values, output) -> None:
            output.SetAtIndex(0, values[5])

        def _calc_power(self, values, output) -> None:
            output.SetFromVector(self._model._power_flows(*values))

        def _calc_stored_energy(self, values, output) -> None:
            output.SetFromVector(self._model._stored(values[0], values[1]))

    return Impl


_restore_template_scope()


def _with_realized_command(damper: DamperLaw) -> DamperLaw:
    """A copy of ``damper`` whose ``clip_command`` passes the command through.

    :class:`CompiledSeaPlant` clips the command upstream (a C++
    ``Saturation`` to the law's range): the equations it derives then have
    no min/max, whose symbolic derivative is NaN where the command sits on a
    limit (as a passive or bang-bang command always does), which
    AutoDiffXd (``Linearize``) would meet.
    """
    cls = type(damper)
    realized = type(f"Realized{cls.__name__}", (cls,), {"clip_command": _identity_command})
    proxy = copy.copy(damper)
    object.__setattr__(proxy, "__class__", realized)  # frozen dataclasses too
    return proxy


def _identity_command(self, command):
    return command


def _variable_ids(values) -> set[int]:
    """The ids of every symbolic variable in ``values`` (Expressions)."""
    found: set[int] = set()
    for value in values:
        found.update(v.get_id() for v in value.GetVariables())
    return found


def _derive(args: tuple):
    """``(x, inputs, dynamics, dynamics_reads, plan, model)`` of
    ``SeaPlant_[Expression](*args)`` (see :class:`CompiledSeaPlant`); the
    last few distinct arguments' derivations are kept (a sweep over a few
    plants builds each once; a sweep over many keeps memory flat)."""
    try:
        hash(args)
    except TypeError:  # an unhashable law (a plugin's): derive every time
        return _derive_now(args)
    return _derive_cached(args)


@functools.lru_cache(maxsize=16)
def _derive_cached(args: tuple):
    return _derive_now(args)


def _derive_now(args: tuple):
    damper = args[0]
    model = SeaPlant_[Expression](_with_realized_command(damper), *args[1:])
    context = model.CreateDefaultContext()
    x = MakeVectorVariable(model.num_continuous_states(), "x")
    context.SetContinuousState([Expression(v) for v in x])
    inputs = []  # (name, variables), in the plant's order
    for i in range(model.num_input_ports()):
        port = model.get_input_port(i)
        u = MakeVectorVariable(port.size(), port.get_name())
        port.FixValue(context, [Expression(v) for v in u])
        inputs.append((port.get_name(), u))
    dynamics = model.EvalTimeDerivatives(context).CopyToVector()
    if not all(f.is_polynomial() for f in dynamics):
        # abs, min, max, pow of a state: a symbolic Jacobian NaN at a kink
        raise ValueError(f"{type(damper).__name__}'s equations are not polynomial")

    def reads_of(values) -> list:
        used = _variable_ids(values)
        return [(n, u) for n, u in inputs if any(v.get_id() in used for v in u)]

    # Each output: the state itself (None), a gain of what it reads, or the
    # Python plant's own function (the names of the inputs it reads).
    plan = []
    for i in range(model.num_output_ports()):
        name = model.get_output_port(i).get_name()
        if name == "state":
            plan.append((name, None))
            continue
        values = model.get_output_port(i).Eval(context)
        reads = reads_of(values)
        try:
            gain, offset = DecomposeAffineExpressions(
                values, np.concatenate([x] + [u for _, u in reads])
            )
            affine = not np.any(offset != 0.0)
        except RuntimeError:  # a product, a min or max: not affine
            affine = False
        names = tuple(n for n, _ in reads)
        plan.append((name, ("gain", gain, names) if affine else ("python", names)))
    return x, inputs, dynamics, reads_of(dynamics), tuple(plan), model


class CompiledSeaPlant(Diagram):
    """:class:`SeaPlant`'s equations carried by Drake's C++ systems.

    For a damper law that cannot stick the plant has no mode and no
    witnesses: a smooth ODE in its state and inputs. Its derivative is
    derived once, symbolically, from ``SeaPlant_[Expression]`` (the same
    code: no second copy of the physics) and evaluated in C++ by a
    ``SymbolicVectorSystem``: ~2 us a derivative instead of the Python
    plant's ~10 us, whose floor is six Python/C++ crossings (the call, the
    state, three inputs, the result). The outputs that are affine in the
    state and the inputs (state, joint state, arm-motor error, energy) are
    ``MatrixGain``s of what they read (so Drake's feedthrough is exact);
    the others are the Python plant's own output functions
    (:class:`SeaPlantOutputs_`), read once a step at most. Ports, port
    names, accessors and attributes are :class:`SeaPlant`'s; it converts to
    AutoDiffXd and Expression like any diagram of C++ and templated systems.
    """

    def __init__(
        self,
        damper: DamperLaw,
        Jl: float,
        k: float,
        Jm: float | None = None,
        bm: float = 0.0,
        energy_accounting: bool = False,
        energy_unit: float = 1.0,
    ) -> None:
        super().__init__()
        if damper.can_stick:
            raise ValueError(f"{type(damper).__name__} can stick: it needs SeaPlant's modes")
        args = (damper, Jl, k, Jm, bm, energy_accounting, energy_unit)
        x, inputs, dynamics, dynamics_reads, plan, model = _derive(args)
        self.damper = damper
        self.Jl, self.k, self.Jm, self.bm = model.Jl, model.k, model.Jm, model.bm
        self.prescribed = model.prescribed
        self.energy_accounting = energy_accounting
        self.energy_unit = model.energy_unit
        self.num_physical_states = model.num_physical_states
        self.num_damper_states = model.num_damper_states

        builder = DiagramBuilder()
        # An input is exported straight to the ports that read it (no
        # pass-through system: every system in here is one more to notify at
        # each state and time change, ~0.25 us an integrator stage each).
        # ``readers[name]``: the internal input ports fed by plant input
        # ``name``; wired in the plant's input order at the end.
        readers: dict[str, list] = {name: [] for name, _ in inputs}
        low, high = damper.command_range
        gate = builder.AddNamedSystem("damper_command_check", DamperCommandCheck())
        clip = builder.AddNamedSystem("realized_command", Saturation([low], [high]))
        builder.Connect(gate.get_output_port(0), clip.get_input_port())

        def feed(part: str, target) -> None:
            """``part`` (``"state"``, or a plant input's name) into ``target``."""
            if part == "state":
                builder.Connect(core.get_output_port(), target)
            elif part == "damper_command":
                builder.Connect(clip.get_output_port(), target)
            else:
                readers[part].append(target)

        muxes: dict[tuple, Any] = {}  # the parts' names -> the mux that joins them

        def mux_into(target, parts: list[str], sizes: list, name: str) -> None:
            """The concatenation of ``parts`` (of ``sizes``) into ``target``;
            a single part goes straight in, and readers of the same parts
            share one multiplexer (joint state and arm-motor error do)."""
            if len(parts) == 1:
                feed(parts[0], target)
                return
            key = tuple(parts)
            if key not in muxes:
                mux = builder.AddNamedSystem(name, Multiplexer(sizes))
                for i, part in enumerate(parts):
                    feed(part, mux.get_input_port(i))
                muxes[key] = mux
            builder.Connect(muxes[key].get_output_port(), target)

        size = {name: u.size for name, u in inputs}
        core = builder.AddNamedSystem(
            "dynamics",
            SymbolicVectorSystem(
                state=x,
                # every input enters the equations (the external torque always)
                input=np.concatenate([u for _, u in dynamics_reads]),
                dynamics=dynamics,
                output=x,
            ),
        )
        mux_into(
            core.get_input_port(),
            [n for n, _ in dynamics_reads],
            [size[n] for n, _ in dynamics_reads],
            "dynamics_inputs",
        )
        state = core.get_output_port()
        python = tuple(
            (name, how[1]) for name, how in plan if how is not None and how[0] == "python"
        )
        if python:
            rest = builder.AddNamedSystem("outputs", SeaPlantOutputs_[float](args, python))
            feed("state", rest.GetInputPort("state"))
            for name in dict.fromkeys(r for _, reads in python for r in reads):
                feed(name, rest.GetInputPort(name))
        for name, how in plan:  # exported in the plant's order
            if how is None:
                builder.ExportOutput(state, name)
            elif how[0] == "python":
                builder.ExportOutput(rest.GetOutputPort(name), name)
            else:
                _, gain, reads = how
                system = builder.AddNamedSystem(name, MatrixGain(gain))
                mux_into(
                    system.get_input_port(),
                    ["state", *reads],
                    [x.size] + [size[n] for n in reads],
                    f"{name}_inputs",
                )
                builder.ExportOutput(system.get_output_port(), name)
        for name, _ in inputs:  # exported in the plant's order
            if name == "damper_command":
                builder.ExportInput(gate.get_input_port(0), name)
            else:  # every other input enters the dynamics: read at least there
                first, *others = readers[name]
                builder.ExportInput(first, name)
                for target in others:
                    builder.ConnectInput(name, target)
        builder.BuildInto(self)

    # ---- SeaPlant's port accessors ----
    def get_damper_command_input_port(self):
        return self.GetInputPort("damper_command")

    def get_external_torque_input_port(self):
        return self.GetInputPort("external_torque")

    def get_motor_motion_input_port(self):
        if not self.prescribed:
            raise RuntimeError("the two-inertia plant has no motor_motion input")
        return self.GetInputPort("motor_motion")

    def get_motor_torque_input_port(self):
        if self.prescribed:
            raise RuntimeError("the prescribed-motion plant has no motor_torque input")
        return self.GetInputPort("motor_torque")

    def get_state_output_port(self):
        return self.GetOutputPort("state")

    def get_joint_state_output_port(self):
        return self.GetOutputPort("joint_state")

    def get_arm_motor_error_output_port(self):
        return self.GetOutputPort("arm_motor_error")

    def get_damper_torque_output_port(self):
        return self.GetOutputPort("damper_torque")

    def get_power_output_port(self):
        return self.GetOutputPort("power")

    def get_stored_energy_output_port(self):
        return self.GetOutputPort("stored_energy")

    def get_energy_output_port(self):
        return self.GetOutputPort("energy") if self.energy_accounting else None

    def get_damper_mode_output_port(self):
        return None

    # ---- SeaPlant's context helpers ----
    def set_initial_state(self, context, e=0.0, wl=0.0, thm=0.0, wm=0.0) -> None:
        """Physical initial state (zero energy counters)."""
        x = [e, wl] if self.prescribed else [e, wl, thm, wm]
        if self.energy_accounting:
            x = x + [0.0] * PowerFlows.size
        if self.num_damper_states:
            x = x + list(self.damper.initial_state())
        context.SetContinuousState(x)

    def set_slip_mode(self, context, direction: float = 1.0) -> None:
        """Nothing: a law that cannot stick has no mode."""

    def is_stuck(self, context) -> bool:
        return False


#: :func:`make_plant` compiles the plant of a law that cannot stick (True),
#: or builds the Python :class:`SeaPlant` for every law (False: the reference
#: that tests and ``benchmarks/ideal_vs_scipy.py`` compare the compiled one with)
COMPILE_SMOOTH_PLANTS = True


def make_plant(
    damper: DamperLaw,
    Jl: float,
    k: float,
    Jm: float | None = None,
    bm: float = 0.0,
    energy_accounting: bool = False,
    energy_unit: float = 1.0,
):
    """The plant to simulate: a :class:`CompiledSeaPlant` for a law that cannot
    stick and whose math is symbolic (every built-in one), else a :class:`SeaPlant`."""
    args = (damper, Jl, k, Jm, bm, energy_accounting, energy_unit)
    if COMPILE_SMOOTH_PLANTS and not damper.can_stick:
        try:
            return CompiledSeaPlant(*args)
        except (TypeError, ValueError, RuntimeError):
            pass  # a law whose math takes floats only (a plugin): the Python plant
    return SeaPlant(*args)
