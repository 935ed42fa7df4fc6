"""Damper design: the smallest MR damper of the ``mr`` scenario that meets targets.

The search is over the damper's geometry and field, the fields of
:class:`~seacd_drake.scenarios.mr.MrDamperConfig`: ``R1``, ``R2``, ``gap``,
``faces`` and ``yield_stress_on``. Every target is a numeric key of ``seacd
run --json`` read as an upper bound (``max_overshoot_deg=1``: at most 1 deg).
A run that does not give a value for a target key (``None``: no crossing, or
still ringing at the end of the run) misses that target.

Size. ``max_torque_nm`` is the yield torque at the fluid's full 60 kPa,
``faces * (2/3) * pi * (R2^3 - R1^3) * 60 kPa`` (the damper's capacity: what
it could hold at full field, whatever field the design uses), and
``volume_m3`` the shear stack's: a cylinder of radius ``R2`` holding
``faces`` fluid gaps and ``faces + 1`` plates of :data:`PLATE_THICKNESS`
(alternate rotor and housing discs bounding each gap), ``pi * R2^2 *
(faces * gap + (faces + 1) * PLATE_THICKNESS)``. The thesis damper (R1 20 mm,
R2 80 mm, gap 0.2 mm, 2 faces): 126.7 N·m and 128.7 cm³. The search
minimizes one of the two (``size``, default ``max_torque_nm``), the other
breaking ties.

Manufacturable bounds (:class:`Bounds`): a gap of 0.1 to 1 mm (below
0.1 mm the discs' flatness and runout tolerances are of the gap's size;
above 1 mm a coil of the damper's size cannot drive the fluid to its
yield stress), radii from a 5 mm shaft to 100 mm, at least 5 mm of
annulus (R2 - R1), 1 to 8 faces, a field of 1 to 60 kPa (the fluid's
range, LORD MRF-140CG). Values are rounded to what a drawing gives
(:data:`RESOLUTION`: 0.1 mm radii, 0.01 mm gap, 100 Pa of field), so every
design is a short, exact ``--set`` line.

Search. A coarse grid (:class:`DesignSpace`) runs as one ``seacd sweep``
grid (:func:`seacd_drake.studies.sweep.run_sweep`: worker processes or a Dask
scheduler). Then, from the smallest designs that meet the targets (or, if
none does, the closest), each with its own number of faces, COBYLA
(``scipy.optimize.minimize``) shrinks the size over the continuous fields
with the targets as constraints; these refinements run in parallel on the
worker pool (:func:`seacd_drake.studies.workers.resilient_map`), each running its
designs one after the other with the sweep's own run function
(:func:`seacd_drake.studies.sweep.run_task`). A second round refines the face
counts next to the best design's (none of the coarse grid's, e.g. 3 between
2 and 4), started at its capacity. The result is the smallest design
*evaluated* that meets every target, so its metrics are those of a real run:
``seacd run --scenario mr --strategy S --set ...`` with its ``set`` values
gives them exactly.

The evaluation is injectable (``evaluate``: a design to a row of metrics),
so the search can be tested on problems with a closed-form answer.
"""

from __future__ import annotations

import dataclasses as dc
import math
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import minimize

from seacd_drake.scenarios import ConfigError, field_index, make_scenario, scenario_class
from seacd_drake.scenarios.mr import MRF_140CG_MAX_YIELD_STRESS, MrDamperConfig
from seacd_drake.studies.sweep import (
    ID_COLUMNS,
    TIMING_COLUMNS,
    SweepSpec,
    expand,
    run_sweep,
    run_task,
)
from seacd_drake.studies.workers import resilient_map
from seacd_drake.systems.dampers import MrDamper

#: the searched fields, in the order of :class:`Design`
DESIGN_FIELDS = ("R1", "R2", "gap", "faces", "yield_stress_on")
#: thickness of each plate (rotor or housing disc) of the shear stack, m
PLATE_THICKNESS = 2e-3
#: drawing resolution of the continuous fields (SI units)
RESOLUTION = {"R1": 1e-4, "R2": 1e-4, "gap": 1e-5, "yield_stress_on": 100.0}
#: least designs per refinement: COBYLA needs (variables + 2) for its first model
MIN_EVALUATIONS = 6
#: the size measures a search can minimize
SIZES = ("max_torque_nm", "volume_m3")
#: keys of a run's JSON that measure the machine (wall and solve times), not
#: the model: they are not reproducible, so they are neither targets nor compared
MACHINE_KEYS = (*TIMING_COLUMNS, "run_wall_s")
MACHINE_PREFIXES = ("mpc_solve_us", "mpc_solve_cpu_us")


@dc.dataclass(frozen=True)
class Bounds:
    """Manufacturable bounds of the searched fields (SI); see the module doc."""

    R1: tuple[float, float] = (5e-3, 95e-3)
    R2: tuple[float, float] = (10e-3, 100e-3)
    #: least annulus width R2 - R1, m
    annulus: float = 5e-3
    gap: tuple[float, float] = (0.1e-3, 1.0e-3)
    faces: tuple[int, int] = (1, 8)
    yield_stress_on: tuple[float, float] = (1e3, MRF_140CG_MAX_YIELD_STRESS)


BOUNDS = Bounds()


@dc.dataclass(frozen=True)
class Design:
    """One damper: geometry (m), faces and field (Pa)."""

    R1: float
    R2: float
    gap: float
    faces: int
    yield_stress_on: float

    @property
    def max_torque_nm(self) -> float:
        """Yield torque at the fluid's full 60 kPa, N·m (the capacity)."""
        law = MrDamper(R1=self.R1, R2=self.R2, h=self.gap, n=self.faces)
        return law.c_yield * MRF_140CG_MAX_YIELD_STRESS

    @property
    def volume_m3(self) -> float:
        """Volume of the shear stack (gaps and plates, radius R2), m³."""
        length = self.faces * self.gap + (self.faces + 1) * PLATE_THICKNESS
        return math.pi * self.R2**2 * length

    def size(self, measure: str) -> float:
        return self.max_torque_nm if measure == "max_torque_nm" else self.volume_m3

    def fields(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in DESIGN_FIELDS}

    def overrides(self) -> list[str]:
        """The ``--set KEY=VALUE`` texts of this design (floats in full)."""
        return [f"{k}={v!r}" for k, v in self.fields().items()]


def thesis_design() -> Design:
    """The thesis damper at its default field (the mr scenario's defaults)."""
    d = MrDamperConfig()
    return Design(d.R1, d.R2, d.gap, d.faces, d.yield_stress_on)


def _snap(value: float, step: float) -> float:
    """``value`` rounded to a multiple of ``step``, as a short exact float."""
    digits = max(0, -math.floor(math.log10(step)) + 1)
    return float(round(round(value / step) * step, digits))


def make_design(
    R1: float, R2: float, gap: float, faces: int, yield_stress_on: float, bounds: Bounds = BOUNDS
) -> Design:
    """A design rounded to :data:`RESOLUTION` and clipped into ``bounds``
    (R1 lowered to keep the least annulus)."""
    R2 = _snap(min(max(R2, bounds.R2[0]), bounds.R2[1]), RESOLUTION["R2"])
    R1_high = min(bounds.R1[1], R2 - bounds.annulus)
    R1 = min(max(R1, bounds.R1[0]), R1_high)
    R1 = _snap(R1, RESOLUTION["R1"])
    if R1 > R1_high + 1e-12:
        R1 = _snap(R1 - RESOLUTION["R1"], RESOLUTION["R1"])
    gap = _snap(min(max(gap, bounds.gap[0]), bounds.gap[1]), RESOLUTION["gap"])
    faces = int(min(max(int(faces), bounds.faces[0]), bounds.faces[1]))
    field = _snap(
        min(max(yield_stress_on, bounds.yield_stress_on[0]), bounds.yield_stress_on[1]),
        RESOLUTION["yield_stress_on"],
    )
    return Design(R1, R2, gap, faces, field)


@dc.dataclass(frozen=True)
class DesignSpace:
    """The coarse grid (every combination) and the search's bounds.

    The default grid: 72 designs from 0.4 to 1000 N·m of capacity (R1 at the
    5 mm shaft; R2 15 to 100 mm; 1, 2 or 4 faces; gap 0.2 or 0.6 mm; field
    20 or 60 kPa)."""

    R1: tuple[float, ...] = (5e-3,)
    R2: tuple[float, ...] = (15e-3, 25e-3, 40e-3, 60e-3, 80e-3, 100e-3)
    gap: tuple[float, ...] = (0.2e-3, 0.6e-3)
    faces: tuple[int, ...] = (1, 2, 4)
    yield_stress_on: tuple[float, ...] = (20e3, 60e3)
    bounds: Bounds = BOUNDS

    def grid(self) -> list[Design]:
        """The coarse designs (invalid combinations, R2 - R1 below the
        annulus, left out), each rounded and within bounds."""
        out: list[Design] = []
        for r1 in self.R1:
            for r2 in self.R2:
                if r2 - r1 < self.bounds.annulus - 1e-12:
                    continue
                for gap in self.gap:
                    for faces in self.faces:
                        for field in self.yield_stress_on:
                            d = make_design(r1, r2, gap, faces, field, self.bounds)
                            if d not in out:
                                out.append(d)
        return out


# ---------------------------------------------------------------- targets


def parse_targets(texts: Sequence[str]) -> dict[str, float]:
    """``KEY=VALUE`` texts to {key: upper bound}; ``ConfigError`` (one line)
    for a malformed one. Keys are checked against a run's JSON later
    (:func:`check_target_keys`)."""
    targets: dict[str, float] = {}
    for text in texts:
        key, sep, value = text.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError(
                f"--target {text!r} is not accepted: KEY=VALUE, e.g. max_overshoot_deg=1"
            )
        try:
            bound = float(value)
        except ValueError:
            raise ConfigError(
                f"--target {key} = {value.strip()!r} is not accepted: "
                f"a finite number (the metric's upper bound)"
            ) from None
        if not math.isfinite(bound):
            raise ConfigError(
                f"--target {key} = {value.strip()} is not accepted: "
                f"a finite number (the metric's upper bound)"
            )
        if key in targets:
            raise ConfigError(f"--target {key} is given twice: accepted once per key")
        targets[key] = bound
    if not targets:
        raise ConfigError("--target is needed: at least one KEY=VALUE (an upper bound)")
    return targets


def _is_machine_key(key: str) -> bool:
    return key in MACHINE_KEYS or key.startswith(MACHINE_PREFIXES)


def metrics_of(row: Mapping[str, Any]) -> dict[str, Any]:
    """The run's JSON keys of a sweep row, without its id columns, its
    design fields and what measures the machine."""
    skip = set(ID_COLUMNS) | set(DESIGN_FIELDS)
    return {k: v for k, v in row.items() if k not in skip and not _is_machine_key(k)}


def target_keys(metrics: Mapping[str, Any]) -> list[str]:
    """The keys a target may name: the run's numeric, reproducible keys."""
    return sorted(
        k
        for k, v in metrics.items()
        if (v is None or isinstance(v, int | float)) and not isinstance(v, bool)
    )


def check_target_keys(targets: Mapping[str, float], metrics: Mapping[str, Any]) -> None:
    """``ConfigError`` (one line) for a target key the run's JSON lacks."""
    accepted = target_keys(metrics)
    for key in targets:
        if key not in accepted:
            raise ConfigError(f"--target {key} is unknown: accepted {', '.join(accepted)}")


def misses(metrics: Mapping[str, Any], targets: Mapping[str, float]) -> list[dict[str, Any]]:
    """The targets a run misses: ``{key, target, value}`` (value None: the run
    gives none)."""
    out = []
    for key, bound in targets.items():
        value = metrics.get(key)
        ok = isinstance(value, int | float) and math.isfinite(value) and value <= bound
        if not ok:
            out.append({"key": key, "target": bound, "value": value})
    return out


def shortfall(metrics: Mapping[str, Any], targets: Mapping[str, float]) -> float:
    """How far a run is from meeting the targets: the largest excess over a
    target relative to max(|target|, 1e-9); 0 when every target is met,
    infinity when a target has no value."""
    worst = 0.0
    for key, bound in targets.items():
        value = metrics.get(key)
        if not (isinstance(value, int | float) and math.isfinite(value)):
            return math.inf
        worst = max(worst, (value - bound) / max(abs(bound), 1e-9))
    return worst


# ---------------------------------------------------------------- evaluation

#: a design to a row: ``status`` (``ok`` or not), ``error``, and the run's keys
Evaluate = Callable[[Design], dict]


@dc.dataclass(frozen=True)
class SweepRun:
    """The default evaluation: one ``seacd run`` of the design through the
    sweep's run function, on top of ``base`` (``--set`` texts). Plain data,
    so it pickles to a worker."""

    strategy: str
    base: tuple[str, ...] = ()

    def spec(self, grid: Sequence[tuple[str, tuple]]) -> SweepSpec:
        fixed = tuple((k, v) for k, _, v in (t.partition("=") for t in self.base))
        return SweepSpec("mr", (self.strategy,), fixed, tuple(grid))

    def __call__(self, design: Design) -> dict:
        grid = [(k, (v,)) for k, v in design.fields().items()]
        return run_task(expand(self.spec(grid))[0])


@dc.dataclass
class Evaluated:
    """A design and what its run gave."""

    design: Design
    stage: str
    status: str
    error: str | None
    metrics: dict[str, Any]

    def entry(self, targets: Mapping[str, float]) -> dict[str, Any]:
        """The JSON of a design: fields, sizes, ``set``, status and metrics."""
        missed = (
            misses(self.metrics, targets)
            if self.status == "ok"
            else [{"key": k, "target": v, "value": None} for k, v in targets.items()]
        )
        return {
            **self.design.fields(),
            "max_torque_nm": self.design.max_torque_nm,
            "volume_m3": self.design.volume_m3,
            "stage": self.stage,
            "status": self.status,
            "error": self.error,
            "meets_targets": not missed,
            "misses": missed,
            "set": self.design.overrides(),
            "metrics": self.metrics,
        }


def _evaluated(design: Design, row: Mapping[str, Any], stage: str) -> Evaluated:
    return Evaluated(
        design, stage, str(row.get("status", "error")), row.get("error"), metrics_of(row)
    )


def _design_of_row(row: Mapping[str, Any]) -> Design:
    return Design(
        float(row["R1"]),
        float(row["R2"]),
        float(row["gap"]),
        int(row["faces"]),
        float(row["yield_stress_on"]),
    )


def _coarse_sweep(
    designs: Sequence[Design], run: SweepRun, workers: int, scheduler: str | None, progress: bool
) -> list[Evaluated]:
    """The coarse grid as one sweep (processes or Dask): its rows, in grid order."""
    grid = [(name, tuple(sorted({getattr(d, name) for d in designs}))) for name in DESIGN_FIELDS]
    wanted = set(designs)
    with tempfile.TemporaryDirectory(prefix="seacd-design-") as tmp:
        report = run_sweep(
            run.spec(grid),
            Path(tmp) / "coarse.csv",
            workers=workers,
            scheduler=scheduler,
            progress=progress,
        )
    by_design = {}
    for row in report.rows:
        design = _design_of_row(row)
        if design in wanted:
            by_design[design] = _evaluated(design, row, "coarse")
    return [by_design[d] for d in designs if d in by_design]


# ---------------------------------------------------------------- refinement


@dc.dataclass(frozen=True)
class Refinement:
    """One COBYLA refinement from ``start`` with its faces fixed (plain data:
    it runs in a worker process)."""

    evaluate: Evaluate
    start: Design
    targets: tuple[tuple[str, float], ...]
    size: str
    bounds: Bounds
    max_evaluations: int
    #: the start's metrics (known from the coarse grid: not run again)
    start_metrics: tuple[tuple[str, Any], ...] = ()

    def _to_design(self, x: np.ndarray) -> Design:
        b = self.bounds
        u = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
        R2 = _log_map(u[0], b.R2)
        R1 = b.R1[0] + u[1] * max(0.0, min(b.R1[1], R2 - b.annulus) - b.R1[0])
        return Design(
            R1, R2, _log_map(u[2], b.gap), self.start.faces, _log_map(u[3], b.yield_stress_on)
        )

    def _to_x(self, d: Design) -> np.ndarray:
        b = self.bounds
        room = max(0.0, min(b.R1[1], d.R2 - b.annulus) - b.R1[0])
        return np.array(
            [
                _log_unmap(d.R2, b.R2),
                (d.R1 - b.R1[0]) / room if room > 0 else 0.0,
                _log_unmap(d.gap, b.gap),
                _log_unmap(d.yield_stress_on, b.yield_stress_on),
            ]
        )

    def run(self) -> list[Evaluated]:
        """The designs this refinement evaluated (the start too, unless its
        metrics were given)."""
        targets = dict(self.targets)
        cache: dict[Design, Evaluated] = {}
        if self.start_metrics:
            cache[self.start] = Evaluated(self.start, "known", "ok", None, dict(self.start_metrics))
        scale = self.start.size(self.size)

        def evaluated(x: np.ndarray) -> Evaluated:
            raw = self._to_design(x)
            d = make_design(raw.R1, raw.R2, raw.gap, raw.faces, raw.yield_stress_on, self.bounds)
            if d not in cache:
                cache[d] = _evaluated(d, self.evaluate(d), "refine")
            return cache[d]

        def constraint(key: str, bound: float) -> Callable[[np.ndarray], float]:
            def margin(x: np.ndarray) -> float:
                e = evaluated(x)
                value = e.metrics.get(key) if e.status == "ok" else None
                if not (isinstance(value, int | float) and math.isfinite(value)):
                    return -1.0
                return (bound - value) / max(abs(bound), 1e-9)

            return margin

        minimize(
            lambda x: self._to_design(x).size(self.size) / scale,
            self._to_x(self.start),
            method="COBYLA",
            constraints=[{"type": "ineq", "fun": constraint(k, v)} for k, v in targets.items()],
            bounds=[(0.0, 1.0)] * 4,
            options={"rhobeg": 0.1, "tol": 2e-3, "maxiter": self.max_evaluations},
        )
        return [e for e in cache.values() if e.stage != "known"]


def equal_capacity(design: Design, faces: int, bounds: Bounds = BOUNDS) -> Design:
    """``design`` with ``faces`` faces and R2 changed to keep its capacity
    (R1, gap and field kept; R2 clipped into the bounds)."""
    cube = design.faces / faces * (design.R2**3 - design.R1**3) + design.R1**3
    return make_design(
        design.R1, cube ** (1.0 / 3.0), design.gap, faces, design.yield_stress_on, bounds
    )


def _log_map(u: float, span: tuple[float, float]) -> float:
    lo, hi = math.log(span[0]), math.log(span[1])
    return math.exp(lo + float(u) * (hi - lo))


def _log_unmap(value: float, span: tuple[float, float]) -> float:
    lo, hi = math.log(span[0]), math.log(span[1])
    return min(max((math.log(value) - lo) / (hi - lo), 0.0), 1.0)


def _run_job(job: Refinement) -> list[Evaluated]:
    """A worker's job: one refinement."""
    return job.run()


def _crashed(job: Refinement) -> list[Evaluated]:
    """A refinement whose worker died: an error row for its start."""
    return [
        Evaluated(
            job.start,
            "refine",
            "error",
            "the worker process died during this refinement (run its designs "
            "alone with seacd run to see the message)",
            {},
        )
    ]


# ---------------------------------------------------------------- search


@dc.dataclass
class DesignResult:
    """What a search found (see :meth:`summary` for its JSON)."""

    strategy: str
    targets: dict[str, float]
    size: str
    designs: list[Evaluated]
    thesis: Evaluated
    wall_s: float
    #: wall time of each stage (thesis run, coarse grid, refinements), s:
    #: the thesis run, alone in this process, is the yardstick of a loaded machine
    stage_wall_s: dict[str, float | None] = dc.field(default_factory=dict)

    def _ok(self) -> list[Evaluated]:
        return [e for e in self.designs if e.status == "ok"]

    def _key(self, e: Evaluated) -> tuple[float, float]:
        other = "volume_m3" if self.size == "max_torque_nm" else "max_torque_nm"
        return (e.design.size(self.size), e.design.size(other))

    @property
    def smallest(self) -> Evaluated | None:
        """The smallest design evaluated that meets every target."""
        ok = [e for e in self._ok() if not misses(e.metrics, self.targets)]
        return min(ok, key=self._key) if ok else None

    @property
    def closest(self) -> Evaluated | None:
        """The design nearest to meeting the targets (:func:`shortfall`), the
        smaller on a tie."""
        ok = self._ok()
        if not ok:
            return None
        return min(ok, key=lambda e: (shortfall(e.metrics, self.targets), *self._key(e)))

    @property
    def feasible(self) -> bool:
        return self.smallest is not None

    def pareto(self) -> dict[str, list[Evaluated]]:
        """Per target key, the non-dominated designs in (size, metric), both
        smaller-is-better, by increasing size."""
        out: dict[str, list[Evaluated]] = {}
        for key in self.targets:
            points = [
                e
                for e in self._ok()
                if isinstance(e.metrics.get(key), int | float) and math.isfinite(e.metrics[key])
            ]
            points.sort(key=lambda e: (*self._key(e), e.metrics[key]))
            front: list[Evaluated] = []
            best = math.inf
            for e in points:
                if e.metrics[key] < best:
                    front.append(e)
                    best = e.metrics[key]
            out[key] = front
        return out

    def summary(self) -> dict[str, Any]:
        """The JSON of ``seacd design --json``."""
        smallest, closest = self.smallest, self.closest
        return {
            "scenario": "mr",
            "strategy": self.strategy,
            "status": "ok" if smallest is not None else "infeasible",
            "targets": dict(self.targets),
            "size": self.size,
            "smallest": smallest.entry(self.targets) if smallest else None,
            "closest": closest.entry(self.targets) if closest else None,
            "thesis": self.thesis.entry(self.targets),
            "pareto": {k: [e.entry(self.targets) for e in v] for k, v in self.pareto().items()},
            "designs": [e.entry(self.targets) for e in self.designs],
            "evaluations": len(self.designs),
            "wall_s": self.wall_s,
            "stage_wall_s": dict(self.stage_wall_s),
        }


DESIGN_SET_REFUSED = "is searched by seacd design: not accepted in --set"


def check_base(base: Sequence[str]) -> None:
    """``ConfigError`` for a ``--set`` that names a searched field or is bad."""
    index = field_index(scenario_class("mr"))
    for text in base:
        key = text.partition("=")[0].strip()
        if key in DESIGN_FIELDS:
            raise ConfigError(f"--set {key} {DESIGN_SET_REFUSED}")
        if key not in index:
            raise ConfigError(
                f"--set {key} is unknown for scenario 'mr': accepted "
                f"{', '.join(sorted(set(index) - set(DESIGN_FIELDS)))}"
            )
    make_scenario("mr", overrides=base)


def _starts(
    evaluated: Sequence[Evaluated], targets: Mapping[str, float], size: str, count: int
) -> list[Evaluated]:
    """Up to ``count`` starts, one per number of faces: the smallest design of
    those faces that meets the targets, or, where none does anywhere, the
    closest ones."""
    ok = [e for e in evaluated if e.status == "ok"]
    feasible = [e for e in ok if not misses(e.metrics, targets)]
    if feasible:
        pool = sorted(feasible, key=lambda e: e.design.size(size))
    else:
        pool = sorted(ok, key=lambda e: (shortfall(e.metrics, targets), e.design.size(size)))
    starts: list[Evaluated] = []
    seen: set[int] = set()
    for e in pool:
        if e.design.faces not in seen:
            starts.append(e)
            seen.add(e.design.faces)
        if len(starts) == count:
            break
    return starts


def _run_jobs(jobs: Sequence[Refinement], workers: int) -> list[Evaluated]:
    """Refinements in parallel on ``workers`` processes (here if one), their
    designs in job order whatever order they finish in."""
    if workers > 1 and len(jobs) > 1:
        done = dict(resilient_map(_run_job, jobs, workers, _crashed))
    else:
        done = {i: _run_job(job) for i, job in enumerate(jobs)}
    return [e for i in range(len(jobs)) for e in done[i]]


def _best(
    evaluated: Sequence[Evaluated], targets: Mapping[str, float], size: str
) -> Evaluated | None:
    """The smallest design that meets the targets, else the closest."""
    ok = [e for e in evaluated if e.status == "ok"]
    feasible = [e for e in ok if not misses(e.metrics, targets)]
    if feasible:
        return min(feasible, key=lambda e: e.design.size(size))
    return min(ok, key=lambda e: (shortfall(e.metrics, targets), e.design.size(size)), default=None)


def search(
    strategy: str,
    targets: Mapping[str, float],
    *,
    base: Sequence[str] = (),
    space: DesignSpace | None = None,
    evaluate: Evaluate | None = None,
    workers: int = 1,
    scheduler: str | None = None,
    starts: int = 3,
    max_evaluations: int = 30,
    size: str = "max_torque_nm",
    progress: bool = False,
) -> DesignResult:
    """The smallest damper for ``targets`` with ``strategy``; see the module doc.

    ``base``: ``--set`` texts of the other scenario fields, fixed during the
    search. ``evaluate`` replaces the simulation (tests); without it the
    coarse grid runs as a sweep on ``workers`` processes or ``scheduler``.
    ``starts`` refinements of at most ``max_evaluations`` designs each.
    Target keys are checked against the thesis damper's run (``ConfigError``).
    """
    start_time = time.perf_counter()
    if size not in SIZES:
        raise ConfigError(f"size = {size!r} is not accepted: {', '.join(SIZES)}")
    if starts < 0:
        raise ConfigError(f"starts = {starts} is out of range: accepted >= 0")
    if max_evaluations < MIN_EVALUATIONS:
        raise ConfigError(
            f"max_evaluations = {max_evaluations} is out of range: accepted "
            f">= {MIN_EVALUATIONS} (COBYLA's first model)"
        )
    space = space or DesignSpace()
    targets = dict(targets)
    run = SweepRun(strategy, tuple(base))
    if evaluate is None:
        check_base(base)
    evaluator: Evaluate = evaluate or run

    clock = time.perf_counter()
    thesis = _evaluated(thesis_design(), evaluator(thesis_design()), "thesis")
    walls: dict[str, float | None] = {"thesis_run": time.perf_counter() - clock}
    if thesis.status == "ok":
        check_target_keys(targets, thesis.metrics)

    grid = space.grid()
    clock = time.perf_counter()
    if evaluate is None:
        coarse = _coarse_sweep(grid, run, workers, scheduler, progress)
    else:
        coarse = [_evaluated(d, evaluator(d), "coarse") for d in grid]
    if thesis.status != "ok":
        ok = next((e for e in coarse if e.status == "ok"), None)
        if ok is not None:
            check_target_keys(targets, ok.metrics)

    def refinement(start: Design, metrics: Mapping[str, Any]) -> Refinement:
        return Refinement(
            evaluator,
            start,
            tuple(targets.items()),
            size,
            space.bounds,
            max_evaluations,
            tuple(metrics.items()),
        )

    walls["coarse"] = time.perf_counter() - clock
    clock = time.perf_counter()
    # round 1: from the coarse grid's best of each face count
    jobs = [refinement(s.design, s.metrics) for s in _starts(coarse, targets, size, starts)]
    refined = _run_jobs(jobs, workers)
    # round 2: the face counts next to the best so far, from its capacity
    best = _best([*coarse, *refined], targets, size)
    if jobs and best is not None:
        tried = {j.start.faces for j in jobs}
        low, high = space.bounds.faces
        jobs = [
            refinement(equal_capacity(best.design, f, space.bounds), {})
            for f in (best.design.faces - 1, best.design.faces + 1)
            if low <= f <= high and f not in tried
        ]
        refined += _run_jobs(jobs, workers)
    walls["refine"] = time.perf_counter() - clock

    designs: list[Evaluated] = []
    seen: set[Design] = set()
    for e in [*coarse, *refined]:
        if e.design not in seen:
            seen.add(e.design)
            designs.append(e)
    return DesignResult(
        strategy, targets, size, designs, thesis, time.perf_counter() - start_time, walls
    )
