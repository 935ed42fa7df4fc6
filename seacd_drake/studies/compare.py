"""``seacd compare``: every strategy on one scenario, one table, one overlay plot.

Runs passive, locked, bang-bang, trajectory-aware and mpc (and the offline
optimum where a transcription exists, see :mod:`seacd_drake.studies.optimal`) with
the same ``--set`` fields, and writes ``compare.md``, ``compare.csv`` and
``compare.png`` into the output folder.
"""

from __future__ import annotations

from pathlib import Path

from seacd_drake.report.labels import columns
from seacd_drake.report.progress import ProgressBar

#: the strategies compared, in table order
COMPARED = ("passive", "locked", "bang-bang", "trajectory-aware", "mpc")

#: extra columns of the MPC and the optimum
EXTRA_COLUMNS = columns(["mpc_solve_us_median", "mpc_fallbacks", "sim_wall_s"])


def planned_runs(scenario, strategies=COMPARED, with_optimal: bool = True) -> list[str]:
    """The names of the runs :func:`compare` makes, in order ("optimal" last
    where the scenario has a transcription)."""
    from seacd_drake.controllers import resolve_strategy
    from seacd_drake.studies.optimal import SUPPORTED

    # a FILE.py:FACTORY spec becomes the factory's name; a bad one a ValueError
    names = [resolve_strategy(s) for s in strategies]
    return names + (["optimal"] if with_optimal and scenario.kind in SUPPORTED else [])


def compare(
    scenario,
    strategies=COMPARED,
    with_optimal: bool = True,
    optimal_step: float = 2e-3,
    progress: ProgressBar | None = None,
) -> list:
    """The runs of every strategy (then the optimum, if any) on ``scenario``;
    ``progress`` is told each run as it starts and ends."""
    from seacd_drake.controllers import StrategySpecError
    from seacd_drake.simulation.experiment import simulate
    from seacd_drake.studies.optimal import optimal_schedule

    runs = []
    for name in planned_runs(scenario, strategies, with_optimal):
        if progress:
            progress.now(name)
        if name == "optimal":
            result = optimal_schedule(
                scenario, optimal_step, progress=progress.note if progress else None
            )
            result.run.label = "optimal"
            result.run.strategy = "optimal"
            runs.append(result.run)
        else:
            try:
                run = simulate(scenario, name)
            except StrategySpecError:  # a broken plugin is bad input, not a rejection
                raise
            except ValueError as err:  # e.g. a strategy not offered by this scenario
                if progress:
                    progress.note(f"  {name}: skipped ({str(err).splitlines()[0]})")
                    progress.advance(f"{name} (skipped)")
                continue
            run.label = name
            runs.append(run)
        if progress:
            progress.advance(name)
    return runs


def write_compare(
    scenario,
    out: Path,
    with_optimal: bool = True,
    optimal_step: float = 2e-3,
    progress: ProgressBar | None = None,
    strategies=COMPARED,
) -> str:
    """Run :func:`compare` and write ``compare.md``, ``compare.csv`` and
    ``compare.png`` into ``out``; returns the Markdown table."""
    from seacd_drake.report.plots import plot_response
    from seacd_drake.report.tables import METRIC_COLUMNS, markdown, to_csv

    runs = compare(
        scenario,
        strategies,
        with_optimal=with_optimal,
        optimal_step=optimal_step,
        progress=progress,
    )
    rows = []
    for run in runs:
        row = run.summary()
        row["strategy"] = run.label
        rows.append(row)
    columns = [("strategy", "strategy"), ("status", "status"), *METRIC_COLUMNS, *EXTRA_COLUMNS]
    out.mkdir(parents=True, exist_ok=True)
    table = markdown(rows, columns)
    (out / "compare.md").write_text(table)
    (out / "compare.csv").write_text(to_csv(rows, [k for k, _ in columns]))
    t_max = scenario.move.move_start + scenario.simulation.metrics_window + 1.0
    plot_response(
        runs,
        out / "compare.png",
        f"{scenario.kind}: strategies compared",
        min(t_max, scenario.simulation.duration),
    )
    return table
