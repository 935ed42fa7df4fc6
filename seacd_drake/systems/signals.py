"""Named layouts of the vectors that flow between the systems.

``namedview`` gives each vector its field names (``x.e``, ``x.wl``) so no
caller indexes a port by number. ``size`` is the vector length.
"""

from __future__ import annotations

from pydrake.common.containers import namedview


def _sized(view):
    view.size = len(view.get_fields())
    return view


#: continuous state of the prescribed-motion plant: arm-motor error, arm velocity
PrescribedSeaState = _sized(namedview("PrescribedSeaState", ["e", "wl"]))
#: continuous state of the two-inertia plant
TwoInertiaSeaState = _sized(namedview("TwoInertiaSeaState", ["e", "wl", "thm", "wm"]))
#: commanded motor motion: angle, velocity, acceleration
MotorMotion = _sized(namedview("MotorMotion", ["thm", "wm", "am"]))
#: both joints: arm angle and velocity, motor angle and velocity
JointState = _sized(namedview("JointState", ["thl", "wl", "thm", "wm"]))
#: arm-motor error and its rate
ArmMotorError = _sized(namedview("ArmMotorError", ["e", "edot"]))
#: power flows, W: motor into the mechanism, damper dissipation, external
#: load torque into the arm, motor viscous friction dissipation
PowerFlows = _sized(namedview("PowerFlows", ["motor", "damper", "external", "friction"]))
#: stored energy, J: arm kinetic, motor kinetic, spring
StoredEnergy = _sized(namedview("StoredEnergy", ["arm_kinetic", "motor_kinetic", "spring"]))
#: damper mode: 1 slip / 0 stick, and the slip direction (+1 / -1)
DamperMode = _sized(namedview("DamperMode", ["slipping", "direction"]))
