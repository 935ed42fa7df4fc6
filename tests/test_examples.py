"""Every lesson in examples/ still runs as a script (quick mode) and prints
what it promises."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def run_example(name: str, *args: str) -> str:
    env = {**os.environ, "SEACD_EXAMPLE_QUICK": "1", "MPLBACKEND": "Agg"}
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args],
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout


def test_linearization_bode_matches_the_closed_forms(tmp_path):
    out = run_example("linearization_bode.py", str(tmp_path / "bode.png"))
    for wn, wn_cf, zeta, zeta_cf in re.findall(
        r"wn = ([\d.]+) \(closed form ([\d.]+)\), zeta = ([\d.]+) \(closed form ([\d.]+)\)", out
    ):
        assert wn == wn_cf and zeta == zeta_cf
    gaps = [float(g) for g in re.findall(r"over the grid: ([\d.e+-]+)", out)]
    assert len(gaps) == 3 and max(gaps) < 1e-12
    assert (tmp_path / "bode.png").stat().st_size > 1000


def test_symbolic_equations_print_the_model():
    out = run_example("symbolic_equations.py")
    assert "de/dt = (wl - wm)" in out
    assert "80 * e" in out and "tau_ext" in out and "min(max(u, 2), 52)" in out


def test_lqr_baseline_runs_all_four_strategies():
    out = run_example("lqr_baseline.py")
    for name in ("passive", "bang-bang", "clipped-lqr", "locked"):
        assert re.search(rf"^{name}\s+[\d.]+", out, re.M), out


def test_damper_schedule_collocation_keeps_the_budget_and_plays_back():
    out = run_example("damper_schedule_collocation.py")
    ise, effort, budget = map(
        float,
        re.search(r"ISE ([\d.]+) deg²·s, effort ([\d.]+) s \(budget ([\d.]+) s\)", out).groups(),
    )
    assert effort <= budget + 1e-6
    played = float(re.search(r"played back in the simulator: ISE ([\d.]+)", out).group(1))
    # 10 ms knots (quick run): the cubic collocation and the first-order-hold
    # schedule differ from the exact ramp's run by a few percent
    assert abs(played - ise) / played < 0.1


def test_calibrate_testbed_prints_every_target_and_the_checks():
    out = run_example("calibrate_testbed.py", "--seeds", "0", "--jobs", "1")
    rows = re.findall(
        r"^(SEA|SEA-CD)\s+(\w+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+([+-][\d.]+)", out, re.M
    )
    assert {(case, metric) for case, metric, *_ in rows} == {
        (case, metric)
        for case in ("SEA", "SEA-CD")
        for metric in ("max_overshoot_deg", "ringing_time_s", "oscillations")
    }
    for _, _, model, measured, tol, residual in rows:
        assert float(residual) == pytest.approx(
            (float(model) - float(measured)) / float(tol), abs=0.006
        )
    assert re.search(r"^checks per seed: ", out, re.M)
    assert re.search(r"^--set Jl=", out, re.M)


def test_calibrate_testbed_refuses_an_unknown_field():
    env = {**os.environ, "MPLBACKEND": "Agg"}
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / "calibrate_testbed.py"), "--fit", "nope"],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2
    assert "--fit nope" in done.stderr.strip().splitlines()[-1]
