"""A small exact simplex for the LP allocation (Bland's rule; no scipy at run time)."""

from __future__ import annotations

import numpy as np


def lp_max(c: np.ndarray, A: np.ndarray, b: np.ndarray, *, max_iter: int = 5000) -> np.ndarray:
    """max c.y s.t. A y <= b, y >= 0 (b >= 0, so y = 0 is a vertex): simplex on the active set.

    At a vertex the active rows B (n of them) satisfy G_B y = h_B; multipliers lambda solve
    G_B^T lambda = c. All lambda >= 0: optimal. Else drop the active row i with lambda_i < 0 and
    move along G_B d = -e_i (c.d = -lambda_i > 0) to the first blocking row (ratio test). Bland's
    rule (smallest row index for both choices) prevents cycling.
    """
    m, n = A.shape
    G = np.vstack([A, -np.eye(n)])
    h = np.concatenate([b, np.zeros(n)])
    basis = list(range(m, m + n))
    y = np.zeros(n)
    tol = 1e-12 * max(1.0, float(np.abs(c).max()))
    for _ in range(max_iter):
        gb = G[basis]
        lam = np.linalg.solve(gb.T, c)
        cand = [k for k in range(n) if lam[k] < -tol]
        if not cand:
            return y
        i = min(cand, key=lambda k: basis[k])
        e = np.zeros(n)
        e[i] = -1.0
        d = np.linalg.solve(gb, e)
        g = G @ d
        mask = g > 1e-12 * max(1.0, float(np.abs(d).max()))
        mask[basis] = False
        if not mask.any():
            raise ValueError(
                "permissible_unbalance: the problem is unbounded: some plane moves "
                "none of the probes (give it an upper bound, or add a probe on its "
                "shaft)."
            )
        slack = np.maximum(h - G @ y, 0.0)
        ratio = np.where(mask, slack / np.where(mask, g, 1.0), np.inf)
        t = ratio.min()
        r = int(np.flatnonzero(mask & (ratio <= t * (1 + 1e-12) + 1e-300))[0])
        y = np.maximum(y + t * d, 0.0)
        basis[i] = r
    raise RuntimeError("permissible_unbalance: the LP did not converge (cycling?); report this.")
