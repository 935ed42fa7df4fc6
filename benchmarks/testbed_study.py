"""Cost of the test-bed robustness study, from its first few samples.

Draws ``examples/sweeps/robustness_testbed.yaml``'s samples exactly as
``seacd sweep`` does (``expand``), runs the first ``--samples`` of them with
every strategy of the spec in this process, one after the other
(``run_task``, the sweep's own row function), and prints per strategy the
median ``sim_wall_s`` (``AdvanceTo`` alone), the median whole-run wall
(build, simulate, metrics: the sweep's ``run_wall_s``), the median CPU
time of the whole run (``time.process_time``: what the run costs whatever
else the machine is doing), the median integrator steps and derivative
evaluations, and the study's wall time extrapolated to all of its samples
on ``--workers`` processes, from the wall times and from the CPU times
(the second is the study on ``--workers`` otherwise idle cores)::

    study ~ count * sum over strategies of median run_wall_s (or cpu_s) / workers

Strategies are interleaved sample by sample, so a change of load on the
machine falls on all of them alike. The figures are wall times of a shared
machine: compare two versions by running both in turn (``--repeats`` runs
each sample that many times and keeps the median).

    python benchmarks/testbed_study.py [--samples 5] [--workers 2] [--repeats 1]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections import defaultdict
from pathlib import Path

from seacd_drake.studies.sweep import expand, load_spec, run_task

SPEC = Path(__file__).resolve().parent.parent / "examples" / "sweeps" / "robustness_testbed.yaml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=5, help="first N samples of the draw")
    parser.add_argument("--workers", type=int, default=2, help="workers of the extrapolated study")
    parser.add_argument("--repeats", type=int, default=1, help="runs of each sample (median)")
    parser.add_argument("--spec", type=Path, default=SPEC)
    args = parser.parse_args()
    if args.samples < 1 or args.workers < 1 or args.repeats < 1:
        parser.error("--samples, --workers and --repeats: accepted >= 1")
    spec = load_spec(args.spec)
    tasks = [t for t in expand(spec) if t.sample is not None and t.sample < args.samples]
    tasks.sort(key=lambda t: (t.sample, spec.strategies.index(t.strategy)))
    rows: dict[str, list[dict]] = defaultdict(list)
    for task in tasks:
        walls, sims, cpus, last = [], [], [], {}
        for _ in range(args.repeats):
            start = time.process_time()
            last = run_task(task)
            cpus.append(time.process_time() - start)
            walls.append(last["run_wall_s"])
            sims.append(last.get("sim_wall_s", float("nan")))
        last = {
            **last,
            "run_wall_s": statistics.median(walls),
            "sim_wall_s": statistics.median(sims),
            "cpu_s": statistics.median(cpus),
        }
        rows[task.strategy].append(last)
        print(
            f"  {task.run_id}: {last['status']}, run {last['run_wall_s']:.2f} s, "
            f"sim {last['sim_wall_s']:.2f} s, cpu {last['cpu_s']:.2f} s, "
            f"{last.get('integrator_steps')} steps",
            flush=True,
        )
    load = os.getloadavg()
    print(
        f"{spec.scenario}, {args.samples} of {spec.count} samples x {len(spec.strategies)} "
        f"strategies, {args.repeats} repeat(s); load {load[0]:.1f} {load[1]:.1f} {load[2]:.1f}"
    )
    print(
        f"{'strategy':<12} {'sim_wall_s':>10} {'run_wall_s':>10} {'cpu_s':>7} "
        f"{'steps':>8} {'evals':>8}"
    )
    per_sample = per_sample_cpu = 0.0
    for strategy in spec.strategies:
        done = rows[strategy]
        sim = statistics.median(r["sim_wall_s"] for r in done)
        run = statistics.median(r["run_wall_s"] for r in done)
        cpu = statistics.median(r["cpu_s"] for r in done)
        steps = statistics.median(r.get("integrator_steps", 0) for r in done)
        evals = statistics.median(r.get("derivative_evaluations", 0) for r in done)
        failed = sum(r["status"] != "ok" for r in done)
        per_sample += run
        per_sample_cpu += cpu
        note = f"  ({failed} not ok)" if failed else ""
        print(
            f"{strategy:<12} {sim:>10.2f} {run:>10.2f} {cpu:>7.2f} {steps:>8.0f} "
            f"{evals:>8.0f}{note}"
        )
    for label, value in (("run wall", per_sample), ("cpu", per_sample_cpu)):
        print(
            f"extrapolated study ({label}): {spec.count} samples x {value:.2f} s / "
            f"{args.workers} workers = {spec.count * value / args.workers:.0f} s"
        )


if __name__ == "__main__":
    main()
