"""`seacd bench`: every registered strategy on every registered scenario.

The project's main job. It reads the two registries
(:data:`seacd_drake.scenarios.SCENARIOS`,
:data:`seacd_drake.controllers.STRATEGIES`), so a new scenario or strategy
joins the benchmark without an edit here. Each scenario runs at its
defaults (the default damper strengths); a combination that the diagram
builder rejects (a strategy that reads a signal the scenario lacks) is
reported as *skipped* with the builder's reason, and a run that fails is an
*error* row: neither stops the benchmark.

Outputs in the folder ``DIR``:

- ``results.csv``: one row per (scenario, strategy) with every metric,
  ISE and damping effort side by side, status and wall time;
- ``results.md``: one table, the best value of each metric marked per
  scenario, then the skipped and failed combinations;
- ``figures/``: per scenario, an overlay of the arm response and the error
  (``SCENARIO_response.png``) and bars of overshoot, ringing and ISE per
  strategy (``SCENARIO_bars.png``); ``tradeoff.png``, each strategy as a
  point in the ISE-versus-damping-effort plane, one panel per scenario,
  with the offline optimum's curve on ``ideal`` under ``--full``;
- ``optimum.csv`` (``--full``, when the offline optimal-control module
  exists): the optimum's ISE and effort at each budget of
  :data:`OPTIMUM_BUDGETS`;
- ``diagrams/``: each Diagram's Graphviz DOT (and SVG when ``dot`` exists).

Runs go to a pool of worker processes (one per core by default); each
returns its summary, its trace and its DOT text, and the figures are drawn
in the parent.
"""

from __future__ import annotations

import logging
import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from seacd_drake.report.labels import columns
from seacd_drake.report.progress import NullStream, ProgressBar, estimate_s, typical_run_s
from seacd_drake.studies.workers import resilient_map

#: what a study says beside its results (the CLI prints it on stderr)
_log = logging.getLogger(__name__)

if TYPE_CHECKING:
    from seacd_drake.systems.recording import Trace

#: identity columns of a result row, before the metrics
ID_COLUMNS = ["scenario", "strategy", "variant", "status"]
#: columns of results.csv that only say how long things took
TIMING_COLUMNS = ["wall_s", "sim_wall_s"]
#: metrics shown in results.md beyond the standard ones, when any row has them
EXTRA_TABLE_COLUMNS: list[tuple[str, str]] = columns(
    [
        "stick_time_s",
        "largest_error_deg",
        "late_peak_to_peak_deg",
        "late_tracking_peak_to_peak_deg",
        "peak_contact_torque_nm",
        "contact_energy_j",
    ]
)
#: effort budgets (s of full damping) of the offline optimum's curve
OPTIMUM_BUDGETS = (0.25, 0.5, 1.0, 2.0, 3.0, 4.0)


@dataclass(frozen=True)
class BenchCase:
    """One run of the benchmark: a scenario kind, a strategy, overrides."""

    scenario: str
    strategy: str
    overrides: tuple[str, ...] = ()
    #: distinguishes repeated runs of one pair (e.g. ``seed=3``); "" if none
    variant: str = ""

    @property
    def name(self) -> str:
        tail = f" [{self.variant}]" if self.variant else ""
        return f"{self.scenario} / {self.strategy}{tail}"


@dataclass
class CaseOutcome:
    """What one case produced (plain data: it crosses process boundaries)."""

    case: BenchCase
    row: dict[str, Any]
    trace: Trace | None = None
    dot: str | None = None

    @property
    def status(self) -> str:
        return self.row["status"]

    # duck type of RunResult for seacd_drake.report.plots
    @property
    def strategy(self) -> str:
        return self.case.strategy

    @property
    def label(self) -> str:
        return self.case.strategy + (f" [{self.case.variant}]" if self.case.variant else "")


@dataclass
class BenchReport:
    """The finished benchmark: outcomes in plan order, the table, the files."""

    outcomes: list[CaseOutcome]
    table: str
    files: list[Path] = field(default_factory=list)
    wall_s: float = 0.0


# ---------------------------------------------------------------- plan


def _scenario_kinds(names: Sequence[str] | None) -> list[str]:
    from seacd_drake.scenarios import SCENARIOS, scenario_class

    if not names:
        return list(SCENARIOS)
    for name in names:
        scenario_class(name)  # ConfigError naming the accepted kinds
    return list(names)


def _strategy_names(names: Sequence[str] | None) -> list[str]:
    from seacd_drake.controllers import STRATEGIES, resolve_strategy

    if not names:
        return list(STRATEGIES)
    # a FILE.py:FACTORY spec becomes the factory's name; a bad one a ValueError
    return [resolve_strategy(name) for name in names]


def overrides_for(kind: str, overrides: Sequence[str]) -> tuple[str, ...]:
    """The ``KEY=VALUE`` overrides whose key is a field of scenario ``kind``."""
    from seacd_drake.scenarios import field_index, parse_assignment, scenario_class

    index = field_index(scenario_class(kind))
    return tuple(text for text in overrides if parse_assignment(text)[0] in index)


def plan(
    scenarios: Sequence[str] | None = None,
    strategies: Sequence[str] | None = None,
    overrides: Sequence[str] = (),
    full: bool = False,
) -> list[BenchCase]:
    """Every strategy on every scenario (or the named ones).

    Each ``--set`` override applies to the scenarios that have the field; one
    that no chosen scenario has, or a bad value, raises ``ValueError`` here,
    before anything runs. ``full`` adds, for scenarios with a ``seed``
    field, the runs of seeds 1 to 4 (the thesis' five runs per case).
    """
    from seacd_drake.scenarios import (
        ConfigError,
        field_index,
        make_scenario,
        parse_assignment,
        scenario_class,
    )

    kinds = _scenario_kinds(scenarios)
    names = _strategy_names(strategies)
    for text in overrides:
        key = parse_assignment(text)[0]
        if not any(key in field_index(scenario_class(kind)) for kind in kinds):
            raise ConfigError(
                f"--set {key} is not a field of any benchmarked scenario ({', '.join(kinds)})"
            )
    cases: list[BenchCase] = []
    for kind in kinds:
        mine = overrides_for(kind, overrides)
        make_scenario(kind, overrides=mine)  # bad values fail now, with exit 2
        variants = [("", mine)]
        has_seed = "seed" in field_index(scenario_class(kind))
        if full and has_seed and not any(parse_assignment(t)[0] == "seed" for t in mine):
            variants = [(f"seed={s}", (*mine, f"seed={s}")) for s in range(5)]
        for strategy in names:
            cases += [BenchCase(kind, strategy, ov, variant) for variant, ov in variants]
    return cases


# ---------------------------------------------------------------- run


def run_case(case: BenchCase) -> CaseOutcome:
    """Simulate one case; never raises (skipped / error rows instead).

    A ``ValueError`` out of :func:`~seacd_drake.simulation.experiment.simulate` comes
    from building the diagram (the builder's rejection of the pair, with its
    reason): the case is *skipped*. Any other exception is an *error*.
    """
    from seacd_drake.controllers import StrategySpecError
    from seacd_drake.scenarios import make_scenario
    from seacd_drake.simulation.experiment import simulate

    start = time.perf_counter()
    row: dict[str, Any] = {
        "scenario": case.scenario,
        "strategy": case.strategy,
        "variant": case.variant,
    }
    try:
        scenario = make_scenario(case.scenario, overrides=case.overrides)
        run = simulate(scenario, case.strategy)
    except StrategySpecError as err:  # a plugin's factory failed: not a rejection
        row.update(status="error", error=_one_line(err))
        return CaseOutcome(case, row)
    except ValueError as err:
        row.update(status="skipped", error=_one_line(err))
        return CaseOutcome(case, row)
    except KeyboardInterrupt:
        raise
    except BaseException as err:  # noqa: BLE001 (SystemExit too: Drake's failed DEMANDs)
        row.update(status="error", error=f"{type(err).__name__}: {_one_line(err)}")
        return CaseOutcome(case, row)
    finally:
        row["wall_s"] = time.perf_counter() - start
    summary = run.summary()
    summary.pop("scenario", None)
    summary.pop("strategy", None)
    row.update(summary)
    row["wall_s"] = time.perf_counter() - start
    dot = run.built.diagram.GetGraphvizString(max_depth=2)
    return CaseOutcome(case, row, run.trace, dot)


def _one_line(err: BaseException) -> str:
    text = str(err).strip()
    return text.splitlines()[0] if text else type(err).__name__


def parallel_map(
    func: Callable,
    items: Sequence,
    workers: int,
    on_done: Callable[[Any], None] = lambda r: None,
    order: Sequence[int] | None = None,
) -> list:
    """``[func(item) for item in items]`` on ``workers`` processes (1: in
    this process), submitted in ``order``; results in the items' order,
    ``on_done`` called as each finishes."""
    results: dict[int, Any] = {}
    order = list(order) if order is not None else list(range(len(items)))
    if workers <= 1 or len(items) <= 1:
        for i in order:
            results[i] = func(items[i])
            on_done(results[i])
    else:
        import seacd_drake.simulation.experiment  # noqa: F401  (forked workers start with it loaded)

        for i, result in resilient_map(func, items, workers, _crashed, order):
            results[i] = result
            on_done(result)
    return [results[i] for i in range(len(items))]


def _crashed(item) -> Any:
    """The result of a run that killed its worker process."""
    text = (
        "the worker process died during this run (a crash inside the simulation: "
        "run it alone with seacd run to see its message)"
    )
    if isinstance(item, BenchCase):
        row = {
            "scenario": item.scenario,
            "strategy": item.strategy,
            "variant": item.variant,
            "status": "error",
            "error": text,
        }
        return CaseOutcome(item, row)
    return {
        "scenario": "ideal",
        "strategy": "optimal",
        "budget_s": item[1],
        "status": "error",
        "error": text,
    }


def _run_item(item):
    """A benchmark case, or an offline-optimum task ``(overrides, budget)``."""
    return run_case(item) if isinstance(item, BenchCase) else optimum_point(item)


def execute(
    cases: Sequence[BenchCase],
    workers: int,
    on_done: Callable[[CaseOutcome], None] = lambda o: None,
    expected_s: dict[BenchCase, float] | None = None,
) -> list[CaseOutcome]:
    """Run ``cases`` on ``workers`` processes (1: in this process); outcomes
    come back in plan order whatever order they finish in.

    ``expected_s`` (wall times of an earlier run) orders the submissions
    longest first, so a long run does not start last on an idle pool;
    cases without a time go first.
    """
    expected = expected_s or {}
    order = sorted(range(len(cases)), key=lambda i: -expected.get(cases[i], math.inf))
    return parallel_map(run_case, cases, workers, on_done, order)


# ---------------------------------------------------------------- offline optimum


def optimum_available() -> bool:
    """Whether the offline optimal-control module (``seacd optimal``) exists."""
    try:
        from seacd_drake.studies import optimal
    except ImportError:
        return False
    return callable(getattr(optimal, "optimal_schedule", None))


def optimum_point(task: tuple[tuple[str, ...], float]) -> dict[str, Any]:
    """The offline optimum on ``ideal`` at one effort budget, as a row
    (``budget_s``, ``status``, ``damping_effort_s``, ``ise_deg2s``, ...)."""
    from seacd_drake.scenarios import make_scenario
    from seacd_drake.studies import optimal

    overrides, budget = task
    start = time.perf_counter()
    row: dict[str, Any] = {"scenario": "ideal", "strategy": "optimal", "budget_s": budget}
    try:
        scenario = make_scenario("ideal", overrides=(*overrides, f"effort_budget={budget!r}"))
        summary = optimal.optimal_schedule(scenario).summary()
        row.update(status="ok", error=None)
        row.update({k: v for k, v in summary.items() if k not in row})
    except Exception as err:  # noqa: BLE001 (the curve is optional: a row says why)
        row.update(status="error", error=f"{type(err).__name__}: {_one_line(err)}")
    row["wall_s"] = time.perf_counter() - start
    return row


def optimum_curve(rows: Sequence[dict]) -> list[tuple[float, float]]:
    """(effort, ISE) points of the finished optimum rows."""
    return sorted(
        (float(r["damping_effort_s"]), float(r["ise_deg2s"]))
        for r in rows
        if r.get("status") == "ok"
        and r.get("damping_effort_s") is not None
        and r.get("ise_deg2s") is not None
    )


# ---------------------------------------------------------------- outputs


def _table_columns(rows: Sequence[dict]) -> list[tuple[str, str]]:
    from seacd_drake.report.tables import METRIC_COLUMNS

    extra = [(k, h) for k, h in EXTRA_TABLE_COLUMNS if any(r.get(k) is not None for r in rows)]
    return [("scenario", "scenario"), ("strategy", "strategy"), *METRIC_COLUMNS, *extra]


def results_markdown(outcomes: Sequence[CaseOutcome]) -> str:
    """One table of the finished runs, the best of each metric marked per
    scenario, then the skipped and failed combinations."""
    from seacd_drake.report.tables import mark_best, markdown

    ok = [o.row | {"strategy": o.label} for o in outcomes if o.status == "ok"]
    columns = _table_columns(ok)
    parts = [markdown(mark_best(ok, [k for k, _ in columns[2:]], group="scenario"), columns)]
    parts.append("\nBold: the best (lowest) value of each metric within a scenario.\n")
    for status, title in (
        ("skipped", "Skipped (the builder rejects the pair)"),
        ("error", "Failed"),
    ):
        bad = [o for o in outcomes if o.status == status]
        if bad:
            parts.append(f"\n{title}:\n\n")
            parts += [f"- {o.case.name}: {o.row.get('error')}\n" for o in bad]
    return "".join(parts)


def results_csv(outcomes: Sequence[CaseOutcome]) -> str:
    """Every column any row has: identity first, then metrics, timing last."""
    from seacd_drake.report.tables import to_csv

    rows = [o.row for o in outcomes]
    keys: list[str] = list(ID_COLUMNS) + ["error"]
    for row in rows:
        keys += [k for k in row if k not in keys and k not in TIMING_COLUMNS]
    keys += TIMING_COLUMNS
    return to_csv(rows, keys)


def _write_diagrams(out: Path, outcomes: Sequence[CaseOutcome]) -> list[Path]:
    from seacd_drake.report.drawing import render_dot

    written: list[Path] = []
    drawn: set[tuple[str, str]] = set()
    for o in outcomes:  # one drawing per pair: variants share their Diagram
        pair = (o.case.scenario, o.case.strategy)
        if o.dot is not None and pair not in drawn:
            drawn.add(pair)
            stem = f"{o.case.scenario}_{o.case.strategy}"
            written += render_dot(o.dot, out / f"{stem}.dot", formats=("svg",))
    return written


def _write_figures(
    out: Path, outcomes: Sequence[CaseOutcome], optimum: dict[str, list[tuple[float, float]]]
) -> list[Path]:
    from seacd_drake.report.bench_plots import plot_metric_bars, plot_tradeoff
    from seacd_drake.report.plots import plot_response
    from seacd_drake.scenarios import make_scenario

    written: list[Path] = []
    order = list(dict.fromkeys(o.case.strategy for o in outcomes))
    by_kind: dict[str, list[CaseOutcome]] = {}
    for o in outcomes:
        if o.status == "ok":
            by_kind.setdefault(o.case.scenario, []).append(o)
    for kind, runs in by_kind.items():
        first = runs[0].case
        scenario = make_scenario(kind, overrides=first.overrides)
        t_max = min(scenario.move.move_start + 5.0, scenario.simulation.duration)
        plain = [o for o in runs if o.case.variant in ("", "seed=0")]
        try:
            written.append(
                plot_response(plain, out / f"{kind}_response.png", f"{kind}: every strategy", t_max)
            )
        except (KeyError, ValueError) as err:
            _log.warning("bench: no response plot for %s: %s", kind, err)
        written.append(
            plot_metric_bars(
                [o.row | {"strategy": o.label} for o in runs],
                out / f"{kind}_bars.png",
                kind,
                order=order,
            )
        )
    written.append(
        plot_tradeoff(
            {k: [o.row | {"strategy": o.label} for o in v] for k, v in by_kind.items()},
            out / "tradeoff.png",
            optimum,
            order=order,
        )
    )
    return written


# ---------------------------------------------------------------- main


def previous_wall_times(path: Path) -> dict[tuple[str, str, str], float]:
    """Wall time of each case in an earlier ``results.csv`` (empty if none)."""
    import csv

    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError:
        return {}
    times: dict[tuple[str, str, str], float] = {}
    for row in rows:
        try:
            times[(row["scenario"], row["strategy"], row.get("variant") or "")] = float(
                row["wall_s"]
            )
        except (KeyError, ValueError):
            continue
    return times


def run_bench(
    out: str | Path,
    *,
    scenarios: Sequence[str] | None = None,
    strategies: Sequence[str] | None = None,
    overrides: Sequence[str] = (),
    full: bool = False,
    workers: int | None = None,
    progress: bool = True,
) -> BenchReport:
    """Plan, run, and write every output into ``out`` (see module doc)."""
    start = time.perf_counter()
    out = Path(out)
    cases = plan(scenarios, strategies, overrides, full)
    workers = workers or os.cpu_count() or 1

    def on_done(outcome: CaseOutcome) -> None:
        tail = "" if outcome.status == "ok" else f" ({outcome.status})"
        bar.advance(f"{outcome.case.name}{tail}")

    before = previous_wall_times(out / "results.csv")
    expected = {
        c: before[(c.scenario, c.strategy, c.variant)]
        for c in cases
        if (c.scenario, c.strategy, c.variant) in before
    }
    optimum_tasks: list[tuple[tuple[str, ...], float]] = []
    if full and "ideal" in {c.scenario for c in cases} and optimum_available():
        ideal = next(c for c in cases if c.scenario == "ideal")
        optimum_tasks = [(ideal.overrides, b) for b in OPTIMUM_BUDGETS]
    items: list = [*optimum_tasks, *cases]
    guess = [typical_run_s("ideal", "optimal")] * len(optimum_tasks) + [
        expected.get(c, typical_run_s(c.scenario, c.strategy)) for c in cases
    ]
    bar = ProgressBar(
        len(items),
        "bench",
        stream=sys.stderr if progress else NullStream(),
        expected_s=estimate_s(guess, workers),
        workers=workers,
    )
    n_opt = len(optimum_tasks)
    order = list(range(n_opt)) + [
        n_opt + i
        for i in sorted(range(len(cases)), key=lambda i: -expected.get(cases[i], math.inf))
    ]

    def on_item(result) -> None:
        if isinstance(result, CaseOutcome):
            on_done(result)
        else:
            bar.advance(
                f"ideal / offline optimum, budget {result['budget_s']:g} s"
                + ("" if result["status"] == "ok" else " (error)")
            )

    try:
        results = parallel_map(_run_item, items, workers, on_item, order)
    finally:
        bar.close()
    optimum_rows, outcomes = results[:n_opt], results[n_opt:]
    out.mkdir(parents=True, exist_ok=True)
    table = results_markdown(outcomes)
    (out / "results.md").write_text(table)
    (out / "results.csv").write_text(results_csv(outcomes))
    files = [out / "results.csv", out / "results.md"]
    optimum: dict[str, list[tuple[float, float]]] = {}
    if optimum_rows:
        from seacd_drake.report.tables import to_csv

        keys = list(dict.fromkeys(k for r in optimum_rows for k in r))
        (out / "optimum.csv").write_text(to_csv(optimum_rows, keys))
        files.append(out / "optimum.csv")
        optimum = {"ideal": optimum_curve(optimum_rows)}
    files += _write_figures(out / "figures", outcomes, optimum)
    files += _write_diagrams(out / "diagrams", outcomes)
    return BenchReport(outcomes, table, files, time.perf_counter() - start)
