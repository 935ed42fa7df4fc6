"""The cost of a sampled controller: 20 s ideal clipped-lqr against bang-bang.

The clipped LQR updates its command every ``lqr_period`` (2 ms), so every
one of its periods ends an integration step (about 10,000 steps in 20 s);
bang-bang switches at events only (about 240 steps). Both run here in one
process, alternated, so the ratio is measured under the same load.

Printed per strategy: the median ``sim_wall_s`` (``AdvanceTo`` alone),
integrator steps, derivative evaluations, the wall time per step, and the
ratio of medians clipped-lqr / bang-bang (the target: at most 5). With
``--floor``, what any 2 ms sampled run costs before a controller or a
recorder does anything: the plant alone with its command from a C++
``ZeroOrderHold`` at the clipped LQR's period (no recorder, no monitor),
then the same simulator with an all-C++ ``LinearSystem`` of the plant's
size in its place, each on RK5 and RK3 and alternated with the runs above.
With ``--profile``, a cProfile of one more clipped-lqr run (the top
functions by own time), to see what a step costs. ``--set`` applies to
every run, bang-bang's included (``--set integrator=...`` changes both).

    python benchmarks/sampled_step_cost.py [--repeats 5] [--floor] [--profile] [--set KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import statistics
import sys
import time

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LinearSystem, ZeroOrderHold

from seacd_drake.diagrams.prescribed import energy_unit
from seacd_drake.scenarios import ConfigError, apply_overrides, make_scenario
from seacd_drake.simulation.experiment import simulate
from seacd_drake.systems.motion import PrescribedMotorMotion
from seacd_drake.systems.plant import SeaPlant

STRATEGIES = ("clipped-lqr", "bang-bang")
#: the issue's target for clipped-lqr / bang-bang wall time
TARGET_RATIO = 5.0


def scenario(overrides: list[str]):
    """The ideal scenario at defaults, with ``KEY=VALUE`` overrides."""
    return apply_overrides(make_scenario("ideal"), overrides)


#: the floor rows: (label, Python plant or C++ stand-in, integration scheme)
FLOORS = (
    ("floor: Python plant + C++ ZOH, RK5", True, "runge_kutta5"),
    ("floor: Python plant + C++ ZOH, RK3", True, "runge_kutta3"),
    ("floor: C++ LinearSystem + C++ ZOH, RK5", False, "runge_kutta5"),
    ("floor: C++ LinearSystem + C++ ZOH, RK3", False, "runge_kutta3"),
)


def floor_run(s, python_plant: bool, scheme: str) -> tuple[float, int, int]:
    """(wall s, steps, evaluations) of ``s``'s duration with a constant high
    command held by a C++ ZeroOrderHold of period ``lqr_period``, driving
    the scenario's plant (energy counters on, as in a run) or an all-C++
    linear system of the same six states; nothing else in the diagram."""
    builder = DiagramBuilder()
    command = builder.AddSystem(ConstantVectorSource([s.command_range()[1]]))
    hold = builder.AddSystem(ZeroOrderHold(s.lqr.lqr_period, 1))
    builder.Connect(command.get_output_port(), hold.get_input_port())
    if python_plant:
        plant = builder.AddSystem(
            SeaPlant(s.damper_law(), s.Jl, s.k, energy_accounting=True, energy_unit=energy_unit(s))
        )
        motor = builder.AddSystem(PrescribedMotorMotion(s.move.motion()))
        external = builder.AddSystem(ConstantVectorSource([0.0]))
        builder.Connect(motor.get_motor_motion_output_port(), plant.get_motor_motion_input_port())
        builder.Connect(external.get_output_port(), plant.get_external_torque_input_port())
        builder.Connect(hold.get_output_port(), plant.get_damper_command_input_port())
    else:
        A = np.zeros((6, 6))
        A[0, 1], A[1, 0], A[1, 1] = 1.0, -s.k / s.Jl, -s.damper.b0 / s.Jl
        linear = builder.AddSystem(LinearSystem(A, np.ones((6, 1)), np.eye(6), np.zeros((6, 1))))
        builder.Connect(hold.get_output_port(), linear.get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    cfg = s.simulation
    ApplySimulatorConfig(
        SimulatorConfig(
            integration_scheme=scheme, max_step_size=cfg.max_step, accuracy=cfg.accuracy
        ),
        simulator,
    )
    context = simulator.get_mutable_context()
    if python_plant:
        plant.set_initial_state(plant.GetMyMutableContextFromRoot(context))
        motor.set_initial_state(context)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(cfg.duration)
    wall = time.perf_counter() - start
    integrator = simulator.get_integrator()
    return (
        wall,
        int(integrator.get_num_steps_taken()),
        int(integrator.get_num_derivative_evaluations()),
    )


def measure(repeats: int, overrides: list[str], floors: bool = False) -> dict[str, dict]:
    """Per strategy (and floor row): wall times of ``repeats`` alternated
    runs and the counts."""
    out: dict[str, dict] = {s: {"wall": []} for s in STRATEGIES}
    for strategy in STRATEGIES:  # a warm-up run each (imports, first calls)
        simulate(scenario(overrides), strategy)
    for label, *_ in FLOORS if floors else ():
        out[label] = {"wall": []}
    for _ in range(repeats):
        for label, python_plant, scheme in FLOORS if floors else ():
            wall, steps, evaluations = floor_run(scenario(overrides), python_plant, scheme)
            row = out[label]
            row["wall"].append(wall)
            row.update(steps=steps, evaluations=evaluations, integrator=scheme)
        for strategy in STRATEGIES:
            run = simulate(scenario(overrides), strategy)
            if run.status != "ok":
                raise RuntimeError(f"{strategy}: {run.error}")
            row = out[strategy]
            row["wall"].append(run.stats["sim_wall_s"])
            row["steps"] = run.stats["integrator_steps"]
            row["evaluations"] = run.stats["derivative_evaluations"]
            row["integrator"] = run.stats["integrator"]
    return out


def profile(overrides: list[str], top: int = 25) -> str:
    """cProfile of one clipped-lqr run, by own time."""
    s = scenario(overrides)
    prof = cProfile.Profile()
    prof.enable()
    simulate(s, "clipped-lqr")
    prof.disable()
    text = io.StringIO()
    pstats.Stats(prof, stream=text).sort_stats("tottime").print_stats(top)
    return text.getvalue()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="runs per strategy (default 5)")
    parser.add_argument(
        "--floor", action="store_true", help="also the plant-alone and all-C++ floor rows"
    )
    parser.add_argument("--profile", action="store_true", help="also profile one clipped-lqr run")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error(f"--repeats = {args.repeats} is out of range: accepted >= 1")
    try:
        scenario(args.overrides)
    except ConfigError as err:
        parser.error(str(err))
    load = os.getloadavg()[0]
    rows = measure(args.repeats, args.overrides, args.floor)
    print(
        f"20 s ideal, {args.repeats} alternated runs each "
        f"(load {load:.1f} -> {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)"
    )
    print(
        "| run | integrator | sim_wall_s median | min-max | steps | evaluations "
        "| µs / step | / bang-bang |"
    )
    print("|---|---|---|---|---|---|---|---|")
    base = statistics.median(rows["bang-bang"]["wall"])
    for name, row in rows.items():
        med = statistics.median(row["wall"])
        print(
            f"| {name} | {row['integrator']} | {med:.3f} | {min(row['wall']):.3f}-"
            f"{max(row['wall']):.3f} | {row['steps']} | {row['evaluations']} | "
            f"{1e6 * med / row['steps']:.1f} | {med / base:.1f} |"
        )
    ratio = statistics.median(rows["clipped-lqr"]["wall"]) / base
    verdict = "met" if ratio <= TARGET_RATIO else "NOT MET"
    print(f"clipped-lqr / bang-bang wall: {ratio:.1f}x (target <= {TARGET_RATIO:g}x: {verdict})")
    if args.profile:
        print(profile(args.overrides))
    return 0


if __name__ == "__main__":
    sys.exit(main())
