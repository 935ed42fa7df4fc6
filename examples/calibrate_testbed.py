"""Fit the test bed's unknown constants to the thesis' measured chapter 4.

The thesis gives neither the gear ratio nor the motor constants, the spring
rate, the arm inertia, the pad friction or the lever map. This script fits
them (in log space, Nelder-Mead) so that the Drake model of the bench
reproduces what the thesis measured (MODEL.md, testbed):

* SEA (caliper open): 3 to 4 oscillations, largest arm-motor error after
  the first crossing about 65°, ringing about 4 s;
* SEA-CD (bang-bang on the 5 ms controller): one oscillation, about 40°,
  ringing about 1 s.

Each evaluation runs the full diagram (``seacd run --scenario testbed``)
for both cases; the residuals are (model - measured) / tolerance, the
tolerances being how precisely the thesis' plots can be read. Start and
bounds: the scenario defaults, which hold the result of the last fit.

    python examples/calibrate_testbed.py              # residuals at the defaults
    python examples/calibrate_testbed.py --budget 30  # fit (30 evaluations)
    python examples/calibrate_testbed.py --budget 30 --seeds 0 1 2

Prints one line per evaluation and the final values as ``--set`` text.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np
from scipy.optimize import minimize

from seacd_drake.experiment import simulate
from seacd_drake.scenarios import apply_overrides, flat_dict, make_scenario

#: the fitted constants (leaf names of the testbed scenario)
FITTED = ("gear_ratio", "torque_constant", "armature_resistance", "k", "Jl", "mu_k",
          "lever_exponent")

#: (case, strategy, metric, measured value, tolerance): MODEL.md, testbed
TARGETS = (
    ("SEA", "passive", "max_overshoot_deg", 65.0, 10.0),
    ("SEA", "passive", "ringing_time_s", 4.0, 1.0),
    ("SEA", "passive", "oscillations", 3.5, 1.0),
    ("SEA-CD", "bang-bang", "max_overshoot_deg", 40.0, 8.0),
    ("SEA-CD", "bang-bang", "ringing_time_s", 1.0, 0.4),
    ("SEA-CD", "bang-bang", "oscillations", 1.0, 0.75),
)


def oscillations(t: np.ndarray, error: np.ndarray, move_start: float,
                 band: float) -> float:
    """Full oscillations of the measured error: half the number of swings
    from beyond ``-band`` to beyond ``+band`` (or back) after the move."""
    e = error[t >= move_start]
    side, swings = 0, 0
    for value in e:
        now = 1 if value > band else (-1 if value < -band else 0)
        if now and side and now != side:
            swings += 1
        side = now or side
    return swings / 2.0


def case_metrics(scenario, strategy: str) -> dict:
    """The run's JSON metrics plus the oscillation count."""
    run = simulate(scenario, strategy)
    if run.status != "ok":
        raise RuntimeError(f"{strategy}: {run.error}")
    s = run.trace.samples
    band = 0.05 * math.radians(abs(scenario.move.move_deg))
    metrics = dict(run.metrics)
    metrics["oscillations"] = oscillations(s["t"], s["measured_error"],
                                           scenario.move.move_start, band)
    return metrics


def residuals(scenario, seeds: list[int]) -> tuple[np.ndarray, dict]:
    """Residual vector (model - measured) / tolerance, averaged over seeds."""
    per_case: dict[str, list[dict]] = {}
    for case, strategy in {(c, s) for c, s, *_ in TARGETS}:
        per_case[case] = [case_metrics(apply_overrides(scenario, [f"seed={seed}"]), strategy)
                          for seed in seeds]
    values, out = {}, []
    for case, _, metric, measured, tolerance in TARGETS:
        runs = [m[metric] for m in per_case[case]]
        # a run still ringing at the end has no ringing time: count it as the duration
        runs = [scenario.simulation.duration if v is None else v for v in runs]
        value = float(np.mean(runs))
        values[(case, metric)] = value
        out.append((value - measured) / tolerance)
    return np.array(out), values


def with_values(base, x: np.ndarray):
    return apply_overrides(base, [f"{name}={math.exp(v):.6g}" for name, v in zip(FITTED, x,
                                                                                strict=True)]
                           + [f"mu_s={1.25 * math.exp(x[FITTED.index('mu_k')]):.6g}"])


def report(values: dict, r: np.ndarray) -> None:
    print("case    metric               model   measured  residual")
    for (case, _, metric, measured, _), ri in zip(TARGETS, r, strict=True):
        print(f"{case:7s} {metric:18s} {values[(case, metric)]:8.3f} {measured:8.3f} "
              f"{ri:+8.2f}")
    print(f"sum of squares: {float(r @ r):.3f}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=int, default=0,
                        help="evaluations of the fit (0: residuals at the defaults)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE", help="start from other values")
    args = parser.parse_args(argv)
    base = make_scenario("testbed", overrides=args.overrides)
    start = flat_dict(base)
    x0 = np.array([math.log(start[name]) for name in FITTED])
    print("start: " + " ".join(f"{n}={start[n]:.4g}" for n in FITTED), flush=True)

    count = [0]

    def cost(x: np.ndarray) -> float:
        count[0] += 1
        try:
            r, _ = residuals(with_values(base, x), args.seeds)
        except (RuntimeError, ValueError) as err:
            print(f"[{count[0]}] failed: {err}", file=sys.stderr)
            return 1e6
        text = " ".join(f"{n}={math.exp(v):.4g}" for n, v in zip(FITTED, x, strict=True))
        print(f"[{count[0]}] {float(r @ r):8.3f}  {text}", flush=True)
        return float(r @ r)

    x = x0
    if args.budget > 0:
        result = minimize(cost, x0, method="Nelder-Mead",
                          options={"maxfev": args.budget, "initial_simplex":
                                   [x0] + [x0 + 0.15 * np.eye(len(x0))[i]
                                           for i in range(len(x0))]})
        x = result.x
    r, values = residuals(with_values(base, x), args.seeds)
    report(values, r)
    print("--set " + " --set ".join(f"{n}={math.exp(v):.4g}"
                                    for n, v in zip(FITTED, x, strict=True)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
