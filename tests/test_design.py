"""`seacd design`: the search finds closed-form optima (an injected evaluation,
no simulation), its designs reproduce through `seacd run`, bad targets exit 2,
an infeasible target set exits 3. Simulated runs are short (3 s, about
0.1 s wall each with bang-bang) on grids of a few designs."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import pytest

from seacd_drake.scenarios import ConfigError
from seacd_drake.studies.design import (
    BOUNDS,
    DESIGN_FIELDS,
    MACHINE_KEYS,
    MACHINE_PREFIXES,
    RESOLUTION,
    Design,
    DesignSpace,
    parse_targets,
    search,
)

sys.path.insert(0, str(Path(__file__).resolve().parent))
from seacd_cli import run_cli  # noqa: E402

#: the constant torque the damper must hold, N·m
HOLD = 10.0
FULL_FIELD = 60e3
SPACE = DesignSpace(
    R2=(20e-3, 40e-3, 60e-3, 80e-3), faces=(1, 2), gap=(0.2e-3,), yield_stress_on=(30e3, 60e3)
)


def yield_torque(d: Design, stress: float) -> float:
    """Bingham yield torque of n annular faces (thesis ch. 5), written out here
    independently of the damper law: n * (2/3) pi (R2^3 - R1^3) * stress."""
    return d.faces * 2.0 / 3.0 * math.pi * (d.R2**3 - d.R1**3) * stress


def hold_constant_torque(d: Design, hold: float = HOLD) -> dict:
    """A damper at its field sticks against a constant torque ``hold`` iff its
    yield torque at that field is at least ``hold``: the deficit <= 0."""
    return {"status": "ok", "slip_deficit_nm": hold - yield_torque(d, d.yield_stress_on)}


def test_smallest_capacity_to_hold_a_constant_torque_is_that_torque():
    # closed form: capacity (yield torque at 60 kPa) >= HOLD, equality at full field
    result = search(
        "bang-bang",
        {"slip_deficit_nm": 0.0},
        space=SPACE,
        evaluate=hold_constant_torque,
        starts=2,
        max_evaluations=20,
    )
    best = result.smallest
    assert best is not None
    capacity = yield_torque(best.design, FULL_FIELD)
    assert math.isclose(best.design.max_torque_nm, capacity, rel_tol=1e-12)
    assert yield_torque(best.design, best.design.yield_stress_on) >= HOLD
    # the coarse grid's smallest holding design has 16.1 N·m (R2 40 mm, two
    # faces): the refinement closes the gap to within 0.1 % of the optimum
    coarse = [
        e for e in result.designs if e.stage == "coarse" and e.metrics["slip_deficit_nm"] <= 0
    ]
    assert min(e.design.max_torque_nm for e in coarse) > 1.5 * HOLD
    assert HOLD <= capacity <= HOLD * 1.001
    assert best.design.yield_stress_on == FULL_FIELD


def grid_volume_optimum(faces: int, hold: float = HOLD) -> float:
    """Least stack volume of ``faces`` faces holding ``hold``, on the drawing
    grid: R1 and gap at their lower bounds, full field, R2 the holding radius
    rounded up to 0.1 mm, 2 mm plates."""
    r2 = (hold / (faces * 2.0 / 3.0 * math.pi * FULL_FIELD) + BOUNDS.R1[0] ** 3) ** (1 / 3)
    r2 = math.ceil(r2 / RESOLUTION["R2"] - 1e-9) * RESOLUTION["R2"]
    return math.pi * r2**2 * (faces * BOUNDS.gap[0] + (faces + 1) * 2e-3)


def test_smallest_volume_to_hold_a_constant_torque_is_the_drawing_grid_optimum():
    result = search(
        "bang-bang",
        {"slip_deficit_nm": 0.0},
        space=SPACE,
        evaluate=hold_constant_torque,
        starts=2,
        max_evaluations=40,
        size="volume_m3",
    )
    best = result.smallest.design
    volumes = {n: grid_volume_optimum(n) for n in range(BOUNDS.faces[0], BOUNDS.faces[1] + 1)}
    faces = min(volumes, key=volumes.get)
    assert best.faces == faces == 2
    assert best.gap == BOUNDS.gap[0]
    assert math.isclose(best.volume_m3, volumes[faces], rel_tol=1e-9)
    assert yield_torque(best, best.yield_stress_on) >= HOLD


def test_a_face_count_outside_the_coarse_grid_is_reached():
    # at least 3 faces: the coarse grid has 1, 2 and 4; the least volume with
    # n >= 3 faces is at n = 3 (the volume grows with n above 2)
    def hold_with_three_faces(d: Design) -> dict:
        return {**hold_constant_torque(d), "faces_short": 3 - d.faces}

    space = DesignSpace(
        R2=(20e-3, 40e-3, 60e-3), faces=(1, 2, 4), gap=(0.2e-3,), yield_stress_on=(60e3,)
    )
    result = search(
        "bang-bang",
        {"slip_deficit_nm": 0.0, "faces_short": 0},
        space=space,
        evaluate=hold_with_three_faces,
        starts=2,
        max_evaluations=40,
        size="volume_m3",
    )
    best = result.smallest.design
    assert best.faces == 3
    assert math.isclose(best.volume_m3, grid_volume_optimum(3), rel_tol=1e-9)
    assert grid_volume_optimum(3) < grid_volume_optimum(4)


def test_infeasible_targets_give_the_closest_design_and_the_missed_target():
    # 2000 N·m is beyond every design of 1 to 3 faces (the grid's 1 and 2, and
    # the next face count; at most 377 N·m): the closest is the largest
    # capacity, R2 at 100 mm, R1 at 5 mm, three faces
    result = search(
        "bang-bang",
        {"slip_deficit_nm": 0.0},
        space=SPACE,
        evaluate=lambda d: hold_constant_torque(d, 2000.0),
        starts=2,
        max_evaluations=30,
    )
    assert result.smallest is None and not result.feasible
    closest = result.closest.design
    assert (closest.R1, closest.R2, closest.faces, closest.yield_stress_on) == (
        BOUNDS.R1[0],
        BOUNDS.R2[1],
        max(SPACE.faces) + 1,
        FULL_FIELD,
    )
    summary = result.summary()
    assert summary["status"] == "infeasible"
    (missed,) = summary["closest"]["misses"]
    assert missed["key"] == "slip_deficit_nm" and missed["target"] == 0.0
    assert math.isclose(missed["value"], 2000.0 - yield_torque(closest, FULL_FIELD))


def test_pareto_fronts_are_non_dominated_and_cover_every_evaluated_design():
    def two_metrics(d: Design) -> dict:
        return {
            "status": "ok",
            "slip_deficit_nm": HOLD - yield_torque(d, d.yield_stress_on),
            "gap_mm": d.gap * 1e3,
        }

    result = search(
        "bang-bang",
        {"slip_deficit_nm": 0.0, "gap_mm": 1.0},
        space=SPACE,
        evaluate=two_metrics,
        starts=1,
        max_evaluations=10,
    )
    for key, front in result.pareto().items():
        assert front
        for e in front:
            assert not any(
                o.design.max_torque_nm <= e.design.max_torque_nm
                and o.metrics[key] <= e.metrics[key]
                and (o.design.max_torque_nm, o.metrics[key])
                != (e.design.max_torque_nm, e.metrics[key])
                for o in result.designs
            )
        for o in result.designs:  # everything else is dominated by the front
            assert any(
                e.design.max_torque_nm <= o.design.max_torque_nm
                and e.metrics[key] <= o.metrics[key]
                for e in front
            )


@pytest.mark.parametrize(
    "texts, message",
    [
        (["max_overshoot_deg"], "KEY=VALUE"),
        (["max_overshoot_deg=abc"], "finite number"),
        (["max_overshoot_deg=nan"], "finite number"),
        (["ringing_time_s=1", "ringing_time_s=2"], "twice"),
        ([], "at least one"),
    ],
)
def test_bad_targets_are_refused_with_one_line(texts, message):
    with pytest.raises(ConfigError, match=message):
        parse_targets(texts)


# ---------------------------------------------------------------- through seacd

SHORT = ["--set", "duration=3", "--set", "metrics_window=1.5"]
TINY_GRID = [
    "--grid",
    "R2=0.05,0.1",
    "--grid",
    "faces=1,2",
    "--grid",
    "gap=0.0002",
    "--grid",
    "yield_stress_on=60000",
]


def _reproducible(metrics: dict) -> dict:
    return {
        k: v
        for k, v in metrics.items()
        if k not in MACHINE_KEYS and not k.startswith(MACHINE_PREFIXES)
    }


def _seacd_run(strategy: str, sets: list[str]) -> dict:
    args = ["run", "--scenario", "mr", "--strategy", strategy, "--json", *SHORT]
    for text in sets:
        args += ["--set", text]
    proc = run_cli(*args)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    for key in ("scenario", "strategy", "status"):
        out.pop(key)
    return _reproducible(out)


@pytest.mark.parametrize("strategy", ["bang-bang", "mpc"])
def test_designs_reproduce_through_seacd_run(strategy, tmp_path):
    proc = run_cli(
        "design",
        "--scenario",
        "mr",
        "--strategy",
        strategy,
        "--target",
        "max_overshoot_deg=5",
        "--target",
        "ringing_time_s=1.5",
        *TINY_GRID,
        *SHORT,
        "--starts",
        "2",
        "--max-evaluations",
        "6",
        "--workers",
        "2",
        "--json",
        "--out",
        str(tmp_path),
        timeout=300,
    )
    assert proc.returncode in (0, 3), proc.stderr
    summary = json.loads(proc.stdout)
    best = summary["smallest"] or summary["closest"]
    assert best["set"] == [f"{k}={best[k]!r}" for k in DESIGN_FIELDS]
    # the smallest (or closest), the thesis damper, and one design of each stage
    checks = [best, summary["thesis"]]
    for stage in ("coarse", "refine"):
        staged = [e for e in summary["designs"] if e["stage"] == stage]
        assert staged, stage
        checks.append(staged[-1])
    for entry in checks:
        assert entry["metrics"] == _seacd_run(strategy, entry["set"]), entry["set"]
    for name in ("design.md", "designs.csv", "pareto.png"):
        assert (tmp_path / name).stat().st_size > 0
    assert "thesis" in (tmp_path / "design.md").read_text()


def test_infeasible_targets_exit_3_naming_the_missed_target():
    # an ISE of 1 deg²·s: no damper brings a 120° move there
    proc = run_cli(
        "design",
        "--strategy",
        "bang-bang",
        "--target",
        "ise_deg2s=1",
        "--grid",
        "R2=0.05",
        "--grid",
        "faces=2",
        "--grid",
        "gap=0.0002",
        "--grid",
        "yield_stress_on=60000",
        *SHORT,
        "--starts",
        "1",
        "--max-evaluations",
        "6",
        "--workers",
        "1",
        "--json",
    )
    assert proc.returncode == 3, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["status"] == "infeasible" and summary["smallest"] is None
    assert [m["key"] for m in summary["closest"]["misses"]] == ["ise_deg2s"]
    assert "ise_deg2s" in proc.stderr.strip().splitlines()[-1]


@pytest.mark.parametrize(
    "args, message",
    [
        (["--target", "max_overshoot_deg=abc"], "max_overshoot_deg"),
        (["--target", "overshoot=1"], "--target overshoot is unknown"),
        (["--target", "max_overshoot_deg=1", "--set", "R2=0.05"], "--set R2"),
        (["--target", "max_overshoot_deg=1", "--grid", "faces=two"], "--grid faces"),
        (
            ["--target", "max_overshoot_deg=1", "--grid", "gap=0.00005"],
            "--grid gap = 5e-05 is out of range: accepted 0.0001 to 0.001 m",
        ),
        (["--target", "max_overshoot_deg=1", "--scenario", "ideal"], "--scenario"),
    ],
)
def test_bad_input_exits_2_with_one_line(args, message):
    proc = run_cli("design", "--strategy", "bang-bang", *SHORT, *args)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert message in lines[-1] and "Traceback" not in proc.stderr
    assert not proc.stdout


def test_coarse_grid_on_dask_gives_the_same_search_as_on_processes():
    pytest.importorskip("distributed")  # in the test extra
    base = ["duration=3", "metrics_window=1.5"]
    space = DesignSpace(R2=(0.05, 0.1), faces=(1, 2), gap=(0.2e-3,), yield_stress_on=(60e3,))
    targets = {"max_overshoot_deg": 5.0, "ringing_time_s": 1.5}

    def found(**backend) -> list:
        result = search(
            "bang-bang", targets, base=base, space=space, starts=1, max_evaluations=6, **backend
        )
        return [(e.design, e.stage, e.status, _reproducible(e.metrics)) for e in result.designs]

    assert found(workers=1, scheduler="local") == found(workers=1)


def test_out_files_list_every_design_in_the_search_size(tmp_path):
    from seacd_drake.report.design_figures import write_outputs

    result = search(
        "bang-bang",
        {"slip_deficit_nm": 0.0},
        space=SPACE,
        evaluate=hold_constant_torque,
        starts=1,
        max_evaluations=6,
        size="volume_m3",
    )
    md, csv_path, png = write_outputs(result.summary(), tmp_path)
    assert "Pareto designs, stack volume against slip_deficit_nm" in md.read_text()
    lines = csv_path.read_text().splitlines()
    assert len(lines) == 1 + 1 + len(result.designs)  # header, thesis, designs
    assert png.stat().st_size > 0
