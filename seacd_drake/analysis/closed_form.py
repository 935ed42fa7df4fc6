"""Exact solution of the ideal scenario: a reference independent of any integrator.

With the motor velocity ``wm`` and the damper coefficient ``b`` constant
between events, the arm of the prescribed-motion SEA obeys an affine linear
ODE in ``x = [e, wl]``::

    de/dt = wl - wm,        Jl * dwl/dt = -k*e - b*(wl - wm)

whose flow over a segment is ``expm(M * tau)`` of the augmented matrix
``M = [[A, c], [0, 0]]``. Segment ends are propagated with
:func:`scipy.linalg.expm`; values inside a segment come from the
eigen-decomposition of the same ``A`` (vectorized), cross-checked against
``expm`` at every segment end. Every switch of the piecewise-constant inputs
is an event located by root finding (:func:`scipy.optimize.brentq`) on
that exact flow: the knots of the move, and for the switching strategies
the zero crossings of ``e`` (with the same hysteresis rule as
:mod:`seacd_drake.systems.crossings`: a crossing counts once ``|e|`` has reached the
threshold since the previous one), the arm time, the hold windows and the
scheduled (trajectory-aware) window.

Nothing here imports Drake: tests and benchmarks compare the simulation
against it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import quad
from scipy.linalg import expm
from scipy.optimize import brentq

from seacd_drake.systems.motion import PiecewiseLinearMotion

#: grid on which the event scan looks for sign changes, s (the ringing
#: period is ~1.6 s and the fastest decay ~0.04 s: no root pair hides in it)
SCAN_STEP = 1e-3


@dataclass(frozen=True)
class SwitchingRule:
    """Damper schedule: ``b_low`` except inside high windows (``b_high``).

    ``hold_window=None`` switches no window on crossings (passive); the
    locked joint is ``b_low == b_high``. ``scheduled`` are ``(start, end)``
    windows known in advance (trajectory-aware control).
    """

    b_low: float
    b_high: float
    hold_window: float | None = None
    arm_time: float = 0.0
    threshold: float = math.radians(0.01)
    scheduled: tuple[tuple[float, float], ...] = ()


@dataclass
class Segment:
    """Constant ``wm`` and ``b`` on ``[t0, t1)``, starting from ``x0``."""

    t0: float
    t1: float
    x0: np.ndarray
    wm: float
    b: float
    _modal: tuple = field(default=None, repr=False)


class ExactSolution:
    """Piecewise exact flow of the ideal scenario (see module doc)."""

    def __init__(self, Jl: float, k: float, motion: PiecewiseLinearMotion) -> None:
        self.Jl, self.k, self.motion = float(Jl), float(k), motion
        self.segments: list[Segment] = []
        #: every located zero crossing of e: (time, rising)
        self.crossings: list[tuple[float, bool]] = []
        #: (start, end) of each high-damping interval actually applied
        self.high_intervals: list[tuple[float, float]] = []
        self._starts = np.zeros(0)

    # ---------------------------------------------------------- flow
    def augmented(self, wm: float, b: float) -> np.ndarray:
        """``M`` with ``d/dt [e, wl, 1] = M [e, wl, 1]``."""
        Jl, k = self.Jl, self.k
        return np.array([[0.0, 1.0, -wm], [-k / Jl, -b / Jl, b * wm / Jl], [0.0, 0.0, 0.0]])

    def propagate(self, x0: np.ndarray, wm: float, b: float, tau: float) -> np.ndarray:
        """Exact state after ``tau`` seconds (``expm`` of the augmented matrix)."""
        return (expm(self.augmented(wm, b) * tau) @ np.array([x0[0], x0[1], 1.0]))[:2]

    def _modal_form(self, seg: Segment):
        if seg._modal is None:
            A = self.augmented(seg.wm, seg.b)[:2, :2]
            lam, V = np.linalg.eig(A)
            if np.linalg.cond(V) > 1e8:  # (nearly) critically damped: no eigenbasis
                seg._modal = ()
            else:
                # x(tau) = [0, wm] + V diag(exp(lam tau)) V^-1 (x0 - [0, wm])
                d = np.linalg.solve(V, seg.x0 - np.array([0.0, seg.wm]))
                seg._modal = (lam, V * d[None, :])
        return seg._modal

    def _eval_segment(self, seg: Segment, t: np.ndarray) -> np.ndarray:
        """States ``(len(t), 2)`` inside one segment."""
        tau = np.asarray(t, dtype=float) - seg.t0
        modal = self._modal_form(seg)
        if not modal:
            return np.array([self.propagate(seg.x0, seg.wm, seg.b, s) for s in tau])
        lam, Vd = modal
        x = (np.exp(np.outer(tau, lam)) @ Vd.T).real
        x[:, 1] += seg.wm
        return x

    def state(self, t) -> np.ndarray:
        """Exact ``[e, wl]`` at each time of ``t`` (shape ``(n, 2)``)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        idx = np.clip(np.searchsorted(self._starts, t, side="right") - 1, 0, len(self.segments) - 1)
        out = np.empty((t.size, 2))
        for i in np.unique(idx):
            mask = idx == i
            out[mask] = self._eval_segment(self.segments[i], t[mask])
        return out

    def e(self, t) -> np.ndarray:
        return self.state(t)[:, 0]

    def wl(self, t) -> np.ndarray:
        return self.state(t)[:, 1]

    def inputs(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Motor velocity and damper coefficient in force at each time."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        idx = np.clip(np.searchsorted(self._starts, t, side="right") - 1, 0, len(self.segments) - 1)
        wm = np.array([s.wm for s in self.segments])[idx]
        b = np.array([s.b for s in self.segments])[idx]
        return wm, b

    def edot(self, t) -> np.ndarray:
        wm, _ = self.inputs(t)
        return self.wl(t) - wm

    # ---------------------------------------------------------- integrals
    def integrate(self, func: Callable, t_from: float, t_to: float, chunk: float = 0.05) -> float:
        """``∫ func(t, e, wl, wm, b) dt`` by adaptive quadrature, split at
        every segment boundary (where the integrand may jump) and in chunks."""
        total = 0.0
        for seg in self.segments:
            lo, hi = max(seg.t0, t_from), min(seg.t1, t_to)
            if hi <= lo:
                continue

            def f(t, seg=seg):
                e, wl = self._eval_segment(seg, np.array([t]))[0]
                return func(t, e, wl, seg.wm, seg.b)

            n = max(1, math.ceil((hi - lo) / chunk))
            edges = np.linspace(lo, hi, n + 1)
            for a, b in zip(edges[:-1], edges[1:], strict=True):
                val, _ = quad(f, a, b, epsabs=0.0, epsrel=1e-13, limit=200)
                total += val
        return total

    def ise(self, t_from: float, t_to: float) -> float:
        """``∫ e² dt`` in rad²·s."""
        return self.integrate(lambda t, e, wl, wm, b: e * e, t_from, t_to)

    def dissipated(self, t_from: float, t_to: float) -> float:
        """Damper energy ``∫ b edot² dt``, J."""
        return self.integrate(lambda t, e, wl, wm, b: b * (wl - wm) ** 2, t_from, t_to)

    def motor_work(self, t_from: float, t_to: float) -> float:
        """Work the prescribed motor does, ``∫ -(k e + b edot) wm dt``, J."""
        k = self.k
        return self.integrate(lambda t, e, wl, wm, b: -(k * e + b * (wl - wm)) * wm, t_from, t_to)

    def stored(self, t) -> np.ndarray:
        """Arm kinetic plus spring energy, J."""
        x = self.state(t)
        return 0.5 * self.Jl * x[:, 1] ** 2 + 0.5 * self.k * x[:, 0] ** 2

    def ambiguous_rearm_time(self, threshold: float, sampling: float, t_from: float = 0.0) -> float:
        """First time the hysteresis is too close to call, or ``inf``.

        :mod:`seacd_drake.systems.crossings` re-arms at the first *step start* with
        ``|e| >= threshold``; this solution re-arms the instant ``|e|``
        reaches it. The two agree unless a peak of ``|e|`` barely reaches
        the threshold: above it for less than ``sampling`` (the longest
        step), or below it by less than 1 % (the simulation's own error).
        Comparisons of the two runs are meaningful before this time.
        """
        t_end = self.segments[-1].t1
        grid = np.arange(t_from, t_end, SCAN_STEP)
        mag = np.abs(self.e(grid))
        near = mag >= 0.99 * threshold
        # runs of consecutive "near" samples
        edges = np.flatnonzero(np.diff(np.concatenate(([0], near.astype(int), [0]))))
        for start, stop in zip(edges[::2], edges[1::2], strict=True):
            above = np.count_nonzero(mag[start:stop] >= threshold) * SCAN_STEP
            if above < sampling + 2 * SCAN_STEP:
                return float(grid[start])
        return math.inf

    def first_rising_crossing(self, t_from: float) -> float | None:
        for t, rising in self.crossings:
            if t >= t_from and rising:
                return t
        return None


def _first_root(
    f_grid: np.ndarray, is_event: Callable, f: Callable, grid: np.ndarray
) -> float | None:
    """Earliest bracket on ``grid`` where ``is_event(f0, f1)``, refined by brentq."""
    hits = np.flatnonzero(is_event(f_grid[:-1], f_grid[1:]))
    if hits.size == 0:
        return None
    j = int(hits[0])
    a, b = grid[j], grid[j + 1]
    fa, fb = f(a), f(b)
    if fb == 0.0:
        return float(b)
    if fa == 0.0 or fa * fb > 0:  # a grid value of exactly zero at the left end
        return float(a)
    return float(brentq(f, a, b, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200))


def solve(
    Jl: float,
    k: float,
    motion: PiecewiseLinearMotion,
    rule: SwitchingRule,
    t_end: float,
    x0: Sequence[float] = (0.0, 0.0),
) -> ExactSolution:
    """The exact response of the ideal scenario under ``rule`` on ``[0, t_end]``."""
    sol = ExactSolution(Jl, k, motion)
    t, x = 0.0, np.array(x0, dtype=float)
    armed = abs(x[0]) >= rule.threshold
    window_end = -math.inf
    high_since: float | None = None
    b_now = rule.b_low
    knots = [tk for tk in motion.breaks if tk > 0.0]
    starts = sorted((s, e) for s, e in rule.scheduled)

    def open_until(now: float, end: float) -> None:
        nonlocal window_end, b_now, high_since
        window_end = max(end, window_end)
        if high_since is None:
            high_since = now
        b_now = rule.b_high

    # A scheduled window that starts at or before 0 is open from the start.
    for s, e in starts:
        if s <= 0.0:
            open_until(0.0, e)
    starts = [(s, e) for s, e in starts if s > 0.0]

    while t < t_end:
        wm = motion.evaluate(t)[1]
        # Next time an input changes on its own.
        t_stop = min(
            [t_end]
            + [tk for tk in knots if tk > t]
            + [s for s, _ in starts if s > t]
            + ([window_end] if math.isfinite(window_end) and window_end > t else [])
        )
        seg = Segment(t, t_stop, x.copy(), wm, b_now)
        n = max(2, math.ceil((t_stop - t) / SCAN_STEP) + 1)
        grid = np.linspace(t, t_stop, n)
        values = sol._eval_segment(seg, grid)[:, 0]

        def e_of(s, seg=seg):
            return float(sol._eval_segment(seg, np.array([s]))[0, 0])

        event_t, event = None, None
        if armed:
            # Drake's kCrossesZero: + to non-positive or - to non-negative.
            root = _first_root(
                values, lambda a, b: ((a > 0) & (b <= 0)) | ((a < 0) & (b >= 0)), e_of, grid
            )
            event = "crossing"
        else:
            root = _first_root(
                np.abs(values) - rule.threshold,
                lambda a, b: (a < 0) & (b >= 0),
                lambda s: abs(e_of(s)) - rule.threshold,
                grid,
            )
            event = "rearm"
        if root is not None and root > t:
            event_t = root
        else:
            event = None

        t_next = event_t if event_t is not None else t_stop
        seg.t1 = t_next
        x_next = sol.propagate(seg.x0, wm, b_now, t_next - t)
        x_modal = sol._eval_segment(seg, np.array([t_next]))[0]
        if not np.allclose(x_modal, x_next, rtol=1e-11, atol=1e-12):
            raise AssertionError(f"modal and expm flows disagree at t = {t_next}")
        sol.segments.append(seg)
        t, x = t_next, x_next

        if event == "crossing":
            rising = (x[1] - wm) > 0 if x[1] != wm else x[0] >= 0
            sol.crossings.append((t, bool(rising)))
            armed = False
            if rule.hold_window is not None and t >= rule.arm_time:
                open_until(t, t + rule.hold_window)
        elif event == "rearm":
            armed = True
        # Inputs that change on their own at t (after any event at t).
        for _, e in [w for w in starts if w[0] == t]:
            open_until(t, e)
        if math.isfinite(window_end) and window_end <= t:
            window_end = -math.inf
            b_now = rule.b_low
            sol.high_intervals.append((high_since, t))
            high_since = None
    if high_since is not None:
        sol.high_intervals.append((high_since, t_end))
    sol._starts = np.array([s.t0 for s in sol.segments])
    return sol


def rule_for(scenario, strategy: str) -> SwitchingRule:
    """The :class:`SwitchingRule` of one of the thesis' strategies on an ideal scenario."""
    b0 = scenario.damper.b0
    b_high = b0 + scenario.damper.b_high
    c = scenario.control
    threshold = math.radians(c.crossing_hysteresis_deg)
    arm_time = scenario.move.move_start + c.arm_delay
    if strategy == "passive":
        return SwitchingRule(b0, b0, threshold=threshold)
    if strategy == "locked":
        return SwitchingRule(b_high, b_high, threshold=threshold)
    if strategy == "bang-bang":
        return SwitchingRule(b0, b_high, c.hold_window, arm_time, threshold)
    if strategy == "trajectory-aware":
        start = scenario.move.move_start
        window = (start - c.pre_step_lead, start + c.post_step_window)
        return SwitchingRule(b0, b_high, c.hold_window, arm_time, threshold, (window,))
    raise ValueError(f"no exact rule for strategy {strategy!r}")


def solve_scenario(scenario, strategy: str) -> ExactSolution:
    """Exact response of an ideal scenario (its Jl, k, move, duration)."""
    return solve(
        scenario.Jl,
        scenario.k,
        scenario.move.motion(),
        rule_for(scenario, strategy),
        scenario.simulation.duration,
    )
