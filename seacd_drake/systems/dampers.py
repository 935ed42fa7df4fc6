"""Damper laws: the torque a semi-active damper makes, and what it can hold.

A damper law maps a relative velocity ``edot = omega_l - omega_m`` and a
physical command (viscous coefficient, MR yield stress, caliper normal force)
to the torque ``tau_d`` that acts *against* ``edot``: the load feels
``-tau_d``, the motor ``+tau_d``. Every law splits its torque into a
rate-independent yield (Coulomb) part and a viscous part,

    slip:  tau_d = direction * yield_torque(command) + viscous_coefficient(command) * edot

with ``direction = sign(edot)`` supplied by the plant's slip mode, so
``tau_d * edot >= 0``: the damper can only dissipate. A law with a yield part
can also *stick*: while the torque needed to hold ``edot = 0`` is within
``static_limit(command)``, the load locks to the motor.

The math is scalar-generic (float, AutoDiffXd, symbolic Expression), so the
plant that calls it stays convertible, and the MPC can reuse the same law in
its prediction.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pydrake.math as drake_math

Scalar = Any  # float, AutoDiffXd or symbolic Expression


def clip(value: Scalar, low: float, high: float) -> Scalar:
    """``min(max(value, low), high)`` for every Drake scalar type."""
    if isinstance(value, float):
        return min(max(value, low), high)
    return drake_math.min(drake_math.max(value, low), high)


class DamperLaw(ABC):
    """What a semi-active damper can do, as a function of its command."""

    #: name of the physical command, e.g. ``"b"`` (N·m·s/rad)
    command_name: str
    #: SI unit of the command
    command_unit: str

    @property
    @abstractmethod
    def command_range(self) -> tuple[float, float]:
        """Lowest and highest command the device can realize."""

    @property
    @abstractmethod
    def can_stick(self) -> bool:
        """True if the law has a yield part, so the plant needs a stick mode."""

    def clip_command(self, command: Scalar) -> Scalar:
        """The command the device actually realizes."""
        low, high = self.command_range
        return clip(command, low, high)

    # Every method below takes the *raw* command and clips it itself, so the
    # device never makes a torque outside its range.

    @abstractmethod
    def yield_torque(self, command: Scalar) -> Scalar:
        """Rate-independent sliding torque magnitude, N·m (>= 0)."""

    @abstractmethod
    def viscous_coefficient(self, command: Scalar) -> Scalar:
        """Rate-dependent coefficient in slip, N·m·s/rad (>= 0)."""

    @abstractmethod
    def static_limit(self, command: Scalar) -> Scalar:
        """Largest torque the damper holds without slipping, N·m (>= 0)."""

    def slip_torque(self, edot: Scalar, command: Scalar, direction: Scalar) -> Scalar:
        """Torque against ``edot`` while slipping in ``direction`` (+1 / -1)."""
        return direction * self.yield_torque(command) + (self.viscous_coefficient(command) * edot)

    def slip_torques(self, edot: np.ndarray, command: np.ndarray) -> np.ndarray:
        """:meth:`slip_torque` of each ``(edot, command)`` pair of floats with
        ``direction = 0`` (a law that cannot stick), element by element: the
        same calls, so the same roundings, as a plant evaluating it once a
        sample (a recorded column rebuilt after the run)."""
        return np.array(
            [
                float(self.slip_torque(e, c, 0.0))
                for e, c in zip(
                    np.asarray(edot, float).ravel().tolist(),
                    np.asarray(command, float).ravel().tolist(),
                    strict=True,
                )
            ],
            dtype=float,
        ).reshape(np.shape(edot))

    # A law with its own continuous state (hysteresis) overrides the four
    # members below; the plant integrates ``num_states`` more states, starting
    # at ``initial_state()``, and then takes its torque from
    # ``hysteretic_torque`` instead of ``slip_torque``.

    #: continuous states the plant integrates for this law
    num_states: int = 0
    #: names of those states (recorded columns)
    state_names: tuple[str, ...] = ()

    def initial_state(self) -> list[float]:
        """The law's own states at rest (``num_states`` values)."""
        return [0.0] * self.num_states

    def hysteretic_torque(self, edot: Scalar, command: Scalar, state) -> Scalar:
        """Torque against ``edot`` given the law's own ``state`` (stateful laws)."""
        raise NotImplementedError(f"{type(self).__name__} has no hysteretic state")

    def state_derivatives(self, edot: Scalar, command: Scalar, state) -> list:
        """Time derivatives of the law's own ``state`` (stateful laws)."""
        raise NotImplementedError(f"{type(self).__name__} has no hysteretic state")

    def torque_bounds(self, edot: float) -> tuple[float, float]:
        """Smallest and largest |torque| it can make at relative velocity ``edot``.

        Used by controllers to bound what they ask for (float only).
        """
        low, high = self.command_range
        speed = abs(edot)
        t_low = self.yield_torque(low) + self.viscous_coefficient(low) * speed
        t_high = self.yield_torque(high) + self.viscous_coefficient(high) * speed
        return float(min(t_low, t_high)), float(max(t_low, t_high))


@dataclass(frozen=True)
class ViscousDamper(DamperLaw):
    """Variable viscous damper of thesis chapter 2: ``tau_d = b * edot``.

    ``b`` may take any value in ``[b0, b0 + b_high]`` (the thesis' high rate is
    *added* to the baseline); changes are instantaneous.
    """

    b0: float
    b_high: float
    command_name = "b"
    command_unit = "N·m·s/rad"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.b0) and self.b0 >= 0):
            raise ValueError(f"b0 = {self.b0} is out of range: accepted >= 0")
        if not (math.isfinite(self.b_high) and self.b_high >= 0):
            raise ValueError(f"b_high = {self.b_high} is out of range: accepted >= 0")

    @property
    def command_range(self) -> tuple[float, float]:
        return (self.b0, self.b0 + self.b_high)

    @property
    def can_stick(self) -> bool:
        return False

    def yield_torque(self, command: Scalar) -> Scalar:
        return 0.0 * command

    def viscous_coefficient(self, command: Scalar) -> Scalar:
        return self.clip_command(command)

    def slip_torque(self, edot: Scalar, command: Scalar, direction: Scalar) -> Scalar:
        if type(command) is float:  # the simulation's hot path: plain floats
            return min(max(command, self.b0), self.b0 + self.b_high) * edot
        return self.clip_command(command) * edot

    def slip_torques(self, edot: np.ndarray, command: np.ndarray) -> np.ndarray:
        """The float path of :meth:`slip_torque` on arrays: the same IEEE
        operations (max, min, one product), element by element."""
        edot, command = np.asarray(edot, float), np.asarray(command, float)
        return np.minimum(np.maximum(command, self.b0), self.b0 + self.b_high) * edot

    def static_limit(self, command: Scalar) -> Scalar:
        return 0.0 * command


def _check(name: str, value: float, *, gt: float | None = None, ge: float | None = None) -> None:
    """Reject a non-finite or out-of-range law parameter with a one-line message."""
    ok = math.isfinite(value)
    if gt is not None:
        ok = ok and value > gt
        accepted = f"> {gt:g}"
    if ge is not None:
        ok = ok and value >= ge
        accepted = f">= {ge:g}"
    if not ok:
        raise ValueError(f"{name} = {value} is out of range: accepted {accepted}")


@dataclass(frozen=True)
class MrDamper(DamperLaw):
    """Rotary Bingham MR damper of thesis chapter 5; the command is the yield stress.

    ``n`` shear faces between radii ``R1`` and ``R2`` across a fluid gap ``h``.
    Per face, integrating the Bingham stress ``tau_y + eta*r*edot/h`` times
    ``r`` over the annulus gives, in slip,

        T = (2/3)*pi*(R2^3 - R1^3)*tau_y + pi*eta*(R2^4 - R1^4)/(2h) * |edot|

    so ``yield_torque = c_yield * tau_y`` and a constant viscous coefficient
    ``c_visc`` (the fluid's, field-independent). The static (pre-yield)
    holding limit is the yield term itself, so the torque is continuous at
    breakaway. Defaults: the thesis' table 5 (LORD MRF-140CG, 0 to 60 kPa).
    """

    R1: float = 0.020
    R2: float = 0.080
    h: float = 0.2e-3
    n: int = 2
    eta: float = 0.280
    yield_stress_max: float = 60e3
    command_name = "yield_stress"
    command_unit = "Pa"

    #: yield torque per unit yield stress, N·m/Pa (m^3); set from the geometry
    c_yield: float = field(init=False, repr=False, compare=False)
    #: post-yield viscous coefficient, N·m·s/rad; set from geometry and fluid
    c_visc: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        _check("R1", self.R1, ge=0.0)
        _check("R2", self.R2, gt=self.R1)
        _check("h", self.h, gt=0.0)
        _check("n", self.n, gt=0)
        _check("eta", self.eta, ge=0.0)
        _check("yield_stress_max", self.yield_stress_max, ge=0.0)
        # cached: the plant calls the law in every derivative evaluation
        object.__setattr__(
            self, "c_yield", self.n * (2.0 / 3.0) * math.pi * (self.R2**3 - self.R1**3)
        )
        object.__setattr__(
            self,
            "c_visc",
            self.n * math.pi * self.eta * (self.R2**4 - self.R1**4) / (2.0 * self.h),
        )

    @property
    def command_range(self) -> tuple[float, float]:
        return (0.0, self.yield_stress_max)

    @property
    def can_stick(self) -> bool:
        return True

    def yield_torque(self, command: Scalar) -> Scalar:
        return self.c_yield * self.clip_command(command)

    def viscous_coefficient(self, command: Scalar) -> Scalar:
        return 0.0 * command + self.c_visc

    def static_limit(self, command: Scalar) -> Scalar:
        return self.yield_torque(command)


@dataclass(frozen=True)
class CaliperDamper(DamperLaw):
    """Coulomb rotor-caliper (thesis chapters 3-4); the command is the normal force.

    Kinetic torque ``mu_k * Fn * r_eff`` against ``edot``, static breakaway
    ``mu_s * Fn * r_eff`` with ``mu_s > mu_k``: the torque drops when the
    rotor breaks away. ``Fn`` in ``[0, Fn_max]``; the map from the servo
    lever to ``Fn`` belongs to the servo system, not to the damper.
    ``r_eff`` is the friction torque per newton of clamping force per unit
    friction coefficient (pad radius on the 160 mm rotor, both pad faces).
    The defaults are plausible values, not measured ones.
    """

    mu_k: float = 0.40
    mu_s: float = 0.50
    r_eff: float = 0.070
    Fn_max: float = 400.0
    command_name = "normal_force"
    command_unit = "N"

    def __post_init__(self) -> None:
        _check("mu_k", self.mu_k, gt=0.0)
        _check("mu_s", self.mu_s, gt=self.mu_k)
        _check("r_eff", self.r_eff, gt=0.0)
        _check("Fn_max", self.Fn_max, ge=0.0)

    @property
    def command_range(self) -> tuple[float, float]:
        return (0.0, self.Fn_max)

    @property
    def can_stick(self) -> bool:
        return True

    def yield_torque(self, command: Scalar) -> Scalar:
        return self.mu_k * self.r_eff * self.clip_command(command)

    def viscous_coefficient(self, command: Scalar) -> Scalar:
        return 0.0 * command

    def static_limit(self, command: Scalar) -> Scalar:
        return self.mu_s * self.r_eff * self.clip_command(command)


@dataclass(frozen=True)
class BoucWenMrDamper(DamperLaw):
    """Hysteretic MR damper: the Bouc-Wen model (Spencer et al. 1997), rotary.

    Beyond the thesis (its future work). A smooth model with its own state
    ``z`` (rad), the hysteretic deflection, instead of a stick mode:

        T  = alpha(u) * z + c_visc * edot
        z' = A*edot - gamma*|edot|*z*|z|^(n-1) - beta*edot*|z|^n

    ``z`` saturates at ``yield_angle = (A/(gamma+beta))^(1/n)`` when the
    damper slides (|edot| large), so with ``alpha(u) = c_yield*u /
    yield_angle`` the sliding torque is the Bingham law's; below yield the
    damper is an elastic element of stiffness ``alpha*A`` (pre-yield) with
    hysteresis. As ``yield_angle`` shrinks it tends to the Bingham stick/slip
    damper (:class:`MrDamper`). ``A = 1``; ``gamma_share = gamma/(gamma+beta)``
    shapes the loops (0.5: symmetric). Unlike a Bingham damper it stores a
    little energy in ``z``: ``T*edot`` may be briefly negative.
    """

    bingham: MrDamper = field(default_factory=MrDamper)
    yield_angle: float = 0.01
    n: float = 2.0
    gamma_share: float = 0.5
    command_name = "yield_stress"
    command_unit = "Pa"
    num_states = 1
    state_names = ("hysteresis_z",)

    def __post_init__(self) -> None:
        _check("yield_angle", self.yield_angle, gt=0.0)
        _check("n", self.n, ge=1.0)
        _check("gamma_share", self.gamma_share, ge=0.0)
        if self.gamma_share > 1.0:
            raise ValueError(f"gamma_share = {self.gamma_share} is out of range: accepted <= 1")

    @property
    def command_range(self) -> tuple[float, float]:
        return self.bingham.command_range

    @property
    def can_stick(self) -> bool:
        return False

    def yield_torque(self, command: Scalar) -> Scalar:
        """Sliding torque once ``z`` has saturated (the Bingham yield term)."""
        return self.bingham.yield_torque(command)

    def viscous_coefficient(self, command: Scalar) -> Scalar:
        return self.bingham.viscous_coefficient(command)

    def static_limit(self, command: Scalar) -> Scalar:
        return 0.0 * command

    def initial_state(self) -> list[float]:
        return [0.0]

    def hysteretic_torque(self, edot: Scalar, command: Scalar, state) -> Scalar:
        """Torque against ``edot`` for the hysteretic state ``[z]``."""
        alpha = self.bingham.yield_torque(command) / self.yield_angle
        return alpha * state[0] + self.bingham.viscous_coefficient(command) * edot

    def state_derivatives(self, edot: Scalar, command: Scalar, state) -> list:
        """``[z']`` of the Bouc-Wen evolution law."""
        z = state[0]
        total = 1.0 / self.yield_angle**self.n  # gamma + beta, with A = 1
        gamma, beta = self.gamma_share * total, (1.0 - self.gamma_share) * total
        z_abs = abs(z)
        z_pow = z_abs ** (self.n - 1.0)
        return [edot - gamma * abs(edot) * z * z_pow - beta * edot * z_abs * z_pow]

    def slip_torque(self, edot: Scalar, command: Scalar, direction: Scalar) -> Scalar:
        """The saturated (fully yielded) torque: the Bingham slip torque."""
        return self.bingham.slip_torque(edot, command, direction)
