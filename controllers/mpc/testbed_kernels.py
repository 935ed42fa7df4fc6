"""Compiled loops of the test-bed MPC: the hybrid rollout, the servo's rate
limit, the plan's cost and the linearization of one lever QP.

Why compiled: each 5 ms tick rolls the hybrid model out over the horizon
two to four times: sequential loops over 40 periods (each step's mode
depends on the state the step before left), which numpy cannot vectorize
and which cost ~5 µs a step as Python (a rollout ~180 µs, ~4.5 µs
compiled); each QP's linearization is another such loop (the sensitivities
d x[k] / d lam, one 6 x 6 product a period). These are the same formulas as
:meth:`~seacd_drake.controllers.mpc.testbed_model.TestbedPrediction.step` (the
readable reference, which the tests hold these to) in the same order of
operations, compiled by numba (``cache=True``: compiled once per machine,
not once per process). Every output is a buffer the caller owns.

Mode indices: ``mode + 1`` (0 slipping with ``edot`` < 0, 1 stuck, 2
slipping with ``edot`` > 0); duty index 1 when the duty is fixed
(saturated or given).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: the ``STUCK`` mode (testbed_model.STUCK)
_STUCK = 0


@njit(cache=True)
def rollout_kernel(
    x0,
    levers,
    refs,
    first_duty,
    has_first_duty,
    trans,
    r_cols,
    d_cols,
    t_col,
    duty_x,
    duty_of_r,
    duty_limit,
    exponent,
    hold_z,
    hold_of_duty,
    static,
    grip_margin,
    kinetic,
    edot_end,
    edot_duty,
    edot_tau,
    stuck_speed,
    xs,
    modes,
    fixed,
    duties,
    holds,
    forces,
):
    """The hybrid model over ``len(levers)`` periods, into ``xs`` (N + 1, 6),
    ``modes``, ``fixed``, ``duties``, ``holds``, ``forces`` (N each)."""
    n = levers.shape[0]
    for j in range(6):
        xs[0, j] = x0[j]
    for i in range(n):
        x0_, x1_, x2_, x3_, x4_, x5_ = xs[i, 0], xs[i, 1], xs[i, 2], xs[i, 3], xs[i, 4], xs[i, 5]
        r = refs[i]
        fx = has_first_duty and i == 0
        if fx:
            duty = first_duty
        else:
            duty = (duty_x[0] * x0_ + duty_x[4] * x4_ + duty_x[5] * x5_) + duty_of_r * r
            if abs(duty) > duty_limit:
                duty = math.copysign(duty_limit, duty)
                fx = True
        lever = min(max(levers[i], 0.0), 1.0)
        c = lever**exponent
        edot = x1_ - x3_
        hold = (
            hold_z[0] * x0_
            + hold_z[1] * x1_
            + hold_z[2] * x2_
            + hold_z[3] * x3_
            + hold_of_duty * duty
        )
        holdable = abs(hold) <= static * c - grip_margin
        if abs(edot) <= stuck_speed and holdable:
            mode = _STUCK
        else:
            mode = 1 if (edot > 0 or (edot == 0 and hold > 0)) else -1
            if c > 0.0 and holdable:
                ahead = (
                    edot_end[0] * x0_
                    + edot_end[1] * x1_
                    + edot_end[2] * x2_
                    + edot_end[3] * x3_
                    + edot_duty * duty
                    + edot_tau * (mode * kinetic * c)
                )
                if ahead * mode < 0.0:
                    mode = _STUCK
        m, f = mode + 1, 1 if fx else 0
        tau = mode * kinetic * c
        for j in range(6):
            a = trans[m, f, j]
            v = a[0] * x0_ + a[1] * x1_ + a[2] * x2_ + a[3] * x3_ + a[4] * x4_ + a[5] * x5_
            v += r_cols[m, f, j] * r
            if fx:
                v += d_cols[m, f, j] * duty
            if mode != _STUCK:
                v += t_col[j] * tau
            xs[i + 1, j] = v
        modes[i] = mode
        fixed[i] = fx
        duties[i] = duty
        holds[i] = hold if mode == _STUCK else 0.0
        forces[i] = c


@njit(cache=True)
def follow_kernel(lever, targets, step, out):
    """Lever levels per period while following ``targets`` at most ``step``
    per period (the servo's rate limit), into ``out``."""
    for i in range(targets.shape[0]):
        lever = lever + min(max(targets[i] - lever, -step), step)
        out[i] = lever


@njit(cache=True)
def feasible_kernel(lever, queue, plan, d, step, out):
    """``plan`` moved onto the servo's constraints (``LeverQp.feasible_plan``):
    the pipeline's ``d`` levels ``queue`` first, then each level of ``plan``
    (clipped to [0, 1]) followed within ``step`` of the one before; the
    levels clipped to [0, 1], into ``out``."""
    for i in range(out.shape[0]):
        target = queue[i] if i < d else min(max(plan[i], 0.0), 1.0)
        lever = lever + min(max(target - lever, -step), step)
        out[i] = min(max(lever, 0.0), 1.0)


@njit(cache=True)
def slope_kernel(lam, p, secant_level, out):
    """d c / d lam of ``c = lam^p`` as the QP linearizes it: the tangent, or
    below ``secant_level`` the secant to it (``LeverQp`` module doc)."""
    for i in range(lam.shape[0]):
        v = lam[i]
        if v < secant_level:
            out[i] = (secant_level**p - max(v, 0.0) ** p) / max(secant_level - v, 1e-12)
        else:
            out[i] = p * max(v, 1e-12) ** (p - 1.0)


@njit(cache=True)
def plan_cost(xs, levers, refs, q_error, q_track, P_term, dt, damping):
    """The QP's objective on a rollout, deg²·s (``LeverQp.cost``)."""
    n = levers.shape[0]
    total = 0.0
    errors = 0.0
    tracks = 0.0
    for k in range(1, n + 1):
        e = xs[k, 0] - xs[k, 2]
        t = xs[k, 0] - refs[k]
        errors += e * e
        tracks += t * t
    r = refs[n]
    dev = np.empty(6)
    for j in range(6):
        dev[j] = xs[n, j]
    dev[0] -= r
    dev[2] -= r
    quad = 0.0
    for i in range(6):
        for j in range(6):
            quad += dev[i] * P_term[i, j] * dev[j]
    total = q_error * errors + q_track * tracks + quad + dt * damping * np.sum(levers)
    return total


@njit(cache=True)
def linearize_kernel(
    modes,
    fixed,
    holds,
    forces,
    xs,
    refs,
    lam,
    slope,
    trans,
    force_cols,
    hold_rows,
    P_term,
    q_error,
    q_track,
    dt,
    damping,
    static,
    grip_margin,
    regularization,
    G,
    Ge,
    Gt,
    H,
    q,
    rows,
    lo_m,
    up_m,
    infinity,
):
    """One QP linearized along a rollout (``LeverQp._qp``), into the caller's
    buffers: ``G`` (N + 1, 6, N) the sensitivities d x[k] / d lam, ``Ge`` and
    ``Gt`` (N, N) those of the error and of the arm angle, ``H`` (N, N) and
    ``q`` (N) the normalized cost, ``rows`` (N, N) the per-step mode rows and
    ``lo_m``/``up_m`` their bounds, each row in units of its largest
    coefficient. Causality: ``x[k]``
    depends on ``lam[:k]`` only, so only those columns are computed."""
    n = lam.shape[0]
    G[0, :, :] = 0.0
    for k in range(n):
        m = modes[k] + 1
        f = 1 if fixed[k] else 0
        A = trans[m, f]
        g0, g1, g2, g3, g4, g5 = G[k, 0], G[k, 1], G[k, 2], G[k, 3], G[k, 4], G[k, 5]
        for i in range(6):
            a0, a1, a2, a3, a4, a5 = A[i, 0], A[i, 1], A[i, 2], A[i, 3], A[i, 4], A[i, 5]
            out = G[k + 1, i]
            for j in range(k):  # contiguous in j: vectorized
                out[j] = a0 * g0[j] + a1 * g1[j] + a2 * g2[j] + a3 * g3[j] + a4 * g4[j] + a5 * g5[j]
            G[k + 1, i, k] = 0.0
            for j in range(k + 1, n):
                G[k + 1, i, j] = 0.0
        if modes[k] != _STUCK:
            for i in range(6):
                G[k + 1, i, k] += force_cols[m, i] * slope[k]
    for k in range(n):
        for j in range(n):
            Ge[k, j] = G[k + 1, 0, j] - G[k + 1, 2, j]
            Gt[k, j] = G[k + 1, 0, j]
    GN = G[n]
    PG = P_term @ GN
    H[:, :] = q_error * (Ge.T @ Ge) + GN.T @ PG
    if q_track != 0.0:  # (the test bed's default tracking weight is 0)
        H += q_track * (Gt.T @ Gt)
    H *= 2.0
    e_bar = np.empty(n)
    t_bar = np.empty(n)
    for k in range(n):
        e_bar[k] = xs[k + 1, 0] - xs[k + 1, 2]
        t_bar[k] = xs[k + 1, 0] - refs[k + 1]
    r = refs[n]
    dev = xs[n].copy()
    dev[0] -= r
    dev[2] -= r
    g = 2.0 * (q_error * (Ge.T @ e_bar) + q_track * (Gt.T @ t_bar) + PG.T @ dev)
    g += dt * damping
    scale = 1e-12
    for i in range(n):
        scale = max(scale, H[i, i], abs(g[i]))
    for i in range(n):
        for j in range(n):
            H[i, j] /= scale
        H[i, i] += 2.0 * regularization
    q[:] = g / scale - H @ lam
    # one row per step: a stuck step's holding torque within the static
    # friction of its lever; a slipping step's end speed not reversed; each
    # in units of its largest coefficient (infinite bounds stay infinite)
    for k in range(n):
        mode = modes[k]
        sign = 1.0 if holds[k] >= 0.0 else -1.0
        if mode == _STUCK:
            hr = hold_rows[1 if fixed[k] else 0]
            for j in range(n):
                rows[k, j] = sign * (
                    hr[0] * G[k, 0, j]
                    + hr[1] * G[k, 1, j]
                    + hr[2] * G[k, 2, j]
                    + hr[3] * G[k, 3, j]
                    + hr[4] * G[k, 4, j]
                    + hr[5] * G[k, 5, j]
                )
            rows[k, k] -= static * slope[k]
        else:
            for j in range(n):
                rows[k, j] = mode * (G[k + 1, 1, j] - G[k + 1, 3, j])
        base = 0.0
        norm = 1e-12
        for j in range(n):
            base += rows[k, j] * lam[j]
            norm = max(norm, abs(rows[k, j]))
        lo_m[k] = -infinity
        up_m[k] = infinity
        if mode == _STUCK:
            up_m[k] = (static * forces[k] - grip_margin - sign * holds[k] + base) / norm
        else:
            edot_end = xs[k + 1, 1] - xs[k + 1, 3]
            if mode * edot_end >= 0.0:  # friction may stop it only
                lo_m[k] = (-mode * edot_end + base) / norm
        for j in range(n):
            rows[k, j] /= norm
