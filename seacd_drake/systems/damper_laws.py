"""The damper-law registry: the built-in laws and those of installed plugins.

A damper law is a :class:`~seacd_drake.systems.dampers.DamperLaw` subclass
(or any callable returning a ``DamperLaw``), known by a name in
:data:`DAMPER_LAWS`. A scenario's damper config builds its law; a scenario
that lets the user pick the law by name looks it up here with
:func:`damper_law_class`. Plugins add laws through entry points of group
``seacd_drake.damper_laws`` (the name is the law's; the object is imported
when first looked up; a name taken by a built-in stays the built-in's).
"""

from __future__ import annotations

from collections.abc import Callable
from importlib.metadata import EntryPoint

from seacd_drake.entry_points import first_line, plugin_entry_points
from seacd_drake.systems.dampers import (
    BoucWenMrDamper,
    CaliperDamper,
    DamperLaw,
    MrDamper,
    ViscousDamper,
)

ENTRY_POINT_GROUP = "seacd_drake.damper_laws"

#: the laws of this package, by name
BUILTIN_DAMPER_LAWS: dict[str, Callable[..., DamperLaw]] = {
    "viscous": ViscousDamper,
    "mr-bingham": MrDamper,
    "mr-bouc-wen": BoucWenMrDamper,
    "caliper": CaliperDamper,
}

#: every known law: an entry point stays an EntryPoint until first looked up
DAMPER_LAWS: dict[str, Callable[..., DamperLaw] | EntryPoint] = dict(BUILTIN_DAMPER_LAWS)
for _ep in plugin_entry_points(ENTRY_POINT_GROUP):
    DAMPER_LAWS.setdefault(_ep.name, _ep)


def damper_law_class(name: str) -> Callable[..., DamperLaw]:
    """The law called ``name`` (its class or factory); ValueError names the
    known ones, or the plugin that cannot be loaded."""
    try:
        law = DAMPER_LAWS[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"damper law = {name!r} is unknown: accepted {', '.join(DAMPER_LAWS)}"
        ) from None
    if isinstance(law, EntryPoint):
        try:
            loaded = law.load()
        except Exception as err:  # noqa: BLE001 (any failure of third-party code)
            raise ValueError(
                f"damper law = {name!r} (entry point {law.value}) cannot be "
                f"loaded: {type(err).__name__}: {first_line(err)}"
            ) from None
        if not callable(loaded):
            raise ValueError(
                f"damper law = {name!r} (entry point {law.value}) is not a "
                f"DamperLaw class or factory"
            )
        DAMPER_LAWS[name] = law = loaded
    return law


def make_damper_law(name: str, **params: float) -> DamperLaw:
    """An instance of the law ``name`` with ``params``; ValueError if it is
    not a :class:`DamperLaw`."""
    law = damper_law_class(name)(**params)
    if not isinstance(law, DamperLaw):
        raise ValueError(f"damper law = {name!r} made a {type(law).__name__}, not a DamperLaw")
    return law
