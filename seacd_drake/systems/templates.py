"""Scalar-type templates of the project's systems, defined quickly.

``TemplateSystem.define`` finds the defining module through ``inspect.stack()``,
which walks every frame and loaded module (~0.3 s per module on the ``seacd run``
import path); :func:`fast_template_scope` makes it read the caller's globals.
"""

from __future__ import annotations

import sys


def fast_template_scope():
    """Make pydrake's templates find their module from the frame's globals.

    pydrake finds the module that defines a template with ``inspect.stack()``,
    which walks every frame and every loaded module: ~0.3 s of importing this
    module on the ``seacd run`` path. Returns the function that restores it.
    """
    import pydrake.common.cpp_template as cpp_template

    original = cpp_template._get_module_from_stack

    def from_frame(frame=2):
        return sys.modules[sys._getframe(frame).f_globals["__name__"]]

    cpp_template._get_module_from_stack = from_frame

    def restore():
        cpp_template._get_module_from_stack = original

    return restore
