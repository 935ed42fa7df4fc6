"""One shared "did nothing" event status for per-step callbacks.

Drake copies the status a Python callback returns (pybind casts it to a
C++ ``EventStatus`` by value), so a callback that runs every step, and
usually does nothing, can return this one object instead of building a new
``EventStatus.DidNothing()`` each time (~0.4 µs a call, several calls a
step). Never mutate it (no ``KeepMoreSevere`` on it).
"""

from __future__ import annotations

from pydrake.systems.framework import EventStatus

#: returned by per-step events and simulator monitors that changed nothing
DID_NOTHING = EventStatus.DidNothing()
