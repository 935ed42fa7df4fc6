"""The improved test bed's hardware fields against closed forms.

``motor_backdrivable = false``: the self-locking worm gear holds a constant
load torque exactly while unpowered, moves under drive as the first-order
closed form with its forward efficiency, and lowers an aiding load only
when the motor pushes with more than ``(f - 1) |load|``.
``testbed_damper = mr``: the yield stress follows the coil driver's
first-order step response at the 5 ms ticks and between them, and the
plant's damper makes the Bingham torque of that yield stress. Every
strategy runs briefly on every combination of the two fields.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from seacd_drake.scenarios import ConfigError, make_scenario
from seacd_drake.scenarios.testbed import GearmotorConfig
from seacd_drake.simulation.experiment import simulate
from seacd_drake.systems.gearmotor import (
    LOCKED,
    DcGearmotor,
    LinearDcGearmotor,
    SelfLockingGearmotor,
    WormGearParameters,
    make_gearmotor,
)

PARAMS = GearmotorConfig().parameters()
WORM = WormGearParameters(efficiency=0.4, holding_torque=10.0)


def _drive(motor, duty: float, load: float, duration: float, angle: float = 0.3):
    """Run ``motor`` alone at a constant duty and load torque: (state, mode or None)."""
    builder = DiagramBuilder()
    builder.AddSystem(motor)
    d = builder.AddSystem(ConstantVectorSource([duty]))
    tau = builder.AddSystem(ConstantVectorSource([load]))
    builder.Connect(d.get_output_port(), motor.get_duty_input_port())
    builder.Connect(tau.get_output_port(), motor.get_load_torque_input_port())
    simulator = Simulator(builder.Build())
    context = motor.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    motor.set_initial_state(context, angle)
    simulator.get_mutable_integrator().set_target_accuracy(1e-9)
    simulator.Initialize()
    simulator.AdvanceTo(duration)
    x = context.get_continuous_state_vector().CopyToVector()
    groups = context.num_discrete_state_groups()
    mode = context.get_discrete_state(0).value().copy() if groups else None
    return x, mode


def _current(motor, duty: float, angle: float, velocity: float) -> float:
    """The ``current`` output of ``motor`` alone at a state and a duty."""
    builder = DiagramBuilder()
    builder.AddSystem(motor)
    d = builder.AddSystem(ConstantVectorSource([duty]))
    tau = builder.AddSystem(ConstantVectorSource([0.0]))
    builder.Connect(d.get_output_port(), motor.get_duty_input_port())
    builder.Connect(tau.get_output_port(), motor.get_load_torque_input_port())
    diagram = builder.Build()
    root = diagram.CreateDefaultContext()
    context = motor.GetMyMutableContextFromRoot(root)
    motor.set_initial_state(context, angle, velocity)
    return float(motor.get_current_output_port().Eval(context)[0])


@pytest.mark.parametrize("duty, load", [(60.0, 0.4), (-35.0, -1.0), (150.0, 0.0), (0.0, 0.7)])
@pytest.mark.parametrize("make", [DcGearmotor, LinearDcGearmotor])
def test_back_drivable_gearmotor_follows_its_first_order_closed_form(make, duty, load):
    """Without Coulomb friction, from rest at a constant duty (clipped to
    ±100 %) and load: omega(t) = w (1 - exp(-t / tau)), w = (stall * duty/100 -
    load) / (b_emf + b), tau = J / (b_emf + b); the angle is its integral."""
    p = PARAMS
    assert p.coulomb_friction == 0.0
    damping = p.back_emf_damping + p.viscous
    w = (p.stall_torque * max(-1.0, min(1.0, duty / 100.0)) - load) / damping
    tau = p.inertia / damping
    t = 0.05
    x, _ = _drive(make(p), duty, load, t, angle=0.3)
    omega = w * (1.0 - math.exp(-t / tau))
    angle = 0.3 + w * (t - tau * (1.0 - math.exp(-t / tau)))
    assert x[1] == pytest.approx(omega, rel=1e-6, abs=1e-9)
    assert x[0] == pytest.approx(angle, rel=1e-6, abs=1e-9)


@pytest.mark.parametrize("duty, velocity", [(60.0, 2.0), (-100.0, -5.0), (130.0, 0.5)])
@pytest.mark.parametrize("make", [DcGearmotor, LinearDcGearmotor])
def test_gearmotor_current_is_the_armature_law(make, duty, velocity):
    """i = (duty/100 * V - N ke omega) / R, the duty clipped to ±100 %."""
    p = PARAMS
    volts = max(-1.0, min(1.0, duty / 100.0)) * p.supply_voltage
    expected = (volts - p.gear_ratio * p.torque_constant * velocity) / p.resistance
    assert _current(make(p), duty, 0.1, velocity) == pytest.approx(expected, rel=1e-12)


def test_the_test_bed_gearmotor_is_the_linear_one_without_coulomb_friction():
    assert isinstance(make_gearmotor(PARAMS), LinearDcGearmotor)
    rough = GearmotorConfig(gear_coulomb_friction=0.02).parameters()
    assert type(make_gearmotor(rough)) is DcGearmotor
    with pytest.raises(ValueError, match="coulomb_friction = 0.02 is out of range"):
        LinearDcGearmotor(rough)


@pytest.mark.parametrize("load", [1.5, -1.5, 9.9, -0.01])
def test_self_locking_gear_holds_a_constant_load_exactly(load):
    x, mode = _drive(SelfLockingGearmotor(PARAMS, WORM), 0.0, load, 1.0)
    assert x[0] == 0.3 and x[1] == 0.0  # not integrator accuracy: exactly
    assert mode[0] == LOCKED
    # the thesis' back-drivable gearmotor under the same load runs away
    x_free, _ = _drive(DcGearmotor(PARAMS), 0.0, load, 1.0)
    assert abs(x_free[0] - 0.3) > 1e-3


def test_self_locking_gear_slips_above_its_holding_torque():
    x, mode = _drive(SelfLockingGearmotor(PARAMS, WORM), 0.0, 10.1, 0.05)
    assert x[1] < 0.0 and mode[0] != LOCKED


def _closed_form(duty: float, load: float, t: float, eta: float):
    """Angle and speed of the driven gear from rest against a constant load
    (moving forward): ``J w' = K (V - K w) / R - b w - load / eta``."""
    K = PARAMS.gear_ratio * PARAMS.torque_constant
    V = duty / 100.0 * PARAMS.supply_voltage
    damping = K * K / PARAMS.resistance + PARAMS.viscous
    w_ss = (K * V / PARAMS.resistance - load / eta) / damping
    tau = PARAMS.inertia / damping
    w = w_ss * (1.0 - math.exp(-t / tau))
    angle = w_ss * (t - tau * (1.0 - math.exp(-t / tau)))
    return angle, w


@pytest.mark.parametrize("duty, load", [(50.0, 0.3), (100.0, 0.6), (-40.0, -0.2)])
def test_self_locking_gear_moves_when_driven_with_its_forward_efficiency(duty, load):
    x, mode = _drive(SelfLockingGearmotor(PARAMS, WORM), duty, load, 0.2)
    angle, w = _closed_form(duty, load, 0.2, WORM.efficiency)
    assert x[0] - 0.3 == pytest.approx(angle, rel=1e-6)
    assert x[1] == pytest.approx(w, rel=1e-6)
    assert mode[0] != LOCKED


def test_self_locking_gear_lowers_an_aiding_load_only_when_pushed():
    # The load pushes the output forward (load torque -1 N·m); a forward duty
    # moves it only once the motor's stall torque exceeds (f - 1) * 1 N·m.
    f = WORM.friction_ratio
    threshold = (f - 1.0) * 1.0 / PARAMS.stall_torque * 100.0  # percent duty
    x, mode = _drive(SelfLockingGearmotor(PARAMS, WORM), 0.95 * threshold, -1.0, 0.5)
    assert x[0] == 0.3 and mode[0] == LOCKED
    x, mode = _drive(SelfLockingGearmotor(PARAMS, WORM), 1.05 * threshold, -1.0, 0.5)
    assert x[0] > 0.3 + 1e-3 and mode[0] != LOCKED


def test_worm_fields_are_validated():
    with pytest.raises(ConfigError, match="worm_efficiency = 0.6 is out of range"):
        make_scenario("testbed", overrides=["worm_efficiency=0.6"])
    with pytest.raises(ConfigError, match="testbed_damper = 'eddy' is not accepted"):
        make_scenario("testbed", overrides=["testbed_damper=eddy"])
    with pytest.raises(ConfigError, match="coil_time_constant = -0.1 is out of range"):
        make_scenario("testbed", overrides=["coil_time_constant=-0.1"])
    with pytest.raises(ConfigError, match="R2 = 0.01 is out of range"):
        make_scenario("testbed", overrides=["R2=0.01"])
    with pytest.raises(
        ConfigError, match="servo_fault = 'stuck' is not accepted with testbed_damper = mr"
    ):
        make_scenario("testbed", overrides=["testbed_damper=mr", "servo_fault=stuck"])


def test_field_loss_on_the_mr_bench_drops_the_yield_stress_to_zero():
    # damper_fault field_loss: the coil circuit opens, no yield stress from then on
    scenario = make_scenario(
        "testbed",
        overrides=[
            "testbed_damper=mr",
            "duration=1.6",
            "damper_fault=field_loss",
            "damper_fault_time=1.2",
        ],
    )
    result = simulate(scenario, "locked")
    assert result.status == "ok", result.error
    t, trace = result.trace.time, result.trace
    assert np.all(trace["yield_stress"][t < 1.2] > 0.0)
    plant_input = np.where(t > 1.2)[0]
    assert plant_input.size and np.all(
        trace["damper_torque"][plant_input]
        == pytest.approx(
            scenario.damper_law().c_visc * (trace["wl"] - trace["wm"])[plant_input], abs=1e-9
        )
    )


# ---------------------------------------------------------------- MR damper on the bench


def _mr_run(strategy: str, *overrides: str):
    scenario = make_scenario("testbed", overrides=["testbed_damper=mr", "duration=1.6", *overrides])
    result = simulate(scenario, strategy)
    assert result.status == "ok", result.error
    return scenario, result


@pytest.mark.parametrize("time_constant", [0.010, 0.0023])
def test_mr_yield_stress_follows_the_coil_drivers_first_order_lag(time_constant):
    # trajectory-aware: the command steps to yield_stress_on at the tick
    # where its scheduled window opens and stays there through the move
    scenario, result = _mr_run("trajectory-aware", f"coil_time_constant={time_constant}")
    trace = result.trace
    on = scenario.mr.yield_stress_on
    t, sigma, command = trace.time, trace["yield_stress"], trace["command"]
    first = int(np.flatnonzero(command == on)[0])  # the record after the switch
    t_step = t[first]
    assert t_step == pytest.approx(scenario.move.move_start - scenario.control.pre_step_lead)
    off = np.flatnonzero(command[first:] != on)
    last = first + (int(off[0]) if off.size else command.size - first)
    assert t[last - 1] > t_step + 0.1  # the window holds the command for a while
    assert np.all(sigma[: first + 1] == 0.0)
    inside = np.zeros(t.size, dtype=bool)
    inside[first:last] = True
    expected = on * (1.0 - np.exp(-(t[inside] - t_step) / time_constant))
    assert sigma[inside] == pytest.approx(expected, rel=1e-9, abs=1e-9 * on)
    # at the 5 ms samples themselves
    ticks = t_step + 0.005 * np.arange(1, 20)
    at = np.interp(ticks, t, sigma)
    assert at == pytest.approx(on * (1.0 - np.exp(-(ticks - t_step) / time_constant)), rel=1e-6)


def test_mr_damper_on_the_bench_makes_the_bingham_torque_of_that_yield_stress():
    scenario, result = _mr_run("bang-bang", "duration=2.5")
    trace = result.trace
    law = scenario.damper_law()
    slipping = trace["slipping"] == 1.0
    assert slipping.any() and (~slipping).any()  # it sticks and it slips
    edot = trace["wl"] - trace["wm"]
    expected = trace["direction"] * law.c_yield * trace["yield_stress"] + law.c_visc * edot
    assert trace["damper_torque"][slipping] == pytest.approx(expected[slipping], rel=1e-9, abs=1e-9)
    # stuck, it holds at most the yield torque of the present yield stress
    # (1e-6 N·m: the breakaway's witness isolation; the worst seen is 2.4e-8)
    stuck = ~slipping
    assert np.all(
        np.abs(trace["damper_torque"][stuck]) <= law.c_yield * trace["yield_stress"][stuck] + 1e-6
    )


# ---------------------------------------------------------------- every combination


COMBINATIONS = [
    (damper, backdrivable) for damper in ("caliper", "mr") for backdrivable in ("true", "false")
]
STRATEGIES = ("passive", "locked", "bang-bang", "trajectory-aware", "mpc")


@pytest.mark.parametrize("strategy", STRATEGIES)
@pytest.mark.parametrize("damper, backdrivable", COMBINATIONS)
def test_every_strategy_runs_on_every_combination(damper, backdrivable, strategy):
    scenario = make_scenario(
        "testbed",
        overrides=[
            f"testbed_damper={damper}",
            f"motor_backdrivable={backdrivable}",
            "duration=1.5",
            "move_start=0.3",
        ],
    )
    result = simulate(scenario, strategy)
    assert result.status == "ok", result.error
    m = result.metrics
    # the arm is on its way to the 120 deg step (the self-locking gear, with
    # 40 % of the torque, is slower), and nothing is out of bounds
    assert 30.0 < math.degrees(result.trace["thl"][-1]) < 180.0
    assert 0.0 <= m["max_overshoot_deg"] < 120.0
    assert m["damper_energy_j"] >= -1e-9
    assert abs(m["energy_balance_error_j"]) < 1e-2
    assert 0.0 <= m["damping_effort_s"] <= 1.2 + 1e-9
    if strategy == "passive":
        assert m["damping_effort_s"] == 0.0
    if strategy == "locked":
        assert m["damping_effort_s"] == pytest.approx(1.2, abs=0.006)


@pytest.mark.parametrize("damper, backdrivable", COMBINATIONS)
def test_clipped_lqr_refuses_the_test_bed_with_one_line(damper, backdrivable):
    scenario = make_scenario(
        "testbed",
        overrides=[
            f"testbed_damper={damper}",
            f"motor_backdrivable={backdrivable}",
            "duration=1.5",
        ],
    )
    with pytest.raises(ValueError, match="cannot be linearized") as err:
        simulate(scenario, "clipped-lqr")
    assert "\n" not in str(err.value)


def test_on_the_bench_the_locked_worm_gear_does_not_move():
    # the SEA on the self-locking bench: the spring loads the gear while the
    # PID's duty is too small to drive it, and the gear locks again and again
    scenario = make_scenario("testbed", overrides=["motor_backdrivable=false", "duration=2.5"])
    result = simulate(scenario, "passive")
    assert result.status == "ok", result.error
    trace = result.trace
    locked = np.flatnonzero(trace["gear_moving"] == LOCKED)
    intervals = [
        i for i in np.split(locked, np.flatnonzero(np.diff(locked) != 1) + 1) if i.size > 1
    ]
    held = sum(trace.time[i[-1]] - trace.time[i[0]] for i in intervals)
    assert len(intervals) > 10 and held > 0.5
    # within a locked interval the output angle stays put (to the witness
    # isolation of a breakaway at its end: below 1e-9 rad)
    drift = max(np.ptp(trace["gear_angle"][i]) for i in intervals)
    assert drift < 1e-9
    # its speed is exactly 0 but in the record just before a breakaway event,
    # where the step ended inside the witness isolation (speeds of ~1e-6 rad/s)
    speed = trace["gear_velocity"][locked]
    assert np.count_nonzero(speed) <= len(intervals) and np.all(np.abs(speed) < 1e-5)
