"""The MPC's quadratic program over the extra damper torque, and its solvers.

Decision: the extra torque ``v[k]`` over the damper's lowest setting for the
``N`` periods of the horizon (:mod:`~seacd_drake.controllers.mpc.model`),
condensed. For one fixed sign pattern of the predicted relative velocity the
semi-active constraints are linear and exactly that pattern's realizable
set; each QP searches one such convex piece, ``v = 0`` is feasible in every
piece, so no solution asks for energy injection or for more than the damper
can do. Objective in deg²·s: the horizon's ISE, the cost-to-go of the best
constant level, ``damping_weight`` per second of full damping.

Solvers: ``daqp-direct`` (default; one warm-started ``daqp.Model`` with the
preparation and the KKT certificate compiled in
:mod:`~seacd_drake.controllers.mpc.kernels`, OSQP for what it leaves
uncertified), ``osqp`` (set up once, warm-started; with the active-set
shortcut) or any ``qpsolvers`` backend. The design, its soundness argument,
the scaling and the shortcut are in ``docs/mpc.md`` §3-9.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.linalg.lapack import dtrtrs as _trtrs

from seacd_drake.controllers.mpc.model import DamperRange, LinearPrediction

#: OSQP's infinity; bounds at or beyond it are absent
OSQP_INFINITY = 1e30
#: smallest torque unit of a solve, in units of the torque scale
MIN_TORQUE_UNIT = 1e-3
#: largest primal residual (scaled torque units) of an iterate stopped by
#: the iteration limit that is still used
ACCEPT_RESIDUAL = 1e-3
#: regularization of v (normalized cost): unique solutions
REGULARIZATION = 1e-7
#: KKT tolerance of an active-set solution (scaled units: torques in the
#: solve's unit, the normalized cost), relative to 1 + the largest bound or
#: cost gradient entry: a thousand times tighter than OSQP's default 1e-4
ACTIVE_SET_TOL = 1e-7
#: repairs of a failed active-set guess (release the rows whose multiplier
#: has the wrong sign, hold the violated rows, solve again) before OSQP
ACTIVE_SET_REPAIRS = 2
#: a warm-start dual (scaled units) above this marks its row active
ACTIVE_HINT = 1e-10


@dataclass
class QpSolution:
    """One solve (possibly several sign iterations) of the horizon QP."""

    ok: bool
    torque: np.ndarray  # extra torque per period, N·m (N,)
    edot: np.ndarray  # predicted mean relative velocity per period (N,)
    signs: np.ndarray  # sign pattern of the accepted piece (N,)
    levels: np.ndarray  # damping level per period (N,)
    iterations: int  # solver iterations over all sign iterations (an
    # active-set solve counts one)
    solves: int
    status: str
    y: np.ndarray | None = None  # dual (unscaled units), a warm-start hint
    objective: float = math.nan
    active_set_solves: int = 0  # QPs answered by the active-set guess


@dataclass(frozen=True)
class RecordedQp:
    """One QP a solve posed, in the solver's scaled units: minimize
    ``0.5 x' H x + q' x`` subject to ``l <= A x <= u`` with ``H`` and ``A``
    the QP object's :attr:`DamperTorqueQp.dense_problem`; ``x`` times
    ``unit`` is the extra torque in N·m. ``first``: the first QP of its
    period (later ones are sign iterations); ``x``: the solution the solver
    returned (None if it failed), with its ``status``."""

    q: np.ndarray
    l: np.ndarray
    u: np.ndarray
    unit: float
    first: bool
    ok: bool
    x: np.ndarray | None
    status: str = ""


@dataclass
class QpWeights:
    """Cost weights: the error's (cost in deg²·s), one second of full
    damping's (deg²·s per s), and the terminal cost: the exact cost-to-go
    of the damper held at ``terminal_level`` in [0, 1] after the horizon
    (None: no terminal cost)."""

    error: float = 1.0
    damping: float = 0.0
    terminal_level: float | None = 0.0


@dataclass
class SolverSettings:
    backend: str = "osqp"
    max_iter: int = 400
    tolerance: float = 1e-4
    time_limit: float = 0.0
    sign_iterations: int = 3
    #: osqp backend: first try the active set of the warm-start duals (the
    #: previous period's, shifted) and keep it when the KKT conditions hold
    active_set_guess: bool = True
    extra: dict = field(default_factory=dict)

    def osqp_options(self, **fixed) -> dict:
        """The OSQP settings every MPC here solves with: these tolerances and
        iteration budget, a wall-clock limit only when one is set, polishing
        off, warm starts, rho adapted every 25 iterations, termination
        checked every 5; then the caller's ``fixed`` ones and ``extra``."""
        options = dict(
            verbose=False,
            eps_abs=self.tolerance,
            eps_rel=self.tolerance,
            max_iter=self.max_iter,
            polishing=False,
            warm_starting=True,
            adaptive_rho=True,
            adaptive_rho_interval=25,
            check_termination=5,
            time_limit=self.time_limit if self.time_limit > 0 else 1e10,
        )
        options.update(fixed)
        options.update(self.extra)
        return options

    def qpsolvers_name(self) -> str:
        """The ``qpsolvers`` name of the backend, checked to be installed."""
        import qpsolvers

        name = "osqp" if self.backend == "qpsolvers-osqp" else self.backend
        if name not in qpsolvers.available_solvers:
            # osqp and daqp-direct are the direct backends; through qpsolvers
            # osqp is qpsolvers-osqp
            accepted = ["daqp-direct", "osqp"] + [
                "qpsolvers-osqp" if n == "osqp" else n for n in qpsolvers.available_solvers
            ]
            raise ValueError(
                f"qp_solver = {self.backend!r} is not installed: accepted " + ", ".join(accepted)
            )
        return name


class DamperTorqueQp:
    """Horizon QP over the extra damper torque (see module doc)."""

    def __init__(
        self,
        model: LinearPrediction,
        damper: DamperRange,
        horizon: int,
        weights: QpWeights,
        torque_scale: float,
        settings: SolverSettings | None = None,
        speed_deadband: float = 1e-3,
    ) -> None:
        if horizon < 1:
            raise ValueError(f"horizon = {horizon} is out of range: accepted >= 1")
        if not (math.isfinite(torque_scale) and torque_scale > 0):
            raise ValueError(f"torque scale = {torque_scale} must be > 0 N·m")
        self.model, self.damper, self.N = model, damper, int(horizon)
        self.weights = weights
        self.settings = settings or SolverSettings()
        self.vs = float(torque_scale)
        self.speed_deadband = float(speed_deadband)
        self._dC, self._dY = float(damper.extra_viscous), float(damper.extra_yield)
        self._condense()
        self._build_cost()
        self._build_constraints()
        self._backend = self.settings.backend
        self._osqp = self._daqp = None
        #: a list to append every QP solved to (see :class:`RecordedQp`), or None
        self.recorded: list[RecordedQp] | None = None
        if self._backend == "osqp":
            self._setup_osqp()
        elif self._backend == "daqp-direct":
            self._setup_daqp()
        else:
            self._qpsolvers_name = self.settings.qpsolvers_name()

    # ------------------------------------------------------------ structure
    def _condense(self) -> None:
        """States and errors over the horizon as affine maps of x0, v, w."""
        m, N = self.model, self.N
        n, nw = m.num_states, m.num_inputs
        A, B, W, ce = m.A, m.B.reshape(n, 1), m.W, m.error_row
        powers = [np.eye(n)]
        for _ in range(N):
            powers.append(A @ powers[-1])
        Phi = np.vstack(powers[1:])  # (N n, n): x_k = A^k x0
        Gam = np.zeros((N * n, N))
        Psi = np.zeros((N * n, N * nw))
        for k in range(1, N + 1):
            for j in range(k):
                Akj = powers[k - 1 - j]
                Gam[(k - 1) * n : k * n, j] = (Akj @ B)[:, 0]
                Psi[(k - 1) * n : k * n, j * nw : (j + 1) * nw] = Akj @ W
        Ce = np.kron(np.eye(N), ce.reshape(1, n))
        self._Fe, self._Ge, self._He = Ce @ Phi, Ce @ Gam, Ce @ Psi  # e_1..e_N
        self._PhiN, self._GamN, self._PsiN = Phi[-n:], Gam[-n:], Psi[-n:]
        # mean relative velocity over each period: (e_{k+1} - e_k) / dt
        dt = m.dt
        Fe_prev = np.vstack([ce.reshape(1, n), self._Fe[:-1]])
        Ge_prev = np.vstack([np.zeros((1, N)), self._Ge[:-1]])
        He_prev = np.vstack([np.zeros((1, N * nw)), self._He[:-1]])
        self._Fd = (self._Fe - Fe_prev) / dt
        self._Gd = (self._Ge - Ge_prev) / dt
        self._Hd = (self._He - He_prev) / dt

    def _build_cost(self) -> None:
        m, N, vs = self.model, self.N, self.vs
        q_error = self.weights.error * math.degrees(1.0) ** 2  # rad² -> deg²
        self._Q = m.dt * q_error
        P_term = self._terminal_matrix(q_error)
        self._P_term = np.zeros((m.num_states,) * 2) if P_term is None else P_term
        H = (
            2.0
            * vs
            * vs
            * (self._Q * self._Ge.T @ self._Ge + self._GamN.T @ self._P_term @ self._GamN)
        )
        self._cost_norm = float(max(np.max(np.diag(H)), 1e-300))
        H = H / self._cost_norm + 2.0 * REGULARIZATION * np.eye(N)
        self._P = sp.csc_matrix(np.triu(H))
        self._P_full = sp.csc_matrix(H)
        # q of v~ = q_x0 @ x0 + q_w @ w (the free response's cost gradient)
        self._q_x0 = (
            2.0
            * vs
            * (self._Q * self._Ge.T @ self._Fe + self._GamN.T @ self._P_term @ self._PhiN)
            / self._cost_norm
        )
        self._q_w = (
            2.0
            * vs
            * (self._Q * self._Ge.T @ self._He + self._GamN.T @ self._P_term @ self._PsiN)
            / self._cost_norm
        )
        # [ebar_free; ebar with a plan; q_v] = prediction @ x0
        # (+ prediction_w @ w, + Gd @ plan in the middle block)
        self._prediction = np.vstack([self._Fd, self._Fd, self._q_x0])
        self._prediction_w = np.vstack([self._Hd, self._Hd, self._q_w])
        # |ebar_free[k]| <= sum_i idle_gain[i] |x0[i]| with w = 0: a bound
        # that says "nothing to damp" without forming the prediction
        self._idle_gain = np.max(np.abs(self._Fd), axis=0).tolist()

    def _terminal_matrix(self, q_error: float) -> np.ndarray | None:
        level = self.weights.terminal_level
        if level is None:
            return None
        return self.model.cost_to_go(q_error, float(level) * self.damper.extra_viscous)

    def _build_constraints(self) -> None:
        """Constant matrix; the sign pattern only moves the bounds.

        Rows (torques ``v~`` in units of the solve's torque unit): [0, N)
        the sign box; [N, 2N) ``(I - dC*Gd) v~``, the realizability upper
        bound for s = +1 (lower for s = -1); for a yield damper [2N, 3N)
        ``Gd*vs v~``, the no-reversal rows. The effort budget is not a row:
        its coefficients (level per torque) change with the predicted speeds,
        and refreshing them every period made OSQP stall near exhaustion;
        the controller keeps the budget exactly by clipping what it applies.
        """
        N, dC = self.N, self.damper.extra_viscous
        self._has_reversal_rows = self.damper.extra_yield > 0.0
        blocks = [np.eye(N), np.eye(N) - dC * self._Gd]
        if self._has_reversal_rows:
            blocks.append(self._Gd * self.vs)
        dense = np.vstack(blocks)
        pattern = dense != 0.0
        rows, cols = np.nonzero(pattern)
        ids = np.arange(rows.size, dtype=float) + 1.0
        A = sp.csc_matrix((ids, (rows, cols)), shape=dense.shape)
        perm = A.data.astype(int) - 1
        self._A_indices, self._A_indptr = A.indices.copy(), A.indptr.copy()
        self._A_shape = A.shape
        self._A_data = dense[rows[perm], cols[perm]]
        m = self._A_shape[0]
        self._l, self._u = np.full(m, -OSQP_INFINITY), np.full(m, OSQP_INFINITY)
        self._q = np.zeros(N)
        # shared read-only vectors: the zero plan, and a cold start
        self._zeros = np.zeros(N)
        self._cold_primal, self._cold_dual = np.zeros(N), np.zeros(m)
        for a in (self._zeros, self._cold_primal, self._cold_dual):
            a.flags.writeable = False
        # dense copies for the active-set solve; every row group has N rows,
        # so a row's period is its index modulo N
        self._A_dense = np.ascontiguousarray(self._A_matrix(self._A_data).toarray())
        self._H_dense = np.ascontiguousarray(self._P_full.toarray())
        self._row_period = np.arange(m) % N
        # shift_dual's gather: row g*N + k takes row g*N + min(k + 1, N - 1)
        group_start = np.arange(m) - self._row_period
        self._dual_shift = np.minimum(self._row_period + 1, N - 1) + group_start
        self._side, self._bound = np.zeros(m), np.zeros(m)  # box rows: bound 0
        # full level over the horizon: the realizability rows, transposed
        self._full_rows = np.arange(N, 2 * N)
        self._full_t = self._A_dense[N : 2 * N].T
        self._periods = np.arange(N)

    @property
    def dense_problem(self) -> tuple[np.ndarray, np.ndarray]:
        """(H, A) of every QP this object poses (read-only copies): the
        scaled cost matrix (regularization included) and the constraint
        rows, box rows first (see :class:`RecordedQp`)."""
        H, A = self._H_dense.copy(), self._A_dense.copy()
        H.flags.writeable = A.flags.writeable = False
        return H, A

    def _A_matrix(self, data: np.ndarray) -> sp.csc_matrix:
        return sp.csc_matrix((data, self._A_indices, self._A_indptr), shape=self._A_shape)

    def _setup_osqp(self) -> None:
        import osqp

        m = self._A_shape[0]
        self._osqp = osqp.OSQP()
        self._osqp.setup(
            P=self._P,
            q=np.zeros(self.N),
            A=self._A_matrix(self._A_data),
            l=np.full(m, -OSQP_INFINITY),
            u=np.full(m, OSQP_INFINITY),
            **self.settings.osqp_options(),
        )
        self._osqp_ext = self._osqp._solver

    def _setup_daqp(self) -> None:
        """One ``daqp.Model`` for every solve: ``H`` and the constraint rows
        are fixed (the box rows are DAQP's simple bounds, the rest its
        general rows), each solve only updates ``f``, the bounds and the
        working set, so DAQP's factorization of ``H`` is done once."""
        import daqp

        N, m = self.N, self._A_shape[0]
        self._daqp = daqp.Model()
        self._daqp_A = np.ascontiguousarray(self._A_dense[N:])
        self._daqp_sense = np.zeros(m, dtype=np.int32)
        flag = self._daqp.setup(
            self._H_dense,
            np.zeros(N),
            self._daqp_A,
            np.full(m, OSQP_INFINITY),
            np.full(m, -OSQP_INFINITY),
            self._daqp_sense,
        )
        flag = flag[0] if isinstance(flag, tuple) else flag
        if flag < 0:  # pragma: no cover - H is positive definite by construction
            raise ValueError(f"DAQP setup of the MPC's QP failed (exit flag {flag})")
        settings = {"iter_limit": int(self.settings.max_iter)}
        if self.settings.time_limit > 0:
            settings["time_limit"] = float(self.settings.time_limit)
        self._daqp.settings = settings
        self._A_dense_t = np.ascontiguousarray(self._A_dense.T)
        self._daqp_lam = np.zeros(m)  # the last solve's multipliers: its working set
        from seacd_drake.controllers.mpc import kernels as mpc_kernels

        self._kern = mpc_kernels
        self._k_P0t = np.ascontiguousarray(self._prediction.T)
        self._k_Pwt = np.ascontiguousarray(self._prediction_w.T)
        self._k_Gdt = np.ascontiguousarray(self._Gd.T)
        params = np.zeros(mpc_kernels.NUM_PARAMS)
        params[mpc_kernels.P_DC], params[mpc_kernels.P_DY] = self._dC, self._dY
        params[mpc_kernels.P_VS] = self.vs
        params[mpc_kernels.P_DEADBAND] = self.speed_deadband
        params[mpc_kernels.P_REVERSAL] = float(self._has_reversal_rows)
        params[mpc_kernels.P_MIN_UNIT] = MIN_TORQUE_UNIT
        params[mpc_kernels.P_DAMPING] = self.model.dt * self.weights.damping / self._cost_norm
        self._k_params = params
        self._k_out = np.zeros(3 * N)
        self._k_signs = np.zeros(N)
        self._k_empty = np.zeros(0)

    def signs_of(self, edot: np.ndarray) -> np.ndarray:
        """Sign pattern of predicted mean relative velocities (dead band: 0)."""
        s = np.sign(edot)
        s[np.abs(edot) < self.speed_deadband] = 0.0
        return s

    def free_response(self, x0: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, ...]:
        """(errors e_1..e_N, x_N, mean relative velocities) with v = 0."""
        wf = np.asarray(w, dtype=float).ravel()
        e = self._Fe @ x0 + self._He @ wf
        xN = self._PhiN @ x0 + self._PsiN @ wf
        ebar = self._Fd @ x0 + self._Hd @ wf
        return e, xN, ebar

    def free_speeds(self, x0: np.ndarray, w: np.ndarray | None) -> np.ndarray:
        """Mean relative velocities over the horizon with ``v = 0``."""
        ebar = self._Fd @ x0
        if w is not None:
            ebar += self._Hd @ np.asarray(w, dtype=float).ravel()
        return ebar

    def solve(
        self,
        x0: np.ndarray,
        w: np.ndarray | None,
        plan: np.ndarray | None = None,
        warm_y: np.ndarray | None = None,
        warm_start: bool = True,
    ) -> QpSolution:
        """Solve from state ``x0`` with exogenous inputs ``w`` (N x m; None:
        zero over the horizon).

        ``plan`` (N·m per period, e.g. the previous
        solution shifted) gives the first sign pattern and the warm start;
        without it the prediction at ``v = 0`` does. ``warm_y`` (duals, e.g.
        the previous solution's shifted) warm-starts OSQP and, with the osqp
        backend, names the active set tried first (:meth:`_solve_active_set`).
        """
        N = self.N
        x0 = np.asarray(x0, dtype=float)
        if w is None and plan is None:
            # at rest (the common case): the bound says no speed leaves the
            # dead band, so every sign is 0 and v = 0 is the only choice
            bound = sum(g * abs(x) for g, x in zip(self._idle_gain, x0.tolist(), strict=True))
            if bound < self.speed_deadband:
                return self._nothing_to_damp(self.free_speeds(x0, None), 0, 0)
        if self._daqp is not None:
            return self._solve_compiled(x0, w, plan, warm_y, warm_start)
        # [ebar at v = 0; ebar with the plan's torques; q of v~ (times r)]
        out = self._prediction @ x0
        if w is not None:
            out += self._prediction_w @ np.asarray(w, dtype=float).ravel()
        if plan is not None:
            out[N : 2 * N] += self._Gd @ plan
        ebar_free, ebar, q_v = out[:N], out[N : 2 * N], out[2 * N :]
        signs = self._pattern(ebar, ebar_free)
        if not np.count_nonzero(signs):  # nothing to damp over the horizon: v = 0 exactly
            return self._nothing_to_damp(ebar_free, 0, 0)
        # Torques in units of r*vs, r from the largest torque the damper can
        # add at the predicted speeds; the cost divided by r² keeps P (and so
        # OSQP's factorization) fixed while the problem stays well scaled.
        dC, dY = self._dC, self._dY
        speed = max(_top(out[: 2 * N]), -_bottom(out[: 2 * N]))
        r = max((dY + dC * speed) / self.vs, MIN_TORQUE_UNIT)
        unit = r * self.vs
        edge = ebar_free * (dC / unit)
        edge_low, edge_high = (edge - dY / unit, edge + dY / unit) if dY else (edge, edge)
        reversal_edge = ebar_free * (-1.0 / r) if self._has_reversal_rows else None
        q_v *= 1.0 / r
        damping_cost = self.model.dt * self.weights.damping / (self._cost_norm * r * r) * unit
        # every scaled bound is at most this (|edge| <= 1, dY/unit <= 1 by r)
        bound_scale = 2.0 + (speed / r if self._has_reversal_rows else 0.0)
        total_iter, solves, guessed = 0, 0, 0
        best: QpSolution | None = None
        status = "not solved"
        # active-set hint: the warm-start duals, |y / r| > ACTIVE_HINT
        guess = warm_start and self._backend == "osqp" and self.settings.active_set_guess
        hint, threshold = warm_y, ACTIVE_HINT * r
        z = y = None  # OSQP's warm start (scaled), formed when OSQP first runs
        for _ in range(self.settings.sign_iterations):
            # torque of full level, dY + dC |ebar|, at the current speeds
            limit = np.abs(ebar)
            limit *= dC
            limit += dY
            np.maximum(limit, 1e-300, out=limit)
            q = q_v
            if damping_cost:  # level per torque: 1 / limit
                q = self._q
                np.divide(signs, limit, out=q)
                q *= damping_cost
                q += q_v
            exact = None
            if guess:
                self._fill_rows(signs, edge_low, edge_high, reversal_edge)
                exact = self._solve_active_set(q, signs, hint, threshold, bound_scale)
            if exact is not None:
                ok, iters = True, 1
                zz, yy, obj, which = exact
                status = f"solved (active set: {which})"
                guessed += 1
            else:
                if solves == 0:
                    z = self._cold_primal if plan is None else plan * (1.0 / unit)
                    y = None if warm_y is None else warm_y * (1.0 / r)
                    if not warm_start:
                        z, y = self._cold_primal, self._cold_dual
                self._fill_bounds(signs, edge_low, edge_high, reversal_edge)
                ok, zz, yy, iters, status, obj = self._solve_once(q, self._l, self._u, z, y)
            self._record(q, self._l, self._u, unit, solves == 0, ok, zz, status)
            total_iter += iters
            solves += 1
            if not ok:
                break
            v = zz * unit
            ebar_v = ebar_free + self._Gd @ v
            if best is None or obj < best.objective:
                levels = signs * v
                levels /= limit
                best = QpSolution(
                    True,
                    v,
                    ebar_v,
                    signs,
                    levels,
                    total_iter,
                    solves,
                    status,
                    None if yy is None else yy * r,
                    obj,
                )
            new_signs = self._pattern(ebar_v, ebar_free)
            if not np.count_nonzero(new_signs != signs):
                break
            if not np.count_nonzero(new_signs):  # v = 0 is then the piece's only point
                break
            signs, ebar = new_signs, ebar_v
            if warm_start:
                z, y = zz, yy
                hint, threshold = yy, ACTIVE_HINT
        if best is None:
            return QpSolution(
                False, np.zeros(N), ebar_free, signs, np.zeros(N), total_iter, solves, status
            )
        best.iterations, best.solves, best.active_set_solves = total_iter, solves, guessed
        return best

    def _fill_bounds(
        self,
        signs: np.ndarray,
        edge_low: np.ndarray,
        edge_high: np.ndarray,
        reversal_edge: np.ndarray | None,
    ) -> None:
        """``l``, ``u`` of the piece of ``signs`` (rows: see _build_constraints)."""
        N, l, u = self.N, self._l, self._u
        positive, negative = signs > 0.0, signs < 0.0
        l[:N] = np.where(negative, -OSQP_INFINITY, 0.0)
        u[:N] = np.where(positive, OSQP_INFINITY, 0.0)
        l[N : 2 * N] = np.where(negative, edge_low, -OSQP_INFINITY)
        u[N : 2 * N] = np.where(positive, edge_high, OSQP_INFINITY)
        if reversal_edge is not None:
            l[2 * N : 3 * N] = np.where(positive, reversal_edge, -OSQP_INFINITY)
            u[2 * N : 3 * N] = np.where(negative, reversal_edge, OSQP_INFINITY)

    def _fill_rows(
        self,
        signs: np.ndarray,
        edge_low: np.ndarray,
        edge_high: np.ndarray,
        reversal_edge: np.ndarray | None,
    ) -> None:
        """The same piece, row by row, for the active-set solve: ``side``
        (+1 upper bound only, -1 lower only, 0 both equal or none) and the
        finite bound (box rows: 0)."""
        N, side, bound = self.N, self._side, self._bound
        np.negative(signs, out=side[:N])
        side[N : 2 * N] = signs
        bound[N : 2 * N] = (
            edge_high if edge_low is edge_high else np.where(signs > 0.0, edge_high, edge_low)
        )
        if reversal_edge is not None:
            np.negative(signs, out=side[2 * N :])
            bound[2 * N :] = reversal_edge

    def _nothing_to_damp(self, ebar_free: np.ndarray, iterations: int, solves: int) -> QpSolution:
        zeros = self._zeros
        return QpSolution(
            True,
            zeros,
            ebar_free,
            zeros,
            zeros,
            iterations,
            solves,
            "no damping possible",
            None,
            0.0,
        )

    def idle(self, x0: np.ndarray, w: np.ndarray | None) -> QpSolution:
        """The plan with no extra torque (nothing solved)."""
        zeros = self._zeros
        return QpSolution(
            True,
            zeros,
            self.free_speeds(np.asarray(x0, dtype=float), w),
            zeros,
            zeros,
            0,
            0,
            "idle",
            None,
            0.0,
        )

    def _pattern(self, ebar: np.ndarray, ebar_free: np.ndarray) -> np.ndarray:
        """Signs of ``ebar``, zero in the dead band and wherever ``v = 0`` would
        not be feasible (the prediction at ``v = 0`` has the other sign)."""
        s = np.sign(ebar)
        s[(np.abs(ebar) < self.speed_deadband) | (s * ebar_free < 0.0)] = 0.0
        return s

    def _solve_active_set(
        self,
        q: np.ndarray,
        signs: np.ndarray,
        hint: np.ndarray | None,
        threshold: float,
        bound_scale: float,
    ) -> tuple[np.ndarray, np.ndarray, float, str] | None:
        """The optimum of the piece if one of three active sets is its own,
        else None: no extra torque (every sign-box row active), full level
        over the whole horizon (every realizability row active), or the rows
        whose ``hint`` dual exceeds ``threshold`` (plus the equality rows),
        repaired up to ``ACTIVE_SET_REPAIRS`` times (primal-dual active-set
        steps: release the rows whose multiplier has the wrong sign, hold
        the violated rows).

        The equality-constrained QP of a set is solved directly: at a vertex
        (one active row per period) the active rows, in period order, are
        lower triangular, since a row of period ``k`` involves ``v[0..k]``
        only (causal prediction), so two triangular solves give the torques
        and the multipliers; any other set takes the dense KKT system. A
        result is kept only if the KKT conditions hold to ``ACTIVE_SET_TOL``:
        stationarity (by construction: backward-stable solves), every row
        within its bounds, every multiplier of the sign of its bound
        (complementarity: only active rows carry one). They are sufficient
        for the optimum of a convex QP: an accepted solution is the point
        OSQP converges to, to a tighter tolerance. Rows as
        :meth:`_fill_rows` left them; ``bound_scale`` bounds the scaled
        bounds. Returns (v~, y, objective) scaled, and which set.
        """
        N = self.N
        side, bound = self._side, self._bound
        tol_p = ACTIVE_SET_TOL * (1.0 + bound_scale)
        tol_d = ACTIVE_SET_TOL * (1.0 + max(_top(q), -_bottom(q)))
        # v = 0: the box rows' multipliers are -q, of their bound's sign
        # where s q >= 0; v = 0 meets every row (the sign pattern makes
        # s * bound >= 0: checked, not assumed)
        if _bottom(q * signs) >= -tol_d and _bottom(side * bound) >= -tol_p:
            y = np.zeros(self._A_dense.shape[0])
            np.negative(q, out=y[:N])
            return self._zeros, y, 0.0, "none"
        if np.count_nonzero(signs) == N:  # full level over the whole horizon
            solved = self._vertex(q, self._full_rows, self._full_t)
            found = (
                None
                if solved is None
                else self._certify(
                    q, solved[0], solved[1], self._full_rows, solved[2], tol_p, tol_d
                )
            )
            if found is not None:
                return *found, "full"
        if hint is None:
            return None
        # OSQP's duals of inactive rows are zero up to round-off
        active = np.abs(hint) > threshold
        active &= side != 0.0  # rows without a bound cannot be active
        active[:N] |= signs == 0.0  # the equality rows (v = 0) always are
        for attempt in range(1 + ACTIVE_SET_REPAIRS):
            solved = self._equality_qp(q, active.nonzero()[0])
            if solved is None:
                return None
            rows, x, g, lam = solved
            violation = side * (self._A_dense @ x - bound)
            pull = lam * side[rows]
            if _top(violation) <= tol_p and (rows.size == 0 or _bottom(pull) >= -tol_d):
                y = np.zeros(side.size)
                y[rows] = lam
                return x, y, float(0.5 * (x @ (g + q))), "repaired" if attempt else "previous"
            # repair (primal-dual active-set step): release the rows that pull
            # the wrong way, hold the violated ones (NaN: neither, then None)
            active[rows[pull < -tol_d]] = False
            active[violation > tol_p] = True
        return None

    def _equality_qp(
        self, q: np.ndarray, rows: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """Minimum of the QP with ``rows`` held at their bounds: (rows, in
        the order of the multipliers, x, H x + q, multipliers), or None
        (more rows than torques, or singular)."""
        N, k = self.N, rows.size
        if k > N:
            return None
        if k == N:  # one row per period? then slot[p] is period p's row
            slot = np.full(N, -1)
            slot[self._row_period[rows]] = self._periods
            if _bottom(slot) >= 0:
                rows = rows[slot]
                solved = self._vertex(q, rows, self._A_dense[rows].T)
                return None if solved is None else (rows, *solved)
        Aa = self._A_dense[rows]
        K = np.zeros((N + k, N + k))
        K[:N, :N] = self._H_dense
        K[:N, N:] = Aa.T
        K[N:, :N] = Aa
        try:
            sol = np.linalg.solve(K, np.concatenate([-q, self._bound[rows]]))
        except np.linalg.LinAlgError:
            return None
        x = sol[:N]
        return rows, x, self._H_dense @ x + q, sol[N:]

    def _vertex(
        self, q: np.ndarray, rows: np.ndarray, At: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """A vertex's (x, H x + q, multipliers): ``At`` is the transpose of
        its active rows in period order (upper triangular, Fortran order)."""
        x, info = _trtrs(At, self._bound[rows], lower=0, trans=1)
        if info:
            return None
        g = self._H_dense @ x + q
        lam, info = _trtrs(At, -g, lower=0, trans=0)
        if info:
            return None
        return x, g, lam

    def _certify(
        self,
        q: np.ndarray,
        x: np.ndarray,
        g: np.ndarray,
        rows: np.ndarray,
        lam: np.ndarray,
        tol_p: float,
        tol_d: float,
    ) -> tuple[np.ndarray, np.ndarray, float] | None:
        """(x, y, objective) if ``x`` meets every row and the multipliers
        ``lam`` of the active ``rows`` have their bounds' signs; each test is
        False for NaN."""
        side = self._side
        if not _top(side * (self._A_dense @ x - self._bound)) <= tol_p:
            return None
        if rows.size and not _bottom(lam * side[rows]) >= -tol_d:
            return None
        y = np.zeros(side.size)
        y[rows] = lam
        return x, y, float(0.5 * (x @ (g + q)))

    def _solve_once(self, q, l, u, z, y):
        if self._osqp is not None:
            return self._solve_osqp(q, l, u, z, y)
        return self._solve_qpsolvers(q, l, u)

    def _solve_compiled(
        self,
        x0: np.ndarray,
        w: np.ndarray | None,
        plan: np.ndarray | None,
        warm_y: np.ndarray | None,
        warm_start: bool,
    ) -> QpSolution:
        """:meth:`solve` with the daqp-direct backend: the same pieces and
        sign iterations, each step one compiled call
        (:mod:`~seacd_drake.controllers.mpc.kernels`).

        A piece whose optimum is ``v = 0`` (the box multipliers ``-q`` of
        their bounds' sign, every row met) is answered without a solver.
        Otherwise the warm-started ``daqp.Model`` solves it: only ``f`` and
        the bounds change from one QP to the next, and DAQP starts from its
        last working set (the previous sign iteration's or period's: in a
        receding horizon it rarely changes; shifting it by one period took
        as many iterations and cost a refactorization); the rows with equal
        bounds (``v = 0``) are two-sided rows like the others. A working-set
        row whose bound on its side became infinite (its sign flipped) is
        dropped first; ``warm_start=False`` starts from the empty set. The
        answer is kept only if the KKT conditions hold to ``ACTIVE_SET_TOL``
        (:func:`~seacd_drake.controllers.mpc.kernels.certify`); otherwise,
        or when DAQP stops unsolved (iteration or time limit), OSQP solves
        the same piece (set up on first need), warm-started as the osqp
        backend is.
        """
        kern, N = self._kern, self.N
        out, l, u, q = self._k_out, self._l, self._u, self._q
        signs = self._k_signs
        wf = self._k_empty if w is None else np.ascontiguousarray(w, dtype=float).ravel()
        pl = self._k_empty if plan is None else np.ascontiguousarray(plan, dtype=float)
        count, r, unit, bound_scale, damping_cost = kern.prepare(
            x0, wf, pl, self._k_P0t, self._k_Pwt, self._k_Gdt, self._k_params, out, signs
        )
        if not count:  # nothing to damp over the horizon: v = 0 exactly
            return self._nothing_to_damp(out[:N].copy(), 0, 0)
        ebar = out[N : 2 * N]
        total_iter = solves = guessed = 0
        best: QpSolution | None = None
        status = "not solved"
        prev_x = prev_lam = None
        for _ in range(self.settings.sign_iterations):
            zero, tol_p, tol_d, stale = kern.piece(
                signs,
                ebar,
                out,
                r,
                unit,
                bound_scale,
                damping_cost,
                self._k_params,
                l,
                u,
                q,
                self._daqp_lam,
            )
            ok = True
            if zero:
                x, iters, obj, status = self._zeros, 1, 0.0, "solved (v = 0)"
                lam = np.zeros(l.size)
                np.negative(q, out=lam[:N])
                guessed += 1
            else:
                obj = math.nan
                if count == N:  # every sign nonzero: try full level over the horizon
                    x, lam = np.empty(N), np.empty(l.size)
                    if kern.full_level(signs, l, u, q, self._A_dense, self._H_dense, x, lam):
                        obj = kern.certify(
                            x,
                            lam,
                            q,
                            l,
                            u,
                            self._A_dense,
                            self._H_dense,
                            self._A_dense_t,
                            tol_p,
                            tol_d,
                        )
                    if obj == obj:
                        iters, status = 1, "solved (full level)"
                        guessed += 1
            if not obj == obj:
                x, lam, flag, iters, obj = self._daqp_piece(q, tol_p, tol_d, warm_start, stale)
                if obj == obj:
                    status = "solved (daqp)"
                    guessed += 1
                else:
                    if self._osqp is None:
                        self._setup_osqp()
                    if solves == 0:
                        z = self._cold_primal if plan is None else pl * (1.0 / unit)
                        y = None if warm_y is None else warm_y * (1.0 / r)
                    else:
                        z, y = prev_x, prev_lam  # the last sign iteration's answer
                    ok, x, lam, more, status, obj = self._solve_osqp(q, l, u, z, y)
                    iters += more
                    status = f"{status} (osqp: daqp exit {flag})"
            self._record(q, l, u, unit, solves == 0, ok, x, status)
            total_iter += iters
            solves += 1
            if not ok:
                break
            prev_x, prev_lam = x, lam
            v, ebar_v, levels, new_signs = (np.empty(N) for _ in range(4))
            changed, count = kern.advance(
                x, unit, out, ebar, self._k_Gdt, signs, self._k_params, v, ebar_v, levels, new_signs
            )
            if best is None or obj < best.objective:
                best = QpSolution(
                    True, v, ebar_v, signs.copy(), levels, total_iter, solves, status, lam * r, obj
                )
            if not changed or not count:  # same pattern, or v = 0 its only point
                break
            signs, ebar = new_signs, ebar_v
        if best is None:
            return QpSolution(
                False,
                np.zeros(N),
                out[:N].copy(),
                signs.copy(),
                np.zeros(N),
                total_iter,
                solves,
                status,
            )
        best.iterations, best.solves, best.active_set_solves = total_iter, solves, guessed
        return best

    def _daqp_piece(
        self, q: np.ndarray, tol_p: float, tol_d: float, warm: bool, stale: bool
    ) -> tuple[np.ndarray, np.ndarray, int, int, float]:
        """DAQP on the piece in ``_l``, ``_u``: (x, multipliers, exit flag,
        iterations, certified objective or NaN). From the last working set
        (``stale``: without its rows that lost their bound), and once more
        from the empty set if that start ends unsolved or uncertified (a
        stale start can end in a cycle or a false infeasibility)."""
        model, l, u, sense = self._daqp, self._l, self._u, self._daqp_sense
        iters = 0
        for start in (("warm" if warm else "empty"), "empty"):
            if start == "empty":
                sense.fill(0)
                model.update(f=q, bupper=u, blower=l, sense=sense)
            elif stale:  # keep the working set's rows that still have their bound
                lam = self._daqp_lam
                np.copyto(
                    sense,
                    np.where(
                        (lam > 0.0) & (u < OSQP_INFINITY),
                        1,
                        np.where((lam < 0.0) & (l > -OSQP_INFINITY), 3, 0),
                    ),
                )
                model.update(f=q, bupper=u, blower=l, sense=sense)
            else:
                model.update(f=q, bupper=u, blower=l)
            x, _fval, flag, info = model.solve()
            iters += int(info["iterations"])
            self._daqp_lam = lam = info["lam"]
            obj = math.nan
            if flag in (1, 2):  # optimal, or within DAQP's soft tolerance
                obj = self._kern.certify(
                    x, lam, q, l, u, self._A_dense, self._H_dense, self._A_dense_t, tol_p, tol_d
                )
            if obj == obj or start == "empty":
                return x, lam, flag, iters, obj
        raise AssertionError("unreachable")  # pragma: no cover

    def _record(self, q, l, u, unit, first, ok, x, status) -> None:  # noqa: E741
        """Keep a copy of one solved QP when recording (benchmarks, tests)."""
        if self.recorded is not None:
            self.recorded.append(
                RecordedQp(
                    q.copy(),
                    l.copy(),
                    u.copy(),
                    unit,
                    first,
                    bool(ok),
                    x.copy() if ok else None,
                    status,
                )
            )

    def reset_warm_start(self) -> None:
        """Forget the solver's working set (a new run starts cold)."""
        if self._daqp is not None:
            self._daqp_sense.fill(0)
            self._daqp.update(sense=self._daqp_sense)
            self._daqp_lam = np.zeros(self._A_shape[0])

    def _solve_osqp(self, q, l, u, z, y):
        # The extension object directly: the Python wrapper's per-call
        # bookkeeping (derivative caches, inf clipping) costs more than a
        # warm-started solve of this size. Infinite bounds are OSQP_INFTY.
        solver = self._osqp_ext
        solver.update_data_vec(q=q, l=l, u=u)
        if z is not None:
            solver.warm_start(z, y)
        solver.solve()
        info = solver.info
        x = solver.solution.x
        # An iterate stopped by the iteration limit is used if it is nearly
        # feasible: the command is clipped to the realizable range anyway.
        ok = bool(np.all(np.isfinite(x))) and (
            info.status_val in OSQP_OK_STATUSES
            or (info.status_val == OSQP_MAX_ITER and info.prim_res <= ACCEPT_RESIDUAL)
        )
        return ok, x.copy(), solver.solution.y.copy(), int(info.iter), info.status, info.obj_val

    def _solve_qpsolvers(self, q, l, u):
        import qpsolvers

        A = self._A_matrix(self._A_data)
        has_l, has_u = l > -OSQP_INFINITY, u < OSQP_INFINITY
        eq = has_l & has_u & (l == u)
        up = has_u & ~eq
        lo = has_l & ~eq
        G = sp.vstack([A[up], -A[lo]]).tocsc()
        h = np.concatenate([u[up], -l[lo]])
        Aeq = A[eq].tocsc() if eq.any() else None
        beq = u[eq] if eq.any() else None
        name = self._qpsolvers_name
        kwargs = {}
        if name in ("daqp", "quadprog", "cvxopt"):
            P = self._P_full.toarray()
            G = G.toarray()
            Aeq = None if Aeq is None else Aeq.toarray()
        else:
            P = self._P_full
        if name == "osqp":
            kwargs.update(eps_abs=1e-9, eps_rel=1e-9, max_iter=200000, polishing=True)
        x = qpsolvers.solve_qp(P, q, G, h, Aeq, beq, solver=name, **kwargs)
        if x is None or not np.all(np.isfinite(x)):
            return False, None, None, 0, f"{name} failed", math.nan
        obj = float(0.5 * x @ (self._P_full @ x) + q @ x)
        return True, np.asarray(x), None, 0, "solved", obj

    # ------------------------------------------------------------ helpers
    def shift(self, solution: QpSolution) -> tuple[np.ndarray, np.ndarray | None]:
        """Warm start for the next period: (plan, duals) moved one step, each
        group's last entry repeated."""
        plan = np.empty(self.N)
        self.shift_into(solution.torque, plan)
        return plan, self.shift_dual(solution)

    def shift_dual(self, solution: QpSolution) -> np.ndarray | None:
        """The duals moved one step (each group of N rows), or None."""
        y = solution.y
        if y is None:
            return None
        if y.size == self._dual_shift.size:  # one gather (each group shifted)
            return y.take(self._dual_shift)
        N = self.N
        groups = y.size // N
        out = np.empty_like(y)
        grid, shifted = y[: groups * N].reshape(groups, N), out[: groups * N].reshape(groups, N)
        shifted[:, :-1] = grid[:, 1:]
        shifted[:, -1] = grid[:, -1]
        out[groups * N :] = y[groups * N :]
        return out

    @staticmethod
    def shift_into(a: np.ndarray, out: np.ndarray) -> None:
        """``out`` = ``a`` moved one step earlier, its last entry repeated."""
        out[:-1] = a[1:]
        out[-1] = a[-1]


def _top(a: np.ndarray) -> float:
    """Largest entry, NaN if any (argmax: cheaper than a ufunc reduction on
    arrays this small)."""
    return a.item(a.argmax())


def _bottom(a: np.ndarray) -> float:
    """Smallest entry, NaN if any."""
    return a.item(a.argmin())


def _osqp_ok_statuses() -> set[int]:
    try:
        from osqp import ext_builtin as ext

        return {int(ext.OSQP_SOLVED), int(ext.OSQP_SOLVED_INACCURATE)}
    except (ImportError, AttributeError):  # pragma: no cover - older osqp
        return {1, 2}


OSQP_OK_STATUSES = _osqp_ok_statuses()
try:
    from osqp import ext_builtin as _ext

    OSQP_MAX_ITER = int(_ext.OSQP_MAX_ITER_REACHED)
except (ImportError, AttributeError):  # pragma: no cover - older osqp
    OSQP_MAX_ITER = -2
