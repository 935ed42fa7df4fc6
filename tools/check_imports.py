"""Check the package's import rules: the import-linter contracts of
``pyproject.toml`` (layers, no cycles, no argparse below the CLI), no
private name imported from another module, and no ``print()`` below the CLI.

    python tools/check_imports.py

``controllers/`` and ``diagrams/`` install as ``seacd_drake.controllers`` and
``seacd_drake.diagrams`` (``[tool.setuptools.package-dir]``); in the checkout
``seacd_drake/controllers`` and ``seacd_drake/diagrams`` are symbolic links to
them, so ``lint-imports`` (and ``python -c "import seacd_drake..."``) sees the
package as it is installed. Exit status 0 when every rule holds, 1 otherwise.
"""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "seacd_drake"


def package_files() -> list[Path]:
    """Every module of the package once, through the two links."""
    seen: dict[Path, Path] = {}
    for folder, _, names in os.walk(PACKAGE, followlinks=True):
        for name in names:
            if name.endswith(".py"):
                path = Path(folder) / name
                seen.setdefault(path.resolve(), path)
    return sorted(seen.values())


def _tree(path: Path) -> ast.AST:
    return ast.parse(path.read_text(), str(path))


def private_imports() -> list[str]:
    """``file:line: from M import _name`` for every private name imported
    from another module of the package."""
    found = []
    for path in package_files():
        for node in ast.walk(_tree(path)):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("seacd_drake"):
                found += [
                    f"{path.relative_to(ROOT)}:{node.lineno}: from {node.module} import {a.name}"
                    for a in node.names
                    if a.name.startswith("_") and not a.name.startswith("__")
                ]
    return found


def prints_below_cli() -> list[str]:
    """``file:line`` of every ``print()`` call outside ``seacd_drake/cli/``:
    studies and reports return data, log, or drive a progress bar."""
    found = []
    for path in package_files():
        if PACKAGE / "cli" in path.parents:
            continue
        for node in ast.walk(_tree(path)):
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "print":
                found.append(f"{path.relative_to(ROOT)}:{node.lineno}: print()")
    return found


def lint_imports() -> subprocess.CompletedProcess:
    """``lint-imports`` on this checkout, with its contracts."""
    exe = shutil.which("lint-imports", path=str(Path(sys.executable).parent)) or shutil.which(
        "lint-imports"
    )
    if exe is None:
        raise SystemExit(
            "lint-imports not found: pip install import-linter (it is in the test extra)"
        )
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [exe, "--no-cache", str(ROOT / "pyproject.toml")],
        cwd=ROOT,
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
