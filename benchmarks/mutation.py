"""Mutation score of the core modules: how many small code changes the tests catch.

Runs mutmut (configured in pyproject.toml ``[tool.mutmut]``: the modules in
``only_mutate``, the fast test files in ``pytest_add_cli_args_test_selection``;
mutmut maps each function to the tests that execute it, so each mutant runs
only those) and prints, per module, killed / total and the survivors. A
mutant no test executes counts as not killed. Not part of CI: minutes.

    pip install mutmut
    python benchmarks/mutation.py [--keep] [--survivors] [GLOB ...]

GLOB selects mutants by name (e.g. ``'seacd_drake.metrics.trace*'``);
``--keep`` reuses the results of an earlier run in ``mutants/`` (mutmut
reruns only what changed), else they are cleared first.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
_LINE = re.compile(r"^\s*(?P<name>\S+?)__mutmut_(?P<n>\d+):\s*(?P<status>.+?)\s*$")
#: statuses that count as a test catching the mutant
_CAUGHT = {"killed", "timeout", "segfault"}


def _mutmut() -> list[str]:
    exe = Path(sys.executable).with_name("mutmut")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "mutmut"]


def parse_results(text: str) -> dict[str, list[tuple[str, str]]]:
    """``module -> [(mutant, status)]`` from ``mutmut results --all true``."""
    by_module: dict[str, list[tuple[str, str]]] = defaultdict(list)
    for line in text.splitlines():
        m = _LINE.match(line)
        if not m:
            continue
        func = m["name"]
        # names are module.x_func or module.xǁClassǁmethod
        module = re.split(r"\.x[_ǁ]", func, maxsplit=1)[0]
        by_module[module].append((f"{func}__mutmut_{m['n']}", m["status"]))
    return dict(by_module)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("globs", nargs="*", help="mutant names to run (globs)")
    ap.add_argument("--keep", action="store_true", help="reuse mutants/ of an earlier run")
    ap.add_argument("--survivors", action="store_true", help="list every survivor")
    args = ap.parse_args()
    if not args.keep:
        shutil.rmtree(ROOT / "mutants", ignore_errors=True)
    run = subprocess.run(
        [*_mutmut(), "run", *args.globs], cwd=ROOT, stdout=subprocess.DEVNULL, check=False
    )
    if run.returncode not in (0, 1):
        print(f"mutmut run exited {run.returncode}", file=sys.stderr)
        return run.returncode
    out = subprocess.run(
        [*_mutmut(), "results", "--all", "true"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    results = parse_results(out)
    total_k = total_n = 0
    print(f"{'module':45s} {'killed':>7s} {'total':>6s} {'score':>6s}  survived  no-tests")
    for module in sorted(results):
        rows = results[module]
        killed = sum(s in _CAUGHT for _, s in rows)
        survived = [n for n, s in rows if s == "survived"]
        untested = [n for n, s in rows if s == "no tests"]
        total_k, total_n = total_k + killed, total_n + len(rows)
        score = killed / len(rows)
        print(
            f"{module:45s} {killed:7d} {len(rows):6d} {score:6.1%}  "
            f"{len(survived):8d}  {len(untested):8d}"
        )
    if total_n:
        print(f"{'all':45s} {total_k:7d} {total_n:6d} {total_k / total_n:6.1%}")
    if args.survivors:
        for module in sorted(results):
            for name, status in results[module]:
                if status not in _CAUGHT:
                    print(f"  {status:9s} {name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
