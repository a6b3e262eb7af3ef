"""``erosion.run`` and ``erosion.sweep`` are both command-line modules
(``python -m erosion.run``) and functions of the Python API (docs/api.md):
each module makes itself callable with :func:`callable_module`."""

from __future__ import annotations


def callable_module(module_name: str, target):
    """Make the module ``module_name`` callable as ``target``: ``erosion.run(...)``
    calls ``erosion.run.run(...)``."""
    import sys
    import types

    class _CallableModule(types.ModuleType):
        def __call__(self, *args, **kwargs):
            return target(*args, **kwargs)

    sys.modules[module_name].__class__ = _CallableModule
