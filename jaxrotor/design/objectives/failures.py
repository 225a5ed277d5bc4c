"""Status handling of the objectives on the host: the dense redo of failed block solves, and the
``SingularResponseError`` of ``throw=True`` (``jaxrotor.solve.status`` holds the codes)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

import jax
import numpy as np
from jax.typing import ArrayLike

from ..._validate import is_traced
from ...analysis.harmonic import SingularResponseError
from ...solve import status as st

T = TypeVar("T")


def is_concrete(x: object) -> bool:
    """Whether no leaf of the pytree ``x`` is a tracer (the value can be read on the host)."""
    return not any(is_traced(v) for v in jax.tree_util.tree_leaves(x))


def raise_if_bad(code: ArrayLike, speeds: ArrayLike, what: str, tol: float) -> None:
    """Host side, concrete results only: raise where a status failed (naming the speeds of the
    failed solves for a sweep; the failure kind for a peak)."""
    if not is_concrete(code):
        return
    code = np.asarray(code)
    if what == "probe_radii":
        if not is_concrete(speeds):
            speeds = np.full(code.shape, np.nan)
        st.raise_if_failed(what, code, np.asarray(speeds), tol=tol)
    elif np.any(st.failed(code)):
        raise SingularResponseError(
            f"{what}: the result is not trustworthy ({st.describe(np.bitwise_or.reduce(code))}): "
            f"a singular dynamic stiffness at an undamped resonance on the speed grid, or a "
            f"bearing table that does not cover the speeds. Add damping, move the grid off the "
            f"resonance or extend the table; jaxrotor.unbalance_response names the speeds. "
            f"Pass throw=False to get the value with its status."
        )


def with_dense_retry(
    run: Callable[[str], T], solver: str, code_of: Callable[[T], jax.Array]
) -> tuple[T, jax.Array]:
    """``run(solver)``, and for concrete results whose block solves failed their check
    (``status.BLOCK_UNCHECKED``) ``run("dense")`` with ``status.REFINED_DENSE`` set."""
    out = run(solver)
    code = code_of(out)
    if solver == "block" and is_concrete(code):
        if np.any((np.asarray(code) & st.BLOCK_UNCHECKED) != 0):
            out = run("dense")
            return out, code_of(out) | st.REFINED_DENSE
    return out, code
