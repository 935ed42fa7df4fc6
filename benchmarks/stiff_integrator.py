"""Stiff settings: ``integrator: auto`` against fixed explicit and implicit schemes.

For each strategy of the ideal scenario with a strong damper (default
``b_high = 1e6``: the high-damping decay rate ``b/Jl`` is 2e5 /s), runs the
default 20 s case with ``auto`` (the default), ``runge_kutta5`` and
``radau3`` in this process (each with a wall budget, ``--budget``, since
the explicit method may need millions of steps) and prints the CPU and wall time of the whole
``simulate`` (build included), the integrator chosen, the steps, and the
arm-motor error against the exact solution (:mod:`seacd_drake.analysis.closed_form`)
at the step ends. CPU time is printed next to wall time because the
machine may be shared: the 10 s wall target holds if the CPU time is
well below it on an idle machine.

Then the crossover of ``auto``'s rule: the median wall of runge_kutta5 and
radau3 for bang-bang over ``b_high`` in 1e3 .. 1e6 (``STIFF_RATE`` in
:mod:`seacd_drake.simulation.stiffness` should sit where they cross).

    python benchmarks/stiff_integrator.py [--b-high 1e6] [--repeats 3] [--budget 60] [--no-sweep]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

from seacd_drake.analysis.closed_form import solve_scenario
from seacd_drake.scenarios import make_scenario
from seacd_drake.simulation.experiment import simulate
from seacd_drake.simulation.stiffness import STIFF_RATE, fastest_rate
from seacd_drake.systems.recording import STEP_END

STRATEGIES = ("passive", "locked", "bang-bang", "trajectory-aware")


def timed(scenario, strategy):
    cpu, wall = time.process_time(), time.perf_counter()
    run = simulate(scenario, strategy)
    return run, time.process_time() - cpu, time.perf_counter() - wall


def error_vs_exact(scenario, strategy, run) -> float:
    exact = solve_scenario(scenario, strategy)
    trace = run.trace
    ends = trace.kind == STEP_END
    return float(np.max(np.abs(trace["e"][ends] - exact.e(trace.time[ends]))))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--b-high", type=float, default=1e6)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--budget", type=float, default=60.0, help="wall limit per run, s")
    parser.add_argument("--no-sweep", action="store_true")
    args = parser.parse_args()

    print(f"ideal, b_high = {args.b_high:g}, 20 s, accuracy 1e-6; wall limit {args.budget:g} s")
    print("| strategy | integrator | chosen | status | cpu s | wall s | steps | max e error, rad |")
    print("|---|---|---|---|---|---|---|---|")
    for strategy in STRATEGIES:
        for integrator in ("auto", "runge_kutta5", "radau3"):
            scenario = make_scenario(
                "ideal",
                overrides=[
                    f"b_high={args.b_high}",
                    f"integrator={integrator}",
                    f"wall_time_limit={args.budget}",
                ],
            )
            run, cpu, wall = timed(scenario, strategy)
            err = error_vs_exact(scenario, strategy, run) if run.status == "ok" else math.nan
            print(
                f"| {strategy} | {integrator} | {run.stats['integrator']} | {run.status} | "
                f"{cpu:.2f} | {wall:.2f} | {run.stats['integrator_steps']} | {err:.2e} |",
                flush=True,
            )

    if args.no_sweep:
        return
    print(f"\ncrossover, bang-bang, median wall of {args.repeats} (STIFF_RATE = {STIFF_RATE:g} /s)")
    print("| b_high | fastest rate, 1/s | runge_kutta5 s | radau3 s | auto picks |")
    print("|---|---|---|---|---|")
    for b_high in (1e3, 3e3, 1e4, 3e4, 1e5, 1e6):
        walls = {}
        for integrator in ("runge_kutta5", "radau3"):
            scenario = make_scenario(
                "ideal",
                overrides=[
                    f"b_high={b_high}",
                    f"integrator={integrator}",
                    f"wall_time_limit={args.budget}",
                ],
            )
            walls[integrator] = statistics.median(
                timed(scenario, "bang-bang")[2] for _ in range(args.repeats)
            )
        run = simulate(
            make_scenario("ideal", overrides=[f"b_high={b_high}", "duration=1.1"]), "passive"
        )
        rate = fastest_rate(run.built.plant)
        print(
            f"| {b_high:g} | {rate:.3g} | {walls['runge_kutta5']:.2f} | "
            f"{walls['radau3']:.2f} | {run.stats['integrator']} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
