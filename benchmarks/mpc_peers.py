"""The ideal MPC's QPs against peer QP solvers, and the same MPC in do-mpc.

    python benchmarks/mpc_peers.py [--duration 20] [--runs 3] [--passes 3] [--steps 200]

0. Closed loop: the ideal run with the MPC, ``--runs`` times with the
   default backend (daqp-direct) and with ``qp_solver=osqp``, alternated in
   one process: the update+solve wall and CPU median and p99 of
   ``seacd run --json`` (median over the runs).
1. Records the QPs of one ideal MPC run (``seacd run --scenario ideal
   --strategy mpc --set duration=20``; seacd_drake/studies/qp_recording.py) and
   solves them, in the run's order, with:

   * the project's path: ``DamperTorqueQp.solve`` replayed period by period
     (prediction, sign pattern, certificate, everything a period does), with
     the default backend (daqp-direct) and with ``qp_solver=osqp`` (its own
     recording of the same run);
   * peers on the recorded QPs themselves (the first QP of each period, in
     the solver's scaled units; the run poses one per period): DAQP
     (a warm-started ``daqp.Model`` as the project uses it, and ``daqp.solve``
     cold), OSQP directly (set up once, warm-started), proxsuite (dense,
     warm-started with the previous result), PIQP (dense) and Clarabel
     (each a new problem per QP), and qpOASES through CasADi (warm-started
     with the previous primal and dual), each where installed (a line says
     which is not).

   Printed per solver: median and p99 wall time per QP, the ratio of the
   medians to the project's path, and the largest first-move difference
   from the project's answer (N·m), so a fast but inaccurate peer shows.
2. Runs the same MPC in do-mpc (CasADi + IPOPT, where installed) for
   ``--steps`` periods from the move's start on the prediction model itself
   (same matrices, horizon, cost-to-go and the semi-active set as the
   nonlinear constraints ``v * ebar >= 0`` and ``v^2 <= dC^2 ebar^2``), next
   to the project's ``solve`` on the same closed loop; prints per-step
   median and p99 and the ratio, and each closed loop's cost (the same
   problem: the costs agree to IPOPT's local optimum).

The peers install with ``pip install '.[bench]'``. Times are wall-clock on
a shared machine: compare the ratios, each measured in this one process.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable

import numpy as np

from seacd_drake.scenarios import make_scenario
from seacd_drake.studies.qp_recording import MpcRecording, record_mpc_run, split_rows

INF = 1e30


def _stats(times_s: list[float]) -> tuple[float, float]:
    t = np.asarray(times_s) * 1e6
    return float(np.median(t)), float(np.percentile(t, 99))


def replay_project(recording: MpcRecording, passes: int) -> list[float]:
    """Wall time of each period's ``solve`` (all passes pooled), the solver
    state reset before each pass (a run starts cold)."""
    qp, times = recording.qp, []
    for _ in range(passes):
        qp.reset_warm_start()
        for call in recording.solves:
            start = time.perf_counter()
            qp.solve(call.x0, call.w, call.plan, call.warm_y)
            times.append(time.perf_counter() - start)
    return times


def _finite(a: np.ndarray) -> np.ndarray:
    """±1e30 (OSQP's and DAQP's infinity) as ±inf, for solvers that need it."""
    out = a.copy()
    out[out >= INF] = np.inf
    out[out <= -INF] = -np.inf
    return out


# Each peer: (H, A, qps) -> per-QP solve callable returning x (scaled units)
Peer = Callable[[np.ndarray, np.ndarray], Callable]


def peer_daqp_model(H, A):
    import daqp

    N, m = H.shape[0], A.shape[0]
    model = daqp.Model()
    model.setup(
        H,
        np.zeros(N),
        np.ascontiguousarray(A[N:]),
        np.full(m, INF),
        np.full(m, -INF),
        np.zeros(m, dtype=np.int32),
    )

    def solve(qp):
        model.update(f=qp.q, bupper=qp.u, blower=qp.l)
        return model.solve()[0]

    return solve


def peer_daqp_cold(H, A):
    import daqp

    N = H.shape[0]
    Ag = np.ascontiguousarray(A[N:])

    def solve(qp):
        sense = np.zeros(qp.u.size, dtype=np.int32)
        return daqp.solve(H, qp.q, Ag, qp.u, qp.l, sense)[0]

    return solve


def peer_osqp(H, A):
    import osqp
    import scipy.sparse as sp

    N, m = H.shape[0], A.shape[0]
    solver = osqp.OSQP()
    solver.setup(
        P=sp.csc_matrix(np.triu(H)),
        q=np.zeros(N),
        A=sp.csc_matrix(A),
        l=np.full(m, -INF),
        u=np.full(m, INF),
        verbose=False,
        warm_starting=True,
        polishing=False,
        eps_abs=1e-6,
        eps_rel=1e-6,
        max_iter=20000,
    )

    def solve(qp):
        solver.update(q=qp.q, l=qp.l, u=qp.u)
        return solver.solve().x.copy()

    return solve


def peer_proxsuite(H, A):
    import proxsuite

    N, m = H.shape[0], A.shape[0]
    state = {"qp": None}

    def solve(qp):
        l, u = _finite(qp.l), _finite(qp.u)
        if state["qp"] is None:
            p = proxsuite.proxqp.dense.QP(N, 0, m)
            p.settings.eps_abs = 1e-9
            p.settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            p.init(H, qp.q, None, None, A, l, u)
            state["qp"] = p
        else:
            state["qp"].update(g=qp.q, l=l, u=u)
        state["qp"].solve()
        return np.array(state["qp"].results.x)

    return solve


def peer_piqp(H, A):
    import piqp

    N = H.shape[0]
    P = np.asfortranarray(H)

    def solve(qp):
        # a new problem per QP, of the rows with a bound: PIQP zeroes the rows
        # of G it is given without bounds, so an update could not bring them back
        l, u = _finite(qp.l), _finite(qp.u)
        rows = N + np.flatnonzero(np.isfinite(l[N:]) | np.isfinite(u[N:]))
        s = piqp.DenseSolver()
        s.settings.verbose = False
        s.setup(P, qp.q, None, None, np.asfortranarray(A[rows]), l[rows], u[rows], l[:N], u[:N])
        s.solve()
        return np.array(s.result.x)

    return solve


def peer_clarabel(H, A):
    import clarabel
    import scipy.sparse as sp

    P = sp.csc_matrix(np.triu(H))

    def solve(qp):
        rows = split_rows(A, qp.l, qp.u)
        M = sp.csc_matrix(np.vstack([rows.A_eq, rows.G]))
        b = np.concatenate([rows.b_eq, rows.h])
        cones = [clarabel.ZeroConeT(rows.b_eq.size), clarabel.NonnegativeConeT(rows.h.size)]
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        return np.array(clarabel.DefaultSolver(P, qp.q, M, b, cones, settings).solve().x)

    return solve


def peer_qpoases(H, A):
    import casadi

    N = H.shape[0]
    Ag = A[N:]
    solver = casadi.conic(
        "qp",
        "qpoases",
        {"h": casadi.DM(H).sparsity(), "a": casadi.DM(Ag).sparsity()},
        {"printLevel": "none", "error_on_fail": False},
    )
    Hd, Ad = casadi.DM(H), casadi.DM(Ag)
    state = {"x": np.zeros(N), "lam_x": np.zeros(N), "lam_a": np.zeros(Ag.shape[0])}

    def solve(qp):
        l, u = _finite(qp.l), _finite(qp.u)
        out = solver(
            h=Hd,
            g=qp.q,
            a=Ad,
            lbx=l[:N],
            ubx=u[:N],
            lba=l[N:],
            uba=u[N:],
            x0=state["x"],
            lam_x0=state["lam_x"],
            lam_a0=state["lam_a"],
        )
        x = np.array(out["x"]).ravel()
        state.update(
            x=x, lam_x=np.array(out["lam_x"]).ravel(), lam_a=np.array(out["lam_a"]).ravel()
        )
        return x

    return solve


PEERS: dict[str, tuple[str, Peer]] = {
    "DAQP, warm daqp.Model (as the project uses it)": ("daqp", peer_daqp_model),
    "DAQP, daqp.solve cold": ("daqp", peer_daqp_cold),
    "OSQP direct, warm (eps 1e-6)": ("osqp", peer_osqp),
    "proxsuite dense, warm (eps 1e-9)": ("proxsuite", peer_proxsuite),
    "PIQP dense (a new problem per QP)": ("piqp", peer_piqp),
    "Clarabel": ("clarabel", peer_clarabel),
    "qpOASES (CasADi), warm": ("casadi", peer_qpoases),
}


def _installed(module: str) -> bool:
    import warnings

    with warnings.catch_warnings():  # do-mpc's notices about its optional features
        warnings.simplefilter("ignore")
        try:
            __import__(module)
        except ImportError:
            return False
    return True


def run_peers(recording: MpcRecording, passes: int) -> list[tuple[str, float, float, float]]:
    """(name, median µs, p99 µs, largest first-move difference N·m) per
    peer on the run's first QP of each period."""
    H, A = (np.array(m) for m in recording.qp.dense_problem)
    qps = [qp for qp in recording.qps if qp.first and qp.ok]
    rows = []
    for name, (module, make) in PEERS.items():
        if not _installed(module):
            print(f"   {name}: skipped ({module} is not installed; pip install '.[bench]')")
            continue
        times, worst = [], 0.0
        for _ in range(passes):
            solve = make(H, A)
            for qp in qps:
                start = time.perf_counter()
                x = solve(qp)
                times.append(time.perf_counter() - start)
                worst = max(
                    worst,
                    abs(float(x[0]) - float(qp.x[0])) * qp.unit
                    if np.all(np.isfinite(x))
                    else math.inf,
                )
        rows.append((name, *_stats(times), worst))
    return rows


# ---------------------------------------------------------------- do-mpc


def _ideal_mpc():
    """The ideal scenario's MPC controller (as ``seacd run`` builds it)."""
    from seacd_drake.controllers import StrategySetup, make_strategy

    scenario = make_scenario("ideal")
    low, high = scenario.command_range()
    setup = StrategySetup(
        scenario.damper_law(),
        low,
        high,
        scenario.move.motion(),
        scenario.move.move_start,
        scenario.control,
        scenario,
    )
    return scenario, make_strategy("mpc", setup)


def compare_do_mpc(steps: int) -> None:
    """The same MPC, ``steps`` periods from the move's start, on the
    prediction model as the plant: the project's ``solve`` and do-mpc's
    ``make_step`` side by side."""
    scenario, controller = _ideal_mpc()
    qp = controller.qp
    model, N, dt = qp.model, qp.N, qp.model.dt
    q_error = qp.weights.error * math.degrees(1.0) ** 2
    level = qp.weights.terminal_level
    P = model.cost_to_go(q_error, (level or 0.0) * qp.damper.extra_viscous)
    dC = qp.damper.extra_viscous
    t0 = scenario.move.move_start
    motion = scenario.move.motion()
    grid = t0 + dt * np.arange(steps + N + 1)
    wm = np.diff(np.interp(grid, np.array(motion.times), np.array(motion.angles))) / dt
    col = model.motor_velocity_input
    Wm = model.W[:, col]

    def horizon(k: int) -> np.ndarray:
        w = np.zeros((N, model.num_inputs))
        w[:, col] = wm[k : k + N]
        return w

    def closed_loop(step: Callable[[int, np.ndarray], float]) -> tuple[list[float], float]:
        x, times, cost = np.zeros(model.num_states), [], 0.0
        for k in range(steps):
            start = time.perf_counter()
            v = step(k, x)
            times.append(time.perf_counter() - start)
            x = model.A @ x + model.B * v + Wm * wm[k]
            cost += dt * q_error * float(x[0]) ** 2
        return times, cost

    memory = {"plan": None, "dual": None}

    def project_step(k, x):
        solution = qp.solve(x, horizon(k), memory["plan"], memory["dual"])
        memory["plan"], memory["dual"] = qp.shift(solution)
        return float(solution.torque[0])

    qp.reset_warm_start()
    ours, our_cost = closed_loop(project_step)
    our_med, our_p99 = _stats(ours)
    print(
        f"   project solve(): median {our_med:.1f} µs, p99 {our_p99:.1f} µs; "
        f"closed-loop cost {our_cost:.4f} deg²·s"
    )
    if not (_installed("do_mpc") and _installed("casadi")):
        print("   do-mpc: skipped (do-mpc or casadi is not installed; pip install '.[bench]')")
        return
    import casadi
    import do_mpc

    try:  # casadi's legacy numpy behaviour, which do-mpc relies on, without its notice
        casadi.GlobalOptions.setNumpyMode(-1)
    except AttributeError:
        pass

    m = do_mpc.model.Model("discrete")
    x = m.set_variable("_x", "x", shape=(2, 1))
    v = m.set_variable("_u", "v")
    w = m.set_variable("_tvp", "wm")
    x_next = casadi.DM(model.A) @ x + casadi.DM(model.B) * v + casadi.DM(Wm) * w
    m.set_rhs("x", x_next)
    m.set_expression("ebar", (x_next[0] - x[0]) / dt)
    m.setup()
    x, v, ebar = m.x["x"], m.u["v"], m.aux["ebar"]  # the set-up model's symbols
    mpc = do_mpc.controller.MPC(m)
    mpc.settings.n_horizon = N
    mpc.settings.t_step = dt
    mpc.settings.store_full_solution = False
    mpc.settings.nlpsol_opts = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": 0}
    mpc.set_objective(lterm=dt * q_error * x[0] ** 2, mterm=casadi.bilin(casadi.DM(P), x, x))
    mpc.set_rterm(v=0.0)
    mpc.set_nl_cons("passive", -v * ebar, ub=0.0)
    mpc.set_nl_cons("range", v**2 - dC**2 * ebar**2, ub=0.0)
    template = mpc.get_tvp_template()
    clock = {"k": 0}

    def tvp(_t):
        for i in range(N + 1):
            template["_tvp", i, "wm"] = wm[min(clock["k"] + i, wm.size - 1)]
        return template

    mpc.set_tvp_fun(tvp)
    mpc.setup()
    mpc.x0 = np.zeros(2)
    mpc.set_initial_guess()

    def do_mpc_step(k, xk):
        clock["k"] = k
        return float(np.asarray(mpc.make_step(xk.reshape(2, 1))).ravel()[0])

    theirs, their_cost = closed_loop(do_mpc_step)
    med, p99 = _stats(theirs)
    print(
        f"   do-mpc make_step (IPOPT): median {med:.1f} µs, p99 {p99:.1f} µs; "
        f"closed-loop cost {their_cost:.4f} deg²·s"
    )
    print(f"   project is {med / our_med:.0f}x faster per step (median; p99 {p99 / our_p99:.0f}x)")


def compare_closed_loop(duration: float, runs: int) -> None:
    """The ideal run with the MPC, ``runs`` times per backend, alternated in
    this process: the update+solve statistics ``seacd run --json`` reports
    (median over the runs of each run's median and p99)."""
    from seacd_drake.simulation.experiment import simulate

    keys = (
        "mpc_solve_us_median",
        "mpc_solve_us_p99",
        "mpc_solve_cpu_us_median",
        "mpc_solve_cpu_us_p99",
    )
    figures: dict[str, list[list[float]]] = {"daqp-direct": [], "osqp": []}
    for _ in range(runs):
        for backend, rows in figures.items():
            scenario = make_scenario(
                "ideal", overrides=[f"duration={duration:g}", f"qp_solver={backend}"]
            )
            summary = simulate(scenario, "mpc").summary()
            rows.append([summary[k] for k in keys] + [summary["sim_wall_s"]])
    base = np.median(np.array(figures["osqp"]), axis=0)
    for backend, rows in figures.items():
        med = np.median(np.array(rows), axis=0)
        print(
            f"   qp_solver={backend:12s} update+solve wall median {med[0]:6.1f} µs, p99 "
            f"{med[1]:7.1f} µs; CPU median {med[2]:6.1f} µs, p99 {med[3]:7.1f} µs; "
            f"sim wall {med[4]:.2f} s  (median / osqp's: {med[0] / base[0]:.2f})"
        )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20.0, help="ideal run, s")
    parser.add_argument("--passes", type=int, default=3, help="replays of the QPs")
    parser.add_argument("--steps", type=int, default=200, help="do-mpc closed-loop steps")
    parser.add_argument(
        "--runs", type=int, default=3, help="closed-loop runs per backend (0: skip that part)"
    )
    args = parser.parse_args(argv)
    if not (args.duration > 1.0 and args.passes >= 1 and args.steps >= 1 and args.runs >= 0):
        print(
            "mpc_peers: --duration must be > 1 s, --passes >= 1, --steps >= 1, --runs >= 0",
            file=sys.stderr,
        )
        return 2
    import os

    if args.runs:
        print(
            f"== closed loop: {args.duration:g} s ideal run, MPC at 1 kHz, N = 40, "
            f"{args.runs} runs per backend alternated (machine load "
            f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)"
        )
        compare_closed_loop(args.duration, args.runs)
    print(
        f"== ideal MPC QPs, {args.duration:g} s run, N = 40 (machine load "
        f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)"
    )
    sets = [f"duration={args.duration:g}"]
    default = record_mpc_run(make_scenario("ideal", overrides=sets))
    osqp = record_mpc_run(make_scenario("ideal", overrides=[*sets, "qp_solver=osqp"]))
    print(
        f"   recorded {len(default.solves)} solving periods, {len(default.qps)} QPs "
        f"(run: update+solve median {default.summary['mpc_solve_us_median']:.1f} µs)"
    )
    ours = _stats(replay_project(default, args.passes))
    before = _stats(replay_project(osqp, args.passes))
    rows = [
        ("project solve(), daqp-direct (default)", *ours, 0.0),
        ("project solve(), qp_solver=osqp", *before, math.nan),
    ]
    rows += run_peers(default, args.passes)
    print(
        f"   {'solver':46s} {'median µs':>10s} {'p99 µs':>9s} {'/ project':>10s} "
        f"{'max |dv0| N·m':>14s}"
    )
    for name, med, p99, worst in rows:
        print(f"   {name:46s} {med:10.1f} {p99:9.1f} {med / ours[0]:10.2f} {worst:14.2e}")
    print(f"== the same MPC in do-mpc, {args.steps} steps from the move's start")
    compare_do_mpc(args.steps)
    return 0


if __name__ == "__main__":
    sys.exit(main())
