"""Sweep throughput: runs per second on 1 worker and on 2, and their ratio.

    python benchmarks/sweep_scaling.py [--runs 32] [--repeats 3] [--dask]

The same grid (ideal scenario at its defaults, 20 s simulated, bang-bang
and trajectory-aware over b_high) is swept into fresh files, alternating 1 worker (in
this process: the fastest single-worker path) and 2 worker processes (and
an embedded Dask LocalCluster of 2 workers with --dask), ``repeats`` times
each. Wall time covers everything a user waits for: pool or cluster
start-up, the runs, writing the rows. Prints the median runs/s of each
and the ratio to the 1-worker median, with the load average, since other
processes on the machine take cores too; and, as the machine's own ceiling
at that moment, the same ratio for a pure-Python CPU loop (no I/O, no
shared state) in 1 and 2 processes.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import statistics
import tempfile
import time
from pathlib import Path

from seacd_drake.studies.sweep import parse_spec, run_sweep


def spec_of(runs: int):
    n = max(runs // 2, 1)
    b_high = [round(10.0 * (200.0 / 10.0) ** (i / max(n - 1, 1)), 3) for i in range(n)]
    return parse_spec(
        {
            "scenario": "ideal",
            "strategies": ["bang-bang", "trajectory-aware"],
            "grid": {"b_high": b_high},
        }
    )


def _burn(n: int) -> int:
    total = 0
    for i in range(n):
        total += i * i
    return total


def ceiling_ratio(n: int = 10_000_000) -> float:
    """Speed-up of two processes over one on a pure CPU loop, right now."""
    start = time.perf_counter()
    _burn(n)
    _burn(n)
    serial = time.perf_counter() - start
    start = time.perf_counter()
    with multiprocessing.get_context("fork").Pool(2) as pool:
        pool.map(_burn, [n, n])
    return serial / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=32)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--dask", action="store_true", help="also an embedded LocalCluster")
    args = parser.parse_args()
    spec = spec_of(args.runs)
    modes = {"1 worker (in-process)": dict(workers=1), "2 worker processes": dict(workers=2)}
    if args.dask:
        modes["Dask LocalCluster, 2 workers"] = dict(workers=2, scheduler="local")
    rates: dict[str, list[float]] = {name: [] for name in modes}
    ceilings: list[float] = []
    print(f"cores {os.cpu_count()}, load average at start {os.getloadavg()}")
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.repeats):
            ceilings.append(ceiling_ratio())
            for i, (name, kwargs) in enumerate(modes.items()):
                out = Path(tmp) / f"r{r}_{i}.csv"
                start = time.perf_counter()
                report = run_sweep(spec, out, progress=False, **kwargs)
                wall = time.perf_counter() - start
                assert report.complete and report.failed == 0, report
                rates[name].append(report.ran / wall)
                print(
                    f"  repeat {r}: {name}: {report.ran} runs in {wall:.2f} s = "
                    f"{report.ran / wall:.3f} runs/s",
                    flush=True,
                )
    base = statistics.median(rates["1 worker (in-process)"])
    print(f"load average at end {os.getloadavg()}")
    print(
        f"machine ceiling (CPU loop, 2 processes vs 1): median "
        f"{statistics.median(ceilings):.2f} of {[round(c, 2) for c in ceilings]}"
    )
    for name, values in rates.items():
        median = statistics.median(values)
        print(f"{name}: median {median:.3f} runs/s, ratio to 1 worker {median / base:.2f}")


if __name__ == "__main__":
    main()
