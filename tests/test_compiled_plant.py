"""The compiled plant (:class:`CompiledSeaPlant`, C++ systems) against the
Python :class:`SeaPlant` it is derived from, the closed form of the ideal
scenario, and Drake's linearization at a command limit."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from plant_inputs import fix_inputs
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


@dataclass(frozen=True)
class LaggedViscousDamper(ViscousDamper):
    """The viscous law with its torque lagging its rate, ``dtau/dt = (b edot -
    tau) / lag``: a smooth law with a state of its own (no built-in law that
    cannot stick has one), and unhashable, as a plugin's law may be."""

    lag: float = 0.05
    num_states = 1
    state_names = ("tau_lag",)
    __hash__ = None  # type: ignore[assignment]

    def initial_state(self) -> list[float]:
        return [0.25]  # not at rest: the plant must take the law's own value

    def hysteretic_torque(self, edot, command, state):
        return state[0]

    def state_derivatives(self, edot, command, state):
        return [(self.clip_command(command) * edot - state[0]) / self.lag]


LAGGED = LaggedViscousDamper(b0=1.0, b_high=10.0)


@dataclass(frozen=True)
class DraggingDamper(ViscousDamper):
    """A fixed viscous rate and a constant drag, ``tau_d = b0 edot + drag``:
    its damper torque is affine in the state with an offset, which a gain
    cannot carry (the compiled plant must take the Python output for it)."""

    drag: float = 0.5

    def slip_torque(self, edot, command, direction):
        return self.b0 * edot + self.drag


DRAGGING = DraggingDamper(b0=1.0, b_high=10.0)


@pytest.fixture(autouse=True)
def fresh_derivation():
    """Each test derives its plants (the derivations of equal arguments are
    cached process-wide: a test after another would test the cache)."""
    plant_module._derive_cached.cache_clear()


def _pair(law=LAW, **kw):
    return CompiledSeaPlant(law, Jl, k, **kw), SeaPlant(law, Jl, k, **kw)


def _everything(plant, x, command, tau_ext, motor):
    context = plant.CreateDefaultContext()
    context.SetContinuousState(x)
    fix_inputs(plant, context, command, tau_ext, motion=motor, tau_m=motor[0])
    values = [plant.EvalTimeDerivatives(context).CopyToVector()]
    values += [plant.get_output_port(i).Eval(context) for i in range(plant.num_output_ports())]
    return np.concatenate(values)


@pytest.mark.parametrize("law", [LAW, LAGGED, DRAGGING], ids=["viscous", "lagged", "drag"])
@pytest.mark.parametrize("form", [{}, {"Jm": Jm, "bm": bm}])
@pytest.mark.parametrize("energy", [False, True])
def test_derivatives_and_every_output_match_the_python_plant(law, form, energy):
    kw = dict(form, energy_accounting=energy, energy_unit=7.0)
    compiled, python = _pair(law, **kw)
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


def test_a_law_whose_equations_are_not_polynomial_is_refused_with_its_name():
    """(``|edot|`` in Bouc-Wen: make_plant takes the Python plant for it)"""
    with pytest.raises(ValueError, match=r"^BoucWenMrDamper's equations are not polynomial$"):
        CompiledSeaPlant(BoucWenMrDamper(), Jl, k)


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


@pytest.mark.parametrize("law", [LAW, LAGGED], ids=["viscous", "lagged"])
@pytest.mark.parametrize("form", [{}, {"Jm": Jm}])
def test_defaults_attributes_and_initial_state_are_the_python_plants(law, form):
    """Built with the defaults (no bm, energy_unit) and with every argument,
    by the constructor and by make_plant, the compiled plant has the Python
    plant's attributes, derivatives and initial states; its damper is the
    caller's law (the damper torque is rebuilt after a run by that law)."""
    full = dict(form, bm=bm, energy_accounting=True, energy_unit=7.0)
    for kw in (form, full, dict(form, energy_accounting=True)):
        python = SeaPlant(law, Jl, k, **kw)
        for compiled in (CompiledSeaPlant(law, Jl, k, **kw), make_plant(law, Jl, k, **kw)):
            assert isinstance(compiled, CompiledSeaPlant)
            assert compiled.damper is law
            for name in (
                "Jl", "k", "Jm", "bm", "prescribed", "energy_accounting", "energy_unit",
                "num_physical_states", "num_damper_states",
            ):  # fmt: skip
                assert getattr(compiled, name) == getattr(python, name), name
            a, b = compiled.CreateDefaultContext(), python.CreateDefaultContext()
            for values in ({}, {"e": 0.1, "wl": -0.2, "thm": 0.3, "wm": 0.4}):
                compiled.set_initial_state(a, **values)
                python.set_initial_state(b, **values)
                x = a.get_continuous_state_vector().CopyToVector()
                assert x.tolist() == b.get_continuous_state_vector().CopyToVector().tolist()
                if law is LAGGED:
                    assert x[-1] == 0.25
            fixed = {"command": 4.5, "tau_ext": 1.5, "motor": [0.2, -0.7, 1.1]}
            x = np.linspace(-1.0, 1.0, python.num_continuous_states())
            np.testing.assert_allclose(
                _everything(compiled, x, **fixed),
                _everything(python, x, **fixed),
                rtol=ROUND_OFF,
                atol=ROUND_OFF,
            )


def test_make_plant_defaults_are_the_constructors():
    """make_plant with only the required arguments: no motor friction, no
    energy counters, energy in joules."""
    plant = make_plant(LAW, Jl, k, Jm=Jm)
    assert (plant.bm, plant.energy_accounting, plant.energy_unit) == (0.0, False, 1.0)
    assert plant.get_energy_output_port() is None
    assert plant.num_continuous_states() == 4


@pytest.mark.parametrize("energy", [False, True])
@pytest.mark.parametrize("form", [{}, {"Jm": Jm}])
def test_port_accessors_name_the_python_plants_ports(form, energy):
    compiled, python = _pair(**form, energy_accounting=energy)
    getters = [
        g
        for g in dir(python)
        if g.startswith("get_") and g.endswith(("_input_port", "_output_port"))
    ]
    getters = [g for g in getters if g not in ("get_input_port", "get_output_port")]
    assert len(getters) == 12
    motor = "get_motor_torque_input_port" if form else "get_motor_motion_input_port"
    absent = "get_motor_motion_input_port" if form else "get_motor_torque_input_port"
    for getter in getters:
        if getter == absent:
            continue
        ours, theirs = getattr(compiled, getter)(), getattr(python, getter)()
        if theirs is None:  # no counters; a law that cannot stick has no mode
            assert ours is None, getter
            assert getter in ("get_energy_output_port", "get_damper_mode_output_port")
        else:
            assert ours.get_name() == theirs.get_name(), getter
            kind = (
                compiled.GetInputPort if getter.endswith("_input_port") else compiled.GetOutputPort
            )
            assert ours.get_index() == kind(theirs.get_name()).get_index()
    assert (compiled.get_energy_output_port() is None) == (not energy)
    assert getattr(compiled, motor)().get_name() == motor[4:-11]
    message = {
        "get_motor_motion_input_port": "the two-inertia plant has no motor_motion input",
        "get_motor_torque_input_port": "the prescribed-motion plant has no motor_torque input",
    }[absent]
    for plant in (compiled, python):
        with pytest.raises(RuntimeError, match=f"^{message}$"):
            getattr(plant, absent)()


def test_no_mode_to_set_and_never_stuck():
    compiled = CompiledSeaPlant(LAW, Jl, k, Jm=Jm)
    context = compiled.CreateDefaultContext()
    compiled.set_initial_state(context, e=0.1, wl=0.2)
    before = context.get_continuous_state_vector().CopyToVector().tolist()
    for direction in (1.0, -1.0):
        compiled.set_slip_mode(context, direction)
        assert context.get_continuous_state_vector().CopyToVector().tolist() == before
        assert compiled.is_stuck(context) is False
    assert compiled.num_abstract_states() == 0 and compiled.num_discrete_state_groups() == 0


def test_a_law_that_can_stick_is_refused_with_its_name():
    with pytest.raises(ValueError, match=r"^MrDamper can stick: it needs SeaPlant's modes$"):
        CompiledSeaPlant(MrDamper(), Jl, k)


def test_the_compiled_plant_is_these_systems():
    """What a diagram of the compiled plant shows: the NaN check and the C++
    clip in front of the symbolic dynamics, the Python outputs that are not
    affine, one gain for each affine output, and a multiplexer where a
    system reads more than one part; shared by the readers of the same parts
    (the two-inertia plant's joint state and error read the state alone)."""

    def systems(plant):
        return {s.get_name(): type(s).__name__.split("_")[0] for s in plant.GetSystems()}

    common = {
        "damper_command_check": "DamperCommandCheck",
        "realized_command": "Saturation",
        "dynamics": "SymbolicVectorSystem",
        "dynamics_inputs": "Multiplexer",
        "outputs": "SeaPlantOutputs",
        "joint_state": "MatrixGain",
        "arm_motor_error": "MatrixGain",
    }
    prescribed = CompiledSeaPlant(LAW, Jl, k, energy_accounting=True)
    assert systems(prescribed) == {
        **common,
        "joint_state_inputs": "Multiplexer",
        "energy": "MatrixGain",
    }
    assert systems(CompiledSeaPlant(LAW, Jl, k, Jm=Jm)) == common
    # the joint state and the error read [state, motor motion]: one mux
    wires = {(a.get_name(), b.get_name()) for (b, _), (a, _) in prescribed.connection_map().items()}
    assert wires == {
        ("damper_command_check", "realized_command"),
        ("realized_command", "dynamics_inputs"),
        ("dynamics_inputs", "dynamics"),
        ("dynamics", "outputs"),
        ("realized_command", "outputs"),
        ("dynamics", "joint_state_inputs"),
        ("joint_state_inputs", "joint_state"),
        ("joint_state_inputs", "arm_motor_error"),
        ("dynamics", "energy"),
    }
    saturation = prescribed.GetSubsystemByName("realized_command")
    context = saturation.CreateDefaultContext()
    for command, realized in ((-3.0, LAW.b0), (4.5, 4.5), (30.0, LAW.b0 + LAW.b_high)):
        saturation.get_input_port().FixValue(context, [command])
        assert saturation.get_output_port().Eval(context)[0] == realized


def test_derivations_are_cached_for_equal_arguments_only():
    """A sweep over a few plants derives each once; an unhashable law (the
    lagged one) is derived every time, and works."""
    info = plant_module._derive_cached.cache_info
    CompiledSeaPlant(LAW, Jl, k)
    CompiledSeaPlant(ViscousDamper(b0=1.0, b_high=10.0), Jl, k)  # equal: one derivation
    assert (info().misses, info().hits) == (1, 1)
    CompiledSeaPlant(LAW, Jl, 2 * k)
    assert (info().misses, info().hits) == (2, 1)
    for _ in range(2):
        plant = CompiledSeaPlant(LAGGED, Jl, k)
        assert plant.num_continuous_states() == 3
    assert (info().misses, info().hits) == (2, 1)


def test_the_derived_law_passes_the_command_through_and_leaves_the_callers_law_alone():
    realized = plant_module._with_realized_command(LAW)
    assert type(realized).__name__ == "RealizedViscousDamper"
    assert isinstance(realized, ViscousDamper) and vars(realized) == vars(LAW)
    assert realized.clip_command(30.0) == 30.0 and realized.clip_command(-3.0) == -3.0
    assert LAW.clip_command(30.0) == LAW.b0 + LAW.b_high and type(LAW) is ViscousDamper
    lagged = plant_module._with_realized_command(LAGGED)
    assert lagged.clip_command(-3.0) == -3.0 and LAGGED.clip_command(-3.0) == LAGGED.b0
