"""Drake vs a plain scipy ``solve_ivp`` of the 20 s ideal bang-bang run.

Both solve the same case in one process, side by side: the prescribed
120 deg ramp, the switchable viscous damper, bang-bang with the same rules
(hysteretic zero crossings of e, arm time, hold windows that a crossing
restarts). The scipy version is what a careful user would write by hand:
RK45 with event location (crossing, re-arm), restarted at every event, the
ramp knots and window ends as segment boundaries, motor work and damper
energy integrated alongside (as the Drake plant does).

Printed: median wall time of the integration alone over several repeats
(Drake: ``sim_wall_s``, the ``AdvanceTo`` alone), the ratio, and both
solutions' accuracy against the exact solution
(:mod:`seacd_drake.analysis.closed_form`), so the comparison is at stated, measured
accuracy; then the wall time of ``seacd run`` of one case, import included
(subprocess, median).

    python benchmarks/ideal_vs_scipy.py [--repeats 5] [--set KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from seacd_drake.analysis.closed_form import solve_scenario
from seacd_drake.scenarios import make_scenario
from seacd_drake.simulation.experiment import simulate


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


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--set", dest="overrides", action="append", default=[])
    parser.add_argument(
        "--rtol",
        type=float,
        default=1e-7,
        help="scipy relative tolerance (default: matches Drake's accuracy)",
    )
    parser.add_argument("--atol", type=float, default=1e-9, help="scipy absolute tolerance")
    args = parser.parse_args(argv)

    scenario = make_scenario("ideal", overrides=args.overrides)
    exact = solve_scenario(scenario, "bang-bang")
    threshold = math.radians(scenario.control.crossing_hysteresis_deg)
    valid_until = exact.ambiguous_rearm_time(
        threshold, scenario.simulation.max_step, scenario.move.move_start
    )

    settings = [(args.rtol, args.atol), (10 * args.rtol, 10 * args.atol)]
    drake_walls, scipy_walls = [], {tol: [] for tol in settings}
    drake_run, scipy_out = None, {}
    for _ in range(args.repeats):  # interleaved, so load drifts hit both
        drake_run = simulate(scenario, "bang-bang")
        drake_walls.append(drake_run.stats["sim_wall_s"])
        for tol in settings:
            scipy_out[tol] = scipy_bang_bang(scenario, *tol)
            scipy_walls[tol].append(scipy_out[tol][3])
    tr = drake_run.trace
    d_acc = accuracy(exact, tr.time, tr["e"], tr.crossing_times, valid_until)
    d_med = statistics.median(drake_walls)
    sim = scenario.simulation

    print(
        f"ideal bang-bang, {sim.duration:g} s simulated, median of {args.repeats}; "
        f"accuracy vs exact over t < {valid_until:.3f} s"
    )
    print()
    print(
        "| solver | settings | wall (s) | derivative evals | max abs e error (rad) "
        "| max crossing error (s) |"
    )
    print("|---|---|---|---|---|---|")
    scheme = drake_run.stats["integrator"]
    print(
        f"| Drake | {scheme}, accuracy {sim.accuracy:g}, max step {sim.max_step:g} "
        f"| {d_med:.4f} | {drake_run.stats['derivative_evaluations']} | {d_acc[0]:.2e} "
        f"| {d_acc[1]:.2e} |"
    )
    for rtol, atol in settings:
        t, e, crossings, _, nfev = scipy_out[(rtol, atol)]
        s_acc = accuracy(exact, t, e, crossings, valid_until)
        s_med = statistics.median(scipy_walls[(rtol, atol)])
        print(
            f"| scipy solve_ivp | RK45, rtol {rtol:g}, atol {atol:g} | {s_med:.4f} "
            f"| {nfev} | {s_acc[0]:.2e} | {s_acc[1]:.2e} |"
        )
    print()
    s_med = statistics.median(scipy_walls[settings[0]])
    print(
        f"Drake / scipy (rtol {settings[0][0]:g}: max e error no larger than Drake's) "
        f"wall ratio: {d_med / s_med:.2f} (target <= 1.5)"
    )
    wall = seacd_run_wall(max(3, args.repeats // 2), args.overrides)
    print(
        f"`seacd run --strategy bang-bang --json` wall, import included: {wall:.3f} s "
        "(median, target well under 2 s)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
