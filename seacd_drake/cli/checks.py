"""Checks of command-line options, shared by every ``seacd`` command.

Numbers are checked as argparse types (:func:`number`, :func:`integer`), so
a bad value is refused while the command line is parsed, in one line that
names the option, the value and the accepted range. Output paths are
checked by :func:`output_file` and :func:`output_dir` before the first run,
so a long job never fails at its end because it cannot write: the path must
exist or be creatable, be writable (probed by creating a scratch file, since
permission bits say nothing under ``/proc`` or for root), be of the right
kind (a file, or a folder) and, for files, end in a known extension.
Every refusal is a :class:`~seacd_drake.cli.common.UsageError` (exit 2).
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

from seacd_drake.studies.workers import max_workers

__all__ = [
    "PathError",
    "describe_bounds",
    "integer",
    "number",
    "output_dir",
    "output_file",
    "probe_writable_dir",
    "time_window",
    "workers",
    "check_sweep_args",
    "FIGURE_SUFFIXES",
    "TABLE_SUFFIXES",
    "MAX_WORKERS",
]

#: the longest file name component most file systems take, in bytes
NAME_MAX = 255


class PathError(ValueError):
    """An output path that cannot be written (one line: option and path)."""


def describe_bounds(
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    unit: str = "",
) -> str:
    """``1 to 1000``, ``> 0 s``, ``>= 1``: the accepted range in words."""
    if ge is not None and le is not None:
        text = f"{ge:g} to {le:g}"
    else:
        parts = [
            f"{op} {v:g}"
            for op, v in ((">", gt), (">=", ge), ("<", lt), ("<=", le))
            if v is not None
        ]
        if gt is not None and le is not None:
            parts = [f"> {gt:g} and <= {le:g}"]
        text = " and ".join(parts) if parts else "any finite number"
    return f"{text} {unit}".strip()


def _in_bounds(value: float, gt, ge, lt, le) -> bool:
    return (
        (gt is None or value > gt)
        and (ge is None or value >= ge)
        and (lt is None or value < lt)
        and (le is None or value <= le)
    )


def number(
    *,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    unit: str = "",
) -> Callable[[str], float]:
    """An argparse ``type``: a finite float in the given range."""
    accepted = describe_bounds(gt, ge, lt, le, unit)

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text[:40]!r} is not accepted: a number, {accepted}"
            ) from None
        if not math.isfinite(value) or not _in_bounds(value, gt, ge, lt, le):
            raise argparse.ArgumentTypeError(f"{text[:40]} is out of range: accepted {accepted}")
        return value

    parse.__name__ = "number"
    return parse


def integer(*, ge: int | None = None, le: int | None = None) -> Callable[[str], int]:
    """An argparse ``type``: an integer in ``[ge, le]``."""
    accepted = describe_bounds(ge=ge, le=le)

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text[:40]!r} is not accepted: an integer, {accepted}"
            ) from None
        if not _in_bounds(value, None, ge, None, le):
            raise argparse.ArgumentTypeError(f"{text[:40]} is out of range: accepted {accepted}")
        return value

    parse.__name__ = "integer"
    return parse


def time_window(
    t_start: float | None, t_end: float | None, duration: float
) -> tuple[float | None, str | None]:
    """``--t-start`` inside the run, ``--t-end`` clipped to it, start before end.

    Returns the end to use (``t_end``, or the run's duration when ``t_end``
    is past it) and the one-line note that says it was clipped (else None).
    """
    if t_start is not None and not t_start < duration:
        raise ValueError(
            f"--t-start = {t_start:g} is out of range: accepted 0 to "
            f"{duration:g} s (the run's duration), before --t-end"
        )
    note = None
    if t_end is not None and t_end > duration:
        note = (
            f"--t-end = {t_end:g} s is past the run's end: the window is clipped to {duration:g} s"
        )
        t_end = duration
    if t_start is not None and t_end is not None and not t_end > t_start:
        raise ValueError(
            f"--t-end = {t_end:g} is out of range: accepted > --t-start ({t_start:g} s)"
        )
    return t_end, note


def _fail(option: str, path: Path, why: str) -> PathError:
    return PathError(f"{option} {str(path)[:200]!r} {why}")


def _check_names(option: str, path: Path) -> None:
    for part in path.parts:
        if len(part.encode(errors="surrogateescape")) > NAME_MAX:
            raise _fail(option, path, f"has a name longer than {NAME_MAX} bytes")


def probe_writable_dir(folder: Path) -> bool:
    """True if a file can be created in the existing folder ``folder``."""
    try:
        fd, name = tempfile.mkstemp(prefix=".seacd-probe-", dir=folder)
    except OSError:
        return False
    os.close(fd)
    os.unlink(name)
    return True


def _existing_ancestor(option: str, path: Path) -> Path:
    """The nearest existing ancestor of ``path``, which must be a writable folder."""
    ancestor = path.parent
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise _fail(option, path, f"cannot be created: {str(ancestor)!r} is not a folder")
    if not probe_writable_dir(ancestor):
        raise _fail(option, path, f"cannot be created: {str(ancestor)!r} is not writable")
    return ancestor


def output_file(option: str, path: str | os.PathLike, suffixes: Sequence[str]) -> Path:
    """``path`` as a file this command can write, or :class:`PathError`.

    ``suffixes`` are the accepted extensions (``.png``, ...), compared
    without regard to case.
    """
    path = Path(os.path.expanduser(os.fspath(path)))
    if path.suffix.lower() not in suffixes:
        raise _fail(option, path, f"is not accepted: a file name ending in {_words(suffixes)}")
    _check_names(option, path)
    if path.is_dir():
        raise _fail(option, path, "is a folder: expected a file")
    if path.exists():
        if not path.is_file():
            raise _fail(option, path, "is not a regular file")
        try:
            with open(path, "ab"):
                pass
        except OSError as err:
            raise _fail(option, path, f"is not writable ({err.strerror})") from None
        return path
    _existing_ancestor(option, path)
    return path


def output_dir(option: str, path: str | os.PathLike) -> Path:
    """``path`` as a folder this command can create or write into, or
    :class:`PathError`."""
    path = Path(os.path.expanduser(os.fspath(path)))
    _check_names(option, path)
    if path.exists():
        if not path.is_dir():
            raise _fail(option, path, "is not a folder")
        if not probe_writable_dir(path):
            raise _fail(option, path, "is not writable")
        return path
    _existing_ancestor(option, path)
    return path


#: extensions of the files each kind of output takes
FIGURE_SUFFIXES = (".png", ".pdf", ".svg")
TABLE_SUFFIXES = (".csv", ".parquet")
#: the most worker processes a command accepts (far above any core count here)
MAX_WORKERS = max_workers()


def workers(option: str, value: int | None) -> None:
    """``--workers`` is an integer from 1 to :data:`MAX_WORKERS` (or unset)."""
    if value is not None and not 1 <= value <= MAX_WORKERS:
        raise ValueError(
            f"{option} = {value} is out of range: accepted 1 to {MAX_WORKERS} (4 per core)"
        )


def check_sweep_args(args: argparse.Namespace) -> None:
    """``seacd sweep``'s options, before the spec is read: ``--workers``,
    ``--out`` (.csv or .parquet) and ``--plot`` (a figure)."""
    workers("--workers", args.workers)
    if args.out is not None:
        output_file("--out", args.out, TABLE_SUFFIXES)
    else:
        output_file(
            "--out", Path("results") / "sweeps" / f"{Path(args.spec).stem}.csv", TABLE_SUFFIXES
        )
    if args.plot is not None:
        output_file("--plot", args.plot, FIGURE_SUFFIXES)


def _words(items: Sequence[str]) -> str:
    """``a``, ``a or b``, ``a, b or c``."""
    items = list(items)
    return items[0] if len(items) == 1 else f"{', '.join(items[:-1])} or {items[-1]}"
