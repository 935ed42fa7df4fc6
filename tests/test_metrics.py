"""metrics.py on synthetic traces whose answers are known in closed form.

A trace is built the way TraceRecorder writes one (a start and an end sample
per step, piecewise-constant signals valued per step), from analytic
signals: a decaying oscillation ``e = -A exp(-s tau) cos(w tau)`` after the
move (``tau = t - move_start``), whose crossing, overshoot, last exceedance
and ISE are exact.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from seacd_drake.metrics.trace import DenseTrace, MetricsSpec, compute_metrics
from seacd_drake.systems.recording import INITIAL, STEP_END, STEP_START, Trace

MOVE_START = 1.0
MOVE = math.radians(120.0)
A, SIGMA, OMEGA = 1.2, 0.6, 4.0
LOW, HIGH = 2.0, 52.0


def e_exact(t, sign=1.0):
    tau = np.asarray(t, dtype=float) - MOVE_START
    return -sign * A * np.exp(-SIGMA * tau) * np.cos(OMEGA * tau)


def edot_exact(t, sign=1.0):
    tau = np.asarray(t, dtype=float) - MOVE_START
    return (
        sign
        * A
        * np.exp(-SIGMA * tau)
        * (SIGMA * np.cos(OMEGA * tau) + OMEGA * np.sin(OMEGA * tau))
    )


def command_exact(t):
    """High on [2.0, 2.5) and [3.0, 3.25)."""
    t = np.asarray(t, dtype=float)
    high = ((t >= 2.0) & (t < 2.5)) | ((t >= 3.0) & (t < 3.25))
    return np.where(high, HIGH, LOW)


def make_trace(t_end=12.0, sign=1.0, step=1e-2, crossings=True, rng=None) -> Trace:
    """Samples of the analytic signals, two per step, steps breaking at the
    command's switch times (as events make the simulator do)."""
    rng = rng or np.random.default_rng(3)
    breaks = [MOVE_START, 2.0, 2.5, 3.0, 3.25, t_end]
    times = [MOVE_START]
    for a, b in zip(breaks[:-1], breaks[1:], strict=True):
        t = a
        while t < b - 1e-12:  # uneven steps, like an error-controlled integrator
            t = min(b, t + step * rng.uniform(0.5, 1.5))
            times.append(t)
    times = np.array(times)
    t_s, kind = [times[0]], [INITIAL]
    held = [command_exact(times[0])]
    for t0, t1 in zip(times[:-1], times[1:], strict=True):
        in_force = command_exact(0.5 * (t0 + t1))  # what holds during the step
        t_s += [t0, t1]
        kind += [STEP_START, STEP_END]
        held += [in_force, in_force]
    t_s = np.array(t_s)
    e, edot = e_exact(t_s, sign), edot_exact(t_s, sign)
    thm = np.full_like(t_s, sign * MOVE)
    zeros = np.zeros_like(t_s)
    columns = {
        "e": e,
        "edot": edot,
        "thm": thm,
        "wm": zeros,
        "am": zeros,
        "thl": thm + e,
        "wl": edot,
        "reference": thm,
        "reference_rate": zeros,
        "command": np.array(held, dtype=float),
        "damper_torque": np.array(held) * edot,
        "motor_work": zeros,
        "damper_energy": zeros,
        "external_work": zeros,
        "friction_energy": zeros,
        "arm_kinetic": zeros,
        "motor_kinetic": zeros,
        "spring": zeros,
    }
    zero_times = MOVE_START + (np.arange(0, 40) + 0.5) * math.pi / OMEGA
    zero_times = zero_times[zero_times < t_end] if crossings else np.zeros(0)
    rising = (np.arange(zero_times.size) % 2 == 0) == (sign > 0)
    return Trace(t_s, np.array(kind), columns, zero_times, rising)


def spec(sign=1.0, window=4.0) -> MetricsSpec:
    return MetricsSpec(
        move_start=MOVE_START,
        move=sign * MOVE,
        command_low=LOW,
        command_high=HIGH,
        spring_rate=80.0,
        window=window,
        sample_period=1e-3,
    )


def last_exceedance(threshold: float, t_end: float) -> float:
    """Last time |e| > threshold (exact, on the analytic signal)."""
    grid = np.arange(MOVE_START, t_end, 1e-4)
    over = np.flatnonzero(np.abs(e_exact(grid)) > threshold)
    j = over[-1]
    return brentq(lambda t: abs(e_exact(t)) - threshold, grid[j], grid[j + 1], xtol=1e-14)


def test_hermite_reconstruction_is_exact_for_cubics():
    rng = np.random.default_rng(11)
    c = rng.normal(size=4)
    times = np.cumsum(np.r_[0.0, rng.uniform(0.01, 0.3, 40)])
    t_s = np.repeat(times, 2)[1:-1]
    kind = np.tile([STEP_START, STEP_END], times.size - 1)
    y = np.polyval(c, t_s)
    dy = np.polyval(np.polyder(c), t_s)
    trace = Trace(t_s, kind, {"e": y, "edot": dy}, np.zeros(0), np.zeros(0, bool))
    t = rng.uniform(times[0], times[-1], 500)
    np.testing.assert_allclose(
        DenseTrace(trace).value("e", t), np.polyval(c, t), rtol=1e-12, atol=1e-12
    )


def test_metrics_match_the_closed_form():
    m = compute_metrics(make_trace(), spec())
    tau_c = 0.5 * math.pi / OMEGA
    assert m["crossing_time_s"] == pytest.approx(tau_c, abs=1e-15)
    # overshoot: the first maximum after the crossing, tan(w tau) = -s/w
    tau_p = (math.pi - math.atan(SIGMA / OMEGA)) / OMEGA
    peak = float(e_exact(MOVE_START + tau_p))
    # the reconstruction of a 10 ms step: h^4/384 * |e''''| < 3e-9 rad
    assert m["max_overshoot_deg"] == pytest.approx(math.degrees(peak), abs=1e-6)
    ringing = last_exceedance(0.05 * MOVE, 12.0) - MOVE_START
    settling = last_exceedance(0.02 * MOVE, 12.0) - MOVE_START
    assert m["ringing_time_s"] == pytest.approx(ringing, abs=1e-7)
    assert m["settling_time_s"] == pytest.approx(settling, abs=1e-7)
    ise, _ = quad(
        lambda t: math.degrees(float(e_exact(t))) ** 2,
        MOVE_START,
        MOVE_START + 4.0,
        limit=400,
        epsabs=0,
        epsrel=1e-13,
    )
    assert m["ise_deg2s"] == pytest.approx(ise, rel=1e-8)
    # effort: full damping for 0.5 s + 0.25 s inside the 4 s window
    assert m["damping_effort_s"] == pytest.approx(0.75, abs=1e-12)
    assert m["damper_switches"] == 4
    assert m["peak_spring_torque_nm"] == pytest.approx(80.0 * A, rel=1e-12)


def test_none_when_still_ringing_at_the_end():
    m = compute_metrics(make_trace(t_end=4.0), spec())
    assert m["ringing_time_s"] is None
    assert m["settling_time_s"] is None
    assert m["crossing_time_s"] is not None


def test_none_when_there_is_no_crossing():
    m = compute_metrics(make_trace(crossings=False), spec())
    assert m["crossing_time_s"] is None
    assert m["max_overshoot_deg"] is None
    assert m["ringing_time_s"] is not None


def test_a_mirrored_move_gives_the_same_numbers():
    up = compute_metrics(make_trace(sign=1.0), spec(sign=1.0))
    down = compute_metrics(make_trace(sign=-1.0), spec(sign=-1.0))
    assert down.keys() == up.keys()
    for key, value in up.items():
        assert down[key] == pytest.approx(value, rel=1e-12, abs=1e-12), key


def test_the_windowed_metrics_ignore_what_comes_after_the_window():
    """ISE and effort span the 4 s after the move: a longer run changes neither."""
    short = compute_metrics(make_trace(t_end=12.0), spec())
    long = compute_metrics(make_trace(t_end=20.0), spec())
    assert long["ise_deg2s"] == pytest.approx(short["ise_deg2s"], rel=1e-9)
    assert long["damping_effort_s"] == short["damping_effort_s"]
