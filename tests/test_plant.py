"""SeaPlant against its equations: Drake's Linearize and scalar conversion.

The bare plant (viscous damper: no stick mode; no energy counters) has
only continuous state, so ``pydrake.systems.primitives.Linearize`` applies
directly. Both forms are linearized at rest around an interior damper
command ``b`` (inside ``[b0, b0 + b_high]``, where the clip is smooth), one
input port at a time with the others fixed, and compared with the
Jacobians of docs/model.md §2 written out by hand.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from plant_inputs import fix_inputs
from pydrake.autodiffutils import AutoDiffXd
from pydrake.symbolic import Expression, Variable
from pydrake.systems.primitives import Linearize

from seacd_drake.systems.dampers import ViscousDamper
from seacd_drake.systems.plant import DamperCommandError, SeaPlant

Jl, k, Jm, bm = 5.0, 80.0, 0.7, 0.3
B0, B_HIGH = 2.0, 50.0
B = 20.0  # the command around which the plant is linearized
TIGHT = dict(rtol=1e-12, atol=1e-12)


def prescribed_plant():
    return SeaPlant(ViscousDamper(B0, B_HIGH), Jl, k)


def two_inertia_plant():
    return SeaPlant(ViscousDamper(B0, B_HIGH), Jl, k, Jm=Jm, bm=bm)


def linearize(plant, port):
    context = plant.CreateDefaultContext()
    context.SetContinuousState(np.zeros(plant.num_continuous_states()))
    fix_inputs(plant, context, B)
    return Linearize(
        plant,
        context,
        input_port_index=port.get_index(),
        output_port_index=plant.get_arm_motor_error_output_port().get_index(),
    )


def test_prescribed_linearization_is_the_analytic_one():
    plant = prescribed_plant()
    A = np.array([[0.0, 1.0], [-k / Jl, -B / Jl]])
    lin = {
        name: linearize(plant, port)
        for name, port in [
            ("command", plant.get_damper_command_input_port()),
            ("external", plant.get_external_torque_input_port()),
            ("motion", plant.get_motor_motion_input_port()),
        ]
    }
    for sys in lin.values():
        np.testing.assert_allclose(sys.A(), A, **TIGHT)
        np.testing.assert_allclose(sys.C(), np.eye(2), **TIGHT)  # [e, wl - wm]
    # At rest edot = 0, so the damper command has no first-order effect.
    np.testing.assert_allclose(lin["command"].B(), np.zeros((2, 1)), **TIGHT)
    np.testing.assert_allclose(lin["external"].B(), [[0.0], [1.0 / Jl]], **TIGHT)
    # motor_motion = [thm, wm, am]: e is integrated, so thm does not enter.
    np.testing.assert_allclose(lin["motion"].B(), [[0.0, -1.0, 0.0], [0.0, B / Jl, 0.0]], **TIGHT)
    np.testing.assert_allclose(lin["motion"].D(), [[0.0, 0.0, 0.0], [0.0, -1.0, 0.0]], **TIGHT)


def test_two_inertia_linearization_is_the_analytic_one():
    plant = two_inertia_plant()
    A = np.array(
        [
            [0.0, 1.0, 0.0, -1.0],
            [-k / Jl, -B / Jl, 0.0, B / Jl],
            [0.0, 0.0, 0.0, 1.0],
            [k / Jm, B / Jm, 0.0, -(B + bm) / Jm],
        ]
    )
    torque = linearize(plant, plant.get_motor_torque_input_port())
    external = linearize(plant, plant.get_external_torque_input_port())
    command = linearize(plant, plant.get_damper_command_input_port())
    for sys in (torque, external, command):
        np.testing.assert_allclose(sys.A(), A, **TIGHT)
        # arm_motor_error = [e, wl - wm]
        np.testing.assert_allclose(sys.C(), [[1, 0, 0, 0], [0, 1, 0, -1]], **TIGHT)
    np.testing.assert_allclose(torque.B(), [[0], [0], [0], [1 / Jm]], **TIGHT)
    np.testing.assert_allclose(external.B(), [[0], [1 / Jl], [0], [0]], **TIGHT)
    np.testing.assert_allclose(command.B(), np.zeros((4, 1)), **TIGHT)


def test_command_sensitivity_away_from_rest_is_minus_edot_over_jl():
    """Off rest the command matters: d(dwl/dt)/db = -edot/Jl (AutoDiffXd)."""
    plant = prescribed_plant().ToAutoDiffXd()
    context = plant.CreateDefaultContext()
    context.SetContinuousState([AutoDiffXd(0.1), AutoDiffXd(0.7)])
    wm = 0.2
    command = AutoDiffXd(B, np.array([1.0]))
    plant.get_damper_command_input_port().FixValue(context, [command])
    plant.get_external_torque_input_port().FixValue(context, [AutoDiffXd(0.0)])
    plant.get_motor_motion_input_port().FixValue(
        context, [AutoDiffXd(0.0), AutoDiffXd(wm), AutoDiffXd(0.0)]
    )
    dwl = plant.EvalTimeDerivatives(context).CopyToVector()[1]
    assert dwl.value() == pytest.approx((-k * 0.1 - B * (0.7 - wm)) / Jl, rel=1e-14)
    np.testing.assert_allclose(dwl.derivatives(), [-(0.7 - wm) / Jl], rtol=1e-14)


def test_symbolic_equations_are_model_md_section_1():
    plant = prescribed_plant().ToSymbolic()
    context = plant.CreateDefaultContext()
    e, wl, cmd, tau, thm, wm, am = (Variable(n) for n in ("e", "wl", "b", "tau", "thm", "wm", "am"))
    context.SetContinuousState([Expression(e), Expression(wl)])
    plant.get_damper_command_input_port().FixValue(context, [Expression(cmd)])
    plant.get_external_torque_input_port().FixValue(context, [Expression(tau)])
    plant.get_motor_motion_input_port().FixValue(
        context, [Expression(thm), Expression(wm), Expression(am)]
    )
    f = plant.EvalTimeDerivatives(context).CopyToVector()
    assert (f[0] - (wl - wm)).Expand().EqualTo(Expression(0.0))
    assert f[1].GetVariables().EqualTo((e + wl + cmd + tau + wm).GetVariables())
    # (thm and am do not enter: e is integrated, the motor is prescribed)
    rng = np.random.default_rng(7)
    for _ in range(20):
        values = dict(zip((e, wl, cmd, tau, wm), rng.uniform(-100, 100, 5), strict=True))
        b = min(max(values[cmd], B0), B0 + B_HIGH)  # the command the device realizes
        expected = (values[tau] - k * values[e] - b * (values[wl] - values[wm])) / Jl
        assert f[1].Evaluate(values) == pytest.approx(expected, rel=1e-13)


def test_two_inertia_symbolic_motor_equation_has_the_correct_friction_sign():
    """docs/model.md §2: the thesis writes +b*wm for the motor's own damping; the
    plant uses the physical sign, Jm*dwm/dt = tau_m - bm*wm + k*e + tau_d."""
    plant = two_inertia_plant().ToSymbolic()
    context = plant.CreateDefaultContext()
    e, wl, thm, wm, tau_m = (Variable(n) for n in ("e", "wl", "thm", "wm", "tau_m"))
    context.SetContinuousState([Expression(v) for v in (e, wl, thm, wm)])
    plant.get_damper_command_input_port().FixValue(context, [Expression(B)])
    plant.get_external_torque_input_port().FixValue(context, [Expression(0.0)])
    plant.get_motor_torque_input_port().FixValue(context, [Expression(tau_m)])
    f = plant.EvalTimeDerivatives(context).CopyToVector()
    expected = (tau_m - bm * wm + k * e + B * (wl - wm)) / Jm
    assert (f[3] - expected).Expand().EqualTo(Expression(0.0))
    assert (f[2] - wm).Expand().EqualTo(Expression(0.0))


@pytest.mark.parametrize(
    ("command", "realized"),
    [
        (-1e6, B0),
        (-5.0, B0),
        (B0, B0),
        (17.5, 17.5),
        (B0 + B_HIGH, B0 + B_HIGH),
        (1e9, B0 + B_HIGH),
        (math.inf, B0 + B_HIGH),
        (-math.inf, B0),
    ],
)
def test_the_damper_realizes_only_its_range_whatever_arrives(command, realized):
    plant = prescribed_plant()
    context = plant.CreateDefaultContext()
    edot = -1.5
    context.SetContinuousState([0.0, edot])
    fix_inputs(plant, context, command=command)
    torque = plant.get_damper_torque_output_port().Eval(context)[0]
    assert torque == pytest.approx(realized * edot, rel=1e-15)
    assert torque * edot >= 0.0  # it can only dissipate
    dwl = plant.EvalTimeDerivatives(context).CopyToVector()[1]
    assert dwl == pytest.approx(-realized * edot / Jl, rel=1e-15)


def test_a_nan_command_raises_damper_command_error():
    plant = prescribed_plant()
    context = plant.CreateDefaultContext()
    context.SetContinuousState([0.0, 1.0])
    fix_inputs(plant, context, command=math.nan)
    assert issubclass(DamperCommandError, ValueError)
    with pytest.raises(DamperCommandError, match="NaN"):
        plant.EvalTimeDerivatives(context)
    with pytest.raises(DamperCommandError):
        plant.get_damper_torque_output_port().Eval(context)


def test_energy_counters_integrate_the_power_flows():
    """With energy accounting the extra derivatives are the power flows:
    motor -(k e + tau_d) wm, damper tau_d edot, external tau_ext wl, 0."""
    plant = SeaPlant(ViscousDamper(B0, B_HIGH), Jl, k, energy_accounting=True)
    context = plant.CreateDefaultContext()
    e, wl, wm, tau = 0.3, -0.4, 1.1, 2.5
    context.SetContinuousState([e, wl, 0, 0, 0, 0])
    fix_inputs(plant, context, command=B, tau_ext=tau, motion=(0.0, wm, 0.0))
    xdot = plant.EvalTimeDerivatives(context).CopyToVector()
    tau_d = B * (wl - wm)
    np.testing.assert_allclose(
        xdot,
        [
            wl - wm,
            (tau - k * e - tau_d) / Jl,
            -(k * e + tau_d) * wm,
            tau_d * (wl - wm),
            tau * wl,
            0.0,
        ],
        rtol=1e-14,
    )
    assert xdot[3] >= 0.0
