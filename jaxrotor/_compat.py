"""Old module paths, kept importable with a ``DeprecationWarning`` that names the new one.

jaxrotor's modules moved into the layered packages (``model``, ``elements``, ``solve``,
``analysis``, ``design``, ``io``; see docs/architecture.md). ``import jaxrotor.harmonic`` and
``from jaxrotor.harmonic import Response`` still work: the old name is a read-only view of the new
module, created on first import. Names exported from ``jaxrotor`` itself did not move.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import types
import warnings

#: Old module -> new module.
MOVED: dict[str, str] = {}


class _View(types.ModuleType):
    """A module object that forwards attribute reads to the module that replaced it."""

    def __init__(self, name: str, target: str):
        super().__init__(name, f"Deprecated alias of {target}.")
        self.__dict__["_target"] = target

    def _module(self) -> types.ModuleType:
        return importlib.import_module(self.__dict__["_target"])

    def __getattr__(self, attr: str):
        return getattr(self._module(), attr)

    def __dir__(self) -> list[str]:
        return dir(self._module())

    def __call__(self, *args, **kwargs):
        # ``jaxrotor.modal`` is both an old module path and a public function: importing the
        # old path rebinds the package attribute to this view, so the view calls the function
        # of the same name, and ``jaxrotor.modal(system, speed)`` keeps working.
        name = self.__name__.rsplit(".", 1)[1]
        return getattr(self._module(), name)(*args, **kwargs)


class _Finder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    def find_spec(self, fullname, path, target=None):
        if fullname in MOVED:
            return importlib.machinery.ModuleSpec(fullname, self)
        return None

    def create_module(self, spec):
        new = MOVED[spec.name]
        warnings.warn(
            f"{spec.name} has moved to {new}; import it from there (the old path will be "
            f"removed in a later release).",
            DeprecationWarning,
            stacklevel=2,
        )
        importlib.import_module(new)
        return _View(spec.name, new)

    def exec_module(self, module) -> None:
        return None


def install(moved: dict[str, str]) -> None:
    """Register the old module paths (idempotent)."""
    MOVED.update(moved)
    if not any(isinstance(f, _Finder) for f in sys.meta_path):
        sys.meta_path.insert(0, _Finder())  # before any path or editable-install finder
