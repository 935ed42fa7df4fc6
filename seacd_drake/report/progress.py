"""Progress of long batches (bench, sweep, reproduce, compare) on stderr.

Before a batch starts, :class:`ProgressBar` says how many runs it holds and,
when the caller gives one, about how long they take (:func:`estimate_s`
from :data:`TYPICAL_RUN_S`, or the caller's own measured times). Then, on
a terminal, one tqdm bar redrawn in place: runs done, elapsed, remaining
(from the runs so far), and the run now going or the last finished.
Elsewhere (CI logs, pipes) one short line per finished run with the same
figures, so logs stay readable.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterable
from typing import TextIO

from tqdm import tqdm

__all__ = [
    "TYPICAL_RUN_S",
    "TYPICAL_STUDY_S",
    "UNLISTED_RUN_S",
    "ProgressBar",
    "estimate_s",
    "format_duration",
    "typical_run_s",
]

#: wall time in seconds of one run at the scenario's defaults: ``seacd
#: bench`` on the project's 2-core machine, 2 workers, nothing else running
#: (its results.csv ``wall_s``: build, simulate, metrics; 22.5 s for all 24
#: pairs, 2026-12-18); a worker's first MPC compiles its kernels (the test
#: bed's ~7 s of its 10.2 s). ``optimal`` is ``seacd optimal --scenario
#: ideal`` at its defaults (four starts of the transcription: 169 s wall,
#: 261 MB peak)
TYPICAL_RUN_S: dict[str, dict[str, float]] = {
    "ideal": {
        "passive": 0.08,
        "locked": 0.05,
        "bang-bang": 0.03,
        "trajectory-aware": 0.03,
        "clipped-lqr": 0.74,
        "mpc": 4.2,
        "optimal": 170.0,
    },
    "impact": {
        "passive": 0.50,
        "locked": 0.41,
        "bang-bang": 0.45,
        "trajectory-aware": 0.49,
        "clipped-lqr": 0.97,
        "mpc": 2.2,
    },
    "mr": {
        "passive": 0.09,
        "locked": 0.09,
        "bang-bang": 0.09,
        "trajectory-aware": 0.10,
        "clipped-lqr": 2.1,
        "mpc": 0.61,
    },
    "testbed": {
        "passive": 1.1,
        "locked": 1.1,
        "bang-bang": 2.0,
        "trajectory-aware": 1.5,
        "clipped-lqr": 0.01,
        "mpc": 10.2,
    },
}
#: wall time in seconds of a whole ``seacd reproduce STUDY`` at its defaults
#: (runs, figures, tables), measured like :data:`TYPICAL_RUN_S` with
#: /usr/bin/time: the figures take most of ideal's and mr's
TYPICAL_STUDY_S: dict[str, float] = {"ideal": 21.0, "mr": 20.0, "testbed": 144.0, "impact": 148.0}
#: a strategy missing from the table (registered later) counts as this
UNLISTED_RUN_S = 10.0


def _default_duration(scenario: str) -> float | None:
    from seacd_drake.scenarios import SCENARIOS

    cls = SCENARIOS.get(scenario)
    return None if cls is None else float(cls().simulation.duration)


def typical_run_s(scenario: str, strategy: str, duration: float | None = None) -> float:
    """Typical wall time of one run of ``strategy`` on ``scenario``; a
    ``duration`` longer than the default's scales it up (a shorter one is
    not scaled down: the work after the move, e.g. the MPC's, stays)."""
    seconds = TYPICAL_RUN_S.get(scenario, {}).get(strategy, UNLISTED_RUN_S)
    default = _default_duration(scenario) if duration is not None else None
    if default:
        seconds *= max(1.0, duration / default)
    return seconds


def estimate_s(run_times: Iterable[float], workers: int = 1) -> float:
    """Wall time of runs taking ``run_times`` each on ``workers`` processes:
    their total shared out, but never less than the longest."""
    times = list(run_times)
    if not times:
        return 0.0
    return max(sum(times) / max(1, min(workers, len(times))), max(times))


def format_duration(seconds: float) -> str:
    """``45 s``, ``3 min``, ``1 h 20 min``: an estimate's precision."""
    if seconds < 90:
        return f"{max(1, round(seconds))} s"
    minutes = round(seconds / 60)
    return f"{minutes} min" if minutes < 90 else f"{minutes // 60} h {minutes % 60:02d} min"


class NullStream:
    """A stream that drops what is written: a bar that must stay silent."""

    def write(self, text: str) -> None:
        pass

    def flush(self) -> None:
        pass


class ProgressBar:
    """``bench 7/20 [00:12<00:25]  ideal / mpc`` for ``total`` runs.

    ``expected_s``, if given, is the caller's estimate of the whole batch,
    said on the first line with the number of runs (``bench: 20 runs,
    about 40 s on 2 workers``); ``workers`` is only said there.
    """

    def __init__(
        self,
        total: int,
        title: str = "",
        stream: TextIO | None = None,
        width: int = 24,
        *,
        expected_s: float | None = None,
        workers: int | None = None,
    ) -> None:
        self.total = max(int(total), 0)
        self.done = 0
        self.title = title
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self._start = time.perf_counter()
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.stream.write(self.plan_line(expected_s, workers) + "\n")
        self.stream.flush()
        self._bar = None
        if self._tty:
            self._bar = tqdm(
                total=self.total,
                desc=title,
                file=self.stream,
                ncols=100,
                bar_format="{desc} {bar:" + str(width) + "} {n_fmt}/{total_fmt} "
                "[{elapsed}<{remaining}]{postfix}",
                dynamic_ncols=False,
                leave=True,
            )

    def plan_line(self, expected_s: float | None, workers: int | None) -> str:
        """What is about to run: the number of runs and, if known, how long."""
        head = f"{self.title}: " if self.title else ""
        text = f"{head}{self.total} run{'s' if self.total != 1 else ''}"
        if expected_s is not None and self.total:
            text += f", about {format_duration(expected_s)}"
            if workers:
                text += f" on {workers} worker{'s' if workers != 1 else ''}"
        return text

    def remaining_s(self) -> float | None:
        """The time left at the pace of the runs done so far (None before one)."""
        if not self.done:
            return None
        return (time.perf_counter() - self._start) / self.done * (self.total - self.done)

    def _line(self, text: str) -> str:
        elapsed = tqdm.format_interval(time.perf_counter() - self._start)
        left = self.remaining_s()
        rest = f"<{tqdm.format_interval(left)}" if left is not None else ""
        head = f"{self.title} " if self.title else ""
        return (
            f"{head}{self.done:>{len(str(self.total))}}/{self.total} [{elapsed}{rest}]  {text}"
        ).rstrip()

    def now(self, text: str) -> None:
        """Name the run now going (on a terminal; logs get the finished ones)."""
        if self._bar is not None:
            self._bar.set_postfix_str(f"now: {text}"[:60])

    def advance(self, text: str = "") -> None:
        """One more run finished; ``text`` names it."""
        self.done += 1
        if self._bar is not None:
            self._bar.set_postfix_str(text[:60], refresh=False)
            self._bar.update(1)
        else:
            self.stream.write(self._line(text) + "\n")
            self.stream.flush()

    def note(self, text: str) -> None:
        """A line of its own (a skipped run, a warning), above the bar."""
        if self._bar is not None:
            self._bar.write(text, file=self.stream)
        else:
            self.stream.write(text + "\n")
            self.stream.flush()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None
