"""Compiled steps of the MPC's damper-torque QP (daqp-direct backend).

One period of :class:`~seacd_drake.controllers.mpc.qp.DamperTorqueQp` with
the ``daqp-direct`` backend is: the prediction, the sign pattern, the
torque unit and the piece's bounds (:func:`prepare` and :func:`piece`, one
call each), DAQP's solve, then its KKT certificate and the next sign
pattern (:func:`certify` and :func:`advance`). Each is one ``numba``
function over the period's arrays: written with numpy ufuncs, the same
steps were about fifty calls of a microsecond each, more than the solve.

The arithmetic is the module doc's of ``mpc_qp`` (same rows, same bounds,
same tolerances); the matrices come in transposed where a product is
accumulated column by column (contiguous, vectorizable, no reduction).
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: bounds at or beyond it are absent (OSQP's and DAQP's infinity)
INF = 1e30

# params: indices into the constant parameter vector
P_DC, P_DY, P_VS, P_DEADBAND, P_REVERSAL, P_MIN_UNIT, P_DAMPING = range(7)
NUM_PARAMS = 7


@njit(cache=True)
def prepare(x0, w, plan, P0t, Pwt, Gdt, params, out, signs):
    """``out`` = [ebar at v = 0; ebar with the plan; q of v~ (times r)] and
    the first sign pattern; returns (nonzero signs, r, unit, bound scale,
    damping cost). ``w`` or ``plan`` empty: zero."""
    n3 = out.shape[0]
    N = n3 // 3
    for i in range(n3):
        out[i] = 0.0
    for j in range(x0.shape[0]):
        xj = x0[j]
        if xj != 0.0:
            for i in range(n3):
                out[i] += P0t[j, i] * xj
    for j in range(w.shape[0]):
        wj = w[j]
        if wj != 0.0:
            for i in range(n3):
                out[i] += Pwt[j, i] * wj
    for j in range(plan.shape[0]):
        pj = plan[j]
        if pj != 0.0:
            for i in range(N):
                out[N + i] += Gdt[j, i] * pj
    deadband = params[P_DEADBAND]
    count = 0
    speed = 0.0
    for k in range(N):
        free, e = out[k], out[N + k]
        speed = max(speed, abs(free), abs(e))
        s = 0.0
        if e > 0.0:
            s = 1.0
        elif e < 0.0:
            s = -1.0
        if abs(e) < deadband or s * free < 0.0:
            s = 0.0
        signs[k] = s
        if s != 0.0:
            count += 1
    dC, dY, vs = params[P_DC], params[P_DY], params[P_VS]
    r = max((dY + dC * speed) / vs, params[P_MIN_UNIT])
    unit = r * vs
    for k in range(2 * N, n3):
        out[k] *= 1.0 / r
    reversal = params[P_REVERSAL] != 0.0
    bound_scale = 2.0 + (speed / r if reversal else 0.0)
    damping_cost = params[P_DAMPING] / (r * r) * unit
    return count, r, unit, bound_scale, damping_cost


@njit(cache=True)
def piece(signs, ebar, out, r, unit, bound_scale, damping_cost, params, l, u, q, lam):
    """Bounds ``l``, ``u`` (rows: sign box, realizability, no reversal) and
    the cost ``q`` of the piece of ``signs`` at the speeds ``ebar``; returns
    (v = 0 is the piece's optimum, tol_p, tol_d, stale): every row meets its
    bounds at v = 0 and each box multiplier ``-q`` has its bound's sign;
    ``stale``: a row with a multiplier in ``lam`` (the solver's last working
    set) has no bound on that multiplier's side in this piece."""
    N = signs.shape[0]
    dC, dY = params[P_DC], params[P_DY]
    reversal = params[P_REVERSAL] != 0.0
    qmax = 0.0
    for k in range(N):
        s = signs[k]
        qk = out[2 * N + k]
        if damping_cost != 0.0:
            limit = max(dY + dC * abs(ebar[k]), 1e-300)
            qk += damping_cost * s / limit
        q[k] = qk
        qmax = max(qmax, abs(qk))
    tol_p = 1e-7 * (1.0 + bound_scale)
    tol_d = 1e-7 * (1.0 + qmax)
    zero = True
    for k in range(N):
        s = signs[k]
        free = out[k]
        edge = free * (dC / unit)
        low, high = edge - dY / unit, edge + dY / unit
        if s > 0.0:
            l[k], u[k] = 0.0, INF
            l[N + k], u[N + k] = -INF, high
            if high < -tol_p or q[k] < -tol_d:
                zero = False
        elif s < 0.0:
            l[k], u[k] = -INF, 0.0
            l[N + k], u[N + k] = low, INF
            if low > tol_p or q[k] > tol_d:
                zero = False
        else:
            l[k], u[k] = 0.0, 0.0
            l[N + k], u[N + k] = -INF, INF
        if reversal:
            edge_r = free * (-1.0 / r)
            if s > 0.0:
                l[2 * N + k], u[2 * N + k] = edge_r, INF
                if edge_r > tol_p:
                    zero = False
            elif s < 0.0:
                l[2 * N + k], u[2 * N + k] = -INF, edge_r
                if edge_r < -tol_p:
                    zero = False
            else:
                l[2 * N + k], u[2 * N + k] = -INF, INF
    stale = False
    for i in range(l.shape[0]):
        if (lam[i] > 0.0 and u[i] >= INF) or (lam[i] < 0.0 and l[i] <= -INF):
            stale = True
            break
    return zero, tol_p, tol_d, stale


@njit(cache=True)
def certify(x, lam, q, l, u, A, H, At, tol_p, tol_d):
    """The objective ``0.5 x'Hx + q'x`` if (x, lam) meets the KKT conditions
    to (tol_p, tol_d), else NaN: every row within its bounds, stationarity
    ``H x + q + A' lam = 0``, and each multiplier beyond ``tol_d`` on the
    bound of its sign (positive: upper) within ``tol_p``."""
    m, N = A.shape
    for i in range(m):
        ax = 0.0
        for j in range(N):
            ax += A[i, j] * x[j]
        if not (ax - u[i] <= tol_p and l[i] - ax <= tol_p):
            return np.nan
        li = lam[i]
        if li > tol_d:
            if not u[i] - ax <= tol_p:
                return np.nan
        elif li < -tol_d:
            if not ax - l[i] <= tol_p:
                return np.nan
        elif not li == li:
            return np.nan
    obj = 0.0
    for j in range(N):
        hx = 0.0
        for k in range(N):
            hx += H[j, k] * x[k]
        res = hx + q[j]
        obj += x[j] * (0.5 * hx + q[j])
        for i in range(m):
            res += At[j, i] * lam[i]
        if not abs(res) <= tol_d:
            return np.nan
    return obj


@njit(cache=True)
def advance(x, unit, out, ebar, Gdt, signs, params, v, ebar_v, levels, new_signs):
    """The torques ``v`` (N·m), their speeds ``ebar_v``, the damping levels
    of ``signs`` at the piece's speeds ``ebar``, and the sign pattern of
    ``ebar_v``; returns (signs changed, nonzero new signs)."""
    N = signs.shape[0]
    for k in range(N):
        v[k] = x[k] * unit
        ebar_v[k] = out[k]
    for j in range(N):
        vj = v[j]
        if vj != 0.0:
            for i in range(N):
                ebar_v[i] += Gdt[j, i] * vj
    dC, dY, deadband = params[P_DC], params[P_DY], params[P_DEADBAND]
    changed, count = 0, 0
    for k in range(N):
        limit = max(dY + dC * abs(ebar[k]), 1e-300)
        levels[k] = signs[k] * v[k] / limit
        e, free = ebar_v[k], out[k]
        s = 0.0
        if e > 0.0:
            s = 1.0
        elif e < 0.0:
            s = -1.0
        if abs(e) < deadband or s * free < 0.0:
            s = 0.0
        new_signs[k] = s
        if s != signs[k]:
            changed += 1
        if s != 0.0:
            count += 1
    return changed, count


@njit(cache=True)
def full_level(signs, l, u, q, A, H, x, lam):
    """The vertex of full level over the whole horizon (every realizability
    row at its bound, ``signs`` all nonzero): ``x`` by forward substitution
    (a row of period k involves v[0..k] only: lower triangular) and the
    rows' multipliers ``lam`` by back substitution on the transpose, the
    other rows' zero. Returns False if a pivot is zero (no vertex)."""
    N = signs.shape[0]
    for k in range(N):
        b = u[N + k] if signs[k] > 0.0 else l[N + k]
        acc = b
        for j in range(k):
            acc -= A[N + k, j] * x[j]
        pivot = A[N + k, k]
        if pivot == 0.0:
            return False
        x[k] = acc / pivot
    for i in range(lam.shape[0]):
        lam[i] = 0.0
    for k in range(N - 1, -1, -1):
        g = q[k]
        for j in range(N):
            g += H[k, j] * x[j]
        acc = -g
        for i in range(k + 1, N):
            acc -= A[N + i, k] * lam[N + i]
        lam[N + k] = acc / A[N + k, k]
    return True
