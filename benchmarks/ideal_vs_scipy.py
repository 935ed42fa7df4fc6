"""Drake vs a plain scipy ``solve_ivp`` of the 20 s ideal bang-bang run.

Both solve the same case in one process, side by side: the prescribed
120 deg ramp, the switchable viscous damper, bang-bang with the same rules
(hysteretic zero crossings of e, arm time, hold windows that a crossing
restarts). The scipy version is what a careful user would write by hand:
RK45 with event location (crossing, re-arm), restarted at every event, the
ramp knots and window ends as segment boundaries, motor work and damper
energy integrated alongside (as the Drake plant does).

Drake runs twice per repeat: with the plant it builds (the compiled
``CompiledSeaPlant``, C++) and with the Python ``SeaPlant`` (the baseline,
``COMPILE_SMOOTH_PLANTS = False``); scipy runs on a ladder of tolerances.
All interleaved, so load drifts hit every row. Printed: median wall time of
the integration alone (Drake: ``sim_wall_s``, the ``AdvanceTo`` alone), each
solution's accuracy against the exact solution
(:mod:`seacd_drake.analysis.closed_form`), and the ratios against the scipy
peer *at the same accuracy*: the loosest tolerance of the ladder whose
errors (max e error and max crossing-time error) are no larger than
Drake's. ``--integrators`` adds Drake's other schemes at the same accuracy
(the measurement behind the scenario's choice), ``--profile N`` a cProfile
of one ``AdvanceTo`` of each plant (its own time and the N heaviest
callbacks), and the last line the wall time of ``seacd run`` of one case,
import included (subprocess).

    python benchmarks/ideal_vs_scipy.py [--repeats 7] [--integrators] [--profile 12]
"""

from __future__ import annotations

import argparse
import cProfile
import json
import math
import os
import pstats
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

import seacd_drake.systems.plant as plant_module
from seacd_drake.analysis.closed_form import solve_scenario
from seacd_drake.diagrams import build
from seacd_drake.scenarios import make_scenario
from seacd_drake.simulation.experiment import make_simulator, simulate


def scipy_bang_bang(scenario, rtol: float, atol: float):
    """Bang-bang ideal run with ``solve_ivp``; returns (t, e, crossings, wall_s, nfev)."""
    Jl, k = scenario.Jl, scenario.k
    b0 = scenario.damper.b0
    b_high = b0 + scenario.damper.b_high
    c = scenario.control
    threshold = math.radians(c.crossing_hysteresis_deg)
    arm_time = scenario.move.move_start + c.arm_delay
    motion = scenario.move.motion()
    knots = [t for t in motion.breaks if t > 0]
    t_end = scenario.simulation.duration

    def rhs(t, y, wm, b):
        e, wl = y[0], y[1]
        edot = wl - wm
        tau = k * e + b * edot
        return [edot, -tau / Jl, -tau * wm, b * edot * edot]

    def crossing(t, y, wm, b):
        return y[0]

    crossing.terminal = True

    def rearm(t, y, wm, b):
        return abs(y[0]) - threshold

    rearm.terminal = True
    rearm.direction = 1.0

    start = time.perf_counter()
    t, y = 0.0, np.zeros(4)
    armed, window_end, b = False, -math.inf, b0
    ts, es, crossings, nfev = [0.0], [0.0], [], 0
    while t < t_end:
        wm = motion.evaluate(t)[1]
        stops = [t_end] + [tk for tk in knots if tk > t]
        if window_end > t:
            stops.append(window_end)
        t_stop = min(stops)
        sol = solve_ivp(
            rhs,
            (t, t_stop),
            y,
            method="RK45",
            rtol=rtol,
            atol=atol,
            events=[crossing if armed else rearm],
            args=(wm, b),
        )
        nfev += sol.nfev
        ts.extend(sol.t[1:])
        es.extend(sol.y[0, 1:])
        if sol.status == 1:  # an event ended the segment
            t, y = float(sol.t_events[0][0]), sol.y_events[0][0].copy()
            ts.append(t)
            es.append(y[0])
            if armed:
                crossings.append(t)
                armed = False
                if t >= arm_time:
                    window_end, b = max(window_end, t + c.hold_window), b_high
            else:
                armed = True
        else:
            t, y = t_stop, sol.y[:, -1].copy()
            if t == window_end:
                window_end, b = -math.inf, b0
    wall = time.perf_counter() - start
    return np.array(ts), np.array(es), np.array(crossings), wall, nfev


def accuracy(exact, t, e, crossings, valid_until):
    """(max |e - exact|, max crossing-time error) before ``valid_until``."""
    keep = t < valid_until
    e_err = float(np.max(np.abs(e[keep] - exact.e(t[keep]))))
    truth = np.array([tc for tc, _ in exact.crossings if tc < valid_until])
    mine = crossings[crossings < valid_until]
    if mine.size != truth.size:
        return e_err, math.inf
    return e_err, float(np.max(np.abs(mine - truth)))


def seacd_run_wall(repeats: int, overrides: list[str]) -> float:
    # the console script of the Python running this benchmark (a venv's own)
    exe = shutil.which("seacd", path=str(Path(sys.executable).parent)) or "seacd"
    cmd = [exe, "run", "--scenario", "ideal", "--strategy", "bang-bang", "--json"]
    for o in overrides:
        cmd += ["--set", o]
    walls = []
    for _ in range(repeats):
        start = time.perf_counter()
        out = subprocess.run(cmd, capture_output=True, text=True, check=True)
        walls.append(time.perf_counter() - start)
        json.loads(out.stdout)
    return statistics.median(walls)


#: scipy tolerances tried (atol = rtol / 100, as the defaults before)
RTOL_LADDER = (1e-7, 1.5e-7, 2e-7, 3e-7, 5e-7, 1e-6)
#: Drake's other schemes, timed with ``--integrators``
OTHER_INTEGRATORS = ("runge_kutta3", "bogacki_shampine3", "radau3")


def drake_run(scenario, compiled: bool):
    """One Drake run with the compiled plant or the Python one."""
    saved = plant_module.COMPILE_SMOOTH_PLANTS
    plant_module.COMPILE_SMOOTH_PLANTS = compiled
    try:
        return simulate(scenario, "bang-bang")
    finally:
        plant_module.COMPILE_SMOOTH_PLANTS = saved


def profile_lines(scenario, compiled: bool, count: int, runs: int = 3) -> str:
    """cProfile of ``AdvanceTo`` (the simulation alone, no metrics), per run
    over ``runs``: its own time (C++, and the Python/C++ crossings), then
    the ``count`` heaviest Python callbacks Drake calls, by cumulative time."""
    saved = plant_module.COMPILE_SMOOTH_PLANTS
    plant_module.COMPILE_SMOOTH_PLANTS = compiled
    profiler = cProfile.Profile()
    try:
        for _ in range(runs):
            built = build(scenario, "bang-bang")
            simulator = make_simulator(built, scenario)
            simulator.Initialize()
            profiler.enable()
            simulator.AdvanceTo(scenario.simulation.duration)
            profiler.disable()
            simulator.clear_monitor()
    finally:
        plant_module.COMPILE_SMOOTH_PLANTS = saved
    advance = "<built-in method pydrake.systems.analysis.AdvanceTo>"
    total = own = 0.0
    callbacks = []
    for func, (_, _, tottime, cumtime, callers) in pstats.Stats(profiler).stats.items():
        if func[2] == advance:
            total, own = cumtime / runs, tottime / runs
        for caller, (_, calls, _, cum) in callers.items():
            if caller[2] == advance:
                name = f"{Path(func[0]).name}:{func[2]}"
                callbacks.append((cum / runs, calls // runs, name))
    lines = [
        f"AdvanceTo under cProfile {total * 1e3:.1f} ms a run (mean of {runs}); its own "
        f"time (C++ and the Python/C++ crossings) {own * 1e3:.1f} ms; Python callbacks:"
    ]
    for cum, calls, name in sorted(callbacks, reverse=True)[:count]:
        lines.append(f"  {cum * 1e3:7.2f} ms  {calls:5d} calls  {name}")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--set", dest="overrides", action="append", default=[])
    parser.add_argument("--integrators", action="store_true", help="time Drake's other schemes")
    parser.add_argument("--profile", type=int, default=0, help="print N cProfile lines")
    args = parser.parse_args(argv)

    scenario = make_scenario("ideal", overrides=args.overrides)
    exact = solve_scenario(scenario, "bang-bang")
    threshold = math.radians(scenario.control.crossing_hysteresis_deg)
    valid_until = exact.ambiguous_rearm_time(
        threshold, scenario.simulation.max_step, scenario.move.move_start
    )

    def acc(run):
        tr = run.trace
        return accuracy(exact, tr.time, tr["e"], tr.crossing_times, valid_until)

    labels = {True: "Drake, compiled plant (default)", False: "Drake, Python plant (before)"}
    drake_walls = {True: [], False: []}
    drake_last = {}
    scipy_walls = {r: [] for r in RTOL_LADDER}
    scipy_last = {}
    for compiled in (True, False):  # warm both (imports, first diagram)
        drake_run(scenario, compiled)
    for _ in range(args.repeats):  # interleaved, so load drifts hit every row
        for compiled in (True, False):
            drake_last[compiled] = drake_run(scenario, compiled)
            drake_walls[compiled].append(drake_last[compiled].stats["sim_wall_s"])
        for rtol in RTOL_LADDER:
            scipy_last[rtol] = scipy_bang_bang(scenario, rtol, rtol / 100)
            scipy_walls[rtol].append(scipy_last[rtol][3])
    med = {c: statistics.median(w) for c, w in drake_walls.items()}
    d_acc = {c: acc(r) for c, r in drake_last.items()}
    s_med = {r: statistics.median(w) for r, w in scipy_walls.items()}
    s_acc = {}
    for rtol, (t, e, crossings, _, _) in scipy_last.items():
        s_acc[rtol] = accuracy(exact, t, e, crossings, valid_until)
    # the peer: the loosest tolerance at least as accurate as Drake (default plant)
    ok = [r for r in RTOL_LADDER if s_acc[r][0] <= d_acc[True][0] and s_acc[r][1] <= d_acc[True][1]]
    peer = max(ok) if ok else min(RTOL_LADDER)

    sim = scenario.simulation
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(
        f"ideal bang-bang, {sim.duration:g} s simulated, median of {args.repeats} "
        f"(interleaved, load {load:.1f}); accuracy vs exact over t < {valid_until:.3f} s"
    )
    print()
    print(
        "| solver | settings | wall (s) | steps | derivative evals "
        "| max abs e error (rad) | max crossing error (s) |"
    )
    print("|---|---|---|---|---|---|---|")
    for compiled in (True, False):
        run = drake_last[compiled]
        print(
            f"| {labels[compiled]} | {run.stats['integrator']}, accuracy {sim.accuracy:g}, "
            f"max step {sim.max_step:g} | {med[compiled]:.4f} | {run.stats['integrator_steps']} "
            f"| {run.stats['derivative_evaluations']} | {d_acc[compiled][0]:.2e} "
            f"| {d_acc[compiled][1]:.2e} |"
        )
    for rtol in RTOL_LADDER:
        t, _, _, _, nfev = scipy_last[rtol]
        mark = " (peer)" if rtol == peer else ""
        print(
            f"| scipy solve_ivp{mark} | RK45, rtol {rtol:g}, atol {rtol / 100:g} "
            f"| {s_med[rtol]:.4f} | | {nfev} | {s_acc[rtol][0]:.2e} | {s_acc[rtol][1]:.2e} |"
        )
    print()
    verdict = "met" if med[True] <= s_med[peer] else "NOT MET"
    print(
        f"peer: scipy at rtol {peer:g}, the loosest of the ladder with both errors no "
        f"larger than Drake's{'' if ok else ' (none is: the tightest shown)'}"
    )
    print(
        f"Drake / scipy peer wall ratio: {med[True] / s_med[peer]:.2f} "
        f"(target <= 1.0: {verdict}); before (Python plant): {med[False] / s_med[peer]:.2f}; "
        f"compiled / Python plant: {med[True] / med[False]:.2f}"
    )
    if args.integrators:
        print()
        print(
            "| Drake scheme (compiled plant) | wall (s) | steps | evals "
            "| max e error | crossing error |"
        )
        print("|---|---|---|---|---|---|")
        for name in OTHER_INTEGRATORS:
            other = make_scenario("ideal", overrides=[*args.overrides, f"integrator={name}"])
            walls = []
            for _ in range(max(1, args.repeats // 2)):
                run = drake_run(other, True)
                walls.append(run.stats["sim_wall_s"])
            a = acc(run)
            print(
                f"| {name} | {statistics.median(walls):.4f} | {run.stats['integrator_steps']} "
                f"| {run.stats['derivative_evaluations']} | {a[0]:.2e} | {a[1]:.2e} |"
            )
    if args.profile:
        for compiled in (True, False):
            print()
            print(f"cProfile, one AdvanceTo, {labels[compiled]}:")
            print(profile_lines(scenario, compiled, args.profile))
    wall = seacd_run_wall(max(3, args.repeats // 2), args.overrides)
    print(
        f"`seacd run --strategy bang-bang --json` wall, import included: {wall:.3f} s "
        "(median, target well under 2 s)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
