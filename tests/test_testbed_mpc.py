"""The test-bed MPC: prediction model against a Drake simulation of the same
linear case, the servo-lag model against the CaliperServo system, the QP
against a second solver, realizability of the plan and the command, and a
short run (completes, keeps a budget, reports its statistics)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, MatrixGain

from seacd_drake.controllers import StrategySetup, make_strategy
from seacd_drake.controllers.mpc import testbed as testbed_mpc
from seacd_drake.controllers.mpc.controller import MpcDamperController
from seacd_drake.controllers.mpc.qp import SolverSettings
from seacd_drake.controllers.mpc.servo_qp import LeverQp, LeverWeights
from seacd_drake.controllers.mpc.testbed_model import DEG, ServoLag
from seacd_drake.controllers.mpc.testbed_model import TestbedPrediction as Prediction
from seacd_drake.controllers.pid import DiscretePid
from seacd_drake.scenarios import make_scenario
from seacd_drake.simulation.experiment import simulate
from seacd_drake.systems.motion import MotionReference, PiecewiseLinearMotion, ramp_move
from seacd_drake.systems.plant import SeaPlant
from seacd_drake.systems.servo import CaliperServo, LeverForceMap

T = 0.005
#: a step of the commanded arm angle between two ticks, so every tick sees
#: one unambiguous reference
STEP_TIME = 0.0525


def _setup(scenario) -> StrategySetup:
    low, high = scenario.command_range()
    pid = getattr(scenario, "pid", None)
    return StrategySetup(
        damper=scenario.damper_law(),
        command_low=low,
        command_high=high,
        motion=scenario.move.motion(),
        move_start=scenario.move.move_start,
        params=scenario.control,
        scenario=scenario,
        sample_period=None if pid is None else pid.control_period,
    )


# ---- prediction model --------------------------------------------------------


def _linear_case_in_drake(scenario, normal_force: float, ticks: int) -> np.ndarray:
    """The model's linear case built from Drake systems: the thesis' PID
    (DiscretePid, on the exact arm angle) drives one motor-side body (shaft
    and gearmotor rigidly joined, back-EMF damping) through the spring to the
    arm, the caliper held at ``normal_force``. States [thl, wl, thm, wm] at
    the ticks, each before that tick's update."""
    gear = scenario.gearmotor.parameters()
    pid_cfg = scenario.pid
    builder = DiagramBuilder()
    plant = builder.AddSystem(
        SeaPlant(
            scenario.damper_law(),
            scenario.Jl,
            scenario.k,
            Jm=scenario.shaft_inertia + gear.inertia,
            bm=scenario.shaft_friction + gear.viscous + gear.back_emf_damping,
        )
    )
    pid = builder.AddSystem(DiscretePid(pid_cfg.kp, pid_cfg.ki, pid_cfg.kd, T))
    reference = builder.AddSystem(MotionReference(ramp_move(math.radians(120.0), STEP_TIME, 0.0)))
    arm_angle = builder.AddSystem(MatrixGain(np.array([[1.0, 0.0, 1.0, 0.0]])))
    bearing = builder.AddSystem(MatrixGain(np.array([[0.0, -scenario.arm_friction, 0.0, 0.0]])))
    drive = builder.AddSystem(MatrixGain(np.array([[gear.stall_torque / 100.0]])))
    force = builder.AddSystem(ConstantVectorSource([normal_force]))
    builder.Connect(plant.get_state_output_port(), arm_angle.get_input_port())
    builder.Connect(plant.get_state_output_port(), bearing.get_input_port())
    builder.Connect(bearing.get_output_port(), plant.get_external_torque_input_port())
    builder.Connect(arm_angle.get_output_port(), pid.get_measured_input_port())
    builder.Connect(reference.get_reference_output_port(), pid.get_reference_input_port())
    builder.Connect(pid.get_duty_output_port(), drive.get_input_port())
    builder.Connect(drive.get_output_port(), plant.get_motor_torque_input_port())
    builder.Connect(force.get_output_port(), plant.get_damper_command_input_port())
    simulator = Simulator(builder.Build())
    root = simulator.get_mutable_context()
    root.SetAccuracy(1e-10)
    plant.set_initial_state(plant.GetMyMutableContextFromRoot(root))
    simulator.Initialize()
    out = []
    for k in range(ticks + 1):
        simulator.AdvanceTo(k * T)
        e, wl, thm, wm = (
            plant.GetMyContextFromRoot(simulator.get_context())
            .get_continuous_state_vector()
            .CopyToVector()[:4]
        )
        out.append([thm + e, wl, thm, wm])
    return np.array(out)


@pytest.mark.parametrize("lever", [0.0, 1.0])
def test_prediction_matches_a_drake_simulation_of_the_linear_case(lever):
    """Open caliper (the PID saturates, then both bodies swing on the spring)
    and fully clamped (one body): the exact-ZOH hybrid model against Drake's
    integration of the same systems, tick by tick over 0.5 s. Bearing
    frictions set non-zero so that every term is exercised."""
    scenario = make_scenario("testbed", None, ["arm_friction=0.003", "shaft_friction=0.002"])
    ticks = 100
    truth = _linear_case_in_drake(scenario, lever * scenario.caliper.Fn_max, ticks)
    model = Prediction(scenario, T)
    refs = np.where(np.arange(ticks) * T > STEP_TIME, math.radians(120.0), 0.0)
    x0 = np.zeros(6)  # at rest; PID memory as DiscretePid starts: I = 0, E_prev = E_0 = 0
    roll = model.rollout(x0, np.full(ticks, lever), refs)
    assert roll.duty_fixed.any() and not roll.duty_fixed.all()  # saturated, then not
    if lever == 1.0:
        assert (roll.modes == 0).all()  # stuck throughout
    else:
        assert (roll.modes != 0).sum() > ticks - 15  # slipping once the move starts
    # agreement to a few parts per million of each signal's range (a wrong
    # inertia, rate or sign is a percent-level error)
    scale = np.max(np.abs(truth), axis=0)
    assert np.max(np.abs(roll.x[:, :4] - truth) / scale) < 1e-5
    # the PID memory the model carries is the PID's own
    arm = truth[:, 0]
    errors = DEG * (refs - arm[:-1])
    np.testing.assert_allclose(roll.x[1:, 5], errors, atol=1e-4)
    np.testing.assert_allclose(roll.x[1:, 4], np.cumsum(errors) * T, atol=1e-6)


@pytest.mark.parametrize("kick_margin", [False, True])
def test_compiled_rollout_is_the_step_by_step_model_exactly(kick_margin):
    """The compiled rollout (the controller's hot path) against the readable
    Python step repeated, over the test bed's range of states, levers (open,
    light, heavy, mixed), references and given or computed first duties:
    the same states, modes, duties, holding torques and force fractions to
    the last bit (same formulas, same order of operations)."""
    model = Prediction(make_scenario("testbed"), T, kick_margin=kick_margin)
    rng = np.random.default_rng(11)
    modes_seen = set()
    for i, (x0, _, _, _, duty, plan) in enumerate(_situations(60, seed=3)):
        levers = [plan, np.zeros(40), np.ones(40), rng.uniform(0, 0.3, 40)][i % 4]
        refs = np.full(40, rng.uniform(-0.5, 2.5))
        first = duty if i % 3 else None
        fast = model.rollout(x0, levers, refs, first)
        slow = model.rollout_by_steps(x0, levers, refs, first)
        for name in ("x", "modes", "duty_fixed", "duty", "hold", "force"):
            np.testing.assert_array_equal(getattr(fast, name), getattr(slow, name), err_msg=name)
        modes_seen.update(fast.modes.tolist())
        modes_seen.update({"saturated"} if fast.duty_fixed[1:].any() else set())
    assert modes_seen >= {-1, 0, 1, "saturated"}  # every branch exercised


# ---- servo lag ---------------------------------------------------------------


def _servo_levers(scenario, phase: int, command_tick: int, ticks: int) -> np.ndarray:
    """CaliperServo on the 5 ms clock (frame phase ``phase``): the lever
    level at the middle of each period after a full-lever command written at
    tick ``command_tick``."""
    cfg = scenario.servo
    full = math.radians(cfg.lever_full_deg)
    servo = CaliperServo(
        cfg.rate,
        LeverForceMap(full, 400.0, cfg.lever_exponent),
        frame_period=cfg.servo_frame_period,
        dead_time=cfg.servo_dead_time,
        clock_period=T,
        frame_phase=phase,
    )
    builder = DiagramBuilder()
    builder.AddSystem(servo)
    # written by the controller's update at that tick: the servo sees it from
    # its next frame on (simultaneous updates read the state before them)
    when = command_tick * T + 1e-4
    command = builder.AddSystem(
        MotionReference(PiecewiseLinearMotion(times=(when, when), angles=(0.0, full)))
    )
    builder.Connect(command.get_reference_output_port(), servo.get_lever_command_input_port())
    simulator = Simulator(builder.Build())
    root = simulator.get_mutable_context()
    root.SetAccuracy(1e-9)
    servo.set_initial_state(servo.GetMyMutableContextFromRoot(root), 0.0)
    simulator.Initialize()
    context = servo.GetMyContextFromRoot(simulator.get_context())
    out = []
    for k in range(ticks):
        simulator.AdvanceTo((command_tick + k + 0.5) * T)
        out.append(servo.get_lever_angle_output_port().Eval(context)[0] / full)
    return np.array(out)


@pytest.mark.parametrize("dead_time", [0.0, 0.02])
def test_servo_lag_model_matches_the_servo_on_average_over_frame_phases(dead_time):
    """The prediction holds ``lam[i]`` over period ``i``; the servo slews
    continuously and takes a command only at its PWM frame, whose phase the
    PC does not know. Over the four phases, the mean lever at mid-period is
    the model's exactly on the ramp; every phase is within half a frame of
    it, and the rate (60 degrees in 0.2 s) is the servo's."""
    scenario = make_scenario("testbed", None, [f"servo_dead_time={dead_time}"])
    lag = ServoLag.of_scenario(scenario, T)
    ticks = 60
    assert lag.step == pytest.approx(T / 0.2)
    frame_ticks = 4
    assert lag.delay_ticks == round(dead_time / 0.02) * frame_ticks + 3
    runs = np.array([_servo_levers(scenario, p, 10, ticks) for p in range(frame_ticks)])
    # the model from the command tick: the pipeline holds the old command
    model = lag.follow(
        0.0, np.concatenate([np.zeros(lag.delay_ticks), np.ones(ticks - lag.delay_ticks)])
    )
    mean = runs.mean(axis=0)
    ramp = (model > 2 * frame_ticks * lag.step) & (model < 1 - 2 * frame_ticks * lag.step)
    assert ramp.sum() > 20
    np.testing.assert_allclose(mean[ramp], model[ramp], atol=1e-7)
    assert np.max(np.abs(mean - model)) <= 0.5 * lag.step + 1e-9  # the ends of the ramp
    half_frame = 0.5 * frame_ticks * lag.step
    assert np.max(np.abs(runs - model)) <= half_frame + 1e-7


# ---- the QP ------------------------------------------------------------------


def _qp(scenario, kick_margin: bool = False, **settings) -> LeverQp:
    model = Prediction(scenario, T, kick_margin=kick_margin)
    return LeverQp(
        model,
        ServoLag.of_scenario(scenario, T),
        40,
        LeverWeights(error=1.0, tracking=0.0, damping=2000.0),
        SolverSettings(**settings),
    )


def _situations(count: int, seed: int = 5):
    """States of the test bed's range around the move: arm and motor within
    130 degrees, speeds to 10 rad/s, PID memory, lever and pipeline."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        thl = rng.uniform(-0.2, 2.2)
        x0 = np.array(
            [
                thl,
                rng.uniform(-8, 8),
                thl + rng.uniform(-1.0, 1.0),
                rng.uniform(-10, 10),
                rng.uniform(-50, 50),
                rng.uniform(-120, 120),
            ]
        )
        lever = rng.uniform(0, 1)
        queue = np.clip(lever + rng.uniform(-0.1, 0.1, 3), 0, 1)
        refs = np.full(41, math.radians(120.0))
        plan = rng.uniform(0, 1, 40)
        duty = float(rng.uniform(-100, 100))
        yield x0, lever, queue, refs, duty, plan


def test_qp_matches_clarabel_through_qpsolvers():
    """The linearized QP solved by OSQP (the controller's solver, tight
    tolerance) and by Clarabel (an interior-point solver) through qpsolvers,
    in the situations the plan is made for: the joint moving, the lever
    light. (Where the prediction is stuck throughout with a heavy lever the
    QP is nearly a linear program on which OSQP needs far more iterations;
    the controller then keeps a nearly feasible iterate or its previous
    plan, judged on the hybrid rollout: test_plan_and_command_are_realizable.)"""
    scenario = make_scenario("testbed")
    osqp_qp = _qp(scenario, tolerance=1e-9, max_iter=200000)
    clarabel_qp = _qp(scenario, backend="clarabel")
    rng = np.random.default_rng(2)
    for _ in range(8):
        thl = rng.uniform(0.0, 1.5)
        x0 = np.array(
            [
                thl,
                rng.uniform(0, 6),
                thl + rng.uniform(-0.6, 0.6),
                rng.uniform(0, 6),
                rng.uniform(0, 60),
                rng.uniform(-60, 60),
            ]
        )
        lever = rng.uniform(0.0, 0.3)
        queue = np.clip(lever + rng.uniform(-0.05, 0.05, 3), 0, 1)
        refs = np.full(41, math.radians(120.0))
        plan, duty = rng.uniform(0, 0.5, 40), float(rng.uniform(-100, 100))
        (H, q, A, lo, up), lam = osqp_qp.linearized(x0, lever, queue, refs, duty, plan)
        ok_a, za, _, status = osqp_qp.solve_qp(H, q, A, lo, up, lam)
        ok_b, zb, _, _ = clarabel_qp.solve_qp(H, q, A, lo, up, lam)
        assert ok_a and status == "solved" and ok_b
        np.testing.assert_allclose(za, zb, atol=1e-5)
        assert 0.5 * za @ H @ za + q @ za == pytest.approx(0.5 * zb @ H @ zb + q @ zb, abs=1e-7)
        assert np.sum((za > 1e-4) & (za < 1 - 1e-4)) > 10  # not a solution on the box


def _reference_solve(H, q, A, lo, up) -> np.ndarray:
    """Clarabel (interior point) at tolerances 1e-10: the tight reference."""
    import qpsolvers

    has_l, has_u = lo > -1e29, up < 1e29
    eq = has_l & has_u & (lo == up)
    G = sp.csc_matrix(np.vstack([A[has_u & ~eq], -A[has_l & ~eq]]))
    h = np.concatenate([up[has_u & ~eq], -lo[has_l & ~eq]])
    z = qpsolvers.solve_qp(
        sp.csc_matrix(H),
        q,
        G,
        h,
        sp.csc_matrix(A[eq]),
        up[eq],
        solver="clarabel",
        tol_gap_abs=1e-10,
        tol_gap_rel=1e-10,
        tol_feas=1e-10,
        max_iter=500,
    )
    assert z is not None
    return z


def test_daqp_matches_a_tight_clarabel_on_qps_recorded_from_a_run(monkeypatch):
    """The controller's QPs, recorded from a test-bed run through the move
    (every QP of the crossing, the clamps and the release), solved by the
    default DAQP workspace (warm-started from QP to QP, as in the run) and
    by Clarabel at tolerances 1e-10: the same plan to 1e-5 of full lever
    (6e-4 degrees of servo travel), the same objective, DAQP's plan
    feasible."""
    recorded = []
    solve_qp = LeverQp.solve_qp

    def record(self, H, q, A, lo, up, warm):
        out = solve_qp(self, H, q, A, lo, up, warm)
        recorded.append((H.copy(), q.copy(), A.copy(), lo.copy(), up.copy(), out))
        return out

    monkeypatch.setattr(LeverQp, "solve_qp", record)
    run = simulate(make_scenario("testbed", None, ["duration=1.6"]), "mpc")
    assert run.status == "ok" and run.summary()["mpc_fallbacks"] == 0
    assert len(recorded) > 150
    moving = 0
    for H, q, A, lo, up, (ok, z, _, status) in recorded[::3]:
        assert ok and status == "solved", status
        ref = _reference_solve(H, q, A, lo, up)
        np.testing.assert_allclose(z, ref, atol=1e-5, rtol=0)
        # DAQP meets its active rows to its primal tolerance (1e-6): with the
        # normalized multipliers of order 10 that moves the objective by up
        # to ~1e-6 of its size (seen: 6e-7 on 5), the plan by far less
        objective, best = 0.5 * z @ H @ z + q @ z, 0.5 * ref @ H @ ref + q @ ref
        assert objective == pytest.approx(best, abs=1e-6 * (1.0 + abs(best)))
        r = A @ z
        assert np.all(r >= lo - 1e-6) and np.all(r <= up + 1e-6)
        moving += bool(np.any((z > 1e-3) & (z < 1 - 1e-3)))
    assert moving > 10  # plans off the box, not only "release throughout"


def test_linearized_qp_is_the_rollouts_cost_where_the_model_is_affine():
    """With the lever map linear (``lever_exponent = 1``) and a plan whose
    mode sequence a small change keeps (and levels off the clip at 0 and 1),
    the hybrid model is affine in the levers, so the QP's objective is the
    rollout's cost exactly: for every step ``z - lam``,
    ``scale * (f(z) - f(lam) - reg |z - lam|^2)`` equals
    ``cost(z) - cost(lam)`` for one scale. The sensitivities, the Hessian
    and the gradient of the compiled linearization are all in it; the
    cost kernel is checked against its formula."""
    scenario = make_scenario("testbed", None, ["lever_exponent=1"])
    qp = _qp(scenario, kick_margin=True, backend="daqp-direct")
    # the cost's formula, without the terminal cost (a Lyapunov solution)
    plain = LeverQp(
        qp.model,
        qp.servo,
        40,
        LeverWeights(error=1.0, tracking=0.5, damping=2000.0, terminal=False),
    )
    rng = np.random.default_rng(4)
    checked = 0
    for x0, lever, queue, refs, duty, _ in _situations(40, seed=9):
        plan = rng.uniform(0.3, 0.7, 40)
        (H, q, A, lo, up), lam = qp.linearized(x0, lever, queue, refs, duty, plan)
        roll = qp.model.rollout(x0, lam, refs[:-1], duty)
        inside = np.all((lam > 1e-3) & (lam < 1 - 1e-3))  # the steps below: no clipping
        x = roll.x
        direct = T * DEG**2 * (
            np.sum((x[1:, 0] - x[1:, 2]) ** 2) + 0.5 * np.sum((x[1:, 0] - refs[1:]) ** 2)
        ) + T * 2000.0 * np.sum(lam)
        assert plain.cost(roll, lam, refs) == pytest.approx(direct, rel=1e-12)
        ratios = []
        for _ in range(3 if inside else 0):
            step = rng.uniform(-1e-4, 1e-4, 40)
            step[: qp.servo.delay_ticks] = 0.0
            z = lam + step
            moved = qp.model.rollout(x0, z, refs[:-1], duty)
            if not (
                np.array_equal(moved.modes, roll.modes)
                and np.array_equal(moved.duty_fixed, roll.duty_fixed)
            ):
                break
            model_change = (
                0.5 * z @ H @ z + q @ z - 0.5 * lam @ H @ lam - q @ lam - 1e-7 * step @ step
            )
            ratios.append((qp.cost(moved, z, refs) - qp.cost(roll, lam, refs)) / model_change)
        else:
            if not ratios:
                continue
            assert ratios[0] > 0
            np.testing.assert_allclose(ratios, ratios[0], rtol=1e-6)
            checked += 1
    assert checked > 10


@pytest.mark.parametrize("kick_margin", [False, True])
def test_plan_and_command_are_realizable(kick_margin):
    """Whatever the state: the plan keeps the servo's pipeline, its rate limit
    and the lever range, and the planned cost is never above the starting
    plan's (the hybrid rollout is the judge)."""
    scenario = make_scenario("testbed")
    qp = _qp(scenario, kick_margin, tolerance=1e-3, max_iter=400)
    d, step = qp.servo.delay_ticks, qp.servo.step
    for x0, lever, queue, refs, duty, plan in _situations(25, seed=8):
        solution = qp.solve(x0, lever, queue, refs, duty, plan)
        lam = solution.levels
        assert np.all((lam >= 0.0) & (lam <= 1.0))
        moves = np.diff(np.concatenate([[lever], lam]))
        assert np.all(np.abs(moves) <= step + 1e-12)
        start = qp.feasible_plan(lever, queue, plan)
        np.testing.assert_array_equal(lam[:d], start[:d])  # already in the pipeline
        start_cost = qp.cost(qp.model.rollout(x0, start, refs[:-1], duty), start, refs)
        assert solution.objective <= start_cost + 1e-9


# ---- the strategy ------------------------------------------------------------


def test_mpc_name_dispatches_on_the_scenario():
    assert isinstance(
        make_strategy("mpc", _setup(make_scenario("testbed"))), testbed_mpc.TestbedMpcController
    )
    assert isinstance(make_strategy("mpc", _setup(make_scenario("ideal"))), MpcDamperController)


@pytest.mark.parametrize(
    "assignment, field",
    [
        ("mpc_period=0.001", "mpc_period"),
        ("terminal_cost=locked", "terminal_cost"),
    ],
)
def test_bad_testbed_mpc_fields_are_refused_in_one_line(assignment, field):
    scenario = make_scenario("testbed", None, [assignment])
    with pytest.raises(ValueError, match=field) as info:
        make_strategy("mpc", _setup(scenario))
    assert "\n" not in str(info.value)


def test_short_testbed_run_keeps_the_budget_and_reports_statistics():
    """Two seconds (the move at 1 s) with an effort budget of 10 ms of full
    lever: the run completes, the budget is kept (and used: the MPC damps
    more without one), the command is a lever angle within the servo's
    range, and the solve statistics are there."""
    budget = 0.01
    scenario = make_scenario("testbed", None, ["duration=2.0", f"effort_budget={budget}"])
    run = simulate(scenario, "mpc")
    assert run.status == "ok", run.error
    summary = run.summary()
    assert budget * 0.9 <= summary["damping_effort_s"] <= budget + 1e-12
    command = run.trace.samples["command"]
    low, high = scenario.command_range()
    assert np.all((command >= low) & (command <= high))
    assert summary["mpc_solving_updates"] > 0
    for key in ("mpc_solve_us_median", "mpc_solve_us_p99", "mpc_iterations_median"):
        assert math.isfinite(summary[key]) and summary[key] > 0
    assert isinstance(summary["mpc_fallbacks"], int)
    assert summary["mpc_updates"] == round(2.0 / T)  # one per tick before the end


def test_model_constants_come_from_the_scenario_or_the_mpc_fields():
    """The prediction reads the scenario (a recalibration is a new model);
    model_Jl / model_k give the MPC its own nominal joint."""
    scenario = make_scenario("testbed", None, ["Jl=0.09", "k=0.9"])
    model = make_strategy("mpc", _setup(scenario)).qp.model
    assert (model.Jl, model.k) == (0.09, 0.9)
    nominal = make_scenario("testbed", None, ["Jl=0.09", "k=0.9", "model_Jl=0.07", "model_k=0.8"])
    model = make_strategy("mpc", _setup(nominal)).qp.model
    assert (model.Jl, model.k) == (0.07, 0.8)


def test_servo_model_is_the_scenarios_or_the_data_sheets():
    """``servo_model = actual`` plans with the scenario's own (slower,
    delayed) servo; ``datasheet`` with 60° in 0.2 s and no dead time, what
    a controller designed from the data sheet assumes."""
    slow = ["servo_travel_time=0.3", "servo_dead_time=0.04"]
    actual = make_strategy("mpc", _setup(make_scenario("testbed", None, slow))).qp.servo
    sheet = make_strategy(
        "mpc", _setup(make_scenario("testbed", None, [*slow, "servo_model=datasheet"]))
    ).qp.servo
    assert actual.step == pytest.approx(T / 0.3)
    assert actual.delay_ticks == 2 * 4 + 3  # two whole frames of dead time + the frame wait
    assert sheet.step == pytest.approx(T / 0.2)
    assert sheet.delay_ticks == 3
    assert sheet == ServoLag.of_scenario(make_scenario("testbed"), T)


def test_every_failed_solve_falls_back_to_the_sampled_bang_bang_and_is_counted():
    """All QPs failing (qp_fault): the lever commands are exactly the test
    bed's bang-bang (the same sampled law on the same readings)."""
    sets = ["duration=2.5"]
    failing = simulate(
        make_scenario("testbed", None, [*sets, "qp_fault=fail", "qp_failure_rate=1.0"]), "mpc"
    )
    bang_bang = simulate(make_scenario("testbed", None, sets), "bang-bang")
    assert failing.status == bang_bang.status == "ok"
    summary = failing.summary()
    assert summary["mpc_fallbacks"] == summary["mpc_updates"] == round(2.5 / T)
    np.testing.assert_array_equal(
        failing.trace.samples["command"], bang_bang.trace.samples["command"]
    )
    assert np.max(bang_bang.trace.samples["command"]) > 0.0  # it did clamp
