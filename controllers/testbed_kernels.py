"""Compiled loops of the test-bed MPC: the hybrid rollout and the servo's
rate limit.

Why compiled: each 5 ms tick rolls the hybrid model out over the horizon
two to four times: sequential loops over 40 periods (each step's mode
depends on the state the step before left), which numpy cannot vectorize
and which cost ~5 µs a step as Python (a rollout ~180 µs, ~4.5 µs
compiled). These are the same formulas as
:meth:`~seacd_drake.controllers.testbed_model.TestbedPrediction.step` (the
readable reference, which the tests hold these to) in the same order of
operations, compiled by numba (``cache=True``: compiled once per machine,
not once per process). Every output is a buffer the caller owns.

Mode indices: ``mode + 1`` (0 slipping with ``edot`` < 0, 1 stuck, 2
slipping with ``edot`` > 0); duty index 1 when the duty is fixed
(saturated or given).
"""

from __future__ import annotations

import math

from numba import njit

#: the ``STUCK`` mode (testbed_model.STUCK)
_STUCK = 0


@njit(cache=True)
def rollout_kernel(x0, levers, refs, first_duty, has_first_duty, trans, r_cols, d_cols,
                   t_col, duty_x, duty_of_r, duty_limit, exponent, hold_z, hold_of_duty,
                   static, grip_margin, kinetic, edot_end, edot_duty, edot_tau, stuck_speed,
                   xs, modes, fixed, duties, holds, forces):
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
        c = lever ** exponent
        edot = x1_ - x3_
        hold = (hold_z[0] * x0_ + hold_z[1] * x1_ + hold_z[2] * x2_ + hold_z[3] * x3_
                + hold_of_duty * duty)
        holdable = abs(hold) <= static * c - grip_margin
        if abs(edot) <= stuck_speed and holdable:
            mode = _STUCK
        else:
            mode = 1 if (edot > 0 or (edot == 0 and hold > 0)) else -1
            if c > 0.0 and holdable:
                ahead = (edot_end[0] * x0_ + edot_end[1] * x1_ + edot_end[2] * x2_
                         + edot_end[3] * x3_ + edot_duty * duty
                         + edot_tau * (mode * kinetic * c))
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
