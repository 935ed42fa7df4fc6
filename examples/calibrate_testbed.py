"""Fit the test bed's unknown constants to the thesis' measured chapter 4.

The thesis gives neither the gear ratio nor the motor constants, the spring
rate, the arm inertia, the pad force or the lever map. This script fits
them (in log space, Nelder-Mead) so that the Drake model of the bench
reproduces what the thesis measured (docs/model.md §5.7,
docs/testbed_evidence.md §2), as the mean over the thesis' five runs (seeds 0 to 4):

* SEA (caliper open): 3 to 4 oscillations, largest arm-motor error after
  the first crossing about 65°, ringing about 4 s;
* SEA-CD (bang-bang on the 5 ms controller): one oscillation, about 40°,
  ringing about 1 s, and at most 0.4 x the SEA's (the thesis: "cut to a
  third or less").

Each evaluation runs the full diagram (what ``seacd run --scenario
testbed`` runs) for both cases and every seed, ``--jobs`` runs at a time.
The residuals are (model - measured) / tolerance, the tolerances being how
precisely the thesis' plots can be read; the ringing ratio enters as a
one-sided residual (zero when met), and so do the issue's checks, which
every seed should pass (one residual over all seeds and checks). The start is the scenario defaults,
which hold the result of the last fit, so without ``--budget`` the script
prints the residuals of the defaults, target by target and seed by seed.
How the defaults were found, and why the spring rate ``k`` is not fitted
(the targets fix only ``k / Jl`` and ``k R``): the module doc of
``seacd_drake/scenarios/testbed.py``. ``--set accuracy=1e-4`` repeats the
residuals with 10x tighter integration (the metrics must not depend on it).

    python examples/calibrate_testbed.py                  # residuals of the defaults
    python examples/calibrate_testbed.py --seeds 0        # ... of one run
    python examples/calibrate_testbed.py --budget 40      # refit (40 evaluations)
    python examples/calibrate_testbed.py --budget 40 --fit Jl gear_ratio --set k=1.0

Prints one line per evaluation and the final values as ``--set`` text.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np
from scipy.optimize import minimize

from seacd_drake.scenarios import apply_overrides, flat_dict, make_scenario
from seacd_drake.simulation.experiment import simulate
from seacd_drake.studies.workers import process_pool

#: the constants fitted by default (leaf names of the testbed scenario); the
#: torque constant is left out (with the gear ratio it only enters as the
#: product N*kt, and N alone in the small reflected rotor inertia), and so is
#: the spring rate (k, Jl and 1/R scaled together leave the loop unchanged)
FITTED = ("Jl", "gear_ratio", "armature_resistance", "lever_exponent", "Fn_max")

#: (case, strategy, metric, measured value, tolerance): docs/testbed_evidence.md §2
TARGETS = (
    ("SEA", "passive", "max_overshoot_deg", 65.0, 10.0),
    ("SEA", "passive", "ringing_time_s", 4.0, 1.0),
    ("SEA", "passive", "oscillations", 3.5, 0.5),
    ("SEA-CD", "bang-bang", "max_overshoot_deg", 40.0, 8.0),
    ("SEA-CD", "bang-bang", "ringing_time_s", 1.0, 0.4),
    ("SEA-CD", "bang-bang", "oscillations", 1.0, 0.75),
)
#: the SEA-CD's ringing at most this fraction of the SEA's (one-sided), and
#: the tolerance of that residual, s
RINGING_RATIO, RATIO_TOLERANCE = 0.4, 0.1
#: the issue's checks, which every run (seed) should pass: (name, function of
#: one seed's SEA and SEA-CD metrics giving how far it is outside, scale)
CHECKS = (
    (
        "SEA largest error 65 +- 15 deg",
        lambda sea, cd: max(0.0, abs(sea["max_overshoot_deg"] - 65.0) - 15.0),
        2.0,
    ),
    (
        "SEA ringing 4 +- 1.5 s",
        lambda sea, cd: max(0.0, abs(sea["ringing_time_s"] - 4.0) - 1.5),
        0.05,
    ),
    (
        "SEA-CD largest error 42 +- 12 deg",
        lambda sea, cd: max(0.0, abs(cd["max_overshoot_deg"] - 42.0) - 12.0),
        2.0,
    ),
    ("SEA-CD ringing <= 1.5 s", lambda sea, cd: max(0.0, cd["ringing_time_s"] - 1.5), 0.05),
    (
        "SEA-CD ringing <= 0.4 x SEA's",
        lambda sea, cd: max(0.0, cd["ringing_time_s"] - 0.4 * sea["ringing_time_s"]),
        0.05,
    ),
    (
        "SEA-CD 5 to 40 deg below SEA",
        lambda sea, cd: max(
            0.0,
            5.0 - (sea["max_overshoot_deg"] - cd["max_overshoot_deg"]),
            (sea["max_overshoot_deg"] - cd["max_overshoot_deg"]) - 40.0,
        ),
        2.0,
    ),
)


def _run_metrics(job: tuple) -> dict:
    scenario, strategy = job
    run = simulate(scenario, strategy)
    if run.status != "ok":
        raise RuntimeError(f"{strategy}, seed {scenario.seed}: {run.error}")
    return dict(run.metrics)


class Calibration:
    """The residuals of a scenario against :data:`TARGETS` (mean over seeds)."""

    def __init__(self, seeds: list[int], jobs: int) -> None:
        self.seeds = list(seeds)
        self.pool = process_pool(jobs)
        self.cases = sorted({(case, strategy) for case, strategy, *_ in TARGETS})

    def runs(self, scenario) -> dict[str, list[dict]]:
        """Every case's metrics, one dict per seed."""
        keys = [(case, strategy, seed) for case, strategy in self.cases for seed in self.seeds]
        jobs = [
            (apply_overrides(scenario, [f"seed={seed}"]), strategy) for _, strategy, seed in keys
        ]
        out: dict[str, list[dict]] = {case: [] for case, _ in self.cases}
        for (case, _, _), metrics in zip(keys, self.pool.map(_run_metrics, jobs), strict=True):
            out[case].append(metrics)
        return out

    def residuals(self, scenario) -> tuple[np.ndarray, dict, dict]:
        """(residual vector, mean values by (case, metric), runs by case)."""
        runs = self.runs(scenario)
        # a run still ringing at the end has no ringing time: count the whole run
        still = scenario.simulation.duration - scenario.move.move_start
        values: dict = {}
        out = []
        for case, _, metric, measured, tolerance in TARGETS:
            samples = [still if m[metric] is None else m[metric] for m in runs[case]]
            values[(case, metric)] = float(np.mean(samples))
            out.append((values[(case, metric)] - measured) / tolerance)
        excess = (
            values[("SEA-CD", "ringing_time_s")] - RINGING_RATIO * values[("SEA", "ringing_time_s")]
        )
        out.append(max(0.0, excess) / RATIO_TOLERANCE)
        values[("SEA-CD", "ringing excess")] = excess
        # the per-seed checks: one residual, the root sum of squares of every
        # seed's violations over their scales (zero when every seed passes)
        violations = [
            [check(_filled(sea, still), _filled(cd, still)) / scale for _, check, scale in CHECKS]
            for sea, cd in zip(runs["SEA"], runs["SEA-CD"], strict=True)
        ]
        values["violations"], values["seeds"] = violations, self.seeds
        out.append(float(np.sqrt(np.sum(np.square(violations)))))
        return np.array(out), values, runs


def _filled(metrics: dict, still: float) -> dict:
    """A run's metrics with a missing ringing time counted as the whole run."""
    return {
        **metrics,
        "ringing_time_s": still if metrics["ringing_time_s"] is None else metrics["ringing_time_s"],
    }


def with_values(base, names: tuple[str, ...], x: np.ndarray):
    return apply_overrides(
        base, [f"{name}={math.exp(v):.6g}" for name, v in zip(names, x, strict=True)]
    )


def report(values: dict, r: np.ndarray, runs: dict) -> None:
    print("case    metric               model   measured  tol   residual   per seed (residual)")
    for (case, _, metric, measured, tol), ri in zip(TARGETS, r[:-2], strict=True):
        seeds = "  ".join(
            "-" if m[metric] is None else f"{m[metric]:.3g} ({(m[metric] - measured) / tol:+.2f})"
            for m in runs[case]
        )
        print(
            f"{case:7s} {metric:18s} {values[(case, metric)]:8.3f} {measured:8.3f} "
            f"{tol:5.2f} {ri:+8.2f}   {seeds}"
        )
    print(
        f"SEA-CD  ringing - {RINGING_RATIO} x SEA's {values[('SEA-CD', 'ringing excess')]:+8.3f}"
        f"   (<= 0)        {r[-2]:+8.2f}"
    )
    failed = [
        f"{name} (seed {values['seeds'][i]})"
        for i, seed_violations in enumerate(values["violations"])
        for (name, _, _), v in zip(CHECKS, seed_violations, strict=True)
        if v > 0.0
    ]
    print(
        f"checks per seed: {r[-1]:+8.2f}   "
        + ("every seed passes" if not failed else "failed: " + "; ".join(failed))
    )
    print(f"sum of squares: {float(r @ r):.3f}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--budget",
        type=int,
        default=0,
        help="evaluations of the fit (0: residuals at the defaults)",
    )
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument(
        "--fit",
        nargs="+",
        default=list(FITTED),
        metavar="NAME",
        help=f"constants to fit (default: {' '.join(FITTED)})",
    )
    parser.add_argument("--jobs", type=int, default=2, help="runs at a time")
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="start from other values",
    )
    args = parser.parse_args(argv)
    base = make_scenario("testbed", overrides=args.overrides)
    names = tuple(args.fit)
    start = flat_dict(base)
    for name in names:
        if not isinstance(start.get(name), float) or start[name] <= 0.0:
            parser.error(
                f"--fit {name}: accepted a positive real field of the testbed "
                f"scenario (e.g. {', '.join(FITTED)})"
            )
    x0 = np.array([math.log(start[name]) for name in names])
    print("start: " + " ".join(f"{n}={start[n]:.4g}" for n in names), flush=True)
    calibration = Calibration(args.seeds, args.jobs)
    count = [0]

    def cost(x: np.ndarray) -> float:
        count[0] += 1
        try:
            r, _, _ = calibration.residuals(with_values(base, names, x))
        except (RuntimeError, ValueError) as err:
            print(f"[{count[0]}] failed: {err}", file=sys.stderr)
            return 1e6
        text = " ".join(f"{n}={math.exp(v):.4g}" for n, v in zip(names, x, strict=True))
        print(f"[{count[0]}] {float(r @ r):8.3f}  {text}  r={np.round(r, 2).tolist()}", flush=True)
        return float(r @ r)

    x = x0
    if args.budget > 0:
        simplex = [x0] + [x0 + 0.1 * np.eye(len(x0))[i] for i in range(len(x0))]
        result = minimize(
            cost,
            x0,
            method="Nelder-Mead",
            options={"maxfev": args.budget, "initial_simplex": simplex},
        )
        x = result.x
    r, values, runs = calibration.residuals(with_values(base, names, x))
    report(values, r, runs)
    print(
        "--set " + " --set ".join(f"{n}={math.exp(v):.4g}" for n, v in zip(names, x, strict=True))
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
