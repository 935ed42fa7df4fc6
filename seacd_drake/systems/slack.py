"""`SlackCoupling`: the test bed's free play between gearbox output and shaft.

A worn plastic part leaves about 2° of free play between the gearbox output
(angle ``theta_g``) and the shaft that carries the springs and the rotor
(``theta_s``). With the relative angle ``delta = theta_g - theta_s`` and the
half gap ``h``, the coupling transmits nothing while ``|delta| < h`` and
pushes through a compliant contact once a flank is reached:

    p = |delta| - h  (penetration, > 0 in contact),   s = sign(delta)
    tau = s * max(0, k_c * p * (1 + alpha * s * (omega_g - omega_s)))

The contact is Hunt-Crossley: the stiffness of the plastic flank with a
dissipation proportional to the penetration, so the torque is *continuous*
at touch-down and lift-off (no impulse), it never pulls (``max(0, .)``), and
the coefficient of restitution falls with impact speed, as it does for
polymer contacts.

Why compliant, not a rigid contact mode: the two sides are different Drake
systems (the gearmotor and the plant). A rigid contact would lock their
velocities, which needs an impact map that writes *both* systems' states
(an event may only change its own system's state) and a holding force that
is an algebraic function of both systems' dynamics (an algebraic loop).
The compliant contact keeps each side's state its own; its cost is a stiff
mode (``sqrt(k_c / J)``, tens of hertz) that the integrator must resolve.

Touch-down and lift-off are not located by default: the torque is
continuous there, only its slope jumps, so a step across the kink loses one
order of local accuracy for that step, nothing more. With the PID's duty
jitter the gearbox output touches a flank tens of times per second, and
isolating each touch (a bisection of the step) costs more than the rest of
the run. ``locate_contacts=True`` adds witnesses at ``delta = +-h`` that end
a step exactly at each kink, for studies of the contact itself.

Inputs ``drive_state`` ``[theta_g, omega_g]`` and ``driven_state``
``[theta_s, omega_s]``; output ``torque`` (N·m, on the shaft; the gearbox
output feels its reaction). The output depends on the inputs only, which
are state outputs upstream: no algebraic loop.
"""

from __future__ import annotations

import math

from pydrake.symbolic import Variable, if_then_else
from pydrake.symbolic import max as symbolic_max
from pydrake.systems.framework import (
    BasicVector,
    Context,
    Diagram,
    DiagramBuilder,
    LeafSystem,
    PublishEvent,
    WitnessFunctionDirection,
)
from pydrake.systems.primitives import Multiplexer, SymbolicVectorSystem


class SlackCoupling(LeafSystem):
    """Dead-zone coupling with a compliant Hunt-Crossley contact (module doc)."""

    def __init__(
        self,
        slack: float,
        contact_stiffness: float,
        contact_dissipation: float,
        locate_contacts: bool = False,
    ) -> None:
        super().__init__()
        if not (math.isfinite(slack) and slack >= 0):
            raise ValueError(f"slack = {slack} is out of range: accepted >= 0 rad")
        if not (math.isfinite(contact_stiffness) and contact_stiffness > 0):
            raise ValueError(
                f"contact_stiffness = {contact_stiffness} is out of range: accepted > 0"
            )
        if not (math.isfinite(contact_dissipation) and contact_dissipation >= 0):
            raise ValueError(
                f"contact_dissipation = {contact_dissipation} is out of range: accepted >= 0"
            )
        self.slack = float(slack)
        self.half_gap = 0.5 * self.slack
        self.contact_stiffness = float(contact_stiffness)
        self.contact_dissipation = float(contact_dissipation)
        self._drive_port = self.DeclareVectorInputPort("drive_state", BasicVector(2))
        self._driven_port = self.DeclareVectorInputPort("driven_state", BasicVector(2))
        self._torque_port = self.DeclareVectorOutputPort(
            "torque", BasicVector(1), self._calc_torque
        )
        self._witnesses = []
        if locate_contacts and self.half_gap > 0:
            self._witnesses = [
                self.MakeWitnessFunction(
                    "slack: positive flank",
                    WitnessFunctionDirection.kCrossesZero,
                    self._calc_positive_flank,
                    PublishEvent(self._on_flank),
                ),
                self.MakeWitnessFunction(
                    "slack: negative flank",
                    WitnessFunctionDirection.kCrossesZero,
                    self._calc_negative_flank,
                    PublishEvent(self._on_flank),
                ),
            ]

    def get_drive_state_input_port(self):
        return self._drive_port

    def get_driven_state_input_port(self):
        return self._driven_port

    def get_torque_output_port(self):
        return self._torque_port

    def torque(self, delta: float, delta_rate: float) -> float:
        """Coupling torque for relative angle and rate (see module doc)."""
        if delta > self.half_gap:
            sign, p = 1.0, delta - self.half_gap
        elif delta < -self.half_gap:
            sign, p = -1.0, -delta - self.half_gap
        else:
            return 0.0
        force = self.contact_stiffness * p * (1.0 + self.contact_dissipation * sign * delta_rate)
        return sign * force if force > 0.0 else 0.0

    def _relative(self, context: Context) -> tuple[float, float]:
        theta_g, omega_g = self._drive_port.Eval(context)
        theta_s, omega_s = self._driven_port.Eval(context)
        return theta_g - theta_s, omega_g - omega_s

    def _calc_torque(self, context: Context, output) -> None:
        output.SetAtIndex(0, self.torque(*self._relative(context)))

    def DoGetWitnessFunctions(self, context: Context):
        return self._witnesses

    def _calc_positive_flank(self, context: Context) -> float:
        return self._relative(context)[0] - self.half_gap

    def _calc_negative_flank(self, context: Context) -> float:
        return self._relative(context)[0] + self.half_gap

    def _on_flank(self, context: Context, event) -> None:
        """Nothing to change: the witness only makes the step end at the kink."""


class CompiledSlackCoupling(Diagram):
    """:class:`SlackCoupling` (without contact witnesses) evaluated by Drake's
    C++ ``SymbolicVectorSystem``: the same law as an expression tree, so no
    Python runs when the plant and the gearmotor read the torque (the Python
    system's callback was a tenth of every derivative evaluation).

    Same ports and law; the torque agrees with :meth:`SlackCoupling.torque`
    to round-off (the expression's products may be evaluated in another
    order). Drake's ``SymbolicVectorSystem`` cannot be stateless in a diagram
    with continuous state (its derivative callback requires dynamics), so it
    carries one constant state, ``dz/dt = 0`` from ``z = 0``: it never
    changes, so it adds nothing to the error estimate.
    """

    def __init__(self, slack: float, contact_stiffness: float, contact_dissipation: float) -> None:
        super().__init__()
        law = SlackCoupling(slack, contact_stiffness, contact_dissipation)  # validates
        self.slack, self.half_gap = law.slack, law.half_gap
        self.contact_stiffness = law.contact_stiffness
        self.contact_dissipation = law.contact_dissipation
        u = [Variable(name) for name in ("theta_g", "omega_g", "theta_s", "omega_s")]
        z = Variable("z")
        delta, rate = u[0] - u[2], u[1] - u[3]
        h, k, alpha = self.half_gap, self.contact_stiffness, self.contact_dissipation
        positive = k * (delta - h) * (1.0 + alpha * rate)
        negative = k * (-delta - h) * (1.0 - alpha * rate)
        torque = if_then_else(
            delta > h,
            symbolic_max(positive, 0.0),
            if_then_else(delta < -h, -symbolic_max(negative, 0.0), 0.0),
        )
        builder = DiagramBuilder()
        states = builder.AddNamedSystem("states", Multiplexer([2, 2]))
        contact = builder.AddNamedSystem(
            "contact",
            SymbolicVectorSystem(state=[z], dynamics=[0.0 * z], input=u, output=[torque]),
        )
        builder.Connect(states.get_output_port(), contact.get_input_port())
        self._drive_index = builder.ExportInput(states.get_input_port(0), "drive_state")
        self._driven_index = builder.ExportInput(states.get_input_port(1), "driven_state")
        self._torque_index = builder.ExportOutput(contact.get_output_port(), "torque")
        builder.BuildInto(self)

    def get_drive_state_input_port(self):
        return self.get_input_port(self._drive_index)

    def get_driven_state_input_port(self):
        return self.get_input_port(self._driven_index)

    def get_torque_output_port(self):
        return self.get_output_port(self._torque_index)
