"""Every docstring example in the package runs and gives the output it shows (``doctest``).

The examples are part of the documentation (``help()``, the API pages), so a wrong one is a
documentation bug that this catches. Each module of ``jaxrotor`` is imported and its examples are
run with ``doctest.testmod``; the outputs are compared as text, so examples print rounded values
or shapes, never raw floats that depend on the CPU's rounding.
"""

import doctest
import importlib
import pkgutil

import pytest

import jaxrotor

MODULES = sorted(
    m.name
    for m in pkgutil.walk_packages(jaxrotor.__path__, prefix="jaxrotor.")
    if not m.name.endswith("__main__")
)


def test_every_module_is_found():
    # the walk covers the layered packages (a module missed here would skip its examples)
    for name in ("jaxrotor.assembly", "jaxrotor.model.system", "jaxrotor.analysis.sweeps"):
        assert name in MODULES


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{name}: {result.failed} of {result.attempted} examples failed"
