"""Test configuration: single-threaded BLAS before anything loads SciPy (see jaxrotor/__init__)."""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MPLBACKEND", "Agg")
