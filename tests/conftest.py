"""Test configuration, applied before anything imports jaxrotor or SciPy.

* float64 in JAX (``jax_enable_x64``), set here before any test module is imported: the tests'
  own arrays and references are float64 whatever a module imports first (jaxrotor sets it too
  on import; the tests do not rely on that side effect).
* Single-threaded BLAS (see jaxrotor/__init__) and a non-interactive matplotlib backend.
* A fresh, empty persistent XLA compilation cache for each test run (``jaxrotor._cache``), so
  that a run measures cold compiles and never depends on what an earlier run left behind; the
  pytest-xdist workers and the notebooks (run in child kernels) share it, so each reuses what
  the others compiled. Set
  ``JAXROTOR_TEST_CACHE=user`` to run against your own per-user cache instead (faster reruns).
* XLA's classic CPU code generator and LLVM's optimisation level 0 (``jaxrotor._xla``;
  ``JAXROTOR_XLA_FAST_COMPILE=suite``, also for the workers, notebook kernels and CLI
  subprocesses): the suite is compile-bound, and these compile with about 0.3x the CPU of XLA's
  defaults. The programs that run long at level 0 (the Reynolds solves) are marked hot and
  compiled at level 1 (``jaxrotor._xla.jit_hot``). ``make test-isa`` reruns the numerically
  sensitive modules with XLA's defaults (``JAXROTOR_XLA_FAST_COMPILE=0``), what the library
  uses, and under other instruction sets.
"""

import atexit
import os
import shutil
import tempfile

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ["JAX_ENABLE_X64"] = "1"  # also for the notebook kernels and CLI subprocesses
os.environ.setdefault("JAXROTOR_XLA_FAST_COMPILE", "suite")  # read by jaxrotor._xla on import
os.environ.setdefault("JAXROTOR_TEST_USER_XLA_FLAGS", os.environ.get("XLA_FLAGS", ""))

if os.environ.get("JAXROTOR_TEST_CACHE", "").strip().lower() != "user":
    # The first process of a run (pytest itself, or xdist's controller) makes the folder; its
    # workers and the notebook kernels inherit the variable and share it.
    if not os.environ.get("JAXROTOR_TEST_CACHE_RUN"):
        os.environ["JAXROTOR_TEST_CACHE_RUN"] = tempfile.mkdtemp(prefix="jaxrotor-test-xla-")
        atexit.register(shutil.rmtree, os.environ["JAXROTOR_TEST_CACHE_RUN"], True)
    os.environ["JAXROTOR_CACHE_DIR"] = os.environ["JAXROTOR_TEST_CACHE_RUN"]

import jax  # noqa: E402  (after the environment above: BLAS threads are read on import)

jax.config.update("jax_enable_x64", True)

from helpers import watch_compiles  # noqa: E402

watch_compiles()  # for helpers.assert_no_recompile


#: The heaviest test files, heaviest first (wall seconds of one profiled run at a load of ~4,
#: 2026-12-18 17:00: block solver 186, solve 137, bearings 121, fluid-film element 106, API 617
#: 102, the notebooks 109 together, ...). They are collected first, and ``make test`` keeps the
#: collection order (``--no-loadscope-reorder``) so the two xdist workers start on the long files
#: and finish on the short ones, instead of xdist's default order (most tests first) which left
#: a long file for last. Only the order changes, never what runs; a stale entry costs balance,
#: not correctness.
HEAVY_FIRST = (
    "test_blocktri.py",
    "test_solve.py",
    "test_bearings.py",
    "test_fluid_film_element.py",
    "test_api617.py",
    "test_notebooks.py",
    "test_objectives.py",
    "test_bearings_tilting.py",
    "test_harmonic.py",
    "test_transient.py",
    "test_sweeps.py",
    "test_mesh_variation.py",
    "test_statics_tilting.py",
    "test_tilting_harmonics.py",
    "test_fluid_film_tilting.py",
    "test_gear_excitation.py",
    "test_uncertainty.py",
    "test_fit_bearing_geometry.py",
    "test_bearing_tables.py",
    "test_doctests.py",
    "test_frequency_elements.py",
    "test_element_dofs.py",
    "test_element_protocol.py",
    "test_hardening.py",
    "test_orbits.py",
    "test_bearings_ross.py",
    "test_statics.py",
    "test_fit.py",
    "test_ross.py",
    "test_tolerance.py",
    "test_cli.py",
    "test_fuzz.py",
    "test_cache.py",
)


#: Files whose tests are independent of each other (no shared fixture or compiled program in
#: the process): each test is its own scheduling group, so the workers split the file. The
#: notebooks run in kernels of their own and share only the persistent compilation cache.
SPLIT_FILES = ("test_notebooks.py",)


def pytest_collection_modifyitems(config, items):
    import pytest

    rank = {name: i for i, name in enumerate(HEAVY_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: file order kept
    # ``make test`` distributes by group (``--dist loadgroup``): a whole file per worker, as
    # ``--dist loadfile`` would (module fixtures and compiled programs stay shared), except the
    # SPLIT_FILES, split test by test
    for item in items:
        name = item.path.name
        item.add_marker(pytest.mark.xdist_group(item.nodeid if name in SPLIT_FILES else name))
