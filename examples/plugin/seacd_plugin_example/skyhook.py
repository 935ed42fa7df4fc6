"""On/off skyhook damping of the arm (Karnopp et al. 1974), as a seacd strategy.

D. Karnopp, M. J. Crosby and R. A. Harwood, "Vibration control using
semi-active force generators", ASME Journal of Engineering for Industry
96(2), 619-626, 1974. An ideal "skyhook" damper would push on the arm
against its absolute velocity ``wl``; a damper between arm and motor can only
push against the relative velocity ``edot = wl - wm``. Their on/off law
switches the damper high when the two agree in sign (``wl * edot > 0``: the
real damper then pushes the way the skyhook would) and low otherwise. Here
the "sky" is the world frame, in which the move's end point is fixed, so
after the move the law damps the arm's ringing; during the move, while the
arm lags the motor, it releases and lets the spring pull.

The law is digital: it reads ``joint_state`` (``[thl, wl, thm, wm]``) every
``PERIOD`` and holds the command in between. It needs the arm's velocity, so
it refuses the test bed (whose strategies see only encoder samples).

This file is self-contained (it imports only seacd_drake and pydrake), so it
also runs unpackaged: ``--strategy path/to/skyhook.py:make_skyhook``.
"""

from __future__ import annotations

from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from seacd_drake.controllers import StrategySetup

#: sample period of the law, s
PERIOD = 1e-3


class SkyhookDamperController(LeafSystem):
    """Karnopp's on/off skyhook: ``command_high`` while ``wl * (wl - wm) > 0``.

    Input ``joint_state`` = ``[thl, wl, thm, wm]``; output ``damper_command``.
    """

    def __init__(self, command_low: float, command_high: float, period: float = PERIOD):
        super().__init__()
        if not period > 0:
            raise ValueError(f"period = {period} is out of range: accepted > 0 s")
        self._low, self._high = float(command_low), float(command_high)
        self._joint_state = self.DeclareVectorInputPort("joint_state", BasicVector(4))
        self._command = self.DeclareDiscreteState([self._low])
        self.DeclareStateOutputPort("damper_command", self._command)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)

    def command_for(self, wl: float, wm: float) -> float:
        """The law: high if the relative and the absolute velocity agree."""
        return self._high if wl * (wl - wm) > 0.0 else self._low

    def _update(self, context: Context, discrete_state: DiscreteValues) -> None:
        joints = self._joint_state.Eval(context)  # [thl, wl, thm, wm]
        discrete_state.get_mutable_vector(self._command).SetAtIndex(
            0, self.command_for(float(joints[1]), float(joints[3]))
        )


def make_skyhook(setup: StrategySetup) -> SkyhookDamperController:
    """The skyhook strategy between the setup's low and high commands."""
    if setup.sample_period is not None:
        raise ValueError(
            "skyhook needs the arm's velocity, which a sampled test bed "
            "does not give its strategies"
        )
    return SkyhookDamperController(setup.command_low, setup.command_high)
