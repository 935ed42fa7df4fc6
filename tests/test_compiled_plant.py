"""The compiled plant (:class:`CompiledSeaPlant`, C++ systems) against the
Python :class:`SeaPlant` it is derived from, the closed form of the ideal
scenario, and Drake's linearization at a command limit."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, InitializeAutoDiff

import seacd_drake.systems.plant as plant_module
from seacd_drake.analysis.closed_form import solve_scenario
from seacd_drake.scenarios import make_scenario
from seacd_drake.simulation.experiment import simulate
from seacd_drake.systems.dampers import BoucWenMrDamper, MrDamper, ViscousDamper
from seacd_drake.systems.plant import (
    CompiledSeaPlant,
    DamperCommandError,
    SeaPlant,
    make_plant,
)

Jl, k, Jm, bm = 5.0, 80.0, 0.8, 0.3
LAW = ViscousDamper(b0=1.0, b_high=10.0)
#: the same formula evaluated in another order (C++ expressions): round-off
ROUND_OFF = 1e-12


def _pair(**kw):
    return CompiledSeaPlant(LAW, Jl, k, **kw), SeaPlant(LAW, Jl, k, **kw)


def _everything(plant, x, command, tau_ext, motor):
    context = plant.CreateDefaultContext()
    context.SetContinuousState(x)
    plant.get_damper_command_input_port().FixValue(context, [command])
    plant.get_external_torque_input_port().FixValue(context, [tau_ext])
    if plant.prescribed:
        plant.get_motor_motion_input_port().FixValue(context, motor)
    else:
        plant.get_motor_torque_input_port().FixValue(context, motor[:1])
    values = [plant.EvalTimeDerivatives(context).CopyToVector()]
    values += [plant.get_output_port(i).Eval(context) for i in range(plant.num_output_ports())]
    return np.concatenate(values)


@pytest.mark.parametrize("form", [{}, {"Jm": Jm, "bm": bm}])
@pytest.mark.parametrize("energy", [False, True])
def test_derivatives_and_every_output_match_the_python_plant(form, energy):
    kw = dict(form, energy_accounting=energy, energy_unit=7.0)
    compiled, python = _pair(**kw)
    assert [compiled.get_output_port(i).get_name() for i in range(compiled.num_output_ports())] == [
        python.get_output_port(i).get_name() for i in range(python.num_output_ports())
    ]
    rng = np.random.default_rng(3)
    # commands inside the range, on both limits and beyond them (clipped)
    for command in (0.0, 1.0, 4.5, 11.0, 30.0, -2.0):
        x = rng.uniform(-2.0, 2.0, python.num_continuous_states())
        tau_ext, motor = rng.uniform(-5, 5), rng.uniform(-3, 3, 3)
        a = _everything(compiled, x, command, tau_ext, motor)
        b = _everything(python, x, command, tau_ext, motor)
        np.testing.assert_allclose(a, b, rtol=ROUND_OFF, atol=ROUND_OFF)


def test_feedthrough_is_exact_no_input_reaches_the_state_port():
    compiled, python = _pair(energy_accounting=True)
    names = [compiled.get_output_port(i).get_name() for i in range(compiled.num_output_ports())]
    state, error = names.index("state"), names.index("arm_motor_error")
    for i in range(compiled.num_input_ports()):
        assert not compiled.HasDirectFeedthrough(i, state)
        # the error [e, wl - wm] reads the motor motion only
        assert compiled.HasDirectFeedthrough(i, error) == (i == 2)
        # never more feedthrough than the Python plant declares
        for j in range(compiled.num_output_ports()):
            if compiled.HasDirectFeedthrough(i, j):
                assert python.HasDirectFeedthrough(i, j)


def test_autodiff_at_the_command_limit_gives_the_analytic_matrix():
    """Passive and bang-bang commands sit on a limit, where the symbolic
    derivative of a clip is NaN: the compiled plant clips upstream. (The
    converted plant is a plain Diagram: ports by name, no accessors.)"""
    compiled = CompiledSeaPlant(LAW, Jl, k).ToAutoDiffXd()
    context = compiled.CreateDefaultContext()
    context.SetContinuousState(InitializeAutoDiff(np.array([0.1, 0.7]))[:, 0])
    compiled.GetInputPort("damper_command").FixValue(context, [AutoDiffXd(LAW.b0)])
    compiled.GetInputPort("external_torque").FixValue(context, [AutoDiffXd(0.0)])
    compiled.GetInputPort("motor_motion").FixValue(context, [AutoDiffXd(0.0)] * 3)
    A = ExtractGradient(compiled.EvalTimeDerivatives(context).CopyToVector())
    np.testing.assert_allclose(A, [[0.0, 1.0], [-k / Jl, -LAW.b0 / Jl]], atol=1e-14)


def test_a_nan_command_is_rejected_with_the_python_plants_message():
    compiled = CompiledSeaPlant(LAW, Jl, k)
    context = compiled.CreateDefaultContext()
    context.SetTime(0.25)
    compiled.get_damper_command_input_port().FixValue(context, [math.nan])
    compiled.get_external_torque_input_port().FixValue(context, [0.0])
    compiled.get_motor_motion_input_port().FixValue(context, [0.0, 0.0, 0.0])
    with pytest.raises(DamperCommandError, match=r"damper_command is NaN at t = 0\.250000 s"):
        compiled.EvalTimeDerivatives(context)


def test_make_plant_compiles_only_smooth_laws():
    assert isinstance(make_plant(LAW, Jl, k), CompiledSeaPlant)
    assert isinstance(make_plant(MrDamper(), Jl, k), SeaPlant)  # sticks: modes, witnesses
    assert isinstance(make_plant(BoucWenMrDamper(), Jl, k), SeaPlant)  # |edot|: not polynomial
    with pytest.raises(ValueError, match="Jl = -1.0 is out of range"):
        make_plant(LAW, -1.0, k)


def test_ideal_bang_bang_is_the_same_run_with_either_plant(monkeypatch):
    """Same crossings (to the isolation window) and the same closed-form
    error with the compiled and the Python plant."""
    scenario = make_scenario("ideal", overrides=["duration=6"])
    exact = solve_scenario(scenario, "bang-bang")
    runs = {}
    for compiled in (True, False):
        monkeypatch.setattr(plant_module, "COMPILE_SMOOTH_PLANTS", compiled)
        runs[compiled] = simulate(scenario, "bang-bang")
    assert isinstance(runs[True].built.plant, CompiledSeaPlant)
    assert isinstance(runs[False].built.plant, SeaPlant)
    a, b = runs[True].trace, runs[False].trace
    window = 0.01 * scenario.simulation.accuracy
    np.testing.assert_allclose(a.crossing_times, b.crossing_times, rtol=0, atol=window)
    for trace in (a, b):
        keep = trace.time < 5.0
        err = np.max(np.abs(trace["e"][keep] - exact.e(trace.time[keep])))
        assert err < 1e-7  # both at the accuracy the benchmark measures (4.7e-8 rad)
    assert runs[True].metrics["energy_balance_error_j"] == pytest.approx(
        runs[False].metrics["energy_balance_error_j"], rel=1e-6
    )


@pytest.mark.parametrize(
    "overrides",
    [[], ["damper_fault=field_loss", "damper_fault_time=1.3"]],
    ids=["healthy", "field-loss"],
)
def test_damper_torque_rebuilt_after_the_run_is_the_plants_output(overrides):
    """The compiled plant's damper torque is not recorded but rebuilt from
    the recorded command and edot: at every sample it equals, bit for bit,
    the plant's own output port evaluated at that sample's state and inputs
    (a damper fault: the plant reads ``field``, not the strategy's command)."""
    scenario = make_scenario("ideal", overrides=["duration=3", *overrides])
    run = simulate(scenario, "clipped-lqr")
    plant = run.built.plant
    assert isinstance(plant, CompiledSeaPlant)
    trace = run.trace
    read = trace["field"] if "field" in trace.columns else trace["command"]
    if overrides:  # the fault makes the plant read something else
        assert np.any(trace["field"] != trace["command"])
    context = plant.CreateDefaultContext()
    plant.get_external_torque_input_port().FixValue(context, [0.0])
    rows = np.unique(np.linspace(0, trace.time.size - 1, 400).astype(int))
    for i in rows:
        # the energy counters do not enter the torque
        context.SetContinuousState([trace["e"][i], trace["wl"][i], 0.0, 0.0, 0.0, 0.0])
        plant.get_damper_command_input_port().FixValue(context, [read[i]])
        plant.get_motor_motion_input_port().FixValue(
            context, [trace["thm"][i], trace["wm"][i], trace["am"][i]]
        )
        assert plant.get_damper_torque_output_port().Eval(context)[0] == trace["damper_torque"][i]


def test_slip_torques_is_slip_torque_element_by_element():
    """The array form of a law's slip torque (default loop and the viscous
    law's numpy form) gives each scalar call's float exactly."""
    rng = np.random.default_rng(5)
    edot = rng.normal(0.0, 3.0, 200)
    command = rng.uniform(-5.0, 20.0, 200)  # below, inside and above the range
    mr = MrDamper()
    for law, commands in ((LAW, command), (mr, rng.uniform(0.0, mr.command_range[1], 200))):
        expected = [
            law.slip_torque(float(e), float(c), 0.0) for e, c in zip(edot, commands, strict=True)
        ]
        assert law.slip_torques(edot, commands).tolist() == expected
