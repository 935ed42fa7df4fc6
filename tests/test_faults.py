"""Faults selected in a scenario: each one injected, survived and reported.

Truth here is the plant's own law: after a fault the damper torque must
equal what the damper law makes for the command the fault leaves (a frozen
command, the released command), sample by sample, while the strategy's
recorded request differs (so no check is vacuous). A NaN command must stop
the run at the fault time with what was logged so far.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from seacd_cli import run_cli

from seacd_drake.scenarios import make_scenario
from seacd_drake.simulation.experiment import simulate
from seacd_drake.systems.faults import CommandFault, EncoderFault, FailingQp
from seacd_drake.systems.recording import STEP_END

#: a torque recomputed from the same recorded doubles by the same formula
#: differs by round-off only
ROUND_OFF = 1e-12


def _after(run, t_fault):
    trace = run.trace
    keep = (trace.kind == STEP_END) & (trace.time > t_fault)
    return trace, keep


def test_nan_from_the_strategy_stops_the_run_at_the_fault_time():
    scenario = make_scenario(
        "ideal", overrides=["command_fault=nan", "command_fault_time=1.5", "duration=3"]
    )
    run = simulate(scenario, "bang-bang")
    assert run.status == "error"
    assert "damper_command is NaN at t = 1.500000 s" in run.error
    assert run.stats["simulated_s"] == pytest.approx(1.5, abs=1e-12)
    trace = run.trace
    # What was logged so far is kept: the whole run up to the fault.
    assert trace.time[0] == 0.0 and trace.time[-1] == pytest.approx(1.5, abs=1e-12)
    assert np.all(np.isfinite(trace["e"]))
    # The metrics of the part that ran exist (the first crossing is at ~0.39 s).
    assert run.metrics["crossing_time_s"] == pytest.approx(0.3907, abs=1e-3)
    assert run.metrics["ringing_time_s"] is None  # still ringing when it stopped


def test_nan_passes_a_field_lag_and_is_still_rejected():
    scenario = make_scenario(
        "mr",
        overrides=["command_fault=nan", "command_fault_time=1.25", "field_lag=0.005", "duration=3"],
    )
    run = simulate(scenario, "bang-bang")
    assert run.status == "error"
    assert "NaN" in run.error
    # The lag's state turns NaN during the first step after the fault; the
    # plant rejects it within that step.
    assert 1.25 <= run.stats["simulated_s"] <= 1.25 + scenario.simulation.max_step


def test_cli_reports_a_nan_fault_as_json_with_exit_3():
    proc = run_cli(
        "run",
        "--scenario",
        "ideal",
        "--strategy",
        "bang-bang",
        "--json",
        "--set",
        "command_fault=nan",
        "--set",
        "duration=3",
    )
    assert proc.returncode == 3, proc.stderr
    assert "Traceback" not in proc.stderr
    out = json.loads(proc.stdout, parse_constant=lambda c: pytest.fail(f"JSON has {c}"))
    assert out["status"] == "error"
    assert "damper_command is NaN at t = 1.500000 s" in out["error"]
    assert out["simulated_s"] == pytest.approx(1.5)
    assert "seacd: run failed: damper_command is NaN" in proc.stderr


def test_frozen_strategy_keeps_the_command_it_had():
    # The first crossing (~1.39 s) opens a 0.4 s window: at 1.5 s the command
    # is high, and the frozen fault keeps it high after the window closes.
    t_fault = 1.5
    scenario = make_scenario(
        "ideal", overrides=["command_fault=frozen", f"command_fault_time={t_fault}", "duration=4"]
    )
    run = simulate(scenario, "bang-bang")
    assert run.status == "ok", run.error
    trace, keep = _after(run, t_fault)
    b0, b_high = scenario.damper.b0, scenario.damper.b_high
    expected = (b0 + b_high) * trace["edot"][keep]
    assert np.allclose(trace["damper_torque"][keep], expected, rtol=ROUND_OFF, atol=ROUND_OFF)
    # the strategy itself went low again: the fault, not the strategy, holds it
    assert np.any(trace["command"][keep] == b0)


@pytest.mark.parametrize("kind", ["ideal", "mr"])
def test_field_loss_makes_the_damper_ignore_its_command(kind):
    t_fault = 1.3
    scenario = make_scenario(
        kind, overrides=["damper_fault=field_loss", f"damper_fault_time={t_fault}", "duration=5"]
    )
    run = simulate(scenario, "bang-bang")
    assert run.status == "ok", run.error
    trace, keep = _after(run, t_fault)
    law = scenario.damper_law()
    low, high = scenario.command_range()
    # released: the viscous coefficient of the low command, no yield part
    expected = float(law.viscous_coefficient(low)) * trace["edot"][keep]
    assert float(law.yield_torque(low)) == 0.0
    assert np.allclose(trace["damper_torque"][keep], expected, rtol=ROUND_OFF, atol=ROUND_OFF)
    # the strategy asked for damping after the fault, and did not get it
    assert np.any(trace["command"][keep] == high)
    if "slipping" in trace.columns:  # nothing holds the arm any more
        assert np.all(trace["slipping"][keep] == 1.0)
    healthy = simulate(make_scenario(kind, overrides=["duration=5"]), "bang-bang")
    assert run.metrics["max_overshoot_deg"] > healthy.metrics["max_overshoot_deg"]


def test_no_fault_selected_wires_the_healthy_diagram():
    from seacd_drake.diagrams import build

    healthy = build(make_scenario("ideal"), "bang-bang")
    names = [s.get_name() for s in healthy.diagram.GetSystems()]
    assert "command_fault" not in names
    faulty = build(make_scenario("ideal", overrides=["damper_fault=field_loss"]), "bang-bang")
    assert "command_fault" in [s.get_name() for s in faulty.diagram.GetSystems()]


def test_command_fault_system_rejects_unknown_faults():
    with pytest.raises(ValueError, match="command_fault = 'boom'"):
        CommandFault("boom", 1.0, "none", 1.0, 0.0)
    with pytest.raises(ValueError, match="damper_fault = 'boom'"):
        CommandFault("none", 1.0, "boom", 1.0, 0.0)


# ---------------------------------------------------------------- test bed


class _TickReader(LeafSystem):
    """Reads ``reading`` at every tick into its state, as the PID does."""

    def __init__(self, period):
        super().__init__()
        self._port = self.DeclareVectorInputPort("reading", BasicVector(1))
        self.reads: list[tuple[float, float]] = []
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._on_tick)

    def _on_tick(self, context, state):
        self.reads.append((context.get_time(), self._port.Eval(context)[0]))


class _Clock(LeafSystem):
    """Outputs the time: a reading that changes at every tick."""

    def __init__(self):
        super().__init__()
        self.DeclareVectorOutputPort(
            "t", BasicVector(1), lambda c, out: out.SetAtIndex(0, c.get_time())
        )


def _read_through(fault, period=0.005, duration=2.0):
    builder = DiagramBuilder()
    clock = builder.AddSystem(_Clock())
    builder.AddSystem(fault)
    reader = builder.AddSystem(_TickReader(period))
    builder.Connect(clock.get_output_port(), fault.get_reading_input_port())
    builder.Connect(fault.get_reading_output_port(), reader.get_input_port())
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(duration)
    t, value = np.array(reader.reads).T
    return t, value


def test_encoder_dropout_holds_the_last_value_at_the_drop_rate():
    start, rate = 0.5, 0.3
    t, value = _read_through(EncoderFault("dropout", start, 0.005, dropout_rate=rate, seed=3))
    before, after = t < start, t >= start
    np.testing.assert_array_equal(value[before], t[before])  # healthy: the live reading
    live = value[after] == t[after]
    held = ~live
    # a lost sample repeats what the reader got at the previous tick
    np.testing.assert_array_equal(value[after][held], np.roll(value, 1)[after][held])
    # binomial count of drops within 4 standard deviations
    n = after.sum()
    assert abs(held.sum() - rate * n) < 4 * math.sqrt(n * rate * (1 - rate))


def test_stuck_encoder_keeps_its_value_from_the_fault_time():
    start = 0.5
    t, value = _read_through(EncoderFault("stuck", start, 0.005))
    np.testing.assert_array_equal(value[t < start], t[t < start])
    assert np.all(value[t >= start] == pytest.approx(start, abs=1e-12))


def test_noise_fault_adds_seeded_gaussian_noise():
    start, std = 0.5, 0.01
    t, value = _read_through(EncoderFault("noise", start, 0.005, noise_std=std, seed=1))
    noise = (value - t)[t >= start]
    n = noise.size
    assert abs(noise.mean()) < 4 * std / math.sqrt(n)
    assert abs(noise.std() / std - 1) < 4 / math.sqrt(2 * n)
    again = _read_through(EncoderFault("noise", start, 0.005, noise_std=std, seed=1))[1]
    np.testing.assert_array_equal(value, again)


TESTBED = ["duration=3"]


def _testbed(*overrides, strategy="bang-bang"):
    return simulate(make_scenario("testbed", overrides=[*TESTBED, *overrides]), strategy)


def test_testbed_nan_command_is_rejected_by_the_servo():
    run = _testbed("command_fault=nan", "command_fault_time=1.5")
    assert run.status == "error"
    assert "lever_command is NaN" in run.error
    frame = make_scenario("testbed").servo.servo_frame_period
    assert 1.5 <= run.stats["simulated_s"] <= 1.5 + frame  # at the servo's next frame


def test_testbed_stuck_arm_encoder_is_what_the_bench_logs():
    t_fault = 1.2
    run = _testbed("sensor_fault=stuck", f"sensor_fault_time={t_fault}")
    assert run.status == "ok", run.error
    s = run.trace.samples
    after = s["t"] > t_fault
    assert np.all(s["arm_reading"][after] == s["arm_reading"][after][0])
    # while the arm itself moves on
    thl = run.trace["thl"][run.trace.time > t_fault]
    assert np.ptp(thl) > math.radians(1.0)


@pytest.fixture(scope="module")
def healthy_testbed():
    return _testbed()


@pytest.mark.parametrize("fault", ["noise", "dropout"])
def test_testbed_sensor_faults_change_the_run_only_after_the_fault(fault, healthy_testbed):
    t_fault = 1.2
    healthy = healthy_testbed
    faulty = _testbed(f"sensor_fault={fault}", f"sensor_fault_time={t_fault}")
    assert faulty.status == "ok", faulty.error
    a, b = healthy.trace.samples, faulty.trace.samples
    before = a["t"] < t_fault
    np.testing.assert_array_equal(a["arm_reading"][before], b["arm_reading"][before])
    assert np.any(a["arm_reading"][~before] != b["arm_reading"][~before])


def test_testbed_stuck_servo_freezes_the_caliper_force():
    t_fault = 1.2
    run = _testbed("servo_fault=stuck", f"servo_fault_time={t_fault}")
    assert run.status == "ok", run.error
    trace, keep = _after(run, t_fault)
    law = make_scenario("testbed").damper_law()
    stuck_force = trace["normal_force"][np.searchsorted(trace.time, t_fault)]
    slipping = keep & (trace["slipping"] > 0.5)
    expected = float(law.yield_torque(stuck_force)) * trace["direction"][slipping]
    np.testing.assert_allclose(trace["damper_torque"][slipping], expected, rtol=ROUND_OFF)
    assert np.ptp(trace["normal_force"][keep]) > 0  # the servo itself kept moving


def test_testbed_saturating_driver_limits_the_delivered_duty():
    limit = 30.0
    scenario = make_scenario(
        "testbed", overrides=[*TESTBED, "driver_fault=saturation", f"driver_duty_limit={limit}"]
    )
    run = simulate(scenario, "bang-bang")
    assert run.status == "ok", run.error
    trace = run.trace
    ends = trace.kind == STEP_END
    g = scenario.gearmotor
    emf = g.torque_constant * g.gear_ratio
    delivered = np.clip(trace["duty"][ends], -limit, limit)
    expected = (
        delivered * g.supply_voltage / 100 - emf * trace["gear_velocity"][ends]
    ) / g.armature_resistance
    np.testing.assert_allclose(trace["current"][ends], expected, rtol=1e-9, atol=1e-12)
    assert np.max(np.abs(trace["duty"])) > limit  # the PID asked for more


# ---------------------------------------------------------------- controller


def test_failing_qp_solves_are_survived_and_counted_as_fallbacks():
    run = simulate(
        make_scenario("mr", overrides=["duration=2", "qp_fault=fail", "qp_failure_rate=0.5"]), "mpc"
    )
    assert run.status == "ok", run.error
    qp = run.built.strategy.qp
    assert isinstance(qp, FailingQp) and qp.solves > 100
    # every injected failure took the fallback, and nothing else did
    assert run.summary()["mpc_fallbacks"] == qp.injected
    n = qp.solves
    assert abs(qp.injected - 0.5 * n) < 4 * math.sqrt(n * 0.25)


def test_an_exhausted_iteration_budget_falls_back_and_is_counted():
    healthy = simulate(make_scenario("mr", overrides=["duration=2"]), "mpc")
    starved = simulate(make_scenario("mr", overrides=["duration=2", "max_iter=1"]), "mpc")
    assert healthy.status == starved.status == "ok"
    assert healthy.summary()["mpc_fallbacks"] == 0
    assert starved.summary()["mpc_fallbacks"] > 0.5 * starved.summary()["mpc_solving_updates"]
