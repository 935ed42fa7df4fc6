"""Check the package's import rules: the import-linter contracts of
``pyproject.toml`` (layers, no cycles, no argparse below the CLI), no
private name imported from another module, and no ``print()`` below the CLI.

    python tools/check_imports.py

``controllers/`` and ``diagrams/`` install as ``seacd_drake.controllers`` and
``seacd_drake.diagrams`` (``[tool.setuptools.package-dir]``), which import-linter
cannot follow in a source checkout: the check stages the package as installed,
with symbolic links, in a temporary folder, and runs ``lint-imports`` there.
Exit status 0 when every rule holds, 1 otherwise.
"""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: installed package -> source folder (pyproject's package-dir)
SOURCES = {
    "": ROOT / "seacd_drake",
    "controllers": ROOT / "controllers",
    "diagrams": ROOT / "diagrams",
}


def private_imports() -> list[str]:
    """``file:line: from M import _name`` for every private name imported
    from another module of the package."""
    found = []
    for folder in SOURCES.values():
        for path in sorted(folder.rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text(), str(path))):
                if isinstance(node, ast.ImportFrom) and (node.module or "").startswith(
                    "seacd_drake"
                ):
                    found += [
                        f"{path.relative_to(ROOT)}:{node.lineno}: from {node.module} "
                        f"import {a.name}"
                        for a in node.names
                        if a.name.startswith("_") and not a.name.startswith("__")
                    ]
    return found


def prints_below_cli() -> list[str]:
    """``file:line`` of every ``print()`` call outside ``seacd_drake/cli/``:
    studies and reports return data, log, or drive a progress bar."""
    found = []
    for folder in SOURCES.values():
        for path in sorted(folder.rglob("*.py")):
            if (SOURCES[""] / "cli") in path.parents:
                continue
            for node in ast.walk(ast.parse(path.read_text(), str(path))):
                if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "print":
                    found.append(f"{path.relative_to(ROOT)}:{node.lineno}: print()")
    return found


def stage(into: Path) -> Path:
    """The package as installed, of symbolic links, under ``into``."""
    pkg = into / "seacd_drake"
    pkg.mkdir()
    for entry in SOURCES[""].iterdir():
        if entry.name != "__pycache__":
            os.symlink(entry, pkg / entry.name)
    for name in ("controllers", "diagrams"):
        os.symlink(SOURCES[name], pkg / name)
    return into


def lint_imports() -> subprocess.CompletedProcess:
    """``lint-imports`` on the staged package, with this checkout's contracts."""
    exe = shutil.which("lint-imports", path=str(Path(sys.executable).parent)) or shutil.which(
        "lint-imports"
    )
    if exe is None:
        raise SystemExit(
            "lint-imports not found: pip install import-linter (it is in the test extra)"
        )
    with tempfile.TemporaryDirectory() as tmp:
        staged = stage(Path(tmp))
        env = {**os.environ, "PYTHONPATH": str(staged)}
        return subprocess.run(
            [exe, "--no-cache", str(ROOT / "pyproject.toml")],
            cwd=staged,
            env=env,
            capture_output=True,
            text=True,
        )


def main() -> int:
    proc = lint_imports()
    ok = proc.returncode == 0
    print(proc.stdout.split("Contracts\n---------\n")[-1].strip())
    private = private_imports()
    for line in private:
        print(line)
    print(f"private names imported across modules: {len(private)}")
    prints = prints_below_cli()
    for line in prints:
        print(line)
    print(f"print() calls below the cli layer: {len(prints)}")
    return 0 if ok and not private and not prints else 1


if __name__ == "__main__":
    sys.exit(main())
