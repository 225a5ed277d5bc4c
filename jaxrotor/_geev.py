"""LAPACK's ``dgeev`` (real nonsymmetric eigen-solve) on the host, with the GIL released.

``numpy.linalg.eigvals`` and SciPy's f2py ``geev`` wrapper hold the GIL for the whole solve
(measured: a Python thread beside them runs 10-20x slower), so a background thread doing
eigen-solves would stall the main thread's tracing and plotting. This module calls the same
LAPACK routine SciPy's ``scipy.linalg.eig`` calls (SciPy's ``cython_lapack`` function pointer, the
LAPACK jaxlib's CPU ``eig`` uses too) through ``ctypes``, which releases the GIL during a foreign
call. Same routine, same input, same optimal workspace: the results are bitwise those of
``scipy.linalg.eig`` / ``scipy.linalg.eigvals`` (``tests/test_modal.py`` checks it).

LAPACK reference: ``dgeev`` balances (``dgebal``, job 'B'), reduces to Hessenberg form and runs
the QR algorithm (``dhseqr``); with ``JOBVR = 'V'`` it also back-substitutes the right
eigenvectors, normalised to unit 2-norm with the largest component real.
"""

from __future__ import annotations

import ctypes
import threading

import numpy as np

_LOCK = threading.Lock()  # guards the one-time lookup only; dgeev itself is re-entrant
_FN = None


def _dgeev():
    global _FN
    with _LOCK:
        if _FN is None:
            from scipy.linalg import cython_lapack

            capsule = cython_lapack.__pyx_capi__["dgeev"]
            api = ctypes.pythonapi
            api.PyCapsule_GetName.restype = ctypes.c_char_p
            api.PyCapsule_GetName.argtypes = [ctypes.py_object]
            api.PyCapsule_GetPointer.restype = ctypes.c_void_p
            api.PyCapsule_GetPointer.argtypes = [ctypes.py_object, ctypes.c_char_p]
            ptr = api.PyCapsule_GetPointer(capsule, api.PyCapsule_GetName(capsule))
            # jobvl, jobvr, n, a, lda, wr, wi, vl, ldvl, vr, ldvr, work, lwork, info
            _FN = ctypes.CFUNCTYPE(None, *([ctypes.c_void_p] * 14))(ptr)
    return _FN


def load() -> None:
    """Import SciPy's LAPACK module and resolve ``dgeev`` now, in the calling thread.

    Call it in the main thread before eigen-solves run in a worker thread: an import inside
    the worker while the main thread imports a related module can deadlock on Python's module
    locks (seen: ``_DeadlockError`` on ``scipy.linalg.cython_blas`` in ``jaxrotor demo``).
    """
    _dgeev()


def geev(a: np.ndarray, vectors: bool) -> tuple[np.ndarray, np.ndarray | None]:
    """Eigenvalues (complex (n,)) and, if ``vectors``, right eigenvectors (complex (n, n), one
    per column, unit 2-norm) of the real square matrix ``a`` (not modified).

    Raises ``np.linalg.LinAlgError`` if the QR algorithm does not converge (LAPACK INFO > 0)
    or ``a`` is not finite (LAPACK's result would be meaningless).
    """
    a = np.asarray(a, dtype=np.float64)
    n = a.shape[0]
    if a.ndim != 2 or a.shape[1] != n:
        raise ValueError(f"geev: need a square matrix, got shape {a.shape}.")
    if not np.all(np.isfinite(a)):
        raise np.linalg.LinAlgError("geev: the matrix holds NaN or infinite entries.")
    fn = _dgeev()
    work_a = np.array(a, dtype=np.float64, order="F")  # overwritten by LAPACK
    wr, wi = np.empty(n), np.empty(n)
    vr = np.empty((n, n), order="F") if vectors else np.empty((1, 1), order="F")
    vl = np.empty((1, 1), order="F")
    jobvl, jobvr = ctypes.c_char(b"N"), ctypes.c_char(b"V" if vectors else b"N")
    c_n, lda = ctypes.c_int(n), ctypes.c_int(max(1, n))
    ldvl, ldvr = ctypes.c_int(1), ctypes.c_int(max(1, n) if vectors else 1)
    info = ctypes.c_int(0)
    ref = ctypes.byref

    def call(work, lwork):
        fn(
            ref(jobvl),
            ref(jobvr),
            ref(c_n),
            work_a.ctypes.data,
            ref(lda),
            wr.ctypes.data,
            wi.ctypes.data,
            vl.ctypes.data,
            ref(ldvl),
            vr.ctypes.data,
            ref(ldvr),
            work.ctypes.data,
            ref(lwork),
            ref(info),
        )

    query = np.empty(1)
    call(query, ctypes.c_int(-1))  # workspace query: the optimal LWORK, as scipy.linalg.eig
    lwork = max(1, int(query[0]))
    call(np.empty(lwork), ctypes.c_int(lwork))
    if info.value != 0:
        raise np.linalg.LinAlgError(f"geev: LAPACK dgeev returned INFO = {info.value}.")
    w = wr + 1j * wi
    if not vectors:
        return w, None
    v = vr.astype(np.complex128)
    # complex pairs are stored as (Re, Im) in consecutive columns, the first with wi > 0
    pair = np.flatnonzero(wi > 0)
    v[:, pair] = vr[:, pair] + 1j * vr[:, pair + 1]
    v[:, pair + 1] = np.conj(v[:, pair])
    return w, v
