"""``seacd compare``: every strategy on one scenario, one table, one overlay plot.

Runs passive, locked, bang-bang, trajectory-aware and mpc (and the offline
optimum where a transcription exists, see :mod:`seacd_drake.studies.optimal`) with
the same ``--set`` fields, and writes ``compare.md``, ``compare.csv`` and
``compare.png`` into the output folder.
"""

from __future__ import annotations

from pathlib import Path

from seacd_drake.report.labels import columns

#: the strategies compared, in table order
COMPARED = ("passive", "locked", "bang-bang", "trajectory-aware", "mpc")

#: extra columns of the MPC and the optimum
EXTRA_COLUMNS = columns(["mpc_solve_us_median", "mpc_fallbacks", "sim_wall_s"])


def compare(scenario, strategies=COMPARED, with_optimal: bool = True,
            optimal_step: float = 2e-3, progress=None) -> list:
    """The runs of every strategy (then the optimum, if any) on ``scenario``."""
    from seacd_drake.controllers import STRATEGIES
    from seacd_drake.simulation.experiment import simulate
    from seacd_drake.studies.optimal import SUPPORTED, optimal_schedule

    runs = []
    names = [s for s in strategies if s in STRATEGIES]
    for i, name in enumerate(names, start=1):
        if progress:
            progress(f"[{i}/{len(names)}] {name}")
        try:
            run = simulate(scenario, name)
        except ValueError as err:  # e.g. a strategy not offered by this scenario
            if progress:
                progress(f"  {name}: skipped ({str(err).splitlines()[0]})")
            continue
        run.label = name
        runs.append(run)
    if with_optimal and scenario.kind in SUPPORTED:
        if progress:
            progress("optimal (offline transcription, several starts)")
        result = optimal_schedule(scenario, optimal_step, progress=progress)
        result.run.label = "optimal"
        result.run.strategy = "optimal"
        runs.append(result.run)
    return runs


def write_compare(scenario, out: Path, with_optimal: bool = True,
                  optimal_step: float = 2e-3, progress=None) -> str:
    """Run :func:`compare` and write ``compare.md``, ``compare.csv`` and
    ``compare.png`` into ``out``; returns the Markdown table."""
    from seacd_drake.report.plots import plot_response
    from seacd_drake.report.tables import METRIC_COLUMNS, markdown, to_csv

    runs = compare(scenario, with_optimal=with_optimal, optimal_step=optimal_step,
                   progress=progress)
    rows = []
    for run in runs:
        row = run.summary()
        row["strategy"] = run.label
        rows.append(row)
    columns = [("strategy", "strategy"), ("status", "status"), *METRIC_COLUMNS,
               *EXTRA_COLUMNS]
    out.mkdir(parents=True, exist_ok=True)
    table = markdown(rows, columns)
    (out / "compare.md").write_text(table)
    (out / "compare.csv").write_text(to_csv(rows, [k for k, _ in columns]))
    t_max = scenario.move.move_start + scenario.simulation.metrics_window + 1.0
    plot_response(runs, out / "compare.png", f"{scenario.kind}: strategies compared",
                  min(t_max, scenario.simulation.duration))
    return table
