"""The MPC's quadratic program over the extra damper torque, and its solvers.

Decision: the extra torque ``v[k]`` over the damper's lowest setting for the
``N`` periods of the horizon (see :mod:`~seacd_drake.controllers.mpc_model`),
condensed (the states are affine in ``v``). A semi-active damper can only
push against the relative velocity, between its lowest and highest setting::

    0 <= s[k] v[k] <= dY + dC * s[k] ebar[k]          (s[k] = sign ebar[k])

with ``ebar[k] = (e[k+1] - e[k]) / dt`` the predicted mean relative velocity
over period ``k`` (affine in ``v``), ``dY``/``dC`` the yield torque and the
viscous coefficient added at full level. For one *fixed* sign pattern
``s`` these constraints are linear, and they are exactly the realizable set
of that pattern: the union over all patterns is the true, non-convex set.
Each QP therefore searches one convex piece exactly; the pattern comes from
the previous solution (shifted by one period), and when the solution's own
predicted signs differ, the QP is solved again on the new piece (at most
``sign_iterations`` times). Steps whose predicted speed is below a dead
band get ``s = 0`` and ``v = 0``: there the relative velocity may change
sign freely (the lowest setting is always realizable). A slack ``sigma``
with an exact (L1) penalty keeps every piece feasible when the guessed
pattern was wrong; a solution with ``sigma = 0`` and a consistent pattern is
realizable in the model. Why this is sound: no solution ever asks the
damper for energy injection or for more than its range (every piece lies
inside the true set), and the command that is applied is converted from
the first torque at the measured state and clipped to the device range, so
the plant only ever receives commands it can realize.

Objective (in deg²·s, the ISE's unit): ``sum dt*q*e[k]^2`` over the
horizon, the passive cost-to-go ``x[N]' P x[N]`` (a short horizon then
behaves like a long one), ``damping_weight`` per second of full damping,
and a tiny regularization that makes the solution unique (so two solvers
can be compared). The damping level of a torque is ``s v / (dY + dC |e^|)``
at the *predicted* speed ``e^`` of the previous iterate (the effort is not
linear in the torque); the controller accounts the applied level exactly.

Solvers: ``osqp`` directly (set up once; every step only updates ``q``,
``l``, ``u`` and the values of ``A`` and warm-starts; iteration limit, so
the result is deterministic) or any ``qpsolvers`` backend (a new problem
per solve, for cross-checks).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from seacd_drake.controllers.mpc_model import DamperRange, LinearPrediction

#: OSQP's infinity; bounds at or beyond it are absent
_INF = 1e30
#: weight of the exact penalty on the realizability slack (normalized cost)
SLACK_PENALTY = 1e4
#: regularization of v and sigma (normalized cost): unique solutions
REGULARIZATION = 1e-7


@dataclass
class QpSolution:
    """One solve (possibly several sign iterations) of the horizon QP."""

    ok: bool
    torque: np.ndarray  # extra torque per period, N·m (N,)
    slack: np.ndarray  # realizability slack, N·m (N,)
    edot: np.ndarray  # predicted mean relative velocity per period (N,)
    signs: np.ndarray  # sign pattern of the accepted piece (N,)
    levels: np.ndarray  # damping level per period (N,)
    iterations: int  # solver iterations over all sign iterations
    solves: int
    status: str
    z: np.ndarray | None = None  # scaled primal [v~, sigma~]
    y: np.ndarray | None = None  # dual
    objective: float = math.nan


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
    extra: dict = field(default_factory=dict)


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
        self._condense()
        self._build_cost()
        self._build_constraints()
        self._backend = self.settings.backend
        self._osqp = None
        if self._backend == "osqp":
            self._setup_osqp()
        else:
            self._check_qpsolvers_backend()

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
                Gam[(k - 1) * n:k * n, j] = (Akj @ B)[:, 0]
                Psi[(k - 1) * n:k * n, j * nw:(j + 1) * nw] = Akj @ W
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
        H = 2.0 * vs * vs * (self._Q * self._Ge.T @ self._Ge
                             + self._GamN.T @ self._P_term @ self._GamN)
        self._cost_norm = float(max(np.max(np.diag(H)), 1e-300))
        H = H / self._cost_norm + 2.0 * REGULARIZATION * np.eye(N)
        P = np.zeros((3 * N, 3 * N))
        P[:N, :N] = H
        P[N:, N:] = 2.0 * REGULARIZATION * np.eye(2 * N)
        self._P = sp.csc_matrix(np.triu(P))
        self._P_full = sp.csc_matrix(P)
        # [q of v~ (N); ebar with v = 0 (N)] = affine_map @ [x0; w]
        q_x0 = 2.0 * vs * (self._Q * self._Ge.T @ self._Fe
                           + self._GamN.T @ self._P_term @ self._PhiN) / self._cost_norm
        q_w = 2.0 * vs * (self._Q * self._Ge.T @ self._He
                          + self._GamN.T @ self._P_term @ self._PsiN) / self._cost_norm
        self._affine_map = np.vstack([np.hstack([q_x0, q_w]),
                                      np.hstack([self._Fd, self._Hd])])

    def _terminal_matrix(self, q_error: float) -> np.ndarray | None:
        level = self.weights.terminal_level
        if level is None:
            return None
        return self.model.cost_to_go(q_error, float(level) * self.damper.extra_viscous)

    def _build_constraints(self) -> None:
        """Constant matrix; the sign pattern only moves the bounds.

        Variables ``[v~ (N), sigma+ (N), sigma- (N)]`` (torque and slacks in
        units of the torque scale). Rows: [0, N) torque sign box;
        [N, 2N) ``v~_k - dC*Gd_k v~ - sigma+_k + sigma-_k`` (realizability,
        upper bound for s = +1, lower for s = -1); [2N, 4N) slacks >= 0;
        4N the effort budget (its coefficients are refreshed only while the
        budget can bind within the horizon).
        """
        N, dC = self.N, self.damper.extra_viscous
        dense = np.zeros((4 * N + 1, 3 * N))
        dense[:N, :N] = np.eye(N)
        dense[N:2 * N, :N] = np.eye(N) - dC * self._Gd
        dense[N:2 * N, N:2 * N] = -np.eye(N)
        dense[N:2 * N, 2 * N:] = np.eye(N)
        dense[2 * N:4 * N, N:] = np.eye(2 * N)
        dense[4 * N, :N] = 1.0  # placeholder values, kept as structure
        pattern = dense != 0.0
        pattern[N:2 * N, :N] |= np.tril(np.ones((N, N), dtype=bool)) if dC else False
        rows, cols = np.nonzero(pattern)
        ids = np.arange(rows.size, dtype=float) + 1.0
        A = sp.csc_matrix((ids, (rows, cols)), shape=dense.shape)
        perm = A.data.astype(int) - 1
        self._A_indices, self._A_indptr = A.indices.copy(), A.indptr.copy()
        self._A_shape = A.shape
        self._A_data = dense[rows[perm], cols[perm]]
        self._budget_entries = np.flatnonzero(rows[perm] == 4 * N)
        self._budget_cols = cols[perm][self._budget_entries]
        self._budget_coefficients = None  # what the solver holds now
        m = self._A_shape[0]
        self._l, self._u = np.full(m, -_INF), np.full(m, _INF)
        self._l[2 * N:4 * N] = 0.0
        self._q = np.zeros(3 * N)
        self._q[N:] = SLACK_PENALTY

    def _A_matrix(self, data: np.ndarray) -> sp.csc_matrix:
        return sp.csc_matrix((data, self._A_indices, self._A_indptr), shape=self._A_shape)

    def _setup_osqp(self) -> None:
        import osqp

        s = self.settings
        m = self._A_shape[0]
        self._osqp = osqp.OSQP()
        self._osqp.setup(
            P=self._P, q=np.zeros(self._A_shape[1]), A=self._A_matrix(self._A_data),
            l=np.full(m, -_INF), u=np.full(m, _INF),
            verbose=False, eps_abs=s.tolerance, eps_rel=s.tolerance,
            max_iter=s.max_iter, polishing=False, warm_starting=True,
            adaptive_rho=True, adaptive_rho_interval=25, check_termination=5,
            time_limit=s.time_limit if s.time_limit > 0 else 1e10,
            **s.extra,
        )
        self._osqp_ext = self._osqp._solver

    def _check_qpsolvers_backend(self) -> None:
        import qpsolvers

        name = self._qpsolvers_name()
        if name not in qpsolvers.available_solvers:
            raise ValueError(
                f"qp_solver = {self._backend!r} is not installed: accepted osqp, "
                + ", ".join(qpsolvers.available_solvers)
            )

    def _qpsolvers_name(self) -> str:
        return "osqp" if self._backend == "qpsolvers-osqp" else self._backend

    # ------------------------------------------------------------ one solve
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

    def solve(
        self,
        x0: np.ndarray,
        w: np.ndarray,
        window: np.ndarray,
        budget_left: float,
        edot_guess: np.ndarray | None = None,
        warm_z: np.ndarray | None = None,
        warm_y: np.ndarray | None = None,
    ) -> QpSolution:
        """Solve from state ``x0`` with exogenous inputs ``w`` (N x m).

        ``window[k]`` is the fraction of period ``k`` inside the effort
        window; ``budget_left`` the full-damping seconds still allowed there
        (``inf``: no budget). ``edot_guess`` gives the sign pattern and the
        speeds of the effort linearization (default: the passive prediction).
        """
        N, vs, dt = self.N, self.vs, self.model.dt
        damper = self.damper
        affine = self._affine_map @ np.concatenate([np.asarray(x0, dtype=float),
                                                    np.asarray(w, dtype=float).ravel()])
        q_v, ebar_free = affine[:N], affine[N:]
        guess = ebar_free if edot_guess is None else np.asarray(edot_guess, dtype=float)
        signs = self.signs_of(guess)
        edge_low = (damper.extra_viscous * ebar_free - damper.extra_yield) / vs
        edge_high = (damper.extra_viscous * ebar_free + damper.extra_yield) / vs
        reach = float(np.sum(window)) * dt
        budget_binds = math.isfinite(budget_left) and budget_left < 1.5 * reach
        l, u = self._l, self._u
        u[4 * N] = min(budget_left, _INF) if budget_binds else _INF
        q = self._q
        damping_cost = dt * self.weights.damping / self._cost_norm
        total_iter, solves = 0, 0
        best: QpSolution | None = None
        status = "not solved"
        z, y = warm_z, warm_y
        for _ in range(self.settings.sign_iterations):
            positive, negative = signs > 0.0, signs < 0.0
            level_per_v = vs / np.maximum(damper.extra_limit(guess), 1e-12)
            q[:N] = q_v + signs * (damping_cost * level_per_v)
            l[:N] = 0.0
            l[:N][negative] = -_INF
            u[:N] = 0.0
            u[:N][positive] = _INF
            lm, um = l[N:2 * N], u[N:2 * N]
            lm[:] = -_INF
            lm[negative] = edge_low[negative]
            um[:] = _INF
            um[positive] = edge_high[positive]
            data = None
            if budget_binds:
                coefficients = window * dt * signs * level_per_v
                if (self._budget_coefficients is None
                        or not np.array_equal(coefficients, self._budget_coefficients)):
                    data = self._A_data.copy()
                    data[self._budget_entries] = coefficients[self._budget_cols]
                    self._budget_coefficients = coefficients
            ok, zz, yy, iters, status, obj = self._solve_once(q, l, u, data, z, y)
            total_iter += iters
            solves += 1
            if not ok:
                break
            v = zz[:N] * vs
            ebar = ebar_free + self._Gd @ v
            levels = signs * zz[:N] * level_per_v
            best = QpSolution(True, v, (zz[N:2 * N] + zz[2 * N:]) * vs, ebar, signs,
                              levels, total_iter, solves, status, zz, yy, obj)
            new_signs = self.signs_of(ebar)
            if np.array_equal(new_signs, signs):
                break
            signs, guess, z, y = new_signs, ebar, zz, yy
        if best is None:
            return QpSolution(False, np.zeros(N), np.zeros(N), ebar_free, signs,
                              np.zeros(N), total_iter, solves, status)
        best.iterations, best.solves = total_iter, solves
        return best

    def _solve_once(self, q, l, u, data, z, y):
        if self._osqp is not None:
            return self._solve_osqp(q, l, u, data, z, y)
        return self._solve_qpsolvers(q, l, u, data)

    def _solve_osqp(self, q, l, u, data, z, y):
        # The extension object directly: the Python wrapper's per-call
        # bookkeeping (derivative caches, inf clipping) costs more than a
        # warm-started solve of this size. Infinite bounds are OSQP_INFTY.
        solver = self._osqp_ext
        solver.update_data_vec(q=q, l=l, u=u)
        if data is not None:
            solver.update_data_mat(P_x=None, P_i=None, A_x=data, A_i=None)
        if z is not None:
            solver.warm_start(z, y)
        solver.solve()
        info = solver.info
        x = solver.solution.x
        ok = info.status_val in _OSQP_OK and bool(np.all(np.isfinite(x)))
        return ok, x.copy(), solver.solution.y.copy(), int(info.iter), info.status, info.obj_val

    def _solve_qpsolvers(self, q, l, u, data):
        import qpsolvers

        if data is None:
            data = self._A_data.copy()
            if self._budget_coefficients is not None:
                data[self._budget_entries] = self._budget_coefficients[self._budget_cols]
        A = self._A_matrix(data)
        has_l, has_u = l > -_INF, u < _INF
        eq = has_l & has_u & (l == u)
        up = has_u & ~eq
        lo = has_l & ~eq
        G = sp.vstack([A[up], -A[lo]]).tocsc()
        h = np.concatenate([u[up], -l[lo]])
        Aeq = A[eq].tocsc() if eq.any() else None
        beq = u[eq] if eq.any() else None
        name = self._qpsolvers_name()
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
    def shift(self, solution: QpSolution) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Warm start for the next period: (edot guess, z, y) moved one step."""
        def shifted(a):
            return np.concatenate([a[1:], a[-1:]])

        N = self.N
        edot = shifted(solution.edot)
        z = None
        if solution.z is not None:
            zz = solution.z
            z = np.concatenate([shifted(zz[:N]), shifted(zz[N:2 * N]), shifted(zz[2 * N:])])
        y = None
        if solution.y is not None:
            yy = solution.y
            y = np.concatenate([shifted(yy[:N]), shifted(yy[N:2 * N]),
                                shifted(yy[2 * N:3 * N]), shifted(yy[3 * N:4 * N]),
                                yy[4 * N:]])
        return edot, z, y


def _osqp_ok_statuses() -> set[int]:
    try:
        from osqp import ext_builtin as ext

        return {int(ext.OSQP_SOLVED), int(ext.OSQP_SOLVED_INACCURATE)}
    except (ImportError, AttributeError):  # pragma: no cover - older osqp
        return {1, 2}


_OSQP_OK = _osqp_ok_statuses()
