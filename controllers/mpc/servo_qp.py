"""The test-bed MPC's QP: the caliper lever over the horizon, servo-limited.

Decision: the lever level ``lam[k]`` in [0, 1] for each period. The servo
allows a set of linear constraints on it exactly (the levels in its
pipeline fixed, ``|lam[k] - lam[k-1]| <= step``), and the friction follows
from the lever and the predicted motion
(:mod:`~seacd_drake.controllers.mpc.testbed_model`), so a plan never pushes
or asks for more than the caliper can deliver. Sequential QPs on the hybrid
model: each linearizes it along the rollout of the current plan, and a new
plan is kept only if its hybrid rollout costs less. Objective in deg²·s
(error, tracking, the open caliper's cost-to-go, ``damping_weight`` per
second of full lever). Solver: one warm-started DAQP workspace
(``daqp-direct``, default; arrays filled in place by
:mod:`~seacd_drake.controllers.mpc.testbed_kernels`), OSQP as fallback, any
``qpsolvers`` backend for cross-checks. The design in full: ``docs/mpc.md`` §10.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.linalg import solve_discrete_lyapunov

from seacd_drake.controllers.mpc.qp import (
    ACCEPT_RESIDUAL,
    OSQP_INFINITY,
    OSQP_MAX_ITER,
    OSQP_OK_STATUSES,
    REGULARIZATION,
    QpSolution,
    SolverSettings,
)
from seacd_drake.controllers.mpc.testbed_kernels import (
    feasible_kernel,
    linearize_kernel,
    plan_cost,
    slope_kernel,
)
from seacd_drake.controllers.mpc.testbed_model import (
    DEG,
    STUCK,
    CoilLag,
    Rollout,
    ServoLag,
    TestbedPrediction,
)

#: below this lever level the force map is linearized by its secant to it
SECANT_LEVEL = 0.25
#: plans closer than this (lever level, every period) count as converged
CONVERGED = 1e-4
_E_ROW = np.array([1.0, 0.0, -1.0, 0.0, 0.0, 0.0])


@dataclass(frozen=True)
class LeverWeights:
    """Costs in deg²·s: arm-motor error, arm tracking, one second of full
    lever; ``terminal``: add the open caliper's cost-to-go."""

    error: float = 1.0
    tracking: float = 0.0
    damping: float = 0.0
    terminal: bool = True


class LeverQp:
    """Servo-limited lever plan over the hybrid test-bed model (module doc)."""

    def __init__(
        self,
        model: TestbedPrediction,
        servo: ServoLag,
        horizon: int,
        weights: LeverWeights,
        settings: SolverSettings | None = None,
    ) -> None:
        if horizon < 1:
            raise ValueError(f"horizon = {horizon} is out of range: accepted >= 1")
        if servo.delay_ticks >= horizon:
            raise ValueError(
                f"horizon = {horizon} is out of range: accepted > the servo's delay of "
                f"{servo.delay_ticks} periods"
            )
        self.model, self.servo, self.N = model, servo, int(horizon)
        self.weights = weights
        self.settings = settings or SolverSettings()
        self._backend = self.settings.backend
        dt = model.dt
        self._q_error = dt * weights.error * DEG**2
        self._q_track = dt * weights.tracking * DEG**2
        self._P_term = np.zeros((6, 6))
        if weights.terminal:
            A = model.passive_A()
            if max(abs(np.linalg.eigvals(A))) < 1.0 - 1e-12:
                Q = self._q_error * np.outer(_E_ROW, _E_ROW) + self._q_track * np.outer(
                    [1.0, 0, 0, 0, 0, 0], [1.0, 0, 0, 0, 0, 0]
                )
                P = solve_discrete_lyapunov(A.T, Q)
                self._P_term = 0.5 * (P + P.T)
        # how c enters a slipping step, indexed [mode + 1]; the holding-torque
        # row of a stuck step, indexed [duty fixed]
        self._force_cols = np.zeros((3, 6))
        for mode in (1, -1):
            self._force_cols[mode + 1] = model.force_input(mode)
        self._hold_rows = np.vstack([model.hold_row(False), model.hold_row(True)])
        self._buffers()
        if self._backend == "osqp":
            self._setup_osqp()
        elif self._backend == "daqp-direct":
            self._setup_daqp()
        else:
            self._qpsolvers_name = self.settings.qpsolvers_name()
        self._load_kernels()

    def _load_kernels(self) -> None:
        """Run every compiled kernel once, at rest, so that numba loads them
        (~0.3 s, more on a busy machine) here and not in the first 5 ms tick.
        The QP buffers it fills are rewritten by every linearization."""
        N, d = self.N, self.servo.delay_ticks
        lam = self.feasible_plan(0.0, np.zeros(d), np.zeros(N))
        refs = np.zeros(N + 1)
        roll = self.model.rollout(np.zeros(6), lam, refs[:-1], 0.0)
        self.cost(roll, lam, refs)
        self._qp(roll, lam, refs, 0.0)
        self.servo.follow(0.0, np.zeros(1))

    def _buffers(self) -> None:
        """The QP's arrays, allocated once and filled in place by every
        linearization: ``A`` (3N x N) holds the box and rate rows (fixed) and
        the mode rows (rewritten); ``lo``/``up`` their bounds."""
        N, d, step = self.N, self.servo.delay_ticks, self.servo.step
        self._G = np.zeros((N + 1, 6, N))
        self._Ge, self._Gt = np.zeros((N, N)), np.zeros((N, N))
        self._H, self._q = np.zeros((N, N)), np.zeros(N)
        self._A = np.vstack([np.eye(N), np.eye(N) - np.eye(N, k=-1), np.zeros((N, N))])
        self._m = 3 * N
        self._lo, self._up = np.full(self._m, -OSQP_INFINITY), np.full(self._m, OSQP_INFINITY)
        self._lo[d:N], self._up[d:N] = 0.0, 1.0
        if math.isfinite(step):
            self._lo[N : 2 * N], self._up[N : 2 * N] = -step, step

    # ------------------------------------------------------------ solver
    def _pattern(self):
        """Rows: [0, N) box; [N, 2N) rate (lam[k] - lam[k-1]; row N is lam[0]);
        [2N, 3N) per-step mode row (lower triangular)."""
        N = self.N
        box = np.eye(N)
        rate = np.eye(N) - np.eye(N, k=-1)
        mode = np.tril(np.ones((N, N)))
        dense = np.vstack([box, rate, mode])
        rows, cols = np.nonzero(dense)
        ids = np.arange(rows.size, dtype=float) + 1.0
        A = sp.csc_matrix((ids, (rows, cols)), shape=dense.shape)
        perm = A.data.astype(int) - 1
        self._A_rows, self._A_cols = rows[perm], cols[perm]
        self._A_sparse = A
        upper = np.triu(np.ones((N, N)))
        P = sp.csc_matrix(upper)
        prow, pcol = np.nonzero(upper)
        Pi = sp.csc_matrix((np.arange(prow.size, dtype=float) + 1.0, (prow, pcol)), shape=(N, N))
        pperm = Pi.data.astype(int) - 1
        self._P_rows, self._P_cols = prow[pperm], pcol[pperm]
        return P, dense

    def _setup_osqp(self) -> None:
        import osqp

        N, s = self.N, self.settings
        P, dense = self._pattern()
        A = self._A_sparse.copy()
        A.data = dense[self._A_rows, self._A_cols]
        P.data = np.where(self._P_rows == self._P_cols, 1.0, 0.0)
        m = dense.shape[0]
        self._osqp = osqp.OSQP()
        self._osqp.setup(
            P=P,
            q=np.zeros(N),
            A=A,
            l=np.full(m, -OSQP_INFINITY),
            u=np.full(m, OSQP_INFINITY),
            **s.osqp_options(scaling=0),
        )

    def _setup_daqp(self) -> None:
        """One DAQP workspace for the run: set up at the first QP, then each
        QP updates its data and starts from the working set the last one
        ended with (the plan moves little from one QP to the next)."""
        import daqp

        self._daqp = daqp.Model()
        self._daqp_ready = False
        #: the pipeline's levels are equalities (DAQP's sense 5: active, immutable)
        self._sense = np.zeros(self._m, dtype=np.int32)
        self._sense[: self.servo.delay_ticks] = 5

    # ------------------------------------------------------------ pieces
    def feasible_plan(self, lever: float, queue: np.ndarray, plan: np.ndarray) -> np.ndarray:
        """``plan`` moved onto the servo's constraints: the pipeline's levels
        first, then each level within one rate step of the one before."""
        out = np.empty(self.N)
        feasible_kernel(
            float(lever),
            np.asarray(queue, dtype=float),
            np.asarray(plan, dtype=float),
            self.servo.delay_ticks,
            float(self.servo.step),
            out,
        )
        return out

    def cost(self, roll: Rollout, levers: np.ndarray, refs: np.ndarray) -> float:
        """The objective of a rollout (module doc), deg²·s; ``refs``: the
        commanded arm angle at the N + 1 ticks of the horizon."""
        return float(
            plan_cost(
                roll.x,
                np.asarray(levers, dtype=float),
                np.asarray(refs, dtype=float),
                self._q_error,
                self._q_track,
                self._P_term,
                self.model.dt,
                float(self.weights.damping),
            )
        )

    def _roll(
        self,
        x0: np.ndarray,
        lever: float,
        plan: np.ndarray,
        refs: np.ndarray,
        first_duty: float | None,
    ) -> Rollout:
        """The hybrid rollout of a feasible plan (here the lever levels themselves)."""
        return self.model.rollout(x0, plan, refs[:-1], first_duty)

    def _slope(self, lam: np.ndarray) -> np.ndarray:
        """d c / d lam of the linearization (tangent, or secant near 0)."""
        out = np.empty(len(lam))
        slope_kernel(np.asarray(lam, dtype=float), float(self.model.exponent), SECANT_LEVEL, out)
        return out

    # ------------------------------------------------------------ one QP
    def linearized(
        self,
        x0: np.ndarray,
        lever: float,
        queue: np.ndarray,
        refs: np.ndarray,
        first_duty: float | None,
        plan: np.ndarray | None = None,
    ):
        """The first QP of :meth:`solve` (dense ``H``, ``q``, ``A``, ``l``,
        ``u``: minimize ``z'Hz/2 + q'z`` subject to ``l <= Az <= u``; copies)
        and the plan it is linearized at: for cross-checks of the solvers."""
        lam = self.feasible_plan(lever, queue, np.zeros(self.N) if plan is None else plan)
        roll = self._roll(x0, lever, lam, refs, first_duty)
        return tuple(a.copy() for a in self._qp(roll, lam, refs, lever)), lam

    def _qp(self, roll: Rollout, lam: np.ndarray, refs: np.ndarray, lever: float):
        """(H, q, A, l, u) of the QP linearized at ``lam``: the preallocated
        buffers, filled in place (valid until the next call)."""
        N, d = self.N, self.servo.delay_ticks
        lo, up = self._lo, self._up
        self._linearize(roll, refs, lam, self._slope(lam))
        lo[:d] = up[:d] = lam[:d]  # the servo's pipeline
        step = self.servo.step
        if math.isfinite(step):
            lo[N], up[N] = lever - step, lever + step
        return self._H, self._q, self._A, lo, up

    def _linearize(
        self, roll: Rollout, refs: np.ndarray, levels: np.ndarray, slope: np.ndarray
    ) -> None:
        """Fill ``H``, ``q`` and the per-step rows (from row ``2N``) of the QP
        linearized along ``roll`` at ``levels``, with the force map's ``slope``
        (the compiled kernel, into the buffers allocated once)."""
        m, N = self.model, self.N
        linearize_kernel(
            roll.modes,
            roll.duty_fixed,
            roll.hold,
            roll.force,
            roll.x,
            refs,
            levels,
            slope,
            m.transitions,
            self._force_cols,
            self._hold_rows,
            self._P_term,
            self._q_error,
            self._q_track,
            m.dt,
            float(self.weights.damping),
            m.static,
            m.grip_margin,
            REGULARIZATION,
            self._G,
            self._Ge,
            self._Gt,
            self._H,
            self._q,
            self._A[2 * N :],
            self._lo[2 * N :],
            self._up[2 * N :],
            OSQP_INFINITY,
        )

    def solve_qp(self, H, q, A, lo, up, warm):
        """One QP with the configured backend: (ok, z, iterations, status)."""
        if self._backend == "daqp-direct":
            return self._solve_daqp(H, q, A, lo, up)
        if self._backend == "osqp":
            return self._solve_osqp(H, q, A, lo, up, warm)
        return self._solve_qpsolvers(H, q, A, lo, up)

    def _solve_daqp(self, H, q, A, lo, up):
        """DAQP (dual active set; exact on this dense QP): the box rows are
        its simple bounds, the rate and mode rows ``A[N:]`` (a view) its
        general rows. The iteration limit is ``max_iter``; after a failure
        the next QP starts from the pipeline's equalities alone."""
        solver, N = self._daqp, self.N
        if not self._daqp_ready:
            solver.setup(H, q, A[N:], up, lo, self._sense)
            settings = {"iter_limit": int(self.settings.max_iter)}
            if self.settings.time_limit > 0:
                settings["time_limit"] = float(self.settings.time_limit)
            solver.settings = settings
            self._daqp_ready = True
        else:
            solver.update(H=H, f=q, A=A[N:], bupper=up, blower=lo)
        x, _, flag, info = solver.solve()
        x = np.array(x)  # its own copy, not the workspace's
        ok = flag in (1, 2) and bool(np.all(np.isfinite(x)))
        if not ok:
            self._daqp_ready = False
        return ok, x, int(info.get("iterations", 0)), f"daqp {flag}" if not ok else "solved"

    def _solve_qpsolvers(self, H, q, A, lo, up):
        """A new problem through ``qpsolvers`` (cross-checks, not speed)."""
        import qpsolvers

        has_l, has_u = lo > -OSQP_INFINITY, up < OSQP_INFINITY
        eq = has_l & has_u & (lo == up)
        G = np.vstack([A[has_u & ~eq], -A[has_l & ~eq]])
        h = np.concatenate([up[has_u & ~eq], -lo[has_l & ~eq]])
        Aeq, beq = (A[eq], up[eq]) if eq.any() else (None, None)
        if self._qpsolvers_name not in ("daqp", "quadprog", "cvxopt"):  # sparse solvers
            H, G = sp.csc_matrix(H), sp.csc_matrix(G)
            Aeq = None if Aeq is None else sp.csc_matrix(Aeq)
        x = qpsolvers.solve_qp(H, q, G, h, Aeq, beq, solver=self._qpsolvers_name)
        if x is None or not np.all(np.isfinite(x)):
            return False, None, 0, f"{self._qpsolvers_name} failed"
        return True, np.asarray(x, dtype=float), 0, "solved"

    def _solve_osqp(self, H, q, A, lo, up, warm):
        solver = self._osqp
        solver.update(
            Px=H[self._P_rows, self._P_cols], Ax=A[self._A_rows, self._A_cols], q=q, l=lo, u=up
        )
        solver.warm_start(x=warm)
        result = solver.solve(raise_error=False)
        info = result.info
        x = result.x
        ok = (
            x is not None
            and bool(np.all(np.isfinite(x)))
            and (
                info.status_val in OSQP_OK_STATUSES
                or (info.status_val == OSQP_MAX_ITER and info.prim_res <= ACCEPT_RESIDUAL)
            )
        )
        return ok, (None if x is None else np.array(x)), int(info.iter), info.status

    # ------------------------------------------------------------ the plan
    def solve(
        self,
        x0: np.ndarray,
        lever: float,
        queue: np.ndarray,
        refs: np.ndarray,
        first_duty: float | None,
        plan: np.ndarray | None = None,
    ) -> QpSolution:
        """The lever plan from the estimated state ``x0``, the current lever
        level, the servo's pipeline ``queue`` and the reference per period.

        ``levels`` of the result are the planned lever levels; ``torque`` the
        predicted friction torque, ``edot`` the predicted relative velocity,
        ``signs`` the predicted modes (+1/-1 slipping, 0 stuck)."""
        N = self.N
        plan = np.zeros(N) if plan is None else plan
        lam = self.feasible_plan(lever, queue, plan)
        roll = self._roll(x0, lever, lam, refs, first_duty)
        best_lam, best_roll = lam, roll
        best_cost = self.cost(roll, lam, refs)
        iterations, solves, status, solved = 0, 0, "not solved", False
        for _ in range(self.settings.sign_iterations):
            ok, z, iters, status = self.solve_qp(*self._qp(roll, lam, refs, lever), lam)
            iterations += iters
            solves += 1
            if not ok:
                break
            solved = True
            new = self.feasible_plan(lever, queue, z)
            new_roll = self._roll(x0, lever, new, refs, first_duty)
            cost = self.cost(new_roll, new, refs)
            if cost < best_cost:
                best_lam, best_roll, best_cost = new, new_roll, cost
            converged = np.max(np.abs(new - lam)) < CONVERGED and np.array_equal(
                new_roll.modes, roll.modes
            )
            lam, roll = new, new_roll
            if converged:
                break
        torque = self._torques(best_roll)
        edot = best_roll.x[1:, 1] - best_roll.x[1:, 3]
        return QpSolution(
            solved,
            torque,
            edot,
            best_roll.modes.astype(float),
            best_lam,
            iterations,
            solves,
            status,
            None,
            best_cost,
        )

    def idle(
        self,
        x0: np.ndarray,
        lever: float,
        queue: np.ndarray,
        refs: np.ndarray,
        first_duty: float | None,
    ) -> QpSolution:
        """The plan that releases as fast as the servo can (nothing solved)."""
        lam = self.feasible_plan(lever, queue, np.zeros(self.N))
        roll = self._roll(x0, lever, lam, refs, first_duty)
        return QpSolution(
            True,
            self._torques(roll),
            roll.x[1:, 1] - roll.x[1:, 3],
            roll.modes.astype(float),
            lam,
            0,
            0,
            "idle",
            None,
            self.cost(roll, lam, refs),
        )

    def _torques(self, roll: Rollout) -> np.ndarray:
        slipping = roll.modes != STUCK
        return np.where(slipping, roll.modes * self.model.kinetic * roll.force, roll.hold)


class CoilQp(LeverQp):
    """The MR damper's plan on the test bed: the yield-stress commands
    ``u[k]`` in [0, 1] (of ``yield_stress_on``) over the horizon, through the
    coil driver's exact lag (:class:`~seacd_drake.controllers.mpc.testbed_model.CoilLag`).

    The friction of step k is the mean level ``c = M u + m s0`` (``s0`` the
    yield-stress level now), linear in the commands, and the MR friction
    law is linear in ``c`` (no lever map), so each QP is :class:`LeverQp`'s
    linearization in ``c`` (the same compiled kernel, slope 1) carried to
    ``u`` by ``M``: ``H_u = M'HM``, the mode rows times ``M``, their bounds
    less what ``m s0`` contributes. The box ``0 <= u <= 1`` is DAQP's simple
    bounds; there is no rate row or pipeline (their rows stay unbounded).
    The ``lever`` argument of the methods is ``s0``; the plan and the
    ``levels`` of a solution are commands; the effort term is on ``c``
    (the yield stress the damper has)."""

    def __init__(
        self,
        model: TestbedPrediction,
        coil: CoilLag,
        horizon: int,
        weights: LeverWeights,
        settings: SolverSettings | None = None,
    ) -> None:
        self.coil = coil
        self._mean_M, self._mean_m = coil.matrices(int(max(horizon, 1)))
        self._ones = np.ones(int(max(horizon, 1)))
        super().__init__(model, coil, horizon, weights, settings)

    def _load_kernels(self) -> None:
        N = self.N
        lam, refs = np.zeros(N), np.zeros(N + 1)
        roll = self._roll(np.zeros(6), 0.0, lam, refs, 0.0)
        self.cost(roll, lam, refs)
        self._qp(roll, lam, refs, 0.0)

    def feasible_plan(self, lever: float, queue: np.ndarray, plan: np.ndarray) -> np.ndarray:
        """The commands clipped to [0, 1] (the coil takes any command)."""
        return np.clip(np.asarray(plan, dtype=float), 0.0, 1.0)

    def _roll(
        self,
        x0: np.ndarray,
        lever: float,
        plan: np.ndarray,
        refs: np.ndarray,
        first_duty: float | None,
    ) -> Rollout:
        """The hybrid rollout with the mean yield-stress level of each step."""
        levels = self._mean_M @ plan + self._mean_m * float(lever)
        return self.model.rollout(x0, levels, refs[:-1], first_duty)

    def cost(self, roll: Rollout, levers: np.ndarray, refs: np.ndarray) -> float:
        """The objective (:meth:`LeverQp.cost`), the effort on the mean levels."""
        return super().cost(roll, roll.force, refs)

    def _qp(self, roll: Rollout, lam: np.ndarray, refs: np.ndarray, lever: float):
        """(H, q, A, l, u) of the QP in the commands, linearized at ``lam``."""
        N = self.N
        lo, up = self._lo, self._up
        c = np.array(roll.force)
        rows, lo_m, up_m = self._A[2 * N :], lo[2 * N :], up[2 * N :]
        self._linearize(roll, refs, c, self._ones)
        # c = M u + off: the same QP in u
        M, off = self._mean_M, self._mean_m * float(lever)
        H = M.T @ self._H @ M
        q = M.T @ (self._H @ off + self._q)
        scale = max(float(np.max(np.diag(H))), 1e-12)
        # M'HM is less well conditioned than H: the proximal term again, in u
        # (about the plan ``lam``), so that DAQP's iterations stay few
        self._H[:] = H / scale + 2.0 * REGULARIZATION * np.eye(N)
        self._q[:] = q / scale - 2.0 * REGULARIZATION * np.asarray(lam, dtype=float)
        shift = rows @ off
        ru = rows @ M
        norm = np.maximum(np.max(np.abs(ru), axis=1), 1e-12)
        finite_lo, finite_up = lo_m > -OSQP_INFINITY, up_m < OSQP_INFINITY
        lo_m[:] = np.where(finite_lo, (lo_m - shift) / norm, -OSQP_INFINITY)
        up_m[:] = np.where(finite_up, (up_m - shift) / norm, OSQP_INFINITY)
        rows[:] = ru / norm[:, None]
        return self._H, self._q, self._A, lo, up
