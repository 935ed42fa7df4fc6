"""The hysteretic Bouc-Wen MR law (Spencer et al. 1997), beyond the thesis."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from scipy.integrate import solve_ivp

from seacd_drake.metrics.trace import DenseTrace
from seacd_drake.scenarios import make_scenario
from seacd_drake.simulation.experiment import simulate
from seacd_drake.systems.dampers import BoucWenMrDamper, MrDamper
from seacd_drake.systems.plant import SeaPlant


def test_loading_branch_is_the_closed_form_tanh():
    """n = 2, A = 1: at constant edot > 0 from z = 0, dz/de = 1 - (z/z_y)^2,
    so z = z_y * tanh(e / z_y) whatever gamma_share."""
    for share in (0.5, 0.9):
        law = BoucWenMrDamper(yield_angle=0.02, gamma_share=share)
        sol = solve_ivp(
            lambda e, z, law=law: law.state_derivatives(1.0, 5e3, z),
            (0.0, 0.1),
            [0.0],
            rtol=1e-11,
            atol=1e-13,
            dense_output=True,
        )
        e = np.linspace(0.0, 0.1, 50)
        np.testing.assert_allclose(sol.sol(e)[0], 0.02 * np.tanh(e / 0.02), atol=1e-10)


def test_saturated_torque_is_the_bingham_slip_torque():
    law = BoucWenMrDamper(yield_angle=0.01)
    bingham = MrDamper()
    for u, edot in ((5e3, 0.3), (10e3, -2.0), (60e3, 1.0)):
        z_sat = math.copysign(law.yield_angle, edot)
        assert law.hysteretic_torque(edot, u, [z_sat]) == pytest.approx(
            bingham.slip_torque(edot, u, math.copysign(1.0, edot)), rel=1e-12
        )
    # unloading from saturation with gamma = beta is elastic: dz/de = 1
    assert law.state_derivatives(-1.0, 5e3, [0.01])[0] == pytest.approx(-1.0)


def test_law_is_scalar_generic():
    law = BoucWenMrDamper()
    z = AutoDiffXd(0.003, np.array([1.0, 0.0]))
    edot = AutoDiffXd(0.5, np.array([0.0, 1.0]))
    dz = law.state_derivatives(edot, 1e4, [z])[0]
    # d(z')/d(edot) at edot > 0: 1 - (gamma + beta) z^2 (z > 0, gamma = beta)
    expected = 1.0 - 0.003**2 / law.yield_angle**2
    assert dz.derivatives()[1] == pytest.approx(expected, rel=1e-12)
    plant = SeaPlant(law, 1.0, 2.0)
    assert plant.num_damper_states == 1
    assert plant.ToAutoDiffXd() is not None and plant.ToSymbolic() is not None


def test_bouc_wen_converges_to_the_bingham_stick_slip_damper():
    """As the yield deflection shrinks, the hysteretic damper tends to the
    rigid-plastic (Bingham) one with its stick mode."""
    overrides = ["duration=3", "yield_stress_on=10000"]
    bingham = simulate(make_scenario("mr", overrides=overrides), "locked")
    t = np.linspace(0.0, 3.0, 1501)
    reference = DenseTrace(bingham.trace).value("e", t)
    errors = []
    for deg in (2.0, 0.2):
        scenario = make_scenario(
            "mr", overrides=overrides + ["mr_model=bouc-wen", f"bouc_wen_yield_deg={deg}"]
        )
        run = simulate(scenario, "locked")
        assert run.status == "ok"
        assert "hysteresis_z" in run.trace.columns
        errors.append(np.max(np.abs(DenseTrace(run.trace).value("e", t) - reference)))
    # first order in the yield deflection z_y: a decade smaller, ~ten times
    # closer; the arm's offset is a few z_y (pre-yield deflection and its
    # elastic ringing on the pre-yield stiffness c_yield*u/z_y)
    assert errors[0] / errors[1] > 5.0
    assert errors[1] < 4 * math.radians(0.2)
