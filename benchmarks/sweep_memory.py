"""Sweep memory: each worker's peak RSS against the number of runs N.

    python benchmarks/sweep_memory.py [--runs 20 60 180] [--baseline]

For each N, a copy of ``examples/sweeps/robustness_ideal.yaml`` with
``count = N / 5`` (its 5 strategies on N / 5 plants) is swept on 2 workers
by ``python -m seacd_drake.cli sweep`` in a child process. This process
reads every worker's peak resident set (``VmHWM`` in ``/proc/PID/status``,
the kernel's own high-water mark) every 0.2 s, and joins it with the runs
each worker did (the sweep's ``worker`` column). Flat memory means the
largest peak does not grow with N. ``--baseline`` also runs each N with
workers never replaced (``tasks_per_worker=None``: every run in the same
two processes), alternated with the default, for the ratio. Linux only
(``/proc``).
"""

from __future__ import annotations

import argparse
import csv
import os
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import yaml

SPEC = Path(__file__).resolve().parents[1] / "examples" / "sweeps" / "robustness_ideal.yaml"
#: the child: the CLI's sweep, with worker replacement switched off for the baseline
CHILD = """
import functools, sys
import seacd_drake.studies.sweep as sweep
if sys.argv[1] == "baseline":
    sweep.resilient_map = functools.partial(sweep.resilient_map, tasks_per_worker=None)
from seacd_drake.cli.main import main
sys.exit(main(sys.argv[2:]))
"""


def _children(pid: int) -> set[int]:
    found = set()
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                found.add(int(entry))
    return found


def _peak_kb(pid: int) -> int | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
    except OSError:
        return None
    return None


def sweep(runs: int, mode: str, folder: Path) -> tuple[float, dict[int, int], Counter]:
    """Wall time, peak KB per worker pid, runs per worker pid."""
    spec = yaml.safe_load(SPEC.read_text())
    spec["random"]["count"] = max(1, runs // len(spec["strategies"]))
    spec_path = folder / f"spec_{runs}_{mode}.yaml"
    spec_path.write_text(yaml.safe_dump(spec))
    out = folder / f"rows_{runs}_{mode}.csv"
    command = [sys.executable, "-c", CHILD, mode, "sweep", str(spec_path), "--workers", "2"]
    start = time.perf_counter()
    child = subprocess.Popen(
        [*command, "--out", str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    peaks: dict[int, int] = {}
    while child.poll() is None:
        for pid in _children(child.pid):
            kb = _peak_kb(pid)
            if kb is not None:
                peaks[pid] = max(peaks.get(pid, 0), kb)
        time.sleep(0.2)
    wall = time.perf_counter() - start
    if child.returncode != 0:
        raise SystemExit(f"the sweep failed: {child.stderr.read().decode()[-2000:]}")
    with out.open(newline="") as f:
        done = Counter(int(row["worker"].rsplit(":", 1)[1]) for row in csv.DictReader(f))
    return wall, peaks, done


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, nargs="+", default=[20, 60, 180])
    parser.add_argument("--baseline", action="store_true", help="also workers never replaced")
    args = parser.parse_args()
    modes = ["default", "baseline"] if args.baseline else ["default"]
    print(f"cores {os.cpu_count()}, load average at start {os.getloadavg()}")
    print("| N | workers | processes | runs per process | largest peak RSS, MB | wall, s |")
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for runs in args.runs:
            for mode in modes:
                wall, peaks, done = sweep(runs, mode, Path(tmp))
                # processes that ran no run (e.g. multiprocessing's helpers) are left out
                worked = {pid: peaks.get(pid, 0) for pid in done}
                label = "replaced (default)" if mode == "default" else "never replaced"
                per = ", ".join(str(done[p]) for p in sorted(done))
                print(
                    f"| {sum(done.values())} | {label} | {len(done)} | {per} | "
                    f"{max(worked.values()) / 1024:.0f} | {wall:.0f} |",
                    flush=True,
                )
    print(f"load average at end {os.getloadavg()}")


if __name__ == "__main__":
    main()
