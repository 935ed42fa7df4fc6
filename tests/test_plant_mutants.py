"""SeaPlant's body where the other plant tests left changes unseen.

Each test pins something ``benchmarks/plant_mutation.py`` found no test
pinning: the accepted parameter ranges, the initial stick/slip mode, the
return values of the public helpers, and the dynamics written out by hand
from docs/model.md (the two equations of motion, the stuck motion of the
two-inertia form, the power flows and stored energies).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from plant_inputs import fix_inputs

from seacd_drake.systems.dampers import (
    BoucWenMrDamper,
    CaliperDamper,
    DamperLaw,
    MrDamper,
    ViscousDamper,
)
from seacd_drake.systems.plant import SLIP, STICK, SeaPlant

Jl, k, Jm, bm = 5.0, 80.0, 0.7, 0.3
B0, B_HIGH = 2.0, 50.0


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(energy_unit=-1.0), "energy_unit = -1.0 is out of range: accepted > 0 J"),
        (dict(energy_unit=math.inf), "energy_unit = inf is out of range: accepted > 0 J"),
        (dict(energy_unit=0.0), "energy_unit = 0.0 is out of range: accepted > 0 J"),
        (dict(Jl=-1.0), "Jl = -1.0 is out of range: accepted > 0"),
        (dict(Jl=math.inf), "Jl = inf is out of range: accepted > 0"),
        (dict(k=0.0), "k = 0.0 is out of range: accepted > 0"),
        (dict(Jm=-1.0), "Jm = -1.0 is out of range: accepted > 0"),
        (dict(Jm=math.inf), "Jm = inf is out of range: accepted > 0"),
        (dict(Jm=0.0), "Jm = 0.0 is out of range: accepted > 0"),
        (dict(bm=-1.0), "bm = -1.0 is out of range: accepted >= 0"),
        (dict(bm=math.inf), "bm = inf is out of range: accepted >= 0"),
    ],
    ids=lambda v: "-".join(f"{a}={b}" for a, b in v.items()) if isinstance(v, dict) else "",
)
def test_parameters_out_of_range_are_refused_by_name(kwargs: dict, message: str) -> None:
    """Every parameter outside its documented range, finite or not."""
    args = dict(Jl=Jl, k=k) | kwargs
    with pytest.raises(ValueError) as err:
        SeaPlant(ViscousDamper(B0, B_HIGH), **args)
    assert str(err.value) == message


def test_edge_values_of_the_ranges_are_accepted() -> None:
    """``bm = 0`` is inside ``>= 0``; tiny positive values inside ``> 0``."""
    plant = SeaPlant(
        ViscousDamper(B0, B_HIGH), 1e-300, 1e-300, Jm=1e-300, bm=0.0, energy_unit=1e-300
    )
    assert plant.bm == 0.0 and plant.energy_unit == 1e-300


def test_initial_state_is_stuck_with_no_direction() -> None:
    """``set_initial_state``: stuck (0) with direction 0, as a stick switch writes."""
    for Jm_ in (None, Jm):
        plant = SeaPlant(MrDamper(), Jl, k, Jm=Jm_)
        context = plant.CreateDefaultContext()
        plant.set_initial_state(context, e=0.1)
        mode = plant.get_damper_mode_output_port().Eval(context)
        assert list(mode) == [STICK, 0.0]
        assert plant.is_stuck(context) is True
        plant.set_slip_mode(context, -1.0)
        assert list(plant.get_damper_mode_output_port().Eval(context)) == [SLIP, -1.0]
        assert plant.is_stuck(context) is False


def test_a_plant_that_cannot_stick_is_never_stuck() -> None:
    plant = SeaPlant(ViscousDamper(B0, B_HIGH), Jl, k)
    context = plant.CreateDefaultContext()
    assert plant.is_stuck(context) is False
    assert plant.get_damper_mode_output_port() is None


@pytest.mark.parametrize("two_inertia", [False, True], ids=["prescribed", "two-inertia"])
def test_stored_energy_is_the_kinetic_and_spring_energy(two_inertia: bool) -> None:
    """``stored_energy = [Jl wl^2 / 2, Jm wm^2 / 2 (0 when prescribed), k e^2 / 2]``."""
    e, wl, wm = 0.3, -0.4, 1.1
    if two_inertia:
        plant = SeaPlant(ViscousDamper(B0, B_HIGH), Jl, k, Jm=Jm, bm=bm)
        context = plant.CreateDefaultContext()
        context.SetContinuousState([e, wl, 0.2, wm])
        fix_inputs(plant, context, 20.0)
        motor = 0.5 * Jm * wm**2
    else:
        plant = SeaPlant(ViscousDamper(B0, B_HIGH), Jl, k)
        context = plant.CreateDefaultContext()
        context.SetContinuousState([e, wl])
        fix_inputs(plant, context, 20.0, motion=(0.2, wm, 0.0))
        motor = 0.0
    stored = plant.get_stored_energy_output_port().Eval(context)
    np.testing.assert_allclose(
        stored, [0.5 * Jl * wl**2, motor, 0.5 * k * e**2], rtol=1e-15, atol=0.0
    )
    if not two_inertia:  # the prescribed motor's kinetic energy is not stored, at any wm
        fix_inputs(plant, context, 20.0, motion=(0.2, 0.0, 0.0))
        assert list(plant.get_stored_energy_output_port().Eval(context))[1] == 0.0


def _mode_derivatives(plant, x, command, tau_ext, motion, tau_m, stuck: bool) -> np.ndarray:
    """The double plant's derivatives with the mode set by hand."""
    context = plant.CreateDefaultContext()
    plant.set_initial_state(context)
    context.SetContinuousState(x)
    fix_inputs(plant, context, command, tau_ext, motion, tau_m)
    if not stuck:
        plant.set_slip_mode(context, 1.0)
    return plant.EvalTimeDerivatives(context).CopyToVector()


@pytest.mark.parametrize("two_inertia", [False, True], ids=["prescribed", "two-inertia"])
def test_a_symbolic_mode_selects_each_modes_derivatives(two_inertia: bool) -> None:
    """With the mode a symbolic variable (Drake's feedthrough analysis), the
    derivatives are ``if_then_else(mode == STICK, stuck, slipping)``: each
    substituted mode gives the double plant's derivatives in that mode."""
    from pydrake.symbolic import Expression, Variable

    law = MrDamper()
    command = 0.5 * law.command_range[1]
    x = [0.01, 0.3] if not two_inertia else [0.01, 0.3, 0.0, -0.2]
    motion, tau_m = (0.0, -0.2, 0.7), 0.4
    plant = SeaPlant(law, Jl, k, Jm=Jm if two_inertia else None, bm=bm)
    symbolic = plant.ToSymbolic()
    context = symbolic.CreateDefaultContext()
    s = Variable("s")
    context.SetDiscreteState(0, [Expression(s), Expression(1.0)])
    context.SetContinuousState([Expression(v) for v in x])
    fix_inputs(
        symbolic,
        context,
        Expression(command),
        Expression(1.5),
        [Expression(v) for v in motion],
        Expression(tau_m),
    )
    f = symbolic.EvalTimeDerivatives(context).CopyToVector()
    for mode, stuck in ((STICK, True), (SLIP, False)):
        got = [fi.Evaluate({s: mode}) for fi in f]
        want = _mode_derivatives(plant, x, command, 1.5, motion, tau_m, stuck)
        np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-14)
    tau_d = symbolic.get_damper_torque_output_port().Eval(context)[0]
    stuck_tau = tau_d.Evaluate({s: STICK})
    slip_tau = tau_d.Evaluate({s: SLIP})
    numeric = plant.CreateDefaultContext()
    plant.set_initial_state(numeric)
    numeric.SetContinuousState(x)
    fix_inputs(plant, numeric, command, 1.5, motion, tau_m)
    assert stuck_tau == pytest.approx(plant.holding_torque(numeric), rel=1e-14)
    plant.set_slip_mode(numeric, 1.0)
    assert slip_tau == pytest.approx(
        plant.get_damper_torque_output_port().Eval(numeric)[0], rel=1e-14
    )
    assert abs(stuck_tau - slip_tau) > 1.0
    stuck_f = _mode_derivatives(plant, x, command, 1.5, motion, tau_m, True)
    slip_f = _mode_derivatives(plant, x, command, 1.5, motion, tau_m, False)
    assert abs(stuck_f[1] - slip_f[1]) > 1.0  # the two modes differ where compared


class _HalfLimitFriction(DamperLaw):
    """Coulomb friction whose static limit is half its sliding torque."""

    command_name = "force"
    command_unit = "N"

    @property
    def command_range(self) -> tuple[float, float]:
        return (0.0, 10.0)

    @property
    def can_stick(self) -> bool:
        return True

    def yield_torque(self, command):
        return self.clip_command(command)

    def viscous_coefficient(self, command):
        return 0.0 * command

    def static_limit(self, command):
        return 0.5 * self.clip_command(command)


def _simulate(plant, duration: float, command: float, *, tau_ext: float = 0.0, **initial):
    """The plant alone, inputs fixed (motor at rest or without torque)."""
    from pydrake.systems.analysis import Simulator

    simulator = Simulator(plant)
    context = simulator.get_mutable_context()
    fix_inputs(plant, context, command, tau_ext)
    plant.set_initial_state(context, **initial)
    integrator = simulator.get_mutable_integrator()
    context.SetAccuracy(1e-10)
    integrator.set_target_accuracy(1e-10)
    integrator.set_maximum_step_size(0.01)
    simulator.Initialize()
    status = simulator.AdvanceTo(duration)
    return simulator, context, status


def test_an_open_caliper_is_the_free_oscillator_and_locates_no_stop() -> None:
    """Caliper open (no kinetic nor static torque): ``e = e0 cos(w t)``, and
    the stop witness stays positive, so no stick/slip event ever fires."""
    plant = SeaPlant(CaliperDamper(), 1.0, 2.0)
    simulator, context, status = _simulate(plant, 5.0, 0.0, e=0.2)
    assert status.reason() == status.ReturnReason.kReachedBoundaryTime
    w = math.sqrt(2.0)
    x = context.get_continuous_state_vector().CopyToVector()
    np.testing.assert_allclose(x, [0.2 * math.cos(5 * w), -0.2 * w * math.sin(5 * w)], atol=1e-7)
    assert simulator.get_num_unrestricted_updates() == 0


def test_a_stick_keeps_the_two_bodies_momentum() -> None:
    """Two-inertia, no motor or external torque: the arm slides on the free
    motor until the caliper grips, then both move at ``Jl wl0 / (Jl + Jm)``
    (momentum kept by the projection onto ``edot = 0``) and stay stuck."""
    Jl_, Jm_, wl0 = 1.0, 0.5, 1.0
    plant = SeaPlant(CaliperDamper(), Jl_, 2.0, Jm=Jm_, energy_accounting=True)
    simulator, context, status = _simulate(plant, 1.0, 200.0, wl=wl0)
    assert status.reason() == status.ReturnReason.kReachedBoundaryTime
    x = context.get_continuous_state_vector().CopyToVector()
    common = Jl_ * wl0 / (Jl_ + Jm_)
    assert list(plant.get_damper_mode_output_port().Eval(context)) == [STICK, 0.0]
    np.testing.assert_allclose([x[1], x[3]], [common, common], rtol=1e-9)
    assert simulator.get_num_unrestricted_updates() == 1  # the one stop


def test_a_load_beyond_the_sliding_torque_slips_even_with_a_low_static_limit() -> None:
    """Static limit 0.5, sliding torque 1, a load of 3 from rest: the damper
    slips (it is not the can-neither-stick-nor-slip gap), and
    ``Jl e'' = 3 - k e - 1`` gives ``e = (2 / k)(1 - cos(w t))``."""
    plant = SeaPlant(_HalfLimitFriction(), 1.0, 2.0)
    _, context, status = _simulate(plant, 1.5, 1.0, tau_ext=3.0)
    assert status.reason() == status.ReturnReason.kReachedBoundaryTime
    w = math.sqrt(2.0)
    x = context.get_continuous_state_vector().CopyToVector()
    np.testing.assert_allclose(x, [1.0 - math.cos(1.5 * w), w * math.sin(1.5 * w)], atol=1e-7)
    assert list(plant.get_damper_mode_output_port().Eval(context)) == [SLIP, 1.0]


def test_a_stale_direction_is_corrected_even_when_the_slip_is_slow() -> None:
    """Slipping in +1 while ``edot = -1e-6`` (below the stop tolerance, no
    switch at this instant), caliper open: the per-step check sets the
    direction to ``sign(edot) = -1`` at the first step, and it stays so."""
    from pydrake.systems.analysis import Simulator

    plant = SeaPlant(CaliperDamper(), 1.0, 2.0)
    simulator = Simulator(plant)
    context = simulator.get_mutable_context()
    fix_inputs(plant, context, 0.0)
    plant.set_initial_state(context, wl=-1e-6)
    plant.set_slip_mode(context, 1.0)
    simulator.Initialize()
    simulator.AdvanceTo(0.05)
    assert list(plant.get_damper_mode_output_port().Eval(context)) == [SLIP, -1.0]
    assert plant.get_arm_motor_error_output_port().Eval(context)[1] < 0.0


def test_a_hysteretic_laws_state_starts_last_at_its_initial_value() -> None:
    law = BoucWenMrDamper()
    plant = SeaPlant(law, Jl, k, energy_accounting=True)
    context = plant.CreateDefaultContext()
    plant.set_initial_state(context, e=0.1, wl=-0.2)
    x = context.get_continuous_state_vector().CopyToVector()
    assert list(x) == [0.1, -0.2, 0.0, 0.0, 0.0, 0.0, *law.initial_state()]


@pytest.mark.parametrize("two_inertia", [False, True], ids=["prescribed", "two-inertia"])
def test_joint_state_and_energy_outputs_are_the_state_in_their_units(two_inertia: bool) -> None:
    """``joint_state = [thm + e, wl, thm, wm]``; ``energy`` = counters x energy_unit."""
    e, wl, thm, wm = 0.3, -0.4, 0.7, 1.1
    unit = 4.0
    law = ViscousDamper(B0, B_HIGH)
    if two_inertia:
        plant = SeaPlant(law, Jl, k, Jm=Jm, energy_accounting=True, energy_unit=unit)
        physical = [e, wl, thm, wm]
    else:
        plant = SeaPlant(law, Jl, k, energy_accounting=True, energy_unit=unit)
        physical = [e, wl]
    context = plant.CreateDefaultContext()
    context.SetContinuousState(physical + [1.0, 2.0, 3.0, 5.0])
    fix_inputs(plant, context, 20.0, motion=(thm, wm, 0.0))
    joint = plant.get_joint_state_output_port().Eval(context)
    np.testing.assert_allclose(joint, [thm + e, wl, thm, wm], rtol=1e-15, atol=0.0)
    energy = plant.get_energy_output_port().Eval(context)
    assert list(energy) == [4.0, 8.0, 12.0, 20.0]


def _exact_caliper() -> CaliperDamper:
    """Binary-exact torques at command 8: kinetic 1.0, static limit 2.0 N·m."""
    return CaliperDamper(mu_k=0.25, mu_s=0.5, r_eff=0.5, Fn_max=10.0)


def test_a_load_exactly_at_the_static_limit_is_held() -> None:
    """Holding torque equal to the static limit (2.0 = 2.0): the damper holds,
    in the derivatives and over a run (docs: it sticks within the limit)."""
    plant = SeaPlant(_exact_caliper(), 1.0, 2.0)
    context = plant.CreateDefaultContext()
    plant.set_initial_state(context)
    fix_inputs(plant, context, 8.0, tau_ext=2.0)
    assert list(plant.EvalTimeDerivatives(context).CopyToVector()) == [0.0, 0.0]
    assert plant.get_damper_torque_output_port().Eval(context)[0] == 2.0
    _, context, status = _simulate(plant, 0.5, 8.0, tau_ext=2.0)
    assert status.reason() == status.ReturnReason.kReachedBoundaryTime
    assert list(context.get_continuous_state_vector().CopyToVector()) == [0.0, 0.0]
    assert plant.is_stuck(context) is True


def test_the_default_initial_state_is_rest() -> None:
    for Jm_ in (None, Jm):
        plant = SeaPlant(ViscousDamper(B0, B_HIGH), Jl, k, Jm=Jm_, energy_accounting=True)
        context = plant.CreateDefaultContext()
        context.SetContinuousState(np.ones(plant.num_continuous_states()))
        plant.set_initial_state(context)
        assert not context.get_continuous_state_vector().CopyToVector().any()


def test_a_damper_that_cannot_hold_is_not_stuck_even_without_a_direction() -> None:
    """Caliper open at rest, no load: the per-step check makes it slip with
    direction sign(0) = 0 (there is no holding capacity), not stuck; closed
    on the arm at rest, it grips."""
    plant = SeaPlant(CaliperDamper(), 1.0, 2.0)
    simulator, context, status = _simulate(plant, 0.1, 0.0)
    assert status.reason() == status.ReturnReason.kReachedBoundaryTime
    assert list(plant.get_damper_mode_output_port().Eval(context)) == [SLIP, 0.0]
    assert plant.is_stuck(context) is False
    # closing the caliper on the arm at rest grips it
    fix_inputs(plant, context, 200.0)
    status = simulator.AdvanceTo(0.3)
    assert status.reason() == status.ReturnReason.kReachedBoundaryTime
    assert list(plant.get_damper_mode_output_port().Eval(context)) == [STICK, 0.0]
    assert list(context.get_continuous_state_vector().CopyToVector()) == [0.0, 0.0]


class _ZeroStaticFriction(_HalfLimitFriction):
    """Coulomb friction with no static limit: it never sticks."""

    def static_limit(self, command):
        return 0.0 * command


def test_a_law_without_static_limit_reverses_at_the_exact_stop() -> None:
    """Friction 0.2 N·m, no static limit, ``e0 = 1``, ``k = 2``, ``Jl = 1``:
    ``e = 0.1 + 0.9 cos(wt)`` to the stop at ``t1 = pi / w`` (e = -0.8), where
    the slip reverses (load 1.6 > 0.2): ``e = -0.1 - 0.7 cos(w (t - t1))``."""
    w = math.sqrt(2.0)
    t1 = math.pi / w
    plant = SeaPlant(_ZeroStaticFriction(), 1.0, 2.0)
    _, context, status = _simulate(plant, 1.5 * t1, 0.2, e=1.0)
    assert status.reason() == status.ReturnReason.kReachedBoundaryTime
    x = context.get_continuous_state_vector().CopyToVector()
    np.testing.assert_allclose(x, [-0.1, 0.7 * w], atol=1e-7)
    assert list(plant.get_damper_mode_output_port().Eval(context)) == [SLIP, 1.0]


@pytest.mark.parametrize("law", [_exact_caliper(), _HalfLimitFriction()], ids=["caliper", "half"])
def test_a_slip_at_rest_without_load_sticks_at_the_first_step(law: DamperLaw) -> None:
    """Put in slip at rest with no load (holding torque 0, inside any positive
    static limit): the per-step check sticks it, direction 0, and it stays
    at rest; a law whose static limit is below its sliding torque too."""
    from pydrake.systems.analysis import Simulator

    plant = SeaPlant(law, 1.0, 2.0)
    simulator = Simulator(plant)
    context = simulator.get_mutable_context()
    fix_inputs(plant, context, 8.0)
    plant.set_initial_state(context)
    plant.set_slip_mode(context, 1.0)
    simulator.Initialize()
    status = simulator.AdvanceTo(0.1)
    assert status.reason() == status.ReturnReason.kReachedBoundaryTime
    assert list(plant.get_damper_mode_output_port().Eval(context)) == [STICK, 0.0]
    assert list(context.get_continuous_state_vector().CopyToVector()) == [0.0, 0.0]


def _two_inertia_at(unit: float = 4.0):
    """A two-inertia viscous plant with counters, off rest, inputs fixed."""
    plant = SeaPlant(
        ViscousDamper(B0, B_HIGH), Jl, k, Jm=Jm, bm=bm, energy_accounting=True, energy_unit=unit
    )
    context = plant.CreateDefaultContext()
    context.SetContinuousState([0.3, -0.4, 0.7, 1.1, 0.0, 0.0, 0.0, 0.0])
    fix_inputs(plant, context, 20.0, tau_ext=2.5, tau_m=-1.5)
    return plant, context


def test_two_inertia_power_flows_and_counters_in_their_unit() -> None:
    """Motor ``tau_m wm``, damper ``tau_d edot``, external ``tau_ext wl``,
    friction ``bm wm^2``: the power output in W, the counters' rates in
    units of ``energy_unit``; and the equations of motion of docs/model.md."""
    plant, context = _two_inertia_at(4.0)
    e, wl, wm, tau_ext, tau_m = 0.3, -0.4, 1.1, 2.5, -1.5
    tau_d = 20.0 * (wl - wm)
    power = [tau_m * wm, tau_d * (wl - wm), tau_ext * wl, bm * wm * wm]
    np.testing.assert_allclose(plant.get_power_output_port().Eval(context), power, rtol=1e-15)
    xdot = plant.EvalTimeDerivatives(context).CopyToVector()
    want = [
        wl - wm,
        (tau_ext - k * e - tau_d) / Jl,
        wm,
        (tau_m - bm * wm + k * e + tau_d) / Jm,
        *(p / 4.0 for p in power),
    ]
    np.testing.assert_allclose(xdot, want, rtol=1e-14)


def test_holding_torque_at_a_common_velocity_is_the_stuck_pair_s_balance() -> None:
    """Stuck at common velocity ``w``, the pair accelerates at
    ``a = (tau_m - bm w + tau_ext) / (Jl + Jm)``; the damper holds
    ``tau_ext - k e - Jl a``."""
    plant, context = _two_inertia_at()
    w = 0.6
    a = (-1.5 - bm * w + 2.5) / (Jl + Jm)
    assert plant.holding_torque(context, w) == pytest.approx(2.5 - k * 0.3 - Jl * a, rel=1e-15)


def test_scalar_conversion_keeps_every_parameter() -> None:
    """The AutoDiffXd copy has the same derivatives and outputs."""
    plant, context = _two_inertia_at(4.0)
    ad = plant.ToAutoDiffXd()
    ad_context = ad.CreateDefaultContext()
    ad_context.SetTimeStateAndParametersFrom(context)
    fix_inputs(ad, ad_context, 20.0, tau_ext=2.5, tau_m=-1.5)
    got = [v.value() for v in ad.EvalTimeDerivatives(ad_context).CopyToVector()]
    want = plant.EvalTimeDerivatives(context).CopyToVector()
    np.testing.assert_array_equal(got, want)
    assert (ad.Jl, ad.k, ad.Jm, ad.bm, ad.energy_unit) == (Jl, k, Jm, bm, 4.0)
    assert ad.energy_accounting is True and ad.prescribed is False


@pytest.mark.parametrize("load", [1.0, -1.0])
def test_a_load_exactly_at_the_sliding_torque_can_neither_stick_nor_slip(load: float) -> None:
    """Static limit 0.5, sliding torque 1, load exactly +-1 from rest: beyond
    the limit, but slipping would not accelerate ``edot`` (``Jl e'' = 1 - 1``
    at rest), so the run stops at t = 0 with the Zeno message, in either
    direction."""
    plant = SeaPlant(_HalfLimitFriction(), 1.0, 2.0)
    _, context, status = _simulate(plant, 0.5, 1.0, tau_ext=load)
    assert status.reason() == status.ReturnReason.kReachedTerminationCondition
    assert "neither stick nor slip" in status.message()
    assert context.get_time() == 0.0


def test_a_stuck_pair_accelerates_together_against_the_motor_friction() -> None:
    """Stuck (a closed caliper that holds) at a common velocity ``w``, both
    bodies accelerate at ``a = (tau_m - bm w + tau_ext) / (Jl + Jm)`` and the
    damper carries ``tau_ext - k e - Jl a`` (docs/model.md's stuck motion)."""
    caliper = CaliperDamper()
    plant = SeaPlant(caliper, Jl, k, Jm=Jm, bm=bm)
    context = plant.CreateDefaultContext()
    plant.set_initial_state(context)  # stuck
    e, w, tau_ext, tau_m = 0.05, 0.6, 2.5, -1.5
    context.SetContinuousState([e, w, 0.7, w])
    fix_inputs(plant, context, caliper.command_range[1], tau_ext=tau_ext, tau_m=tau_m)
    a = (tau_m - bm * w + tau_ext) / (Jl + Jm)
    hold = tau_ext - k * e - Jl * a
    assert abs(hold) < caliper.static_limit(caliper.command_range[1])  # it holds
    assert plant.is_stuck(context)
    xdot = plant.EvalTimeDerivatives(context).CopyToVector()
    np.testing.assert_allclose(xdot, [0.0, a, w, a], rtol=1e-15, atol=0.0)
    assert plant.get_damper_torque_output_port().Eval(context)[0] == pytest.approx(hold, rel=1e-15)
    assert plant.holding_torque(context) == pytest.approx(hold, rel=1e-15)


@pytest.mark.parametrize("two_inertia", [False, True], ids=["prescribed", "two-inertia"])
def test_the_holding_torque_of_a_law_that_cannot_stick_is_the_stuck_balance(
    two_inertia: bool,
) -> None:
    """A plant without modes still answers ``holding_torque``: the torque
    that would keep ``edot = 0`` now, ``tau_ext - k e - Jl a`` with ``a`` the
    motor's acceleration (prescribed) or the pair's (two-inertia, at the
    motor's velocity), whatever the law could hold."""
    law = ViscousDamper(B0, B_HIGH)
    e, tau_ext, tau_m, wm, am = 0.3, 2.5, -1.5, 1.1, 0.8
    if two_inertia:
        plant, context = _two_inertia_at()
        a = (tau_m - bm * wm + tau_ext) / (Jl + Jm)
    else:
        plant = SeaPlant(law, Jl, k)
        context = plant.CreateDefaultContext()
        context.SetContinuousState([e, -0.4])
        fix_inputs(plant, context, 20.0, tau_ext=tau_ext, motion=(0.7, wm, am))
        a = am
    assert plant.holding_torque(context) == pytest.approx(tau_ext - k * e - Jl * a, rel=1e-15)


def test_slip_mode_defaults_to_the_positive_direction() -> None:
    plant = SeaPlant(MrDamper(), Jl, k, Jm=Jm)
    context = plant.CreateDefaultContext()
    plant.set_initial_state(context)
    plant.set_slip_mode(context)
    assert list(plant.get_damper_mode_output_port().Eval(context)) == [SLIP, 1.0]
    plant.set_slip_mode(context, -1.0)
    assert list(plant.get_damper_mode_output_port().Eval(context)) == [SLIP, -1.0]
