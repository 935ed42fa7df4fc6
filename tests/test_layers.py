"""The package's import rules hold: the import-linter contracts of
pyproject.toml (layers, no cycles) and no private name imported from
another module (``tools/check_imports.py``)."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
import check_imports  # noqa: E402


def test_import_linter_contracts_are_kept():
    proc = check_imports.lint_imports()
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert "0 broken" in proc.stdout


def test_no_private_name_is_imported_from_another_module():
    assert check_imports.private_imports() == []


def test_nothing_below_the_cli_prints():
    assert check_imports.prints_below_cli() == []
