"""`TraceRecorder`: logs a hybrid run without forcing the integrator to stop.

A fixed-period logger makes the simulator stop at every sample, which caps
the step size. This recorder samples its ``signals`` input at the *start*
of every integration step (a per-step discrete update, so it sees the
unrestricted updates of the same instant, e.g. a new damper command or a
new motor segment) and at the *end* of every step (a per-step publish).
Each step is thus bracketed by its own two samples, jumps at events appear
as two samples at the same time, and :mod:`seacd_drake.metrics.trace` rebuilds
the smooth signals between them by Hermite interpolation.

It also locates the zero crossings of the arm-motor error exactly
(:class:`~seacd_drake.systems.crossings.ErrorCrossingDetector`), and forces a step
boundary at ``marker_times`` (the end of the metrics window). A strategy
that already detects the crossings of the same error with the same
threshold can share its detector (``shared_detector``): then one witness,
not two, locates each crossing, and the recorder has no error input.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import (
    BasicVector,
    Context,
    EventStatus,
    LeafSystem,
    LeafSystem_,
    State,
)
from pydrake.systems.scalar_conversion import TemplateSystem

from seacd_drake.systems.crossings import ErrorCrossingDetector
from seacd_drake.systems.signals import ArmMotorError
from seacd_drake.systems.status import DID_NOTHING
from seacd_drake.systems.templates import fast_template_scope

_NEVER = 1e12


class SampleBuffer:
    """Rows of ``width`` floats in one preallocated numpy block that doubles
    when full: a run of S samples holds about 8 * S * width bytes (at most
    twice that while growing), not one Python array object per sample."""

    def __init__(self, width: int, capacity: int = 1024) -> None:
        self._data = np.empty((max(1, capacity), width))
        self._size = 0

    def __len__(self) -> int:
        return self._size

    def next_row(self) -> np.ndarray:
        """The next row, appended (uninitialized) and returned to be filled."""
        if self._size == self._data.shape[0]:
            grown = np.empty((2 * self._data.shape[0], self._data.shape[1]))
            grown[: self._size] = self._data
            self._data = grown
        row = self._data[self._size]
        self._size += 1
        return row

    def view(self) -> np.ndarray:
        """The rows so far (a view: copy what must outlive the next append)."""
        return self._data[: self._size]

    def last(self) -> np.ndarray | None:
        """The last row, or None when empty."""
        return self._data[self._size - 1] if self._size else None


#: sample kinds in :attr:`Trace.kind`
INITIAL, STEP_START, STEP_END = 0, 1, 2


@dataclass
class Trace:
    """Recorded samples: ``time[i]``, ``kind[i]`` and one array per column."""

    time: np.ndarray
    kind: np.ndarray
    columns: dict[str, np.ndarray]
    crossing_times: np.ndarray
    crossing_rising: np.ndarray
    #: fixed-period samples (``"t"`` plus named signals), e.g. what a
    #: digital controller saw; empty unless the diagram has a SampleRecorder
    samples: dict[str, np.ndarray] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]


_restore_template_scope = fast_template_scope()


@TemplateSystem.define("TraceRecorder_")
def TraceRecorder_(T):  # noqa: N802 (Drake template naming)
    class Impl(LeafSystem_[T]):
        """Records ``signals`` (named ``column_names``) per step; see module doc.

        Only the float instantiation records. Converted to AutoDiffXd or
        Expression (``diagram.ToAutoDiffXd()``) it keeps its input ports and
        records nothing: a differentiated or symbolic diagram has no run to log.
        """

        def _construct(
            self,
            column_names: Sequence[str],
            crossing_threshold: float,
            marker_times: Sequence[float] = (),
            shared_detector: ErrorCrossingDetector | None = None,
            converter=None,
        ) -> None:
            LeafSystem_[T].__init__(self, converter=converter)
            self._names = tuple(column_names)
            self._args = (self._names, crossing_threshold, tuple(marker_times), shared_detector)
            self._signals_port = self.DeclareVectorInputPort("signals", len(self._names))
            self._error_port = None
            self._detector = None
            self._reset()
            if T is not float:
                # the float recorder's layout: Drake gives its per-step
                # discrete update one discrete group
                self.DeclareDiscreteState(1)
                if shared_detector is None:
                    self._error_port = self.DeclareVectorInputPort(
                        "arm_motor_error", ArmMotorError.size
                    )
                return
            if shared_detector is not None:
                if shared_detector.threshold != crossing_threshold:
                    raise ValueError(
                        f"shared_detector threshold = {shared_detector.threshold} rad differs "
                        f"from crossing_threshold = {crossing_threshold} rad"
                    )
                shared_detector.add_listener(self._on_shared_crossing)
            else:
                self._error_port = self.DeclareVectorInputPort(
                    "arm_motor_error", BasicVector(ArmMotorError.size)
                )
                self._detector = ErrorCrossingDetector(
                    self, self._error_port, crossing_threshold, self._on_crossing
                )
            self.DeclareInitializationPublishEvent(self._on_initialize)
            self.DeclarePerStepDiscreteUpdateEvent(self._on_step_start)
            self.DeclarePerStepPublishEvent(self._on_step_end)
            for t in marker_times:
                if t >= 0:
                    self.DeclarePeriodicPublishEvent(
                        period_sec=_NEVER, offset_sec=t, publish=self._on_marker
                    )

        def _construct_copy(self, other, converter=None) -> None:
            Impl._construct(self, *other._args, converter=converter)

        def get_signals_input_port(self):
            return self._signals_port

        def get_arm_motor_error_input_port(self):
            """The error input, or None when the recorder shares a detector."""
            return self._error_port

        @property
        def column_names(self) -> tuple[str, ...]:
            return self._names

        def _reset(self) -> None:
            # one row per sample: time, kind, then the signals
            self._rows = SampleBuffer(2 + len(self._names))
            self._crossings: list[tuple[float, bool]] = []

        def DoGetWitnessFunctions(self, context: Context):
            return [] if self._detector is None else self._detector.witnesses(context)

        def next_stop_time(self, context: Context) -> float:
            """Steps approaching a zero of ``e`` land near it (cheap isolation)."""
            if self._detector is None:
                return math.inf
            return self._detector.next_stop_time(context)

        def _sample(self, context: Context, kind: int) -> None:
            row = self._rows.next_row()
            row[0] = context.get_time()
            row[1] = kind
            row[2:] = self._signals_port.Eval(context)

        def _on_initialize(self, context: Context) -> None:
            self._reset()
            self._sample(context, INITIAL)

        def _on_step_start(self, context: Context, discrete_state) -> EventStatus:
            self._sample(context, STEP_START)
            # It changed no state: reporting so keeps Drake from writing the
            # discrete state back, which would invalidate every cache, including
            # the derivative RK5 computed at the end of the last step (FSAL).
            return DID_NOTHING

        def _on_step_end(self, context: Context) -> None:
            self._sample(context, STEP_END)

        def _on_marker(self, context: Context) -> None:
            """Nothing to do: the timed event only makes the integrator stop here."""

        def _on_crossing(self, context: Context, state: State, rising: bool) -> None:
            self._crossings.append((context.get_time(), rising))

        def _on_shared_crossing(self, t: float, rising: bool) -> None:
            self._crossings.append((t, rising))

        def clear(self) -> None:
            """Drop the samples (see :meth:`BuiltDiagram.clear_records`); a
            new initialization records again."""
            self._rows = SampleBuffer(2 + len(self._names), capacity=1)
            self._crossings = []

        def trace(self) -> Trace:
            """Everything recorded since the last initialization (or clear)."""
            rows = self._rows.view()
            columns = {name: rows[:, 2 + i].copy() for i, name in enumerate(self._names)}
            crossings = np.array(self._crossings, dtype=float).reshape(-1, 2)
            return Trace(
                time=rows[:, 0].copy(),
                kind=rows[:, 1].astype(int),
                columns=columns,
                crossing_times=crossings[:, 0],
                crossing_rising=crossings[:, 1].astype(bool),
            )

    return Impl


#: the float instantiation: the recorder of a simulation
TraceRecorder = TraceRecorder_[None]


class SampleRecorder(LeafSystem):
    """Records ``signals`` every ``period`` from t = 0: a digital logger.

    A periodic publish. Drake publishes a tick at the end of the step that
    reaches it, *before* the updates of that instant, so a sample at ``t``
    holds stateless and time-dependent outputs at ``t`` (encoder readings,
    the commanded angle: what a controller reads at that tick) and
    state-held outputs as they were just before it (a controller's duty:
    the one applied over the preceding period). Use it for what sampled
    instruments saw; the physics trace stays with :class:`TraceRecorder`.
    """

    def __init__(self, column_names: Sequence[str], period: float) -> None:
        super().__init__()
        if not period > 0:
            raise ValueError(f"period = {period} is out of range: accepted > 0 s")
        self._names = tuple(column_names)
        self._signals_port = self.DeclareVectorInputPort("signals", BasicVector(len(self._names)))
        self.DeclareInitializationPublishEvent(self._on_initialize)
        self.DeclarePeriodicPublishEvent(period_sec=period, offset_sec=0.0, publish=self._on_tick)
        # one row per tick: time, then the signals
        self._rows = SampleBuffer(1 + len(self._names))

    def get_signals_input_port(self):
        return self._signals_port

    def _on_initialize(self, context: Context) -> None:
        self._rows = SampleBuffer(1 + len(self._names))

    def _on_tick(self, context: Context) -> None:
        t = context.get_time()
        last = self._rows.last()
        if last is not None and t <= last[0]:
            return  # the tick at t = 0 may be published twice (initialization)
        row = self._rows.next_row()
        row[0] = t
        row[1:] = self._signals_port.Eval(context)

    def clear(self) -> None:
        """Drop the samples; a new initialization records again."""
        self._rows = SampleBuffer(1 + len(self._names), capacity=1)

    def samples(self) -> dict[str, np.ndarray]:
        """``{"t": times, name: values, ...}`` since the last initialization."""
        rows = self._rows.view()
        out = {"t": rows[:, 0].copy()}
        out.update({name: rows[:, 1 + i].copy() for i, name in enumerate(self._names)})
        return out


_restore_template_scope()
