"""Former home of the block-tridiagonal solver: now ``jaxrotor.solve.blocktri`` (storage and
kernels) and ``jaxrotor.solve.BlockTridiagonal`` with ``jaxrotor.solve.linear_solve`` (solves,
gradients, the error estimate). This module re-exports them so that old imports keep working.
"""

from __future__ import annotations

import jax
import numpy as np

from .solve import blocktri as _blocktri
from .solve.solvers import BlockTridiagonal, linear_solve

BlockLayout = _blocktri.BlockLayout
Factors = _blocktri.Factors
block_layout = _blocktri.block_layout
factor = _blocktri.factor
apply_inverse = _blocktri.apply_inverse
refined_solve = _blocktri.refined_solve
matvec = _blocktri.matvec


def _solver(t: jax.Array) -> BlockTridiagonal:
    nb, _, b, _ = t.shape
    layout = BlockLayout(
        n_dof=nb * b,
        block=b,
        n_blocks=nb,
        position=np.arange(nb * b),
        padding=np.zeros(0, dtype=np.int64),
    )
    return BlockTridiagonal(layout)


def solve(t: jax.Array, rhs: jax.Array) -> jax.Array:
    """``D^-1 rhs`` for block storage ``t`` (nb, 3, b, b) and ``rhs`` (nb, b, m), refined once;
    differentiable (``jaxrotor.solve.linear_solve``)."""
    return linear_solve(_solver(t), t, rhs).value


def solve_checked(
    t: jax.Array, rhs: jax.Array, bound: jax.Array | None = None, lateral: np.ndarray | None = None
) -> tuple[jax.Array, tuple[jax.Array, ...]]:
    """``(x, diagnostics)``: ``x = D^-1 rhs`` (refined, differentiable) and, with ``bound``,
    ``(backward error, pivot ratio, error estimate)`` each (m,) (``jaxrotor.solve.solvers``)."""
    sol = linear_solve(_solver(t), t, rhs, bound, lateral)
    if bound is None:
        return sol.value, ()
    return sol.value, (sol.backward_error, sol.pivot_ratio, sol.error_estimate)
