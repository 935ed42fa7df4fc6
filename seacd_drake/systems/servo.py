"""The hobby servo that pulls the caliper lever, and the lever's force map.

A Hitec HS-485HB moves 60° in 0.2 s: the lever angle slews at a constant
``rate`` towards the commanded position and then holds it. A hobby servo
takes a new position only with each pulse of its PWM frame (20 ms for the
standard 50 Hz frame), here on the controller's clock: a frame every
``frame_ticks`` ticks, at the tick ``frame_phase``; ``dead_time`` adds a pure delay (the PC-to-servo
chain) in whole frames. The steel cable turns the lever angle into the
caliper's normal force (the damper command of the plant)::

    Fn = Fn_max * clip(angle / full_angle, 0, 1) ** exponent

(0 = just open, the pads barely touching; ``full_angle``, about 60°, = fully
clamped; the exponent > 1 is the pads' and the cable's progressive
stiffness). The exponent is calibrated, not measured.

State: continuous lever angle; discrete ``[target, direction]`` and the
dead-time register. The servo's frame is a periodic unrestricted update
(project convention); a witness stops the slew exactly at the target.
Outputs read only state: ``lever_angle`` (a state port) and
``normal_force``.

:class:`CompiledCaliperServo` (the test bed's) is the same servo with the
slew as a straight line between events instead of a continuous state, and
the angle and the force evaluated in C++ (see its docstring).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.symbolic import Expression, Variable
from pydrake.symbolic import max as symbolic_max
from pydrake.symbolic import min as symbolic_min
from pydrake.symbolic import pow as symbolic_pow
from pydrake.systems.framework import (
    BasicVector,
    Context,
    Diagram,
    DiagramBuilder,
    LeafSystem,
    State,
    UnrestrictedUpdateEvent,
    WitnessFunctionDirection,
)
from pydrake.systems.primitives import Demultiplexer, SymbolicVectorSystem

from seacd_drake.systems.plant import DamperCommandError

#: the slew ends this far before the target (then snaps onto it), rad. A full
#: travel lasts a whole number of controller ticks, so the exact arrival
#: would coincide with a tick up to round-off: Drake cannot isolate a
#: witness zero that close to a timed event (its bisection runs into t + h
#: == t and aborts). 1e-9 rad is 2e-10 s of slew, far inside any tolerance.
ARRIVAL_MARGIN = 1e-9


class LeverForceMap:
    """Lever angle (rad) to caliper normal force (N); see module doc."""

    def __init__(self, full_angle: float, max_force: float, exponent: float) -> None:
        if not (math.isfinite(full_angle) and full_angle > 0):
            raise ValueError(f"full_angle = {full_angle} is out of range: accepted > 0 rad")
        if not (math.isfinite(max_force) and max_force >= 0):
            raise ValueError(f"max_force = {max_force} is out of range: accepted >= 0 N")
        if not (math.isfinite(exponent) and exponent > 0):
            raise ValueError(f"exponent = {exponent} is out of range: accepted > 0")
        self.full_angle = float(full_angle)
        self.max_force = float(max_force)
        self.exponent = float(exponent)

    def __call__(self, angle: float) -> float:
        s = min(max(angle / self.full_angle, 0.0), 1.0)
        return self.max_force * s**self.exponent

    def expression(self, angle: Expression) -> Expression:
        """The map of a symbolic lever angle (what the C++ systems evaluate)."""
        s = symbolic_min(symbolic_max(angle / self.full_angle, 0.0), 1.0)
        return self.max_force * symbolic_pow(s, self.exponent)

    def compiled_system(self) -> SymbolicVectorSystem:
        """The map as a C++ ``SymbolicVectorSystem``: input lever angle (rad),
        output normal force (N); no Python runs when it is evaluated (the
        plant reads the force at every derivative evaluation). It carries
        one constant state (``dz/dt = 0``): Drake's ``SymbolicVectorSystem``
        cannot be stateless in a diagram with continuous state."""
        angle, z = Variable("lever_angle"), Variable("z")
        return SymbolicVectorSystem(
            state=[z], dynamics=[0.0 * z], input=[angle], output=[self.expression(angle)]
        )


class _ServoFrames(LeafSystem):
    """The servo's PWM frames, dead-time register and arrival witness; the
    subclasses say how the lever angle is integrated (``_angle``,
    ``_set_angle``). Input ``lever_command`` (rad)."""

    def __init__(
        self,
        rate: float,
        force_map: LeverForceMap,
        frame_period: float = 0.02,
        dead_time: float = 0.0,
        clock_period: float | None = None,
        frame_phase: int = 0,
    ) -> None:
        super().__init__()
        if not (math.isfinite(rate) and rate > 0):
            raise ValueError(f"rate = {rate} is out of range: accepted > 0 rad/s")
        if not (math.isfinite(frame_period) and frame_period > 0):
            raise ValueError(f"frame_period = {frame_period} is out of range: accepted > 0 s")
        if not (math.isfinite(dead_time) and dead_time >= 0):
            raise ValueError(f"dead_time = {dead_time} is out of range: accepted >= 0 s")
        clock = float(frame_period if clock_period is None else clock_period)
        ticks = round(frame_period / clock)
        if not (clock > 0 and ticks >= 1 and abs(ticks * clock - frame_period) < 1e-9):
            raise ValueError(
                f"frame_period = {frame_period} is out of range: accepted a "
                f"whole multiple of the clock period {clock}"
            )
        self.rate = float(rate)
        self.force_map = force_map
        self.frame_period = float(frame_period)
        self.clock_period = clock
        #: clock ticks per PWM frame, and the tick (mod that) on which frames fall
        self.frame_ticks = int(ticks)
        self.frame_phase = int(frame_phase) % self.frame_ticks
        #: whole frames of dead time (rounded: the servo acts only at frames)
        self.delay_frames = int(round(dead_time / frame_period))
        self._command_port = self.DeclareVectorInputPort("lever_command", BasicVector(1))
        #: [target angle, slew direction (+1, -1, 0 at rest)]
        self._motion_index = self.DeclareDiscreteState(2)
        self._register_index = None
        if self.delay_frames > 0:
            self._register_index = self.DeclareDiscreteState(self.delay_frames)
        # The servo runs on the controller's clock (same period, offset 0), so
        # its frames fall on exactly the same floating-point times as the
        # controller's ticks: two event grids that agree only up to round-off
        # would make Drake take steps of one ulp between "simultaneous" events.
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            period_sec=self.clock_period, offset_sec=0.0, update=self._on_tick
        )
        self._arrival_witness = self.MakeWitnessFunction(
            "servo reaches its target",
            WitnessFunctionDirection.kPositiveThenNonPositive,
            self._calc_remaining,
            UnrestrictedUpdateEvent(self._on_arrival),
        )

    def get_lever_command_input_port(self):
        return self._command_port

    def set_initial_state(self, context: Context, angle: float) -> None:
        """At rest at ``angle``, with every queued command equal to it."""
        context.SetDiscreteState(self._motion_index, [angle, 0.0])
        if self._register_index is not None:
            context.SetDiscreteState(self._register_index, np.full(self.delay_frames, angle))

    # ---- the lever angle (subclasses) ----
    def _angle(self, context: Context) -> float:
        raise NotImplementedError

    def _set_angle(self, context: Context, state: State, angle: float, direction: float) -> None:
        """At an event: the lever is at ``angle`` and slews in ``direction`` from now."""
        raise NotImplementedError

    # ---- frames and arrival ----
    def DoGetWitnessFunctions(self, context: Context):
        if context.get_discrete_state(self._motion_index).GetAtIndex(1) != 0.0:
            return [self._arrival_witness]
        return []

    def _calc_remaining(self, context: Context) -> float:
        target, direction = context.get_discrete_state(self._motion_index).value()
        return (target - self._angle(context)) * direction - ARRIVAL_MARGIN

    def _on_tick(self, context: Context, state: State) -> None:
        tick = int(round(context.get_time() / self.clock_period))
        if tick % self.frame_ticks == self.frame_phase:
            self._on_frame(context, state)

    def _on_frame(self, context: Context, state: State) -> None:
        """A PWM frame: the servo takes the (delayed) command as its target."""
        command = self._command_port.Eval(context)[0]
        if command != command:  # NaN: the damper's input on the test bed
            raise DamperCommandError(
                f"lever_command is NaN at t = {context.get_time():.6f} s: "
                "the strategy produced no number"
            )
        if self._register_index is not None:
            queue = context.get_discrete_state(self._register_index).value()
            target = float(queue[0])
            state.get_mutable_discrete_state(self._register_index).SetFromVector(
                np.append(queue[1:], command)
            )
        else:
            target = command
        angle = self._angle(context)
        gap = target - angle
        direction = 0.0 if abs(gap) <= ARRIVAL_MARGIN else math.copysign(1.0, gap)
        self._set_angle(context, state, target if direction == 0.0 else angle, direction)
        state.get_mutable_discrete_state(self._motion_index).SetFromVector([target, direction])

    def _on_arrival(self, context: Context, event, state: State) -> None:
        target = context.get_discrete_state(self._motion_index).GetAtIndex(0)
        self._set_angle(context, state, target, 0.0)
        state.get_mutable_discrete_state(self._motion_index).SetAtIndex(1, 0.0)


class CaliperServo(_ServoFrames):
    """Input ``lever_command`` (rad); outputs ``lever_angle`` and ``normal_force``.

    The lever angle is a continuous state, integrated with the rest."""

    def __init__(
        self,
        rate: float,
        force_map: LeverForceMap,
        frame_period: float = 0.02,
        dead_time: float = 0.0,
        clock_period: float | None = None,
        frame_phase: int = 0,
    ) -> None:
        super().__init__(rate, force_map, frame_period, dead_time, clock_period, frame_phase)
        self._angle_index = self.DeclareContinuousState(1)
        self._angle_port = self.DeclareStateOutputPort("lever_angle", self._angle_index)
        self._force_port = self.DeclareVectorOutputPort(
            "normal_force",
            BasicVector(1),
            self._calc_normal_force,
            prerequisites_of_calc={self.all_state_ticket()},
        )

    # ---- ports ----
    def get_lever_angle_output_port(self):
        return self._angle_port

    def get_normal_force_output_port(self):
        return self._force_port

    def set_initial_state(self, context: Context, angle: float) -> None:
        """At rest at ``angle``, with every queued command equal to it."""
        context.SetContinuousState([angle])
        super().set_initial_state(context, angle)

    # ---- dynamics ----
    def _angle(self, context: Context) -> float:
        return context.get_continuous_state_vector().GetAtIndex(0)

    def _set_angle(self, context: Context, state: State, angle: float, direction: float) -> None:
        if direction == 0.0:
            state.get_mutable_continuous_state().get_mutable_vector().SetAtIndex(0, angle)

    def DoCalcTimeDerivatives(self, context: Context, derivatives) -> None:
        direction = context.get_discrete_state(self._motion_index).GetAtIndex(1)
        derivatives.get_mutable_vector().SetAtIndex(0, self.rate * direction)

    def _calc_normal_force(self, context: Context, output) -> None:
        output.SetAtIndex(0, self.force_map(self._angle(context)))


class _SlewSchedule(_ServoFrames):
    """The frames of :class:`CompiledCaliperServo`: no continuous state; the
    slew in force, ``[start angle, slope, start time]``, is a discrete state
    (output ``slew``), and the angle ``start + slope * (t - start time)``."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._slew_index = self.DeclareDiscreteState(3)
        self._slew_port = self.DeclareStateOutputPort("slew", self._slew_index)

    def get_slew_output_port(self):
        return self._slew_port

    def set_initial_state(self, context: Context, angle: float) -> None:
        context.SetDiscreteState(self._slew_index, [angle, 0.0, context.get_time()])
        super().set_initial_state(context, angle)

    def _angle(self, context: Context) -> float:
        start, slope, t0 = context.get_discrete_state(self._slew_index).value().tolist()
        return start + slope * (context.get_time() - t0)

    def _set_angle(self, context: Context, state: State, angle: float, direction: float) -> None:
        state.get_mutable_discrete_state(self._slew_index).SetFromVector(
            [angle, self.rate * direction, context.get_time()]
        )


class CompiledCaliperServo(Diagram):
    """:class:`CaliperServo` whose lever angle and normal force are computed
    in C++: the slew is a straight line between events (constant rate), so
    nothing needs integrating. The frames, the dead time and the arrival
    witness are :class:`CaliperServo`'s (a Python system that acts only at
    events); a ``SymbolicVectorSystem`` of time makes ``lever_angle = start
    + slope * (t - start time)`` and the force map of it, which the plant
    reads at every derivative evaluation without calling Python (the Python
    servo's derivative and force callbacks were one evaluation callback in
    five). Same ports, ``set_initial_state`` and attributes.
    """

    def __init__(
        self,
        rate: float,
        force_map: LeverForceMap,
        frame_period: float = 0.02,
        dead_time: float = 0.0,
        clock_period: float | None = None,
        frame_phase: int = 0,
    ) -> None:
        super().__init__()
        frames = _SlewSchedule(rate, force_map, frame_period, dead_time, clock_period, frame_phase)
        for name in ("rate", "force_map", "frame_period", "clock_period", "frame_ticks"):
            setattr(self, name, getattr(frames, name))
        self.frame_phase, self.delay_frames = frames.frame_phase, frames.delay_frames
        self._frames = frames
        t, z = Variable("t"), Variable("z")
        start, slope, t0 = (Variable(name) for name in ("start", "slope", "t0"))
        angle = start + slope * (t - t0)
        force = force_map.expression(angle)
        builder = DiagramBuilder()
        builder.AddNamedSystem("frames", frames)
        lever = builder.AddNamedSystem(
            "lever",
            SymbolicVectorSystem(
                time=t,
                state=[z],
                dynamics=[0.0 * z],
                input=[start, slope, t0],
                output=[angle, force],
            ),
        )
        split = builder.AddNamedSystem("lever_outputs", Demultiplexer([1, 1]))
        builder.Connect(frames.get_slew_output_port(), lever.get_input_port())
        builder.Connect(lever.get_output_port(), split.get_input_port())
        self._command_index = builder.ExportInput(
            frames.get_lever_command_input_port(), "lever_command"
        )
        self._angle_index = builder.ExportOutput(split.get_output_port(0), "lever_angle")
        self._force_index = builder.ExportOutput(split.get_output_port(1), "normal_force")
        builder.BuildInto(self)

    def get_lever_command_input_port(self):
        return self.get_input_port(self._command_index)

    def get_lever_angle_output_port(self):
        return self.get_output_port(self._angle_index)

    def get_normal_force_output_port(self):
        return self.get_output_port(self._force_index)

    def set_initial_state(self, context: Context, angle: float) -> None:
        """At rest at ``angle`` (``context`` is this diagram's), every queued
        command equal to it."""
        self._frames.set_initial_state(
            self.GetMutableSubsystemContext(self._frames, context), angle
        )
