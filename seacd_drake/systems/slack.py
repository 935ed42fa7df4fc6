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

from pydrake.systems.framework import (
    BasicVector,
    Context,
    LeafSystem,
    PublishEvent,
    WitnessFunctionDirection,
)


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
