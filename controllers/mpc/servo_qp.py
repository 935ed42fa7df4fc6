"""The test-bed MPC's QP: the caliper lever over the horizon, servo-limited.

Decision: the lever level ``lam[k]`` in [0, 1] (lever angle / full
travel) for each period of the horizon. What the servo allows is a set of
*linear* constraints on it, exactly:

* the first ``delay_ticks`` levels are already decided (commands in the
  servo's pipeline): equalities;
* ``|lam[k] - lam[k-1]| <= step`` (the servo's rate limit), from the
  current lever level.

The friction the caliper delivers follows from the lever and the
predicted motion (:mod:`~seacd_drake.controllers.mpc.testbed_model`):
slipping, exactly ``mu_k r Fn_max c(lam)`` against the relative velocity;
stuck, whatever holds the pair, up to ``mu_s r Fn_max c(lam)``. So the
decision is bounded by what the caliper can deliver by construction: it
never pushes, never exceeds the friction range, and a lever that cannot
yet be there is not planned.

**Solution: sequential QPs on the hybrid model.** The model is piecewise
affine (mode: slipping either way or stuck; PID saturated or not), and
``c(lam) = lam^p`` is smooth. Each QP linearizes the model along the
rollout of the current plan: the mode and saturation sequences are those of
the rollout, ``c`` is replaced by its tangent (by the secant to
:data:`SECANT_LEVEL` below it, where the tangent is flat and would hide
the lever's effect). Each step adds one row: a slipping step may not
reverse the relative motion (friction only stops it: a reversal means the
step sticks, which the next rollout finds); a stuck step's holding torque
stays within the static friction of its lever. The plan it returns is
rolled out on the *hybrid* model and kept only if its cost there is lower
(so linearization errors never make a plan worse than the one it started
from); this repeats up to ``sign_iterations`` times. The starting plan
(the previous one, shifted and projected on the servo's constraints)
satisfies every row, so every QP is feasible.

Objective (deg²·s, the ISE's unit): the arm-motor error and the arm
tracking error over the horizon, the cost-to-go of the open caliper after
it (discrete Lyapunov equation of the passive closed loop), and the
damping effort: ``damping_weight`` per second of full lever, the
``damping_effort_s`` metric's level.

Solver: ``osqp``, set up once on a fixed sparsity pattern; each QP updates
its matrices' values (the linearization moves with the plan, so OSQP
refactors its KKT matrix, but never re-sets up), ``q``, the bounds, and
warm-starts from the plan. Iteration limit, so runs are deterministic; an
iterate stopped by it is used if nearly feasible (it is projected on the
servo's constraints and judged on the hybrid rollout anyway). Any
``qpsolvers`` backend (``qp_solver=clarabel``, ...) solves the same QPs as
new problems, for cross-checks. Where the prediction is stuck throughout
with a heavy lever, the QP is nearly a linear program (the error no longer
depends on the lever) and OSQP converges slowly: the kept plan is then the
best of the start and the nearly feasible iterates.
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
from seacd_drake.controllers.mpc.testbed_model import (
    DEG,
    STUCK,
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

    def __init__(self, model: TestbedPrediction, servo: ServoLag, horizon: int,
                 weights: LeverWeights, settings: SolverSettings | None = None) -> None:
        if horizon < 1:
            raise ValueError(f"horizon = {horizon} is out of range: accepted >= 1")
        if servo.delay_ticks >= horizon:
            raise ValueError(
                f"horizon = {horizon} is out of range: accepted > the servo's delay of "
                f"{servo.delay_ticks} periods")
        self.model, self.servo, self.N = model, servo, int(horizon)
        self.weights = weights
        self.settings = settings or SolverSettings()
        self._backend = self.settings.backend
        if self._backend == "daqp-direct":
            raise ValueError("qp_solver = 'daqp-direct' is not accepted on the test bed: "
                             "accepted osqp or a qpsolvers backend")
        dt = model.dt
        self._q_error = dt * weights.error * DEG**2
        self._q_track = dt * weights.tracking * DEG**2
        self._P_term = np.zeros((6, 6))
        if weights.terminal:
            A = model.passive_A()
            if max(abs(np.linalg.eigvals(A))) < 1.0 - 1e-12:
                Q = (self._q_error * np.outer(_E_ROW, _E_ROW)
                     + self._q_track * np.outer([1.0, 0, 0, 0, 0, 0], [1.0, 0, 0, 0, 0, 0]))
                P = solve_discrete_lyapunov(A.T, Q)
                self._P_term = 0.5 * (P + P.T)
        self._force_columns = {mode: model.force_input(mode) for mode in (1, -1)}
        self._hold_free, self._hold_fixed = model.hold_row(False), model.hold_row(True)
        if self._backend == "osqp":
            self._setup_osqp()
        else:
            self._qpsolvers_name = self.settings.qpsolvers_name()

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
        self._A_base = dense
        self._A_sparse = A
        upper = np.triu(np.ones((N, N)))
        P = sp.csc_matrix(upper)
        prow, pcol = np.nonzero(upper)
        Pi = sp.csc_matrix((np.arange(prow.size, dtype=float) + 1.0, (prow, pcol)),
                           shape=(N, N))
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
            P=P, q=np.zeros(N), A=A, l=np.full(m, -OSQP_INFINITY), u=np.full(m, OSQP_INFINITY),
            **s.osqp_options(scaling=0),
        )
        self._m = m

    # ------------------------------------------------------------ pieces
    def feasible_plan(self, lever: float, queue: np.ndarray, plan: np.ndarray) -> np.ndarray:
        """``plan`` moved onto the servo's constraints: the pipeline's levels
        first, then each level within one rate step of the one before."""
        d = self.servo.delay_ticks
        targets = np.concatenate([np.asarray(queue, dtype=float)[:d],
                                  np.clip(np.asarray(plan, dtype=float)[d:], 0.0, 1.0)])
        return np.clip(self.servo.follow(lever, targets), 0.0, 1.0)

    def cost(self, roll: Rollout, levers: np.ndarray, refs: np.ndarray) -> float:
        """The objective of a rollout (module doc), deg²·s; ``refs``: the
        commanded arm angle at the N + 1 ticks of the horizon."""
        x = roll.x
        e = x[1:, 0] - x[1:, 2]
        track = x[1:, 0] - refs[1:]
        dev = x[-1] - self._equilibrium(refs[-1])
        return float(self._q_error * e @ e + self._q_track * track @ track
                     + dev @ self._P_term @ dev
                     + self.model.dt * self.weights.damping * np.sum(levers))

    @staticmethod
    def _equilibrium(r: float) -> np.ndarray:
        return np.array([r, 0.0, r, 0.0, 0.0, 0.0])

    def _slope(self, lam: np.ndarray) -> np.ndarray:
        """d c / d lam of the linearization (tangent, or secant near 0)."""
        p = self.model.exponent
        tangent = p * np.maximum(lam, 1e-12) ** (p - 1.0)
        low = lam < SECANT_LEVEL
        secant = ((SECANT_LEVEL**p - np.clip(lam, 0.0, None) ** p)
                  / np.maximum(SECANT_LEVEL - lam, 1e-12))
        return np.where(low, secant, tangent)

    def _sensitivities(self, roll: Rollout, slope: np.ndarray) -> np.ndarray:
        """``G[k]`` (6 x N): d x[k] / d lam along the rollout's modes."""
        m, N = self.model, self.N
        G = np.zeros((N + 1, 6, N))
        for k in range(N):
            mode = int(roll.modes[k])
            np.matmul(m.transition(mode, bool(roll.duty_fixed[k])), G[k], out=G[k + 1])
            if mode != STUCK:
                G[k + 1][:, k] += self._force_columns[mode] * slope[k]
        return G

    # ------------------------------------------------------------ one QP
    def linearized(self, x0: np.ndarray, lever: float, queue: np.ndarray, refs: np.ndarray,
                   first_duty: float | None, plan: np.ndarray | None = None):
        """The first QP of :meth:`solve` (dense ``H``, ``q``, ``A``, ``l``,
        ``u``: minimize ``z'Hz/2 + q'z`` subject to ``l <= Az <= u``) and the
        plan it is linearized at: for cross-checks of the solvers."""
        lam = self.feasible_plan(lever, queue, np.zeros(self.N) if plan is None else plan)
        roll = self.model.rollout(x0, lam, refs[:-1], first_duty)
        return self._qp(roll, lam, refs, lever), lam

    def _qp(self, roll: Rollout, lam: np.ndarray, refs: np.ndarray, lever: float):
        """(H, q, A, l, u), dense, of the QP linearized at ``lam``."""
        m, N, d = self.model, self.N, self.servo.delay_ticks
        slope = self._slope(lam)
        G = self._sensitivities(roll, slope)
        Ge = G[1:, 0, :] - G[1:, 2, :]
        Gt = G[1:, 0, :]
        GN = G[N]
        x = roll.x
        e_bar = x[1:, 0] - x[1:, 2]
        t_bar = x[1:, 0] - refs[1:]
        dev = x[-1] - self._equilibrium(refs[-1])
        PG = self._P_term @ GN
        H = 2.0 * (self._q_error * Ge.T @ Ge + self._q_track * Gt.T @ Gt + GN.T @ PG)
        g = 2.0 * (self._q_error * Ge.T @ e_bar + self._q_track * Gt.T @ t_bar + PG.T @ dev)
        g = g + m.dt * self.weights.damping
        scale = max(float(np.max(np.diag(H))), float(np.max(np.abs(g))), 1e-12)
        H = H / scale + 2.0 * REGULARIZATION * np.eye(N)
        q = g / scale - H @ lam
        lo, up = np.full(self._m, -OSQP_INFINITY), np.full(self._m, OSQP_INFINITY)
        lo[:N], up[:N] = 0.0, 1.0
        lo[:d] = up[:d] = lam[:d]  # the servo's pipeline
        step = self.servo.step
        if math.isfinite(step):
            lo[N:2 * N], up[N:2 * N] = -step, step
            lo[N] += lever
            up[N] += lever
        # one row per step: a stuck step's holding torque within the static
        # friction of its lever; a slipping step's end speed not reversed
        modes = roll.modes
        stuck = modes == STUCK
        sign = np.where(roll.hold >= 0.0, 1.0, -1.0)
        hold_rows = np.where(roll.duty_fixed[:, None], self._hold_fixed, self._hold_free)
        rows_hold = sign[:, None] * np.einsum("ki,kij->kj", hold_rows, G[:N])
        rows_hold[np.arange(N), np.arange(N)] -= m.static * slope
        rows_slip = modes[:, None] * (G[1:, 1, :] - G[1:, 3, :])
        rows = np.where(stuck[:, None], rows_hold, rows_slip)
        base = rows @ lam
        edot_end = x[1:, 1] - x[1:, 3]
        lo_m = np.where(~stuck & (modes * edot_end >= 0.0),  # friction may stop it only
                        -modes * edot_end + base, -OSQP_INFINITY)
        up_m = np.where(stuck, m.static * roll.force - m.grip_margin - sign * roll.hold + base,
                        OSQP_INFINITY)
        # rows in units of their largest coefficient (OSQP's own scaling is
        # computed once, at setup, on the pattern)
        norm = np.maximum(np.max(np.abs(rows), axis=1), 1e-12)
        lo[2 * N:], up[2 * N:] = lo_m / norm, up_m / norm
        A = self._A_base.copy()
        A[2 * N:] = rows / norm[:, None]
        return H, q, A, lo, up

    def solve_qp(self, H, q, A, lo, up, warm):
        """One QP with the configured backend: (ok, z, iterations, status)."""
        if self._backend == "osqp":
            return self._solve_osqp(H, q, A, lo, up, warm)
        return self._solve_qpsolvers(H, q, A, lo, up)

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
        solver.update(Px=H[self._P_rows, self._P_cols], Ax=A[self._A_rows, self._A_cols],
                      q=q, l=lo, u=up)
        solver.warm_start(x=warm)
        result = solver.solve(raise_error=False)
        info = result.info
        x = result.x
        ok = x is not None and bool(np.all(np.isfinite(x))) and (
            info.status_val in OSQP_OK_STATUSES
            or (info.status_val == OSQP_MAX_ITER and info.prim_res <= ACCEPT_RESIDUAL))
        return ok, (None if x is None else np.array(x)), int(info.iter), info.status

    # ------------------------------------------------------------ the plan
    def solve(self, x0: np.ndarray, lever: float, queue: np.ndarray, refs: np.ndarray,
              first_duty: float | None, plan: np.ndarray | None = None) -> QpSolution:
        """The lever plan from the estimated state ``x0``, the current lever
        level, the servo's pipeline ``queue`` and the reference per period.

        ``levels`` of the result are the planned lever levels; ``torque`` the
        predicted friction torque, ``edot`` the predicted relative velocity,
        ``signs`` the predicted modes (+1/-1 slipping, 0 stuck)."""
        N = self.N
        plan = np.zeros(N) if plan is None else plan
        lam = self.feasible_plan(lever, queue, plan)
        roll = self.model.rollout(x0, lam, refs[:-1], first_duty)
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
            new_roll = self.model.rollout(x0, new, refs[:-1], first_duty)
            cost = self.cost(new_roll, new, refs)
            if cost < best_cost:
                best_lam, best_roll, best_cost = new, new_roll, cost
            converged = (np.max(np.abs(new - lam)) < CONVERGED
                         and np.array_equal(new_roll.modes, roll.modes))
            lam, roll = new, new_roll
            if converged:
                break
        torque = self._torques(best_roll)
        edot = best_roll.x[1:, 1] - best_roll.x[1:, 3]
        return QpSolution(solved, torque, edot, best_roll.modes.astype(float), best_lam,
                          iterations, solves, status, None, best_cost)

    def idle(self, x0: np.ndarray, lever: float, queue: np.ndarray, refs: np.ndarray,
             first_duty: float | None) -> QpSolution:
        """The plan that releases as fast as the servo can (nothing solved)."""
        lam = self.feasible_plan(lever, queue, np.zeros(self.N))
        roll = self.model.rollout(x0, lam, refs[:-1], first_duty)
        return QpSolution(True, self._torques(roll), roll.x[1:, 1] - roll.x[1:, 3],
                          roll.modes.astype(float), lam, 0, 0, "idle", None,
                          self.cost(roll, lam, refs))

    def _torques(self, roll: Rollout) -> np.ndarray:
        slipping = roll.modes != STUCK
        return np.where(slipping, roll.modes * self.model.kinetic * roll.force, roll.hold)
