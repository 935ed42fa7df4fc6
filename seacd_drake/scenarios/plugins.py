"""Scenario kinds of installed plugins: entry points of group ``seacd_drake.scenarios``.

Each entry point names a scenario dataclass (as the built-in modules define
them, with a ``kind`` class attribute equal to the entry point's name); it is
registered as the built-ins are (:func:`~seacd_drake.scenarios.config.register`).
A plugin diagram reuses a built-in builder by naming it in a ``diagram_kind``
class attribute (e.g. ``"ideal"`` for prescribed motor motion). A plugin
that cannot be loaded does not stop the others: looking its kind up raises
the one-line reason (:data:`~seacd_drake.scenarios.config.FAILED_PLUGINS`).
"""

from seacd_drake.entry_points import first_line, plugin_entry_points
from seacd_drake.scenarios.config import FAILED_PLUGINS, SCENARIOS, register

ENTRY_POINT_GROUP = "seacd_drake.scenarios"


def load_scenario_plugins() -> list[str]:
    """Register every installed plugin scenario; the kinds registered."""
    added = []
    for ep in plugin_entry_points(ENTRY_POINT_GROUP):
        if ep.name in SCENARIOS:
            continue  # a built-in (or an earlier plugin) keeps its name
        where = f"scenario = {ep.name!r} (entry point {ep.value})"
        try:
            cls = ep.load()
        except Exception as err:  # noqa: BLE001 (any failure of third-party code)
            FAILED_PLUGINS[ep.name] = (
                f"{where} cannot be loaded: {type(err).__name__}: {first_line(err)}"
            )
            continue
        if not isinstance(cls, type) or getattr(cls, "kind", None) != ep.name:
            FAILED_PLUGINS[ep.name] = f"{where} is not a scenario class whose kind is {ep.name!r}"
            continue
        register(cls)
        added.append(ep.name)
    return added
