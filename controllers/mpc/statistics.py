"""Solve-time and iteration statistics of an optimizing controller.

What ``seacd run --json`` reports for a controller that solves a QP each
period: wall and CPU time of the update (median, p99), solver iterations
(median; a QP an active-set shortcut or a closed-form vertex answers
counts one, a DAQP solve its own iterations) of the periods that solved at
least one QP, the fallbacks taken, the QP counts and the update counts.
The CPU time is what the wall time would be on an idle machine (the wall
time includes preemption by other work).
"""

from __future__ import annotations

import numpy as np


class SolveStatistics:
    """Collects one record per controller update; :meth:`summary` reports."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.wall_us: list[float] = []
        self.cpu_us: list[float] = []
        self.iterations: list[int] = []
        self.fallbacks = 0
        self.updates = 0
        self.qp_solves = 0
        self.active_set_solves = 0

    def record(self, solution, wall_us: float, cpu_us: float) -> None:
        """One update; its times count only if it solved a QP."""
        self.updates += 1
        if solution.solves > 0:
            self.wall_us.append(wall_us)
            self.cpu_us.append(cpu_us)
            self.iterations.append(solution.iterations)
            self.qp_solves += solution.solves
            self.active_set_solves += solution.active_set_solves

    def summary(self) -> dict[str, float | int | None]:
        times, cpu = np.array(self.wall_us), np.array(self.cpu_us)
        has = times.size > 0

        def stat(values, fn):
            return float(fn(values)) if has else None

        return {
            "mpc_solve_us_median": stat(times, np.median),
            "mpc_solve_us_p99": stat(times, lambda v: np.percentile(v, 99)),
            "mpc_iterations_median": stat(np.array(self.iterations), np.median),
            "mpc_solve_cpu_us_median": stat(cpu, np.median),
            "mpc_solve_cpu_us_p99": stat(cpu, lambda v: np.percentile(v, 99)),
            "mpc_fallbacks": int(self.fallbacks),
            # QPs solved, and those answered exactly and certified by a KKT
            # check (osqp backend: its active-set shortcut; daqp-direct: DAQP
            # or a vertex) rather than by OSQP's iterations
            "mpc_qp_solves": int(self.qp_solves),
            "mpc_active_set_solves": int(self.active_set_solves),
            "mpc_solving_updates": int(times.size),
            "mpc_updates": int(self.updates),
        }
