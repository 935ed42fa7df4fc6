"""Behaviour guard: ``seacd run --json`` of every scenario x strategy pair at
defaults equals the committed golden file (``tests/golden/run_defaults.json``),
floats to 9 significant digits, counts and statuses exactly."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "golden"))
from make_golden import GOLDEN, SIGNIFICANT, run_all  # noqa: E402


@pytest.fixture(scope="module")
def current() -> dict[str, dict]:
    return run_all()


def _same(expected, actual) -> bool:
    if isinstance(expected, float) and isinstance(actual, float):
        # both rounded to SIGNIFICANT digits: allow one unit in the last digit
        # (a value on a rounding edge), nothing more
        return math.isclose(expected, actual, rel_tol=10.0 ** (1 - SIGNIFICANT), abs_tol=1e-300)
    return expected == actual


def test_every_pair_matches_the_golden_file(current):
    golden = json.loads(GOLDEN.read_text())
    assert sorted(current) == sorted(golden)
    diffs = []
    for pair, expected in golden.items():
        actual = current[pair]
        for key in sorted(expected.keys() | actual.keys()):
            if not _same(expected.get(key, "<absent>"), actual.get(key, "<absent>")):
                diffs.append(
                    f"{pair}: {key} {expected.get(key, '<absent>')!r} -> "
                    f"{actual.get(key, '<absent>')!r}"
                )
    assert not diffs, "\n".join(diffs)
