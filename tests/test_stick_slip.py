"""The plant's stick/slip mode against closed forms and an exact reference.

Independent truths used here:

* breakaway under a ramped load torque: while stuck, ``e`` is constant, so
  the holding torque is an exact linear function of time and the breakaway
  time is ``(T_static + k*e0) / rate`` (scaled by the motor's share in the
  two-inertia form);
* the Coulomb oscillator (caliper, no viscous part): half-cycles of
  ``pi/omega``, amplitude loss ``2*T_kinetic/k`` per half-cycle, stop at the
  first turning point where ``|k*e| <= T_static``;
* the linear oscillator (MR damper with the field off);
* an event-driven reference of the mr scenario that propagates each
  affine piece exactly (matrix exponential) and finds its events by
  bracketing and Brent's method: no Drake integrator involved.

Tolerances: Drake isolates a witness to ``0.01 * accuracy * 1 s`` (its
``GetCurrentWitnessTimeIsolation``), 1e-8 s at the accuracy 1e-6 used
throughout; where the witness depends on an integrated state, the state's
own error (relative ~accuracy) adds ``error / slope`` to the event time.
"""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, InitializeAutoDiff
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.systems.primitives import (
    ConstantVectorSource,
    FirstOrderLowPassFilter,
    Multiplexer,
    TrajectorySource,
)
from pydrake.trajectories import PiecewisePolynomial
from scipy.linalg import expm
from scipy.optimize import brentq

from seacd_drake.controllers.switching import BangBangDamperController
from seacd_drake.metrics.trace import DenseTrace
from seacd_drake.scenarios import make_scenario
from seacd_drake.scenarios.mr import MrScenario
from seacd_drake.simulation.experiment import simulate
from seacd_drake.systems.dampers import CaliperDamper, DamperLaw, MrDamper
from seacd_drake.systems.plant import SLIP, STICK, ZENO_MAX_BURST, DamperCommandError, SeaPlant
from seacd_drake.systems.recording import INITIAL, STEP_END, TraceRecorder

ACCURACY = 1e-6
ISOLATION = 0.01 * ACCURACY * 1.0  # Drake's witness time isolation, s


# ---------------------------------------------------------------- rig


@dc.dataclass
class Run:
    """A finished rig run: the trace, the plant and the simulator."""

    trace: object
    plant: object
    simulator: Simulator
    status: object

    def column(self, name):
        return self.trace.columns[name]

    def switches(self):
        """(time, slipping, direction, e) at each mode change.

        The mode is read from the end-of-step samples (a step-start sample is
        taken in the same discrete-update pass as the plant's mode
        reconciliation, so it can show the mode from before it); a change
        between the ends of two steps happened at the start of the later one,
        which is the end time of the earlier one.
        """
        ends = np.flatnonzero((self.trace.kind == STEP_END) | (self.trace.kind == INITIAL))
        t = self.trace.time[ends]
        c = {k: v[ends] for k, v in self.trace.columns.items()}
        out = []
        for i in range(1, ends.size):
            if (c["slipping"][i], c["direction"][i]) != (
                c["slipping"][i - 1],
                c["direction"][i - 1],
            ):
                out.append((t[i - 1], c["slipping"][i], c["direction"][i], c["x0"][i - 1]))
        return out

    def stick_slip_switches(self):
        """Only the changes of slipping (direction reversals left out)."""
        out, last = [], None
        for s in self.switches():
            if last is None or s[1] != last:
                out.append(s)
            last = s[1]
        return out


def rig(
    law: DamperLaw,
    command,
    *,
    Jl=1.0,
    k=2.0,
    Jm=None,
    external=None,
    e0=0.0,
    wl0=0.0,
    duration=5.0,
    lag=0.0,
    max_step=0.05,
) -> Run:
    """Plant + command + external torque + recorder, motor at rest (prescribed)
    or free (two-inertia, no motor torque). ``command`` is a number or a
    ``(value_before, value_after, t_switch)`` step made by a timed event."""
    b = DiagramBuilder()
    plant = b.AddSystem(SeaPlant(law, Jl, k, Jm=Jm, energy_accounting=True))
    if isinstance(command, tuple):
        before, after, t_switch = command
        source = BangBangDamperController(
            after,
            before,
            hold_window=1.0,
            arm_time=math.inf,
            crossing_threshold=1e-3,
            scheduled_windows=[(0.0, t_switch)],
        )
        command_port = source.get_damper_command_output_port()
        b.AddSystem(source)
        b.Connect(plant.get_arm_motor_error_output_port(), source.get_arm_motor_error_input_port())
    else:
        command_port = b.AddSystem(ConstantVectorSource([float(command)])).get_output_port()
    if lag > 0:
        field = b.AddSystem(FirstOrderLowPassFilter(lag, 1))
        b.Connect(command_port, field.get_input_port())
        command_port = field.get_output_port()
    b.Connect(command_port, plant.get_damper_command_input_port())
    ext = ConstantVectorSource([0.0]) if external is None else TrajectorySource(external)
    b.Connect(b.AddSystem(ext).get_output_port(), plant.get_external_torque_input_port())
    if Jm is None:
        motion = b.AddSystem(ConstantVectorSource([0.0, 0.0, 0.0]))
        b.Connect(motion.get_output_port(), plant.get_motor_motion_input_port())
    else:
        torque = b.AddSystem(ConstantVectorSource([0.0]))
        b.Connect(torque.get_output_port(), plant.get_motor_torque_input_port())
    n = plant.num_continuous_states()
    groups = [plant.get_state_output_port(), plant.get_damper_torque_output_port(), command_port]
    names = [f"x{i}" for i in range(n)] + ["tau_d", "command"]
    if plant.get_damper_mode_output_port() is not None:
        groups.append(plant.get_damper_mode_output_port())
        names += ["slipping", "direction"]
    mux = b.AddSystem(Multiplexer([g.size() for g in groups]))
    for i, g in enumerate(groups):
        b.Connect(g, mux.get_input_port(i))
    recorder = b.AddSystem(TraceRecorder(names, 1e-6))
    b.Connect(mux.get_output_port(), recorder.get_signals_input_port())
    b.Connect(plant.get_arm_motor_error_output_port(), recorder.get_arm_motor_error_input_port())
    simulator = Simulator(b.Build())
    ApplySimulatorConfig(
        SimulatorConfig(
            integration_scheme="runge_kutta5",
            max_step_size=max_step,
            accuracy=ACCURACY,
            use_error_control=True,
        ),
        simulator,
    )
    context = simulator.get_mutable_context()
    context.SetAccuracy(ACCURACY)
    simulator.get_mutable_integrator().set_target_accuracy(ACCURACY)
    plant.set_initial_state(plant.GetMyMutableContextFromRoot(context), e=e0, wl=wl0)
    simulator.Initialize()
    status = simulator.AdvanceTo(duration)
    return Run(recorder.trace(), plant, simulator, status)


def ramp(rate, duration):
    return PiecewisePolynomial.FirstOrderHold([0.0, duration], np.array([[0.0, rate * duration]]))


# ---------------------------------------------------------------- breakaway


def _breakaway_run(law, command, Jm, cycles_duration=2.0):
    """Ramp ``tau_ext = r*t`` on the arm, spring preloaded at ``e0``.

    Stuck, ``e = e0`` exactly, so the holding torque is ``share*r*t - k*e0``
    with ``share = 1`` (prescribed motor: the motor takes no load) or
    ``Jm/(Jl+Jm)`` (a free motor accelerates with the arm).
    """
    Jl, k, e0, r = 1.0, 2.0, -0.3, 1.0
    limit = law.static_limit(command)
    share = 1.0 if Jm is None else Jm / (Jl + Jm)
    t_break = (limit + k * e0) / (share * r)
    run = rig(
        law,
        command,
        Jl=Jl,
        k=k,
        Jm=Jm,
        external=ramp(r, 50.0),
        e0=e0,
        duration=t_break + cycles_duration,
    )
    assert run.status.succeeded()
    return run, t_break, dict(Jl=Jl, k=k, e0=e0, r=r, share=share, limit=limit)


@pytest.mark.parametrize("Jm", [None, 0.5], ids=["prescribed", "two-inertia"])
@pytest.mark.parametrize(
    "law, command", [(MrDamper(), 1000.0), (CaliperDamper(), 40.0)], ids=["mr", "caliper"]
)
def test_stuck_damper_breaks_away_at_the_analytic_torque_and_time(law, command, Jm):
    run, t_break, p = _breakaway_run(law, command, Jm)
    t, slipping, direction, e_at = run.stick_slip_switches()[0]
    assert slipping == SLIP and direction == 1.0
    # the holding torque is exact while stuck: only the isolation window counts
    assert abs(t - t_break) <= 2 * ISOLATION, t - t_break
    assert e_at == p["e0"]  # locked exactly until then
    # the damper holds up to the static limit and never beyond: the largest
    # torque while stuck is T_s (to the isolation window times the torque's
    # slope); past the limit it is the sliding torque (a drop for the caliper)
    slope = p["r"] * p["share"]
    stuck = run.trace.time <= t
    assert np.max(run.column("tau_d")[stuck]) == pytest.approx(
        p["limit"], abs=slope * 2 * ISOLATION
    )
    assert np.max(run.column("tau_d")) <= p["limit"] + 1e-12 or isinstance(law, MrDamper)
    # before breakaway the relative velocity is exactly zero
    if Jm is not None:
        stuck = run.trace.time <= t_break - 1e-6
        np.testing.assert_array_equal(run.column("x1")[stuck], run.column("x3")[stuck])


@pytest.mark.parametrize("Jm", [None, 0.5], ids=["prescribed", "two-inertia"])
def test_mr_damper_under_a_slowly_rising_load_breaks_away_exactly_once(Jm):
    """No torque drop at breakaway (static = sliding) and a viscous part:
    edot after breakaway is an underdamped step response, > 0 for all t > 0,
    so the damper never sticks again while the load keeps rising."""
    run, t_break, _ = _breakaway_run(MrDamper(), 1000.0, Jm, cycles_duration=12.0)
    changes = run.stick_slip_switches()
    assert len(changes) == 1, changes
    assert changes[0][1] == SLIP


@pytest.mark.parametrize("Jm", [None, 0.5], ids=["prescribed", "two-inertia"])
def test_caliper_under_a_ramped_load_sticks_and_slips_as_the_closed_form(Jm):
    """Classical stick-slip: the torque drops from T_s to T_k at breakaway.

    Relative motion after breakaway (reduced inertia mu, omega^2 = k/mu):
    ``mu*eps'' + k*eps = (T_s - T_k) + share*r*s``, so
    ``eps' = (T_s - T_k)*omega/k * sin(x) + share*r/k * (1 - cos(x))``,
    ``x = omega*s``, which returns to zero at
    ``x = 2*pi - 2*atan((T_s - T_k)*omega/(share*r))``: the damper sticks
    there (the holding torque is within T_s), and breaks away again when the
    holding torque, rising at ``share*r``, is back at T_s. Periodic.
    """
    law, command = CaliperDamper(), 40.0
    run, t_break, p = _breakaway_run(law, command, Jm, cycles_duration=12.0)
    k, r, share, S = p["k"], p["r"], p["share"], p["limit"]
    Y = law.yield_torque(command)
    mu = p["Jl"] if Jm is None else p["Jl"] * Jm / (p["Jl"] + Jm)
    omega = math.sqrt(k / mu)
    x = 2 * math.pi - 2 * math.atan((S - Y) * omega / (share * r))
    slip_time = x / omega
    eps = (S - Y) / k * (1 - math.cos(x)) + share * r / k * (slip_time - math.sin(x) / omega)
    hold_at_stick = S + share * r * slip_time - k * eps
    assert abs(hold_at_stick) <= S  # the closed form itself says: it sticks
    stick_time = (S - hold_at_stick) / (share * r)
    period = slip_time + stick_time
    expected = []
    t = t_break
    while t < t_break + 12.0:
        expected += [(t, SLIP), (t + slip_time, STICK)]
        t += period
    expected = [e for e in expected if e[0] < t_break + 12.0]
    changes = run.stick_slip_switches()
    assert [c[1] for c in changes] == [e[1] for e in expected], changes
    for n, (c, ex) in enumerate(zip(changes, expected, strict=True)):
        # event n follows n/2 slip phases of integration (state errors of
        # ~1e-6 each, witness slopes of order 1)
        assert c[0] == pytest.approx(ex[0], abs=1e-6 * (1 + n)), n
    stuck_at = [c[3] for c in changes if c[1] == SLIP]
    np.testing.assert_allclose(np.diff(stuck_at), share * r * period / k, atol=1e-5)


def test_breakaway_when_the_command_drops_is_immediate():
    """Field dropped at an event: the spring alone exceeds the new limit."""
    law = MrDamper()
    run = rig(law, (2000.0, 100.0, 1.5), e0=0.5, duration=3.0)
    changes = run.stick_slip_switches()
    # the controller's window end is itself a witness (on time): isolation
    assert changes[0][0] == pytest.approx(1.5, abs=2 * ISOLATION)
    assert changes[0][1] == SLIP and changes[0][2] == -1.0  # spring pulls e back


def test_field_lag_delays_breakaway_by_the_exponential_decay():
    """Command steps from u0 to 0 at t_d through a first-order lag tau:
    the limit ``c*u0*exp(-(t - t_d)/tau)`` meets ``|k*e0|`` at
    ``t_d + tau*ln(c*u0/|k*e0|)``."""
    law, u0, tau, t_drop, e0, k = MrDamper(), 2000.0, 0.004, 0.5, 0.5, 2.0
    run = rig(law, (u0, 0.0, t_drop), e0=e0, k=k, duration=1.0, lag=tau)
    # The filter starts at zero, so the arm slips at t = 0 until the field
    # has charged (tau << t_d: at t_d it is u0 to within exp(-125)), then
    # sticks at some e_s; that e_s sets the breakaway.
    changes = run.stick_slip_switches()
    assert [c[1] for c in changes] == [SLIP, STICK, SLIP], changes
    e_stuck = changes[1][3]
    assert changes[1][0] < t_drop
    expected = t_drop + tau * math.log(law.c_yield * u0 / abs(k * e_stuck))
    # the margin falls at |k*e_s|/tau ~ 250 N·m/s; the filter state's own
    # error (~1e-6 relative of 2000 Pa) shifts the event by ~1e-8 s
    assert changes[2][0] == pytest.approx(expected, abs=2 * ISOLATION + 1e-7)


# ---------------------------------------------------------------- Coulomb oscillator


def coulomb_oscillator(e0, omega, kinetic, static, k):
    """Turning times and errors of the Coulomb oscillator, and the stop index."""
    times, errors = [0.0], [e0]
    e = e0
    while abs(k * e) > static:
        e = -math.copysign(abs(e) - 2 * kinetic / k, e)
        times.append(times[-1] + math.pi / omega)
        errors.append(e)
    return times, errors


@pytest.mark.parametrize("Jm", [None, 0.25], ids=["prescribed", "two-inertia"])
@pytest.mark.parametrize("e0", [1.0, -1.7])
def test_caliper_matches_the_analytic_coulomb_oscillator(e0, Jm):
    """No viscous part: each half-cycle lasts pi/omega (omega from the reduced
    inertia in the two-inertia form) and loses 2*T_k/k; the arm locks at the
    first turning point with |k*e| <= T_s."""
    law, Fn, Jl, k = CaliperDamper(mu_k=0.4, mu_s=0.5, r_eff=0.07), 10.0, 1.0, 2.0
    kinetic, static = law.yield_torque(Fn), law.static_limit(Fn)
    inertia = Jl if Jm is None else Jl * Jm / (Jl + Jm)
    omega = math.sqrt(k / inertia)
    times, errors = coulomb_oscillator(e0, omega, kinetic, static, k)
    run = rig(law, Fn, Jl=Jl, k=k, Jm=Jm, e0=e0, duration=times[-1] + 2.0)
    changes = run.switches()
    # t = 0: breakaway (the initial stick cannot hold k*e0), then one
    # reversal per turning point, then the final stick
    assert len(changes) == len(times), changes
    for (t, _, _, e), t_ex, e_ex in zip(changes, times, errors, strict=True):
        # the witness speed has slope ~k*|e|/Jl at a turning point; the state
        # error is ~ACCURACY, so the time error is ~ACCURACY / (k*|e|): 1e-6
        assert t == pytest.approx(t_ex, abs=1e-6)
        assert e == pytest.approx(e_ex, abs=1e-6)
    assert changes[-1][1] == STICK
    assert all(c[1] == SLIP for c in changes[:-1])
    # locked for good: e constant, relative velocity exactly zero
    tail = run.trace.time > times[-1] + 1e-3
    assert np.ptp(run.column("x0")[tail]) == 0.0
    if Jm is not None:
        np.testing.assert_array_equal(run.column("x1")[tail], run.column("x3")[tail])


# ---------------------------------------------------------------- energy


@pytest.mark.parametrize("Jm", [None, 0.25], ids=["prescribed", "two-inertia"])
def test_energy_balance_closes_across_mode_switches(Jm):
    law, Fn, k = CaliperDamper(), 10.0, 2.0
    run = rig(law, Fn, Jm=Jm, k=k, e0=1.0, duration=9.0)
    assert len(run.stick_slip_switches()) >= 2
    x = {i: run.column(f"x{i}") for i in range(run.plant.num_continuous_states())}
    n = run.plant.num_physical_states
    motor_work, damper, external, friction = (x[n + i] for i in range(4))
    stored = 0.5 * x[1] ** 2 + 0.5 * k * x[0] ** 2
    if Jm is not None:
        stored = stored + 0.5 * Jm * x[3] ** 2
    supplied = motor_work + external - damper - friction
    # the whole initial spring energy (1 J) ends in the damper, to the
    # integrator's accuracy (the projection onto edot = 0 at a stop moves a
    # velocity by the isolation error only)
    balance = (supplied - supplied[0]) - (stored - stored[0])
    assert np.max(np.abs(balance)) < 1e-6
    assert np.min(np.diff(damper)) >= 0.0
    assert damper[-1] == pytest.approx(0.5 * k * 1.0 - 0.5 * k * x[0][-1] ** 2, abs=1e-6)


def test_mr_scenario_energy_closes_and_dissipation_never_decreases():
    scenario = make_scenario("mr", overrides=["duration=8"])
    run = simulate(scenario, "bang-bang")
    assert run.status == "ok"
    assert run.metrics["mode_switches"] >= 4
    assert abs(run.metrics["energy_balance_error_j"]) < 1e-6
    # Never decreasing, to round-off: a stop witness fires up to the
    # isolation window (1e-8 s) past edot = 0, where the slip torque
    # (<= 40 N·m) briefly meets an edot of <= 100 rad/s² * 1e-8 s: at most
    # 40 * 1e-6 * 1e-8 / 2 = 2e-13 J, below the 1e-12 J allowed here.
    damper = run.trace.columns["damper_energy"]
    assert np.min(np.diff(damper)) >= -1e-12
    # the dissipated power tau_d * edot at the samples: >= 0 to the same bound
    power = run.trace.columns["damper_torque"] * run.trace.columns["edot"]
    assert np.min(power) >= -40 * 1e-6


# ---------------------------------------------------------------- mr vs exact reference


@dc.dataclass
class ExactMr:
    """Event-driven reference of the mr scenario (prescribed ramp, MR damper,
    bang-bang or constant field): each affine piece propagated exactly."""

    Jl: float
    k: float
    c: float
    c_yield: float
    t_move: float
    t_ramp_end: float
    speed: float
    u_on: float
    hold_window: float | None  # None: constant field u_on (locked)
    arm_time: float
    threshold: float

    def wm(self, t):
        return self.speed if self.t_move <= t < self.t_ramp_end else 0.0

    def transition(self, dt, wm, force):
        """exp(M dt) of the affine flow of [e, wl, 1]:
        e' = wl - wm, Jl wl' = -k e - c (wl - wm) - force."""
        M = np.zeros((3, 3))
        M[0, 1], M[0, 2] = 1.0, -wm
        M[1, 0], M[1, 1] = -self.k / self.Jl, -self.c / self.Jl
        M[1, 2] = (self.c * wm - force) / self.Jl
        return expm(M * dt)

    def flow(self, x, dt, wm, force):
        """Exact [e, wl] after dt."""
        return (self.transition(dt, wm, force) @ np.array([x[0], x[1], 1.0]))[:2]

    def run(self, t_end):
        t, x = 0.0, np.array([0.0, 0.0])
        stuck = self.hold_window is None  # field on from t = 0: at rest, stuck
        u = self.u_on if self.hold_window is None else 0.0
        direction, window_end, armed = 0.0, math.inf, False
        switches = []
        while t < t_end:
            wm = self.wm(t)
            timed = min(v for v in (self.t_move, self.t_ramp_end, window_end, t_end) if v > t)
            if stuck:
                t = timed
            else:
                Y = self.c_yield * u
                force = direction * Y

                def state(s, x=x, t=t, wm=wm, force=force):
                    return self.flow(x, s - t, wm, force)

                # the exact flow sampled every ~1 ms (powers of one exact
                # step's transition matrix), events bracketed on it and
                # refined by Brent's method to 1e-15 s
                n = max(2, int((timed - t) / 1e-3) + 1)
                grid = np.linspace(t, timed, n + 1)
                phi = self.transition(grid[1] - t, wm, force)
                X = np.empty((n + 1, 3))
                X[0] = [x[0], x[1], 1.0]
                for j in range(n):
                    X[j + 1] = phi @ X[j]
                events = []
                if Y > 0:
                    events.append(
                        (
                            "stop",
                            lambda s, wm=wm, d=direction: (state(s)[1] - wm) * d,
                            (X[:, 1] - wm) * direction <= 0,
                        )
                    )
                if armed:
                    side = math.copysign(1.0, x[0])
                    events.append(
                        ("cross", lambda s, side=side: state(s)[0] * side, X[:, 0] * side <= 0)
                    )
                else:
                    events.append(
                        (
                            "arm",
                            lambda s: abs(state(s)[0]) - self.threshold,
                            np.abs(X[:, 0]) >= self.threshold,
                        )
                    )
                first = (timed, None)
                for name, g, met in events:
                    met[0] = False  # an event fires after the piece starts
                    hit = np.flatnonzero(met)
                    if hit.size:
                        lo, hi = grid[hit[0] - 1], grid[hit[0]]
                        s = brentq(g, lo, hi, xtol=1e-15) if g(lo) * g(hi) < 0 else hi
                        if s < first[0]:
                            first = (s, name)
                x = state(first[0])
                t = first[0]
                name = first[1]
                if name == "stop":
                    if abs(self.k * x[0]) <= Y:
                        x = np.array([x[0], wm])
                        stuck = True
                        switches.append((t, STICK, x[0]))
                    else:
                        direction = -direction
                    continue
                if name == "arm":
                    armed = True
                    continue
                if name == "cross":
                    armed = False
                    if t >= self.arm_time:
                        window_end = t + self.hold_window
                        u = self.u_on
                        direction = math.copysign(1.0, x[1] - wm)
                    continue
            # a timed event at t
            new_wm = self.wm(t)
            if t == window_end:
                window_end, u = math.inf, 0.0
                if stuck:
                    stuck = False
                    switches.append((t, SLIP, x[0]))
            if stuck and new_wm != x[1]:  # the motor jumped away from the arm
                stuck = False
                direction = math.copysign(1.0, x[1] - new_wm)
                switches.append((t, SLIP, x[0]))
            elif not stuck and u > 0 and new_wm != wm:
                direction = math.copysign(1.0, x[1] - new_wm)
        return switches


def _mr_reference(scenario: MrScenario, strategy: str) -> ExactMr:
    law = scenario.damper_law()
    move = scenario.move
    return ExactMr(
        Jl=scenario.Jl,
        k=scenario.k,
        c=law.c_visc,
        c_yield=law.c_yield,
        t_move=move.move_start,
        t_ramp_end=move.move_start + move.move_time,
        speed=math.radians(move.move_deg) / move.move_time,
        u_on=scenario.damper.yield_stress_on,
        hold_window=None if strategy == "locked" else scenario.control.hold_window,
        arm_time=move.move_start + scenario.control.arm_delay,
        threshold=math.radians(scenario.control.crossing_hysteresis_deg),
    )


def _drake_switches(run):
    dense = DenseTrace(run.trace)
    slipping = dense.held("slipping")
    e_end = run.trace.columns["e"][dense.i1]
    out = []
    for i in range(1, slipping.size):
        if slipping[i] != slipping[i - 1]:
            out.append((dense.t1[i - 1], slipping[i], e_end[i - 1]))
    return out


@pytest.mark.parametrize("yield_stress", [5e3, 10e3])
@pytest.mark.parametrize("strategy", ["bang-bang", "locked"])
def test_mr_scenario_stick_intervals_match_the_exact_reference(strategy, yield_stress):
    scenario = make_scenario("mr", overrides=[f"yield_stress_on={yield_stress}", "duration=7"])
    run = simulate(scenario, strategy)
    assert run.status == "ok"
    expected = _mr_reference(scenario, strategy).run(7.0)
    got = _drake_switches(run)
    assert [s[1] for s in got] == [s[1] for s in expected], (got, expected)
    for (t, _, e), (t_ex, _, e_ex) in zip(got, expected, strict=True):
        # each witness event (crossing, window end, stop) is isolated to
        # 1e-8 s and the next ones inherit its error; measured <= 3e-8 s after
        # six events, so 1e-7 s and 1e-7 rad leave room without hiding a
        # misplaced event
        assert t == pytest.approx(t_ex, abs=1e-7)
        assert e == pytest.approx(e_ex, abs=1e-7)
    # the metrics' stick time (from the move start) and switch count agree
    t_move = scenario.move.move_start
    mode = STICK if strategy == "locked" else SLIP  # the mode from t = 0
    edges = [0.0] + [s[0] for s in expected] + [7.0]
    modes = [mode] + [s[1] for s in expected]
    stick = sum(
        max(0.0, b - max(a, t_move))
        for a, b, m in zip(edges[:-1], edges[1:], modes, strict=True)
        if m == STICK
    )
    assert run.metrics["stick_time_s"] == pytest.approx(stick, abs=1e-6)
    assert run.metrics["mode_switches"] == sum(1 for s in expected if s[0] >= t_move)


def test_mr_locked_keeps_the_arm_where_it_stops():
    """Field on throughout: the motor jumps away at the move (slip), the arm
    is dragged for 20 ms and then locks with the spring torque far below the
    yield torque: it never reaches the motor."""
    scenario = make_scenario("mr", overrides=["duration=4"])
    run = simulate(scenario, "locked")
    assert run.metrics["mode_switches"] == 2
    assert run.metrics["crossing_time_s"] is None
    e = run.trace.columns["e"]
    assert np.ptp(e[run.trace.time > 1.5]) == 0.0


def test_mr_bang_bang_locks_the_arm_for_a_while_then_moves_again():
    """The thesis' chapter 5 observation, at 10 kPa: after the first crossing
    the arm locks to the motor, and is released at the window's end."""
    scenario = make_scenario("mr", overrides=["duration=6"])
    run = simulate(scenario, "bang-bang")
    changes = _drake_switches(run)
    first_stick = next(c for c in changes if c[1] == STICK)
    release = next(c for c in changes if c[1] == SLIP and c[0] > first_stick[0])
    crossing = run.trace.crossing_times[run.trace.crossing_times > 1.2][0]
    assert release[0] == pytest.approx(crossing + scenario.control.hold_window, abs=1e-7)
    assert release[0] - first_stick[0] > 0.1  # locked for a while
    e = run.trace.columns["e"]
    after = run.trace.time > release[0] + 0.2
    assert np.ptp(e[after]) > 1e-3  # it moves again


# ---------------------------------------------------------------- linear limit


def test_zero_yield_mr_is_the_linear_viscous_oscillator():
    """Field off: Jl e'' + c e' + k e = 0 between the ramp's knots, and the
    motor's velocity jumps (-V at the start, +V at the end) kick e'."""
    scenario = make_scenario("mr", overrides=["duration=6"])
    law = scenario.damper_law()
    run = simulate(scenario, "passive")
    Jl, k, c = scenario.Jl, scenario.k, law.c_visc
    t0 = scenario.move.move_start
    t1 = t0 + scenario.move.move_time
    V = math.radians(scenario.move.move_deg) / scenario.move.move_time
    wn = math.sqrt(k / Jl)
    zeta = c / (2 * math.sqrt(k * Jl))
    wd = wn * math.sqrt(1 - zeta**2)

    def unit_velocity_response(tau):
        tau = np.maximum(tau, 0.0)
        return np.exp(-zeta * wn * tau) * np.sin(wd * tau) / wd

    dense = DenseTrace(run.trace)
    t = np.linspace(0.0, 6.0, 3001)
    expected = -V * unit_velocity_response(t - t0) + V * unit_velocity_response(t - t1)
    # 6 s of RK5 at accuracy 1e-6 on a 2 rad swing
    np.testing.assert_allclose(dense.value("e", t), expected, atol=2e-5)
    assert run.metrics["stick_time_s"] == 0.0
    assert run.metrics["mode_switches"] == 0


# ---------------------------------------------------------------- regularized friction


@dc.dataclass(frozen=True)
class RegularizedBingham(DamperLaw):
    """Smooth Bingham law ``Y*tanh(edot/eps) + c*edot``: no stick mode."""

    law: MrDamper
    eps: float
    command_name = "yield_stress"
    command_unit = "Pa"

    @property
    def command_range(self):
        return self.law.command_range

    @property
    def can_stick(self):
        return False

    def yield_torque(self, command):
        return 0.0 * command

    def viscous_coefficient(self, command):
        return self.law.viscous_coefficient(command)

    def static_limit(self, command):
        return 0.0 * command

    def slip_torque(self, edot, command, direction):
        # math.tanh for floats: a rejected trial step may hand it a NaN, and
        # numpy would warn; np.tanh for Drake's symbolic feedthrough analysis
        x = edot / self.eps
        with np.errstate(invalid="ignore"):
            smooth = math.tanh(x) if isinstance(x, float) else np.tanh(x)
        return self.law.yield_torque(command) * smooth + (
            self.law.viscous_coefficient(command) * edot
        )


def test_regularized_friction_converges_to_the_hybrid_model():
    law, command, e0, duration = MrDamper(), 200.0, 1.0, 8.0
    hybrid = rig(law, command, e0=e0, duration=duration)
    assert hybrid.stick_slip_switches()[-1][1] == STICK  # it locks within the run
    t = np.linspace(0.0, duration, 4001)
    reference = DenseTrace(hybrid.trace).value("x0", t)
    errors = []
    for eps in (1e-1, 1e-2, 1e-3):
        smooth = rig(RegularizedBingham(law, eps), command, e0=e0, duration=duration, max_step=0.01)
        errors.append(np.max(np.abs(DenseTrace(smooth.trace).value("x0", t) - reference)))
    # first order in eps: each decade divides the error by about ten
    assert errors[0] > errors[1] > errors[2]
    assert errors[1] / errors[2] > 5.0
    assert errors[2] < 2e-3


# ---------------------------------------------------------------- Jacobian


def _jacobian(plant, context, inputs):
    """d(xdot)/d(x, inputs...) through AutoDiffXd, mode taken from context."""
    ad = plant.ToAutoDiffXd()
    ctx = ad.CreateDefaultContext()
    ctx.SetTimeStateAndParametersFrom(context)
    x0 = context.get_continuous_state_vector().CopyToVector()
    values = [np.asarray(v, dtype=float) for _, v in inputs]
    xu = InitializeAutoDiff(np.concatenate([x0, *values]))[:, 0]
    n = x0.size
    ctx.SetContinuousState(xu[:n])
    offset = n
    for (port_name, _), v in zip(inputs, values, strict=True):
        ad.GetInputPort(port_name).FixValue(ctx, xu[offset : offset + v.size])
        offset += v.size
    xdot = ad.EvalTimeDerivatives(ctx).CopyToVector()
    return ExtractGradient(xdot)


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_slip_jacobian_through_autodiff_matches_the_analytic_one(direction):
    law, Jl, k, u = MrDamper(), 1.0, 2.0, 7000.0
    c, cy = law.c_visc, law.c_yield
    # prescribed: x = [e, wl], inputs u, tau_ext, [thm, wm, am]
    plant = SeaPlant(law, Jl, k)
    context = plant.CreateDefaultContext()
    context.SetContinuousState([0.3, 0.2 * direction])
    context.SetDiscreteState(0, [SLIP, direction])
    J = _jacobian(
        plant,
        context,
        [("damper_command", [u]), ("external_torque", [0.1]), ("motor_motion", [0.0, 0.0, 0.0])],
    )
    analytic = np.array(
        [
            [0.0, 1.0, 0.0, 0.0, 0.0, -1.0, 0.0],
            [-k / Jl, -c / Jl, -direction * cy / Jl, 1.0 / Jl, 0.0, c / Jl, 0.0],
        ]
    )
    np.testing.assert_allclose(J, analytic, rtol=1e-12, atol=1e-12)
    # two-inertia: x = [e, wl, thm, wm], inputs u, tau_ext, tau_motor
    Jm, bm = 0.4, 0.05
    plant2 = SeaPlant(law, Jl, k, Jm=Jm, bm=bm)
    context2 = plant2.CreateDefaultContext()
    context2.SetContinuousState([0.3, 0.2 * direction, 0.0, 0.0])
    context2.SetDiscreteState(0, [SLIP, direction])
    J2 = _jacobian(
        plant2,
        context2,
        [("damper_command", [u]), ("external_torque", [0.1]), ("motor_torque", [0.5])],
    )
    analytic2 = np.array(
        [
            [0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0],
            [-k / Jl, -c / Jl, 0.0, c / Jl, -direction * cy / Jl, 1.0 / Jl, 0.0],
            [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
            [k / Jm, c / Jm, 0.0, -(c + bm) / Jm, direction * cy / Jm, 0.0, 1.0 / Jm],
        ]
    )
    np.testing.assert_allclose(J2, analytic2, rtol=1e-12, atol=1e-12)


def test_stick_jacobian_is_the_locked_joint():
    law, Jl, k, Jm = MrDamper(), 1.0, 2.0, 0.4
    plant = SeaPlant(law, Jl, k, Jm=Jm)
    context = plant.CreateDefaultContext()
    context.SetContinuousState([0.3, 0.0, 0.0, 0.0])
    context.SetDiscreteState(0, [STICK, 0.0])
    J = _jacobian(
        plant,
        context,
        [("damper_command", [7000.0]), ("external_torque", [0.1]), ("motor_torque", [0.5])],
    )
    a = 1.0 / (Jl + Jm)  # both bodies accelerate together
    analytic = np.array(
        [
            [0, 0, 0, 0, 0, 0, 0],
            [0, 0, 0, 0, 0, a, a],
            [0, 0, 0, 1, 0, 0, 0],
            [0, 0, 0, 0, 0, a, a],
        ],
        dtype=float,
    )
    np.testing.assert_allclose(J, analytic, rtol=1e-12, atol=1e-12)


def test_plant_with_a_stick_mode_converts_to_symbolic_and_autodiff():
    plant = SeaPlant(MrDamper(), 1.0, 2.0)
    assert plant.ToSymbolic() is not None
    ad = plant.ToAutoDiffXd()
    ctx = ad.CreateDefaultContext()
    ad.get_damper_command_input_port().FixValue(ctx, [AutoDiffXd(1.0)])
    ad.get_external_torque_input_port().FixValue(ctx, [AutoDiffXd(0.0)])
    ad.get_motor_motion_input_port().FixValue(ctx, [AutoDiffXd(0.0)] * 3)
    assert ad.get_damper_torque_output_port().Eval(ctx).shape == (1,)


# ---------------------------------------------------------------- guards


@dc.dataclass(frozen=True)
class ClutchRuleDamper(DamperLaw):
    """MR damper with the thesis' clutch rule as its breakaway limit: below
    the sliding torque, so it can neither stick nor slip (docs/model.md §3.2, §4.1)."""

    law: MrDamper = dc.field(default_factory=MrDamper)
    command_name = "yield_stress"
    command_unit = "Pa"

    @property
    def command_range(self):
        return self.law.command_range

    @property
    def can_stick(self):
        return True

    def yield_torque(self, command):
        return self.law.yield_torque(command)

    def viscous_coefficient(self, command):
        return self.law.viscous_coefficient(command)

    def static_limit(self, command):
        return 0.9 * (2 / 3) * math.pi * self.law.R2**3 * self.law.clip_command(command)


def test_zeno_guard_stops_a_damper_that_can_neither_stick_nor_slip(monkeypatch):
    """Locked at 3 kPa: after the ramp the arm stops with the spring torque
    (~4 N·m) between this law's static limit (2.9 N·m) and its sliding
    torque (6.3 N·m)."""
    monkeypatch.setattr(MrScenario, "damper_law", lambda self: ClutchRuleDamper())
    scenario = make_scenario("mr", overrides=["duration=6", "yield_stress_on=3000"])
    run = simulate(scenario, "locked")
    assert run.status == "error"
    assert "Zeno" in run.error and "neither stick nor slip" in run.error
    assert run.trace.time[-1] < 6.0


def test_zeno_burst_counter_terminates():
    """Mode switches closer than ZENO_INTERVAL, ZENO_MAX_BURST times in a row."""
    plant = SeaPlant(MrDamper(), 1.0, 2.0)
    context = plant.CreateDefaultContext()
    plant.set_initial_state(context)
    state = context.get_mutable_state()
    statuses = []
    for i in range(ZENO_MAX_BURST + 1):
        statuses.append(plant._switch(context, state, SLIP if i % 2 else STICK, 0.0))
    assert statuses[-2].severity() == EventStatus.Severity.kSucceeded
    assert statuses[-1].severity() == EventStatus.Severity.kReachedTermination
    assert "Zeno" in statuses[-1].message()


def test_nan_command_stops_the_run_with_a_clear_message(monkeypatch):
    monkeypatch.setattr(MrScenario, "command_range", lambda self: (math.nan, math.nan))
    scenario = make_scenario("mr", overrides=["duration=2"])
    run = simulate(scenario, "passive")
    assert run.status == "error"
    assert "damper_command is NaN" in run.error
    with pytest.raises(DamperCommandError):
        rig(MrDamper(), math.nan, duration=0.1)


def test_command_out_of_range_on_the_port_is_clipped():
    law = MrDamper()
    high = rig(law, 1e9, e0=1.0, duration=0.5)
    top = rig(law, law.command_range[1], e0=1.0, duration=0.5)
    np.testing.assert_array_equal(high.column("tau_d"), top.column("tau_d"))


# ---------------------------------------------------------------- input timing


class SteppedTorque:
    """A motor torque that steps at ``t_step``, by a discrete or an
    unrestricted timed event (the project's convention is unrestricted)."""

    @staticmethod
    def make(value: float, t_step: float, discrete: bool):
        from pydrake.systems.framework import LeafSystem

        class Source(LeafSystem):
            def __init__(self):
                super().__init__()
                self._index = self.DeclareDiscreteState([0.0])
                self.DeclareStateOutputPort("torque", self._index)
                if discrete:
                    self.DeclarePeriodicDiscreteUpdateEvent(1e12, t_step, self._on_discrete)
                else:
                    self.DeclarePeriodicUnrestrictedUpdateEvent(1e12, t_step, self._on_unrestricted)

            def _on_discrete(self, context, discrete_state):
                discrete_state.get_mutable_vector(self._index).SetAtIndex(0, value)

            def _on_unrestricted(self, context, state):
                state.get_mutable_discrete_state(self._index).SetAtIndex(0, value)

        return Source()


def _two_inertia_step_run(discrete: bool):
    law, Fn, Jl, Jm, k = CaliperDamper(), 40.0, 1.0, 0.25, 2.0
    b = DiagramBuilder()
    plant = b.AddSystem(SeaPlant(law, Jl, k, Jm=Jm, energy_accounting=True))
    b.Connect(
        b.AddSystem(ConstantVectorSource([Fn])).get_output_port(),
        plant.get_damper_command_input_port(),
    )
    b.Connect(
        b.AddSystem(ConstantVectorSource([0.0])).get_output_port(),
        plant.get_external_torque_input_port(),
    )
    source = b.AddSystem(SteppedTorque.make(3.0, 0.5, discrete))
    b.Connect(source.get_output_port(), plant.get_motor_torque_input_port())
    groups = [
        plant.get_state_output_port(),
        plant.get_damper_torque_output_port(),
        plant.get_damper_mode_output_port(),
    ]
    names = [f"x{i}" for i in range(plant.num_continuous_states())] + [
        "tau_d",
        "slipping",
        "direction",
    ]
    mux = b.AddSystem(Multiplexer([g.size() for g in groups]))
    for i, g in enumerate(groups):
        b.Connect(g, mux.get_input_port(i))
    recorder = b.AddSystem(TraceRecorder(names, 1e-6))
    b.Connect(mux.get_output_port(), recorder.get_signals_input_port())
    b.Connect(plant.get_arm_motor_error_output_port(), recorder.get_arm_motor_error_input_port())
    simulator = Simulator(b.Build())
    ApplySimulatorConfig(
        SimulatorConfig(
            integration_scheme="runge_kutta5",
            max_step_size=0.05,
            accuracy=ACCURACY,
            use_error_control=True,
        ),
        simulator,
    )
    context = simulator.get_mutable_context()
    context.SetAccuracy(ACCURACY)
    simulator.get_mutable_integrator().set_target_accuracy(ACCURACY)
    plant.set_initial_state(plant.GetMyMutableContextFromRoot(context))
    simulator.Initialize()
    simulator.AdvanceTo(1.5)
    return Run(recorder.trace(), plant, simulator, None), law.static_limit(Fn)


def test_a_torque_stepped_by_a_discrete_event_still_breaks_the_damper_away():
    """Stuck at rest; the motor torque steps to 3 N·m at 0.5 s, so the
    holding torque becomes Jl*3/(Jl+Jm) = 2.4 N·m > T_s = 1.4 N·m. A source
    that steps with a *discrete* update changes after the plant's per-step
    check of that instant; the plant must slip anyway, never holding more
    than T_s, exactly like with the conventional unrestricted source."""
    discrete, limit = _two_inertia_step_run(discrete=True)
    conventional, _ = _two_inertia_step_run(discrete=False)
    for run in (discrete, conventional):
        assert np.max(np.abs(run.column("tau_d"))) <= limit + 1e-12
    first = conventional.stick_slip_switches()[0]
    assert first[1] == SLIP and first[0] == pytest.approx(0.5, abs=1e-12)
    # the discrete source's mode flag follows one step later (the next
    # per-step check), but the motion slips from 0.5 s in both runs
    late = discrete.stick_slip_switches()[0]
    assert late[1] == SLIP and 0.5 < late[0] <= 0.5 + 0.05
    t = np.linspace(0.0, 1.5, 301)
    np.testing.assert_allclose(
        DenseTrace(discrete.trace).value("x0", t),
        DenseTrace(conventional.trace).value("x0", t),
        atol=1e-6,
    )
