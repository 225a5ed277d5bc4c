"""The dynamic stiffness ``D = K - w^2 M + i w (C + G)``, formed in this one place.

``q(t) = Re(Z e^{i w t})`` in ``M q'' + (C + G) q' + K q = Re(F e^{i w t})`` gives ``D Z = F``
with ``D = K - w^2 M + i w (C + G)`` (``G`` already holds each shaft's signed speed,
``jaxrotor.assembly``). The matrices may be in any storage (dense ``(n, n)`` or the block
storage of ``jaxrotor.solve.blocktri``); ``pad`` adds the unit diagonal of the block storage's
padding DOFs.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
from jax.typing import ArrayLike


def dynamic_stiffness(
    mats: Any, w: ArrayLike, *, pad: jax.Array | None = None, at_rest: bool = False
) -> jax.Array:
    """``K - w^2 M + i w (C + G)`` (+ ``pad``) of ``mats`` (an ``assembly.Matrices``).

    ``at_rest=True`` (the solves of a response): where ``w == 0`` the harmonic has no force and
    ``Z = 0``; ``M`` (positive definite) is returned in place of ``D = K``, which is singular
    for every free-floating twist (all geared trains), so that the solve stays regular.
    """
    d = mats.K - w**2 * mats.M + 1j * w * (mats.C + mats.G)
    if pad is not None:
        d = d + pad
    if at_rest:
        m = mats.M if pad is None else mats.M + pad
        d = jnp.where(w == 0, m.astype(d.dtype), d)
    return d


def stiffness_bound(mats: Any, w: ArrayLike, *, at_rest: bool = False) -> jax.Array:
    """The entrywise bound ``|K| + w^2 |M| + w |C + G| >= |D|`` (no gradient): the data whose
    float64 rounding limits the accuracy of a solve (``jaxrotor.solve.solvers``); ``|M|`` where
    ``w == 0`` with ``at_rest``."""
    k, m, cg = (jnp.abs(jax.lax.stop_gradient(x)) for x in (mats.K, mats.M, mats.C + mats.G))
    w = jax.lax.stop_gradient(w)
    b = k + w**2 * m + w * cg
    return jnp.where(w == 0, m, b) if at_rest else b
