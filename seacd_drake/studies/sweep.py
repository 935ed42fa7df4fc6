"""`seacd sweep SPEC.yaml`: a grid or seeded random sample over scenario and
strategy fields, one row per run in a CSV or Parquet file.

The spec (schema in ``docs/sweep.md``, examples in ``examples/sweeps/``)
names one scenario kind, the strategies, fixed fields (``set``), and a
``grid`` (field: list of values; every combination) and/or a ``random``
sample (``count`` draws with ``seed`` of each field's distribution). Each
(point, strategy) is one run with a stable id; the same random sample is
used for every strategy (common random numbers, so strategies compare
paired).

Execution backends give the same rows: in this process (``--workers 1``),
a pool of worker processes (the default, one per core), or Dask
(``--scheduler tcp://HOST:PORT``, or ``--scheduler local`` for an embedded
``LocalCluster`` on loopback). Rows are appended to the output as they
finish; rerunning the same command skips the runs already in the file (a
row whose parameters differ from the spec's is refused, not mixed in); a
run that fails is a row with ``status`` ``error`` and its message. When
the sweep is complete the file is rewritten sorted by run id, so the same
spec gives the same file, the timing columns (:data:`TIMING_COLUMNS`)
aside.
"""

from __future__ import annotations

import csv
import dataclasses as dc
import hashlib
import itertools
import json
import math
import os
import socket
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from seacd_drake.report.progress import ProgressBar, estimate_s, typical_run_s
from seacd_drake.scenarios import ConfigError, field_index, make_scenario, scenario_class
from seacd_drake.scenarios.config import get_value
from seacd_drake.studies.workers import resilient_map, terminate_as_interrupt

#: columns that say where and how long a run took: they differ between
#: two executions of the same spec, every other column is reproducible
TIMING_COLUMNS = ("run_wall_s", "sim_wall_s", "worker")
#: leading columns of every row
ID_COLUMNS = ("run_id", "params_hash", "grid_point", "sample", "scenario", "strategy",
              "status", "error")
#: the distributions of a random field
DISTRIBUTIONS = ("range", "scale", "log_range", "integers", "choices")
MISSING_EXTRA = "pip install 'seacd-drake[sweep]'"


# ---------------------------------------------------------------- spec


@dc.dataclass(frozen=True)
class Distribution:
    """How one field is drawn: ``kind`` in :data:`DISTRIBUTIONS`."""

    kind: str
    args: tuple

    def value(self, u: float, base: Any) -> Any:
        """The value at uniform draw ``u`` in [0, 1); ``base`` is the field's
        value before sampling (for ``scale``)."""
        if self.kind == "range":
            lo, hi = self.args
            return lo + (hi - lo) * u
        if self.kind == "scale":
            lo, hi = self.args
            return float(base) * (lo + (hi - lo) * u)
        if self.kind == "log_range":
            lo, hi = (math.log(a) for a in self.args)
            return math.exp(lo + (hi - lo) * u)
        if self.kind == "integers":
            lo, hi = self.args
            return min(lo + int(u * (hi - lo + 1)), hi)
        return self.args[min(int(u * len(self.args)), len(self.args) - 1)]  # choices


@dc.dataclass(frozen=True)
class SweepSpec:
    """A parsed, checked sweep spec (see ``docs/sweep.md``)."""

    scenario: str
    strategies: tuple[str, ...]
    fixed: tuple[tuple[str, Any], ...] = ()
    grid: tuple[tuple[str, tuple], ...] = ()
    random_fields: tuple[tuple[str, Distribution], ...] = ()
    count: int = 0
    seed: int = 0

    @property
    def has_random(self) -> bool:
        return self.count > 0


@dc.dataclass(frozen=True)
class SweepTask:
    """One run: plain data, so it pickles to any worker."""

    run_id: str
    params_hash: str
    grid_point: int | None
    sample: int | None
    scenario: str
    strategy: str
    #: (field, value) of the swept fields, in spec order
    params: tuple[tuple[str, Any], ...]
    #: every ``KEY=VALUE`` applied, fixed fields first
    overrides: tuple[str, ...]


def _fail(source: str, message: str) -> ConfigError:
    return ConfigError(f"sweep spec {source}: {message}")


def _as_text(value: Any) -> str:
    """A value as ``--set`` text; floats keep every digit (repr)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _number_pair(source: str, name: str, kind: str, value: Any) -> tuple[float, float]:
    ok = (isinstance(value, list | tuple) and len(value) == 2
          and all(isinstance(v, int | float) and not isinstance(v, bool)
                  and math.isfinite(v) for v in value))
    if not ok or value[0] > value[1]:
        raise _fail(source, f"random field {name}: {kind} = {value!r} is not accepted: "
                            f"[low, high] with low <= high")
    if kind == "log_range" and value[0] <= 0:
        raise _fail(source, f"random field {name}: log_range = {value!r} is not accepted: "
                            f"0 < low <= high")
    return float(value[0]), float(value[1])


def _distribution(source: str, name: str, entry: Any) -> Distribution:
    if not isinstance(entry, dict) or len(entry) != 1 or next(iter(entry)) not in DISTRIBUTIONS:
        raise _fail(source, f"random field {name} = {entry!r} is not accepted: a mapping with "
                            f"one of {', '.join(DISTRIBUTIONS)}")
    kind, value = next(iter(entry.items()))
    if kind == "choices":
        if not isinstance(value, list) or not value:
            raise _fail(source, f"random field {name}: choices must be a non-empty list")
        return Distribution(kind, tuple(value))
    lo, hi = _number_pair(source, name, kind, value)
    if kind == "integers":
        if lo != int(lo) or hi != int(hi):
            raise _fail(source, f"random field {name}: integers = {value!r} must be integers")
        return Distribution(kind, (int(lo), int(hi)))
    return Distribution(kind, (lo, hi))


def _strategies(source: str, value: Any) -> tuple[str, ...]:
    from seacd_drake.controllers import STRATEGIES

    if value == "all":
        return tuple(STRATEGIES)
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not value:
        raise _fail(source, "strategies must be a non-empty list of names, or all")
    for name in value:
        if name not in STRATEGIES:
            raise _fail(source, f"strategy = {name!r} is unknown: accepted "
                                f"{', '.join(STRATEGIES)}")
    if len(set(value)) != len(value):
        raise _fail(source, "strategies lists a name twice")
    return tuple(value)


def parse_spec(data: Any, source: str = "<spec>") -> SweepSpec:
    """Check a loaded spec mapping; ``ConfigError`` names what is wrong."""
    if not isinstance(data, dict):
        raise _fail(source, "must be a mapping (scenario, strategies, set, grid, random)")
    unknown = set(data) - {"scenario", "strategies", "set", "grid", "random", "description"}
    if unknown:
        raise _fail(source, f"unknown keys {sorted(unknown)}: accepted scenario, strategies, "
                            f"set, grid, random, description")
    if "scenario" not in data:
        raise _fail(source, "needs a scenario")
    kind = str(data["scenario"])
    try:
        index = field_index(scenario_class(kind))
    except ConfigError as err:
        raise _fail(source, str(err)) from None
    strategies = _strategies(source, data.get("strategies", "all"))

    def check_field(name: str, where: str) -> str:
        if name not in index:
            raise _fail(source, f"{where} field {name!r} is unknown for scenario {kind!r}: "
                                f"accepted {', '.join(sorted(index))}")
        return name

    fixed = data.get("set") or {}
    if not isinstance(fixed, dict):
        raise _fail(source, "set must be a mapping of field: value")
    fixed_items = tuple((check_field(k, "set"), v) for k, v in fixed.items())
    grid = data.get("grid") or {}
    if not isinstance(grid, dict):
        raise _fail(source, "grid must be a mapping of field: list of values")
    grid_items = []
    for name, values in grid.items():
        check_field(name, "grid")
        if not isinstance(values, list) or not values:
            raise _fail(source, f"grid field {name} must be a non-empty list of values")
        grid_items.append((name, tuple(values)))
    random_fields: list[tuple[str, Distribution]] = []
    count, seed = 0, 0
    if "random" in data:
        rnd = data["random"]
        if not isinstance(rnd, dict) or set(rnd) - {"count", "seed", "fields"}:
            raise _fail(source, "random must be a mapping with count, seed and fields")
        count, seed = rnd.get("count"), rnd.get("seed", 0)
        if not isinstance(count, int) or isinstance(count, bool) or not 1 <= count <= 10**6:
            raise _fail(source, f"random count = {count!r} is out of range: accepted an "
                                f"integer from 1 to 1000000")
        if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
            raise _fail(source, f"random seed = {seed!r} is not accepted: an integer >= 0")
        fields = rnd.get("fields")
        if not isinstance(fields, dict) or not fields:
            raise _fail(source, "random needs fields: a mapping of field: distribution")
        for name, entry in fields.items():
            check_field(name, "random")
            if name in grid:
                raise _fail(source, f"field {name} is both in grid and in random")
            random_fields.append((name, _distribution(source, name, entry)))
    if not grid_items and not random_fields:
        raise _fail(source, "needs a grid or a random sample (or both)")
    spec = SweepSpec(kind, strategies, fixed_items, tuple(grid_items), tuple(random_fields),
                     count, seed)
    make_scenario(kind, overrides=[f"{k}={_as_text(v)}" for k, v in fixed_items])
    return spec


def load_spec(path: str | Path) -> SweepSpec:
    """Read and check a YAML spec file."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise ConfigError(f"sweep spec {str(path)!r} cannot be read: {err.strerror}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        first = str(err).splitlines()[0]
        raise ConfigError(f"sweep spec {str(path)!r} is not valid YAML: {first}") from None
    return parse_spec(data, repr(str(path)))


# ---------------------------------------------------------------- tasks


def _hash(scenario: str, strategy: str, overrides: Sequence[str]) -> str:
    text = json.dumps([scenario, strategy, list(overrides)])
    return hashlib.sha1(text.encode()).hexdigest()[:12]


def _width(n: int, least: int) -> int:
    return max(least, len(str(max(n - 1, 0))))


def expand(spec: SweepSpec) -> list[SweepTask]:
    """Every run of the spec, in run-id order.

    Grid points are the product of the grid lists in spec order. Random
    samples come from one ``numpy`` PCG64 generator seeded with ``seed``: one
    uniform per (sample, field), sample after sample, mapped through the
    field's distribution, so sample ``i`` does not depend on ``count``, on
    the strategies or on the grid. ``scale`` multiplies the field's value
    at the grid point (else its fixed or default value).
    """
    fixed = [f"{k}={_as_text(v)}" for k, v in spec.fixed]
    grid_names = [name for name, _ in spec.grid]
    grid_points = list(itertools.product(*(values for _, values in spec.grid))) or [()]
    uniforms = np.random.default_rng(spec.seed).random((spec.count, len(spec.random_fields)))
    index = field_index(scenario_class(spec.scenario))
    gw, sw = _width(len(grid_points), 3), _width(spec.count, 4)
    tasks: list[SweepTask] = []
    for g, values in enumerate(grid_points):
        point = [f"{k}={_as_text(v)}" for k, v in zip(grid_names, values, strict=True)]
        samples: list[tuple[int | None, list[tuple[str, Any]]]] = [(None, [])]
        if spec.has_random:
            try:
                base = make_scenario(spec.scenario, overrides=fixed + point)
            except ConfigError:
                base = None  # a bad grid value: its runs become error rows
            samples = []
            for s, row in enumerate(uniforms):
                drawn = []
                for (name, dist), u in zip(spec.random_fields, row, strict=True):
                    before = get_value(base, index[name][0]) if base is not None else math.nan
                    drawn.append((name, dist.value(float(u), before)))
                samples.append((s, drawn))
        for s, drawn in samples:
            params = tuple(zip(grid_names, values, strict=True)) + tuple(drawn)
            overrides = tuple(fixed + point + [f"{k}={_as_text(v)}" for k, v in drawn])
            for strategy in spec.strategies:
                parts = ([f"g{g:0{gw}d}"] if spec.grid else []) + \
                    ([f"s{s:0{sw}d}"] if s is not None else [])
                run_id = "-".join([*parts, strategy])
                tasks.append(SweepTask(run_id, _hash(spec.scenario, strategy, overrides),
                                       g if spec.grid else None, s, spec.scenario, strategy,
                                       params, overrides))
    return sorted(tasks, key=lambda t: t.run_id)


def _error_text(err: BaseException) -> str:
    text = str(err).strip()
    first = text.splitlines()[0] if text else ""
    return f"{type(err).__name__}: {first}".rstrip(": ")


def run_task(task: SweepTask) -> dict[str, Any]:
    """One run as one row; never raises: a failure is a row with its error.

    Status ``error``: the scenario's values are refused (a sampled value out
    of range) or the run raised. Status ``skipped``: the diagram builder
    rejects the pair (a ``ValueError`` from building, e.g. a strategy that
    needs a linearizable plant on the test bed), as ``seacd bench`` does.
    """
    from seacd_drake.simulation.experiment import simulate

    start = time.perf_counter()
    row: dict[str, Any] = {
        "run_id": task.run_id, "params_hash": task.params_hash,
        "grid_point": task.grid_point, "sample": task.sample,
        "scenario": task.scenario, "strategy": task.strategy,
        "status": "ok", "error": None, **dict(task.params),
    }
    try:
        scenario = make_scenario(task.scenario, overrides=task.overrides)
        try:
            summary = simulate(scenario, task.strategy).summary()
        except ValueError as err:
            summary = {"status": "skipped", "error": _error_text(err)}
        for key in ("scenario", "strategy"):
            summary.pop(key, None)
        row.update(summary)
    except (KeyboardInterrupt, GeneratorExit):
        raise
    except BaseException as err:  # noqa: BLE001 (SystemExit too: a row, not a dead worker)
        row.update(status="error", error=_error_text(err))
    row["run_wall_s"] = time.perf_counter() - start
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    return row


# ---------------------------------------------------------------- storage


def _cell(text: str) -> Any:
    """A CSV cell back to a value: "" is None, numbers are numbers."""
    if text == "":
        return None
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    if text in ("True", "False"):
        return text == "True"
    return text


def _columns(rows: Iterable[dict]) -> list[str]:
    keys = list(ID_COLUMNS)
    for row in rows:
        keys += [k for k in row if k not in keys and k not in TIMING_COLUMNS]
    return keys + list(TIMING_COLUMNS)


def _write_csv_atomic(path: Path, rows: Sequence[dict], keys: Sequence[str]) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(keys), lineterminator="\n")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: "" if row.get(k) is None else row.get(k) for k in keys})
    os.replace(tmp, path)


def _read_csv(path: Path) -> list[dict]:
    """Complete rows of a CSV file; a torn last line (an interrupted write)
    is cut off the file, so the run is redone."""
    if not path.exists():
        return []
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        cut = data.rfind(b"\n") + 1
        with open(path, "r+b") as f:
            f.truncate(cut)
        data = data[:cut]
    lines = data.decode().splitlines()
    if not lines:
        return []
    reader = csv.reader(lines)
    header = next(reader)
    rows = []
    for cells in reader:
        if len(cells) == len(header):
            rows.append({k: _cell(v) for k, v in zip(header, cells, strict=True)})
    return rows


class CsvRows:
    """Rows in a CSV file, appended as they finish. A row with a column the
    header lacks (a strategy with extra metrics) rewrites the file once with
    the wider header, atomically."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.rows = _read_csv(path)
        self.keys = _columns(self.rows) if self.rows else []

    def add(self, row: dict) -> None:
        self.rows.append(row)
        if not self.keys or set(row) - set(self.keys):
            self.keys = _columns(self.rows)
            _write_csv_atomic(self.path, self.rows, self.keys)
            return
        with open(self.path, "a", newline="") as f:
            csv.DictWriter(f, fieldnames=self.keys, lineterminator="\n").writerow(
                {k: "" if row.get(k) is None else row.get(k) for k in self.keys})

    def finish(self, rows: Sequence[dict]) -> None:
        _write_csv_atomic(self.path, rows, _columns(rows))


class ParquetRows:
    """Rows in a Parquet file. Parquet cannot be appended to, so finished rows
    go to a JSON-lines journal beside it (``FILE.parquet.partial.jsonl``),
    and the Parquet file is written when the sweep is complete."""

    def __init__(self, path: Path) -> None:
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise ConfigError(f"writing Parquet needs pyarrow: {MISSING_EXTRA} "
                              f"(or use a .csv output)") from None
        self.path = path
        self.journal = path.with_name(path.name + ".partial.jsonl")
        self.rows: list[dict] = []
        if path.exists():
            import pyarrow.parquet as pq

            self.rows = pq.read_table(path).to_pylist()
        if self.journal.exists():
            data = self.journal.read_bytes()
            complete = data[: data.rfind(b"\n") + 1]
            if len(complete) != len(data):
                with open(self.journal, "r+b") as f:
                    f.truncate(len(complete))
            seen = {r["run_id"] for r in self.rows}
            for line in complete.decode().splitlines():
                row = json.loads(line)
                if row["run_id"] not in seen:
                    self.rows.append(row)

    def add(self, row: dict) -> None:
        self.rows.append(row)
        with open(self.journal, "a") as f:
            f.write(json.dumps(_json_safe(row)) + "\n")

    def finish(self, rows: Sequence[dict]) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        keys = _columns(rows)
        table = pa.Table.from_pylist([{k: _json_safe(r.get(k)) for k in keys} for r in rows])
        tmp = self.path.with_name(self.path.name + ".tmp")
        pq.write_table(table, tmp)
        os.replace(tmp, self.path)
        self.journal.unlink(missing_ok=True)


def _json_safe(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if hasattr(value, "item") and not isinstance(value, str | bytes):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def open_rows(path: str | Path) -> CsvRows | ParquetRows:
    """The row store for ``path`` by its suffix (.csv or .parquet)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".csv":
        return CsvRows(path)
    if path.suffix in (".parquet", ".pq"):
        return ParquetRows(path)
    raise ConfigError(f"--out {str(path)!r} is not accepted: a .csv or .parquet file")


def read_rows(path: str | Path) -> list[dict]:
    """The rows of a finished (or partial) sweep file, typed."""
    return list(open_rows(path).rows)


# ---------------------------------------------------------------- summary

#: (key, header) of the summary table
SUMMARY_METRICS = [
    ("ise_deg2s", "ISE (deg²·s)"),
    ("damping_effort_s", "effort (s)"),
    ("max_overshoot_deg", "overshoot (deg)"),
    ("ringing_time_s", "ringing (s)"),
]


def _spread(values: Sequence[float], missing: int) -> str | float | None:
    if not values:
        return None
    if len(values) == 1 and not missing:
        return values[0]
    p5, p50, p95 = np.percentile(values, [5, 50, 95])
    text = f"{p50:.4g} [{p5:.4g}, {p95:.4g}]"
    return text + (f" ({missing} n/a)" if missing else "")


def summarize(rows: Sequence[dict], spec: SweepSpec) -> str:
    """A Markdown table: per grid point and strategy (skipped pairs left
    out), each metric's median
    and 5-95 % range over the random samples (the value itself for a single
    run); ``n/a`` counts runs where the metric does not exist (no crossing,
    still ringing at the end)."""
    from seacd_drake.report.tables import markdown

    grid_fields = [name for name, _ in spec.grid]
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        if row.get("status") != "skipped":
            groups.setdefault((row.get("grid_point"), row["strategy"]), []).append(row)
    rank = {name: i for i, name in enumerate(spec.strategies)}
    table = []
    for (_, strategy), members in sorted(groups.items(), key=lambda kv: (
            -1 if kv[0][0] is None else kv[0][0], rank.get(kv[0][1], len(rank)))):
        ok = [m for m in members if m.get("status") == "ok"]
        line: dict[str, Any] = {"strategy": strategy, "runs": len(members),
                                "failed": len(members) - len(ok)}
        line.update({f: members[0].get(f) for f in grid_fields})
        for key, _ in SUMMARY_METRICS:
            values = [float(m[key]) for m in ok if m.get(key) is not None]
            line[key] = _spread(values, len(ok) - len(values))
        table.append(line)
    columns = [(f, f) for f in grid_fields] + [("strategy", "strategy"), ("runs", "runs"),
                                                ("failed", "failed"), *SUMMARY_METRICS]
    return markdown(table, columns)


# ---------------------------------------------------------------- backends


def _run_local(tasks: Sequence[SweepTask], on_row: Callable[[dict], None]) -> None:
    for task in tasks:
        on_row(run_task(task))


def _crash_row(task: SweepTask) -> dict[str, Any]:
    return {"run_id": task.run_id, "params_hash": task.params_hash,
            "grid_point": task.grid_point, "sample": task.sample,
            "scenario": task.scenario, "strategy": task.strategy, "status": "error",
            "error": "the worker process died during this run (a crash inside the "
                     "simulation: run it alone with seacd run to see its message)",
            **dict(task.params)}


def _run_processes(tasks: Sequence[SweepTask], workers: int,
                   on_row: Callable[[dict], None]) -> None:
    import seacd_drake.simulation.experiment  # noqa: F401  (forked workers start with it loaded)

    for _, row in resilient_map(run_task, tasks, workers, _crash_row):
        on_row(row)


def _dask():
    try:
        import distributed
    except ImportError:
        raise ConfigError(f"--scheduler needs dask.distributed: {MISSING_EXTRA}") from None
    return distributed


def _check_scheduler(scheduler: str) -> None:
    if scheduler != "local" and not scheduler.startswith(("tcp://", "tls://")):
        raise ConfigError(f"--scheduler = {scheduler!r} is not accepted: local, "
                          f"tcp://HOST:PORT or tls://HOST:PORT")
    _dask()


def _run_dask(tasks: Sequence[SweepTask], scheduler: str, workers: int,
              on_row: Callable[[dict], None]) -> None:
    distributed = _dask()
    cluster = None
    if scheduler == "local":
        import logging

        cluster = distributed.LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
            dashboard_address=None, silence_logs=logging.ERROR)
        client = distributed.Client(cluster)
    else:
        try:
            client = distributed.Client(scheduler, timeout="10s")
        except OSError as err:
            raise ConfigError(f"--scheduler {scheduler}: cannot connect ({err})") from None
    try:
        futures = client.map(run_task, list(tasks), pure=False)
        try:
            for future in distributed.as_completed(futures):
                on_row(future.result())
        except BaseException:
            client.cancel(futures)
            raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# ---------------------------------------------------------------- sweep


@dc.dataclass
class SweepReport:
    """What a sweep did: runs in the spec, resumed, run now, failed."""

    path: Path
    total: int
    resumed: int
    ran: int
    failed: int
    wall_s: float
    rows: list[dict]

    @property
    def complete(self) -> bool:
        return self.resumed + self.ran == self.total

    @property
    def runs_per_s(self) -> float:
        return self.ran / self.wall_s if self.wall_s > 0 else math.nan


def _check_resumable(existing: Sequence[dict], planned: dict[str, SweepTask],
                     path: Path) -> None:
    for row in existing:
        task = planned.get(str(row.get("run_id")))
        if task is None or str(row.get("params_hash")) != task.params_hash:
            raise ConfigError(
                f"--out {str(path)!r} holds rows of another spec (run {row.get('run_id')!r} "
                f"differs from this spec's): use another --out or remove the file")


def run_sweep(spec: SweepSpec, out: str | Path, *, workers: int | None = None,
              scheduler: str | None = None, retry_errors: bool = False,
              progress: bool = True) -> SweepReport:
    """Run every task of ``spec`` not yet in ``out``; see the module doc."""
    start = time.perf_counter()
    if scheduler:
        _check_scheduler(scheduler)
    tasks = expand(spec)
    planned = {t.run_id: t for t in tasks}
    store = open_rows(out)
    _check_resumable(store.rows, planned, store.path)
    if retry_errors:
        store.rows = [r for r in store.rows if r.get("status") != "error"]
    done = {str(r["run_id"]) for r in store.rows}
    todo = [t for t in tasks if t.run_id not in done]
    workers = workers or os.cpu_count() or 1
    bar = ProgressBar(len(todo), "sweep", stream=sys.stderr if progress else _Null(),
                      expected_s=estimate_s([typical_run_s(t.scenario, t.strategy)
                                             for t in todo], workers), workers=workers)
    failed = 0

    def on_row(row: dict) -> None:
        nonlocal failed
        store.add(row)
        failed += row["status"] == "error"
        bar.advance(f"{row['run_id']}" + ("" if row["status"] == "ok" else f" ({row['status']})"))

    try:
        if not todo:
            pass
        elif scheduler:
            _run_dask(todo, scheduler, workers, on_row)
        elif workers <= 1 or len(todo) == 1:
            _run_local(todo, on_row)
        else:
            _run_processes(todo, min(workers, len(todo)), on_row)
    finally:
        bar.close()
    wall = time.perf_counter() - start
    rows = sorted(store.rows, key=lambda r: str(r["run_id"]))
    report = SweepReport(store.path, len(tasks), len(done), len(store.rows) - len(done),
                         failed, wall, rows)
    if report.complete:
        store.finish(rows)
    return report


class _Null:
    def write(self, text: str) -> None:
        pass

    def flush(self) -> None:
        pass


def add_sweep_parser(sub) -> None:
    p = sub.add_parser("sweep", help="a grid or random sample of runs, one row each "
                                     "(CSV/Parquet; processes or Dask)")
    p.add_argument("spec", help="sweep spec, YAML (see docs/sweep.md)")
    p.add_argument("--out", help="output .csv or .parquet (default results/sweeps/SPEC.csv)")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes (default one per core; 1 runs in this process)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on Dask: tcp://HOST:PORT, or local for an embedded LocalCluster")
    p.add_argument("--retry-errors", action="store_true",
                   help="rerun the rows whose run failed instead of keeping them")
    p.add_argument("--plot", metavar="FILE.png",
                   help="box plots of overshoot, ringing and ISE per strategy")
    p.set_defaults(func=_cmd_sweep)


def _cmd_sweep(args) -> int:
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers = {args.workers} is out of range: accepted >= 1")
    terminate_as_interrupt()
    spec = load_spec(args.spec)
    out = Path(args.out or Path("results") / "sweeps" / f"{Path(args.spec).stem}.csv")
    report = run_sweep(spec, out, workers=args.workers, scheduler=args.scheduler,
                       retry_errors=args.retry_errors)
    where = f"Dask {args.scheduler}" if args.scheduler else \
        f"{args.workers or os.cpu_count() or 1} worker(s)"
    skipped = sorted({r["strategy"] for r in report.rows if r.get("status") == "skipped"})
    print(f"sweep: {report.ran} runs in {report.wall_s:.1f} s ({report.runs_per_s:.2f} runs/s "
          f"on {where}); {report.resumed} already done; {report.failed} failed; "
          f"{report.total} in the spec", file=sys.stderr)
    if skipped:
        print(f"sweep: the {spec.scenario} builder rejects {', '.join(skipped)} "
              f"(rows with status skipped)", file=sys.stderr)
    if args.plot:
        from seacd_drake.report.bench_plots import plot_distributions

        path = plot_distributions(report.rows, args.plot, order=spec.strategies,
                                  title=f"{spec.scenario}: {len(report.rows)} runs")
        print(f"wrote {path}", file=sys.stderr)
    if spec.has_random:
        print("median [5 %, 95 %] over the samples:", file=sys.stderr)
    print(summarize(report.rows, spec), end="")
    print(f"wrote {report.path}", file=sys.stderr)
    return 0
