"""Cost of a hybrid mr run: wall time and the witness events behind it.

The 10 s mr scenario at 10 kPa under bang-bang (control 1), run several
times in one process. Printed: median wall time of ``AdvanceTo`` alone
(``sim_wall_s``), integrator steps, derivative evaluations, the simulator's
unrestricted updates, and the witness events by kind, counted by wrapping
the event callbacks before the diagram is built (crossings of e, hold
window ends, the plant's stops and breakaways). The motor's two knots are
timed events, not witnesses.

    python benchmarks/mr_events.py [--repeats 5] [--strategy bang-bang] [--set KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
import statistics
from collections import Counter

from seacd_drake.controllers.switching import BangBangDamperController
from seacd_drake.scenarios import make_scenario
from seacd_drake.simulation.experiment import simulate
from seacd_drake.systems.crossings import ErrorCrossingDetector
from seacd_drake.systems.plant import SeaPlant

COUNTS: Counter = Counter()


def _counting(cls, name: str, label: str) -> None:
    original = getattr(cls, name)

    def wrapper(self, *args, **kwargs):
        COUNTS[label] += 1
        return original(self, *args, **kwargs)

    setattr(cls, name, wrapper)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--strategy", default="bang-bang")
    parser.add_argument("--set", dest="overrides", action="append", default=[])
    args = parser.parse_args()
    _counting(SeaPlant, "_on_relative_stop", "plant: relative motion stops")
    _counting(SeaPlant, "_on_breakaway", "plant: breakaway")
    _counting(
        ErrorCrossingDetector, "_on_crossing", "crossing of e (each detector: recorder, controller)"
    )
    _counting(BangBangDamperController, "_on_window_end", "hold window ends")
    overrides = ["duration=10", "yield_stress_on=10000", *args.overrides]
    scenario = make_scenario("mr", overrides=overrides)
    walls, runs = [], []
    for _ in range(args.repeats):
        COUNTS.clear()
        run = simulate(scenario, args.strategy)
        walls.append(run.stats["sim_wall_s"])
        runs.append((run, dict(COUNTS)))
    run, counts = runs[-1]
    print(f"mr {args.strategy}, {' '.join(overrides)}: status {run.status}")
    print(
        f"  sim wall (AdvanceTo), median of {args.repeats}: {statistics.median(walls):.3f} s "
        f"(min {min(walls):.3f}, max {max(walls):.3f})"
    )
    for key in ("integrator_steps", "derivative_evaluations", "unrestricted_updates"):
        print(f"  {key}: {run.stats[key]}")
    print(f"  witness events: {sum(counts.values())}")
    for label, n in sorted(counts.items()):
        print(f"    {label}: {n}")
    print(
        f"  stick_time_s {run.metrics['stick_time_s']:.6f}, "
        f"mode_switches {run.metrics['mode_switches']}"
    )


if __name__ == "__main__":
    main()
