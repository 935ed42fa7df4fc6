"""Commanded moves: the thesis' 20 ms ramp (and steps) as motor trajectories.

A move is piecewise linear in time. Its velocity jumps at the knots, so a
Drake source that evaluated it as a plain function of time would hand the
integrator a discontinuity inside a step (or let a long step skip the 20 ms
ramp entirely). :class:`PrescribedMotorMotion` instead keeps the current
velocity as discrete state and switches it with timed events at the knots:
the simulator must stop there, and every integration step sees one smooth
polynomial.
"""

from __future__ import annotations

import bisect
import functools
import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import (
    Context,
    Diagram,
    DiagramBuilder,
    LeafSystem,
    LeafSystem_,
    State,
)
from pydrake.systems.primitives import Demultiplexer, Integrator, Multiplexer
from pydrake.systems.scalar_conversion import TemplateSystem

from seacd_drake.systems.templates import fast_template_scope

_NEVER = 1e12  # period of one-shot timed events, s


@dataclass(frozen=True)
class PiecewiseLinearMotion:
    """Angle through ``(times[i], angles[i])`` knots, held before and after.

    Equal consecutive times make a step (the angle jumps there).
    """

    times: tuple[float, ...]
    angles: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.times) != len(self.angles) or not self.times:
            raise ValueError("motion needs as many times as angles, at least one")
        if any(b < a for a, b in zip(self.times, self.times[1:], strict=False)):
            raise ValueError("motion knot times must not decrease")

    @property
    def breaks(self) -> tuple[float, ...]:
        """Times where the velocity (or, for a step, the angle) jumps."""
        return tuple(sorted(set(self.times)))

    @property
    def final_angle(self) -> float:
        return self.angles[-1]

    def _segments(self) -> list[tuple[float, float, float]]:
        """(start time, start angle, slope) per segment, in time order."""
        segs = [(-math.inf, self.angles[0], 0.0)]
        for i in range(len(self.times) - 1):
            t0, t1 = self.times[i], self.times[i + 1]
            if t1 > t0:
                slope = (self.angles[i + 1] - self.angles[i]) / (t1 - t0)
                segs.append((t0, self.angles[i], slope))
        segs.append((self.times[-1], self.angles[-1], 0.0))
        return segs

    def segment_at(self, t: float) -> int:
        """Index of the segment in force at ``t`` (right-continuous)."""
        starts = [s[0] for s in self._segments()]
        return bisect.bisect_right(starts, t) - 1

    def evaluate_segment(self, segment: int, t: float) -> tuple[float, float, float]:
        """(angle, velocity, acceleration) of one segment's polynomial at ``t``."""
        t0, q0, slope = self._segments()[segment]
        dt = 0.0 if math.isinf(t0) else t - t0
        return q0 + slope * dt, slope, 0.0

    def evaluate(self, t: float) -> tuple[float, float, float]:
        """(angle, velocity, acceleration) at ``t``, right-continuous."""
        return self.evaluate_segment(self.segment_at(t), t)

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Angle and velocity at each time of ``t`` (vectorized)."""
        q = np.empty_like(t, dtype=float)
        w = np.empty_like(t, dtype=float)
        for i, ti in enumerate(np.asarray(t, dtype=float)):
            q[i], w[i], _ = self.evaluate(ti)
        return q, w


def ramp_move(amplitude: float, start: float, ramp_time: float) -> PiecewiseLinearMotion:
    """The thesis' move: 0 to ``amplitude`` rad over ``ramp_time`` from ``start``.

    ``ramp_time = 0`` gives a step.
    """
    return PiecewiseLinearMotion(times=(start, start + ramp_time), angles=(0.0, amplitude))


_restore_template_scope = fast_template_scope()


@TemplateSystem.define("MotorVelocitySchedule_")
def MotorVelocitySchedule_(T):  # noqa: N802 (Drake template naming)
    class Impl(LeafSystem_[T]):
        """``[omega_m, alpha_m]`` of the current segment, as discrete state.

        Switched by timed unrestricted events at the knots (unrestricted, so a
        plant's per-step mode check, a discrete update, sees the new segment at
        the same instant). The output is a C++ state port: free to evaluate.
        Each knot's rates are computed once, here, so every scalar type
        (float, AutoDiffXd, Expression) switches to the same values.
        """

        def _construct(self, motion: PiecewiseLinearMotion, converter=None) -> None:
            LeafSystem_[T].__init__(self, converter=converter)
            self._motion = motion
            _, w0, a0 = motion.evaluate(0.0)
            self._rates_index = self.DeclareDiscreteState([w0, a0])
            for t in motion.breaks:
                if t >= 0.0:
                    _, w, a = motion.evaluate(t)
                    self.DeclarePeriodicUnrestrictedUpdateEvent(
                        period_sec=_NEVER,
                        offset_sec=t,
                        update=functools.partial(self._on_knot, rates=[T(w), T(a)]),
                    )
            self._rates_port = self.DeclareStateOutputPort("rates", self._rates_index)

        def _construct_copy(self, other, converter=None) -> None:
            Impl._construct(self, other._motion, converter=converter)

        def get_rates_output_port(self):
            return self._rates_port

        def _on_knot(self, context: Context, state: State, rates: list) -> None:
            state.get_mutable_discrete_state(self._rates_index).SetFromVector(rates)

    return Impl


#: the float instantiation
MotorVelocitySchedule = MotorVelocitySchedule_[None]


class PrescribedMotorMotion(Diagram):
    """Outputs ``motor_motion = [theta_m, omega_m, alpha_m]`` of a move.

    A small diagram so that the hot path is all C++: the velocity schedule
    (discrete state switched at the knots), a C++ ``Integrator`` for the
    angle (exact: the velocity is constant within every step), and a
    multiplexer. Angle jumps (steps) are not supported here: a step's angle
    cannot be integrated from its velocity.
    """

    def __init__(self, motion: PiecewiseLinearMotion) -> None:
        super().__init__()
        for a, b, qa, qb in zip(
            motion.times, motion.times[1:], motion.angles, motion.angles[1:], strict=False
        ):
            if a == b and qa != qb:
                raise ValueError(
                    "PrescribedMotorMotion cannot follow a step: give the move a ramp time > 0"
                )
        builder = DiagramBuilder()
        schedule = builder.AddNamedSystem("velocity_schedule", MotorVelocitySchedule(motion))
        angle = builder.AddNamedSystem("angle", Integrator(1))
        self._angle = angle
        self._initial_angle = motion.evaluate(0.0)[0]
        mux = builder.AddNamedSystem("motor_motion", Multiplexer([1, 2]))
        rates = builder.AddNamedSystem("velocity", Demultiplexer([1, 1]))
        builder.Connect(schedule.get_rates_output_port(), rates.get_input_port())
        builder.Connect(rates.get_output_port(0), angle.get_input_port())
        builder.Connect(angle.get_output_port(), mux.get_input_port(0))
        builder.Connect(schedule.get_rates_output_port(), mux.get_input_port(1))
        self._motor_motion_port_index = builder.ExportOutput(mux.get_output_port(), "motor_motion")
        builder.BuildInto(self)
        self._motion = motion

    @property
    def motion(self) -> PiecewiseLinearMotion:
        return self._motion

    def get_motor_motion_output_port(self):
        return self.get_output_port(self._motor_motion_port_index)

    def set_initial_state(self, context: Context) -> None:
        """Start the angle integrator at the move's initial angle."""
        self._angle.set_integral_value(
            self._angle.GetMyMutableContextFromRoot(context), [self._initial_angle]
        )


class MotionReference(LeafSystem):
    """Outputs ``reference = [angle]`` of a move as a plain function of time.

    For *sampled* consumers only (a digital controller reads it at its
    ticks): a step's angle jumps, which a continuous consumer must not see
    inside an integration step (use :class:`PrescribedMotorMotion` there).
    Right-continuous: at a step's time the new angle is read.
    """

    def __init__(self, motion: PiecewiseLinearMotion) -> None:
        super().__init__()
        self._motion = motion
        self._reference_port = self.DeclareVectorOutputPort(
            "reference",
            1,
            self._calc_reference,
            prerequisites_of_calc={self.time_ticket()},
        )

    def get_reference_output_port(self):
        return self._reference_port

    def _calc_reference(self, context: Context, output) -> None:
        output.SetAtIndex(0, self._motion.evaluate(context.get_time())[0])


_restore_template_scope()
