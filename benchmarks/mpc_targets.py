"""Measure the MPC targets of issue 5 and print every figure with its command.

    python benchmarks/mpc_targets.py [--part ideal|mr|testbed|speed|all]

* ideal, ``effort_budget=2.0`` at ``b_high`` 10, 50, 200: MPC with preview
  against the offline optimum (same budget) and control 1; MPC without
  preview against control 1. ISE always with the damping effort.
* mr, 5 and 10 kPa: MPC against bang-bang (overshoot, ringing, effort, ISE).
* testbed, seeds 0-4 (the 0.2 s servo): MPC against the thesis' bang-bang
  (largest error after the crossing, damping effort, late peak-to-peak of
  the measured error and of the arm's tracking error), and ``locked``'s
  late peak-to-peak: what no caliper command can go below.
* speed: median / p99 update+solve at N = 40 (wall and CPU), and a 20 s
  ideal run with the MPC at 1 kHz against real time.

Figures are printed, never asserted: a target not met shows as ``NOT MET``.
Each line names the ``seacd`` command that gives the same numbers.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from seacd_drake.scenarios import make_scenario
from seacd_drake.simulation.experiment import simulate
from seacd_drake.studies.optimal import optimal_schedule


def _verdict(ok: bool) -> str:
    return "met" if ok else "NOT MET"


def _cmd(kind: str, strategy: str, sets: list[str]) -> str:
    tail = " ".join(f"--set {s}" for s in sets)
    if strategy == "optimal":
        return f"seacd optimal --scenario {kind} {tail} --json"
    return f"seacd run --scenario {kind} --strategy {strategy} {tail} --json"


def _run(kind: str, strategy: str, sets: list[str]) -> dict:
    scenario = make_scenario(kind, overrides=sets)
    if strategy == "optimal":
        summary = optimal_schedule(scenario).summary()
    else:
        summary = simulate(scenario, strategy).summary()

    def value(key: str) -> float:  # nan when missing (None), e.g. still ringing
        v = summary.get(key)
        return float("nan") if v is None else v

    print(
        f"  {value('ise_deg2s'):10.1f} deg²·s  effort {value('damping_effort_s'):6.3f} s  "
        f"overshoot {value('max_overshoot_deg'):7.2f} deg  "
        f"ringing {value('ringing_time_s'):6.3f} s   "
        f"<- {_cmd(kind, strategy, sets)}",
        flush=True,
    )
    return summary


def ideal_targets() -> None:
    print("== ideal, effort_budget = 2.0 s (control 1's effort at hold window 0.4 s)")
    for b_high in (10, 50, 200):
        sets = [f"b_high={b_high}", "effort_budget=2.0"]
        print(f"-- b_high = {b_high}")
        c1 = _run("ideal", "bang-bang", [f"b_high={b_high}"])
        opt = _run("ideal", "optimal", sets)
        mpc = _run("ideal", "mpc", sets)
        reactive = _run("ideal", "mpc", [*sets, "preview=false"])
        kept = mpc["damping_effort_s"] <= 2.0 + 1e-9
        r_opt = mpc["ise_deg2s"] / opt["ise_deg2s"]
        r_c1 = mpc["ise_deg2s"] / c1["ise_deg2s"]
        r_re = reactive["ise_deg2s"] / c1["ise_deg2s"]
        print(f"   MPC keeps the budget: {mpc['damping_effort_s']:.4f} <= 2.0: {_verdict(kept)}")
        print(f"   MPC / optimum ISE = {r_opt:.4f} (target <= 1.10): {_verdict(r_opt <= 1.10)}")
        print(f"   MPC / control 1 ISE = {r_c1:.4f} (target <= 0.60): {_verdict(r_c1 <= 0.60)}")
        print(
            f"   no preview / control 1 ISE = {r_re:.4f} (target < 1), effort "
            f"{reactive['damping_effort_s']:.4f}: "
            f"{_verdict(r_re < 1 and reactive['damping_effort_s'] <= 2.0 + 1e-9)}"
        )


def mr_targets() -> None:
    print("== mr: MPC against bang-bang (W = 0.4 s)")
    for stress in ("5e3", "10e3"):
        print(f"-- yield_stress_on = {stress} Pa")
        sets = [f"yield_stress_on={stress}", "duration=8"]
        bb = _run("mr", "bang-bang", sets)
        mpc = _run("mr", "mpc", sets)

        for key, limit in (
            ("max_overshoot_deg", 0.5),
            ("ringing_time_s", 0.6),
            ("damping_effort_s", 0.5),
            ("ise_deg2s", 1.0),
        ):
            a, b = mpc.get(key), bb.get(key)
            r = None if a is None or b in (None, 0) else a / b
            text = "n/a" if r is None else f"{r:.3f}"
            print(
                f"   {key}: MPC / bang-bang = {text} (target <= {limit}): "
                f"{_verdict(r is not None and r <= limit)}"
            )


def testbed_targets() -> None:
    print("== testbed, seeds 0-4: MPC against the thesis' bang-bang (and locked)")
    seeds = range(5)
    for seed in seeds:
        print(f"-- seed = {seed}")
        sets = [f"seed={seed}"]
        bb = _run("testbed", "bang-bang", sets)
        mpc = _run("testbed", "mpc", sets)
        locked = _run("testbed", "locked", sets)
        below = bb["max_overshoot_deg"] - mpc["max_overshoot_deg"]
        print(
            f"   largest error {mpc['max_overshoot_deg']:.2f} vs {bb['max_overshoot_deg']:.2f} "
            f"deg: {below:.2f} below (target >= 15): {_verdict(below >= 15.0)}"
        )
        print(
            f"   damping effort {mpc['damping_effort_s']:.3f} vs "
            f"{bb['damping_effort_s']:.3f} s (target: no more): "
            f"{_verdict(mpc['damping_effort_s'] <= bb['damping_effort_s'])}"
        )
        late = mpc["late_peak_to_peak_deg"]
        print(
            f"   late peak-to-peak of the measured error {late:.2f} deg (target < 2): "
            f"{_verdict(late < 2.0)}; bang-bang {bb['late_peak_to_peak_deg']:.2f}, "
            f"locked {locked['late_peak_to_peak_deg']:.2f}; of the arm's tracking error "
            f"{mpc['late_tracking_peak_to_peak_deg']:.2f} (bang-bang "
            f"{bb['late_tracking_peak_to_peak_deg']:.2f}, locked "
            f"{locked['late_tracking_peak_to_peak_deg']:.2f})"
        )


def speed_targets() -> None:
    print(
        "== speed: 20 s ideal run, MPC at 1 kHz, N = 40 "
        f"(machine load {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)"
    )
    scenario = make_scenario("ideal", overrides=["duration=20"])
    start = time.perf_counter()
    run = simulate(scenario, "mpc")
    wall = time.perf_counter() - start
    s = run.summary()
    print(
        f"   update+solve wall median {s['mpc_solve_us_median']:.1f} µs (target <= 200): "
        f"{_verdict(s['mpc_solve_us_median'] <= 200)}"
    )
    print(
        f"   update+solve wall p99 {s['mpc_solve_us_p99']:.1f} µs (target <= 1000): "
        f"{_verdict(s['mpc_solve_us_p99'] <= 1000)}"
    )
    print(
        f"   update+solve CPU median {s['mpc_solve_cpu_us_median']:.1f} µs, p99 "
        f"{s['mpc_solve_cpu_us_p99']:.1f} µs; solver iterations median "
        f"{s['mpc_iterations_median']:.0f} (an active-set answer counts 1); fallbacks "
        f"{s['mpc_fallbacks']}; {s['mpc_solving_updates']} of {s['mpc_updates']} updates "
        f"solved a QP; {s.get('mpc_active_set_solves')} of {s.get('mpc_qp_solves')} QPs "
        "answered by the active-set shortcut"
    )
    print(
        f"   20 s simulated in {s['sim_wall_s']:.2f} s wall ({wall:.2f} s with build): "
        f"{_verdict(s['sim_wall_s'] < 20.0)}   <- {_cmd('ideal', 'mpc', ['duration=20'])}"
    )


PARTS = {
    "ideal": ideal_targets,
    "mr": mr_targets,
    "testbed": testbed_targets,
    "speed": speed_targets,
}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", choices=[*PARTS, "all"], default="all")
    args = parser.parse_args(argv)
    for name, part in PARTS.items():
        if args.part in (name, "all"):
            part()
    return 0


if __name__ == "__main__":
    sys.exit(main())
