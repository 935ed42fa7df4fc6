"""Lesson: optimize the damper schedule with Drake's DirectCollocation.

``DirectCollocation`` hands the dynamics only a state and an input, never
the time, but the ideal scenario's motor follows a *timed* move. So the move
becomes part of the state: a tiny ``MoveClock`` system integrates a clock
``c`` (dc/dt = 1) and outputs the motor motion of the move at ``c``; the
real ``SeaPlant`` reads it. The diagram (clock -> plant) has one input left,
the damper coefficient ``b``, and is AutoDiff-convertible, which is all
``DirectCollocation`` needs.

Problem: minimize the ISE of the arm-motor error (deg²·s) from just before
the move to ``HORIZON`` after it, with ``b`` in ``[b0, b0 + b_high]`` and a
damping budget ``integral (b - b0)/b_high dt <= BUDGET`` (the effort of the
thesis' control 1). Then the schedule is played back in the ordinary
simulator (exact ramp, error-controlled integration) and both ISEs printed:
they agree to the transcription's accuracy.

    python examples/damper_schedule_collocation.py   # SEACD_EXAMPLE_QUICK=1: short
"""

from __future__ import annotations

import math
import os

import numpy as np
from pydrake.planning import DirectCollocation
from pydrake.solvers import Solve
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector_, DiagramBuilder, DiagramBuilder_, LeafSystem_
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
from pydrake.systems.scalar_conversion import TemplateSystem
from pydrake.trajectories import PiecewisePolynomial
from scipy.integrate import trapezoid

from seacd_drake.systems.dampers import ViscousDamper
from seacd_drake.systems.motion import PrescribedMotorMotion, ramp_move
from seacd_drake.systems.plant import SeaPlant

JL, K, B0, B_HIGH = 5.0, 80.0, 2.0, 50.0
MOVE, START, RAMP = math.radians(120.0), 1.0, 0.02
BUDGET = 2.0  # s of full damping (0.3 s in the quick run's 1 s horizon)


@TemplateSystem.define("MoveClock_")
def MoveClock_(T):  # noqa: N802 (Drake template naming)
    class Impl(LeafSystem_[T]):
        """State ``c`` (a clock); output the ramp move's [thm, wm, am] at ``c``."""

        def _construct(self, converter=None):
            LeafSystem_[T].__init__(self, converter=converter)
            self.DeclareContinuousState(1)
            self.DeclareVectorOutputPort("motor_motion", BasicVector_[T](3), self._calc)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, converter=converter)

        def DoCalcTimeDerivatives(self, context, derivatives):
            derivatives.get_mutable_vector().SetAtIndex(0, 1.0)

        def _calc(self, context, output):
            c = context.get_continuous_state_vector().GetAtIndex(0)
            rate = MOVE / RAMP
            if c < START:
                output.SetFromVector([0.0 * c, 0.0 * c, 0.0 * c])
            elif c < START + RAMP:
                output.SetFromVector([rate * (c - START), 0.0 * c + rate, 0.0 * c])
            else:
                output.SetFromVector([0.0 * c + MOVE, 0.0 * c, 0.0 * c])

    return Impl


def clocked_plant():
    """Diagram: MoveClock -> SeaPlant; input ``damper_command``; state [e, wl, c]."""
    builder = DiagramBuilder_[float]()
    clock = builder.AddSystem(MoveClock_[None]())
    plant = builder.AddSystem(SeaPlant(ViscousDamper(B0, B_HIGH), JL, K))
    builder.Connect(clock.get_output_port(), plant.get_motor_motion_input_port())
    builder.ExportInput(plant.get_damper_command_input_port(), "damper_command")
    zero = builder.AddSystem(_zero_torque())
    builder.Connect(zero.get_output_port(), plant.get_external_torque_input_port())
    return builder.Build()


def _zero_torque():
    from pydrake.systems.primitives import ConstantVectorSource

    return ConstantVectorSource([0.0])


def optimize(t0: float, t1: float, h: float, budget: float = BUDGET):
    """(times, b schedule, ISE in deg²·s) from DirectCollocation."""
    system = clocked_plant()
    context = system.CreateDefaultContext()
    n = int(round((t1 - t0) / h)) + 1
    dircol = DirectCollocation(
        system, context, num_time_samples=n, minimum_time_step=h, maximum_time_step=h
    )
    prog = dircol.prog()
    # state order follows the diagram's subsystems: clock c, then plant [e, wl]
    e = dircol.state()[1]
    b = dircol.input()[0]
    prog.AddBoundingBoxConstraint([t0, 0.0, 0.0], [t0, 0.0, 0.0], dircol.initial_state())
    dircol.AddConstraintToAllKnotPoints(B0 <= b)
    dircol.AddConstraintToAllKnotPoints(b <= B0 + B_HIGH)
    dircol.AddRunningCost(math.degrees(1.0) ** 2 * e * e)
    u = np.array([dircol.input(i)[0] for i in range(n)])  # b at each knot
    weights = np.full(n, h)
    weights[[0, -1]] = h / 2  # trapezoid, as the effort metric integrates
    prog.AddLinearConstraint(weights @ ((u - B0) / B_HIGH) <= budget)
    # initial guess: damping spread evenly over the budget, states from rest
    level = min(1.0, budget / (t1 - t0))
    prog.SetInitialGuess(u, np.full(n, B0 + level * B_HIGH))
    times = t0 + h * np.arange(n)
    guess = np.vstack([times, np.zeros(n), np.zeros(n)])
    dircol.SetInitialTrajectory(
        PiecewisePolynomial(), PiecewisePolynomial.FirstOrderHold(times, guess)
    )
    result = Solve(prog)
    if not result.is_success():
        raise RuntimeError(f"DirectCollocation failed: {result.get_solution_result()}")
    schedule = result.GetSolution(u)
    return times, schedule, float(result.get_optimal_cost())


def play_back(times: np.ndarray, schedule: np.ndarray, t1: float) -> float:
    """ISE (deg²·s) of the schedule in the ordinary simulator, exact ramp."""
    builder = DiagramBuilder()
    plant = builder.AddSystem(SeaPlant(ViscousDamper(B0, B_HIGH), JL, K))
    motor = builder.AddSystem(PrescribedMotorMotion(ramp_move(MOVE, START, RAMP)))
    command = builder.AddSystem(
        TrajectorySource(PiecewisePolynomial.FirstOrderHold(times, schedule.reshape(1, -1)))
    )
    builder.Connect(motor.get_motor_motion_output_port(), plant.get_motor_motion_input_port())
    builder.Connect(command.get_output_port(), plant.get_damper_command_input_port())
    zero = builder.AddSystem(_zero_torque())
    builder.Connect(zero.get_output_port(), plant.get_external_torque_input_port())
    log = LogVectorOutput(plant.get_arm_motor_error_output_port(), builder, 1e-4)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    motor.set_initial_state(root)
    simulator.get_mutable_integrator().set_target_accuracy(1e-9)
    simulator.AdvanceTo(t1)
    data = log.FindLog(simulator.get_context())
    t, e = data.sample_times(), data.data()[0]
    keep = t >= times[0]
    return float(trapezoid(np.degrees(e[keep]) ** 2, t[keep]))


def main() -> None:
    quick = os.environ.get("SEACD_EXAMPLE_QUICK") == "1"
    horizon, h, budget = (1.0, 0.01, 0.3) if quick else (4.0, 0.005, BUDGET)
    t0, t1 = START - 0.05, START + horizon
    times, schedule, ise = optimize(t0, t1, h, budget)
    effort = trapezoid((schedule - B0) / B_HIGH, times)
    print(
        f"DirectCollocation: {times.size} knots, h = {h * 1e3:g} ms, "
        f"ISE {ise:.1f} deg²·s, effort {effort:.3f} s (budget {budget:g} s)"
    )
    high = times[(schedule - B0) / B_HIGH > 0.5]
    if high.size:
        print(
            f"  damping high (> half) from t = {high[0]:.3f} s to {high[-1]:.3f} s, "
            f"{np.count_nonzero(np.diff((schedule - B0) / B_HIGH > 0.5))} switches"
        )
    print(f"played back in the simulator: ISE {play_back(times, schedule, t1):.1f} deg²·s")


if __name__ == "__main__":
    main()
