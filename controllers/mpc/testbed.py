"""`TestbedMpcController`: a delay-aware MPC of the caliper on the test bed.

Every controller period (the bench's 5 ms clock, a periodic *unrestricted*
update like every strategy here) it does what the bench's PC could do with
what the PC had: the two quantized encoder readings, the commanded arm
angle (the move plan) and its own past lever commands:

1. **Observer.** A steady-state Kalman filter on the two-body model of
   :mod:`~seacd_drake.controllers.mpc.testbed_model`: predict with the hybrid
   model (the PID's duty, which the PC computes itself and so knows
   exactly, and the friction of the estimated lever), correct with both
   readings. Why a model-based filter rather than differentiating the
   encoders: one arm line (0.25°) in 5 ms is 0.9 rad/s, the size of the
   relative speeds that decide when to clamp, so a difference quotient is
   mostly quantization; the model knows the motor's drive (the duty) and
   the spring, so the filter can weigh the readings by what they can be.
   Its measurement noise is the encoders' quantization (a line²/12) plus,
   on the motor encoder, the free play (the encoder reads the gearbox
   output, the model the spring shaft); its process noise, unmodelled
   torques on both bodies (slack impacts, saturation, friction mode).
   The PID's memory is not estimated: it is replicated from the readings.
2. **Servo.** The lever is not measured; it is the servo model run on
   the commands sent (rate limit, dead time plus the mean wait for a PWM
   frame, whose phase the PC does not know: :class:`ServoLag`).
3. **Plan.** :class:`~seacd_drake.controllers.mpc.servo_qp.LeverQp` plans the
   lever over the horizon with the servo's lag, so the caliper is commanded
   ahead of time; the command sent now is the planned level the servo
   will start to follow ``delay_ticks`` from now. The plant still enforces
   the physics (servo, lever map, Coulomb stick/slip).
4. **Fallback.** If no QP of the period solves, the thesis' control 1 on
   the measured error (a zero crossing of ``arm - motor`` reading clamps
   for ``hold_window``) gives the command of that period; it is counted
   (``mpc_fallbacks``).

With ``testbed_damper = mr`` the same controller plans the MR damper's
yield stress instead (:class:`~seacd_drake.controllers.mpc.servo_qp.CoilQp`):
step 2 is the coil driver's lag run on the commands sent
(:class:`~seacd_drake.controllers.mpc.testbed_model.CoilLag`), the command
sent is the plan's first (the driver reads it at this tick), and the output
is the yield stress (Pa, ``level * yield_stress_on``). ``servo_aware =
false`` plans as if the yield stress followed at the tick; ``servo_model``
does not apply.

An optional ``effort_budget`` is kept as on the ideal scenario: the applied
level is clipped to what is left (see ``controllers/mpc/controller.py``).

Inputs ``arm_reading`` and ``motor_reading`` (rad, quantized); output
``damper_command`` (the lever angle, rad; or the yield stress, Pa).
"""

from __future__ import annotations

import dataclasses as dc
import math
import time
from typing import Any

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem, State
from scipy.linalg import solve_discrete_are

from seacd_drake.controllers.mpc.controller import EffortWindow, FallbackLaw
from seacd_drake.controllers.mpc.qp import SolverSettings
from seacd_drake.controllers.mpc.servo_qp import CoilQp, LeverQp, LeverWeights
from seacd_drake.controllers.mpc.statistics import SolveStatistics
from seacd_drake.controllers.mpc.testbed_model import DEG, CoilLag, ServoLag, TestbedPrediction
from seacd_drake.controllers.pid import DiscretePid
from seacd_drake.controllers.sampled_switching import advance_sampled_window
from seacd_drake.controllers.strategy_setup import StrategySetup
from seacd_drake.scenarios.base import Scenario
from seacd_drake.systems.faults import wrap_qp_faults
from seacd_drake.systems.motion import PiecewiseLinearMotion

#: unmodelled torque std on the arm and on the motor side, N·m (observer)
ARM_DISTURBANCE = 0.02
MOTOR_DISTURBANCE = 0.2


def observer_gain(
    model: TestbedPrediction, arm_line: float, motor_line: float, slack: float, noise: float
) -> np.ndarray:
    """Steady-state Kalman gain (4 x 2) of the open-caliper model for readings
    ``[arm, motor]`` (rad): quantization, free play and encoder noise."""
    A = model.slip_A
    C = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]])
    # a torque held over the period on the arm / on the motor side
    dt = model.dt
    G = np.array(
        [
            [0.5 * dt**2 / model.Jl, 0.0],
            [dt / model.Jl, 0.0],
            [0.0, 0.5 * dt**2 / model.Jm],
            [0.0, dt / model.Jm],
        ]
    )
    Q = G @ np.diag([ARM_DISTURBANCE**2, MOTOR_DISTURBANCE**2]) @ G.T
    R = np.diag([arm_line**2 / 12.0 + noise**2, motor_line**2 / 12.0 + slack**2 / 12.0 + noise**2])
    P = solve_discrete_are(A.T, C.T, Q, R)
    return P @ C.T @ np.linalg.inv(C @ P @ C.T + R)


class TestbedMpcController(LeafSystem):
    """Delay-aware lever MPC on the test bed (see module doc)."""

    def __init__(
        self,
        model: TestbedPrediction,
        qp: LeverQp,
        gain: np.ndarray,
        pid: DiscretePid,
        motion: PiecewiseLinearMotion,
        preview: bool,
        command_high: float,
        window: EffortWindow,
        fallback: FallbackLaw,
        threshold: float,
    ) -> None:
        super().__init__()
        self._model, self._qp, self._gain, self._pid = model, qp, gain, pid
        self._servo = qp.servo
        #: the MR damper's coil driver in the servo's place
        self._coil = isinstance(self._servo, CoilLag)
        self._times = np.array(motion.times, dtype=float)
        self._angles = np.array(motion.angles, dtype=float)
        self._preview = bool(preview)
        self._high = float(command_high)
        self._window, self._fallback, self._threshold = window, fallback, float(threshold)
        self._dt, self._N = model.dt, qp.N
        d = self._servo.delay_ticks
        self._arm_port = self.DeclareVectorInputPort("arm_reading", BasicVector(1))
        self._motor_port = self.DeclareVectorInputPort("motor_reading", BasicVector(1))
        self._command_index = self.DeclareDiscreteState([0.0])
        self._spent_index = self.DeclareDiscreteState([0.0])
        #: [started, mechanical estimate (4), PID integral, PID previous error, duty]
        self._observer_index = self.DeclareDiscreteState(np.zeros(8))
        #: [lever level, the servo's pipeline (delay_ticks targets)]; with the
        #: coil: [yield-stress level now, mean level of the step just ended]
        self._servo_index = self.DeclareDiscreteState(np.zeros(2 if self._coil else 1 + d))
        self._plan_index = self.DeclareDiscreteState(np.zeros(self._N))
        #: fallback: [sign of the last counted side, window end]
        self._fallback_index = self.DeclareDiscreteState([0.0, -math.inf])
        self._damper_command_port = self.DeclareStateOutputPort(
            "damper_command", self._command_index
        )
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            period_sec=self._dt, offset_sec=0.0, update=self._on_tick
        )
        self.DeclareInitializationPublishEvent(self._on_initialize)
        self._stats = SolveStatistics()

    # ---- ports ----
    def get_arm_reading_input_port(self):
        return self._arm_port

    def get_motor_reading_input_port(self):
        return self._motor_port

    def get_damper_command_output_port(self):
        return self._damper_command_port

    @property
    def qp(self) -> LeverQp:
        return self._qp

    def statistics(self) -> dict[str, Any]:
        return self._stats.summary()

    def _on_initialize(self, context: Context) -> None:
        self._stats.reset()

    # ---- pieces ----
    def references(self, t: float) -> np.ndarray:
        """Commanded arm angle at the ``N + 1`` ticks ``t, t + T, ..., t + N T``
        of the horizon (held at its present value without preview)."""
        if not self._preview:
            return np.full(self._N + 1, float(np.interp(t, self._times, self._angles)))
        grid = t + self._dt * np.arange(self._N + 1)
        return np.interp(grid, self._times, self._angles)

    def _observe(
        self, context: Context, state: State, t: float, reference: float, arm: float, motor: float
    ) -> tuple[np.ndarray, float]:
        """Advance the observer and the PID replica (``reference``: the
        commanded arm angle now): (x0 for the plan, duty now)."""
        memory = context.get_discrete_state(self._observer_index).value()
        lever = context.get_discrete_state(self._servo_index).GetAtIndex(1 if self._coil else 0)
        y = np.array([arm, motor])
        if memory[0] < 0.5:  # the first tick: at rest at the readings
            z = np.array([arm, 0.0, motor, 0.0])
            integral, previous = 0.0, DEG * (reference - arm)
        else:
            x_prev = memory[1:7]
            r_prev = float(np.interp(t - self._dt, self._times, self._angles))
            x_pred = np.array(self._model.step(x_prev, lever, r_prev, memory[7])[0])
            z = x_pred[:4] + self._gain @ (y - x_pred[[0, 2]])
            integral, previous = memory[5], memory[6]
        error = DEG * (reference - arm)
        new_integral, duty = self._pid.step(error, integral, previous, memory[7])
        x0 = np.concatenate([z, [integral, previous]])
        state.get_mutable_discrete_state(self._observer_index).SetFromVector(
            np.concatenate([[1.0], z, [new_integral, error, duty]])
        )
        return x0, duty

    def _fallback_level(self, context: Context, state: State, t: float, e: float) -> float:
        side, window_end = context.get_discrete_state(self._fallback_index).value()
        side, window_end = advance_sampled_window(
            side,
            window_end,
            e,
            t,
            self._threshold,
            self._fallback.arm_time,
            self._fallback.hold_window,
        )
        state.get_mutable_discrete_state(self._fallback_index).SetFromVector([side, window_end])
        return 1.0 if t < window_end else 0.0

    # ---- the periodic update ----
    def _on_tick(self, context: Context, state: State) -> None:
        start, cpu_start = time.perf_counter(), time.process_time()
        t = context.get_time()
        arm = self._arm_port.Eval(context)[0]
        motor = self._motor_port.Eval(context)[0]
        refs = self.references(t)  # refs[0]: the commanded arm angle now
        x0, duty = self._observe(context, state, t, float(refs[0]), arm, motor)
        servo = context.get_discrete_state(self._servo_index).value()
        lever, queue = float(servo[0]), servo[1:]
        if self._coil:
            queue = servo[:0]
        plan = context.get_discrete_state(self._plan_index).value()
        fraction = self._window.fraction(t, self._dt)
        spent = context.get_discrete_state(self._spent_index).GetAtIndex(0)
        if self._window.allows_damping(spent, fraction):
            solution = self._qp.solve(x0, lever, queue, refs, duty, plan)
        else:  # budget spent inside the window: only the open caliper is left
            solution = self._qp.idle(x0, lever, queue, refs, duty)
        fallback_level = self._fallback_level(context, state, t, arm - motor)
        d = self._servo.delay_ticks
        if solution.ok:
            levels = solution.levels
            level = float(levels[d])
            next_plan = np.concatenate([levels[1:], levels[-1:]])
        else:
            level = fallback_level
            self._stats.fallbacks += 1
            next_plan = np.full(self._N, level)
        level, spent = self._window.spend(min(max(level, 0.0), 1.0), spent, fraction, self._dt)
        state.get_mutable_discrete_state(self._spent_index).SetAtIndex(0, spent)
        state.get_mutable_discrete_state(self._command_index).SetAtIndex(0, level * self._high)
        state.get_mutable_discrete_state(self._plan_index).SetFromVector(next_plan)
        if self._coil:  # the coil model: this period's mean level, the next tick's
            mean, level_next = self._servo.advance(lever, level)
            state.get_mutable_discrete_state(self._servo_index).SetFromVector([level_next, mean])
            self._stats.record(
                solution,
                (time.perf_counter() - start) * 1e6,
                (time.process_time() - cpu_start) * 1e6,
            )
            return
        # the servo model: this period's lever, the command joins the pipeline
        targets = np.concatenate([queue, [level]])
        lever_next = float(self._servo.follow(lever, targets[:1])[0])
        state.get_mutable_discrete_state(self._servo_index).SetFromVector(
            np.concatenate([[lever_next], targets[1:]])
        )
        self._stats.record(
            solution, (time.perf_counter() - start) * 1e6, (time.process_time() - cpu_start) * 1e6
        )


# ---------------------------------------------------------------- factory


def _servo_model(scenario: Scenario) -> Any:
    """The scenario the servo-lag model is read from: the scenario itself, or
    (``servo_model = datasheet``) with the servo's data-sheet travel time
    and dead time (the :class:`ServoConfig` defaults) in place of its own."""
    if scenario.mpc.servo_model == "actual":
        return scenario
    sheet = {f.name: f.default for f in dc.fields(type(scenario.servo))}
    servo = dc.replace(
        scenario.servo,
        servo_travel_time=sheet["servo_travel_time"],
        servo_dead_time=sheet["servo_dead_time"],
    )
    return dc.replace(scenario, servo=servo)


def make_testbed_mpc(setup: StrategySetup) -> TestbedMpcController:
    """The MPC strategy on the test bed, from the scenario's ``mpc`` fields."""
    scenario = setup.scenario
    config = scenario.mpc
    period = scenario.pid.control_period
    if abs(config.mpc_period - period) > 1e-12:
        raise ValueError(
            f"mpc_period = {config.mpc_period:g} is out of range: accepted the test bed's "
            f"control_period = {period:g} s (the MPC runs on the bench's clock)"
        )
    if config.terminal_cost == "locked":
        raise ValueError(
            "terminal_cost = 'locked' is not accepted on the test bed: accepted "
            "best-constant, passive (both: the open caliper's cost-to-go), none"
        )
    model = TestbedPrediction(
        scenario,
        period,
        Jl=config.model_inertia(scenario.Jl),
        k=config.model_stiffness(scenario.k),
        kick_margin=config.kick_margin,
    )
    weights = LeverWeights(
        error=config.error_weight,
        tracking=config.tracking_weight,
        damping=config.damping_weight,
        terminal=config.terminal_cost != "none",
    )
    settings = SolverSettings(
        backend=config.qp_solver,
        max_iter=config.max_iter,
        tolerance=config.qp_tolerance,
        time_limit=config.solve_time_limit,
        sign_iterations=config.sign_iterations,
    )
    if scenario.testbed_damper == "mr":
        # the MR damper: yield-stress commands through the coil driver's lag
        # (servo_aware = false: as if the yield stress followed at the tick)
        coil = CoilLag.of_time_constant(
            scenario.mr.coil_time_constant if config.servo_aware else 0.0, period
        )
        qp = CoilQp(model, coil, config.horizon, weights, settings)
    else:
        servo = ServoLag.instant()
        if config.servo_aware:
            servo = ServoLag.of_scenario(_servo_model(scenario), period)
        qp = LeverQp(model, servo, config.horizon, weights, settings)
    enc = scenario.encoders
    gain = observer_gain(
        model,
        math.radians(enc.arm_encoder_deg),
        math.radians(enc.motor_encoder_deg),
        math.radians(scenario.slack.slack_deg),
        math.radians(enc.encoder_noise_deg),
    )
    pid = DiscretePid.of_config(scenario.pid)  # the replica of the bench's PID
    budget = config.effort_budget if config.effort_budget > 0 else math.inf
    window = EffortWindow(setup.move_start, scenario.simulation.metrics_window, budget)
    p = setup.params
    fallback = FallbackLaw(p.hold_window, setup.move_start + p.arm_delay)
    qp = wrap_qp_faults(qp, scenario.faults)
    return TestbedMpcController(
        model,
        qp,
        gain,
        pid,
        setup.motion,
        config.preview,
        setup.command_high,
        window,
        fallback,
        math.radians(p.crossing_hysteresis_deg),
    )


def make_mpc_strategy(setup: StrategySetup) -> LeafSystem:
    """The ``mpc`` strategy: this one on the test bed, ``controllers/mpc/controller.py``'s
    on the scenarios it has a prediction model for."""
    from seacd_drake.controllers.mpc.controller import make_mpc

    if setup.scenario is not None and setup.scenario.kind == "testbed":
        return make_testbed_mpc(setup)
    return make_mpc(setup)
