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
run that fails is a row with ``status`` ``error`` and its message. The
file holds one row per run id (the latest) and is rewritten in run order
at the end, so the same spec gives the same file, the timing columns
(:data:`TIMING_COLUMNS`) aside. A file that is not a sweep file is refused,
never replaced, and :class:`OutputLock` lets one sweep at a time write it
(journal rules in ``docs/sweep.md``).
"""

from __future__ import annotations

import csv
import dataclasses as dc
import hashlib
import itertools
import json
import math
import os
import re
import socket
import sys
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from seacd_drake.report.progress import NullStream, ProgressBar, estimate_s, typical_run_s
from seacd_drake.report.serialize import json_safe
from seacd_drake.scenarios import ConfigError, field_index, make_scenario, scenario_class
from seacd_drake.scenarios.config import get_value, shown
from seacd_drake.studies.workers import resilient_map

#: columns that say where and how long a run took: they differ between
#: two executions of the same spec, every other column is reproducible
TIMING_COLUMNS = ("run_wall_s", "sim_wall_s", "worker")
#: leading columns of every row
ID_COLUMNS = (
    "run_id",
    "params_hash",
    "grid_point",
    "sample",
    "scenario",
    "strategy",
    "status",
    "error",
)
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


#: the values a spec may give a field: YAML scalars (a list or mapping is no
#: field's value, and an alias bomb is one)
SCALARS = (bool, int, float, str)


def _scalar(source: str, where: str, value: Any) -> Any:
    if value is None or not isinstance(value, SCALARS):
        raise _fail(
            source, f"{where} = {shown(value)} is not accepted: a number, true/false or a name"
        )
    return value


def _finite(value: Any) -> bool:
    """A number that is finite as a float (an integer past float range is not)."""
    if not isinstance(value, int | float) or isinstance(value, bool):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False


def _number_pair(source: str, name: str, kind: str, value: Any) -> tuple[float, float]:
    ok = isinstance(value, list | tuple) and len(value) == 2 and all(_finite(v) for v in value)
    if not ok or value[0] > value[1]:
        raise _fail(
            source,
            f"random field {name}: {kind} = {shown(value)} is not "
            f"accepted: [low, high] with low <= high",
        )
    if kind == "log_range" and value[0] <= 0:
        raise _fail(
            source,
            f"random field {name}: log_range = {shown(value)} is not accepted: 0 < low <= high",
        )
    return float(value[0]), float(value[1])


def _distribution(source: str, name: str, entry: Any) -> Distribution:
    if not isinstance(entry, dict) or len(entry) != 1 or next(iter(entry)) not in DISTRIBUTIONS:
        raise _fail(
            source,
            f"random field {name} = {shown(entry)} is not accepted: a mapping "
            f"with one of {', '.join(DISTRIBUTIONS)}",
        )
    kind, value = next(iter(entry.items()))
    if kind == "choices":
        if not isinstance(value, list) or not value:
            raise _fail(source, f"random field {name}: choices must be a non-empty list")
        return Distribution(
            kind, tuple(_scalar(source, f"random field {name}: choice", v) for v in value)
        )
    lo, hi = _number_pair(source, name, kind, value)
    if kind == "integers":
        if lo != int(lo) or hi != int(hi):
            raise _fail(source, f"random field {name}: integers = {shown(value)} must be integers")
        return Distribution(kind, (int(lo), int(hi)))
    return Distribution(kind, (lo, hi))


def _strategies(source: str, value: Any) -> tuple[str, ...]:
    from seacd_drake.controllers import STRATEGIES, resolve_strategy

    if value == "all":
        return tuple(STRATEGIES)
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not value:
        raise _fail(source, "strategies must be a non-empty list of names, or all")
    for name in value:
        if not isinstance(name, str):
            raise _fail(
                source,
                f"strategy = {shown(name)} is not accepted: a name, "
                f"one of {', '.join(STRATEGIES)}, or FILE.py:FACTORY",
            )
    try:  # a FILE.py:FACTORY spec becomes the factory's name
        value = [resolve_strategy(name) for name in value]
    except ValueError as err:
        raise _fail(source, str(err)) from None
    if len(set(value)) != len(value):
        raise _fail(source, "strategies lists a name twice")
    return tuple(value)


def parse_spec(data: Any, source: str = "<spec>") -> SweepSpec:
    """Check a loaded spec mapping; ``ConfigError`` names what is wrong."""
    if not isinstance(data, dict):
        raise _fail(source, "must be a mapping (scenario, strategies, set, grid, random)")
    unknown = [
        k
        for k in data
        if k not in ("scenario", "strategies", "set", "grid", "random", "description")
    ]
    if unknown:
        raise _fail(
            source,
            f"unknown keys {shown(sorted(map(str, unknown)))}: accepted "
            f"scenario, strategies, set, grid, random, description",
        )
    if "scenario" not in data:
        raise _fail(source, "needs a scenario")
    if not isinstance(data["scenario"], str):
        raise _fail(source, f"scenario = {shown(data['scenario'])} is not accepted: a name")
    kind = data["scenario"]
    try:
        index = field_index(scenario_class(kind))
    except ConfigError as err:
        raise _fail(source, str(err)) from None
    strategies = _strategies(source, data.get("strategies", "all"))

    def check_field(name: Any, where: str) -> str:
        if not isinstance(name, str) or name not in index:
            raise _fail(
                source,
                f"{where} field {shown(name)} is unknown for scenario "
                f"{kind!r}: accepted {', '.join(sorted(index))}",
            )
        return name

    fixed = data.get("set") or {}
    if not isinstance(fixed, dict):
        raise _fail(source, "set must be a mapping of field: value")
    fixed_items = tuple(
        (check_field(k, "set"), _scalar(source, f"set field {k}", v)) for k, v in fixed.items()
    )
    grid = data.get("grid") or {}
    if not isinstance(grid, dict):
        raise _fail(source, "grid must be a mapping of field: list of values")
    grid_items = []
    for name, values in grid.items():
        check_field(name, "grid")
        if not isinstance(values, list) or not values:
            raise _fail(source, f"grid field {name} must be a non-empty list of values")
        grid_items.append(
            (name, tuple(_scalar(source, f"grid field {name}: value", v) for v in values))
        )
    random_fields: list[tuple[str, Distribution]] = []
    count, seed = 0, 0
    if "random" in data:
        rnd = data["random"]
        if not isinstance(rnd, dict) or set(rnd) - {"count", "seed", "fields"}:
            raise _fail(source, "random must be a mapping with count, seed and fields")
        count, seed = rnd.get("count"), rnd.get("seed", 0)
        if not isinstance(count, int) or isinstance(count, bool) or not 1 <= count <= 10**6:
            raise _fail(
                source,
                f"random count = {shown(count)} is out of range: accepted "
                f"an integer from 1 to 1000000",
            )
        if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
            raise _fail(source, f"random seed = {shown(seed)} is not accepted: an integer >= 0")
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
    spec = SweepSpec(
        kind, strategies, fixed_items, tuple(grid_items), tuple(random_fields), count, seed
    )
    try:
        make_scenario(kind, overrides=[f"{k}={_as_text(v)}" for k, v in fixed_items])
    except ConfigError as err:
        raise _fail(source, f"set: {err}") from None
    return spec


class _RepeatedKeyError(Exception):
    """A key given twice in one mapping of a spec file."""


class _SpecLoader(yaml.SafeLoader):
    """PyYAML's safe loader that refuses a key given twice in one mapping
    (it would silently keep the last value). Keys merged in with ``<<`` may
    still be overridden, as YAML intends."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge" or not isinstance(
                key_node, yaml.ScalarNode
            ):
                continue
            key = self.construct_object(key_node)
            line = key_node.start_mark.line + 1
            if key in seen:
                raise _RepeatedKeyError(
                    f"{shown(key)} is given twice in one mapping (lines "
                    f"{seen[key]} and {line}): keep one"
                )
            seen[key] = line
        return super().construct_mapping(node, deep)


def load_spec(path: str | Path) -> SweepSpec:
    """Read and check a YAML spec file."""
    path = Path(path)
    where = repr(str(path))
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise ConfigError(
            f"sweep spec {where} is not UTF-8 text (byte {err.start} is "
            f"{err.object[err.start]:#04x})"
        ) from None
    except OSError as err:
        raise ConfigError(f"sweep spec {where} cannot be read: {err.strerror or err}") from None
    try:
        data = yaml.load(text, Loader=_SpecLoader)  # noqa: S506 (a SafeLoader)
    except _RepeatedKeyError as err:
        raise ConfigError(f"sweep spec {where}: {err}") from None
    except RecursionError:
        raise ConfigError(f"sweep spec {where} is not valid YAML: nested too deeply") from None
    except Exception as err:  # YAMLError, and ValueError from bad timestamps
        lines = str(err).strip().splitlines() or [type(err).__name__]
        raise ConfigError(
            f"sweep spec {where} is not valid YAML: {shown(lines[0])[1:-1]}"
        ) from None
    return parse_spec(data, where)


# ---------------------------------------------------------------- tasks


def _hash(scenario: str, strategy: str, overrides: Sequence[str]) -> str:
    text = json.dumps([scenario, strategy, list(overrides)])
    return hashlib.sha1(text.encode()).hexdigest()[:12]


def _width(n: int, least: int) -> int:
    return max(least, len(str(max(n - 1, 0))))


#: runs a spec may expand to unless ``max_runs`` (``--max-runs``) says more:
#: the run list is held in memory (about 1 kB a run), and 100,000 runs of
#: 0.3 s are some 8 hours on one core
MAX_RUNS = 100_000


def count_runs(spec: SweepSpec) -> int:
    """How many runs ``spec`` expands to: grid points x samples x strategies
    (an exact integer, computed without building anything)."""
    return math.prod(len(v) for _, v in spec.grid) * max(spec.count, 1) * len(spec.strategies)


def check_size(spec: SweepSpec, max_runs: int | None = None) -> int:
    """The run count of ``spec``, or ``ConfigError`` naming the fields and the
    figure when it is over ``max_runs`` (default :data:`MAX_RUNS`)."""
    cap = MAX_RUNS if max_runs is None else max_runs
    runs = count_runs(spec)
    if runs > cap:
        parts = [f"{name} ({len(values)} values)" for name, values in spec.grid]
        if spec.has_random:
            parts.append(f"random count {spec.count}")
        parts.append(f"{len(spec.strategies)} strategies")
        figure = f"{runs:,}" if runs < 10**15 else f"{runs:.3e}"
        raise ConfigError(
            f"sweep spec: {' x '.join(parts)} = {figure} runs, over the cap of "
            f"{cap:,}: narrow the spec, or raise the cap with --max-runs"
        )
    return runs


def expand(spec: SweepSpec, max_runs: int | None = None) -> list[SweepTask]:
    """Every run of the spec, in run-id order; a spec of more than
    ``max_runs`` runs (default :data:`MAX_RUNS`) is refused before the list
    is built (:func:`check_size`).

    Grid points are the product of the grid lists in spec order. Random
    samples come from one ``numpy`` PCG64 generator seeded with ``seed``: one
    uniform per (sample, field), sample after sample, mapped through the
    field's distribution, so sample ``i`` does not depend on ``count``, on
    the strategies or on the grid. ``scale`` multiplies the field's value
    at the grid point (else its fixed or default value).
    """
    check_size(spec, max_runs)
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
                parts = ([f"g{g:0{gw}d}"] if spec.grid else []) + (
                    [f"s{s:0{sw}d}"] if s is not None else []
                )
                run_id = "-".join([*parts, strategy])
                tasks.append(
                    SweepTask(
                        run_id,
                        _hash(spec.scenario, strategy, overrides),
                        g if spec.grid else None,
                        s,
                        spec.scenario,
                        strategy,
                        params,
                        overrides,
                    )
                )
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
    from seacd_drake.controllers import StrategySpecError
    from seacd_drake.simulation.experiment import simulate

    start = time.perf_counter()
    row: dict[str, Any] = {
        "run_id": task.run_id,
        "params_hash": task.params_hash,
        "grid_point": task.grid_point,
        "sample": task.sample,
        "scenario": task.scenario,
        "strategy": task.strategy,
        "status": "ok",
        "error": None,
        **dict(task.params),
    }
    try:
        scenario = make_scenario(task.scenario, overrides=task.overrides)
        try:
            result = simulate(scenario, task.strategy)
            summary = result.summary()
            result.built.clear_records()  # the row has what it needs (see clear_records)
        except StrategySpecError as err:  # a plugin's factory failed: not a rejection
            summary = {"status": "error", "error": _error_text(err)}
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

#: columns read back as text whatever they hold: a ``params_hash`` of all
#: digits, or digits with one ``e``, is not a number
TEXT_COLUMNS = ("run_id", "params_hash", "scenario", "strategy", "status", "error", "worker")
#: the values of ``status``
STATUSES = ("ok", "error", "skipped")


def _cell(text: str, column: str = "") -> Any:
    """A CSV cell back to a value: "" is None, text columns stay text,
    numbers are numbers."""
    if text == "":
        return None
    if column in TEXT_COLUMNS:
        return text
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


def _not_ours(path: Path, why: str) -> ConfigError:
    return ConfigError(
        f"--out {repr(str(path))} is not a sweep file of this project ({why}): "
        f"it is left as it is; use another --out"
    )


def _check_row(path: Path, where: str, row: Any) -> str:
    """The run id of a stored row; a row without one is not ours."""
    if not isinstance(row, dict):
        raise _not_ours(path, f"{where} is not a row")
    for key in ("run_id", "params_hash"):
        if not isinstance(row.get(key), str) or not row[key]:
            raise _not_ours(path, f"{where} has no {key}")
    if row.get("status") not in STATUSES:
        raise _not_ours(
            path, f"{where} has status {shown(row.get('status'))}, not one of {', '.join(STATUSES)}"
        )
    return row["run_id"]


def _csv_text(value: Any) -> Any:
    """A value as a CSV cell on one line (every row is one line, so a torn
    write is a torn last line)."""
    if value is None:
        return ""
    if isinstance(value, str):
        return value.replace("\r", " ").replace("\n", " ")
    return value


def _write_csv_atomic(path: Path, rows: Iterable[dict], keys: Sequence[str]) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=list(keys), lineterminator="\n")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _csv_text(row.get(k)) for k in keys})
    os.replace(tmp, path)


def _split_lines(data: bytes) -> tuple[list[bytes], int]:
    """Complete lines of ``data`` and the length of the part they cover
    (a torn last line, without its newline, lies beyond it)."""
    end = data.rfind(b"\n") + 1
    return data[:end].split(b"\n")[:-1], end


def _csv_line(line: bytes, width: int) -> list[str]:
    """One CSV line's cells; ``ValueError`` says why it is not a row of
    ``width`` cells."""
    try:
        text = line.decode("utf-8")
    except UnicodeDecodeError:
        raise ValueError("not UTF-8 text") from None
    try:
        cells = next(csv.reader([text]), [])
    except csv.Error as err:
        raise ValueError(str(err)) from None
    if len(cells) != width:
        raise ValueError(f"{len(cells)} cells where its header has {width}")
    return cells


def _parse_csv(path: Path) -> tuple[dict[str, dict], list[str], int]:
    """The rows of a sweep CSV (the latest per run id), its header, and the
    byte length of its trustworthy part.

    A torn last line (an interrupted write) or a last line that is not a
    row (garbage, NUL bytes) lies beyond that length, so its run is redone.
    Anything else that is not this project's sweep file is refused, never
    overwritten: no header of its columns, an earlier line that is not a
    row, a header with no rows. An empty file is a new one.
    """
    try:
        data = path.read_bytes()
    except OSError as err:
        raise ConfigError(f"--out {repr(str(path))} cannot be read: {err.strerror}") from None
    if not data:
        return {}, [], 0
    lines, end = _split_lines(data)
    if not lines:
        raise _not_ours(path, "no complete header line")
    try:
        header = next(csv.reader([lines[0].decode("utf-8")]), [])
    except UnicodeDecodeError:
        raise _not_ours(path, "line 1 is not UTF-8 text") from None
    except csv.Error as err:
        raise _not_ours(path, f"line 1 is not a CSV header: {err}") from None
    n_id, n_time = len(ID_COLUMNS), len(TIMING_COLUMNS)
    if (
        tuple(header[:n_id]) != ID_COLUMNS
        or tuple(header[-n_time:]) != TIMING_COLUMNS
        or len(set(header)) != len(header)
    ):
        raise _not_ours(path, "its header is not run_id, params_hash, ... worker")
    if len(lines) == 1 and end == len(data):  # (a torn first row after it is ours)
        raise _not_ours(path, "a header with no rows")
    rows: dict[str, dict] = {}
    for number, line in enumerate(lines[1:], start=2):
        last = number == len(lines)
        try:
            cells = _csv_line(line, len(header))
            row = {k: _cell(v, k) for k, v in zip(header, cells, strict=True)}
            run_id = _check_row(path, f"line {number}", row)
        except (ValueError, ConfigError) as err:
            if last:  # garbled by an interruption: dropped, its run redone
                end -= len(line) + 1
                break
            if isinstance(err, ConfigError):
                raise
            raise _not_ours(path, f"line {number}: {repr(str(err))[1:-1]}") from None
        rows.pop(run_id, None)
        rows[run_id] = row
    return rows, header, end


class CsvRows:
    """Rows in a CSV file, appended as they finish. A row with a column the
    header lacks (a strategy with extra metrics) rewrites the file once with
    the wider header, atomically. ``rows`` holds the latest row per run id."""

    def __init__(self, path: Path, repair: bool = True) -> None:
        self.path = path
        self.rows, header, end = _parse_csv(path) if path.exists() else ({}, [], 0)
        if repair and path.exists() and end < path.stat().st_size:
            with open(path, "r+b") as f:
                f.truncate(end)
        self.keys = header if self.rows else []

    def add(self, row: dict) -> None:
        self.rows.pop(row["run_id"], None)
        self.rows[row["run_id"]] = row
        if not self.keys or set(row) - set(self.keys):
            self.keys = _columns(self.rows.values())
            _write_csv_atomic(self.path, self.rows.values(), self.keys)
            return
        with open(self.path, "a", newline="", encoding="utf-8") as f:
            csv.DictWriter(f, fieldnames=self.keys, lineterminator="\n").writerow(
                {k: _csv_text(row.get(k)) for k in self.keys}
            )

    def finish(self, rows: Sequence[dict]) -> None:
        _write_csv_atomic(self.path, rows, _columns(rows))


def _read_journal(path: Path, journal: Path) -> tuple[dict[str, dict], int]:
    """Rows of a Parquet sweep's JSON-lines journal (latest per run id) and
    the byte length of its trustworthy part (see :func:`_parse_csv`)."""
    try:
        data = journal.read_bytes()
    except OSError as err:
        raise ConfigError(
            f"--out {repr(str(path))}: its journal cannot be read: {err.strerror}"
        ) from None
    lines, end = _split_lines(data)
    rows: dict[str, dict] = {}
    for number, line in enumerate(lines, start=1):
        where = f"journal {journal.name} line {number}"
        try:
            try:
                row = json.loads(line)
            except RecursionError:
                raise ValueError("nested too deeply") from None
            run_id = _check_row(path, where, row)
        except (ValueError, ConfigError) as err:
            if number == len(lines):
                end -= len(line) + 1
                break
            if isinstance(err, ConfigError):
                raise
            raise _not_ours(
                path, f"{where} is not JSON: {shown(str(err).splitlines()[0])[1:-1]}"
            ) from None
        rows.pop(run_id, None)
        rows[run_id] = row
    return rows, end


def _read_parquet(path: Path) -> dict[str, dict]:
    """Rows of a finished Parquet sweep file; another file is refused."""
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(path)
    except Exception as err:  # ArrowInvalid, OSError: not Parquet, or unreadable
        raise _not_ours(
            path,
            f"not readable as Parquet: {shown(str(err).splitlines()[0] if str(err) else '')[1:-1]}",
        ) from None
    names = table.column_names
    n_id, n_time = len(ID_COLUMNS), len(TIMING_COLUMNS)
    if tuple(names[:n_id]) != ID_COLUMNS or tuple(names[-n_time:]) != TIMING_COLUMNS:
        raise _not_ours(path, "its columns are not run_id, params_hash, ... worker")
    rows: dict[str, dict] = {}
    for number, row in enumerate(table.to_pylist(), start=1):
        run_id = _check_row(path, f"row {number}", row)
        rows.pop(run_id, None)
        rows[run_id] = row
    return rows


class ParquetRows:
    """Rows in a Parquet file. Parquet cannot be appended to, so finished rows
    go to a JSON-lines journal beside it (``FILE.parquet.partial.jsonl``),
    and the Parquet file is written when the sweep is complete. A journal
    row overrides the Parquet file's row of the same run id."""

    def __init__(self, path: Path, repair: bool = True) -> None:
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise ConfigError(
                f"writing Parquet needs pyarrow: {MISSING_EXTRA} (or use a .csv output)"
            ) from None
        self.path = path
        self.journal = journal_path(path)
        self.rows: dict[str, dict] = {}
        if path.exists() and path.stat().st_size > 0:
            self.rows = _read_parquet(path)
        if self.journal.exists():
            journal_rows, end = _read_journal(path, self.journal)
            if repair and end < self.journal.stat().st_size:
                with open(self.journal, "r+b") as f:
                    f.truncate(end)
            for run_id, row in journal_rows.items():
                self.rows.pop(run_id, None)
                self.rows[run_id] = row

    def add(self, row: dict) -> None:
        self.rows.pop(row["run_id"], None)
        self.rows[row["run_id"]] = row
        with open(self.journal, "a", encoding="utf-8") as f:
            f.write(json.dumps(json_safe(row)) + "\n")

    def finish(self, rows: Sequence[dict]) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        keys = _columns(rows)
        table = pa.Table.from_pylist([{k: json_safe(r.get(k)) for k in keys} for r in rows])
        tmp = self.path.with_name(self.path.name + ".tmp")
        pq.write_table(table, tmp)
        os.replace(tmp, self.path)
        self.journal.unlink(missing_ok=True)


def journal_path(path: Path) -> Path:
    """Where a Parquet sweep journals its rows until it completes."""
    return path.with_name(path.name + ".partial.jsonl")


def _check_out(path: Path) -> None:
    if path.suffix not in (".csv", ".parquet", ".pq"):
        raise ConfigError(f"--out {repr(str(path))} is not accepted: a .csv or .parquet file")
    if path.is_dir():
        raise ConfigError(f"--out {repr(str(path))} is a directory: a .csv or .parquet file")
    # the longest name written beside it: the Parquet journal, or the lock
    beside = journal_path(path) if path.suffix != ".csv" else path.with_name(path.name + ".lock")
    longest = len(os.fsencode(beside.name))
    if longest > _name_max(path.parent):
        raise ConfigError(
            f"--out {repr(str(path))}: the name is too long ({beside.name[-20:]!r} "
            f"beside it, {longest} bytes, is over the {_name_max(path.parent)} "
            f"the file system takes)"
        )


def _name_max(folder: Path) -> int:
    """The longest file name the folder's file system takes (its nearest
    existing ancestor's; 255 if it does not say)."""
    for where in (folder, *folder.parents):
        if where.is_dir():
            try:
                return os.pathconf(where, "PC_NAME_MAX")
            except (OSError, ValueError):
                break
    return 255


def open_rows(path: str | Path, repair: bool = True) -> CsvRows | ParquetRows:
    """The row store for ``path`` by its suffix (.csv or .parquet); with
    ``repair`` a torn or garbled last line is cut off the file (hold the
    :class:`OutputLock` for that)."""
    path = Path(path)
    _check_out(path)
    if path.suffix == ".csv":
        return CsvRows(path, repair)
    return ParquetRows(path, repair)


def read_rows(path: str | Path) -> list[dict]:
    """The rows of a finished (or partial) sweep file, typed, in run order;
    the file is not changed (a sweep may be writing it)."""
    rows = open_rows(path, repair=False).rows
    return [rows[k] for k in sorted(rows)]


#: lock files this process holds: POSIX locks do not exclude the process
#: that holds them, so two sweeps in one process are kept apart here
_HELD: set[str] = set()
_HELD_GUARD = threading.Lock()


class OutputLock:
    """An exclusive lock on a sweep's output: ``OUT.lock`` beside it, holding
    the holder's pid and host, locked with ``fcntl.lockf``. The kernel drops
    the lock when its process ends however it ends, so a dead holder blocks
    nobody (its stale file is taken over); a POSIX lock is not inherited by
    forked workers."""

    def __init__(self, out: Path) -> None:
        self.out = out
        self.path = out.with_name(out.name + ".lock")
        self.fd: int | None = None

    def holder(self) -> str:
        """What the lock file says of its holder."""
        try:
            text = self.path.read_text(encoding="utf-8", errors="replace").strip()
        except OSError:
            text = ""
        return text or "a process that has not written its pid yet"

    def acquire(self) -> None:
        """Take the lock, or raise ``ConfigError`` naming its holder."""
        where = repr(str(self.out))
        key = os.path.abspath(self.path)
        with _HELD_GUARD:
            if key in _HELD:
                raise ConfigError(
                    f"--out {where} is in use by another sweep (pid "
                    f"{os.getpid()} on host {socket.gethostname()}, this "
                    f"process): wait for it or use another --out"
                )
            _HELD.add(key)
        try:
            self._lock(where)
        except BaseException:
            with _HELD_GUARD:
                _HELD.discard(key)
            raise

    def _lock(self, where: str) -> None:
        import fcntl

        try:
            self.out.parent.mkdir(parents=True, exist_ok=True)
        except FileExistsError:
            raise ConfigError(
                f"--out {where} cannot be written: a part of its folder is a file, not a directory"
            ) from None
        except OSError as err:
            raise ConfigError(f"--out {where} cannot be written: {err.strerror or err}") from None
        try:
            while True:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
                try:
                    fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except OSError:
                    os.close(fd)
                    raise ConfigError(
                        f"--out {where} is in use by another sweep ({self.holder()}, lock "
                        f"file {repr(str(self.path))}): wait for it or use another --out"
                    ) from None
                try:  # the holder may have removed the file between open and lock
                    same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
                except FileNotFoundError:
                    same = False
                if same:
                    break
                os.close(fd)
            os.ftruncate(fd, 0)
            os.write(fd, f"pid {os.getpid()} on host {socket.gethostname()}\n".encode())
        except OSError as err:
            raise ConfigError(f"--out {where} cannot be written: {err.strerror or err}") from None
        self.fd = fd

    def release(self) -> None:
        """Remove the lock file and drop the lock."""
        if self.fd is None:
            return
        try:
            os.unlink(self.path)
        except OSError:
            pass
        os.close(self.fd)
        self.fd = None
        with _HELD_GUARD:
            _HELD.discard(os.path.abspath(self.path))

    def __enter__(self) -> OutputLock:
        self.acquire()
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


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
    for (_, strategy), members in sorted(
        groups.items(),
        key=lambda kv: (-1 if kv[0][0] is None else kv[0][0], rank.get(kv[0][1], len(rank))),
    ):
        ok = [m for m in members if m.get("status") == "ok"]
        line: dict[str, Any] = {
            "strategy": strategy,
            "runs": len(members),
            "failed": len(members) - len(ok),
        }
        line.update({f: members[0].get(f) for f in grid_fields})
        for key, _ in SUMMARY_METRICS:
            values = [float(m[key]) for m in ok if m.get(key) is not None]
            line[key] = _spread(values, len(ok) - len(values))
        table.append(line)
    columns = [(f, f) for f in grid_fields] + [
        ("strategy", "strategy"),
        ("runs", "runs"),
        ("failed", "failed"),
        *SUMMARY_METRICS,
    ]
    return markdown(table, columns)


# ---------------------------------------------------------------- backends


def _run_local(tasks: Sequence[SweepTask], on_row: Callable[[dict], None]) -> None:
    for task in tasks:
        on_row(run_task(task))


def _crash_row(task: SweepTask) -> dict[str, Any]:
    return {
        "run_id": task.run_id,
        "params_hash": task.params_hash,
        "grid_point": task.grid_point,
        "sample": task.sample,
        "scenario": task.scenario,
        "strategy": task.strategy,
        "status": "error",
        "error": "the worker process died during this run (a crash inside the "
        "simulation: run it alone with seacd run to see its message)",
        **dict(task.params),
    }


def _run_processes(
    tasks: Sequence[SweepTask], workers: int, on_row: Callable[[dict], None]
) -> None:
    import seacd_drake.simulation.experiment  # noqa: F401  (forked workers start with it loaded)

    for _, row in resilient_map(run_task, tasks, workers, _crash_row):
        on_row(row)


def _dask():
    try:
        import distributed
    except ImportError:
        raise ConfigError(f"--scheduler needs dask.distributed: {MISSING_EXTRA}") from None
    return distributed


#: seconds each network step of ``--scheduler`` (connect, handshake, first
#: reply) may take before the sweep gives up with one line
SCHEDULER_TIMEOUT_S = 10.0
_ADDRESS = re.compile(r"tcp://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):([0-9]{1,5})")


def check_scheduler(scheduler: str) -> None:
    """Refuse an address this command cannot use, before anything runs:
    ``local`` or ``tcp://HOST:PORT`` (``tls://`` needs certificates and keys
    that ``seacd sweep`` does not take: tunnel the scheduler's port instead)."""
    if scheduler.startswith("tls://"):
        raise ConfigError(
            f"--scheduler = {shown(scheduler)} is not accepted: tls:// needs "
            f"TLS certificates this command does not take; use local or "
            f"tcp://HOST:PORT (e.g. through an SSH tunnel)"
        )
    match = _ADDRESS.fullmatch(scheduler)
    if scheduler != "local" and (match is None or not 1 <= int(match[2]) <= 65535):
        raise ConfigError(
            f"--scheduler = {shown(scheduler)} is not accepted: local or "
            f"tcp://HOST:PORT with a port from 1 to 65535"
        )
    _dask()


def probe_scheduler(address: str, timeout_s: float = SCHEDULER_TIMEOUT_S) -> None:
    """Connect to ``address``, do Dask's handshake and ask its identity, the
    whole within ``timeout_s``; else ``ConfigError`` naming the address.

    ``distributed.Client``'s own timeout covers the TCP connect only: a port
    that accepts and never speaks Dask (an HTTP server, a silent socket)
    held it for minutes.
    """
    import asyncio

    from distributed.core import rpc

    async def identity() -> Any:
        async with rpc(address, timeout=timeout_s) as remote:
            return await remote.identity()

    outcome: dict[str, Any] = {}

    def probe() -> None:  # a thread of its own: the caller may run an event loop
        try:
            outcome["reply"] = asyncio.run(asyncio.wait_for(identity(), timeout_s))
        except BaseException as err:  # noqa: BLE001 (handed to the caller)
            outcome["error"] = err

    thread = threading.Thread(target=probe, name="seacd-scheduler-probe", daemon=True)
    thread.start()
    thread.join(timeout_s + 5.0)
    try:
        if thread.is_alive():
            raise TimeoutError
        if "error" in outcome:
            raise outcome["error"]
        reply = outcome["reply"]
    except (TimeoutError, asyncio.TimeoutError):
        raise ConfigError(
            f"--scheduler {address}: no Dask reply within {timeout_s:g} s "
            f"(is a Dask scheduler listening there?)"
        ) from None
    except Exception as err:  # OSError, a comm or protocol error: one line
        text = str(err).strip().splitlines()
        raise ConfigError(
            f"--scheduler {address}: cannot connect ({text[0] if text else type(err).__name__})"
        ) from None
    kind = reply.get("type") if isinstance(reply, dict) else None
    if kind != "Scheduler":
        raise ConfigError(
            f"--scheduler {address}: the reply is not a Dask scheduler's (type {shown(kind)})"
        )


def _run_dask(
    tasks: Sequence[SweepTask],
    scheduler: str,
    workers: int,
    on_row: Callable[[dict], None],
    timeout_s: float = SCHEDULER_TIMEOUT_S,
) -> None:
    distributed = _dask()
    cluster = None
    if scheduler == "local":
        import logging

        cluster = distributed.LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )
        client = distributed.Client(cluster)
    else:
        probe_scheduler(scheduler, timeout_s)
        try:
            client = distributed.Client(scheduler, timeout=f"{timeout_s}s")
        except OSError as err:
            raise ConfigError(f"--scheduler {scheduler}: cannot connect ({err})") from None
        try:  # a scheduler without workers would hold the tasks forever
            client.wait_for_workers(1, timeout=timeout_s)
        except Exception:  # TimeoutError, or the scheduler went away
            client.close()
            raise ConfigError(
                f"--scheduler {scheduler}: no Dask worker joined within "
                f"{timeout_s:g} s (start one with: dask worker "
                f"{scheduler})"
            ) from None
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
    """What a sweep did: ``ran`` and ``failed`` count this call's runs,
    ``resumed`` the rows it kept from the file (``retried`` error rows it
    ran again), ``rows`` what the file holds at the end (one per run id)."""

    path: Path
    total: int
    resumed: int
    ran: int
    failed: int
    wall_s: float
    rows: list[dict]
    retried: int = 0

    @property
    def held(self) -> int:
        """Rows in the file: one per run id."""
        return len(self.rows)

    @property
    def errors(self) -> int:
        """Rows in the file with status ``error`` (this call's and kept ones)."""
        return sum(r.get("status") == "error" for r in self.rows)

    @property
    def complete(self) -> bool:
        return self.held == self.total

    @property
    def runs_per_s(self) -> float:
        return self.ran / self.wall_s if self.wall_s > 0 else math.nan


def _check_resumable(existing: Iterable[dict], planned: dict[str, SweepTask], path: Path) -> None:
    for row in existing:
        task = planned.get(str(row.get("run_id")))
        if task is None or str(row.get("params_hash")) != task.params_hash:
            raise ConfigError(
                f"--out {repr(str(path))} holds rows of another spec (run "
                f"{shown(row.get('run_id'))} differs from this spec's): use another --out "
                f"or remove the file"
            )


def run_sweep(
    spec: SweepSpec,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    retry_errors: bool = False,
    progress: bool = True,
    max_runs: int | None = None,
    scheduler_timeout_s: float = SCHEDULER_TIMEOUT_S,
) -> SweepReport:
    """Run every task of ``spec`` not yet in ``out``; see the module doc.

    The output is locked (:class:`OutputLock`) from before it is read until
    it is rewritten in run order at the end, so two sweeps never share it.
    """
    start = time.perf_counter()
    if scheduler:
        check_scheduler(scheduler)
    out = Path(out)
    _check_out(out)
    tasks = expand(spec, max_runs=max_runs)
    planned = {t.run_id: t for t in tasks}
    with OutputLock(out):
        store = open_rows(out)
        _check_resumable(store.rows.values(), planned, store.path)
        retry = {k for k, r in store.rows.items() if retry_errors and r.get("status") == "error"}
        done = set(store.rows) - retry
        todo = [t for t in tasks if t.run_id not in done]
        workers = workers or os.cpu_count() or 1
        bar = ProgressBar(
            len(todo),
            "sweep",
            stream=sys.stderr if progress else NullStream(),
            expected_s=estimate_s([typical_run_s(t.scenario, t.strategy) for t in todo], workers),
            workers=workers,
        )
        ran = failed = 0

        def on_row(row: dict) -> None:
            nonlocal ran, failed
            store.add(row)
            ran += 1
            failed += row["status"] == "error"
            bar.advance(
                f"{row['run_id']}" + ("" if row["status"] == "ok" else f" ({row['status']})")
            )

        try:
            if not todo:
                pass
            elif scheduler:
                _run_dask(todo, scheduler, workers, on_row, scheduler_timeout_s)
            elif workers <= 1 or len(todo) == 1:
                _run_local(todo, on_row)
            else:
                _run_processes(todo, min(workers, len(todo)), on_row)
        finally:
            bar.close()
        order = {run_id: i for i, run_id in enumerate(planned)}
        rows = sorted(store.rows.values(), key=lambda r: order[r["run_id"]])
        report = SweepReport(
            store.path,
            len(tasks),
            len(done),
            ran,
            failed,
            time.perf_counter() - start,
            rows,
            len(retry),
        )
        store.finish(rows)
    return report
