"""Write ``run_defaults.json``: ``seacd run --json`` of every scenario x strategy
pair at defaults, timing fields dropped and floats rounded to 9 significant
digits. It guards behaviour across refactors (``tests/test_golden.py``); a
change that moves a number regenerates it in a commit of its own, saying why.

    python tests/golden/make_golden.py
"""

from __future__ import annotations

import json
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve().parent
GOLDEN = HERE / "run_defaults.json"
SCENARIOS = ("ideal", "mr", "impact", "testbed")
STRATEGIES = ("passive", "locked", "bang-bang", "trajectory-aware", "clipped-lqr", "mpc")
#: fields that measure the machine, not the model
TIMING_KEYS = ("sim_wall_s",)
TIMING_PREFIXES = ("mpc_solve_us", "mpc_solve_cpu_us")
SIGNIFICANT = 9


def seacd_run(scenario: str, strategy: str) -> dict:
    """The JSON of one ``seacd run`` (its exit code as ``exit``; the error
    line where it printed no JSON), timing fields dropped."""
    sys.path.insert(0, str(HERE.parent))
    from seacd_cli import run_cli

    proc = run_cli("run", "--scenario", scenario, "--strategy", strategy, "--json", timeout=600)
    if proc.stdout.strip():
        out = json.loads(proc.stdout)
    else:
        out = {"error": proc.stderr.strip().splitlines()[-1]}
    out = {
        k: v for k, v in out.items() if k not in TIMING_KEYS and not k.startswith(TIMING_PREFIXES)
    }
    out["exit"] = proc.returncode
    return out


def rounded(value):
    """Floats to ``SIGNIFICANT`` significant digits; the rest as it is."""
    if isinstance(value, float):
        return float(f"{value:.{SIGNIFICANT - 1}e}")
    return value


def run_all(jobs: int = 2) -> dict[str, dict]:
    """Every pair, ``"scenario / strategy"`` -> its rounded JSON."""
    pairs = [(sc, st) for sc in SCENARIOS for st in STRATEGIES]
    with ThreadPoolExecutor(jobs) as pool:
        results = list(pool.map(lambda p: seacd_run(*p), pairs))
    return {
        f"{sc} / {st}": {k: rounded(v) for k, v in r.items()}
        for (sc, st), r in zip(pairs, results, strict=True)
    }


if __name__ == "__main__":
    GOLDEN.write_text(json.dumps(run_all(), indent=1, sort_keys=True) + "\n")
    print(f"wrote {GOLDEN}")
