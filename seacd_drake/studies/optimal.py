"""The offline optimal damping schedule: the bound a causal strategy is measured against.

Full knowledge, whole window: over the metrics window after the move
starts (4 s), choose the damping level ``lam_i`` in [0, 1] (command
``low + lam_i*(high - low)``) on a uniform grid of ``step`` seconds to
minimize the ISE of the arm-motor error, with the total damping effort
``sum step*lam_i`` (the ``damping_effort_s`` metric) within the budget.

Direct transcription with Drake's ``MathematicalProgram``: states
``[e_i, wl_i]`` at the knots, the prescribed motor velocity (constant on
each interval, the interval mean) as data, so no time enters the dynamics;
trapezoidal collocation (second order; for the viscous damper it is
bilinear in ``(lam, wl)``, so each defect is a quadratic constraint); the
ISE by the trapezoid rule; solved by IPOPT (or SNOPT) from several starts.
Every start's schedule is then simulated through the real diagram
(:mod:`~seacd_drake.controllers.playback`) and measured by the same
metrics as every strategy; the best measured ISE within the budget wins.
After the window the damper is released.

Only the ideal scenario (prescribed motion, viscous damper) is transcribed
here.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from pydrake.solvers import (
    IpoptSolver,
    MathematicalProgram,
    QuadraticConstraint,
    SnoptSolver,
    SolverOptions,
)

from seacd_drake.controllers.playback import registered_strategy, schedule_factory
from seacd_drake.simulation.experiment import RunResult, simulate

#: scenario kinds with a transcription
SUPPORTED = ("ideal",)


@dataclass
class TranscriptionResult:
    """One start of the transcription."""

    start: str
    levels: np.ndarray
    ise: float  # transcribed ISE, deg²·s
    effort: float  # s
    success: bool
    solver_status: str
    solve_s: float


@dataclass
class OptimalResult:
    """The best measured schedule and every start."""

    run: RunResult
    best: TranscriptionResult
    starts: list[TranscriptionResult] = field(default_factory=list)
    step: float = 0.0

    def summary(self) -> dict:
        out = self.run.summary()
        out["strategy"] = "optimal"
        out.update(
            {
                "optimal_ise_transcribed_deg2s": self.best.ise,
                "optimal_best_start": self.best.start,
                "optimal_starts": len(self.starts),
                "optimal_step_s": self.step,
                "optimal_solve_s": sum(s.solve_s for s in self.starts),
                "optimal_solver_status": self.best.solver_status,
            }
        )
        return out


@dataclass(frozen=True)
class _Problem:
    Jl: float
    k: float
    b_low: float
    b_span: float
    step: float
    wm: np.ndarray  # motor velocity per interval
    budget: float  # inf: none

    @property
    def n(self) -> int:
        return self.wm.size


def _problem(scenario, step: float) -> _Problem:
    if scenario.kind not in SUPPORTED:
        raise ValueError(
            f"scenario = {scenario.kind!r} has no optimal transcription: accepted "
            + ", ".join(SUPPORTED)
        )
    low, high = scenario.command_range()
    motion = scenario.move.motion()
    t0 = scenario.move.move_start
    n = int(round(scenario.simulation.metrics_window / step))
    grid = t0 + step * np.arange(n + 1)
    wm = np.diff(np.interp(grid, np.array(motion.times), np.array(motion.angles))) / step
    budget = scenario.mpc.effort_budget
    return _Problem(
        scenario.Jl, scenario.k, low, high - low, step, wm, budget if budget > 0 else math.inf
    )


def _trapezoid_step(p: _Problem, x: np.ndarray, level: float, i: int) -> np.ndarray:
    """One interval of the transcription's own dynamics, x = [e, wl]."""
    h = p.step
    b = p.b_low + p.b_span * level
    A = np.array([[0.0, 1.0], [-p.k / p.Jl, -b / p.Jl]])
    c = np.array([-p.wm[i], b * p.wm[i] / p.Jl])
    return np.linalg.solve(np.eye(2) - 0.5 * h * A, (np.eye(2) + 0.5 * h * A) @ x + h * c)


def _simulate_levels(p: _Problem, levels: np.ndarray) -> np.ndarray:
    """States at the knots under ``levels`` (from rest)."""
    x = np.zeros((p.n + 1, 2))
    for i in range(p.n):
        x[i + 1] = _trapezoid_step(p, x[i], levels[i], i)
    return x


def _ise(p: _Problem, e: np.ndarray) -> float:
    return float(math.degrees(1.0) ** 2 * 0.5 * p.step * np.sum(e[:-1] ** 2 + e[1:] ** 2))


def _fit_budget(p: _Problem, levels: np.ndarray) -> np.ndarray:
    effort = p.step * float(np.sum(levels))
    if effort > p.budget:
        levels = levels * (p.budget / effort)
    return np.clip(levels, 0.0, 1.0)


def _starts(p: _Problem, hold_window: float) -> dict[str, np.ndarray]:
    """Initial schedules: front-loaded, uniform, control-1-like, passive."""
    n, h = p.n, p.step
    full = min(p.budget, n * h)
    front = np.zeros(n)
    front[: int(full / h)] = 1.0
    uniform = np.full(n, min(1.0, full / (n * h)))
    # control 1: high for hold_window after each zero crossing of e
    levels = np.zeros(n)
    x = np.zeros(2)
    hold_until = -1.0
    for i in range(n):
        levels[i] = 1.0 if i * h < hold_until else 0.0
        x_next = _trapezoid_step(p, x, levels[i], i)
        if (x[0] < 0.0 <= x_next[0] or x[0] > 0.0 >= x_next[0]) and i * h > 0.1:
            hold_until = (i + 1) * h + hold_window
        x = x_next
    starts = {
        "front-loaded": front,
        "uniform": uniform,
        "control-1": levels,
        "passive": np.zeros(n),
    }
    return {name: _fit_budget(p, lv) for name, lv in starts.items()}


class Transcription(NamedTuple):
    """One start's solve: the damping levels, their ISE (deg²·s), whether the
    solver succeeded, its status text and its wall time, s."""

    levels: np.ndarray
    ise: float
    success: bool
    status: str
    wall_s: float


def transcribe(
    p: _Problem, initial_levels: np.ndarray, solver_name: str = "ipopt", max_iter: int = 3000
) -> Transcription:
    """Solve the transcription from one start."""
    n, h = p.n, p.step
    prog = MathematicalProgram()
    e = prog.NewContinuousVariables(n + 1, "e")
    wl = prog.NewContinuousVariables(n + 1, "wl")
    lam = prog.NewContinuousVariables(n, "lam")
    prog.AddBoundingBoxConstraint(0.0, 1.0, lam)
    prog.AddBoundingBoxConstraint(0.0, 0.0, np.array([e[0], wl[0]]))
    g = 0.5 * h
    for i in range(n):
        # e defect (linear): e1 - e0 - g*(wl0 + wl1 - 2 wm) = 0
        prog.AddLinearEqualityConstraint(
            np.array([[-1.0, 1.0, -g, -g]]),
            np.array([-2.0 * g * p.wm[i]]),
            np.array([e[i], e[i + 1], wl[i], wl[i + 1]]),
        )
        # wl defect: wl1 - wl0 + g/Jl*(k(e0 + e1) + b(lam)(wl0 + wl1 - 2 wm)) = 0
        c = g / p.Jl
        vars_ = np.array([wl[i], wl[i + 1], e[i], e[i + 1], lam[i]])
        Q = np.zeros((5, 5))
        Q[0, 4] = Q[4, 0] = c * p.b_span
        Q[1, 4] = Q[4, 1] = c * p.b_span
        b = np.array(
            [-1.0 + c * p.b_low, 1.0 + c * p.b_low, c * p.k, c * p.k, -2.0 * c * p.b_span * p.wm[i]]
        )
        rhs = 2.0 * c * p.b_low * p.wm[i]
        prog.AddQuadraticConstraint(
            Q, b, rhs, rhs, vars_, QuadraticConstraint.HessianType.kIndefinite
        )
    weights = np.full(n + 1, h)
    weights[[0, -1]] = 0.5 * h
    scale = math.degrees(1.0) ** 2
    prog.AddQuadraticCost(np.diag(2.0 * scale * weights), np.zeros(n + 1), e, is_convex=True)
    if math.isfinite(p.budget):
        prog.AddLinearConstraint(np.full((1, n), h), np.array([-np.inf]), np.array([p.budget]), lam)
    x0 = _simulate_levels(p, initial_levels)
    prog.SetInitialGuess(e, x0[:, 0])
    prog.SetInitialGuess(wl, x0[:, 1])
    prog.SetInitialGuess(lam, initial_levels)
    options = SolverOptions()
    if solver_name == "ipopt":
        solver = IpoptSolver()
        options.SetOption(solver.solver_id(), "print_level", 0)
        options.SetOption(solver.solver_id(), "max_iter", max_iter)
        options.SetOption(solver.solver_id(), "tol", 1e-9)
    else:
        solver = SnoptSolver()
        options.SetOption(solver.solver_id(), "Major iterations limit", max_iter)
    start = time.perf_counter()
    result = solver.Solve(prog, None, options)
    elapsed = time.perf_counter() - start
    levels = np.clip(result.GetSolution(lam), 0.0, 1.0)
    levels = _fit_budget(p, levels)
    ise = _ise(p, _simulate_levels(p, levels)[:, 0])
    status = str(result.get_solution_result()).rsplit(".", 1)[-1]
    return Transcription(levels, ise, bool(result.is_success()), status, elapsed)


def optimal_schedule(
    scenario, step: float = 2e-3, solver_name: str = "ipopt", progress=None
) -> OptimalResult:
    """Transcribe from every start, measure every schedule, keep the best."""
    p = _problem(scenario, step)
    low = scenario.command_range()[0]
    t0 = scenario.move.move_start
    results: list[TranscriptionResult] = []
    best_run: RunResult | None = None
    best: TranscriptionResult | None = None
    budget = p.budget
    for name, initial in _starts(p, scenario.control.hold_window).items():
        if progress:
            progress(f"optimal: start {name!r}")
        levels, ise, ok, status, elapsed = transcribe(p, initial, solver_name)
        trial = TranscriptionResult(
            name, levels, ise, step * float(np.sum(levels)), ok, status, elapsed
        )
        results.append(trial)
        commands = low + p.b_span * levels
        with registered_strategy("optimal", schedule_factory(t0, step, commands)):
            run = simulate(scenario, "optimal")
        measured = run.metrics.get("ise_deg2s")
        effort = run.metrics.get("damping_effort_s")
        within = effort is not None and effort <= budget * (1 + 1e-9) + 1e-12
        if (
            run.status == "ok"
            and measured is not None
            and within
            and (best_run is None or measured < best_run.metrics["ise_deg2s"])
        ):
            best_run, best = run, trial
    if best_run is None:
        raise RuntimeError("no start of the optimal transcription gave a valid run")
    return OptimalResult(best_run, best, results, step)
