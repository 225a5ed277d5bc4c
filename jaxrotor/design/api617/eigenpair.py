r"""One eigenpair of ``Q(lambda) = lambda^2 M + lambda D + K`` refined by Newton's method from a
nearby guess, in the storage of the system's solver (block-tridiagonal where it pays), and
differentiable by the implicit function theorem (traced, ``vmap``-able).

The Level I stability analysis follows the first forward mode while the applied
cross-coupling grows, the response analysis follows the lateral modes down the speed range to
their critical speeds, and the margins' gradients need ``d lambda / d p`` for every model
parameter. A full eigen-solve of the ``2n`` state matrix per step would cost ``O((2n)^3)`` and
give no gradient. Here the pair ``x = (phi, lambda)`` solves the bordered system (Ruhe 1973,
"Algorithms for the nonlinear eigenvalue problem", SIAM J. Numer. Anal. 10, 674-689)::

    F(x) = [ Q(lambda) phi ;  c^T phi - 1 ] = 0,      c = conj(phi_0) / |phi_0|^2

by Newton's method. A step solves ``J [dphi; dlam] = -F`` with
``J = [[Q, y], [c^T, 0]]``, ``y = Q'(lambda) phi``, ``Q' = 2 lambda M + D``, through one
factorisation of ``Q(lambda)`` by the solver (``jaxrotor.solve``: ``O(n b^2)`` block LU on a
shaft line): ``a = Q^-1 f``, ``e = Q^-1 y``, ``dlam = (c^T a - g) / (c^T e)``,
``dphi = a - e dlam`` (bordering). ``Q`` is nearly singular at the eigenvalue; the errors of
``a`` and ``e`` lie along the near-null vector and cancel in ``dphi`` (the argument behind
inverse iteration), and each solve is refined once against ``Q``.

Stopping rule: at most ``MAX_ITER`` steps, until the step in lambda is below
``STEP_TOL |lambda|`` or no longer shrinks (the rounding floor, ``FLOOR_RATIO``); the result
carries the backward error
``max|Q phi| / max((|lambda|^2 |M| + |lambda| |D| + |K|) |phi|)``, ``~ n eps`` for a converged
pair; callers check it against ``BACKWARD_TOL``.

Derivatives: with ``F(x(p), p) = 0``, ``J [d phi; d lambda] = -[(lambda^2 dM + lambda dD + dK)
phi; 0]``: one more bordered solve at the root (``jax.custom_jvp``; reverse mode transposes it).
This is the first-order perturbation of a simple eigenvalue,
``d lambda = -psi^T dQ phi / psi^T Q' phi`` with the left eigenvector ``psi``, without ``psi``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import jax
import jax.numpy as jnp
from jax import lax
from jax.typing import ArrayLike

if TYPE_CHECKING:
    from ...solve import BlockTridiagonal, Dense

#: Most Newton steps, and the relative step in lambda at which they stop.
MAX_ITER = 30
STEP_TOL = 1e-14
#: Newton also stops (after 3 steps) when a step is more than this fraction of the previous
#: one: quadratic convergence has ended at the rounding floor (``~ n eps |lambda|``).
FLOOR_RATIO = 0.5
#: Largest acceptable backward error of a refined pair (``~ n eps`` when converged; a pair that
#: did not converge, or converged to a double eigenvalue, is well above it).
BACKWARD_TOL = 1e-10


def _dot(c, x):
    return jnp.sum(c * x)


def make_eigenpair(
    solver: Dense | BlockTridiagonal, pad: jax.Array | None = None
) -> Callable[..., tuple[jax.Array, jax.Array, jax.Array]]:
    """The refinement ``eigenpair(M, D, K, lam0, phi0) -> (lambda, phi, backward error)`` for
    matrices in the storage of ``solver`` (``jaxrotor.solve.Dense()`` or
    ``BlockTridiagonal(layout)``; ``pad``: the block storage's padding identity, added to
    ``Q``). Vectors are in the solver's vector storage without the column axis."""

    def qmat(M, D, K, lam):
        q = lam * lam * M + lam * D + K
        return q if pad is None else q + pad

    def mv(a, x):
        return solver.matvec(a, x[..., None])[..., 0]

    def bordered(q, c, y, f, g):
        fac = solver.init(q)

        def solve_ref(b):
            x = solver.apply(fac, b[..., None])[..., 0]
            if solver.refine:
                x = x + solver.apply(fac, (b - mv(q, x))[..., None])[..., 0]
            return x

        a, e = solve_ref(f), solve_ref(y)
        mu = (_dot(c, a) - g) / _dot(c, e)
        return a - e * mu, mu

    def backward_error(M, D, K, lam, phi):
        q = qmat(M, D, K, lam)
        r = mv(q, phi)
        s = jnp.abs(lam)
        scale = mv(s * s * jnp.abs(M) + s * jnp.abs(D) + jnp.abs(K), jnp.abs(phi))
        return jnp.max(jnp.abs(r)) / jnp.maximum(jnp.max(scale), jnp.finfo(jnp.float64).tiny)

    def newton(M, D, K, lam0, phi0):
        M, D, K = (x.astype(jnp.complex128) for x in (M, D, K))
        phi0 = phi0.astype(jnp.complex128)
        c = jnp.conj(phi0) / jnp.sum(jnp.abs(phi0) ** 2)
        phi0 = phi0 / _dot(c, phi0)

        def step(state):
            k, lam, phi, size, _ = state
            q = qmat(M, D, K, lam)
            y = mv(2.0 * lam * M + D, phi)
            dphi, dlam = bordered(q, c, y, -mv(q, phi), -(_dot(c, phi) - 1.0))
            return k + 1, lam + dlam, phi + dphi, jnp.abs(dlam), size

        def more(state):
            k, lam, _, size, prev = state
            # converged, or at the rounding floor: the step no longer shrinks quadratically
            floor = (k >= 3) & (size > FLOOR_RATIO * prev)
            return (k < MAX_ITER) & (size > STEP_TOL * jnp.abs(lam)) & ~floor

        init = (0, lam0.astype(jnp.complex128), phi0, jnp.inf, jnp.inf)
        _, lam, phi, _, _ = lax.while_loop(more, step, init)
        return lam, phi, c

    @jax.custom_jvp
    def eigenpair(M, D, K, lam0, phi0):
        lam, phi, _ = newton(M, D, K, lam0, phi0)
        return lam, phi, backward_error(M, D, K, lam, phi)

    @eigenpair.defjvp
    def eigenpair_jvp(primals, tangents):
        M, D, K, lam0, phi0 = primals
        dM, dD, dK = (t.astype(jnp.complex128) for t in tangents[:3])
        lam, phi, c = newton(M, D, K, lax.stop_gradient(lam0), lax.stop_gradient(phi0))
        Mc, Dc, Kc = (x.astype(jnp.complex128) for x in (M, D, K))
        q = qmat(Mc, Dc, Kc, lam)
        y = mv(2.0 * lam * Mc + Dc, phi)
        rhs = -mv(lam * lam * dM + lam * dD + dK, phi)
        dphi, dlam = bordered(q, c, y, rhs, jnp.zeros((), rhs.dtype))
        err = backward_error(M, D, K, lam, phi)
        return (lam, phi, err), (dlam, dphi, jnp.zeros_like(err))

    return eigenpair


def log_decrement(lam: ArrayLike) -> jax.Array:
    """``delta = -2 pi Re(lambda) / Im(lambda)`` (traced)."""
    return -2.0 * jnp.pi * jnp.real(lam) / jnp.imag(lam)
