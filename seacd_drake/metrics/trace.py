"""The thesis' metrics (docs/model.md §9.1), from a recorded trace.

Pure functions of arrays: nothing here knows a Drake system. The trace has
two samples per integration step (its start and its end, see
:mod:`seacd_drake.systems.recording`); angles between them are rebuilt by cubic
Hermite interpolation from the logged angle and rate, which is as accurate
as the integrator's own step. Piecewise-constant signals (the damper
command, the stick/slip mode) change only at events, so each step's value is
its end sample.

All times are measured from the start of the commanded move. The error is
taken as ``sign(move) * e``, so a mirrored move gives the same numbers. A
metric that does not exist for a run (no crossing; still ringing at the
end) is ``None``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from seacd_drake.metrics.dense import DenseTrace
from seacd_drake.metrics.impact import contact_metrics
from seacd_drake.systems.recording import Trace


@dataclass(frozen=True)
class MetricsSpec:
    """What the metrics need to know about the run, in SI units."""

    move_start: float
    move: float  # rad, signed
    command_low: float
    command_high: float
    spring_rate: float
    #: ISE and damping effort span this long after the move starts, s (the
    #: scenario's ``metrics_window``: no default here, so there is one source)
    window: float
    sample_period: float
    ringing_fraction: float = 0.05
    settling_fraction: float = 0.02


def _none_if_nan(x: float | None) -> float | None:
    if x is None or not math.isfinite(x):
        return None
    return float(x)


def _bisect(f, lo: float, hi: float, iterations: int = 60) -> float:
    """Root of f in [lo, hi] where f(lo) and f(hi) differ in sign."""
    f_lo = f(lo)
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        f_mid = f(mid)
        if (f_mid > 0) == (f_lo > 0):
            lo, f_lo = mid, f_mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _golden_max(f, lo: float, hi: float, iterations: int = 60) -> float:
    """Maximum value of a unimodal f on [lo, hi]."""
    g = (math.sqrt(5) - 1) / 2
    a, b = lo, hi
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = f(c), f(d)
    for _ in range(iterations):
        if fc > fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = f(d)
    return max(fc, fd, f(lo), f(hi))


def last_exceedance(
    dense: DenseTrace, signal, threshold: float, t_from: float, period: float
) -> float | None:
    """Last time |signal| > threshold after ``t_from``; None if still at the end,
    or if the trace ends before ``t_from`` (a run stopped early says nothing).

    ``signal(t)`` evaluates the signal; the grid locates the last exceedance
    and bisection refines it.
    """
    if dense.t_end <= t_from:
        return None
    grid = np.arange(t_from, dense.t_end, period)
    grid = np.append(grid, dense.t_end)
    over = np.abs(signal(grid)) > threshold
    if not over.any():
        return t_from
    last = int(np.flatnonzero(over)[-1])
    if last == grid.size - 1:
        return None
    return _bisect(lambda t: abs(signal(np.array([t]))[0]) - threshold, grid[last], grid[last + 1])


def first_rising_crossing(trace: Trace, t_from: float, sign: float) -> float | None:
    """First time ``sign*e`` goes from negative to non-negative after t_from."""
    for t, rising in zip(trace.crossing_times, trace.crossing_rising, strict=True):
        if t >= t_from and bool(rising) == (sign > 0):
            return float(t)
    return None


def compute_metrics(trace: Trace, spec: MetricsSpec) -> dict[str, float | int | None]:
    """The metrics of docs/model.md §9.1 plus ISE, effort and energies."""
    dense = DenseTrace(trace)
    sign = 1.0 if spec.move >= 0 else -1.0
    t_move = spec.move_start
    t_win = t_move + spec.window
    amplitude = abs(spec.move)

    def err(t):
        return sign * dense.value("e", t)

    crossing = first_rising_crossing(trace, t_move, sign)
    overshoot = None
    if crossing is not None:
        grid = np.arange(crossing, dense.t_end, spec.sample_period)
        if grid.size:
            values = err(grid)
            j = int(np.argmax(values))
            lo = grid[max(j - 1, 0)]
            hi = grid[min(j + 1, grid.size - 1)]
            peak = _golden_max(lambda t: float(err(np.array([t]))[0]), lo, hi)
            overshoot = math.degrees(max(peak, float(values[j])))

    ringing = last_exceedance(
        dense, err, spec.ringing_fraction * amplitude, t_move, spec.sample_period
    )
    if "reference" in trace.columns:

        def tracking(t):
            return dense.value("thl", t) - dense.value("reference", t)
    else:
        tracking = err
    settling = last_exceedance(
        dense, tracking, spec.settling_fraction * amplitude, t_move, spec.sample_period
    )

    ise = dense.integrate(lambda v: np.degrees(v) ** 2, "e", t_move, t_win)

    span = spec.command_high - spec.command_low
    command = np.clip(
        dense.held("command"),
        min(spec.command_low, spec.command_high),
        max(spec.command_low, spec.command_high),
    )
    level = (command - spec.command_low) / span if span != 0 else np.zeros_like(command)
    effort = dense.held_integral(level, t_move, t_win)
    high = level >= 0.5
    switches = int(np.count_nonzero(high[1:] != high[:-1]))

    cols = trace.columns
    grid_all = np.arange(dense.t_begin, dense.t_end, spec.sample_period)
    e_max = max(np.max(np.abs(cols["e"])), np.max(np.abs(dense.value("e", grid_all))))
    stored = cols["arm_kinetic"] + cols["motor_kinetic"] + cols["spring"]
    supplied = (
        cols["motor_work"] + cols["external_work"] - cols["damper_energy"] - cols["friction_energy"]
    )
    balance = float((supplied[-1] - supplied[0]) - (stored[-1] - stored[0]))

    metrics: dict[str, float | int | None] = {
        "crossing_time_s": None if crossing is None else crossing - t_move,
        "max_overshoot_deg": _none_if_nan(overshoot),
        "ringing_time_s": None if ringing is None else ringing - t_move,
        "settling_time_s": None if settling is None else settling - t_move,
        "ise_deg2s": ise,
        "damping_effort_s": effort,
        "damper_energy_j": float(cols["damper_energy"][-1]),
        "peak_spring_torque_nm": float(spec.spring_rate * e_max),
        "peak_damper_torque_nm": float(np.max(np.abs(cols["damper_torque"]))),
        "damper_switches": switches,
        "energy_balance_error_j": balance,
    }
    if "slipping" in cols:
        slipping = dense.held("slipping") > 0.5
        metrics["stick_time_s"] = dense.held_integral((~slipping).astype(float), t_move, math.inf)
        # transitions from the move start on, like every other metric: a
        # change between two steps happens where the later one starts
        changed = (slipping[1:] != slipping[:-1]) & (dense.t0[1:] >= t_move)
        metrics["mode_switches"] = int(np.count_nonzero(changed))
    if "contact_torque" in cols:
        metrics.update(contact_metrics(dense, t_move, spec.spring_rate))
    return metrics


def stick_intervals(trace: Trace) -> list[tuple[float, float]]:
    """``(start, end)`` of each interval in which the damper sticks, s.

    Exact to the event times: the mode is constant within an integration
    step, so each step's end sample gives its mode. Empty for a damper
    without a stick mode.
    """
    if "slipping" not in trace.columns or trace.time.size < 2:
        return []
    dense = DenseTrace(trace)
    stuck = dense.held("slipping") < 0.5
    intervals: list[tuple[float, float]] = []
    for t0, t1, s in zip(dense.t0, dense.t1, stuck, strict=True):
        if not s:
            continue
        if intervals and intervals[-1][1] == t0:
            intervals[-1] = (intervals[-1][0], float(t1))
        else:
            intervals.append((float(t0), float(t1)))
    return intervals


def resample(trace: Trace, names, period: float) -> dict[str, np.ndarray]:
    """Uniform-grid copies of ``names`` (plus ``t``), for plots and tables."""
    dense = DenseTrace(trace)
    t = np.arange(dense.t_begin, dense.t_end + 0.5 * period, period)
    t = t[t <= dense.t_end]
    out = {"t": t}
    for name in names:
        out[name] = dense.value(name, t)
    return out
