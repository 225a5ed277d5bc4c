"""Status codes of a solve, computed inside the traced computation (bit flags, int32).

Every solve reports, per right-hand side (and per speed, once the harmonics of a speed are
combined with bitwise or), an integer whose bits say what happened:

==================  =====  ===========================================================
name                value  meaning
==================  =====  ===========================================================
``OK``                 0   solved; the error estimate is within the tolerance
``REFINED_DENSE``      1   the block-tridiagonal solve failed its backward-error check
                           and was redone with the dense LU (information, not an error)
``NEAR_SINGULAR``      2   estimated relative error above the tolerance (an undamped
                           resonance on the grid, or a free body with no support)
``OUT_OF_TABLE``       4   non-finite element coefficients (NaN in traced code): a speed
                           outside a bearing's coefficient table (no ``clamp``), a
                           fluid-film bearing with no film equilibrium at its shaft's
                           speed (zero speed, or a load beyond its capacity), or a
                           frequency-dependent element at a harmonic's frequency
``NON_FINITE``         8   the result holds NaN or inf
``BLOCK_UNCHECKED``   16   a block solve failed its check and was NOT redone (only from
                           ``linear_solve`` / ``BlockTridiagonal`` used on their own)
==================  =====  ===========================================================

``FAILED`` is the mask of the error bits: a result whose status has any of them set is not
trustworthy. Public entry points take ``throw=True`` (raise on the host, naming the speeds) or
``throw=False`` (return the status with the result; usable under ``jit``, ``vmap``, ``grad``).
"""

from __future__ import annotations

from collections.abc import Sequence

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

OK = 0
REFINED_DENSE = 1
NEAR_SINGULAR = 2
OUT_OF_TABLE = 4
NON_FINITE = 8
BLOCK_UNCHECKED = 16
#: The bits that make a result untrustworthy.
FAILED = NEAR_SINGULAR | OUT_OF_TABLE | NON_FINITE | BLOCK_UNCHECKED

_NAMES = {
    REFINED_DENSE: "refined dense",
    NEAR_SINGULAR: "near-singular",
    OUT_OF_TABLE: "outside a bearing table",
    NON_FINITE: "non-finite",
    BLOCK_UNCHECKED: "block solve failed its check",
}


def flag(condition: jax.Array, code: int) -> jax.Array:
    """``code`` where ``condition`` holds, else 0 (int32, traceable)."""
    return jnp.where(condition, jnp.int32(code), jnp.int32(0))


def reduce(status: jax.Array, axis: int | Sequence[int] | None = None) -> jax.Array:
    """Bitwise or of status codes along ``axis`` (all axes by default)."""
    status = jnp.asarray(status, dtype=jnp.int32)
    return jax.lax.reduce(
        status,
        jnp.int32(0),
        jax.lax.bitwise_or,
        tuple(range(status.ndim)) if axis is None else tuple(np.atleast_1d(axis) % status.ndim),
    )


def failed(status: ArrayLike) -> jax.Array:
    """True where a status has an error bit (``FAILED``) set."""
    return (jnp.asarray(status, dtype=jnp.int32) & FAILED) != 0


def describe(code: int) -> str:
    """Words for one (concrete) status code, e.g. ``"near-singular, non-finite"``."""
    code = int(code)
    if code == OK:
        return "ok"
    return ", ".join(name for bit, name in _NAMES.items() if code & bit)


class SingularResponseError(ValueError):
    """The dynamic stiffness is singular or nearly so at some speeds (an undamped resonance),
    or the result is otherwise untrustworthy (non-finite element coefficients: a speed outside
    a bearing table, a fluid film beyond its capacity; a non-finite result)."""


def raise_if_failed(
    owner: str,
    status: ArrayLike,
    speeds: ArrayLike,
    *,
    tol: float,
    harmonics: tuple[tuple[str, float], ...] | None = None,
    error_estimate: ArrayLike | None = None,
    pivot_ratio: ArrayLike | None = None,
) -> None:
    """Host side: raise ``SingularResponseError`` naming the speeds whose status failed.

    ``status``: concrete (n_speeds,) or (n_speeds, n_h) codes; ``harmonics``: (shaft name,
    |speed ratio|) per harmonic; ``error_estimate``, ``pivot_ratio``: shaped like ``status``.
    """
    code = np.asarray(status, dtype=np.int64)
    if code.ndim == 1:
        code = code[:, None]
    bad = (code & FAILED) != 0
    if not np.any(bad):
        return
    si, hi = np.nonzero(bad)
    sp = np.broadcast_to(np.asarray(speeds, dtype=np.float64), (code.shape[0],))
    err = None if error_estimate is None else np.asarray(error_estimate).reshape(code.shape)
    piv = None if pivot_ratio is None else np.asarray(pivot_ratio).reshape(code.shape)
    lines = []
    for i, h in list(zip(si, hi, strict=True))[:8]:
        text = f"  speed {sp[i]:.9g} rad/s ({sp[i] * 30 / np.pi:.9g} rpm)"
        if harmonics is not None:
            name, ratio = harmonics[h]
            text += f", harmonic of shaft {name!r} (frequency {ratio * sp[i]:.9g} rad/s)"
        text += f": {describe(code[i, h])}"
        if err is not None:
            text += f", estimated relative error {err[i, h]:.2e}"
        if piv is not None:
            text += f", pivot ratio {piv[i, h]:.2e}"
        lines.append(text)
    more = f"\n  ... and {len(si) - 8} more" if len(si) > 8 else ""
    any_code = int(np.bitwise_or.reduce(code[bad]))
    hints = []
    if any_code & (NEAR_SINGULAR | BLOCK_UNCHECKED):
        hints.append(
            f"The amplitudes there are not accurate to the requested {tol:.1e} (singular_tol). "
            "Add damping (bearings or mesh), support every shaft, or move the grid off the "
            "resonance."
        )
    if any_code & OUT_OF_TABLE:
        hints.append(
            "An element's coefficients are not finite there (the status does not say which "
            "element): a speed outside a bearing's coefficient table (extend the table or build "
            "the bearing with clamp=True), a fluid-film bearing whose film has no equilibrium at "
            "its shaft's speed (zero speed, or a load beyond its capacity: start the grid higher "
            "or raise the capacity), or a frequency-dependent element outside its table at a "
            "harmonic's frequency."
        )
    hints.append("Pass throw=False (formerly check=False) to get the raw numbers and their status.")
    raise SingularResponseError(
        f"{owner}: the dynamic stiffness is singular or nearly singular (an undamped resonance "
        f"on the speed grid, or a free body with no support), or the result is not finite, at "
        f"{len(si)} (speed, harmonic) pair(s):\n" + "\n".join(lines) + more + "\n" + " ".join(hints)
    )
