r"""Linear solvers of the dynamic stiffness, in the manner of Lineax: ``init`` / ``apply``.

A solver object is static (hashable, no arrays) and knows one storage of the operator:

* ``Dense()``: an ``(n, n)`` matrix; LU with partial pivoting, O(n^3).
* ``BlockTridiagonal(layout)``: the ``(n_blocks, 3, b, b)`` storage of
  ``jaxrotor.solve.blocktri`` (block LU with one step of iterative refinement), O(n b^2).
* ``Auto()``: picks one of the two for a ``System`` (``Auto().select(system)``).

Each splits the work into factorise once (``init``) and solve many (``apply``, and
``transpose_apply`` for ``A^T x = b``, the adjoint solve of a gradient), with vectors in the
solver's storage, last axis = right-hand sides. :func:`linear_solve` is the one entry point:
it returns a :class:`Solution` with the value, the ONE error estimate of this package and a
status code (``jaxrotor.solve.status``), and it is differentiable in the operator and the
right-hand side by implicit differentiation (``jax.custom_jvp``: ``dx = A^-1 (db - dA x)``,
solved with the same factors). The rule is itself differentiable, as Lineax's is: its primal is
``linear_solve`` again and its tangent solve a ``lax.custom_linear_solve`` with the same factors
(linear in the right-hand side, transposed for reverse mode into a solve with ``A^T`` and the
same factors, and differentiated in ``A`` by its own rule), so second derivatives (Hessians,
Hessian-vector products, forward over reverse) are exact and nothing ever differentiates
through the LU.

The error estimate (``bound`` given). With ``|A| <= B`` entrywise (``B = |K| + w^2 |M| + w |C +
G|``, the data whose float64 rounding limits the accuracy; ``jaxrotor.solve.stiffness``) and
``r = b - A x`` (residual of the computed solution against the formed ``A``):

* ``backward_error``: normwise ``|r|_inf / |B |x| + |b||_inf`` (~1e-16: LU with partial pivoting
  is backward stable, so this stays small even at an exact resonance; the block LU has no
  pivoting across blocks, so there it is the check that the factors were accurate enough).
* ``pivot_ratio``: smallest / largest LU pivot magnitude (a rough singularity flag).
* ``error_estimate``: estimated relative error ``|dx|_inf / |x|_inf`` on the ``lateral`` entries
  (the u, v DOFs orbits are made of; rotations and twists are left out, so that the free rigid
  twist of a geared train, nearly singular at low speed but never excited and without lateral
  motion, does not count). A backward-stable solve is exact for a matrix within roundoff of
  ``A``, and ``A`` itself carries the roundoff of being formed; the resulting error is
  ``dx = A^-1 dr`` with ``|dr| <~ u (B |x| + |b|)`` componentwise (u = 2^-53), plus the
  iterative-refinement correction ``A^-1 r``. ``A^-1`` is applied, with the same factors, to
  ``r`` and to two fixed random-sign versions of the componentwise bound (statistical condition
  estimation: Kenney & Laub 1994, SIAM J. Sci. Comput. 15, 36-61; Higham, "Accuracy and
  Stability of Numerical Algorithms", 2nd ed., SIAM 2002, chapters 7, 12 and 15); the largest
  wins. It costs one extra solve with 3 right-hand sides per column, is invariant to the scaling
  of the DOFs, is ~1e-14 for damped models and reaches O(1) at an undamped resonance, where
  ``A`` is singular to working precision. For the block solver (which refines) the estimate is
  that of the unrefined solution, which bounds that of the refined one returned.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from . import blocktri
from . import status as st

if TYPE_CHECKING:
    from ..model.system import System

#: Unit roundoff of float64 (2^-53): the relative rounding of each entry of K, M, C, G and F.
ROUNDOFF = float(np.finfo(np.float64).eps) / 2.0
#: Seed of the two fixed random-sign probe vectors of the error estimate (deterministic).
PROBE_SEED = 20050101
#: Largest backward error of a refined block-tridiagonal solve that is accepted as is (about 45
#: unit roundoffs; a dense LU with partial pivoting gives 1e-16 to 1e-15).
BLOCK_BACKWARD_TOL = 1e-14


def probe_signs(shape: tuple[int, ...]) -> np.ndarray:
    """Two fixed +-1 probe vectors in a storage of vector shape ``shape``: ``shape + (1, 2)``.

    Built once per trace in numpy (static); the same draws for every storage (flattened order).
    """
    n = int(np.prod(shape))
    signs = np.random.default_rng(PROBE_SEED).choice([-1.0, 1.0], size=(n, 2))
    return signs.reshape(*shape, 1, 2)


class Solution(NamedTuple):
    """The result of :func:`linear_solve`; the diagnostics are ``None`` without ``bound``.

    Attributes:
      value: ``x``, shaped like the right-hand side (storage of the solver, last axis m).
      status: int32 (m,) status code per right-hand side (``jaxrotor.solve.status``).
      backward_error: (m,) normwise backward error (see the module docstring).
      pivot_ratio: (m,) smallest / largest LU pivot magnitude.
      error_estimate: (m,) estimated relative error of ``x`` on the lateral entries.
    """

    value: jax.Array
    status: jax.Array
    backward_error: Any = None
    pivot_ratio: Any = None
    error_estimate: Any = None


class DenseFactors(NamedTuple):
    """LU factors (partial pivoting) of a dense matrix, and the smallest/largest pivot."""

    lu: jax.Array
    piv: jax.Array
    pivot_min: jax.Array
    pivot_max: jax.Array


@dataclasses.dataclass(frozen=True)
class Dense:
    """Dense LU with partial pivoting of an ``(n, n)`` matrix; vectors ``(n, m)``."""

    #: refine the returned solution once (iterative refinement); the dense LU does not need it
    refine = False

    def init(self, a: jax.Array) -> DenseFactors:
        """Factorise ``a`` (no gradient: use :func:`linear_solve` for derivatives)."""
        lu, piv = jax.scipy.linalg.lu_factor(lax.stop_gradient(a))
        d = jnp.abs(jnp.diagonal(lu, axis1=-2, axis2=-1))
        return DenseFactors(lu, piv, jnp.min(d), jnp.max(d))

    def apply(self, f: DenseFactors, rhs: jax.Array) -> jax.Array:
        """``a^-1 rhs`` from the factors."""
        return jax.scipy.linalg.lu_solve((f.lu, f.piv), rhs)

    def transpose_apply(self, f: DenseFactors, rhs: jax.Array) -> jax.Array:
        """``a^-T rhs`` (transpose, not conjugate transpose) from the same factors."""
        return jax.scipy.linalg.lu_solve((f.lu, f.piv), rhs, trans=1)

    def matvec(self, a: jax.Array, x: jax.Array) -> jax.Array:
        """``a x`` in this storage."""
        return a @ x

    def pivots(self, f: DenseFactors) -> tuple[jax.Array, jax.Array]:
        return f.pivot_min, f.pivot_max


@dataclasses.dataclass(frozen=True, eq=False)
class BlockTridiagonal:
    """Block LU of ``jaxrotor.solve.blocktri`` storage ``(n_blocks, 3, b, b)``; vectors
    ``(n_blocks, b, m)``. Every solve is refined once; check its ``backward_error`` against
    ``BLOCK_BACKWARD_TOL`` (``linear_solve`` sets ``status.BLOCK_UNCHECKED`` above it)."""

    layout: blocktri.BlockLayout

    refine = True

    def init(self, t: jax.Array) -> blocktri.Factors:
        """Factorise block storage ``t`` (no gradient)."""
        return blocktri.factor(t)

    def apply(self, f: blocktri.Factors, rhs: jax.Array) -> jax.Array:
        """``D^-1 rhs`` from the factors (unrefined)."""
        return blocktri.apply_inverse(f, rhs)

    def transpose_apply(self, f: blocktri.Factors, rhs: jax.Array) -> jax.Array:
        """``D^-T rhs`` from the same factors (the transposed block sweeps)."""
        return jax.linear_transpose(lambda r: blocktri.apply_inverse(f, r), rhs)(rhs)[0]

    def matvec(self, t: jax.Array, x: jax.Array) -> jax.Array:
        return blocktri.matvec(t, x)

    def pivots(self, f: blocktri.Factors) -> tuple[jax.Array, jax.Array]:
        return f.pivot_min, f.pivot_max


#: ``Auto`` takes the block solver when it needs at most this fraction of the dense LU's
#: estimated flops (``BlockLayout.dense_cost_ratio`` >= this).
AUTO_MIN_GAIN = 3.0


@dataclasses.dataclass(frozen=True)
class Auto:
    """Chooses ``BlockTridiagonal`` or ``Dense`` for a system: the block solver when its
    estimated cost is at most a third of the dense one (a single shaft of 7 nodes or more, the
    turbo-chiller, ROSS's examples), else ``Dense`` (small models, where the dense LU is as fast
    and compiles sooner)."""

    def select(self, system: System) -> Dense | BlockTridiagonal:
        layout = blocktri.block_layout(system)
        return BlockTridiagonal(layout) if layout.dense_cost_ratio >= AUTO_MIN_GAIN else Dense()


def _solve(solver, a, rhs, bound, lateral, tol, f=None):
    """Primal of ``linear_solve``: ``(x, diagnostics, factors)`` (``f``: the factors of ``a``,
    if computed already)."""
    f = solver.init(a) if f is None else f
    a0, b0 = lax.stop_gradient(a), lax.stop_gradient(rhs)
    x0 = solver.apply(f, b0)
    r0 = b0 - solver.matvec(a0, x0)
    if bound is None:
        x = x0 + solver.apply(f, r0) if solver.refine else x0
        return x, (), f
    vec = rhs.shape[:-1]
    axes = tuple(range(len(vec)))
    m = rhs.shape[-1]
    # componentwise size of the data behind each equation: (|K| + w^2 |M| + w |C + G|) |x| + |b|
    mag = solver.matvec(lax.stop_gradient(bound), jnp.abs(x0)) + jnp.abs(b0)
    probes = (ROUNDOFF * mag[..., None] * probe_signs(vec)).astype(r0.dtype)  # (..., m, 2)
    stacked = jnp.concatenate([r0[..., None], probes], axis=-1).reshape(*vec, 3 * m)
    sol = solver.apply(f, stacked).reshape(*vec, m, 3)
    if solver.refine:
        x = x0 + sol[..., 0]
        r = b0 - solver.matvec(a0, x)
    else:
        x, r = x0, r0
    r_max = jnp.max(jnp.abs(r), axis=axes)
    mag_max = jnp.max(mag, axis=axes)
    backward = jnp.where(
        mag_max > 0,
        r_max / jnp.where(mag_max > 0, mag_max, 1.0),
        jnp.where(r_max == 0, 0.0, jnp.inf),
    )
    lat = np.asarray(lateral, dtype=bool)
    dz = jnp.max(jnp.where(lat[..., None, None], jnp.abs(sol), 0.0), axis=(*axes, len(vec) + 1))
    zmax = jnp.max(jnp.where(lat[..., None], jnp.abs(x0), 0.0), axis=axes)
    err = dz / jnp.where(zmax > 0, zmax, 1.0)
    finite_probe = jnp.all(jnp.isfinite(sol), axis=(*axes, len(vec) + 1))
    err = jnp.where(zmax > 0, err, jnp.where(finite_probe, 0.0, jnp.inf))
    pmin, pmax = solver.pivots(f)
    pivot_ratio = jnp.broadcast_to(pmin / pmax, err.shape)
    finite = jnp.all(jnp.isfinite(x), axis=axes)
    code = st.flag(~finite, st.NON_FINITE) | st.flag(~(err <= tol), st.NEAR_SINGULAR)
    if solver.refine:
        code = code | st.flag(~(backward <= BLOCK_BACKWARD_TOL), st.BLOCK_UNCHECKED)
    return x, (code, backward, pivot_ratio, err), f


def _refined(solver, f, a0, r):
    x = solver.apply(f, r)
    return x + solver.apply(f, r - solver.matvec(a0, x)) if solver.refine else x


def _tangent_solve(solver, f, a, rhs):
    """``a^-1 rhs`` with the factors ``f`` of ``a`` (refined as the primal solve), as a
    ``lax.custom_linear_solve``: linear in ``rhs``, transposable (reverse mode solves ``a^T``
    with the same factors: the transpose of the refined solve) and differentiable in ``a`` to
    any order (its rule: ``d(a^-1 r) = a^-1 (dr - da a^-1 r)``, solved again this way)."""
    a0 = lax.stop_gradient(a)

    def fwd(_, r):
        return _refined(solver, f, a0, r)

    def transposed(_, r):
        return jax.linear_transpose(lambda v: _refined(solver, f, a0, v), r)(r)[0]

    return lax.custom_linear_solve(lambda v: solver.matvec(a, v), rhs, fwd, transposed)


def linear_solve(
    solver: Dense | BlockTridiagonal,
    operator: jax.Array,
    rhs: jax.Array,
    bound: jax.Array | None = None,
    lateral: np.ndarray | None = None,
    tol: float | jax.Array = 1e-6,
) -> Solution:
    """Solve ``operator x = rhs`` with ``solver``; differentiable, with status and diagnostics.

    Args:
      solver: ``Dense()`` or ``BlockTridiagonal(layout)`` (``Auto().select(system)``).
      operator: the matrix in the solver's storage (complex or real).
      rhs: right-hand sides in the solver's vector storage, last axis m.
      bound: real entrywise bound ``B >= |operator|`` in the same storage (the data whose
        rounding limits the accuracy), or ``None``: no diagnostics (status: non-finite only).
      lateral: boolean mask (numpy, the vector shape without m) of the entries the error
        estimate measures; default all.
      tol: the largest acceptable estimated relative error (``status.NEAR_SINGULAR`` above).

    Returns:
      :class:`Solution`. No gradient flows into the diagnostics or the status.
    """
    if bound is not None and lateral is None:
        lateral = np.ones(rhs.shape[:-1], dtype=bool)
    lat = None if lateral is None else np.asarray(lateral, dtype=bool)

    factors = solver.init(operator)

    @jax.custom_jvp
    def run(a, b, f, bound, tol):
        x, diag, _ = _solve(solver, a, b, bound, lat, tol, f)
        return x, diag

    @run.defjvp
    def run_jvp(primals, tangents):
        a, b, f, bound, tol = primals
        da, db = tangents[:2]
        # Differentiable to any order: the primal is this function again (so that an outer
        # derivative sees its rule), and the tangent solve A dx = db - dA x is a
        # ``lax.custom_linear_solve`` with the same factors, whose own rules differentiate it
        # in A (through the matvec), and transpose it (A^T with the same factors) for reverse
        # mode. The factors carry no derivative; every derivative of A comes in through x and
        # the matvec.
        x, diag = run(a, b, f, bound, tol)
        dx = _tangent_solve(solver, f, a, db - solver.matvec(da, x))
        zeros = jax.tree_util.tree_map(
            lambda y: np.zeros(y.shape, jax.dtypes.float0)
            if jnp.issubdtype(y.dtype, jnp.integer)
            else jnp.zeros_like(y),
            diag,
        )
        return (x, diag), (dx, zeros)

    x, diag = run(operator, rhs, factors, bound, jnp.asarray(tol, dtype=jnp.float64))
    axes = tuple(range(rhs.ndim - 1))
    if not diag:
        code = st.flag(~jnp.all(jnp.isfinite(x), axis=axes), st.NON_FINITE)
        return Solution(x, code)
    return Solution(x, *diag)
