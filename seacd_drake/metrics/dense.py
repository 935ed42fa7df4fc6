"""A recorded trace as a function of time: signals between the logged samples
by cubic Hermite interpolation from the logged value and rate (as accurate as
the integrator's own step), step-wise integrals by 5-point Gauss."""

from __future__ import annotations

import numpy as np

from seacd_drake.systems.recording import STEP_END, STEP_START, Trace

#: derivative column of each Hermite-interpolated column
RATES = {
    "e": "edot",
    "thl": "wl",
    "thm": "wm",
    "reference": "reference_rate",
    "contact_torque": "contact_torque_rate",
}

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(5)


class DenseTrace:
    """Step-wise view of a :class:`Trace`: evaluate signals at any time."""

    def __init__(self, trace: Trace) -> None:
        self.trace = trace
        starts, ends = [], []
        pending = None
        for i, kind in enumerate(trace.kind):
            if kind == STEP_START:
                pending = i
            elif kind == STEP_END and pending is not None:
                if trace.time[i] > trace.time[pending]:
                    starts.append(pending)
                    ends.append(i)
                pending = None
        self.i0 = np.array(starts, dtype=int)
        self.i1 = np.array(ends, dtype=int)
        self.t0 = trace.time[self.i0]
        self.t1 = trace.time[self.i1]

    @property
    def t_begin(self) -> float:
        return float(self.t0[0]) if self.t0.size else 0.0

    @property
    def t_end(self) -> float:
        return float(self.t1[-1]) if self.t1.size else 0.0

    def _step_of(self, t: np.ndarray) -> np.ndarray:
        """Index of the step containing each time (right-continuous)."""
        idx = np.searchsorted(self.t0, t, side="right") - 1
        return np.clip(idx, 0, self.t0.size - 1)

    def value(self, name: str, t) -> np.ndarray:
        """``name`` at times ``t``: Hermite where a rate is logged, else linear."""
        t = np.asarray(t, dtype=float)
        s = self._step_of(t)
        a, b = self.i0[s], self.i1[s]
        t0, t1 = self.t0[s], self.t1[s]
        h = t1 - t0
        u = np.clip((t - t0) / h, 0.0, 1.0)
        y = self.trace.columns[name]
        rate = RATES.get(name)
        if rate is None or rate not in self.trace.columns:
            return y[a] + (y[b] - y[a]) * u
        dy = self.trace.columns[rate]
        u2, u3 = u * u, u * u * u
        return (
            (2 * u3 - 3 * u2 + 1) * y[a]
            + (u3 - 2 * u2 + u) * h * dy[a]
            + (-2 * u3 + 3 * u2) * y[b]
            + (u3 - u2) * h * dy[b]
        )

    def held(self, name: str) -> np.ndarray:
        """Per-step value of a piecewise-constant signal (its end sample)."""
        return self.trace.columns[name][self.i1]

    def integrate(self, func, name: str, t_from: float, t_to: float) -> float:
        """∫ func(signal) dt over [t_from, t_to], 5-point Gauss per step."""
        lo = np.maximum(self.t0, t_from)
        hi = np.minimum(self.t1, t_to)
        keep = hi > lo
        lo, hi = lo[keep], hi[keep]
        if lo.size == 0:
            return 0.0
        mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        tq = mid[:, None] + half[:, None] * _GAUSS_X[None, :]
        vals = func(self.value(name, tq.ravel()).reshape(tq.shape))
        return float(np.sum(half * (vals @ _GAUSS_W)))

    def held_integral(self, values: np.ndarray, t_from: float, t_to: float) -> float:
        """∫ of a per-step constant over [t_from, t_to]."""
        overlap = np.clip(np.minimum(self.t1, t_to) - np.maximum(self.t0, t_from), 0, None)
        return float(np.sum(values * overlap))
