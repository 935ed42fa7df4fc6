"""Prediction models of the MPC damper controller: linear, discrete, exact ZOH.

The MPC decides the *extra* damper torque ``v`` over the damper's lowest
setting. What the damper does at its lowest command (the baseline viscous
part ``c_low * edot`` and, for a yield-stress damper, the baseline yield
torque) is part of the model, so the model is linear in the state and in
``v``; everything the controller does not choose (the motor motion, the
signed baseline yield torque) enters as a known exogenous input ``w``::

    x[k+1] = A x[k] + B v[k] + W w[k]        (v, w held over each period)

The discretization is the exact zero-order hold of the continuous model
(matrix exponential), so the only approximation is that ``v`` is held as a
torque while the real damper holds its command (see ``controllers/mpc/controller.py``).

:class:`DamperRange` says which extra torque the damper can add at a given
relative speed; it needs the law to be affine in its command between the
scenario's low and high command (viscous, MR and caliper laws all are), so
that the damping level ``(command - low) / (high - low)``, which is the
``damping_effort_s`` metric's level, maps one to one onto the extra torque.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm, solve_discrete_lyapunov

from seacd_drake.systems.dampers import DamperLaw


@dataclass(frozen=True)
class DamperRange:
    """Affine range of a damper law between two commands.

    At relative speed ``|edot|`` the torque magnitude (against ``edot``) is
    ``(1 - level) * T(low) + level * T(high)`` with ``T(c) = yield(c) +
    viscous(c) * |edot|`` and ``level`` in ``[0, 1]``.
    """

    command_low: float
    command_high: float
    yield_low: float
    yield_high: float
    viscous_low: float
    viscous_high: float

    @classmethod
    def from_law(cls, law: DamperLaw, command_low: float, command_high: float) -> DamperRange:
        low, high = float(command_low), float(command_high)
        if not high > low:
            raise ValueError(
                f"command_high = {high:g} is out of range: accepted > command_low = {low:g}"
            )
        mid = 0.5 * (low + high)
        values = [
            (float(law.yield_torque(c)), float(law.viscous_coefficient(c)))
            for c in (low, mid, high)
        ]
        (y0, c0), (ym, cm), (y1, c1) = values
        scale_y = max(abs(y0), abs(y1), 1e-300)
        scale_c = max(abs(c0), abs(c1), 1e-300)
        if abs(ym - 0.5 * (y0 + y1)) > 1e-9 * scale_y or abs(cm - 0.5 * (c0 + c1)) > 1e-9 * scale_c:
            raise ValueError(
                f"damper law {type(law).__name__} is not affine in its command between "
                f"{low:g} and {high:g}: the MPC's torque-to-command map needs it"
            )
        return cls(low, high, y0, y1, c0, c1)

    @property
    def extra_yield(self) -> float:
        """Yield torque added at full level, N·m."""
        return self.yield_high - self.yield_low

    @property
    def extra_viscous(self) -> float:
        """Viscous coefficient added at full level, N·m·s/rad."""
        return self.viscous_high - self.viscous_low

    def extra_limit(self, speed) -> np.ndarray | float:
        """Largest extra torque magnitude at relative speed ``|edot|``."""
        return self.extra_yield + self.extra_viscous * np.abs(speed)

    def command(self, level: float) -> float:
        """The command of a damping level in [0, 1]."""
        level = min(max(level, 0.0), 1.0)
        return self.command_low + level * (self.command_high - self.command_low)


@dataclass(frozen=True)
class LinearPrediction:
    """``x[k+1] = A x[k] + B v[k] + W w[k]`` with period ``dt``.

    ``error_row`` reads the arm-motor error ``e`` from ``x``. With the motor
    at rest (``w = 0``) and ``v = 0`` the model is the passive SEA, whose
    cost-to-go gives the terminal cost.
    """

    A: np.ndarray
    B: np.ndarray
    W: np.ndarray
    error_row: np.ndarray
    dt: float
    #: index of ``w`` that carries the motor velocity (preview), and of the
    #: signed baseline yield torque (or None when the baseline has no yield)
    motor_velocity_input: int
    baseline_yield_input: int | None
    #: continuous passive ``A`` (motor at rest, lowest setting) and its
    #: derivative with respect to an added viscous coefficient
    Ac: np.ndarray | None = None
    Ac_viscous: np.ndarray | None = None

    @property
    def num_states(self) -> int:
        return self.A.shape[0]

    @property
    def num_inputs(self) -> int:
        return self.W.shape[1]

    def damped_A(self, extra_viscous: float) -> np.ndarray:
        """Discrete ``A`` with ``extra_viscous`` N·m·s/rad added to the damper."""
        if extra_viscous == 0.0 or self.Ac is None:
            return self.A
        return expm((self.Ac + extra_viscous * self.Ac_viscous) * self.dt)

    def cost_to_go(self, q_error: float, extra_viscous: float = 0.0) -> np.ndarray | None:
        """``P`` with ``x' P x`` = sum over k >= 0 of ``dt * q * e[k]^2`` with the
        motor at rest and the damper held at its lowest setting plus
        ``extra_viscous`` (discrete Lyapunov equation); None if that system
        does not decay (no finite cost-to-go)."""
        A = self.damped_A(extra_viscous)
        if not max(abs(np.linalg.eigvals(A))) < 1.0 - 1e-12:
            return None
        Q = self.dt * q_error * np.outer(self.error_row, self.error_row)
        P = solve_discrete_lyapunov(A.T, Q)
        return 0.5 * (P + P.T)


def zero_order_hold(Ac: np.ndarray, Bc: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretization of ``xdot = Ac x + Bc u`` with ``u`` held over ``dt``."""
    n, m = Ac.shape[0], Bc.shape[1]
    M = np.zeros((n + m, n + m))
    M[:n, :n] = Ac
    M[:n, n:] = Bc
    Md = expm(M * dt)
    return Md[:n, :n], Md[:n, n:]


def prescribed_prediction(Jl: float, k: float, damper: DamperRange, dt: float) -> LinearPrediction:
    """Prescribed motor motion (thesis chapters 2 and 5): ``x = [e, wl]``.

    ``Jl dwl/dt = -k e - c_low (wl - wm) - s*yield_low - v``, ``de/dt = wl - wm``;
    ``w = [wm, s*yield_low]`` (motor velocity averaged over the period, signed
    baseline yield torque).
    """
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"mpc_period = {dt} is out of range: accepted > 0 s")
    c = damper.viscous_low
    Ac = np.array([[0.0, 1.0], [-k / Jl, -c / Jl]])
    # input columns: v, wm, signed baseline yield torque
    Bc = np.array([[0.0, -1.0, 0.0], [-1.0 / Jl, c / Jl, -1.0 / Jl]])
    A, Bd = zero_order_hold(Ac, Bc, dt)
    return LinearPrediction(
        A=A,
        B=Bd[:, 0],
        W=Bd[:, 1:],
        error_row=np.array([1.0, 0.0]),
        dt=float(dt),
        motor_velocity_input=0,
        baseline_yield_input=1 if damper.yield_low != 0.0 else None,
        Ac=Ac,
        Ac_viscous=np.array([[0.0, 0.0], [0.0, -1.0 / Jl]]),
    )
