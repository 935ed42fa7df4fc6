"""Property tests over random valid parameters (hypothesis).

Each property is a law the model must obey for *any* accepted input, so the
examples are drawn from the documented ranges (narrowed where a full range
would only make a run slow, e.g. decay rates that need minutes of
simulated time; every narrowing is said next to its strategy). At most 25
examples each, no deadline (a run takes ~0.1-3 s); short durations.

* the damper never adds energy: its energy counter never decreases, and at
  every consistent sample (a step's end) torque and relative velocity agree
  in sign;
* the energy balance closes within the integrator's own bound;
* mirror symmetry: a move of -X gives the mirrored response: every metric
  (taken on sign(move)*e) is equal, and e itself is mirrored;
* determinism: the same input gives the same trace, bit for bit;
* on the ideal scenario, the energy each strategy dissipates once settled
  lies between the passive SEA's and the locked joint's.
"""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, Phase, assume, given, settings
from hypothesis import strategies as st

from seacd_drake.controllers import STRATEGIES
from seacd_drake.scenarios import make_scenario
from seacd_drake.simulation.experiment import simulate
from seacd_drake.systems.recording import STEP_END

#: derandomized and without a database (the same examples in every run, so
#: CI is reproducible); no shrinking: a failing run prints its example as
#: drawn instead of spending minutes of simulations making it smaller
SETTINGS = settings(
    max_examples=25,
    deadline=None,
    derandomize=True,
    database=None,
    phases=(Phase.explicit, Phase.generate),
    suppress_health_check=[HealthCheck.too_slow],
)
FEW = settings(SETTINGS, max_examples=10)


def stop_speed(run) -> float:
    """|edot| below which a step-end sample may sit just past a stop that the
    witness isolated: Drake isolates to 0.01*accuracy s, and over that window
    edot changes by at most the largest relative acceleration, bounded by
    (peak damper torque + peak spring torque) / Jl (prescribed motor, at rest
    or at constant speed between knots)."""
    m = run.metrics
    accel = (m["peak_damper_torque_nm"] + m["peak_spring_torque_nm"]) / run.scenario.Jl
    return 0.01 * run.scenario.simulation.accuracy * accel


def balance_bound(run) -> float:
    """Worst-case energy balance error: each step's local error on each of
    the four energy counters is within the accuracy in counter units."""
    acc = run.scenario.simulation.accuracy
    return 4 * run.stats["integrator_steps"] * acc * run.built.plant.energy_unit


moves = st.one_of(st.floats(10.0, 180.0), st.floats(-180.0, -10.0))

# Ideal: decay rates b/Jl and natural frequencies kept where 3 s of
# simulation shows the ringing and RK5 stays the method (b/Jl < 5e3 /s).
ideal_params = st.fixed_dictionaries(
    {
        "Jl": st.floats(0.5, 20.0),
        "k": st.floats(5.0, 500.0),
        "b0": st.floats(0.0, 20.0),
        "b_high": st.one_of(st.just(0.0), st.floats(1e-3, 500.0)),
        "move_deg": moves,
        "hold_window": st.floats(0.02, 1.0),
    }
)
# MR: the whole yield-stress range of the fluid, thesis-like inertias.
mr_params = st.fixed_dictionaries(
    {
        "Jl": st.floats(0.2, 5.0),
        "k": st.floats(0.5, 20.0),
        "yield_stress_on": st.one_of(st.just(0.0), st.floats(1.0, 60e3)),
        "move_deg": moves,
        "hold_window": st.floats(0.02, 1.0),
    }
)
scenario_cases = st.one_of(
    st.tuples(st.just("ideal"), ideal_params),
    st.tuples(st.just("mr"), mr_params),
)
strategies = st.sampled_from(sorted(STRATEGIES))


#: the MPC at a 5 ms period (a valid setting; its default 1 ms costs five
#: times the time); it refuses a damper with no range (b_high = 0, field
#: strength 0) with a one-line ValueError, which such draws skip
MPC_FAST = ("mpc_period=0.005",)


def has_range(params) -> bool:
    return params.get("b_high", 1.0) > 0.0 and params.get("yield_stress_on", 1.0) > 0.0


#: wall-clock budget of one run, s: a runaway (a damper that adds energy)
#: then fails its test instead of hanging it; off (0) for determinism
WALL_LIMIT = 60.0


def run_case(kind, params, strategy, duration=3.0, extra=(), wall_limit=WALL_LIMIT):
    overrides = [f"{k}={v!r}" for k, v in params.items()]
    overrides += [f"duration={duration}", f"wall_time_limit={wall_limit}", *extra]
    if strategy == "mpc":
        assume(has_range(params))
        overrides += MPC_FAST
    run = simulate(make_scenario(kind, overrides=overrides), strategy)
    assert run.status == "ok", run.error
    return run


@SETTINGS
@given(case=scenario_cases, strategy=strategies)
def test_damper_never_adds_energy(case, strategy):
    kind, params = case
    run = run_case(kind, params, strategy)
    trace = run.trace
    energy = trace["damper_energy"]
    # The integral of tau_d * edot the integrator used: no step may lower it
    # by more than its local error bound (accuracy in counter units); a step
    # across a stop has stages just past edot = 0 (measured: -3.8e-15 J).
    step_bound = run.scenario.simulation.accuracy * run.built.plant.energy_unit
    assert np.all(np.diff(energy) >= -step_bound)
    ends = (trace.kind == STEP_END) & (np.abs(trace["edot"]) > stop_speed(run))
    power = trace["damper_torque"][ends] * trace["edot"][ends]
    assert np.all(power >= 0.0)


@SETTINGS
@given(case=scenario_cases, strategy=strategies)
def test_energy_balance_closes(case, strategy):
    kind, params = case
    run = run_case(kind, params, strategy, duration=2.0)
    assert abs(run.metrics["energy_balance_error_j"]) <= balance_bound(run)


@SETTINGS
@given(case=scenario_cases, strategy=strategies)
def test_mirrored_move_gives_the_mirrored_response(case, strategy):
    """The model is odd in the angle and every operation on a negated
    double is exact, so the mirror is exact: equal metrics, negated e."""
    kind, params = case
    up = run_case(kind, params, strategy)
    down = run_case(kind, {**params, "move_deg": -params["move_deg"]}, strategy)
    assert up.metrics == down.metrics
    np.testing.assert_array_equal(up.trace.time, down.trace.time)
    np.testing.assert_array_equal(up.trace["e"], -down.trace["e"])


@FEW
@given(case=scenario_cases, strategy=strategies)
def test_same_input_same_output_bit_for_bit(case, strategy):
    kind, params = case
    first = run_case(kind, params, strategy, duration=2.0, wall_limit=0)
    second = run_case(kind, params, strategy, duration=2.0, wall_limit=0)
    np.testing.assert_array_equal(first.trace.time, second.trace.time)
    assert first.trace.columns.keys() == second.trace.columns.keys()
    for name in first.trace.columns:
        np.testing.assert_array_equal(first.trace[name], second.trace[name], err_msg=name)
    np.testing.assert_array_equal(first.trace.crossing_times, second.trace.crossing_times)
    assert first.metrics == second.metrics


# Settled dissipation: b0 > 0 so every strategy settles (b0 = 0 leaves the
# passive SEA ringing for ever).
settling_params = st.fixed_dictionaries(
    {
        "Jl": st.floats(0.5, 20.0),
        "k": st.floats(5.0, 500.0),
        "b0": st.floats(0.5, 20.0),
        "b_high": st.one_of(st.just(0.0), st.floats(1e-3, 500.0)),
        "move_deg": moves,
        "hold_window": st.floats(0.02, 1.0),
    }
)


def settled_dissipation(run) -> float:
    """Energy the damper will have dissipated once the arm settles, J.

    After the move the motor holds still (no more work), so everything
    still stored at the end of the run is dissipated later: the settled
    value is the dissipated energy plus the stored energy at the end.
    """
    c = run.trace.columns
    return float(c["damper_energy"][-1] + c["arm_kinetic"][-1] + c["spring"][-1])


@FEW
@given(params=settling_params)
def test_every_strategy_dissipates_between_passive_and_locked(params):
    names = [n for n in STRATEGIES if n != "mpc" or has_range(params)]
    runs = {name: run_case("ideal", params, name, duration=2.5) for name in names}
    settled = {name: settled_dissipation(run) for name, run in runs.items()}
    slack = {name: balance_bound(run) for name, run in runs.items()}
    low, high = settled["passive"], settled["locked"]
    for name, energy in settled.items():
        tol = slack[name] + slack["passive"] + slack["locked"]
        assert low - tol <= energy <= high + tol, (name, low, energy, high)
