"""The installed plugins: entry points of the ``seacd_drake.*`` groups.

Third-party strategies, damper laws and scenarios register through Python
entry points (``[project.entry-points."seacd_drake.strategies"]`` and so on
in their ``pyproject.toml``). The installed metadata is scanned once per
process (8 ms, median of 5 fresh processes, against 0.63 s to import the
simulation layer); each registry takes its group from here. This module
imports nothing of the package, so every layer may use it.
"""

from __future__ import annotations

from functools import lru_cache
from importlib.metadata import EntryPoint, entry_points

#: the groups a plugin distribution may register in
GROUPS = ("seacd_drake.strategies", "seacd_drake.damper_laws", "seacd_drake.scenarios")


@lru_cache(maxsize=1)
def _scan() -> dict[str, tuple[EntryPoint, ...]]:
    found = entry_points()
    return {group: tuple(found.select(group=group)) for group in GROUPS}


def plugin_entry_points(group: str) -> list[EntryPoint]:
    """The installed entry points of ``group``, the first of each name only."""
    if group not in GROUPS:
        raise ValueError(f"entry-point group = {group!r} is unknown: accepted {', '.join(GROUPS)}")
    seen: dict[str, EntryPoint] = {}
    for ep in _scan()[group]:
        seen.setdefault(ep.name, ep)
    return list(seen.values())


def first_line(err: BaseException) -> str:
    """The first line of an exception's message (its type name if empty)."""
    text = str(err).strip()
    return text.splitlines()[0] if text else type(err).__name__
