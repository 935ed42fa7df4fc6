"""The ideal scenario against its exact solution (independent truth).

Between events the prescribed-motion SEA is an affine linear ODE, solved
exactly by ``expm`` in :mod:`seacd_drake.analysis.closed_form`, with every switch
(ramp knots, zero crossings with the same hysteresis rule, hold windows)
located by ``brentq`` on that exact flow. The Drake runs below use the
scenario defaults (RK5, accuracy 1e-6, 20 s).

Tolerances, from the integrator's accuracy ``acc`` (Drake's error control
bounds each step's estimated local error by ``acc`` in the max norm of the
state, absolute units: rad, rad/s, J):

* states: ``10 * acc``. The exact flow does not expand errors in the
  energy norm, so the global error is at most the sum of the local errors;
  Runge-Kutta 5 propagates its 5th-order solution while it controls the
  4th-order estimate, so each true local error is orders of magnitude
  below ``acc``, and ten local tolerances bound the sum (measured: 1.3e-6
  rad/s over the 20 s of the lightly damped passive run, < 1e-7 with the
  damper on).
* a zero-crossing time: the witness isolation window (``0.01*acc`` s)
  plus the state error over the crossing speed, ``10 * acc / |edot|``; the
  first crossing (``|edot|`` of several rad/s) must be better than 1e-6 s.
* ISE: ``|d∫e²| <= 2 * acc * ∫|e| dt`` (plus the reconstruction error,
  the Hermite interpolation bound ``h^4/384 * max|e''''|``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from seacd_drake.analysis.closed_form import solve_scenario
from seacd_drake.scenarios import make_scenario
from seacd_drake.simulation.experiment import simulate
from seacd_drake.systems.recording import STEP_END

STRATEGIES = ("passive", "locked", "bang-bang", "trajectory-aware")


class Case:
    """One Drake run and the exact solution of the same scenario."""

    def __init__(self, strategy: str, overrides=()):
        self.scenario = make_scenario("ideal", overrides=list(overrides))
        self.strategy = strategy
        self.run = simulate(self.scenario, strategy)
        assert self.run.status == "ok", self.run.error
        self.exact = solve_scenario(self.scenario, strategy)
        self.trace = self.run.trace
        self.acc = self.scenario.simulation.accuracy
        self.threshold = math.radians(self.scenario.control.crossing_hysteresis_deg)
        self.move_start = self.scenario.move.move_start
        # Until then the re-arm rule of the run and of the exact solution agree.
        self.valid_until = self.exact.ambiguous_rearm_time(
            self.threshold, self.scenario.simulation.max_step, t_from=self.move_start
        )

    def state_tolerance(self) -> float:
        return 10 * self.acc

    def step_sizes(self) -> np.ndarray:
        ends = self.trace.kind == STEP_END
        return np.diff(self.trace.time[ends])


_CASES: dict[str, Case] = {}


def get_case(strategy: str) -> Case:
    """Each strategy is simulated and solved once for the whole module."""
    if strategy not in _CASES:
        _CASES[strategy] = Case(strategy)
    return _CASES[strategy]


@pytest.fixture(params=STRATEGIES)
def case(request) -> Case:
    return get_case(request.param)


def test_first_crossing_time_better_than_a_microsecond(case):
    exact = case.exact.first_rising_crossing(case.move_start)
    assert exact is not None
    drake = case.trace.crossing_times[case.trace.crossing_rising]
    drake = drake[drake >= case.move_start][0]
    assert abs(drake - exact) < 1e-6
    assert case.run.metrics["crossing_time_s"] == pytest.approx(exact - case.move_start, abs=1e-6)


def test_every_crossing_matches_exact(case):
    exact = np.array([t for t, _ in case.exact.crossings if t < case.valid_until])
    rising = np.array([r for t, r in case.exact.crossings if t < case.valid_until])
    drake = case.trace.crossing_times
    drake_rising = case.trace.crossing_rising[drake < case.valid_until]
    drake = drake[drake < case.valid_until]
    assert drake.size == exact.size and exact.size >= 1
    np.testing.assert_array_equal(drake_rising, rising)
    speed = np.abs(case.exact.edot(exact))
    tolerance = 0.01 * case.acc + case.state_tolerance() / speed
    assert np.all(np.abs(drake - exact) <= tolerance), np.abs(drake - exact) / tolerance


def test_states_match_exact_at_every_sample(case):
    t = case.trace.time
    keep = t < case.valid_until
    x = case.exact.state(t[keep])
    tol = case.state_tolerance()
    assert np.max(np.abs(case.trace["e"][keep] - x[:, 0])) < tol
    assert np.max(np.abs(case.trace["wl"][keep] - x[:, 1])) < tol


def test_damper_windows_open_at_the_exact_crossings():
    """Bang-bang: the command goes high at the located crossing itself and
    falls back exactly ``hold_window`` later; both agree with the exact
    solution's windows."""
    c = get_case("bang-bang")
    tr = c.trace
    command = tr["command"]
    high = command > c.scenario.damper.b0 + 0.5 * c.scenario.damper.b_high
    rises = tr.time[1:][high[1:] & ~high[:-1]]
    falls = tr.time[1:][~high[1:] & high[:-1]]
    first = tr.crossing_times[tr.crossing_rising & (tr.crossing_times >= c.move_start)][0]
    assert rises[0] == first  # the same event instant, not merely close
    exact = [(a, b) for a, b in c.exact.high_intervals if b < c.valid_until]
    assert len(exact) >= 3
    for (a, b), rise, fall in zip(exact, rises, falls, strict=False):
        assert abs(rise - a) < 1e-5
        # a step lands on the window's end (WitnessStepLimiter): exact
        assert fall == rise + c.scenario.control.hold_window
        assert abs(fall - b) < 1e-5


def _exact_overshoot(case: Case) -> float:
    from scipy.optimize import minimize_scalar

    t_c = case.exact.first_rising_crossing(case.move_start)
    grid = np.arange(t_c, case.exact.segments[-1].t1, 1e-3)
    e = case.exact.e(grid)
    j = int(np.argmax(e))
    res = minimize_scalar(
        lambda t: -case.exact.e([t])[0],
        bounds=(grid[max(j - 1, 0)], grid[min(j + 1, grid.size - 1)]),
        method="bounded",
        options={"xatol": 1e-12},
    )
    return max(-res.fun, float(e[j]))


def _hermite_bound(case: Case) -> float:
    """``h^4/384 * max|e''''|`` over the run: the reconstruction error bound."""
    Jl, k = case.scenario.Jl, case.scenario.k
    b_max = case.scenario.damper.b0 + case.scenario.damper.b_high
    A = np.array([[0.0, 1.0], [-k / Jl, -b_max / Jl]])
    x_max = np.max(np.abs(np.c_[case.trace["e"], case.trace["edot"]]))
    deriv4 = np.linalg.norm(np.linalg.matrix_power(A, 4), np.inf) * x_max
    return case.step_sizes().max() ** 4 / 384 * deriv4


def test_max_overshoot_matches_exact(case):
    exact = math.degrees(_exact_overshoot(case))
    # the metric maximizes the reconstructed e: state error + interpolation error
    tol = math.degrees(case.state_tolerance() + _hermite_bound(case))
    assert case.run.metrics["max_overshoot_deg"] == pytest.approx(exact, abs=tol)


def test_ise_matches_exact_integral(case):
    t0 = case.move_start
    t1 = t0 + case.scenario.simulation.metrics_window
    assert t1 < case.valid_until
    exact = math.degrees(1.0) ** 2 * case.exact.ise(t0, t1)
    abs_e = case.exact.integrate(lambda t, e, wl, wm, b: abs(e), t0, t1)
    tol = math.degrees(1.0) ** 2 * 2 * (case.state_tolerance() + _hermite_bound(case)) * abs_e
    assert case.run.metrics["ise_deg2s"] == pytest.approx(exact, abs=tol)


#: the window the README and the thesis' tables state: ISE and damping effort
#: over the 4 s after the move starts (a literal, so that a changed default
#: metrics_window is caught, not followed)
STATED_WINDOW_S = 4.0


def test_ise_and_effort_span_the_stated_four_seconds(case):
    t0 = case.move_start
    t1 = t0 + STATED_WINDOW_S
    exact = math.degrees(1.0) ** 2 * case.exact.ise(t0, t1)
    abs_e = case.exact.integrate(lambda t, e, wl, wm, b: abs(e), t0, t1)
    tol = math.degrees(1.0) ** 2 * 2 * (case.state_tolerance() + _hermite_bound(case)) * abs_e
    assert case.run.metrics["ise_deg2s"] == pytest.approx(exact, abs=tol)
    # time at full damping inside the window, from the exact solution's segments
    full = case.scenario.damper.b0 + case.scenario.damper.b_high
    high = sum(
        max(0.0, min(seg.t1, t1) - max(seg.t0, t0)) for seg in case.exact.segments if seg.b == full
    )
    assert case.run.metrics["damping_effort_s"] == pytest.approx(high, abs=1e-5)


def test_energy_balance_closes(case):
    """Motor work = arm kinetic + spring + dissipated, to 1e-6 relative."""
    tr = case.trace
    work = tr["motor_work"]
    stored = tr["arm_kinetic"] + tr["spring"]
    balance = work - stored - tr["damper_energy"]
    scale = np.max(np.abs(work))
    assert scale > 100.0  # the 120 deg move does hundreds of joules of work
    assert np.max(np.abs(balance)) < 1e-6 * scale
    assert abs(case.run.metrics["energy_balance_error_j"]) < 1e-6 * scale


def test_energies_match_exact(case):
    """Motor work and dissipation against the exact integrals (at the end of
    the run, or at the last sample the exact solution still describes)."""
    i = np.flatnonzero(case.trace.time < case.valid_until)[-1]
    t = case.trace.time[i]
    work = case.exact.motor_work(0.0, t)
    dissipated = case.exact.dissipated(0.0, t)
    assert case.trace["motor_work"][i] == pytest.approx(work, rel=1e-6)
    assert case.trace["damper_energy"][i] == pytest.approx(dissipated, rel=1e-6)
    if i == case.trace.time.size - 1:
        assert case.run.metrics["damper_energy_j"] == pytest.approx(dissipated, rel=1e-6)


def test_damper_never_adds_energy(case):
    tr = case.trace
    power = tr["damper_torque"] * tr["edot"]
    assert np.all(power >= 0.0)
    # The counter integrates a power >= 0; RK5 weights include a negative
    # one, so a step where the power is ~0 may move it by round-off only.
    steps = np.diff(tr["damper_energy"])
    assert np.all(steps >= -8 * np.finfo(float).eps * tr["damper_energy"][-1])
