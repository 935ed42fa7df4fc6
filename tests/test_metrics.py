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

from seacd_drake.metrics.impact import contact_metrics
from seacd_drake.metrics.trace import (
    DenseTrace,
    MetricsSpec,
    compute_metrics,
    first_rising_crossing,
    resample,
    stick_intervals,
)
from seacd_drake.metrics.trace import last_exceedance as last_exceedance_of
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


# --- pinned by mutation testing (benchmarks/mutation.py) -------------------


def step_trace(times, columns=None, held=None, crossings=(), rising=()) -> Trace:
    """A trace of steps ``times[k] -> times[k+1]``: ``columns`` are functions of
    time sampled at both ends, ``held`` per-step values (start and end sample)."""
    times = np.asarray(times, dtype=float)
    t_s, kind, step = [times[0]], [INITIAL], [0]
    for k, (t0, t1) in enumerate(zip(times[:-1], times[1:], strict=True)):
        t_s += [t0, t1]
        kind += [STEP_START, STEP_END]
        step += [k, k]
    t_s, step = np.array(t_s), np.array(step)
    cols = {name: np.zeros_like(t_s) for name in ENERGY_COLUMNS + ("e", "edot", "command")}
    cols["damper_torque"] = np.zeros_like(t_s)
    for name, f in (columns or {}).items():
        cols[name] = np.asarray(f(t_s), dtype=float)
    for name, values in (held or {}).items():
        cols[name] = np.asarray(values, dtype=float)[step]
    return Trace(t_s, np.array(kind), cols, np.asarray(crossings, float), np.asarray(rising, bool))


ENERGY_COLUMNS = (
    "motor_work",
    "external_work",
    "damper_energy",
    "friction_energy",
    "arm_kinetic",
    "motor_kinetic",
    "spring",
)
BASE_KEYS = {
    "crossing_time_s",
    "max_overshoot_deg",
    "ringing_time_s",
    "settling_time_s",
    "ise_deg2s",
    "damping_effort_s",
    "damper_energy_j",
    "peak_spring_torque_nm",
    "peak_damper_torque_nm",
    "damper_switches",
    "energy_balance_error_j",
}


def test_energy_balance_is_supplied_minus_stored_between_the_ends():
    """Each energy column a different ramp: the balance error is the hand sum
    sum(sign_i * slope_i) * duration, the damper energy its last sample."""
    slopes = dict(zip(ENERGY_COLUMNS, (3.0, 0.5, 1.25, 0.125, 0.75, 0.25, 2.0), strict=True))
    offsets = dict(zip(ENERGY_COLUMNS, (0.3, 0.1, 0.7, 0.2, 0.4, 0.9, 0.6), strict=True))
    funcs = {n: (lambda t, n=n: offsets[n] + slopes[n] * t) for n in ENERGY_COLUMNS}
    funcs["damper_torque"] = lambda t: 5.0 - (t - 1.7) ** 2  # peak 5 at t = 1.7
    times = np.linspace(0.0, 3.0, 31)
    m = compute_metrics(step_trace(times, funcs), spec())
    s = slopes
    supplied = s["motor_work"] + s["external_work"] - s["damper_energy"] - s["friction_energy"]
    stored = s["arm_kinetic"] + s["motor_kinetic"] + s["spring"]
    assert m["energy_balance_error_j"] == pytest.approx((supplied - stored) * 3.0, rel=1e-12)
    assert m["damper_energy_j"] == pytest.approx(0.7 + 1.25 * 3.0, rel=1e-12)
    assert m["peak_damper_torque_nm"] == pytest.approx(5.0, rel=1e-12)
    assert set(m) == BASE_KEYS


def test_stick_time_mode_switches_and_stick_intervals_are_exact():
    """Stuck on [0.4, 1.0) and [1.7, 2.2) of a run whose move starts at 1.0:
    0.5 s of stick after the move, 3 changes from the move start on (the one
    at 1.0 itself counts, the one at 0.4 does not)."""
    times = np.round(np.arange(0.0, 3.05, 0.1), 12)
    mid = 0.5 * (times[:-1] + times[1:])
    stuck = ((mid > 0.4) & (mid < 1.0)) | ((mid > 1.7) & (mid < 2.2))
    trace = step_trace(times, held={"slipping": np.where(stuck, 0.0, 1.0)})
    m = compute_metrics(trace, spec())
    assert set(m) == BASE_KEYS | {"stick_time_s", "mode_switches"}
    assert m["stick_time_s"] == pytest.approx(0.5, abs=1e-12)
    assert m["mode_switches"] == 3
    got = stick_intervals(trace)
    assert len(got) == 2
    np.testing.assert_allclose(got, [(0.4, 1.0), (1.7, 2.2)], atol=1e-12)
    assert stick_intervals(step_trace(times)) == []  # no stick mode, no interval


def test_contact_metrics_are_those_of_the_move_start_and_spring_rate():
    """A contact from 1.5 s on: compute_metrics reports contact_metrics' own
    figures at the move start and spring rate (first contact 0.5 s after)."""
    times = np.linspace(0.0, 3.0, 31)
    cols = {
        "contact_torque": lambda t: np.where(t >= 1.5, 2.0 * (t - 1.5), 0.0),
        "compression_work": lambda t: 0.1 * t,
        "contact_net_work": lambda t: 0.05 * t,
        "penetration_rate": lambda t: np.full_like(t, 0.3),
        "e": lambda t: 0.01 * t,
    }
    mid = 0.5 * (times[:-1] + times[1:])
    trace = step_trace(times, cols, held={"in_contact": (mid > 1.5).astype(float)})
    m = compute_metrics(trace, spec())
    expected = contact_metrics(DenseTrace(trace), MOVE_START, 80.0)
    assert m["first_contact_s"] == pytest.approx(0.5, abs=1e-12)
    assert m["peak_joint_torque_nm"] == pytest.approx(80.0 * 0.03, rel=1e-12)
    for key, value in expected.items():
        assert m[key] == pytest.approx(value, rel=1e-12), key


def test_first_rising_crossing_from_the_move_start_on():
    trace = step_trace([0.0, 3.0], crossings=[0.5, 1.0, 2.0], rising=[True, True, False])
    assert first_rising_crossing(trace, 1.0, 1.0) == 1.0  # a crossing at t_from counts
    assert first_rising_crossing(trace, 1.0, -1.0) == 2.0  # falling, after t_from
    assert first_rising_crossing(trace, 2.5, 1.0) is None


def test_last_exceedance_edges():
    """A run that ends at t_from says nothing; a signal equal to the threshold
    does not exceed it; an exceedance ending in the last grid interval is
    located there (a ramp 1 - t: |s| > 0.25 until t = 0.75)."""
    ramp = step_trace([0.0, 0.3, 0.77], {"s": lambda t: 1.0 - t})
    dense = DenseTrace(ramp)

    def sig(t):
        return dense.value("s", t)

    assert last_exceedance_of(dense, sig, 0.25, 0.0, 0.1) == pytest.approx(0.75, abs=1e-12)
    assert last_exceedance_of(dense, sig, 0.5, 0.77, 0.1) is None  # |s| = 0.23 there
    flat = DenseTrace(step_trace([0.0, 1.0], {"s": lambda t: np.full_like(t, 0.5)}))
    assert last_exceedance_of(flat, lambda t: flat.value("s", t), 0.5, 0.0, 0.1) == 0.0


def test_dense_trace_edges():
    """Right-continuous at a step boundary, held before the first and after
    the last sample, linear where no rate is logged, a zero-length step and
    an END with no START dropped, an empty trace empty."""
    times = [0.0, 1.0, 2.0, 3.0]
    trace = step_trace(times, {"thl": lambda t: t * t}, held={"command": [1.0, 5.0, 2.0]})
    dense = DenseTrace(trace)
    assert dense.value("command", [1.0])[0] == 5.0
    # no "wl" column: thl is linear between samples, held outside them
    np.testing.assert_allclose(dense.value("thl", [0.5, 2.25, -1.0, 4.0]), [0.5, 5.25, 0.0, 9.0])
    # a zero-length step (an event at 1.0) and a stray END sample
    t_s = np.r_[trace.time, 3.0, 3.0, 3.0]
    kind = np.r_[trace.kind, STEP_START, STEP_END, STEP_END]
    cols = {k: np.r_[v, v[-1], v[-1], v[-1]] for k, v in trace.columns.items()}
    odd = DenseTrace(Trace(t_s, kind, cols, np.zeros(0), np.zeros(0, bool)))
    np.testing.assert_array_equal(odd.t0, [0.0, 1.0, 2.0])
    empty = DenseTrace(Trace(np.zeros(1), np.array([INITIAL]), {}, np.zeros(0), np.zeros(0, bool)))
    assert empty.t0.size == 0 and empty.t_end == 0.0


def test_dense_integrals_on_a_window_inside_one_step_and_outside_the_run():
    times = [0.0, 1.0, 2.0]
    trace = step_trace(times, {"e": lambda t: t**3, "edot": lambda t: 3 * t**2})
    dense = DenseTrace(trace)
    # a cubic is reconstructed exactly and 5-point Gauss integrates it exactly
    assert dense.integrate(lambda v: v, "e", 0.2, 0.6) == pytest.approx(
        (0.6**4 - 0.2**4) / 4, rel=1e-13
    )
    assert dense.integrate(lambda v: v, "e", 5.0, 6.0) == 0.0
    assert dense.held_integral(np.array([1.0, 3.0]), 0.5, 1.25) == pytest.approx(0.5 + 0.75)


def test_resample_spans_the_run_on_the_period():
    trace = step_trace([0.0, 0.5, 1.0], {"e": lambda t: t**3, "edot": lambda t: 3 * t**2}, held={})
    out = resample(trace, ["e"], 0.25)
    np.testing.assert_allclose(out["t"], [0.0, 0.25, 0.5, 0.75, 1.0])
    np.testing.assert_allclose(out["e"], out["t"] ** 3, rtol=1e-13)
    assert set(out) == {"t", "e"}


def test_a_move_under_one_radian_keeps_its_direction():
    """The sign is the move's: +0.5 rad looks for rising crossings like +120°."""
    small = MetricsSpec(MOVE_START, 0.5, LOW, HIGH, 80.0, 4.0, 1e-3)
    m = compute_metrics(make_trace(), small)
    assert m["crossing_time_s"] == pytest.approx(0.5 * math.pi / OMEGA, abs=1e-15)


def test_settling_is_measured_on_the_tracking_error_where_a_reference_is_logged():
    """With a reference the arm follows exactly, nothing is left to settle
    while e still rings; without one, settling falls back to e."""
    trace = make_trace()
    trace.columns["reference"] = trace.columns["thl"].copy()
    trace.columns["reference_rate"] = trace.columns["wl"].copy()
    m = compute_metrics(trace, spec())
    assert m["settling_time_s"] == 0.0
    assert m["ringing_time_s"] > 1.0
    del trace.columns["reference"], trace.columns["reference_rate"]
    no_ref = compute_metrics(trace, spec())
    settling = last_exceedance(0.02 * MOVE, 12.0) - MOVE_START
    assert no_ref["settling_time_s"] == pytest.approx(settling, abs=1e-7)


def test_effort_clips_the_command_to_its_range_and_counts_half_as_high():
    """Level = (clip(u) - low) / span: a command above the range is full
    damping, below it none, a zero span none; level 0.5 counts as high."""
    times = np.linspace(0.0, 3.0, 31)
    mid = 0.5 * (times[:-1] + times[1:])
    u = np.select([mid < 1.5, mid < 2.0, mid < 2.5], [5.0, 0.5, 1.5], default=-3.0)
    trace = step_trace(times, held={"command": u})
    unit = MetricsSpec(1.0, MOVE, 0.0, 1.0, 80.0, 2.0, 1e-3)
    m = compute_metrics(trace, unit)
    # within [1, 3]: 0.5 s at 5 -> 1, 0.5 s at 0.5, 0.5 s at 1.5 -> 1, 0.5 s at -3 -> 0
    assert m["damping_effort_s"] == pytest.approx(0.5 + 0.25 + 0.5, abs=1e-12)
    assert m["damper_switches"] == 1  # high from the start (0.5 is high) to 2.5 s
    flat = MetricsSpec(1.0, MOVE, 1.0, 1.0, 80.0, 2.0, 1e-3)
    assert compute_metrics(trace, flat)["damping_effort_s"] == 0.0


def test_peak_spring_torque_counts_a_peak_between_samples():
    """e = sin t logged every 0.25 s: the samples miss the peak 1 at pi/2 by
    2.5e-3; the Hermite reconstruction finds it (error < 1e-5)."""
    times = np.arange(0.0, 3.01, 0.25)
    trace = step_trace(times, {"e": np.sin, "edot": np.cos})
    assert np.max(np.abs(trace.columns["e"])) < 0.998
    m = compute_metrics(trace, spec())
    assert m["peak_spring_torque_nm"] == pytest.approx(80.0, abs=80.0 * 1e-5)


def test_overshoot_on_a_coarse_sample_grid_is_refined_to_the_peak():
    """A 50 ms search grid: the golden-section refinement still finds the
    closed-form peak to the reconstruction's accuracy (1e-6 deg, as above);
    the grid alone would miss it by up to 0.2 deg."""
    coarse = MetricsSpec(MOVE_START, MOVE, LOW, HIGH, 80.0, 4.0, 0.05)
    m = compute_metrics(make_trace(), coarse)
    tau_p = (math.pi - math.atan(SIGMA / OMEGA)) / OMEGA
    peak = math.degrees(float(e_exact(MOVE_START + tau_p)))
    assert m["max_overshoot_deg"] == pytest.approx(peak, abs=1e-6)


def test_overshoot_still_rising_at_the_end_is_the_value_at_the_end():
    """Cut mid-rise 0.2 s after the first crossing (the peak would come at
    0.75 s): the overshoot is the value at the end of the run."""
    t_c = MOVE_START + 0.5 * math.pi / OMEGA
    t_end = t_c + 0.2 + 1e-9
    times = np.r_[np.arange(MOVE_START, t_end, 0.01), t_end]
    trace = step_trace(times, {"e": e_exact, "edot": edot_exact}, crossings=[t_c], rising=[True])
    m = compute_metrics(trace, spec())
    assert m["crossing_time_s"] == pytest.approx(t_c - MOVE_START, abs=1e-15)
    assert m["max_overshoot_deg"] == pytest.approx(math.degrees(float(e_exact(t_end))), abs=1e-6)


def test_a_single_stuck_step_is_one_interval():
    trace = Trace(
        np.array([0.0, 0.2]),
        np.array([STEP_START, STEP_END]),
        {"slipping": np.zeros(2)},
        np.zeros(0),
        np.zeros(0, bool),
    )
    assert stick_intervals(trace) == [(0.0, 0.2)]
