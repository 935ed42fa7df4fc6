"""Faults selected in a scenario: each one injected, survived and reported.

Truth here is the plant's own law: after a fault the damper torque must
equal what the damper law makes for the command the fault leaves (a frozen
command, the released command), sample by sample, while the strategy's
recorded request differs (so no check is vacuous). A NaN command must stop
the run at the fault time with what was logged so far.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from seacd_cli import run_cli

from seacd_drake.experiment import simulate
from seacd_drake.faults import CommandFault
from seacd_drake.recording import STEP_END
from seacd_drake.scenarios import make_scenario

#: a torque recomputed from the same recorded doubles by the same formula
#: differs by round-off only
ROUND_OFF = 1e-12


def _after(run, t_fault):
    trace = run.trace
    keep = (trace.kind == STEP_END) & (trace.time > t_fault)
    return trace, keep


def test_nan_from_the_strategy_stops_the_run_at_the_fault_time():
    scenario = make_scenario("ideal", overrides=[
        "command_fault=nan", "command_fault_time=1.5", "duration=3"])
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
    scenario = make_scenario("mr", overrides=[
        "command_fault=nan", "command_fault_time=1.25", "field_lag=0.005", "duration=3"])
    run = simulate(scenario, "bang-bang")
    assert run.status == "error"
    assert "NaN" in run.error
    # The lag's state turns NaN during the first step after the fault; the
    # plant rejects it within that step.
    assert 1.25 <= run.stats["simulated_s"] <= 1.25 + scenario.simulation.max_step


def test_cli_reports_a_nan_fault_as_json_with_exit_3():
    proc = run_cli("run", "--scenario", "ideal", "--strategy", "bang-bang", "--json",
                   "--set", "command_fault=nan", "--set", "duration=3")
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
    scenario = make_scenario("ideal", overrides=[
        "command_fault=frozen", f"command_fault_time={t_fault}", "duration=4"])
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
    scenario = make_scenario(kind, overrides=[
        "damper_fault=field_loss", f"damper_fault_time={t_fault}", "duration=5"])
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
