"""An obstacle in the arm's way: a stiff unilateral spring-damper contact.

The obstacle sits at arm angle ``theta_o`` on the side the arm moves
towards (``side = +1`` for a positive move). With the penetration
``p = side * (thl - theta_o)`` and its rate ``dp = side * wl``::

    free    (p < 0):  F = 0
    contact (p >= 0): F = max(0, kc * p + bc * dp)      (pushes only)

and the arm feels ``tau_ext = -side * F`` (plus an optional torque pulse).
The mode is numeric discrete state switched by two witnesses, located
exactly: *the arm meets the obstacle* (``p`` rises through 0) and *the arm
leaves it* (``p`` falls through 0). The force jumps at contact by the damper
part ``bc * dp`` (the usual linear contact model); the ``max`` only clips
the pull the damper would make while the arm leaves faster than the
surface, continuously.

Two continuous states count the work the arm does on the obstacle:
``compression_work = integral of max(F*dp, 0)``, the energy delivered while
pressing into it, and ``net_work = integral of F*dp``, what the contact
damping dissipated (plus what is stored in the contact spring at the end).

:class:`CollisionReflex` releases the damper once an impact is detected:
``reflex_delay`` after the contact begins, the damper command drops to its
lowest value for the rest of the run (a safety stop).
"""

from __future__ import annotations

import math

from pydrake.systems.framework import (
    BasicVector,
    Context,
    EventStatus,
    LeafSystem,
    PublishEvent,
    State,
    UnrestrictedUpdateEvent,
    WitnessFunctionDirection,
)

from seacd_drake.systems.signals import MotorMotion

FREE, CONTACT = 0.0, 1.0
_NEVER = 1e12
#: penetration reported when there is no obstacle (never reached), rad
_FAR = -1e9

#: outputs of the ``contact`` port, recorded as these trace columns
CONTACT_COLUMNS = [
    "penetration",
    "penetration_rate",
    "contact_torque",
    "in_contact",
    "compression_work",
    "contact_net_work",
    "pulse_torque",
]


class ObstacleContact(LeafSystem):
    """Unilateral contact with an obstacle at ``obstacle_angle`` (see module doc).

    Inputs ``plant_state`` (``[e, wl, ...]``, a state port: no algebraic loop)
    and ``motor_motion``; outputs ``external_torque`` (on the arm) and
    ``contact`` (:data:`CONTACT_COLUMNS`).
    """

    def __init__(
        self,
        obstacle_angle: float | None,
        side: float,
        stiffness: float,
        damping: float,
        plant_state_size: int,
        pulse: tuple[float, float, float] | None = None,
    ) -> None:
        super().__init__()
        if not stiffness > 0:
            raise ValueError(f"contact_stiffness = {stiffness} is out of range: accepted > 0")
        if not damping >= 0:
            raise ValueError(f"contact_damping = {damping} is out of range: accepted >= 0")
        # no obstacle (a torque pulse alone): one the arm never reaches
        self._present = obstacle_angle is not None
        self._angle = float(obstacle_angle) if self._present else 0.0
        self._side = 1.0 if side >= 0 else -1.0
        self._kc, self._bc = float(stiffness), float(damping)
        self._state_port = self.DeclareVectorInputPort("plant_state", BasicVector(plant_state_size))
        self._motion_port = self.DeclareVectorInputPort(
            "motor_motion", BasicVector(MotorMotion.size)
        )
        self._mode_index = self.DeclareDiscreteState([FREE])
        self._pulse_index = self.DeclareDiscreteState([0.0])
        self.DeclareContinuousState(2)  # compression work, net work
        self.DeclareInitializationUnrestrictedUpdateEvent(self._on_initialize)
        self._meet = self.MakeWitnessFunction(
            "arm meets the obstacle",
            WitnessFunctionDirection.kNegativeThenNonNegative,
            self._calc_penetration,
            UnrestrictedUpdateEvent(self._on_meet),
        )
        self._leave = self.MakeWitnessFunction(
            "arm leaves the obstacle",
            WitnessFunctionDirection.kPositiveThenNonPositive,
            self._calc_penetration,
            UnrestrictedUpdateEvent(self._on_leave),
        )
        # Kinks inside the contact, where the integrator should stop so that
        # no step straddles them: deepest penetration (the compression work's
        # integrand max(F*dp, 0) kinks) and the push falling to zero (the max
        # in F). Publish events: nothing changes, the step just ends there.
        self._deepest = self.MakeWitnessFunction(
            "deepest penetration",
            WitnessFunctionDirection.kPositiveThenNonPositive,
            lambda c: self._penetration(c)[1],
            PublishEvent(self._on_kink),
        )
        self._push_ends = self.MakeWitnessFunction(
            "contact force reaches zero",
            WitnessFunctionDirection.kPositiveThenNonPositive,
            self._calc_push,
            PublishEvent(self._on_kink),
        )
        if pulse is not None:
            start, duration, torque = pulse
            self._pulse_torque = float(torque)
            self.DeclarePeriodicUnrestrictedUpdateEvent(
                _NEVER, start, lambda c, s: self._set_pulse(s, self._pulse_torque)
            )
            self.DeclarePeriodicUnrestrictedUpdateEvent(
                _NEVER, start + duration, lambda c, s: self._set_pulse(s, 0.0)
            )
        self._torque_port = self.DeclareVectorOutputPort(
            "external_torque", BasicVector(1), self._calc_external_torque
        )
        self._contact_port = self.DeclareVectorOutputPort(
            "contact", BasicVector(len(CONTACT_COLUMNS)), self._calc_contact
        )

    # ---- ports ----
    def get_plant_state_input_port(self):
        return self._state_port

    def get_motor_motion_input_port(self):
        return self._motion_port

    def get_external_torque_output_port(self):
        return self._torque_port

    def get_contact_output_port(self):
        return self._contact_port

    # ---- contact law ----
    def _penetration(self, context: Context) -> tuple[float, float]:
        x = self._state_port.Eval(context)
        if not self._present:
            return _FAR, self._side * x[1]
        thm = self._motion_port.Eval(context)[0]
        return self._side * (thm + x[0] - self._angle), self._side * x[1]

    def _calc_penetration(self, context: Context) -> float:
        return self._penetration(context)[0]

    def in_contact(self, context: Context) -> bool:
        return context.get_discrete_state(self._mode_index).GetAtIndex(0) == CONTACT

    def _force(self, context: Context) -> tuple[float, float, float]:
        """(penetration, rate, pushing force) in the current mode."""
        p, dp = self._penetration(context)
        if not self.in_contact(context):
            return p, dp, 0.0
        return p, dp, max(0.0, self._kc * p + self._bc * dp)

    def _calc_push(self, context: Context) -> float:
        p, dp = self._penetration(context)
        return self._kc * p + self._bc * dp

    def _on_kink(self, context: Context, event) -> None:
        """Nothing to do: the witness only ends the step at the kink."""

    def _pulse(self, context: Context) -> float:
        return context.get_discrete_state(self._pulse_index).GetAtIndex(0)

    def DoCalcTimeDerivatives(self, context: Context, derivatives) -> None:
        _, dp, force = self._force(context)
        power = force * dp
        derivatives.get_mutable_vector().SetFromVector([max(power, 0.0), power])

    def _calc_external_torque(self, context: Context, output) -> None:
        output.SetAtIndex(0, -self._side * self._force(context)[2] + self._pulse(context))

    def _calc_contact(self, context: Context, output) -> None:
        p, dp, force = self._force(context)
        work = context.get_continuous_state_vector().CopyToVector()
        output.SetFromVector(
            [
                p,
                dp,
                force,
                1.0 if self.in_contact(context) else 0.0,
                work[0],
                work[1],
                self._pulse(context),
            ]
        )

    # ---- modes ----
    def DoGetWitnessFunctions(self, context: Context):
        if not self._present:
            return []
        if self.in_contact(context):
            return [self._leave, self._deepest, self._push_ends]
        return [self._meet]

    def _set_mode(self, state: State, mode: float) -> None:
        state.get_mutable_discrete_state(self._mode_index).SetAtIndex(0, mode)

    def _on_initialize(self, context: Context, state: State) -> None:
        touching = self._present and self._calc_penetration(context) >= 0
        self._set_mode(state, CONTACT if touching else FREE)

    def _on_meet(self, context: Context, event, state: State):
        self._set_mode(state, CONTACT)
        return EventStatus.Succeeded()

    def _on_leave(self, context: Context, event, state: State):
        self._set_mode(state, FREE)
        return EventStatus.Succeeded()

    def _set_pulse(self, state: State, torque: float) -> None:
        state.get_mutable_discrete_state(self._pulse_index).SetAtIndex(0, torque)


class CollisionReflex(LeafSystem):
    """Passes ``damper_command`` through until an impact is detected, then
    holds ``command_low`` for the rest of the run.

    Detection: a witness on the obstacle's ``contact`` output (the
    penetration rising through 0, the same instant the contact begins, as an
    ideal contact sensor would see it), then ``delay`` seconds of latency
    (sensing, filtering, a control period) before the release, located by a
    witness on time. Both are unrestricted updates, like every command change.
    """

    def __init__(self, command_low: float, delay: float) -> None:
        super().__init__()
        if not (math.isfinite(delay) and delay >= 0):
            raise ValueError(f"reflex_delay = {delay} is out of range: accepted >= 0 s")
        self._low, self._delay = float(command_low), float(delay)
        self._command_port = self.DeclareVectorInputPort("damper_command", BasicVector(1))
        self._contact_port = self.DeclareVectorInputPort(
            "contact", BasicVector(len(CONTACT_COLUMNS))
        )
        # [release time (inf: no impact yet), released flag]
        self._release_index = self.DeclareDiscreteState([math.inf, 0.0])
        self._impact = self.MakeWitnessFunction(
            "impact detected",
            WitnessFunctionDirection.kNegativeThenNonNegative,
            lambda c: self._contact_port.Eval(c)[0],
            UnrestrictedUpdateEvent(self._on_impact),
        )
        self._release = self.MakeWitnessFunction(
            "reflex releases the damper",
            WitnessFunctionDirection.kPositiveThenNonPositive,
            lambda c: self._release_time(c) - c.get_time(),
            UnrestrictedUpdateEvent(self._on_release),
        )
        self._output_port = self.DeclareVectorOutputPort(
            "damper_command", BasicVector(1), self._calc_command
        )

    def get_damper_command_input_port(self):
        return self._command_port

    def get_contact_input_port(self):
        return self._contact_port

    def get_damper_command_output_port(self):
        return self._output_port

    def _release_time(self, context: Context) -> float:
        return context.get_discrete_state(self._release_index).GetAtIndex(0)

    def _released(self, context: Context) -> bool:
        return context.get_discrete_state(self._release_index).GetAtIndex(1) > 0.5

    def DoGetWitnessFunctions(self, context: Context):
        if self._released(context):
            return []
        if math.isfinite(self._release_time(context)):
            return [self._release]
        return [self._impact]

    def _on_impact(self, context: Context, event, state: State) -> None:
        t = context.get_time()
        released = 1.0 if self._delay == 0.0 else 0.0
        state.get_mutable_discrete_state(self._release_index).SetFromVector(
            [t + self._delay, released]
        )

    def _on_release(self, context: Context, event, state: State) -> None:
        state.get_mutable_discrete_state(self._release_index).SetAtIndex(1, 1.0)

    def _calc_command(self, context: Context, output) -> None:
        if self._released(context):
            output.SetAtIndex(0, self._low)
        else:
            output.SetAtIndex(0, self._command_port.Eval(context)[0])
