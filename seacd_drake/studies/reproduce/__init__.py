"""The thesis' studies, reproduced from fresh runs: one module per study.

:data:`STUDIES` maps a study's name to its function ``(out, overrides) ->
Markdown table``; each module is imported when its study runs.
"""

from __future__ import annotations

from collections.abc import Callable
from importlib import import_module
from pathlib import Path

Study = Callable[[Path, list[str]], str]


def _deferred(module: str, name: str) -> Study:
    def study(out: Path, overrides: list[str]) -> str:
        return getattr(import_module(f"seacd_drake.studies.reproduce.{module}"), name)(
            out, overrides
        )

    study.__name__ = study.__qualname__ = name
    return study


#: study name -> its function
STUDIES: dict[str, Study] = {
    "ideal": _deferred("ideal", "reproduce_ideal"),
    "mr": _deferred("mr", "reproduce_mr"),
    "impact": _deferred("impact", "reproduce_impact"),
    "testbed": _deferred("testbed", "reproduce_testbed"),
    "future-testbed": _deferred("future_testbed", "reproduce_future_testbed"),
}

__all__ = ["STUDIES", "Study"]
