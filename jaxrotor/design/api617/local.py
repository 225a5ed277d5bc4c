r"""The unbalance response on local speed grids (around the peaks that the API checks read),
and the largest value of a sampled response curve.

``Sweep`` holds what every response evaluation of one analysis shares: the stacked case
systems, the test-unbalance forces and harmonic ratios of every (case, set), the location DOFs
and the solver. ``evaluate`` computes every location on a list of local grids in one batch of
``response.amplitudes_at`` (one compiled shape for every evaluation of the analysis, the
global grid's included).

The largest responses that the vibration limit and the clearance check read are grid maxima
zoomed twice (``zoom_maxima``: ``N_ZOOM`` speeds across the two grid intervals of the maximum,
then across two of those) and refined by the vertex of the parabola through the three largest
samples (``standards.parabola_vertex``), so that a sharp peak between grid points is not
underestimated.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ...model.system import System
from ...solve import status as st
from .. import standards
from . import response

if TYPE_CHECKING:
    from .spec import Api617Spec

#: Points of each zoom grid of ``zoom_maxima``.
N_ZOOM = 17


class Sweep(NamedTuple):
    """What the response evaluations of one analysis share (host arrays)."""

    stacked: System  #: the case systems stacked (``cases.stack_cases``)
    forces: np.ndarray  #: (n_cases, n_sets, n_dof) test-unbalance force per unit w^2
    set_ratio: np.ndarray  #: (n_cases, n_sets) |speed ratio| of each set's shaft
    dofs: np.ndarray  #: (n_loc, 2) u, v indices of the locations
    solver: str  #: "block" or "dense"


def largest(x: np.ndarray, y: np.ndarray, idx: np.ndarray) -> tuple[float, float]:
    """Largest value of the sampled curve over the contiguous grid indices ``idx``: the
    parabola vertex where it is a local maximum inside them, else the sample."""
    k = int(idx[np.argmax(y[idx])])
    if idx[0] < k < idx[-1]:
        return standards.parabola_vertex(x, y, k)
    return float(x[k]), float(y[k])


def largest_in(
    grid: np.ndarray,
    curve: np.ndarray,
    locals_: Iterable[tuple[np.ndarray, np.ndarray]],
    lo: float,
    hi: float,
) -> tuple[float, float]:
    """``(speed, value)`` of the largest response over [lo, hi]: the largest of the global
    grid's and of the local grids' (``locals_``: ``(x, y)`` curves that resolve peaks)."""
    best = largest(grid, curve, np.flatnonzero((grid >= lo) & (grid <= hi)))
    for x, y in locals_:
        idx = np.flatnonzero((x >= lo) & (x <= hi))
        if idx.size:
            cand = largest(x, y, idx)
            if cand[1] > best[1]:
                best = cand
    return best


def evaluate(
    sweep: Sweep, groups: Sequence[tuple[int, int, np.ndarray]], n: int, what: str
) -> list[np.ndarray]:
    """All locations on the local grids ``groups = [(case, set, speeds (n,))]``: one batch of
    ``response.amplitudes_at`` (its one compiled shape); ValueError naming ``what`` if a solve
    fails."""
    case = np.repeat([g[0] for g in groups], n)
    sets = np.repeat([g[1] for g in groups], n)
    pts = np.concatenate([g[2] for g in groups])
    a, code = response.amplitudes_at(
        sweep.stacked, case, sets, pts, sweep.forces, sweep.set_ratio, sweep.dofs, sweep.solver
    )
    if np.any(st.failed(code)):
        raise ValueError(
            f"api617: a response solve failed on the local grid of {what} at driver speeds "
            f"{pts[st.failed(code)][:4].tolist()} rad/s (status {int(np.max(code))})."
        )
    return [a[t * n : (t + 1) * n] for t in range(len(groups))]


def zoom_targets(
    spec: Api617Spec,
    grid: np.ndarray,
    amp: np.ndarray,
    per_case: Sequence[Sequence[Any]],
    n_p: int,
) -> list[tuple[int, int, float, float]]:
    """``[(case, set, lo, hi)]``: the brackets of the interior grid maxima that the limits and
    the clearance check read (``zoom_maxima``)."""
    n_loc = amp.shape[-1]
    wanted = []
    for k, mine in enumerate(per_case):
        for j, _ in enumerate(mine):
            idx = set()
            for loc in range(n_loc):
                lo, hi = (spec.min_speed, spec.max_speed) if loc < n_p else (0.0, spec.trip_speed)
                rng = np.flatnonzero((grid >= lo) & (grid <= hi))
                i = int(rng[np.argmax(amp[k, j, rng, loc])])
                if rng[0] < i < rng[-1]:
                    idx.add(i)
            wanted += [(k, j, grid[i - 1], grid[i + 1]) for i in sorted(idx)]
    return wanted


def zoom_maxima(sweep: Sweep, wanted: Sequence[tuple[int, int, float, float]]) -> dict:
    """Local grids around the maxima that the limits and the clearance check read: for each
    (case, set), every interior grid maximum of a probe over [MAS, MCS] or of a clearance from 0
    to trip (``zoom_targets``) is zoomed twice (``N_ZOOM`` points across its two grid
    intervals, then across two of those), so that a sharp peak between grid points is not
    underestimated. Returns ``{(case, set): [(speeds, amplitudes (n, n_loc)), ...]}``."""
    out: dict = {}
    if not wanted:
        return out
    for _ in range(2):
        groups = [(k, j, np.linspace(a, b, N_ZOOM)) for k, j, a, b in wanted]
        curves = evaluate(sweep, groups, N_ZOOM, "a peak")
        nxt = []
        for (k, j, x), y in zip(groups, curves, strict=True):
            out.setdefault((k, j), []).append((x, y))
            i = int(np.argmax(y.max(axis=1)))  # zoom on the largest location's peak
            i = min(max(i, 1), N_ZOOM - 2)
            nxt.append((k, j, x[i - 1], x[i + 1]))
        wanted = nxt
    return out
