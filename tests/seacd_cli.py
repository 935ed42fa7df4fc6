"""Run the installed ``seacd`` as a user does: a subprocess, output captured."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path


def seacd_command() -> list[str]:
    """``seacd`` next to this interpreter (the venv's), else ``python -m``."""
    exe = shutil.which("seacd", path=str(Path(sys.executable).parent))
    return [exe] if exe else [sys.executable, "-m", "seacd_drake.cli.main"]


def run_cli(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*seacd_command(), *args], capture_output=True, text=True, timeout=timeout
    )
