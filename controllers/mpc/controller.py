"""`MpcDamperController`: a receding-horizon QP chooses the damper torque each period.

Every ``period`` (a periodic *unrestricted* update, like every strategy here,
so the plant's per-step mode check sees the new command at the same
instant) it measures the state, predicts ``N`` periods with a linear model
(:mod:`~seacd_drake.controllers.mpc.model`), solves the QP over the extra
damper torque (:mod:`~seacd_drake.controllers.mpc.qp`), and turns the first
torque into a command the damper can realize:

    level = s*v[0] / (dY + dC*|ebar[0]|),   command = low + level*(high - low)

with ``ebar[0]`` the predicted mean relative velocity over the period (for
a held viscous command the damper's impulse over the period is then exactly
``v[0]*dt``), clipped to [0, 1] and to the effort budget. The plant still
enforces the physics.

* Preview: by default the prediction uses the planned motor motion (the
  information trajectory-aware control uses). ``preview=false``: the motor
  keeps its measured velocity for the current period and then holds.
* Effort budget: the full-damping seconds spent inside the metrics window
  (``damping_effort_s``) are accounted exactly from the applied levels, the
  QP keeps the rest within ``effort_budget``, and the applied level is
  clipped to what is left: the budget is kept by construction.
* Failure: if no QP of the period succeeds (daqp-direct: no certified
  answer and OSQP's fallback failed too; OSQP: not solved, solved
  inaccurately, or stopped by the iteration limit at a nearly feasible
  iterate; e.g. the opt-in wall-clock limit), the command of thesis
  control 1 (bang-bang, crossings sampled at the period, budget clipped)
  is applied for that period and counted.

State (numeric discrete, so a context holds everything the next period
needs): the command; and in one group, read and written once per period,
the effort spent, the fallback's last error and window end, and the plan:
the last solved QP's torques shifted by one period (first sign pattern and
warm start; flagged invalid when no QP was solved, which is the same as a
zero plan and lets the QP skip the prediction at rest). The solver's duals are a cache
(warm-start hint only; they also name the active set the QP tries first).
:meth:`statistics` gives solve times and iterations (a QP the active-set
shortcut answers counts one iteration).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem, State

from seacd_drake.controllers.mpc.model import (
    DamperRange,
    LinearPrediction,
    prescribed_prediction,
)
from seacd_drake.controllers.mpc.qp import DamperTorqueQp, QpWeights, SolverSettings
from seacd_drake.controllers.mpc.statistics import SolveStatistics
from seacd_drake.controllers.strategy_setup import StrategySetup
from seacd_drake.systems.faults import wrap_qp_faults
from seacd_drake.systems.motion import PiecewiseLinearMotion
from seacd_drake.systems.signals import ArmMotorError, MotorMotion


@dataclass(frozen=True)
class EffortWindow:
    """Where the effort budget applies: ``[start, start + length)``."""

    start: float
    length: float
    budget: float  # full-damping seconds; inf: no budget

    def fraction(self, t0: float, dt: float) -> float:
        """Fraction of the period ``[t0, t0 + dt)`` inside the window (exactly
        1 or 0 for a period wholly inside or outside)."""
        end = self.start + self.length
        if t0 >= self.start and t0 + dt <= end:
            return 1.0
        if t0 >= end or t0 + dt <= self.start:
            return 0.0
        inside = min(t0 + dt, end) - max(t0, self.start)
        return min(max(inside / dt, 0.0), 1.0)

    def allows_damping(self, spent: float, fraction: float) -> bool:
        """Whether a period with ``fraction`` of it inside the window may damp
        at all: budget left after ``spent``, or the period wholly outside."""
        return self.budget - spent > 0.0 or fraction == 0.0

    def spend(self, level: float, spent: float, fraction: float, dt: float) -> tuple[float, float]:
        """``level`` clipped to what the budget leaves for a period of ``dt``
        with ``fraction`` of it inside the window, and the effort spent
        after that period (the budget is kept by construction)."""
        left = max(self.budget - spent, 0.0)
        if fraction > 0.0 and left != math.inf:
            level = min(level, left / (fraction * dt))
        return level, spent + level * fraction * dt


@dataclass(frozen=True)
class FallbackLaw:
    """Thesis control 1, sampled: high for ``hold_window`` after a crossing."""

    hold_window: float
    arm_time: float


class MpcDamperController(LeafSystem):
    """Receding-horizon damper control (see module doc).

    Inputs ``arm_motor_error`` = ``[e, edot]`` and ``motor_motion`` =
    ``[thm, wm, am]``; output ``damper_command``.
    """

    def __init__(
        self,
        model: LinearPrediction,
        damper: DamperRange,
        qp: DamperTorqueQp,
        window: EffortWindow,
        fallback: FallbackLaw,
        motion: PiecewiseLinearMotion | None,
    ) -> None:
        super().__init__()
        self._model, self._damper, self._qp = model, damper, qp
        self._window, self._fallback = window, fallback
        self._dt = model.dt
        self._extra_yield = float(damper.extra_yield)
        self._extra_viscous = float(damper.extra_viscous)
        self._N = qp.N
        self._preview = None
        if motion is not None:
            self._preview = (
                np.array(motion.times, dtype=float),
                np.array(motion.angles, dtype=float),
            )
        self._error_port = self.DeclareVectorInputPort(
            "arm_motor_error", BasicVector(ArmMotorError.size)
        )
        self._motor_port = self.DeclareVectorInputPort(
            "motor_motion", BasicVector(MotorMotion.size)
        )
        low = damper.command_low
        self._command_index = self.DeclareDiscreteState([low])
        # one group, read and written once per period (each access of a
        # context's state costs microseconds): [effort spent, fallback's last
        # error, fallback's window end, plan valid, plan: the last solution's
        # torques shifted by one period (N)]
        self._memory_index = self.DeclareDiscreteState(
            np.concatenate([[0.0, 0.0, -math.inf, 0.0], np.zeros(self._N)])
        )
        self._damper_command_port = self.DeclareStateOutputPort(
            "damper_command", self._command_index
        )
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            period_sec=self._dt, offset_sec=0.0, update=self._on_tick
        )
        self.DeclareInitializationPublishEvent(self._on_initialize)
        self._reset_statistics()

    # ---- ports ----
    def get_arm_motor_error_input_port(self):
        return self._error_port

    def get_motor_motion_input_port(self):
        return self._motor_port

    def get_damper_command_output_port(self):
        return self._damper_command_port

    @property
    def qp(self) -> DamperTorqueQp:
        return self._qp

    @property
    def update_period(self) -> float:
        """The command's update period, s: every one ends an integration
        step (``integrator: auto`` chooses its method by it)."""
        return self._dt

    # ---- statistics ----
    def _reset_statistics(self) -> None:
        self._stats = SolveStatistics()
        self._dual = None
        self._qp.reset_warm_start()  # a run does not start from the last run's working set

    def statistics(self) -> dict[str, float | int | None]:
        """Update+solve wall and CPU time (µs) and solver iterations of the
        periods that solved at least one QP (periods with nothing to damp
        skip the QP), fallbacks, and the counts (:class:`SolveStatistics`)."""
        return self._stats.summary()

    def _on_initialize(self, context: Context) -> None:
        self._reset_statistics()

    # ---- prediction inputs ----
    def exogenous(self, t: float, wm_now: float) -> np.ndarray | None:
        """``w`` over the horizon: motor velocity per period (preview or held);
        None when it is zero over the whole horizon (the motor at rest)."""
        N, dt = self._N, self._dt
        column = self._model.motor_velocity_input
        if self._preview is not None:
            times, angles = self._preview
            if not (t < times[-1] and t + N * dt > times[0]):  # the horizon misses the move
                return None
            w = np.zeros((N, self._model.num_inputs))
            grid = t + dt * np.arange(N + 1)
            w[:, column] = np.diff(np.interp(grid, times, angles)) / dt
            return w
        if wm_now == 0.0:
            return None
        w = np.zeros((N, self._model.num_inputs))
        w[0, column] = wm_now
        return w

    # ---- the periodic update ----
    def _on_tick(self, context: Context, state: State) -> None:
        # (the CPU clock is a system call: read outside the wall interval)
        cpu_start = time.process_time()
        start = time.perf_counter()
        t = context.get_time()
        e, edot = self._error_port.Eval(context).tolist()
        wm = self._motor_port.Eval(context).item(1)
        dt = self._dt
        memory = context.get_discrete_state(self._memory_index).get_value()
        spent, last_e, window_end, valid = memory[:4].tolist()
        fraction = self._window.fraction(t, dt)
        plan = dual = None
        if valid > 0.5:
            plan, dual = memory[4:], self._dual
        x0 = np.array([e, edot + wm])
        w = self.exogenous(t, wm)
        if self._window.allows_damping(spent, fraction):
            solution = self._qp.solve(x0, w, plan, dual)
        else:  # budget spent inside the window: only the lowest setting is left
            solution = self._qp.idle(x0, w)
        # the fallback (thesis control 1, sampled) advances every period
        crossed = (last_e < 0.0 <= e) or (last_e > 0.0 >= e)
        if crossed and t >= self._fallback.arm_time:
            window_end = t + self._fallback.hold_window
        memory_out = state.get_mutable_discrete_state(self._memory_index).get_mutable_value()
        if solution.ok:
            s0, v0 = solution.signs.item(0), solution.torque.item(0)
            level = 0.0
            if s0 != 0.0:
                limit = self._extra_yield + self._extra_viscous * abs(solution.edot.item(0))
                level = s0 * v0 / limit if limit > 0.0 else 0.0
            # a plan only from a solved QP: otherwise v = 0, the same as none
            # (and none lets the QP skip the prediction at rest)
            valid = 0.0
            if solution.solves > 0:
                self._qp.shift_into(solution.torque, memory_out[4:])
                valid = 1.0
            self._dual = self._qp.shift_dual(solution)
        else:
            level = 1.0 if t < window_end else 0.0
            self._stats.fallbacks += 1
            memory_out[4:] = 0.0
            valid = 0.0
            self._dual = None
        level, spent = self._window.spend(min(max(level, 0.0), 1.0), spent, fraction, dt)
        memory_out[:4] = (spent, e if e != 0.0 else last_e, window_end, valid)
        state.get_mutable_discrete_state(self._command_index).SetAtIndex(
            0, self._damper.command(level)
        )
        # the wall clock first: the CPU clock (a system call) stays outside it
        wall_us = (time.perf_counter() - start) * 1e6
        self._stats.record(solution, wall_us, (time.process_time() - cpu_start) * 1e6)


# ---------------------------------------------------------------- factory


def _prescribed_model(setup: StrategySetup, damper: DamperRange, dt: float):
    scenario, config = setup.scenario, setup.scenario.mpc
    return prescribed_prediction(
        config.model_inertia(scenario.Jl), config.model_stiffness(scenario.k), damper, dt
    )


#: scenario kind -> prediction model builder
PREDICTION_MODELS = {
    "ideal": _prescribed_model,
    "mr": _prescribed_model,
    "impact": _prescribed_model,
}


def move_cost(
    model: LinearPrediction, motion: PiecewiseLinearMotion, q_error: float, start: float
) -> float:
    """Cost (``sum dt*q*e^2``, to infinity) of the planned move from rest, with
    the damper held as ``model`` has it: the move is previewed period by
    period, then the cost-to-go closes the sum."""
    dt = model.dt
    end = max(motion.times[-1], start) + dt
    grid = start + dt * np.arange(int(math.ceil((end - start) / dt)) + 1)
    wm = np.diff(np.interp(grid, np.array(motion.times), np.array(motion.angles))) / dt
    x = np.zeros(model.num_states)
    w = np.zeros(model.num_inputs)
    total = 0.0
    for velocity in wm:
        w[model.motor_velocity_input] = velocity
        x = model.A @ x + model.W @ w
        total += dt * q_error * float(model.error_row @ x) ** 2
    P = model.cost_to_go(q_error)
    return math.inf if P is None else total + float(x @ P @ x)


def best_constant_level(
    setup: StrategySetup, damper: DamperRange, dt: float, levels: int = 41
) -> float:
    """The constant damping level with the least cost of the planned move:
    the continuation the terminal cost assumes (a design-time choice from
    the nominal move, also for the reactive MPC)."""
    build = PREDICTION_MODELS[setup.scenario.kind]
    q = math.degrees(1.0) ** 2
    best, best_cost = 0.0, math.inf
    for level in np.linspace(0.0, 1.0, levels):
        shifted = DamperRange(
            damper.command_low,
            damper.command_high,
            damper.yield_low + level * damper.extra_yield,
            damper.yield_high,
            damper.viscous_low + level * damper.extra_viscous,
            damper.viscous_high,
        )
        cost = move_cost(build(setup, shifted, dt), setup.motion, q, setup.move_start)
        if cost < best_cost:
            best, best_cost = float(level), cost
    return best


def make_mpc(setup: StrategySetup) -> MpcDamperController:
    """The MPC strategy from the scenario's ``mpc`` fields.

    A scenario without a prediction model here (the test bed: free play, a
    Coulomb caliper behind a rate-limited servo, a PID-driven gearmotor) is
    refused with one line, like every model-based strategy that cannot
    linearize its plant.
    """
    from seacd_drake.analysis.linearization import NotLinearizableError

    scenario = setup.scenario
    config = scenario.mpc
    if scenario.kind not in PREDICTION_MODELS:
        raise NotLinearizableError(
            f"strategy 'mpc' has no prediction model for scenario {scenario.kind!r} "
            f"(it has one for {', '.join(PREDICTION_MODELS)})"
        )
    if config is None:
        raise ValueError(
            f"strategy 'mpc' is not available for scenario {scenario.kind!r}: it has no mpc fields"
        )
    damper = DamperRange.from_law(setup.damper, setup.command_low, setup.command_high)
    dt = config.mpc_period
    model = PREDICTION_MODELS[scenario.kind](setup, damper, dt)
    terminal = {
        "best-constant": lambda: best_constant_level(setup, damper, dt),
        "locked": lambda: 1.0,
        "passive": lambda: 0.0,
        "none": lambda: None,
    }[config.terminal_cost]()
    move = abs(math.radians(scenario.move.move_deg)) or 1.0
    qp = DamperTorqueQp(
        model,
        damper,
        config.horizon,
        QpWeights(
            error=config.error_weight + config.tracking_weight,
            damping=config.damping_weight,
            terminal_level=terminal,
        ),
        torque_scale=config.model_stiffness(scenario.k) * move,
        settings=SolverSettings(
            backend=config.qp_solver,
            max_iter=config.max_iter,
            tolerance=config.qp_tolerance,
            time_limit=config.solve_time_limit,
            sign_iterations=config.sign_iterations,
            active_set_guess=config.qp_active_set,
        ),
    )
    budget = config.effort_budget if config.effort_budget > 0 else math.inf
    window = EffortWindow(setup.move_start, scenario.simulation.metrics_window, budget)
    p = setup.params
    fallback = FallbackLaw(p.hold_window, setup.move_start + p.arm_delay)
    motion = setup.motion if config.preview else None
    qp = wrap_qp_faults(qp, scenario.faults)  # a selected QP fault
    return MpcDamperController(model, damper, qp, window, fallback, motion)
