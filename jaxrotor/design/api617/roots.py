"""The Illinois method on many brackets at once (host loop, one batched evaluation per
iteration): the crossings of the mode tracking, ``Q_0`` of Level I and the intersections of
the UCS map."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike


def illinois(
    g: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]],
    a: ArrayLike,
    b: ArrayLike,
    fa: ArrayLike,
    fb: ArrayLike,
    xtol: float,
    max_iter: int = 60,
) -> tuple[np.ndarray, float]:
    """Refine every bracket ``[a, b]`` (``f(a) fa``, ``f(b) = fb`` of opposite signs) by the
    Illinois method until it is ``xtol`` relative to ``|b|`` wide or ``f`` vanishes there;
    ``g(points, index) -> (f, err)`` evaluates the live brackets ``index`` at ``points``.

    Returns ``(roots, worst)``: the last iterates and the largest ``err`` that ``g`` reported.
    """
    a, b, fa, fb = (np.array(x, dtype=np.float64) for x in (a, b, fa, fb))
    worst = 0.0
    done = (fb == 0) | (np.abs(b - a) <= xtol * np.abs(b))
    for _ in range(max_iter):
        live = np.flatnonzero(~done)
        if live.size == 0:
            break
        al, bl, fal, fbl = a[live], b[live], fa[live], fb[live]
        c = np.clip(bl - fbl * (bl - al) / (fbl - fal), np.minimum(al, bl), np.maximum(al, bl))
        fc, err = g(c, live)
        worst = max(worst, float(np.max(err)))
        flip = np.sign(fc) * np.sign(fbl) < 0
        a[live] = np.where(flip, bl, al)
        fa[live] = np.where(flip, fbl, 0.5 * fal)
        b[live], fb[live] = c, fc
        done[live] = (fc == 0) | (np.abs(b[live] - a[live]) <= xtol * np.abs(b[live]))
    return b, worst
