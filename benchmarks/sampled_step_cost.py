"""The cost of a sampled controller: 20 s ideal clipped-lqr against bang-bang.

The clipped LQR updates its command every ``lqr_period`` (2 ms), so every
one of its periods ends an integration step (about 10,000 steps in 20 s);
bang-bang switches at events only (about 240 steps). Both run here in one
process, alternated, so the ratio is measured under the same load.

Printed per strategy: the median ``sim_wall_s`` (``AdvanceTo`` alone),
integrator steps, derivative evaluations, the wall time per step, and the
ratio of medians clipped-lqr / bang-bang (the target: at most 5). With
``--profile``, a cProfile of one more clipped-lqr run (the top functions by
own time), to see what a step costs.

    python benchmarks/sampled_step_cost.py [--repeats 5] [--profile] [--set KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import statistics
import sys

from seacd_drake.scenarios import ConfigError, apply_overrides, make_scenario
from seacd_drake.simulation.experiment import simulate

STRATEGIES = ("clipped-lqr", "bang-bang")
#: the issue's target for clipped-lqr / bang-bang wall time
TARGET_RATIO = 5.0


def scenario(overrides: list[str]):
    """The ideal scenario at defaults, with ``KEY=VALUE`` overrides."""
    return apply_overrides(make_scenario("ideal"), overrides)


def measure(repeats: int, overrides: list[str]) -> dict[str, dict]:
    """Per strategy: wall times of ``repeats`` alternated runs and the counts."""
    out: dict[str, dict] = {s: {"wall": []} for s in STRATEGIES}
    for strategy in STRATEGIES:  # a warm-up run each (imports, first calls)
        simulate(scenario(overrides), strategy)
    for _ in range(repeats):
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
    rows = measure(args.repeats, args.overrides)
    print(
        f"20 s ideal, {args.repeats} alternated runs each "
        f"(load {load:.1f} -> {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)"
    )
    print(
        "| strategy | integrator | sim_wall_s median | min-max | steps | evaluations | µs / step |"
    )
    print("|---|---|---|---|---|---|---|")
    medians = {}
    for strategy, row in rows.items():
        medians[strategy] = med = statistics.median(row["wall"])
        print(
            f"| {strategy} | {row['integrator']} | {med:.3f} | {min(row['wall']):.3f}-"
            f"{max(row['wall']):.3f} | {row['steps']} | {row['evaluations']} | "
            f"{1e6 * med / row['steps']:.1f} |"
        )
    ratio = medians["clipped-lqr"] / medians["bang-bang"]
    verdict = "met" if ratio <= TARGET_RATIO else "NOT MET"
    print(f"clipped-lqr / bang-bang wall: {ratio:.1f}x (target <= {TARGET_RATIO:g}x: {verdict})")
    if args.profile:
        print(profile(args.overrides))
    return 0


if __name__ == "__main__":
    sys.exit(main())
