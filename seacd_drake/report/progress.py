"""A text progress bar on stderr for long batches (bench, sweep).

On a terminal it redraws one line; elsewhere (CI logs, pipes) it prints one
short line per finished item, so logs stay readable.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO


class ProgressBar:
    """``[#####-----]  7/20  0:12  ideal / mpc`` for ``total`` items."""

    def __init__(self, total: int, title: str = "", stream: TextIO | None = None,
                 width: int = 24) -> None:
        self.total = max(int(total), 0)
        self.done = 0
        self.title = title
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self._start = time.perf_counter()
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        if self._tty:
            self._draw("")

    def _line(self, text: str) -> str:
        frac = self.done / self.total if self.total else 1.0
        filled = int(round(frac * self.width))
        bar = "#" * filled + "-" * (self.width - filled)
        elapsed = int(time.perf_counter() - self._start)
        head = f"{self.title} " if self.title else ""
        return (f"{head}[{bar}] {self.done:>{len(str(self.total))}}/{self.total} "
                f"{elapsed // 60}:{elapsed % 60:02d}  {text}")

    def _draw(self, text: str) -> None:
        self.stream.write("\r\x1b[2K" + self._line(text)[:200])
        self.stream.flush()

    def advance(self, text: str = "") -> None:
        """One more item finished; ``text`` names it."""
        self.done += 1
        if self._tty:
            self._draw(text)
        else:
            self.stream.write(self._line(text) + "\n")
            self.stream.flush()

    def close(self) -> None:
        if self._tty:
            self.stream.write("\n")
            self.stream.flush()
