"""MPC damper controller: prediction model, QP against independent solvers,
realizability, warm start, fallback and the effort budget."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import cont2discrete

from seacd_drake.controllers import StrategySetup, make_strategy
from seacd_drake.controllers.mpc.model import (
    DamperRange,
    prescribed_prediction,
    zero_order_hold,
)
from seacd_drake.controllers.mpc.qp import DamperTorqueQp, QpWeights, SolverSettings
from seacd_drake.scenarios import IdealScenario, field_index, make_scenario
from seacd_drake.scenarios.base import Scenario
from seacd_drake.simulation.experiment import simulate
from seacd_drake.systems.dampers import MrDamper, ViscousDamper

JL, K, B0, BH, DT, N = 5.0, 80.0, 2.0, 50.0, 1e-3, 40
LAW = ViscousDamper(B0, BH)
RANGE = DamperRange.from_law(LAW, B0, B0 + BH)
MODEL = prescribed_prediction(JL, K, RANGE, DT)
TORQUE_SCALE = K * math.radians(120.0)


def _qp(backend="osqp", sign_iterations=1, **settings):
    return DamperTorqueQp(
        MODEL,
        RANGE,
        N,
        QpWeights(error=1.0, damping=50.0, terminal_level=1.0),
        TORQUE_SCALE,
        SolverSettings(backend=backend, sign_iterations=sign_iterations, **settings),
    )


def _states(count=12, seed=3):
    """Arm-motor states of the ideal run's range: |e| to 120 deg, |wl| to 25 rad/s."""
    rng = np.random.default_rng(seed)
    return [np.array([rng.uniform(-2.1, 2.1), rng.uniform(-25.0, 25.0)]) for _ in range(count)]


# ---- prediction model -------------------------------------------------------


def test_zero_order_hold_matches_scipy():
    Ac = np.array([[0.0, 1.0], [-K / JL, -B0 / JL]])
    Bc = np.array([[0.0, -1.0], [-1.0 / JL, B0 / JL]])
    A, B = zero_order_hold(Ac, Bc, DT)
    Ad, Bd, *_ = cont2discrete((Ac, Bc, np.eye(2), np.zeros((2, 2))), DT, method="zoh")
    np.testing.assert_allclose(A, Ad, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(B, Bd, rtol=1e-12, atol=1e-15)


def test_cost_to_go_is_the_sum_of_the_passive_response():
    """x' P x (Lyapunov solver) against the series sum of dt*q*e^2 along the
    passive response, summed by doubling (Smith): 2^19 periods = 524 s, when
    e^(-b0/(2 Jl) t) is ~1e-46 of the start."""
    q = 3.0
    P = MODEL.cost_to_go(q)
    S = DT * q * np.outer(MODEL.error_row, MODEL.error_row)
    Ak = MODEL.A.copy()
    for _ in range(19):
        S = S + Ak.T @ S @ Ak
        Ak = Ak @ Ak
    np.testing.assert_allclose(P, S, rtol=1e-9)


def test_cost_to_go_is_none_without_damping():
    undamped = prescribed_prediction(
        JL, K, DamperRange.from_law(ViscousDamper(0.0, 1.0), 0.0, 1.0), DT
    )
    assert undamped.cost_to_go(1.0) is None


def test_damper_range_rejects_a_law_not_affine_in_its_command():
    class Quadratic(ViscousDamper):
        def viscous_coefficient(self, command):
            return self.clip_command(command) ** 2

    with pytest.raises(ValueError, match="not affine"):
        DamperRange.from_law(Quadratic(1.0, 9.0), 1.0, 10.0)


def test_damper_range_of_the_mr_law_is_its_yield_term():
    law = MrDamper()
    mr = DamperRange.from_law(law, 0.0, 10e3)
    assert mr.extra_yield == pytest.approx(law.c_yield * 10e3, rel=1e-12)
    assert mr.extra_viscous == 0.0
    assert mr.command(0.25) == pytest.approx(2.5e3)


# ---- the QP against independent solvers --------------------------------------


@pytest.mark.parametrize("second", ["clarabel", "daqp"])
def test_qp_matches_a_second_solver(second):
    """OSQP (direct, tight tolerance) and an interior-point / active-set solver
    through qpsolvers reach the same optimum of the same QP. The objective is
    compared (the cost is nearly flat along some torque directions, so
    torques agree to the solvers' tolerance only where they matter: the
    first, applied one)."""
    osqp = _qp(tolerance=1e-8, max_iter=200_000)
    other = _qp(backend=second)
    w = np.zeros((N, MODEL.num_inputs))
    for x0 in _states():
        a = osqp.solve(x0, w)
        b = other.solve(x0, w)
        assert a.ok and b.ok
        np.testing.assert_array_equal(a.signs, b.signs)
        scale = max(abs(b.objective), 1.0)
        assert a.objective == pytest.approx(b.objective, abs=1e-6 * scale)
        unit = max(RANGE.extra_limit(np.max(np.abs(a.edot))), 1.0)
        assert a.torque[0] == pytest.approx(b.torque[0], abs=2e-3 * unit)


def test_every_solution_is_realizable():
    """0 <= s v <= dC s ebar on every period, ebar of the solution itself."""
    qp = _qp(sign_iterations=3)
    w = np.zeros((N, MODEL.num_inputs))
    for x0 in _states(20, seed=11):
        sol = qp.solve(x0, w)
        assert sol.ok
        sv = sol.signs * sol.torque
        tol = 1e-3 * max(RANGE.extra_limit(np.max(np.abs(sol.edot))), 1.0)
        assert np.all(sv >= -tol)
        assert np.all(sv <= RANGE.extra_viscous * sol.signs * sol.edot + tol)
        assert np.all(sol.torque[sol.signs == 0] == 0.0) or np.all(
            np.abs(sol.torque[sol.signs == 0]) <= tol
        )


def test_warm_start_reduces_iterations():
    """Receding horizon on the model itself: shifting the last solution in
    takes fewer OSQP iterations than starting every solve from zero."""

    def run(warm: bool) -> int:
        qp = _qp(sign_iterations=1)
        x = np.array([-2.0, 5.0])
        plan, dual, total = None, None, 0
        w = np.zeros((N, MODEL.num_inputs))
        for _ in range(150):
            sol = qp.solve(x, w, plan, dual, warm_start=warm)
            assert sol.ok
            total += sol.iterations
            plan, dual = qp.shift(sol)
            x = MODEL.A @ x + MODEL.B * sol.torque[0]
        return total

    warm, cold = run(True), run(False)
    assert warm < 0.7 * cold, (warm, cold)


def _receding_against(qp, other, model, x, steps):
    """Receding horizon on ``model`` itself with ``qp`` (warm-started, the
    first torque applied); each QP is also solved by ``other`` with the same
    plan (so the same sign pattern). Yields the pairs both solved."""
    plan, dual = None, None
    w = np.zeros((qp.N, model.num_inputs))
    for _ in range(steps):
        sol = qp.solve(x, w, plan, dual)
        ref = other.solve(x, w, plan)
        if sol.ok and ref.ok:
            yield sol, ref
            plan, dual = qp.shift(sol)
            x = model.A @ x + model.B * sol.torque[0]
        else:  # (OSQP on the yield damper's QP, see the mr scenario)
            plan, dual = None, None
            x = model.A @ x


def _check_active_set_answers(qp, other, model, damper, starts, steps):
    """Every QP the active-set guess answers has the optimum ``other`` finds
    (objective, first torque); returns how often each active set answered."""
    kinds = {}
    for x0 in starts:
        for sol, ref in _receding_against(qp, other, model, np.array(x0), steps):
            np.testing.assert_array_equal(sol.signs, ref.signs)
            if not sol.active_set_solves:  # OSQP at its default tolerance
                continue
            kind = sol.status.split(": ")[-1].rstrip(")")
            kinds[kind] = kinds.get(kind, 0) + 1
            scale = max(abs(ref.objective), 1.0)
            assert sol.objective == pytest.approx(ref.objective, abs=1e-6 * scale), kind
            unit = max(damper.extra_limit(np.max(np.abs(sol.edot))), 1.0)
            assert sol.torque[0] == pytest.approx(ref.torque[0], abs=1e-4 * unit), kind
    return kinds


def test_active_set_answers_are_the_optimum_a_second_solver_finds():
    """The QPs the active-set guess answers along receding horizons (no
    extra torque, full level, the previous period's set) have the optimum
    Clarabel finds for the same QP; and it is what answers, mostly."""
    starts = [(-2.0, 5.0), (1.5, -20.0), (2.0, 0.0)]
    kinds = _check_active_set_answers(_qp(), _qp(backend="clarabel"), MODEL, RANGE, starts, 150)
    assert {"none", "full", "previous"} <= set(kinds)
    assert sum(kinds.values()) >= 0.9 * 150 * len(starts)


def test_active_set_answers_of_the_yield_damper_qp():
    """The same with the yield damper's no-reversal rows (its QP with the
    osqp backend: the guess, often repaired, answers some, OSQP the rest)."""
    qp = DamperTorqueQp(
        MR_MODEL,
        MR_RANGE,
        N,
        QpWeights(error=1.0, terminal_level=0.0),
        2.0 * math.radians(120.0),
        SolverSettings(sign_iterations=1),
    )
    other = DamperTorqueQp(
        MR_MODEL,
        MR_RANGE,
        N,
        QpWeights(error=1.0, terminal_level=0.0),
        2.0 * math.radians(120.0),
        SolverSettings(backend="clarabel", sign_iterations=1),
    )
    kinds = _check_active_set_answers(
        qp, other, MR_MODEL, MR_RANGE, [(-2.0, 3.0), (1.5, -3.0)], 100
    )
    assert sum(kinds.values()) >= 10 and kinds.get("repaired", 0) > 0


# ---- the controller in the loop -----------------------------------------------


def _short(overrides=()):
    """The ideal move, 0.4 s of it, effort window 0.3 s."""
    return make_scenario("ideal", overrides=["duration=1.4", "metrics_window=0.3", *overrides])


def test_scenario_fields_are_unique_and_validated():
    index = field_index(IdealScenario)
    for name in ("horizon", "mpc_period", "effort_budget", "preview", "qp_solver"):
        assert name in index
    with pytest.raises(ValueError, match="qp_solver"):
        make_scenario("ideal", overrides=["qp_solver=nonsense"])
    with pytest.raises(ValueError, match="horizon"):
        make_scenario("ideal", overrides=["horizon=0"])


def test_closed_loop_commands_are_realizable_and_dissipative():
    run = simulate(_short(["b_high=50"]), "mpc")
    assert run.status == "ok", run.error
    command = run.trace["command"]
    assert np.all(command >= B0) and np.all(command <= B0 + BH)
    # the damper only dissipates: tau_d * edot >= 0 at every sample
    power = run.trace["damper_torque"] * run.trace["edot"]
    assert np.min(power) >= -1e-9 * np.max(np.abs(power))
    stats = run.summary()
    for key in (
        "mpc_solve_us_median",
        "mpc_solve_us_p99",
        "mpc_iterations_median",
        "mpc_fallbacks",
    ):
        assert key in stats
    assert stats["mpc_fallbacks"] == 0
    assert stats["mpc_updates"] == 1400


def test_effort_budget_is_kept():
    """At b_high = 10 the MPC wants full damping for most of the window; with
    a budget of a sixth of it, it spends exactly the budget and no more."""
    budget = 0.05
    run = simulate(_short([f"effort_budget={budget}", "b_high=10"]), "mpc")
    assert run.status == "ok", run.error
    effort = run.metrics["damping_effort_s"]
    assert effort <= budget + 1e-9  # kept, to the metric's float sums
    assert effort > budget - 1e-3  # and binding


def test_solver_failure_falls_back_to_bang_bang_and_is_counted():
    """A wall-clock limit of 1 ns makes every OSQP solve stop unsolved: each
    period then applies the sampled control-1 law, and is counted (every
    period asks OSQP: the osqp backend, its active-set shortcut off)."""
    scenario = _short(
        ["solve_time_limit=1e-9", "b_high=50", "qp_active_set=false", "qp_solver=osqp"]
    )
    run = simulate(scenario, "mpc")
    assert run.status == "ok", run.error
    stats = run.stats
    # every period that had something to damp tried to solve and failed:
    # those whose horizon reaches into the move (1 ms periods, N = 40)
    periods = np.arange(stats["mpc_updates"]) * 1e-3
    expected = int(np.sum(periods + N * 1e-3 > 1.0 + 1e-9))
    assert stats["mpc_fallbacks"] == expected
    t, command = run.trace.time, run.trace["command"]
    after = t > 1.0 + scenario.control.arm_delay + 0.05
    first_crossing = run.trace.crossing_times[0]
    # control 1: high from the first crossing for hold_window, low before it
    before = (t > 1.001) & (t < first_crossing - 0.002)
    assert np.all(command[before] == B0)
    inside = (t > first_crossing + 0.002) & (t < 1.4) & after
    assert np.all(command[inside] == B0 + BH)


def _mpc_of(scenario):
    low, high = scenario.command_range()
    setup = StrategySetup(
        scenario.damper_law(),
        low,
        high,
        scenario.move.motion(),
        scenario.move.move_start,
        scenario.control,
        scenario,
    )
    return make_strategy("mpc", setup)


def test_the_prediction_model_can_be_the_nominal_joint_not_the_plant():
    """``model_Jl``/``model_k`` fix the MPC's model while the plant varies
    (a robustness study samples the plant): the model is the closed-form
    discretization of the named joint, not of the plant; naming the plant's
    own values changes nothing, bit for bit."""
    heavy = ["b_high=50", "Jl=6", "k=70"]
    nominal = _mpc_of(_short([*heavy, "model_Jl=5", "model_k=80"]))
    damper = DamperRange.from_law(ViscousDamper(B0, BH), B0, B0 + BH)
    want = prescribed_prediction(5.0, 80.0, damper, 1e-3)
    plant = prescribed_prediction(6.0, 70.0, damper, 1e-3)
    assert np.allclose(nominal._model.A, want.A, rtol=1e-12, atol=0)
    assert not np.allclose(nominal._model.A, plant.A, rtol=1e-6, atol=0)
    assert np.allclose(_mpc_of(_short(heavy))._model.A, plant.A, rtol=1e-12, atol=0)

    perfect = simulate(_short(heavy), "mpc")
    named = simulate(_short([*heavy, "model_Jl=6", "model_k=70"]), "mpc")
    mismatched = simulate(_short([*heavy, "model_Jl=5", "model_k=80"]), "mpc")
    assert np.array_equal(perfect.trace["command"], named.trace["command"])
    assert not np.array_equal(perfect.trace["command"], mismatched.trace["command"])


def test_mpc_needs_its_scenario_fields():
    scenario = make_scenario("ideal")
    low, high = scenario.command_range()

    class Bare(Scenario):  # a scenario without an mpc part (the base's None)
        kind = "ideal"

    setup = StrategySetup(
        scenario.damper_law(),
        low,
        high,
        scenario.move.motion(),
        scenario.move.move_start,
        scenario.control,
        Bare(),
    )
    with pytest.raises(ValueError, match="no mpc fields"):
        make_strategy("mpc", setup)


# ---- a yield-stress damper (MR) ----------------------------------------------

MR_RANGE = DamperRange.from_law(MrDamper(), 0.0, 10e3)
MR_MODEL = prescribed_prediction(1.0, 2.0, MR_RANGE, 5e-3)


def _mr_qp(backend):
    return DamperTorqueQp(
        MR_MODEL,
        MR_RANGE,
        N,
        QpWeights(error=1.0, terminal_level=0.0),
        2.0 * math.radians(120.0),
        SolverSettings(backend=backend, sign_iterations=1),
    )


def test_mr_qp_direct_daqp_matches_clarabel_and_never_pushes_the_motion():
    """The yield damper's QP (box on the yield torque, no-reversal rows):
    DAQP called directly and Clarabel through qpsolvers agree, and wherever
    the solution brakes, its own predicted relative velocity keeps the sign
    it brakes against (friction never drives the motion)."""
    daqp, clarabel = _mr_qp("daqp-direct"), _mr_qp("clarabel")
    w = np.zeros((N, MR_MODEL.num_inputs))
    rng = np.random.default_rng(5)
    for _ in range(10):
        x0 = np.array([rng.uniform(-2.1, 2.1), rng.uniform(-3.0, 3.0)])
        a, b = daqp.solve(x0, w), clarabel.solve(x0, w)
        assert a.ok and b.ok
        assert a.objective == pytest.approx(b.objective, abs=1e-6 * max(abs(b.objective), 1))
        assert np.all(a.signs * a.torque >= -1e-9 * MR_RANGE.extra_yield)
        assert np.all(a.signs * a.torque <= MR_RANGE.extra_yield * (1 + 1e-9))
        braking = a.signs * a.torque > 1e-6 * MR_RANGE.extra_yield
        assert np.all(a.signs[braking] * a.edot[braking] >= -1e-9)


def test_a_missing_qpsolvers_backend_names_each_accepted_backend_once():
    import qpsolvers

    missing = "proxqp-not-a-solver"
    with pytest.raises(ValueError, match="is not installed: accepted ") as info:
        SolverSettings(backend=missing).qpsolvers_name()
    message = str(info.value)
    assert message.startswith(f"qp_solver = {missing!r}")
    accepted = message.split("accepted ")[1].split(", ")
    assert accepted[:2] == ["daqp-direct", "osqp"] and len(accepted) == len(set(accepted))
    expected = {"qpsolvers-osqp" if n == "osqp" else n for n in qpsolvers.available_solvers}
    assert set(accepted[2:]) == expected


def test_mpc_run_on_auto_takes_rk3_and_matches_a_tight_reference():
    """Every 1 ms MPC period ends a step, so ``integrator: auto`` takes RK3
    (three evaluations a step, not RK5's seven). Against RK5 at accuracy
    1e-11 over the move and its ringing (2 s), the run's error, crossing
    and metrics stay within its own 1e-6 accuracy target."""
    from tight_reference import check_against_tight_reference

    check_against_tight_reference(
        "mpc",
        duration=2.0,
        period=1e-3,
        metrics=("ise_deg2s", "damping_effort_s", "max_overshoot_deg"),
    )
