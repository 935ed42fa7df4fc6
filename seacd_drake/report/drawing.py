"""A Drake Diagram drawn as Graphviz DOT, rendered to SVG/PNG when ``dot`` exists.

Kept apart from the CLI so the benchmark (which draws every Diagram it
runs) and the ``diagram`` command share it.
"""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Sequence
from pathlib import Path


def graphviz_available() -> bool:
    """True when Graphviz's ``dot`` is on PATH (needed for SVG and PNG)."""
    return shutil.which("dot") is not None


def render_dot(
    dot_text: str, out: str | Path, formats: Sequence[str] = ("svg", "png")
) -> list[Path]:
    """Write ``out`` with suffix ``.dot``; also each of ``formats`` when the
    Graphviz ``dot`` binary is on PATH. Returns the files written."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    dot_path = out.with_suffix(".dot")
    dot_path.write_text(dot_text)
    written = [dot_path]
    if graphviz_available():
        for fmt in formats:
            target = out.with_suffix(f".{fmt}")
            subprocess.run(["dot", f"-T{fmt}", str(dot_path), "-o", str(target)], check=True)
            written.append(target)
    return written


def write_diagram(built, out: str | Path, depth: int = 2) -> list[Path]:
    """DOT of a built diagram always; also ``out`` itself when its suffix is
    ``.svg`` or ``.png`` and ``dot`` exists. Returns the files written."""
    out = Path(out)
    fmt = out.suffix.lower().lstrip(".")
    formats = (fmt,) if fmt in ("svg", "png") else ()
    return render_dot(built.diagram.GetGraphvizString(max_depth=depth), out, formats)
