"""Prediction model of the test-bed MPC: the bench as its 5 ms controller knows it.

Built from the scenario's parameters only (no number of its own), so a new
calibration of the test bed is a new model. What it keeps and what it drops:

* Two bodies: the arm ``Jl`` on the spring ``k``, and the motor side: the
  spring shaft and the gearmotor rigidly joined (the 2° free play is left
  out: it shows only as noise on the motor encoder, which the observer
  accounts for), inertia ``shaft_inertia + J_gear``, viscous friction
  ``shaft_friction + b_gear`` plus the back-EMF damping ``(N kt)^2 / R``
  (the board brakes through the bridge), driven by ``stall * duty/100``.
  The gearbox's Coulomb friction and the board's duty slew limit are left
  out (both 0 in the defaults).
* The thesis' PID, exactly as it runs (running-sum integral, backward
  difference, ±100 % saturation), at the same period, on the predicted arm
  angle: its memory ``[I, E_prev]`` is part of the state, so the motor's
  reaction to a braked arm is predicted.
* The caliper as a Coulomb friction between the bodies: slipping, the
  torque ``mu_k r_eff Fn_max c`` against the relative velocity; stuck, the
  bodies move as one while the torque that holds them stays within
  ``mu_s r_eff Fn_max c`` (less :attr:`~TestbedPrediction.grip_margin`,
  the kick of the PID on one arm-encoder line, which the model's
  continuous PID does not make). ``c = (lever level)^p`` is the normal force
  fraction of the lever map (``p`` = ``lever_exponent``).
* The servo: the lever level (lever angle / ``lever_full``) moves at most
  ``rate * T / lever_full`` per period and reacts ``servo_delay_ticks``
  after a command (dead time plus the mean wait for the servo's PWM
  frame, whose phase the controller does not know).

* ``testbed_damper = mr``: the MR damper in the caliper's place. ``c`` is
  the yield-stress level (of ``yield_stress_on``), the friction law
  Bingham's: static = kinetic = ``c_yield yield_stress_on c`` (stuck up to
  the yield torque, slipping against the relative velocity), plus the
  fluid's viscous coupling ``c_visc`` between the bodies in every slipping
  step (always on). Its actuator is :class:`CoilLag`, the coil driver's
  first-order lag discretized exactly over a period, in place of the servo.

State ``x = [thl, wl, thm, wm, I, E_prev]`` (rad, rad/s; deg·s, deg).
Every transition is the exact zero-order hold of its mode with the duty
and the friction torque held over the period, so the model is
*piecewise affine*: in a fixed mode and saturation pattern, affine in the
state and in the normal-force fraction. :meth:`TestbedPrediction.rollout`
runs the hybrid model; it also returns what
:mod:`~seacd_drake.controllers.mpc.servo_qp` needs to linearize it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from seacd_drake.controllers.mpc.model import zero_order_hold
from seacd_drake.controllers.mpc.testbed_kernels import follow_kernel, rollout_kernel
from seacd_drake.scenarios.base import Scenario

DEG = 180.0 / math.pi
#: modes of a step: slipping with ``edot`` > 0 / < 0, stuck
SLIP_POSITIVE, SLIP_NEGATIVE, STUCK = 1, -1, 0
#: relative speed below which the bodies count as stuck, rad/s
STUCK_SPEED = 1e-9


@dataclass(frozen=True)
class ServoLag:
    """The caliper servo as the prediction sees it (lever levels in [0, 1])."""

    #: largest lever-level change per period (rate limit)
    step: float
    #: periods from a command to the lever starting to follow it
    delay_ticks: int

    @classmethod
    def of_scenario(cls, scenario: Scenario, period: float) -> ServoLag:
        servo = scenario.servo
        frame_ticks = max(1, round(servo.servo_frame_period / period))
        dead_frames = round(servo.servo_dead_time / servo.servo_frame_period)
        # A command written at a tick is taken at the first frame after it:
        # 1 to frame_ticks ticks later, (frame_ticks + 1) / 2 on average.
        wait = math.ceil((frame_ticks + 1) / 2)
        step = servo.rate * period / math.radians(servo.lever_full_deg)
        return cls(step=float(step), delay_ticks=int(dead_frames * frame_ticks + wait))

    @classmethod
    def instant(cls) -> ServoLag:
        """A servo that follows at once (the model of a non-servo-aware MPC)."""
        return cls(step=math.inf, delay_ticks=0)

    def follow(self, lever: float, targets: np.ndarray) -> np.ndarray:
        """Lever levels per period while following ``targets`` (one per period)."""
        out = np.empty(len(targets))
        follow_kernel(float(lever), np.asarray(targets, dtype=float), float(self.step), out)
        return out


@dataclass(frozen=True)
class CoilLag:
    """The MR damper's coil driver as the prediction sees it (levels of
    ``yield_stress_on`` in [0, 1]): the yield stress ``s`` follows the command
    ``u`` held over a period as ``1 - exp(-t/T)``, so over one period, exactly,

        s[k+1] = a s[k] + (1 - a) u[k],                a = exp(-period/T)
        mean of step k = beta s[k] + (1 - beta) u[k],  beta = (T/period)(1 - a)

    and the friction of step k is taken at that mean (the torque held over
    the step that gives the same impulse). The command acts at its own tick
    (the driver reads it at once): no pipeline, no rate limit."""

    #: decay of the yield stress over one period
    decay: float
    #: weight of the yield stress at the tick in the step's mean level
    mean_weight: float
    #: the controller sends the command of plan step 0 (no pipeline)
    delay_ticks: int = 0
    #: no rate limit on the command
    step: float = math.inf

    @classmethod
    def of_time_constant(cls, time_constant: float, period: float) -> CoilLag:
        if time_constant <= 0.0:
            return cls(decay=0.0, mean_weight=0.0)
        a = math.exp(-period / time_constant)
        return cls(decay=a, mean_weight=(time_constant / period) * (1.0 - a))

    @classmethod
    def of_scenario(cls, scenario: Scenario, period: float) -> CoilLag:
        return cls.of_time_constant(scenario.mr.coil_time_constant, period)

    def advance(self, level: float, command: float) -> tuple[float, float]:
        """(mean level of the step, level at its end) from ``level`` at the tick."""
        b = self.mean_weight
        return b * level + (1.0 - b) * command, self.decay * level + (1.0 - self.decay) * command

    def mean_levels(self, level: float, commands: np.ndarray) -> np.ndarray:
        """Mean level of each step while the commands are applied one a period."""
        out = np.empty(len(commands))
        for i, u in enumerate(np.asarray(commands, dtype=float)):
            out[i], level = self.advance(level, float(u))
        return out

    def matrices(self, horizon: int) -> tuple[np.ndarray, np.ndarray]:
        """``(M, m)``: the mean levels are ``M @ commands + m * level`` (M lower
        triangular, each row of ``[M, m]`` summing to 1)."""
        a, b = self.decay, self.mean_weight
        M, m = np.zeros((horizon, horizon)), np.zeros(horizon)
        for k in range(horizon):
            M[k, k] = 1.0 - b
            for j in range(k):
                M[k, j] = b * (1.0 - a) * a ** (k - 1 - j)
            m[k] = b * a**k
        return M, m


@dataclass
class Rollout:
    """The hybrid model run over a horizon from ``x0`` with levers ``lever``."""

    x: np.ndarray  # (N + 1, 6) states
    modes: np.ndarray  # (N,) SLIP_POSITIVE / SLIP_NEGATIVE / STUCK
    duty_fixed: np.ndarray  # (N,) bool: duty saturated or given (not a state function)
    duty: np.ndarray  # (N,) percent
    hold: np.ndarray  # (N,) torque that holds a stuck step, N·m (0 when slipping)
    force: np.ndarray  # (N,) normal-force fraction c


class TestbedPrediction:
    """The hybrid, piecewise-affine test-bed model (see module doc)."""

    num_states = 6

    def __init__(
        self,
        scenario: Scenario,
        period: float,
        Jl: float | None = None,
        k: float | None = None,
        kick_margin: bool = False,
    ) -> None:
        """The model of ``scenario``'s test bed; ``Jl`` and ``k`` given: the
        prediction's own arm inertia and spring rate (a controller designed
        for a nominal joint), else the scenario's. ``kick_margin``: a stuck
        joint must also hold the duty kick of one arm-encoder line (see
        :attr:`grip_margin`)."""
        gear = scenario.gearmotor.parameters()
        pid = scenario.pid
        self.dt = T = float(period)
        Jl = float(scenario.Jl if Jl is None else Jl)
        k = float(scenario.k if k is None else k)
        Jm = scenario.shaft_inertia + gear.inertia
        bl = scenario.arm_friction
        bm = scenario.shaft_friction + gear.viscous + gear.back_emf_damping
        stall = gear.stall_torque / 100.0  # N·m per percent duty
        self.Jl, self.Jm, self.k = Jl, Jm, k
        #: the MR damper on the bench (else the caliper): its fluid's viscous
        #: coupling between the bodies, N·m·s/rad (always on)
        self.mr = scenario.testbed_damper == "mr"
        self.viscous = 0.0
        if self.mr:
            # Bingham: the static limit is the yield torque itself, at c = 1
            # the yield stress yield_stress_on; c is the yield-stress level
            law = scenario.mr.law()
            self.kinetic = self.static = law.c_yield * scenario.mr.yield_stress_on
            self.exponent = 1.0
            self.viscous = law.c_visc
        else:
            cal = scenario.caliper
            self.kinetic = cal.mu_k * cal.r_eff * cal.Fn_max  # N·m at c = 1
            self.static = cal.mu_s * cal.r_eff * cal.Fn_max
            self.exponent = scenario.servo.lever_exponent
        self.duty_limit = 100.0
        # PID: u = kE*E + ki*I_prev - (kd/T)*E_prev, E = DEG*(r - thl)
        self.kp, self.ki, self.kd = pid.kp, pid.ki, pid.kd
        kE = pid.kp + pid.ki * T + pid.kd / T
        self.duty_of_x = np.array([-DEG * kE, 0.0, 0.0, 0.0, pid.ki, -pid.kd / T])
        self.duty_of_r = DEG * kE
        # slipping: z = [thl, wl, thm, wm], inputs [duty, tau]
        Ac = np.array(
            [
                [0.0, 1.0, 0.0, 0.0],
                [-k / Jl, -bl / Jl, k / Jl, 0.0],
                [0.0, 0.0, 0.0, 1.0],
                [k / Jm, 0.0, -k / Jm, -bm / Jm],
            ]
        )
        if self.viscous:  # the fluid's c_visc * edot between arm and shaft
            cv = self.viscous
            Ac[1] += np.array([0.0, -cv / Jl, 0.0, cv / Jl])
            Ac[3] += np.array([0.0, cv / Jm, 0.0, -cv / Jm])
        Bc = np.array([[0.0, 0.0], [0.0, -1.0 / Jl], [0.0, 0.0], [stall / Jm, 1.0 / Jm]])
        Az, Bz = zero_order_hold(Ac, Bc, T)
        self.slip_A, self.slip_duty, self.slip_tau = Az, Bz[:, 0], Bz[:, 1]
        # stuck: one body at the momentum-weighted speed, e frozen
        J, b = Jl + Jm, bl + bm
        A2, B2 = zero_order_hold(
            np.array([[0.0, 1.0], [0.0, -b / J]]), np.array([[0.0], [stall / J]]), T
        )
        mean = np.array([0.0, Jl / J, 0.0, Jm / J])  # z -> common speed
        self.stuck_A = np.diag([1.0, 0.0, 1.0, 0.0]) + np.outer(
            [A2[0, 1], A2[1, 1], A2[0, 1], A2[1, 1]], mean
        )
        self.stuck_duty = np.array([B2[0, 0], B2[1, 0], B2[0, 0], B2[1, 0]])
        # torque that holds a stuck pair: Jl*dw = -k*e - bl*w - tau, dw of the one body
        w_row = mean * (-bl + Jl * b / J)
        self.hold_of_z = np.array([-k, 0.0, k, 0.0]) + w_row
        self.hold_of_duty = -Jl * stall / J
        #: holding torque a stuck prediction keeps in reserve, N·m: the PID
        #: runs on the quantized arm reading, so each encoder line the arm
        #: passes kicks the duty by kd * line / T (100 % on the thesis' bench)
        #: for a tick, which the continuous PID of this model does not see; a
        #: grip without that reserve slips at the next line
        kick = min(self.duty_limit, pid.kd * scenario.encoders.arm_encoder_deg / T)
        self.grip_margin = abs(self.hold_of_duty) * kick if kick_margin else 0.0
        self._build_transitions()
        # the relative speed at the end of a slipping step
        self._edot_row = self.slip_A[1] - self.slip_A[3]
        self._edot_duty = float(self.slip_duty[1] - self.slip_duty[3])
        self._edot_tau = float(self.slip_tau[1] - self.slip_tau[3])
        self._edot_end = tuple(float(v) for v in self._edot_row)
        self._hold_z = tuple(float(v) for v in self.hold_of_z)
        self._duty_x = tuple(float(v) for v in self.duty_of_x)
        self._fast = {}
        # the same, as arrays indexed [mode + 1, duty fixed] for the compiled rollout
        trans, r_cols, d_cols = np.zeros((3, 2, 6, 6)), np.zeros((3, 2, 6)), np.zeros((3, 2, 6))
        t_col = np.zeros(6)
        t_col[:4] = self.slip_tau
        for key, A in self._transitions.items():
            duty_col, r_col = self._duty_columns[key]
            d_col = np.zeros(6)
            d_col[:4] = duty_col
            self._fast[key] = (
                tuple(tuple(float(v) for v in row) for row in A),
                (tuple(r_col), tuple(d_col), tuple(t_col)),
            )
            index = (key[0] + 1, int(key[1]))
            trans[index], r_cols[index], d_cols[index] = A, r_col, d_col
        self.transitions = trans
        self._kernel_model = (
            trans,
            r_cols,
            d_cols,
            t_col,
            np.array(self.duty_of_x),
            float(self.duty_of_r),
            float(self.duty_limit),
            float(self.exponent),
            np.array(self.hold_of_z),
            float(self.hold_of_duty),
            float(self.static),
            float(self.grip_margin),
            float(self.kinetic),
            np.array(self._edot_row),
            self._edot_duty,
            self._edot_tau,
            STUCK_SPEED,
        )

    # ------------------------------------------------------------ pieces
    def force_fraction(self, lever: np.ndarray | float):
        """Normal-force fraction of a lever level (the lever map)."""
        return np.clip(lever, 0.0, 1.0) ** self.exponent

    def linear_duty(self, x: np.ndarray, r: float) -> float:
        return float(self.duty_of_x @ x + self.duty_of_r * r)

    def transition(self, mode: int, duty_fixed: bool) -> np.ndarray:
        """``A`` of one step (6 x 6) in a mode; the duty is a state function
        unless saturated or given."""
        return self._transitions[(mode, bool(duty_fixed))]

    def _build_transitions(self) -> None:
        self._transitions = {}
        self._duty_columns = {}
        for mode in (SLIP_POSITIVE, SLIP_NEGATIVE, STUCK):
            for fixed in (False, True):
                A = np.zeros((6, 6))
                if mode == STUCK:
                    A[:4, :4] = self.stuck_A
                    duty_col = self.stuck_duty
                else:
                    A[:4, :4] = self.slip_A
                    duty_col = self.slip_duty
                if not fixed:
                    A[:4] += np.outer(duty_col, self.duty_of_x)
                A[4, 0] = -DEG * self.dt  # I += E*T
                A[4, 4] = 1.0
                A[5, 0] = -DEG  # E_prev = E
                A.setflags(write=False)
                self._transitions[(mode, fixed)] = A
                # what the reference adds: through the PID (unless fixed), and the memory
                r_col = np.zeros(6)
                if not fixed:
                    r_col[:4] = duty_col * self.duty_of_r
                r_col[4], r_col[5] = DEG * self.dt, DEG
                self._duty_columns[(mode, fixed)] = (duty_col, r_col)

    def force_input(self, mode: int) -> np.ndarray:
        """How the normal-force fraction ``c`` enters a step (6,)."""
        out = np.zeros(6)
        if mode != STUCK:
            out[:4] = self.slip_tau * (mode * self.kinetic)
        return out

    def hold_row(self, duty_fixed: bool) -> np.ndarray:
        """Holding torque of a stuck step as a linear function of ``x`` (6,),
        plus the duty term (a constant when the duty is fixed)."""
        row = np.zeros(6)
        row[:4] = self.hold_of_z
        if not duty_fixed:
            row += self.hold_of_duty * self.duty_of_x
        return row

    # ------------------------------------------------------------ one step
    def step(self, x, lever: float, r: float, duty: float | None = None):
        """One period of the hybrid model: (next x, mode, duty fixed?, duty,
        holding torque, force fraction). ``duty`` given: the PID's known output
        of this tick (else the PID on the predicted arm angle). Plain floats
        (``x`` a sequence of 6): the rollout is the controller's hot path."""
        x0, x1, x2, x3, x4, x5 = (float(v) for v in x)
        fixed = duty is not None
        if not fixed:
            d = self._duty_x
            duty = (d[0] * x0 + d[4] * x4 + d[5] * x5) + self.duty_of_r * r
            if abs(duty) > self.duty_limit:
                duty, fixed = math.copysign(self.duty_limit, duty), True
        lever = min(max(float(lever), 0.0), 1.0)
        c = lever**self.exponent
        edot = x1 - x3
        h = self._hold_z
        hold = h[0] * x0 + h[1] * x1 + h[2] * x2 + h[3] * x3 + self.hold_of_duty * duty
        holdable = abs(hold) <= self.static * c - self.grip_margin
        if abs(edot) <= STUCK_SPEED and holdable:
            mode = STUCK
        else:
            mode = SLIP_POSITIVE if (edot > 0 or (edot == 0 and hold > 0)) else SLIP_NEGATIVE
            if c > 0.0 and holdable:
                e = self._edot_end
                ahead = (
                    e[0] * x0
                    + e[1] * x1
                    + e[2] * x2
                    + e[3] * x3
                    + self._edot_duty * duty
                    + self._edot_tau * (mode * self.kinetic * c)
                )
                if ahead * mode < 0.0:
                    mode = STUCK  # friction stops the relative motion inside the step
        rows, (r_col, d_col, t_col) = self._fast[(mode, fixed)]
        inputs = [(r_col, r)]
        if fixed:
            inputs.append((d_col, duty))
        if mode != STUCK:
            inputs.append((t_col, mode * self.kinetic * c))
        out = []
        for i in range(6):
            a = rows[i]
            v = a[0] * x0 + a[1] * x1 + a[2] * x2 + a[3] * x3 + a[4] * x4 + a[5] * x5
            for col, value in inputs:
                v += col[i] * value
            out.append(v)
        return out, mode, fixed, duty, (hold if mode == STUCK else 0.0), c

    def rollout(
        self, x0: np.ndarray, levers: np.ndarray, refs: np.ndarray, first_duty: float | None = None
    ) -> Rollout:
        """The hybrid model over ``len(levers)`` periods (references per
        period): :meth:`step` repeated, compiled
        (:func:`~seacd_drake.controllers.mpc.testbed_kernels.rollout_kernel`)."""
        N = len(levers)
        roll = Rollout(
            np.empty((N + 1, 6)),
            np.empty(N, dtype=np.int64),
            np.empty(N, dtype=np.bool_),
            np.empty(N),
            np.empty(N),
            np.empty(N),
        )
        rollout_kernel(
            np.asarray(x0, dtype=float),
            np.asarray(levers, dtype=float),
            np.asarray(refs, dtype=float),
            0.0 if first_duty is None else float(first_duty),
            first_duty is not None,
            *self._kernel_model,
            roll.x,
            roll.modes,
            roll.duty_fixed,
            roll.duty,
            roll.hold,
            roll.force,
        )
        return roll

    def rollout_by_steps(
        self, x0: np.ndarray, levers: np.ndarray, refs: np.ndarray, first_duty: float | None = None
    ) -> Rollout:
        """:meth:`rollout` as a Python loop over :meth:`step`: the readable
        reference the compiled rollout is tested against."""
        N = len(levers)
        xs = [list(map(float, x0))]
        modes, fixed, duty, hold, force = [], [], [], [], []
        x = xs[0]
        for i in range(N):
            x, mode, fx, dt_, hd, c = self.step(
                x, levers[i], refs[i], first_duty if i == 0 else None
            )
            xs.append(x)
            modes.append(mode)
            fixed.append(fx)
            duty.append(dt_)
            hold.append(hd)
            force.append(c)
        return Rollout(
            np.array(xs),
            np.array(modes, dtype=np.int64),
            np.array(fixed, dtype=bool),
            np.array(duty),
            np.array(hold),
            np.array(force),
        )

    def passive_A(self) -> np.ndarray:
        """``A`` of the open caliper with an unsaturated PID (the terminal
        cost's continuation)."""
        return self.transition(SLIP_POSITIVE, False)
