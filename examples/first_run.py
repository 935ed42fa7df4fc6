"""First steps: the thesis' chapter 2 case from Python, without the CLI.

Builds the ideal scenario (prescribed 120 deg motor move, switchable viscous
damper), runs the passive SEA and control 1 (bang-bang) on it, prints the
metrics side by side and saves the response figure.

    python examples/first_run.py [OUT.png]
"""

from __future__ import annotations

import sys

from seacd_drake.report.plots import plot_response
from seacd_drake.scenarios import make_scenario
from seacd_drake.simulation.experiment import simulate


def main(out: str = "first_run.png") -> None:
    # Defaults: docs/model.md §8; any leaf field can be overridden by name.
    scenario = make_scenario("ideal", overrides=["b_high=50", "duration=8"])
    runs = [simulate(scenario, name) for name in ("passive", "bang-bang")]
    keys = [
        "crossing_time_s",
        "max_overshoot_deg",
        "ringing_time_s",
        "ise_deg2s",
        "damping_effort_s",
        "damper_energy_j",
    ]
    print(f"{'metric':22s}" + "".join(f"{r.strategy:>14s}" for r in runs))
    for key in keys:
        cells = "".join(
            f"{r.metrics[key]:14.4g}" if r.metrics[key] is not None else f"{'-':>14s}" for r in runs
        )
        print(f"{key:22s}{cells}")
    print(f"wrote {plot_response(runs, out, 'ideal: passive vs bang-bang', t_max=5.0)}")


if __name__ == "__main__":
    main(*sys.argv[1:2])
