"""The MPC's daqp-direct backend (warm-started DAQP, compiled steps, KKT
certificate, OSQP fallback) against independent solvers: a tight Clarabel
solve of the QPs recorded from closed-loop runs, dense linear algebra for
the compiled prediction and vertex, and the osqp backend in the loop."""

from __future__ import annotations

import math

import clarabel
import numpy as np
import pytest
import scipy.sparse as sp

from seacd_drake.controllers.mpc import kernels as mpc_kernels
from seacd_drake.controllers.mpc.model import DamperRange, prescribed_prediction
from seacd_drake.controllers.mpc.qp import DamperTorqueQp, QpWeights, SolverSettings
from seacd_drake.scenarios import make_scenario
from seacd_drake.simulation.experiment import simulate
from seacd_drake.studies.qp_recording import record_mpc_run, split_rows
from seacd_drake.systems.dampers import MrDamper, ViscousDamper

JL, K, B0, BH, DT, N = 5.0, 80.0, 2.0, 50.0, 1e-3, 40
RANGE = DamperRange.from_law(ViscousDamper(B0, BH), B0, B0 + BH)
MODEL = prescribed_prediction(JL, K, RANGE, DT)
#: first-move agreement with the tight reference, N·m (measured on these
#: runs: at most 4e-8 N·m)
FIRST_MOVE_TOL = 1e-6


def _clarabel(H, q, A, l, u):
    """Clarabel at gap and feasibility tolerances 1e-13: the reference."""
    rows = split_rows(A, l, u)
    M = sp.csc_matrix(np.vstack([rows.A_eq, rows.G]))
    b = np.concatenate([rows.b_eq, rows.h])
    cones = [clarabel.ZeroConeT(rows.b_eq.size), clarabel.NonnegativeConeT(rows.h.size)]
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = 1e-13
    settings.tol_ktratio = 1e-10
    solution = clarabel.DefaultSolver(sp.csc_matrix(np.triu(H)), q, M, b, cones, settings).solve()
    assert str(solution.status) == "Solved"
    return np.array(solution.x)


@pytest.fixture(
    scope="module", params=[("ideal", "duration=1.5"), ("mr", "duration=2")], ids=["ideal", "mr"]
)
def recording(request):
    kind, duration = request.param
    return record_mpc_run(make_scenario(kind, overrides=[duration, "qp_solver=daqp-direct"]))


def test_first_moves_match_a_tight_clarabel_solve_of_the_recorded_qps(recording):
    """Every QP the run posed, solved again by Clarabel: the first torque
    (the applied one) within FIRST_MOVE_TOL, the objective within 1e-9 of
    its scale; each answer was DAQP's or a certified closed-form vertex."""
    H, A = recording.qp.dense_problem
    kinds = set()
    assert len(recording.qps) >= 100
    for qp in recording.qps:
        assert qp.ok
        kinds.add(qp.status)
        ref = _clarabel(H, qp.q, A, qp.l, qp.u)
        assert abs(qp.x[0] - ref[0]) * qp.unit <= FIRST_MOVE_TOL

        def objective(x, qp=qp):
            return 0.5 * x @ H @ x + qp.q @ x

        assert objective(qp.x) == pytest.approx(
            objective(ref), abs=1e-9 * max(1.0, abs(objective(ref)))
        )
    assert "solved (daqp)" in kinds and kinds <= {
        "solved (daqp)",
        "solved (v = 0)",
        "solved (full level)",
    }


def test_the_certificate_rejects_a_perturbed_answer(recording):
    """certify() accepts DAQP's answer and rejects it moved off its bound,
    with a multiplier of the wrong sign, or infeasible."""
    H, A = (np.array(m) for m in recording.qp.dense_problem)  # writable: daqp.solve
    At = np.ascontiguousarray(A.T)
    solved = next(r for r in recording.qps if r.status == "solved (daqp)")
    import daqp

    x, _, flag, info = daqp.solve(
        H, solved.q, A[N:], solved.u, solved.l, np.zeros(solved.u.size, dtype=np.int32)
    )
    lam = info["lam"]
    assert flag == 1
    obj = mpc_kernels.certify(x, lam, solved.q, solved.l, solved.u, A, H, At, 1e-7, 1e-7)
    assert obj == pytest.approx(0.5 * x @ H @ x + solved.q @ x, rel=1e-12)
    active = np.flatnonzero(np.abs(lam) > 1e-6)
    assert active.size
    moved = x.copy()
    moved[0] += 1e-5
    wrong = lam.copy()
    wrong[active[0]] *= -1.0
    for xx, ll in ((moved, lam), (x, wrong), (x * 0.0 + 1e3, lam)):
        assert math.isnan(
            mpc_kernels.certify(xx, ll, solved.q, solved.l, solved.u, A, H, At, 1e-7, 1e-7)
        )


def _qp(backend="daqp-direct", sign_iterations=3):
    return DamperTorqueQp(
        MODEL,
        RANGE,
        N,
        QpWeights(error=1.0, damping=50.0, terminal_level=1.0),
        K * math.radians(120.0),
        SolverSettings(backend=backend, sign_iterations=sign_iterations),
    )


def test_compiled_prediction_and_full_level_vertex_match_dense_linear_algebra():
    qp = _qp()
    rng = np.random.default_rng(2)
    x0 = np.array([-1.2, 7.0])
    w = rng.uniform(-3, 3, (N, MODEL.num_inputs))
    plan = rng.uniform(-40, 40, N)
    out, signs = np.zeros(3 * N), np.zeros(N)
    count, r, unit, bound_scale, damping_cost = mpc_kernels.prepare(
        x0, w.ravel(), plan, qp._k_P0t, qp._k_Pwt, qp._k_Gdt, qp._k_params, out, signs
    )
    P, Pw, Gd = qp._prediction, qp._prediction_w, qp._Gd
    want = P @ x0 + Pw @ w.ravel()
    want[N : 2 * N] += Gd @ plan
    want[2 * N :] /= r
    np.testing.assert_allclose(out, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())
    assert count == np.count_nonzero(signs) and unit == pytest.approx(r * qp.vs)
    # a piece with every sign set, its vertex against a dense solve
    signs[:] = np.where(np.arange(N) % 3 == 0, -1.0, 1.0)
    l, u, q = np.zeros(2 * N), np.zeros(2 * N), np.zeros(N)
    mpc_kernels.piece(
        signs,
        out[N : 2 * N],
        out,
        r,
        unit,
        bound_scale,
        damping_cost,
        qp._k_params,
        l,
        u,
        q,
        np.zeros(2 * N),
    )
    H, A = qp.dense_problem
    x, lam = np.empty(N), np.empty(2 * N)
    assert mpc_kernels.full_level(signs, l, u, q, A, H, x, lam)
    b = np.where(signs > 0, u[N:], l[N:])
    np.testing.assert_allclose(x, np.linalg.solve(A[N:], b), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(
        A[N:].T @ lam[N:], -(H @ x + q), rtol=1e-9, atol=1e-10 * np.abs(q).max()
    )
    assert not lam[:N].any()


class _UnsolvedDaqp:
    """A daqp.Model stand-in that always stops at its iteration limit."""

    def __init__(self, model):
        self.model = model

    def update(self, **data):
        return self.model.update(**data)

    def solve(self):
        x, fval, _, info = self.model.solve()
        return x, fval, -4, info


def test_an_unsolved_daqp_piece_is_solved_by_osqp():
    """DAQP stopping unsolved (iteration limit) hands the piece to OSQP,
    whose answer is used and named; it is the optimum the reference finds
    (OSQP's 1e-4 tolerance in scaled units)."""
    qp, ref = _qp(sign_iterations=1), _qp(backend="clarabel", sign_iterations=1)
    qp._daqp = _UnsolvedDaqp(qp._daqp)
    w = np.zeros((N, MODEL.num_inputs))
    fallbacks = 0
    rng = np.random.default_rng(3)
    for _ in range(20):
        x0 = np.array([rng.uniform(-2.1, 2.1), rng.uniform(-25.0, 25.0)])
        a, b = qp.solve(x0, w), ref.solve(x0, w)
        assert a.ok and b.ok
        if "osqp: daqp exit -4" in a.status:
            fallbacks += 1
            assert a.objective == pytest.approx(b.objective, abs=1e-3 * max(1, abs(b.objective)))
    assert fallbacks >= 1


def test_warm_and_cold_starts_reach_the_same_optimum():
    """Receding horizon on the model itself: the warm-started model and a
    cold start of every QP give the same torques (unique optimum)."""
    warm, cold = _qp(), _qp()
    x = np.array([-2.0, 5.0])
    plan = dual = None
    w = np.zeros((N, MODEL.num_inputs))
    for _ in range(120):
        a = warm.solve(x, w, plan, dual)
        b = cold.solve(x, w, plan, dual, warm_start=False)
        assert a.ok and b.ok
        unit = max(RANGE.extra_limit(np.max(np.abs(a.edot))), 1.0)
        np.testing.assert_allclose(a.torque, b.torque, rtol=0, atol=1e-7 * unit)
        plan, dual = warm.shift(a)
        x = MODEL.A @ x + MODEL.B * a.torque[0]


def test_yield_damper_qp_matches_clarabel():
    """The MR damper's QP (no-reversal rows) through the compiled path."""
    mr = DamperRange.from_law(MrDamper(), 0.0, 10e3)
    model = prescribed_prediction(1.0, 2.0, mr, 5e-3)
    weights = QpWeights(error=1.0, terminal_level=0.0)
    a, b = (
        DamperTorqueQp(
            model,
            mr,
            N,
            weights,
            2.0 * math.radians(120.0),
            SolverSettings(backend=s, sign_iterations=1),
        )
        for s in ("daqp-direct", "clarabel")
    )
    w = np.zeros((N, model.num_inputs))
    rng = np.random.default_rng(8)
    for _ in range(12):
        x0 = np.array([rng.uniform(-2.1, 2.1), rng.uniform(-3.0, 3.0)])
        sa, sb = a.solve(x0, w), b.solve(x0, w)
        assert sa.ok and sb.ok
        np.testing.assert_array_equal(sa.signs, sb.signs)
        assert sa.objective == pytest.approx(sb.objective, abs=1e-6 * max(1, abs(sb.objective)))


def test_closed_loop_daqp_and_osqp_backends_agree_and_repeat_bit_for_bit():
    """The ideal move with both backends: the same commands to 1e-6 of the
    command range (osqp's own answers are certified to 1e-7 or are OSQP's
    at 1e-4); and a second daqp run repeats the first exactly."""
    sets = ["duration=1.4", "metrics_window=0.3", "b_high=50"]
    daqp = simulate(make_scenario("ideal", overrides=[*sets, "qp_solver=daqp-direct"]), "mpc")
    again = simulate(make_scenario("ideal", overrides=[*sets, "qp_solver=daqp-direct"]), "mpc")
    osqp = simulate(make_scenario("ideal", overrides=[*sets, "qp_solver=osqp"]), "mpc")
    for run in (daqp, again, osqp):
        assert run.status == "ok", run.error
    assert daqp.stats["mpc_fallbacks"] == 0
    assert np.array_equal(daqp.trace["command"], again.trace["command"])
    np.testing.assert_allclose(daqp.trace["command"], osqp.trace["command"], rtol=0, atol=1e-6 * BH)
