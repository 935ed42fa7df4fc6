"""Clipped-optimal control: an LQR for a fully active damper, clipped to the
semi-active set (the classic semi-active baseline, e.g. Dyke et al. 1996).

1. Drake ``Linearize`` gives the plant in slip at the released command
   (:mod:`seacd_drake.analysis.linearization`), in the error coordinates ``z = [e, edot]``
   that the strategy reads (the same ``A`` for a motor at rest); a fully
   active damper torque ``u`` acts on the arm as ``-u``, so ``B = -B_torque``.
2. Drake ``LinearQuadraticRegulator(A, B, Q, R)`` gives ``u* = -K z``.
3. A semi-active damper can only make a torque against ``edot``, between its
   lowest and highest setting at this ``edot``; the strategy asks for the
   command whose torque is nearest ``u*`` (every damper law here is affine in
   its command, so this is a clip of a linear interpolation). With the
   default weights ``u*`` carries a spring-like ``e`` term, so near
   ``edot = 0`` the clip gives "high while ``e*edot > 0`` (diverging), low
   while converging": the thesis' bang-bang intuition falls out of the LQR.

A sampled controller (period ``lqr_period``): the command changes with
periodic unrestricted updates, as every strategy's must.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem, State

from seacd_drake.analysis.linearization import (
    bare_plant,
    damping_levels,
    linearize,
    operating_point,
)
from seacd_drake.controllers.strategy_setup import StrategySetup
from seacd_drake.scenarios.lqr_config import LqrConfig
from seacd_drake.systems.dampers import DamperLaw
from seacd_drake.systems.signals import ArmMotorError


class SemiActiveClip:
    """:func:`semi_active_command` for one law, its four end-point figures
    read once: the clipped LQR calls it every period (every integration
    step), so it works on Python floats, with no numpy scalar and no call
    into the law."""

    def __init__(self, law: DamperLaw) -> None:
        low, high = (float(c) for c in law.command_range)
        self.low, self.span = low, high - low
        #: (yield torque, viscous coefficient) at the lowest / highest command
        self.y_low, self.v_low = float(law.yield_torque(low)), float(law.viscous_coefficient(low))
        self.y_high = float(law.yield_torque(high))
        self.v_high = float(law.viscous_coefficient(high))

    def __call__(self, desired: float, edot: float) -> float:
        """The command whose damper torque is nearest ``desired`` at ``edot``."""
        if edot == 0.0:
            return self.low  # nothing to dissipate; stay compliant
        speed = abs(edot)
        t_low = self.y_low + self.v_low * speed
        t_high = self.y_high + self.v_high * speed
        if t_high == t_low:
            return self.low
        # magnitude wanted against edot (desired * sign(edot); NaN stays NaN)
        wanted = desired if edot > 0.0 else (-desired if edot < 0.0 else edot)
        level = min(max((wanted - t_low) / (t_high - t_low), 0.0), 1.0)
        return self.low + level * self.span


def semi_active_command(law: DamperLaw, desired: float, edot: float) -> float:
    """The command whose damper torque is nearest ``desired`` at ``edot``.

    Torques are signed like ``tau_d`` (positive opposes positive ``edot``).
    Every damper law here is affine in its command, so the torques at the
    two ends of the range bound the feasible set at this ``edot``.
    """
    return SemiActiveClip(law)(float(desired), float(edot))


class LqrDesign(NamedTuple):
    """The active-damper LQR: gain ``K`` on ``z = [e, edot]``, and the
    linearized ``A``, ``B`` (damper torque in) it was designed on."""

    K: np.ndarray
    A: np.ndarray
    B: np.ndarray


def lqr_gain(scenario, cfg: LqrConfig) -> LqrDesign:
    """The :class:`LqrDesign` on ``scenario``'s linearized plant."""
    plant = bare_plant(scenario)
    context = operating_point(plant, damping_levels(scenario)[0])
    motion = linearize(
        plant, context, plant.get_motor_motion_input_port(), plant.get_arm_motor_error_output_port()
    )
    torque = linearize(
        plant,
        context,
        plant.get_external_torque_input_port(),
        plant.get_arm_motor_error_output_port(),
    )
    A, B = motion.A, -torque.B
    Q = np.diag([cfg.lqr_error_weight, cfg.lqr_rate_weight])
    # Imported here: pydrake.systems.controllers loads multibody (~0.2 s on
    # every `seacd run`, needed only by this strategy).
    from pydrake.systems.controllers import LinearQuadraticRegulator

    K, _ = LinearQuadraticRegulator(A, B, Q, np.array([[cfg.lqr_torque_weight]]))
    return LqrDesign(K, A, B)


class ClippedLqrDamperController(LeafSystem):
    """Input ``arm_motor_error`` ``[e, edot]``; output ``damper_command``."""

    def __init__(self, law: DamperLaw, K: np.ndarray, period: float) -> None:
        super().__init__()
        self._law, self._K = law, np.asarray(K, dtype=float).reshape(1, 2)
        self._period = float(period)
        # the tick's law: u* = -K z as numpy's dot (its rounding, which may
        # fuse the multiply-add, is the law's), then the clip on floats
        self._k_row = self._K[0].copy()
        self._clip = SemiActiveClip(law)
        self._error_port = self.DeclareVectorInputPort(
            "arm_motor_error", BasicVector(ArmMotorError.size)
        )
        self._command_index = self.DeclareDiscreteState([law.command_range[0]])
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._on_tick)
        self._damper_command_port = self.DeclareStateOutputPort(
            "damper_command", self._command_index
        )

    @property
    def gain(self) -> np.ndarray:
        return self._K.copy()

    @property
    def update_period(self) -> float:
        """The command's update period, s: every one ends an integration
        step (``integrator: auto`` chooses its method by it)."""
        return self._period

    def get_arm_motor_error_input_port(self):
        return self._error_port

    def get_damper_command_output_port(self):
        return self._damper_command_port

    def _on_tick(self, context: Context, state: State) -> None:
        z = self._error_port.Eval(context)
        desired = -float(self._k_row @ z)
        command = self._clip(desired, z.item(1))
        state.get_mutable_discrete_state(self._command_index).SetAtIndex(0, command)


def make_clipped_lqr(setup: StrategySetup) -> ClippedLqrDamperController:
    """The clipped-LQR baseline (fields from the scenario's ``lqr`` part)."""
    cfg = setup.scenario.lqr or LqrConfig()
    K = lqr_gain(setup.scenario, cfg).K
    return ClippedLqrDamperController(setup.damper, K, cfg.lqr_period)
