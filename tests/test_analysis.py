"""Linear analysis: Drake's Linearize against the closed forms of the SEA."""

from __future__ import annotations

import dataclasses as dc
import json
import math
from typing import ClassVar

import numpy as np
import pytest

from seacd_drake.analysis.linearization import (
    NotLinearizableError,
    analyze,
    analyze_level,
    bare_plant,
    linearize,
    operating_point,
)
from seacd_drake.cli.main import main
from seacd_drake.scenarios import SCENARIOS, Scenario, SimulationConfig, make_scenario
from seacd_drake.systems.dampers import DamperLaw, ViscousDamper
from seacd_drake.systems.plant import SeaPlant

# Closed forms are exact; the Jacobians are AutoDiff (exact to round-off),
# so agreement is to a few ulps of the largest entry.
TIGHT = dict(rtol=1e-12, atol=1e-12)

CASES = [(5.0, 80.0, 2.0), (5.0, 80.0, 52.0), (1.0, 2.0, 0.3), (0.02, 1500.0, 0.7)]


def analytic(Jl, k, b):
    A = np.array([[0.0, 1.0], [-k / Jl, -b / Jl]])
    B_motion = np.array([[0.0, -1.0, 0.0], [0.0, b / Jl, 0.0]])  # [thm, wm, am]
    B_torque = np.array([[0.0], [1.0 / Jl]])
    return A, B_motion, B_torque


@pytest.mark.parametrize(("Jl", "k", "b"), CASES)
def test_linearize_matches_the_analytic_matrices(Jl, k, b):
    plant = SeaPlant(ViscousDamper(b, 0.0), Jl, k)
    context = operating_point(plant, b)
    A, B_motion, B_torque = analytic(Jl, k, b)
    motion = linearize(
        plant, context, plant.get_motor_motion_input_port(), plant.get_arm_motor_error_output_port()
    )
    np.testing.assert_allclose(motion.A, A, **TIGHT)
    np.testing.assert_allclose(motion.B, B_motion, **TIGHT)
    # arm_motor_error = [e, wl - wm]
    np.testing.assert_allclose(motion.C, np.eye(2), **TIGHT)
    np.testing.assert_allclose(motion.D, [[0, 0, 0], [0, -1, 0]], **TIGHT)
    torque = linearize(
        plant, context, plant.get_external_torque_input_port(), plant.get_joint_state_output_port()
    )
    np.testing.assert_allclose(torque.B, B_torque, **TIGHT)
    # joint_state row 0 = thl = thm + e, with the motor held at 0
    np.testing.assert_allclose(torque.C[0], [1.0, 0.0], **TIGHT)


@pytest.mark.parametrize(("Jl", "k", "b"), CASES)
def test_eigenvalues_wn_and_zeta_match_the_closed_form(Jl, k, b):
    level = analyze_level(SeaPlant(ViscousDamper(b, 0.0), Jl, k), b)
    expected = np.sort_complex(np.roots([Jl, b, k]))
    got = np.sort_complex(np.array(level.modes.eigenvalues))
    np.testing.assert_allclose(got, expected, rtol=1e-10)
    assert level.modes.natural_frequency == pytest.approx(math.sqrt(k / Jl), rel=1e-12)
    assert level.modes.damping_ratio == pytest.approx(b / (2 * math.sqrt(k * Jl)), rel=1e-12)


@pytest.mark.parametrize(("Jl", "k", "b"), [(5.0, 80.0, 2.0), (1.0, 2.0, 0.3), (5.0, 80.0, 22.0)])
def test_bode_peaks_match_the_analytic_resonance(Jl, k, b):
    level = analyze_level(SeaPlant(ViscousDamper(b, 0.0), Jl, k), b)
    wn, zeta = math.sqrt(k / Jl), b / (2 * math.sqrt(k * Jl))
    q = 2 * zeta * math.sqrt(1 - zeta**2)
    # golden-section refinement to 80 iterations: the argmax is located to far
    # better than 1e-6 relative; the peak value is flat there (second order)
    assert level.error_peak.frequency == pytest.approx(wn / math.sqrt(1 - 2 * zeta**2), rel=1e-6)
    assert level.error_peak.gain == pytest.approx(1 / q, rel=1e-9)
    assert level.arm_peak.frequency == pytest.approx(wn * math.sqrt(1 - 2 * zeta**2), rel=1e-6)
    assert level.arm_peak.gain == pytest.approx(1 / (k * q), rel=1e-9)


def test_overdamped_level_has_no_peak():
    level = analyze_level(SeaPlant(ViscousDamper(52.0, 0.0), 5.0, 80.0), 52.0)
    assert level.error_peak.frequency is None and level.arm_peak.gain is None
    assert level.modes.damping_ratio > 1


def test_analyze_ideal_json_lists_levels_first_b0(capsys):
    assert main(["analyze", "--scenario", "ideal", "--json", "--set", "b_high=30"]) == 0
    out = json.loads(capsys.readouterr().out)
    Jl, k, b0 = 5.0, 80.0, 2.0
    assert out["damping_levels_nms"] == [b0, b0 + 30.0]
    assert out["natural_frequency_rad_s"][0] == pytest.approx(math.sqrt(k / Jl), rel=1e-12)
    assert out["damping_ratio"][0] == pytest.approx(b0 / (2 * math.sqrt(k * Jl)), rel=1e-12)
    assert out["damping_ratio"][1] == pytest.approx(32.0 / (2 * math.sqrt(k * Jl)), rel=1e-12)
    assert len(out["natural_frequency_rad_s"]) == len(out["damping_ratio"]) == 2


def test_analyze_plot_writes_a_png(tmp_path, capsys):
    out = tmp_path / "bode.png"
    assert main(["analyze", "--scenario", "ideal", "--plot", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "| b (N·m·s/rad)" in capsys.readouterr().out


# ---- a damper with a yield part: the moded plant, AutoDiff Jacobian in slip


@dc.dataclass(frozen=True)
class BinghamLike(DamperLaw):
    """Yield torque set by the command plus a fixed viscous term (like MR)."""

    viscous: float
    coulomb_only: bool = False
    command_name = "tau_y"
    command_unit = "N·m"

    @property
    def command_range(self):
        return (0.0, 5.0)

    @property
    def can_stick(self):
        return True

    def yield_torque(self, command):
        return self.clip_command(command)

    def viscous_coefficient(self, command):
        return 0.0 * command + (0.0 if self.coulomb_only else self.viscous)

    def static_limit(self, command):
        return self.clip_command(command)


@dc.dataclass
class _FakeScenario(Scenario):  # an outside scenario subclasses the base, as the built-ins do
    kind: ClassVar[str] = "fake"
    Jl: float = 1.0
    k: float = 2.0
    law: DamperLaw = dc.field(default_factory=lambda: BinghamLike(0.6))
    # every Scenario has its simulation settings (validate checks their caps)
    simulation: SimulationConfig = dc.field(default_factory=SimulationConfig)

    def damper_law(self):
        return self.law


def test_yield_damper_linearizes_to_its_viscous_term_alone():
    result = analyze(_FakeScenario())
    assert [lv.modes.damping for lv in result.levels] == [0.6]
    A, B_motion, _ = analytic(1.0, 2.0, 0.6)
    np.testing.assert_allclose(result.levels[0].motor_to_error.A, A, **TIGHT)
    np.testing.assert_allclose(result.levels[0].motor_to_error.B, B_motion, **TIGHT)


def test_coulomb_damper_is_refused_with_a_reason():
    with pytest.raises(NotLinearizableError, match="Coulomb"):
        bare_plant(_FakeScenario(law=BinghamLike(0.0, coulomb_only=True)))


def test_cli_exits_2_with_one_line_for_a_scenario_it_cannot_linearize(monkeypatch, capsys):
    @dc.dataclass
    class Coulomb(_FakeScenario):
        kind: ClassVar[str] = "coulomb-test"
        law: DamperLaw = dc.field(default_factory=lambda: BinghamLike(0.0, coulomb_only=True))

        def check(self):
            pass

    monkeypatch.setitem(SCENARIOS, "coulomb-test", Coulomb)
    assert main(["analyze", "--scenario", "coulomb-test"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "Coulomb friction" in err


def test_default_ideal_levels_are_b0_and_b0_plus_b_high():
    scenario = make_scenario("ideal")
    result = analyze(scenario)
    low, high = scenario.damper_law().command_range
    assert [lv.modes.damping for lv in result.levels] == [low, high]


def test_mr_level_is_the_viscous_term_alone(capsys):
    assert main(["analyze", "--scenario", "mr", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    d = make_scenario("mr").damper
    viscous = d.faces * math.pi * d.eta * (d.R2**4 - d.R1**4) / (2 * d.gap)
    assert out["damping_levels_nms"] == [pytest.approx(viscous, rel=1e-12)]
    assert out["damping_ratio"][0] == pytest.approx(viscous / (2 * math.sqrt(2.0 * 1.0)), rel=1e-12)


def test_free_play_is_refused_with_a_reason():
    @dc.dataclass
    class Slack:
        slack_deg: float = 2.0

    @dc.dataclass
    class WithSlack(_FakeScenario):
        law: DamperLaw = dc.field(default_factory=lambda: ViscousDamper(1.0, 1.0))
        slack: Slack = dc.field(default_factory=Slack)

    with pytest.raises(NotLinearizableError, match="free play"):
        bare_plant(WithSlack())


@pytest.mark.skipif("testbed" not in SCENARIOS, reason="no testbed scenario registered")
@pytest.mark.parametrize(
    ("overrides", "reason"), [([], "free play"), (["--set", "slack_deg=0"], "Coulomb")]
)
def test_testbed_is_refused_with_its_reason(overrides, reason, capsys):
    assert main(["analyze", "--scenario", "testbed", *overrides]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and reason in err
