"""Mutation score of the core modules: how many small code changes the tests catch.

Runs mutmut (3.10) once per *part* of ``[tool.mutmut]`` in pyproject.toml:
the top-level keys are part ``core`` (metrics, damper laws, crossings); each
``[tool.mutmut.parts.NAME]`` table overrides ``only_mutate``, ``source_paths``
and the test selection (``tests``) for its modules, and may narrow the
mutants it counts to some functions (``mutants``, globs of mutant names such
as ``'seacd_drake.studies.sweep.x_read_rows*'``). Each part has its own
``mutants/NAME`` folder and its own fast tests; mutmut maps each function to
the tests of the selection that execute it and runs each mutant against
those only. A mutant no test executes counts as not killed. Prints, per
module, killed / total and the survivors. Not part of CI: minutes.

    pip install mutmut
    python benchmarks/mutation.py [--part NAME ...] [--keep] [--survivors [--diff]]
                                  [--jobs N] [GLOB ...]

Part ``plant-body`` (only when named) is not mutmut's: ``SeaPlant``'s
methods sit inside a decorated template function, which mutmut skips, so
``benchmarks/plant_mutation.py`` mutates them with its own AST mutator
(``--plant-sample N`` runs N sites drawn with a fixed seed; one at a time).

GLOB selects mutants by name within the parts' own (e.g.
``'seacd_drake.metrics.trace*'``); ``--keep`` reuses the results of an
earlier run in ``mutants/NAME`` (mutmut reruns only what changed), else they
are cleared first.
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import re
import shutil
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parent.parent
_LINE = re.compile(r"^\s*(?P<name>\S+?)__mutmut_(?P<n>\d+):\s*(?P<status>.+?)\s*$")
#: statuses that count as a test catching the mutant
_CAUGHT = {"killed", "timeout", "segfault"}
#: mutmut with some of its configuration replaced (argv[1], JSON): mutmut
#: reads [tool.mutmut] only, so a part's keys are laid over it here
_BOOT = """
import json, sys
import mutmut.configuration as configuration
overlay = json.loads(sys.argv[1])
read = configuration._config_reader
def reader():
    base = read()
    return lambda key, default: overlay[key] if key in overlay else base(key, default)
configuration._config_reader = reader
from mutmut.__main__ import cli
sys.argv = ["mutmut", *sys.argv[2:]]
cli()
"""


def parts() -> dict[str, dict]:
    """``name -> {"overlay": mutmut keys, "mutants": globs}`` from pyproject.toml."""
    table = tomllib.loads((ROOT / "pyproject.toml").read_text("utf-8"))["tool"]["mutmut"]
    found = {"core": {"overlay": {}, "mutants": ["*"]}}
    for name, part in table.get("parts", {}).items():
        overlay = {k: v for k, v in part.items() if k not in ("tests", "mutants")}
        if "tests" in part:
            overlay["pytest_add_cli_args_test_selection"] = part["tests"]
        found[name] = {"overlay": overlay, "mutants": part.get("mutants", ["*"])}
    for name, part in found.items():
        part["overlay"]["mutants_dir"] = f"mutants/{name}"
    return found


def _mutmut(overlay: dict, *args: str) -> list[str]:
    return [sys.executable, "-c", _BOOT, json.dumps(overlay), *args]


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


def _selected(name: str, globs: list[str]) -> bool:
    return any(fnmatch.fnmatchcase(name, g) for g in globs)


def run_part(name: str, part: dict, globs: list[str], keep: bool, jobs: int | None) -> dict | int:
    """Run one part; its results by module (only the part's mutants), or
    mutmut's exit status if it failed."""
    overlay = part["overlay"]
    if not keep:
        shutil.rmtree(ROOT / overlay["mutants_dir"], ignore_errors=True)
    wanted = [g for g in globs if _selected(g, part["mutants"])] if globs else part["mutants"]
    if not wanted:
        return {}
    jobs_args = ["--max-children", str(jobs)] if jobs else []
    run = subprocess.run(
        _mutmut(overlay, "run", *jobs_args, *wanted),
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        check=False,
    )
    if run.returncode not in (0, 1):
        print(f"part {name}: mutmut run exited {run.returncode}", file=sys.stderr)
        return run.returncode
    out = subprocess.run(
        _mutmut(overlay, "results", "--all", "true"),
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    results = {}
    for module, rows in parse_results(out).items():
        rows = [(m, s) for m, s in rows if _selected(m, part["mutants"])]
        if rows:
            results[module] = rows
    return results


def main() -> int:
    known = parts()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("globs", nargs="*", help="mutant names to run (globs)")
    ap.add_argument(
        "--part",
        action="append",
        choices=[*sorted(known), "plant-body"],
        help="parts to run (default: all of [tool.mutmut]; plant-body only when named)",
    )
    ap.add_argument("--plant-sample", type=int, help="plant-body: run this many sites (seed 0)")
    ap.add_argument("--keep", action="store_true", help="reuse mutants/ of an earlier run")
    ap.add_argument("--survivors", action="store_true", help="list every survivor")
    ap.add_argument("--diff", action="store_true", help="with --survivors: each one's diff")
    ap.add_argument("--jobs", type=int, help="mutants run at once (default: one per CPU)")
    args = ap.parse_args()
    results: dict[str, list[tuple[str, str]]] = {}
    if args.part and "plant-body" in args.part:
        sys.path.insert(0, str(ROOT / "benchmarks"))
        import plant_mutation

        sample = [] if args.plant_sample is None else ["--sample", str(args.plant_sample)]
        status = plant_mutation.main(sample)
        args.part = [p for p in args.part if p != "plant-body"]
        if status or not args.part:
            return status
    for name in args.part or list(known):
        got = run_part(name, known[name], args.globs, args.keep, args.jobs)
        if isinstance(got, int):
            return got
        results.update(got)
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
                    if args.diff:
                        print(_diff(known, name))
    return 0


def _diff(known: dict, mutant: str) -> str:
    """The changed lines of ``mutant`` (``mutmut show``, in its part's folder)."""
    for part in known.values():
        if _selected(mutant, part["mutants"]):
            shown = subprocess.run(
                _mutmut(part["overlay"], "show", mutant),
                cwd=ROOT,
                capture_output=True,
                text=True,
                check=False,
            ).stdout
            if shown.strip():
                lines = shown.splitlines()
                changed = [
                    f"      {x}"
                    for x in lines
                    if x[:1] in "+-" and not x.startswith(("+++", "---"))
                ]
                return "\n".join(changed)
    return "      (no diff found)"


if __name__ == "__main__":
    raise SystemExit(main())
