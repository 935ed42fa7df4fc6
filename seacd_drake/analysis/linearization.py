"""Linear analysis of the SEA in slip with a fixed damping: Drake ``Linearize``.

In slip, with the damper command held fixed, the prescribed-motion plant is
linear in its state ``x = [e, wl]`` and its inputs ``motor_motion = [thm,
wm, am]`` and ``external_torque``::

    de/dt  = wl - wm
    dwl/dt = (tau_ext - k*e - b*(wl - wm)) / Jl

so its modes are those of a mass-spring-damper: ``lambda1*lambda2 = k/Jl``
and ``lambda1 + lambda2 = -b/Jl``, hence ``wn = sqrt(lambda1*lambda2) =
sqrt(k/Jl)`` and ``zeta = -(lambda1 + lambda2)/(2*wn) = b/(2*sqrt(k*Jl))``
(``zeta > 1``: overdamped, two real eigenvalues).

This module gets the matrices from Drake, not from those formulas (the
tests compare the two): ``Linearize`` for a plant without a mode, an
AutoDiffXd Jacobian in slip for a plant with a stick/slip mode (``Linearize``
refuses discrete state). An MR damper in slip linearizes to its viscous term
alone, ``n*pi*eta*(R2^4 - R1^4)/(2h)``: the yield torque is constant in slip.

Frequency responses (Bode) come from the same matrices:

* motor motion -> arm-motor error: the motor input is one angle ``Theta``
  whose rate and acceleration are ``s*Theta`` and ``s^2*Theta``, so
  ``H(s) = C (sI-A)^-1 (B_thm + s B_wm + s^2 B_am) + D_thm + s D_wm + s^2 D_am``
  (analytically ``-Jl s^2 / (Jl s^2 + b s + k)``, peak ``1/(2 zeta
  sqrt(1 - zeta^2))`` at ``wn / sqrt(1 - 2 zeta^2)``);
* external load torque -> arm angle, motor held: ``1/(Jl s^2 + b s + k)``,
  peak ``1/(2 k zeta sqrt(1 - zeta^2))`` at ``wn sqrt(1 - 2 zeta^2)``.

Both have a peak only when ``zeta < 1/sqrt(2)``.

What cannot be linearized gets a one-line reason (:class:`NotLinearizableError`):
a Coulomb damper (the caliper; its torque jumps at zero relative
velocity), free play (slack), a two-inertia plant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pydrake.autodiffutils import ExtractGradient, InitializeAutoDiff
from pydrake.systems.primitives import Linearize

from seacd_drake.scenarios.base import Scenario
from seacd_drake.systems.dampers import DamperLaw, ViscousDamper
from seacd_drake.systems.plant import SeaPlant

#: the thesis' strong-damper cases (chapter 2), drawn in the Bode figure
THESIS_B_HIGH = (10.0, 20.0, 50.0, 100.0, 200.0)


class NotLinearizableError(ValueError):
    """The scenario has an element without a derivative at the operating point."""


@dataclass(frozen=True)
class LinearModel:
    """``dx/dt = A x + B u``, ``y = C x + D u`` for one input and one output port."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray

    def frequency_response(self, w: np.ndarray) -> np.ndarray:
        """``H(jw)`` for each ``w``, shape ``(len(w), outputs, inputs)``."""
        n = self.A.shape[0]
        out = np.empty((len(w), self.C.shape[0], self.B.shape[1]), dtype=complex)
        for i, wi in enumerate(np.asarray(w, dtype=float)):
            resolvent = np.linalg.solve(1j * wi * np.eye(n) - self.A, self.B)
            out[i] = self.C @ resolvent + self.D
        return out


@dataclass(frozen=True)
class Modes:
    """Eigenvalues of one damping level, and ``wn``, ``zeta`` from them."""

    damping: float
    eigenvalues: tuple[complex, complex]
    natural_frequency: float
    damping_ratio: float

    @classmethod
    def from_matrix(cls, damping: float, A: np.ndarray) -> Modes:
        lam = np.linalg.eigvals(A)
        if lam.size != 2:
            raise NotLinearizableError(f"expected a 2-state model, got {lam.size} states")
        lam = tuple(sorted(lam, key=lambda z: (z.real, z.imag)))
        product = max((lam[0] * lam[1]).real, 0.0)  # k / Jl >= 0; -0.0 at underflow
        wn = math.sqrt(product)
        # no spring left in double precision (k = 1e-300): no oscillation
        zeta = -(lam[0] + lam[1]).real / (2.0 * wn) if wn > 0.0 else math.inf
        return cls(float(damping), lam, wn, zeta)


@dataclass(frozen=True)
class Peak:
    """Largest gain of a frequency response and where; None when monotone."""

    frequency: float | None
    gain: float | None


@dataclass
class LevelAnalysis:
    """Everything for one damping level."""

    modes: Modes
    motor_to_error: LinearModel
    torque_to_arm: LinearModel
    error_peak: Peak = field(default_factory=lambda: Peak(None, None))
    arm_peak: Peak = field(default_factory=lambda: Peak(None, None))


# ---------------------------------------------------------------- plant


def linearization_obstacle(scenario: Scenario) -> str | None:
    """Why ``scenario`` cannot be linearized in slip, or None if it can.

    The scenario may say it itself (:meth:`Scenario.linearization_obstacle`);
    otherwise its free play, damper law and plant form decide.
    """
    reason = scenario.linearization_obstacle()
    if reason:
        return reason
    for fname in ("slack", "slack_deg", "backlash", "backlash_deg", "free_play_deg"):
        value = _find_field(scenario, fname)
        if value is not None and value > 0:
            return (
                f"free play ({fname} = {value:g}) has no derivative where the gear meets the shaft"
            )
    law = scenario.damper_law()
    if law.can_stick and all(float(law.viscous_coefficient(c)) == 0.0 for c in law.command_range):
        return (
            "Coulomb friction (the damper has a yield torque and no viscous "
            "part) has no derivative at zero relative velocity"
        )
    for name in ("Jl", "k", "damper_law"):
        if not hasattr(scenario, name):
            return f"scenario {scenario.kind!r} has no SEA plant parameters ({name})"
    if scenario.Jm is not None:
        return (
            "the analysis linearizes the prescribed-motor plant; scenario "
            f"{scenario.kind!r} integrates the motor too"
        )
    return None


def _find_field(obj: Any, name: str, depth: int = 3) -> float | None:
    if depth < 0:
        return None
    if hasattr(obj, name) and isinstance(getattr(obj, name), int | float):
        return float(getattr(obj, name))
    for child in vars(obj).values() if hasattr(obj, "__dict__") else ():
        if hasattr(child, "__dataclass_fields__"):
            found = _find_field(child, name, depth - 1)
            if found is not None:
                return found
    return None


def damping_levels(scenario: Scenario) -> list[float]:
    """Viscous coefficients in slip at the released and the damping command.

    Viscous damper: ``[b0, b0 + b_high]``; MR: the viscous term alone (the same
    at every field), one level.
    """
    law = scenario.damper_law()
    levels: list[float] = []
    for command in law.command_range:
        b = float(law.viscous_coefficient(command))
        if not any(math.isclose(b, seen, rel_tol=1e-12) for seen in levels):
            levels.append(b)
    return levels


def bode_levels(scenario: Scenario) -> list[float]:
    """Damping levels of the Bode figure: the scenario's, plus the thesis'
    strong-damper cases where the damper can reach any coefficient."""
    levels = damping_levels(scenario)
    law = scenario.damper_law()
    if law.can_stick:
        return levels
    b0 = levels[0]
    for b_high in THESIS_B_HIGH:
        b = b0 + b_high
        if not any(math.isclose(b, seen) for seen in levels):
            levels.append(b)
    return sorted(levels)


def _viscous_command(law: DamperLaw, damping: float) -> float:
    """The damper command that makes viscous coefficient ``damping`` in slip."""
    low, high = law.command_range
    for command in (low, high):
        if math.isclose(float(law.viscous_coefficient(command)), damping, rel_tol=1e-12):
            return command
    if law.can_stick:
        raise NotLinearizableError(f"damping {damping:g} is not a level of this damper")
    return damping  # a viscous damper: the command is the coefficient


def operating_point(plant, damping: float):
    """A context at rest in slip, damper command fixed to make ``damping``."""
    context = plant.CreateDefaultContext()
    plant.set_initial_state(context)
    plant.get_damper_command_input_port().FixValue(
        context, [_viscous_command(plant.damper, damping)]
    )
    plant.get_external_torque_input_port().FixValue(context, [0.0])
    plant.get_motor_motion_input_port().FixValue(context, [0.0, 0.0, 0.0])
    # slip, positive direction: the yield torque is a constant there
    plant.set_slip_mode(context, 1.0)
    return context


def linearize(plant, context, input_port, output_port) -> LinearModel:
    """(A, B, C, D) of ``plant`` at ``context`` from ``input_port`` to ``output_port``.

    Drake's ``Linearize`` where the plant has no discrete state; with a
    stick/slip mode (which ``Linearize`` refuses), the same first-order
    Taylor expansion through AutoDiffXd, in the context's mode.
    """
    if plant.get_damper_mode_output_port() is None:
        lin = Linearize(
            plant,
            context,
            input_port_index=input_port.get_index(),
            output_port_index=output_port.get_index(),
        )
        return LinearModel(lin.A(), lin.B(), lin.C(), lin.D())
    ad = plant.ToAutoDiffXd()
    ctx = ad.CreateDefaultContext()
    ctx.SetTimeStateAndParametersFrom(context)
    x0 = context.get_continuous_state_vector().CopyToVector()
    n = x0.size
    for i in range(plant.num_input_ports()):
        port = plant.get_input_port(i)
        ad.get_input_port(i).FixValue(ctx, port.Eval(context))
    u0 = input_port.Eval(context)
    xu = InitializeAutoDiff(np.concatenate([x0, u0]))
    ctx.SetContinuousState(xu[:n, 0])
    ad.get_input_port(input_port.get_index()).FixValue(ctx, xu[n:, 0])
    xdot = ExtractGradient(ad.EvalTimeDerivatives(ctx).CopyToVector())
    y = ExtractGradient(ad.get_output_port(output_port.get_index()).Eval(ctx))
    return LinearModel(xdot[:, :n], xdot[:, n:], y[:, :n], y[:, n:])


def bare_plant(scenario: Scenario):
    """The scenario's prescribed-motion ``SeaPlant`` without energy counters."""
    reason = linearization_obstacle(scenario)
    if reason:
        raise NotLinearizableError(f"scenario {scenario.kind!r} cannot be linearized: {reason}")
    return SeaPlant(scenario.damper_law(), scenario.Jl, scenario.k)


def motor_angle_response(model: LinearModel, w: np.ndarray, output: int = 0) -> np.ndarray:
    """Response to a motor angle ``Theta`` through its motion ``[Theta, s Theta, s^2 Theta]``."""
    H = model.frequency_response(w)[:, output, :]
    s = 1j * np.asarray(w, dtype=float)
    return H[:, 0] + s * H[:, 1] + s * s * H[:, 2]


def _peak(response, wn: float) -> Peak:
    """Resonant peak of ``|response(w)|`` by a grid and a golden refinement."""
    if not (wn > 0.0 and math.isfinite(wn)):
        return Peak(None, None)  # no finite natural frequency (e.g. k = 1e-300): no resonance
    w = np.logspace(math.log10(wn) - 3, math.log10(wn) + 3, 1201)
    mag = np.abs(response(w))
    j = int(np.argmax(mag))
    if j == 0 or j == w.size - 1:
        return Peak(None, None)  # monotone over six decades: no resonance
    lo, hi = math.log(w[j - 1]), math.log(w[j + 1])
    g = (math.sqrt(5) - 1) / 2

    def f(u: float) -> float:
        return float(np.abs(response(np.array([math.exp(u)])))[0])

    for _ in range(80):
        a, b = hi - g * (hi - lo), lo + g * (hi - lo)
        if f(a) > f(b):
            hi = b
        else:
            lo = a
    u = 0.5 * (lo + hi)
    return Peak(math.exp(u), f(u))


def analyze_level(plant, damping: float) -> LevelAnalysis:
    """Modes and the two frequency responses at one damping level."""
    context = operating_point(plant, damping)
    motion = plant.get_motor_motion_input_port()
    motor_to_error = linearize(plant, context, motion, plant.get_arm_motor_error_output_port())
    torque_to_arm = linearize(
        plant, context, plant.get_external_torque_input_port(), plant.get_joint_state_output_port()
    )
    modes = Modes.from_matrix(damping, motor_to_error.A)
    level = LevelAnalysis(modes, motor_to_error, torque_to_arm)
    level.error_peak = _peak(
        lambda w: motor_angle_response(motor_to_error, w), modes.natural_frequency
    )
    level.arm_peak = _peak(
        lambda w: torque_to_arm.frequency_response(w)[:, 0, 0], modes.natural_frequency
    )
    return level


@dataclass
class Analysis:
    """Linear analysis of one scenario (see module doc)."""

    scenario: Scenario
    levels: list[LevelAnalysis]
    bode: list[LevelAnalysis]

    def summary(self) -> dict[str, Any]:
        """The JSON object of ``seacd analyze --json``."""

        def peaks(levels):
            return [
                {
                    "damping_nms": lv.modes.damping,
                    "damping_ratio": lv.modes.damping_ratio,
                    "error_peak_frequency_rad_s": lv.error_peak.frequency,
                    "error_peak_gain": lv.error_peak.gain,
                    "arm_peak_frequency_rad_s": lv.arm_peak.frequency,
                    "arm_peak_gain_rad_per_nm": lv.arm_peak.gain,
                }
                for lv in levels
            ]

        return {
            "scenario": self.scenario.kind,
            "Jl": self.scenario.Jl,
            "k": self.scenario.k,
            "damping_levels_nms": [lv.modes.damping for lv in self.levels],
            "eigenvalues": [[[z.real, z.imag] for z in lv.modes.eigenvalues] for lv in self.levels],
            "natural_frequency_rad_s": [lv.modes.natural_frequency for lv in self.levels],
            "damping_ratio": [lv.modes.damping_ratio for lv in self.levels],
            "A": [lv.motor_to_error.A.tolist() for lv in self.levels],
            "bode": peaks(self.bode),
        }


def analyze(scenario: Scenario) -> Analysis:
    """Linearize ``scenario``'s plant at each damping level; NotLinearizableError if it
    cannot be."""
    plant = bare_plant(scenario)
    levels = [analyze_level(plant, b) for b in damping_levels(scenario)]
    by_level = {lv.modes.damping: lv for lv in levels}
    extra = [b for b in bode_levels(scenario) if b not in by_level]
    if extra:
        # the thesis' strong cases may exceed this scenario's b_high: a viscous
        # damper of the same baseline with the range to reach them
        b0 = damping_levels(scenario)[0]
        wide = SeaPlant(ViscousDamper(b0, max(extra) - b0), scenario.Jl, scenario.k)
        by_level.update({b: analyze_level(wide, b) for b in extra})
    bode = [by_level[b] for b in bode_levels(scenario)]
    return Analysis(scenario, levels, bode)


def bode_curves(level: LevelAnalysis, w: np.ndarray) -> dict[str, np.ndarray]:
    """Magnitudes and phases (degrees, unwrapped) of both responses at ``w``."""
    error = motor_angle_response(level.motor_to_error, w)
    arm = level.torque_to_arm.frequency_response(w)[:, 0, 0]
    return {
        "error_gain": np.abs(error),
        "error_phase_deg": np.degrees(np.unwrap(np.angle(error))),
        "arm_gain": np.abs(arm),
        "arm_phase_deg": np.degrees(np.unwrap(np.angle(arm))),
    }


def linearize_diagram(diagram, context) -> np.ndarray:
    """``A = d(xdot)/dx`` of a whole diagram's continuous state at ``context``.

    Through the diagram's AutoDiffXd conversion, with its discrete and
    abstract state (the motion's segment, a damper's stick/slip mode) held at
    their values in ``context``: Drake's ``Linearize`` refuses a diagram that
    mixes continuous and discrete state. Raises RuntimeError naming the system
    when one of the diagram's systems does not convert (see
    :func:`seacd_drake.diagrams.build`).
    """
    ad = diagram.ToAutoDiffXd()
    ctx = ad.CreateDefaultContext()
    ctx.SetTimeStateAndParametersFrom(context)
    x0 = context.get_continuous_state_vector().CopyToVector()
    ctx.SetContinuousState(InitializeAutoDiff(x0)[:, 0])
    return ExtractGradient(ad.EvalTimeDerivatives(ctx).CopyToVector())
