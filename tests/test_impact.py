"""Impact scenario: the contact against closed forms, the reflex, the CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from seacd_drake.cli.main import main
from seacd_drake.scenarios import make_scenario
from seacd_drake.simulation.experiment import simulate

# A free arm (k ~ 0, no damper) knocked by a torque pulse coasts into the
# obstacle at v = tau*d/Jl: a damped oscillator with x(0) = 0, x'(0) = v
# until the push reaches zero, then free flight. Everything has a closed form.
JL, KC, BC, TAU, D, START, OBSTACLE_DEG = 5.0, 2e4, 63.0, 1000.0, 0.01, 1.5, 10.0
COAST = [
    "k=1e-9",
    "b0=0",
    "b_high=0",
    "move_deg=0",
    f"obstacle_deg={OBSTACLE_DEG}",
    f"contact_stiffness={KC}",
    f"contact_damping={BC}",
    f"pulse_torque={TAU}",
    f"pulse_start={START}",
    f"pulse_duration={D}",
    "duration=1.75",
    "accuracy=1e-10",
]


def closed_form():
    v = TAU * D / JL
    travel = math.radians(OBSTACLE_DEG) - 0.5 * (TAU / JL) * D * D
    t_contact = START + D + travel / v
    w0, z = math.sqrt(KC / JL), BC / (2 * math.sqrt(KC * JL))
    wd = w0 * math.sqrt(1 - z * z)
    t = np.linspace(0.0, math.pi / wd, 400001)
    x = v / wd * np.exp(-z * w0 * t) * np.sin(wd * t)
    xd = v * np.exp(-z * w0 * t) * (np.cos(wd * t) - z * w0 / wd * np.sin(wd * t))
    force = KC * x + BC * xd
    peak = int(np.argmax(force))
    ends = peak + int(np.argmax(force[peak:] < 0))
    return {
        "v": v,
        "t_contact": t_contact,
        "peak": float(force[peak]),
        "compression": 0.5 * JL * v * v,  # all kinetic energy, at the deepest point
        "net": 0.5 * JL * (v * v - xd[ends] ** 2),
    }


def test_contact_matches_the_closed_form_of_a_coasting_arm():
    run = simulate(make_scenario("impact", overrides=COAST), "passive")
    assert run.status == "ok"
    m, cf = run.metrics, closed_form()
    # contact located by a witness: exact to the isolation accuracy
    assert m["first_contact_s"] + 1.0 == pytest.approx(cf["t_contact"], abs=1e-8)
    assert math.radians(m["impact_speed_deg_s"]) == pytest.approx(cf["v"], rel=1e-9)
    # At accuracy 1e-10 the measured errors are 6e-8 (peak), 3e-9 (work):
    # about 10x the accuracy; 1e-6 leaves a margin of 15 or more.
    assert m["peak_contact_torque_nm"] == pytest.approx(cf["peak"], rel=1e-6)
    assert m["contact_energy_j"] == pytest.approx(cf["compression"], rel=1e-6)
    assert m["contact_net_work_j"] == pytest.approx(cf["net"], rel=1e-6)
    assert m["contacts"] == 1 and m["press_torque_nm"] == 0.0
    # the plant's own energy books close with the contact's work in them
    assert abs(m["energy_balance_error_j"]) < 1e-6


def test_peak_does_not_depend_on_the_step_size():
    """Hermite reconstruction: the peak between steps, not the sampled one."""
    short = ["duration=1.5"]
    coarse = simulate(make_scenario("impact", overrides=short), "passive").metrics
    fine = simulate(
        make_scenario("impact", overrides=[*short, "max_step=0.002"]), "passive"
    ).metrics
    # both runs at accuracy 1e-6: relative errors ~1e-5 (see the test above)
    assert coarse["peak_contact_torque_nm"] == pytest.approx(
        fine["peak_contact_torque_nm"], rel=1e-4
    )


def test_reflex_releases_the_damper_after_the_delay():
    base = ["duration=1.6", "move_time=0.5", "b_high=200"]
    plain = simulate(make_scenario("impact", overrides=base), "locked")
    reflex = simulate(
        make_scenario("impact", overrides=[*base, "collision_reflex=true", "reflex_delay=0.005"]),
        "locked",
    )
    trace = reflex.trace
    t_contact = 1.0 + reflex.metrics["first_contact_s"]
    applied = trace["field"]  # the command the damper gets
    released = np.flatnonzero(applied == 2.0)
    # witness isolation at accuracy 1e-6 places events within ~1e-8 s
    # (measured 4e-9 here; the drake notes measured 2e-9 for a bouncing ball)
    assert trace.time[released[0]] == pytest.approx(t_contact + 0.005, abs=1e-7)
    assert np.all(applied[: released[0]] == 202.0) and np.all(applied[released[0] :] == 2.0)
    # the motor is still moving into the obstacle: releasing the damper
    # lowers the press the damper adds (b * motor speed)
    assert reflex.metrics["peak_contact_torque_nm"] < plain.metrics["peak_contact_torque_nm"]
    assert plain.metrics["first_contact_s"] == pytest.approx(
        reflex.metrics["first_contact_s"], abs=1e-9
    )


def test_run_json_has_the_impact_keys(capsys):
    assert (
        main(
            [
                "run",
                "--scenario",
                "impact",
                "--strategy",
                "passive",
                "--json",
                "--set",
                "duration=1.3",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["peak_contact_torque_nm"] > 0 and out["contact_energy_j"] > 0


def test_obstacle_behind_the_arm_is_bad_input(capsys):
    assert main(["run", "--scenario", "impact", "--set", "obstacle_deg=-10"]) == 2
    assert "obstacle_deg" in capsys.readouterr().err
