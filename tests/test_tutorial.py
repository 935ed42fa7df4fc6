"""examples/tutorial.ipynb runs top to bottom (nbclient) and writes what it says."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOK = Path(__file__).resolve().parent.parent / "examples" / "tutorial.ipynb"


def _text(nb) -> str:
    parts = []
    for cell in nb.cells:
        for output in cell.get("outputs", []):
            parts.append(output.get("text", ""))
            parts.append(output.get("data", {}).get("text/markdown", ""))
    return "\n".join(parts)


def test_tutorial_notebook_runs_and_writes_its_figures_and_page(tmp_path):
    shutil.copy(NOTEBOOK, tmp_path / "tutorial.ipynb")
    nb = nbformat.read(tmp_path / "tutorial.ipynb", as_version=4)
    nbclient.NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute()
    text = _text(nb)
    # the linearization cell printed the closed-form comparison for each level
    assert re.search(r"wn = [\d.]+ rad/s \(closed form [\d.]+\)", text)
    # both tables: the strategies and the labelled columns
    assert "| passive |" in text and "| bang-bang |" in text and "| mpc |" in text
    assert "overshoot (deg)" in text
    out = tmp_path / "tutorial_out"
    for name in ("response.png", "bode.png", "mpc_vs_bang_bang.png"):
        assert (out / name).stat().st_size > 10_000, name
    page = (out / "mpc.html").read_text()
    assert 'id="seacd-replay"' in page and "ideal / mpc" in page
