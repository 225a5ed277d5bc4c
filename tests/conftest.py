"""Test configuration, applied before anything imports jaxrotor or SciPy.

* Single-threaded BLAS (see jaxrotor/__init__) and a non-interactive matplotlib backend.
* A fresh, empty persistent XLA compilation cache for each test run (``jaxrotor._cache``), so
  that a run measures cold compiles and never depends on what an earlier run left behind; the
  notebooks, run in child kernels, inherit it and reuse what the tests compiled. Set
  ``JAXROTOR_TEST_CACHE=user`` to run against your own per-user cache instead (faster reruns).
"""

import atexit
import os
import shutil
import tempfile

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MPLBACKEND", "Agg")

if os.environ.get("JAXROTOR_TEST_CACHE", "").strip().lower() != "user":
    _CACHE = tempfile.mkdtemp(prefix="jaxrotor-test-xla-")
    os.environ["JAXROTOR_CACHE_DIR"] = _CACHE
    atexit.register(shutil.rmtree, _CACHE, True)
