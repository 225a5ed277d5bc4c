"""Eigenpairs of whole systems: the matrices of a ``System`` at a speed in its solver's storage,
refined by ``eigenpair``, for a batch of (case, speed, guess) items in one compiled call.

``refine_pairs`` is the one compiled function behind the mode tracking, the critical speeds
and the Level I analysis: every item picks its bearing case from the stacked systems
(``cases.stack_cases``), assembles ``M``, ``D = G (+ C)``, ``K`` at its speed, optionally scales
the last ``n_cc`` bearings (the applied cross-coupling of Level I) by its ``scale``, and
refines its guess. Batches are padded to the caller's ``size`` (one shape for all its calls),
else to a power of two (at least ``MIN_BATCH``), so that few shapes compile. With the block
solver, the pairs whose backward error is not at rounding level (a Schur complement of the
block LU nearly singular at lambda) are redone with the dense LU.
"""

from __future__ import annotations

import copy
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from ... import solve
from ...assembly import assemble_unjitted
from ...model.system import System
from .eigenpair import BACKWARD_TOL, make_eigenpair

MIN_BATCH = 4


def _pick(stacked, i):
    return jax.tree_util.tree_map(lambda x: x[i], stacked)


def scale_last_bearings(system: System, n: int, scale: ArrayLike) -> System:
    """``system`` with the 8 coefficients of its last ``n`` bearings multiplied by ``scale``
    (traced; not re-validated)."""
    bearings = list(system.bearings)
    for i in range(len(bearings) - n, len(bearings)):
        b = copy.copy(bearings[i])
        for f in ("kxx", "kxy", "kyx", "kyy", "cxx", "cxy", "cyx", "cyy"):
            object.__setattr__(b, f, getattr(b, f) * scale)
        bearings[i] = b
    return system.with_items({"bearing": tuple(bearings)})


def system_pair(
    system: System,
    speed: ArrayLike,
    lam0: ArrayLike,
    phi0: jax.Array,
    damped: ArrayLike,
    solver: str,
) -> tuple[jax.Array, jax.Array, jax.Array]:
    """``(lambda, phi (n_dof,), backward error)``: the pair of ``system`` at ``speed`` refined
    from ``(lam0, phi0)`` (global DOF order); ``D = G + damped C`` (``damped`` a 0/1 weight,
    traced: one compile for both). Traced and differentiable w.r.t. the system's leaves."""
    obj = solve.solver_object(system, solver)
    layout = getattr(obj, "layout", None)
    mats = assemble_unjitted(system, speed, layout)
    D = mats.G + damped * mats.C
    if layout is None:
        pad, to_s, from_s = None, (lambda x: x), (lambda x: x)
    else:
        pad, to_s, from_s = (
            jnp.asarray(layout.padding_identity()),
            layout.to_blocks,
            layout.from_blocks,
        )
    eig = make_eigenpair(obj, pad)
    lam, phi, err = eig(mats.M, D, mats.K, lam0, to_s(phi0.astype(jnp.complex128)))
    return lam, from_s(phi), err


@partial(jax.jit, static_argnames=("solver", "n_cc"))
def _refine(stacked, case, speed, scale, lam0, phi0, damped, solver, n_cc):
    def one(c, s, k, lam, phi):
        system = _pick(stacked, c)
        if n_cc:
            system = scale_last_bearings(system, n_cc, k)
        return system_pair(system, s, lam, phi, damped, solver)

    return jax.vmap(one)(case, speed, scale, lam0, phi0)


def refine_pairs(
    stacked: System,
    case: np.ndarray,
    speed: np.ndarray,
    lam0: np.ndarray,
    phi0: np.ndarray,
    *,
    damped: bool,
    solver: str,
    scale: np.ndarray | None = None,
    n_cc: int = 0,
    size: int = 0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Refine a batch of pairs (host arrays in, numpy out): item k is case ``case[k]`` of the
    stacked systems at driver speed ``speed[k]`` from ``(lam0[k], phi0[k])``, its last ``n_cc``
    bearings scaled by ``scale[k]``. Returns ``(lambda, phi, backward error)``. ``size``: pad
    the batch to this (a caller whose batches shrink passes its largest, so that one shape
    compiles); a larger batch is padded to a power of two."""
    n = len(case)
    m = size if size >= n else max(MIN_BATCH, 1 << int(np.ceil(np.log2(max(n, 1)))))
    scale = np.ones(n) if scale is None else np.asarray(scale, dtype=np.float64)

    def pad(x):
        x = np.asarray(x)
        return np.concatenate([x, np.repeat(x[-1:], m - n, axis=0)]) if m > n else x

    args = (
        pad(np.asarray(case, dtype=np.int32)),
        pad(np.asarray(speed, dtype=np.float64)),
        pad(scale),
        pad(np.asarray(lam0, dtype=complex)),
        pad(np.asarray(phi0, dtype=complex)),
    )
    weight = jnp.asarray(1.0 if damped else 0.0)
    lam, phi, err = (np.array(x)[:n] for x in _refine(stacked, *args, weight, solver, n_cc))
    bad = np.flatnonzero(~(err <= BACKWARD_TOL))
    if solver == "block" and bad.size:
        # the block LU has no pivoting across blocks: where a Schur complement is nearly
        # singular at lambda, redo those pairs with the dense LU (as the response solves do)
        sub = refine_pairs(
            stacked,
            np.asarray(case)[bad],
            np.asarray(speed)[bad],
            np.asarray(lam0)[bad],
            np.asarray(phi0)[bad],
            damped=damped,
            solver="dense",
            scale=scale[bad],
            n_cc=n_cc,
            size=m,
        )
        lam[bad], phi[bad], err[bad] = sub
    return lam, phi, err
