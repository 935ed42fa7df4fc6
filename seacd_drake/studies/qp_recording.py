"""Record the MPC's QPs from a closed-loop run, for replays and comparisons.

A run of the ``mpc`` strategy solves one horizon QP (a few with sign
iterations) in each period that has something to damp. :func:`record_mpc_run`
simulates a scenario and keeps, for every period that solved at least one
QP, the arguments of :meth:`DamperTorqueQp.solve` (state, exogenous inputs,
plan and duals: a replay of the same periods through the project's whole
path) and every QP posed, in the solver's scaled units
(:class:`~seacd_drake.controllers.mpc.qp.RecordedQp`: what another solver
can be given). Used by ``benchmarks/mpc_peers.py`` and the tests that
compare the default solver with a reference solver on the run's own QPs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from seacd_drake.controllers.mpc.qp import DamperTorqueQp, QpSolution, RecordedQp


@dataclass(frozen=True)
class RecordedSolve:
    """One period's call of :meth:`DamperTorqueQp.solve` and its answer."""

    x0: np.ndarray
    w: np.ndarray | None
    plan: np.ndarray | None
    warm_y: np.ndarray | None
    solution: QpSolution


@dataclass
class MpcRecording:
    """What :func:`record_mpc_run` keeps: the run's QP object (its solver
    state is the run's end state), the solving periods' calls, every QP
    posed, and the run's summary."""

    qp: DamperTorqueQp
    solves: list[RecordedSolve]
    qps: list[RecordedQp]
    summary: dict


def _copy(a: np.ndarray | None) -> np.ndarray | None:
    return None if a is None else np.array(a, dtype=float)


def record_mpc_run(scenario) -> MpcRecording:
    """Simulate ``scenario`` with the ``mpc`` strategy and record its QPs.

    The QP object's ``solve`` is wrapped for the duration of the run (the
    class attribute, restored afterwards: not for concurrent runs in one
    process); its ``recorded`` list collects the posed QPs.
    """
    from seacd_drake.simulation.experiment import simulate

    solves: list[RecordedSolve] = []
    qps: list[RecordedQp] = []
    seen: list[DamperTorqueQp] = []
    original = DamperTorqueQp.solve

    def recording_solve(self, x0, w, plan=None, warm_y=None, warm_start=True):
        if not seen:
            seen.append(self)
            self.recorded = qps
        args = (_copy(x0), _copy(w), _copy(plan), _copy(warm_y))
        solution = original(self, x0, w, plan, warm_y, warm_start)
        if solution.solves > 0:
            solves.append(RecordedSolve(*args, solution))
        return solution

    DamperTorqueQp.solve = recording_solve
    try:
        run = simulate(scenario, "mpc")
    finally:
        DamperTorqueQp.solve = original
    if run.status != "ok":
        raise RuntimeError(f"the mpc run failed: {run.error}")
    if not seen:
        raise RuntimeError("the mpc run solved no QP: nothing to record")
    seen[0].recorded = None
    return MpcRecording(seen[0], solves, qps, run.summary())


@dataclass(frozen=True)
class SplitRows:
    """A recorded QP's rows ``l <= A x <= u`` as other solvers take them:
    equalities ``A_eq x = b_eq`` (equal bounds) and inequalities
    ``G x <= h`` (each finite bound once; absent bounds dropped)."""

    A_eq: np.ndarray
    b_eq: np.ndarray
    G: np.ndarray
    h: np.ndarray


def split_rows(A: np.ndarray, l: np.ndarray, u: np.ndarray, infinity: float = 1e30) -> SplitRows:
    """The rows of ``l <= A x <= u`` as equalities and one-sided inequalities
    (bounds at or beyond ``infinity`` are absent)."""
    eq = l == u
    upper = (u < infinity) & ~eq
    lower = (l > -infinity) & ~eq
    return SplitRows(
        A[eq], u[eq], np.vstack([A[upper], -A[lower]]), np.concatenate([u[upper], -l[lower]])
    )
