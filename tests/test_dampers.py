"""Damper laws: formulas against independent quadrature, ranges, clipping,
scalar genericity (float, AutoDiffXd, Expression)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.symbolic import Expression, Variable
from scipy.integrate import quad

from seacd_drake.systems.dampers import BoucWenMrDamper, CaliperDamper, MrDamper, ViscousDamper

# ---- MR damper: the Bingham torque from first principles -------------------


def _bingham_face_torque(R1, R2, h, eta, tau_y, omega):
    """Torque of one shear face: integral of (tau_y + eta*r*omega/h) * r * 2 pi r dr."""
    value, _ = quad(lambda r: (tau_y + eta * r * omega / h) * r * 2 * math.pi * r, R1, R2)
    return value


def test_mr_table5_coefficients_match_quadrature():
    law = MrDamper()  # thesis table 5
    one_face_yield = _bingham_face_torque(0.02, 0.08, 0.2e-3, 0.0, 1.0, 0.0)
    one_face_visc = _bingham_face_torque(0.02, 0.08, 0.2e-3, 0.280, 0.0, 1.0)
    assert law.c_yield == pytest.approx(2 * one_face_yield, rel=1e-12)
    assert law.c_visc == pytest.approx(2 * one_face_visc, rel=1e-12)
    # the table-5 numbers, written out: 2*(2/3)*pi*(0.08^3 - 0.02^3), etc.
    assert law.c_yield == pytest.approx(2 * 2 / 3 * math.pi * 5.04e-4, rel=1e-12)
    assert law.c_visc == pytest.approx(2 * math.pi * 0.28 * 4.08e-5 / 4e-4, rel=1e-12)


@pytest.mark.parametrize("tau_y", [0.0, 5e3, 10e3, 60e3])
@pytest.mark.parametrize("edot", [-3.0, -0.01, 0.5, 20.0])
def test_mr_slip_torque_is_the_bingham_integral(tau_y, edot):
    law = MrDamper()
    direction = math.copysign(1.0, edot)
    expected = direction * 2 * _bingham_face_torque(0.02, 0.08, 0.2e-3, 0.28, tau_y, abs(edot))
    assert law.slip_torque(edot, tau_y, direction) == pytest.approx(expected, rel=1e-10)
    assert law.slip_torque(edot, tau_y, direction) * edot >= 0.0  # dissipative


def test_mr_static_limit_is_the_yield_term_so_torque_is_continuous_at_breakaway():
    law = MrDamper()
    for tau_y in (0.0, 5e3, 10e3, 60e3):
        assert law.static_limit(tau_y) == law.yield_torque(tau_y)
        # slip torque tends to the static limit as edot -> 0+
        assert law.slip_torque(1e-12, tau_y, 1.0) == pytest.approx(law.static_limit(tau_y))


def test_mr_command_is_clipped_to_the_fluid_range():
    law = MrDamper()
    assert law.command_range == (0.0, 60e3)
    assert law.yield_torque(1e6) == law.yield_torque(60e3)
    assert law.yield_torque(-5.0) == 0.0
    assert law.static_limit(-5.0) == 0.0
    assert law.can_stick


def test_mr_zero_field_is_the_viscous_damper_with_c_visc():
    mr = MrDamper()
    visc = ViscousDamper(mr.c_visc, 0.0)
    for edot in (-2.0, 0.3, 7.0):
        direction = math.copysign(1.0, edot)
        assert mr.slip_torque(edot, 0.0, direction) == pytest.approx(
            visc.slip_torque(edot, mr.c_visc, 0.0), rel=1e-14
        )
    assert mr.static_limit(0.0) == 0.0


@pytest.mark.parametrize(
    "field, value",
    [
        ("R1", -0.01),
        ("R2", 0.01),
        ("h", 0.0),
        ("n", 0),
        ("eta", -1.0),
        ("yield_stress_max", float("nan")),
        ("R2", float("inf")),
    ],
)
def test_mr_rejects_bad_geometry(field, value):
    with pytest.raises(ValueError, match=field):
        MrDamper(**{field: value})


def test_mr_torque_bounds():
    law = MrDamper()
    low, high = law.torque_bounds(2.0)
    assert low == pytest.approx(law.c_visc * 2.0)
    assert high == pytest.approx(law.c_yield * 60e3 + law.c_visc * 2.0)


# ---- caliper: Coulomb ------------------------------------------------------


def test_caliper_kinetic_and_static_torques():
    law = CaliperDamper(mu_k=0.3, mu_s=0.45, r_eff=0.06, Fn_max=500.0)
    assert law.command_range == (0.0, 500.0)
    assert law.can_stick
    assert law.yield_torque(200.0) == pytest.approx(0.3 * 200.0 * 0.06)
    assert law.static_limit(200.0) == pytest.approx(0.45 * 200.0 * 0.06)
    assert law.viscous_coefficient(200.0) == 0.0
    # the torque drops at breakaway: static > kinetic for any positive force
    assert law.static_limit(1.0) > law.yield_torque(1.0)
    # Coulomb: independent of speed, against edot
    assert law.slip_torque(5.0, 200.0, 1.0) == law.slip_torque(0.1, 200.0, 1.0)
    assert law.slip_torque(-5.0, 200.0, -1.0) == -law.yield_torque(200.0)
    # clipped
    assert law.yield_torque(900.0) == law.yield_torque(500.0)
    assert law.static_limit(-3.0) == 0.0


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"mu_k": 0.5, "mu_s": 0.5}, "mu_s"),
        ({"mu_k": 0.5, "mu_s": 0.4}, "mu_s"),
        ({"mu_k": 0.0}, "mu_k"),
        ({"r_eff": -0.1}, "r_eff"),
        ({"Fn_max": -1.0}, "Fn_max"),
    ],
)
def test_caliper_rejects_bad_parameters(kwargs, field):
    with pytest.raises(ValueError, match=field):
        CaliperDamper(**kwargs)


# ---- scalar genericity -----------------------------------------------------

LAWS = [MrDamper(), CaliperDamper(), ViscousDamper(2.0, 10.0)]


@pytest.mark.parametrize("law", LAWS, ids=lambda law: type(law).__name__)
def test_laws_take_autodiff_and_carry_the_derivative(law):
    low, high = law.command_range
    command = 0.5 * (low + high)
    u = AutoDiffXd(command, np.array([1.0, 0.0]))
    v = AutoDiffXd(0.7, np.array([0.0, 1.0]))
    torque = law.slip_torque(v, u, 1.0)
    assert isinstance(torque, AutoDiffXd)
    assert torque.value() == pytest.approx(law.slip_torque(0.7, command, 1.0))
    # central differences as the independent truth
    d = 1e-6 * max(1.0, command)

    def torque_at(speed, u):
        return law.slip_torque(speed, u, 1.0)

    du = (torque_at(0.7, command + d) - torque_at(0.7, command - d)) / (2 * d)
    dv = (torque_at(0.7 + 1e-6, command) - torque_at(0.7 - 1e-6, command)) / 2e-6
    np.testing.assert_allclose(torque.derivatives(), [du, dv], rtol=1e-6, atol=1e-9)
    assert isinstance(law.static_limit(u), AutoDiffXd)
    # a clipped command has zero derivative (Drake may drop it to an empty gradient)
    clipped = law.yield_torque(AutoDiffXd(high + 1.0, np.array([1.0, 0.0])))
    assert clipped.value() == pytest.approx(law.yield_torque(high))
    assert not np.any(clipped.derivatives())


@pytest.mark.parametrize("law", LAWS, ids=lambda law: type(law).__name__)
def test_laws_take_symbolic_expressions(law):
    u, v = Variable("u"), Variable("v")
    low, high = law.command_range
    command = 0.5 * (low + high)
    torque = law.slip_torque(Expression(v), Expression(u), 1.0)
    assert isinstance(torque, Expression)
    value = torque.Evaluate({u: command, v: 0.7})
    assert value == pytest.approx(law.slip_torque(0.7, command, 1.0))
    limit = law.static_limit(Expression(u)).Evaluate({u: high + 10.0})
    assert limit == pytest.approx(law.static_limit(high))


# ---- pinned by mutation testing (benchmarks/mutation.py) -------------------


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: ViscousDamper(-1.0, 1.0), "b0 = -1.0 is out of range: accepted >= 0"),
        (lambda: ViscousDamper(1.0, -1.0), "b_high = -1.0 is out of range: accepted >= 0"),
        (lambda: MrDamper(R1=-0.001), "R1 = -0.001 is out of range: accepted >= 0"),
        (lambda: MrDamper(R2=0.02), "R2 = 0.02 is out of range: accepted > 0.02"),
        (lambda: MrDamper(h=0.0), "h = 0.0 is out of range: accepted > 0"),
        (lambda: MrDamper(n=0), "n = 0 is out of range: accepted > 0"),
        (lambda: MrDamper(eta=-1.0), "eta = -1.0 is out of range: accepted >= 0"),
        (
            lambda: MrDamper(yield_stress_max=-1.0),
            "yield_stress_max = -1.0 is out of range: accepted >= 0",
        ),
        (lambda: CaliperDamper(mu_k=0.0), "mu_k = 0.0 is out of range: accepted > 0"),
        (lambda: CaliperDamper(mu_s=0.4), "mu_s = 0.4 is out of range: accepted > 0.4"),
        (lambda: CaliperDamper(r_eff=0.0), "r_eff = 0.0 is out of range: accepted > 0"),
        (lambda: CaliperDamper(Fn_max=-1.0), "Fn_max = -1.0 is out of range: accepted >= 0"),
    ],
)
def test_a_bad_parameter_is_one_line_naming_it_and_its_range(make, message):
    with pytest.raises(ValueError) as err:
        make()
    assert str(err.value) == message


def test_the_edges_of_the_accepted_ranges_are_accepted():
    """``>= 0`` admits 0 and ``> 0`` admits any positive value, e.g. 0.5."""
    assert ViscousDamper(0.0, 0.0).command_range == (0.0, 0.0)
    assert MrDamper(R1=0.0).c_yield == pytest.approx(2 * (2 / 3) * math.pi * 0.080**3)
    assert MrDamper(n=1).c_yield == pytest.approx(MrDamper().c_yield / 2)
    assert MrDamper(yield_stress_max=0.5).command_range == (0.0, 0.5)
    assert CaliperDamper(Fn_max=0.5).command_range == (0.0, 0.5)


def test_zero_parts_at_a_zero_command_and_no_own_state():
    """The parts a law lacks are 0 at every command, 0 included; a law with
    no hysteresis has no state and says so by name when asked for it."""
    viscous, caliper = ViscousDamper(0.0, 3.0), CaliperDamper()
    assert viscous.yield_torque(0.0) == 0.0 and viscous.static_limit(0.0) == 0.0
    assert caliper.viscous_coefficient(0.0) == 0.0
    assert viscous.initial_state() == []
    with pytest.raises(NotImplementedError, match="^ViscousDamper has no hysteretic state$"):
        viscous.hysteretic_torque(1.0, 1.0, [])
    with pytest.raises(NotImplementedError, match="^CaliperDamper has no hysteretic state$"):
        caliper.state_derivatives(1.0, 1.0, [])


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"yield_angle": 0.0}, "yield_angle = 0.0 is out of range: accepted > 0"),
        ({"n": 0.5}, "n = 0.5 is out of range: accepted >= 1"),
        ({"gamma_share": -0.1}, "gamma_share = -0.1 is out of range: accepted >= 0"),
        ({"gamma_share": 1.5}, "gamma_share = 1.5 is out of range: accepted <= 1"),
    ],
)
def test_bouc_wen_bad_parameter_is_one_line(kwargs, message):
    with pytest.raises(ValueError) as err:
        BoucWenMrDamper(**kwargs)
    assert str(err.value) == message


def test_bouc_wen_parts_are_the_bingham_laws_and_its_evolution_law_the_closed_form():
    """Edges accepted (n = 1.5, gamma_share = 1); no static limit at any
    command; yield and slip torques are the Bingham law's; for n = 3
    z' = edot - gamma |edot| z |z|^2 - beta edot |z|^3."""
    BoucWenMrDamper(n=1.5, gamma_share=1.0)
    law = BoucWenMrDamper(n=3.0, gamma_share=0.3, yield_angle=0.02)
    bingham = law.bingham
    assert law.static_limit(0.0) == 0.0 and law.static_limit(5e3) == 0.0
    assert law.yield_torque(7e3) == bingham.yield_torque(7e3)
    assert law.slip_torque(-0.7, 7e3, -1.0) == bingham.slip_torque(-0.7, 7e3, -1.0)
    total = 1.0 / 0.02**3
    gamma, beta = 0.3 * total, 0.7 * total
    z, edot = -0.013, 0.4
    expected = edot - gamma * abs(edot) * z * abs(z) ** 2 - beta * edot * abs(z) ** 3
    assert law.state_derivatives(edot, 1e3, [z])[0] == pytest.approx(expected, rel=1e-13)


def test_slip_torques_is_slip_torque_element_by_element():
    """The array form of a law's slip torque (the default loop and the viscous
    law's numpy form: the compiled plant's damper torque column is rebuilt
    with it after a run) gives each scalar call's float exactly, in the
    shape of its input, from float or integer arrays and from lists."""
    rng = np.random.default_rng(5)
    edot = rng.normal(0.0, 3.0, 200)
    command = rng.uniform(-5.0, 20.0, 200)  # below, inside and above the range
    viscous, mr = ViscousDamper(b0=1.0, b_high=10.0), MrDamper()
    caliper = CaliperDamper()
    cases = (
        (viscous, command),
        (mr, rng.uniform(0.0, mr.command_range[1], 200)),
        (caliper, rng.uniform(*caliper.command_range, 200)),
    )
    for law, commands in cases:
        expected = [
            float(law.slip_torque(float(e), float(c), 0.0))
            for e, c in zip(edot, commands, strict=True)
        ]
        got = law.slip_torques(edot, commands)
        assert got.dtype == np.float64 and got.tolist() == expected
        grid = law.slip_torques(edot.reshape(20, 10), commands.reshape(20, 10))
        assert grid.shape == (20, 10) and grid.ravel().tolist() == expected
        ints = law.slip_torques(np.array([-3, 0, 2]), np.array([4, 7, 30]))
        assert ints.dtype == np.float64
        assert ints.tolist() == [
            float(law.slip_torque(float(e), float(c), 0.0)) for e, c in ((-3, 4), (0, 7), (2, 30))
        ]
        assert law.slip_torques(list(edot[:5]), list(commands[:5])).tolist() == expected[:5]
        with pytest.raises(ValueError):
            law.slip_torques(edot[:3], commands[:4])  # one command for each rate
