r"""Undamped critical speed map (API 684 "UCS map"): the first critical speeds of a shaft against
its support stiffness, with the bearings' stiffness curves over the speed range and the
critical speeds and mode shapes where they meet.

The map. Each support (bearing) is an isotropic spring of stiffness ``k`` (no damping, no
cross-coupling, the same at every support), the rotor does not spin (no gyroscopics), so the
two bending planes decouple and are equal: the map solves ONE plane, the ``(u, theta_y)`` DOFs
of the shaft's nodes, with the shaft elements and the disks on that shaft (gear meshes,
inter-shaft bearings and the other bearings — seals — left out, as in API 684 and ROSS's
``run_ucs``)::

    (K_p + k E) phi = w^2 M_p phi,       E = sum over supports e_u e_u^T

With ``M_p = L L^T`` (Cholesky) this is the symmetric problem ``(A_0 + k B) y = w^2 y``,
``A_0 = L^-1 K_p L^-T``, ``B = L^-1 E L^-T``, ``phi = L^-T y``, solved by ``jnp.linalg.eigh``
``vmap``-ed over the whole stiffness grid: one compiled call. Error: ``eigh`` is backward
stable, so each ``w^2`` errs by at most ``~ n eps ||A_0 + k B||_2`` (absolute), i.e. the
relative error of a frequency ``w`` is ``~ n eps w_max^2 / (2 w^2)`` with ``w_max`` the highest
frequency of the discretised plane.

Limits. ``k -> infinity``: the supports become pins (``pinned_frequencies``, the same problem
with the support DOFs removed; for a uniform beam the pinned-pinned frequencies). ``k -> 0``:
the two lowest frequencies tend to the rigid-body bounce and rock on the springs.

Intersections. A bearing's ``kxx(Omega)`` (``kyy``) over the shaft speed ``Omega`` (linear
interpolation of its table, as the bearing element) crosses a map branch ``w_j(k)`` where
``w_j(k_b(Omega)) = Omega``: the undamped critical speed of mode j on that bearing (in the x
or y plane). Sign changes of ``w_j(k_b(Omega)) - Omega`` on a grid bracket them; all brackets
are refined together by the Illinois method (as ``jaxrotor.critical_speeds``), each iteration
one batched eigen-solve, to ``1e-12`` relative. Every support is set to the crossing
stiffness, as in the map (a map with unequal bearings is an approximation; the critical speeds
of the model itself are ``jaxrotor.critical_speeds``). The mode shape there (deflection ``u`` at
the nodes, largest entry +1) is returned with it.

Multi-shaft trains: one map per shaft, on that shaft's own speed (its bearings' tables refer to
it). Example (a uniform shaft on two supports)::

    >>> import numpy as np, jaxrotor as jr
    >>> from jaxrotor.design.api617 import ucs_map
    >>> shaft = jr.Shaft("s", lengths=[0.1] * 10, outer_diameters=[0.1] * 10)
    >>> sys = jr.System(shafts=[shaft], bearings=[jr.Bearing("s", n, kxx=1e8, kyy=1e8)
    ...                                           for n in (0, 10)])
    >>> m = ucs_map(sys, "s", stiffness=(1e6, 1e9), n_stiffness=4, n_modes=2,
    ...             speed_range=(10.0, 3000.0))
    >>> m.frequencies.shape, [(x.mode, round(x.speed, 1)) for x in m.intersections]
    ((4, 2), [(0, 1040.6), (1, 2736.3)])
"""

from __future__ import annotations

from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import scipy.linalg

from ... import dofs
from ...assembly import assemble
from ...model.system import System
from ...solve.grid import grid_bucket
from .roots import illinois

#: The (u, theta_y) bending plane of a node, in the node's DOF layout.
PLANE = (dofs.ALIASES["u"], dofs.ALIASES["theta_y"])
#: Relative bracket width at which the intersections stop (Illinois).
XTOL = 1e-12
#: Smallest ratio of the lightest to the heaviest nodal mass of a map: below it the relative
#: error of a low frequency, ``~ n eps w_max^2 / w^2``, exceeds 1e-4 (module docstring).
MASS_RATIO_MIN = 1e-10


class BearingCurve(NamedTuple):
    """A bearing's direct stiffness over the shaft speed range of the map."""

    bearing: int  #: index in ``System.bearings``
    node: int
    coefficient: str  #: "kxx" or "kyy"
    speeds: np.ndarray  #: shaft speeds (rad/s)
    stiffness: np.ndarray  #: N/m


class Intersection(NamedTuple):
    """Where a map branch meets a bearing curve: an undamped critical speed of that bearing."""

    mode: int  #: map branch (0 = lowest frequency)
    bearing: int
    coefficient: str
    stiffness: float  #: N/m
    speed: float  #: shaft speed = natural frequency (rad/s)
    positions: np.ndarray  #: node positions along the shaft (m)
    shape: np.ndarray  #: deflection u at the nodes, largest entry +1


class UCSMap(NamedTuple):
    """Undamped critical speed map of one shaft (see the module docstring)."""

    shaft: str
    stiffness: np.ndarray  #: (n_k,) support stiffness (N/m), log-spaced
    frequencies: np.ndarray  #: (n_k, n_modes) natural frequencies (rad/s)
    supports: tuple[int, ...]  #: indices of the support bearings in ``System.bearings``
    support_nodes: tuple[int, ...]
    curves: tuple[BearingCurve, ...]
    intersections: tuple[Intersection, ...]
    pinned: np.ndarray  #: (n_modes,) frequencies on pinned (rigid) supports (rad/s)
    positions: np.ndarray = np.zeros(0)  #: node positions along the shaft (m)


class Plane(NamedTuple):
    """The symmetric map problem ``(A0 + k B) y = w^2 y`` of one shaft (numpy)."""

    A0: np.ndarray
    B: np.ndarray
    L: np.ndarray  #: Cholesky factor of M_p
    K: np.ndarray  #: K_p (free-free)
    M: np.ndarray  #: M_p
    support_rows: np.ndarray  #: rows of the support u DOFs in the plane vector
    positions: np.ndarray


def default_supports(system: System, shaft: str) -> tuple[int, ...]:
    """The bearings of ``shaft`` that act as supports in the map: those whose largest direct
    stiffness (over their table) is at least 1 % of the stiffest bearing's on the shaft, so
    that seals and other light elements drop out."""
    idx = [i for i, b in enumerate(system.bearings) if b.shaft == shaft]
    if not idx:
        raise ValueError(f"ucs_map: shaft {shaft!r} has no bearings to act as supports.")
    k = np.array(
        [
            max(np.max(np.abs(system.bearings[i].kxx)), np.max(np.abs(system.bearings[i].kyy)))
            for i in idx
        ]
    )
    return tuple(i for i, ki in zip(idx, k, strict=True) if ki >= 0.01 * k.max())


def plane_problem(system: System, shaft: str, supports: tuple[int, ...]) -> Plane:
    """The one-plane map problem of ``shaft``: its elements and disks at rest, free-free."""
    i = system.shaft_index(shaft)
    sub = System(
        shafts=[system.shafts[i]],
        disks=[d for d in system.disks if d.shaft == shaft],
    )
    mats = assemble(sub, 0.0)
    n_nodes = sub.shaft_nodes(shaft)
    rows = np.array([sub.dof(shaft, n, d) for n in range(n_nodes) for d in PLANE])
    other = np.setdiff1d(np.arange(sub.n_dof), rows)
    M, K = np.asarray(mats.M), np.asarray(mats.K)
    for name, A in (("mass", M), ("stiffness", K)):
        if np.any(A[np.ix_(rows, other)] != 0):
            raise ValueError(
                f"ucs_map: the {name} matrix of shaft {shaft!r} couples the (u, theta_y) plane "
                f"to the other DOFs at rest; the map needs an axisymmetric rotor."
            )
    Mp, Kp = M[np.ix_(rows, rows)], K[np.ix_(rows, rows)]
    d = np.diag(Mp)[0::2]  # the translational masses of the nodes
    if not np.min(d) > MASS_RATIO_MIN * np.max(d):
        raise ValueError(
            f"ucs_map: shaft {shaft!r} has nodes with (almost) no mass (smallest/largest nodal "
            f"mass {np.min(d) / np.max(d):.2g} < {MASS_RATIO_MIN:g}); the map's eigen-solve "
            f"would lose every digit of the low frequencies. Give the shaft a real density."
        )
    L = np.linalg.cholesky(Mp)
    nodes = [system.bearings[j].node for j in supports]
    E = np.zeros_like(Kp)
    support_rows = np.array([2 * n for n in nodes])
    np.add.at(E, (support_rows, support_rows), 1.0)
    solve = partial(scipy.linalg.solve_triangular, L, lower=True)
    A0 = solve(solve(Kp).T).T
    B = solve(solve(E).T).T
    A0, B = 0.5 * (A0 + A0.T), 0.5 * (B + B.T)
    return Plane(A0, B, L, Kp, Mp, support_rows, system.shafts[i].node_positions())


@partial(jax.jit, static_argnames=("n_modes", "vectors"))
def _eig_grid(A0, B, ks, n_modes: int, vectors: bool):
    """``eigh(A0 + k B)`` for every k (vmapped): the n_modes lowest w (rad/s) and, if asked,
    their vectors y."""

    def one(k):
        a = A0 + k * B
        if vectors:
            lam, y = jnp.linalg.eigh(a)
            return jnp.sqrt(jnp.maximum(lam[:n_modes], 0.0)), y[:, :n_modes]
        lam = jnp.linalg.eigvalsh(a)
        return jnp.sqrt(jnp.maximum(lam[:n_modes], 0.0)), None

    return jax.vmap(one)(ks)


def frequencies(plane: Plane, ks: np.ndarray, n_modes: int) -> np.ndarray:
    """The n_modes lowest natural frequencies (rad/s) at each support stiffness, (len(ks),
    n_modes); the stiffnesses are padded to a bucket size so few shapes compile."""
    ks = np.asarray(ks, dtype=np.float64)
    n = ks.size
    padded = np.concatenate([ks, np.full(grid_bucket(n) - n, ks[-1])])
    w, _ = _eig_grid(plane.A0, plane.B, jax.device_put(padded), n_modes, False)
    return np.asarray(w)[:n]


def mode_shape(plane: Plane, k: float, mode: int, n_modes: int) -> np.ndarray:
    """Deflection ``u`` at the nodes of map branch ``mode`` at support stiffness k, largest
    entry +1."""
    _, y = _eig_grid(plane.A0, plane.B, jax.device_put(np.array([k])), n_modes, True)
    phi = scipy.linalg.solve_triangular(plane.L.T, np.asarray(y)[0][:, mode], lower=False)
    u = phi[0::2]
    big = u[np.argmax(np.abs(u))]
    return u / big


def pinned_frequencies(plane: Plane, n_modes: int) -> np.ndarray:
    """The lowest natural frequencies (rad/s) on pinned supports (the support u DOFs fixed):
    the limit of the map as k -> infinity (``scipy.linalg.eigh`` of the reduced pencil)."""
    keep = np.setdiff1d(np.arange(plane.K.shape[0]), plane.support_rows)
    ix = np.ix_(keep, keep)
    lam = scipy.linalg.eigh(plane.K[ix], plane.M[ix], eigvals_only=True)
    return np.sqrt(np.maximum(lam[:n_modes], 0.0))


def bearing_curves(
    system: System, supports: tuple[int, ...], speed_range: tuple[float, float], n: int = 64
) -> tuple[BearingCurve, ...]:
    """``kxx`` and ``kyy`` of each support bearing over the shaft ``speed_range`` (rad/s),
    within its table (unless it clamps); a curve equal to one already listed (``kyy`` equal to
    ``kxx``, or an identical bearing) is left out: it meets the map at the same points."""
    lo, hi = speed_range
    out = []
    for i in supports:
        b = system.bearings[i]
        if b.speeds is None:
            grid = np.linspace(lo, hi, n)
        else:
            t = np.asarray(b.speeds)
            a, z = (lo, hi) if b.clamp or b.extrapolate else (max(lo, t[0]), min(hi, t[-1]))
            if not a < z:
                continue
            grid = np.linspace(a, z, n)
        curves = {}
        for c in ("kxx", "kyy"):
            v = np.asarray(getattr(b, c), dtype=np.float64)
            k = np.full(grid.size, float(v)) if v.ndim == 0 else np.interp(grid, b.speeds, v)
            if c == "kyy" and np.array_equal(k, curves["kxx"]):
                continue
            curves[c] = k
            same = any(
                np.array_equal(grid, o.speeds) and np.array_equal(k, o.stiffness) for o in out
            )
            if np.all(k > 0) and not same:
                out.append(BearingCurve(i, b.node, c, grid, k))
    return tuple(out)


def _stiffness_at(curve: BearingCurve, speed: np.ndarray) -> np.ndarray:
    return np.interp(speed, curve.speeds, curve.stiffness)


def intersections(
    plane: Plane, curves: tuple[BearingCurve, ...], n_modes: int, max_iter: int = 60
) -> list[tuple[int, int, float, float]]:
    """``(curve index, mode, stiffness, speed)`` of every crossing ``w_j(k_b(Omega)) = Omega``
    (module docstring), refined together by the Illinois method."""
    if not curves:
        return []
    pts = np.concatenate([c.stiffness for c in curves])
    w = frequencies(plane, pts, n_modes)
    brackets = []  # (curve, mode, a, b, fa, fb)
    start = 0
    for ci, c in enumerate(curves):
        g = w[start : start + c.speeds.size] - c.speeds[:, None]
        start += c.speeds.size
        for j in range(n_modes):
            gj = g[:, j]
            for i in np.flatnonzero((gj[:-1] > 0) != (gj[1:] > 0)):
                brackets.append((ci, j, c.speeds[i], c.speeds[i + 1], gj[i], gj[i + 1]))
            for i in np.flatnonzero(gj == 0):
                brackets.append((ci, j, c.speeds[i], c.speeds[i], 0.0, 0.0))
    if not brackets:
        return []
    ci = np.array([b[0] for b in brackets])
    mode = np.array([b[1] for b in brackets])
    a, b, fa, fb = (np.array([x[k] for x in brackets], dtype=np.float64) for k in range(2, 6))

    def g(speeds, live):
        ks = np.array([_stiffness_at(curves[ci[i]], s) for i, s in zip(live, speeds, strict=True)])
        return frequencies(plane, ks, n_modes)[np.arange(live.size), mode[live]] - speeds

    b, _ = illinois(lambda c, live: (g(c, live), np.zeros(live.size)), a, b, fa, fb, XTOL, max_iter)
    out = []
    for i in range(ci.size):
        k = float(_stiffness_at(curves[ci[i]], b[i]))
        out.append((int(ci[i]), int(mode[i]), k, float(b[i])))
    return out


def ucs_map(
    system: System,
    shaft: str,
    *,
    stiffness: tuple[float, float] = (1e5, 1e10),
    n_stiffness: int = 60,
    n_modes: int = 4,
    supports: tuple[int, ...] | None = None,
    speed_range: tuple[float, float] | None = None,
    n_curve: int = 64,
) -> UCSMap:
    """The undamped critical speed map of ``shaft`` (module docstring).

    Args:
      system: the rotor train (only ``shaft``, its disks and its support bearings are used).
      shaft: the shaft's name.
      stiffness: (lo, hi) support stiffness range (N/m), log-spaced over ``n_stiffness`` points.
      n_modes: map branches (lowest natural frequencies).
      supports: indices of the support bearings in ``System.bearings`` (default
        ``default_supports``).
      speed_range: (lo, hi) shaft speeds (rad/s) of the bearing curves and intersections;
        ``None``: no curves.
    """
    lo, hi = (float(x) for x in stiffness)
    if not 0 < lo < hi:
        raise ValueError(f"ucs_map: stiffness must be (lo, hi) with 0 < lo < hi, got {stiffness}.")
    if n_stiffness < 2 or n_modes < 1:
        raise ValueError("ucs_map: need n_stiffness >= 2 and n_modes >= 1.")
    supports = default_supports(system, shaft) if supports is None else tuple(supports)
    for i in supports:
        if system.bearings[i].shaft != shaft:
            raise ValueError(f"ucs_map: bearing {i} is not on shaft {shaft!r}.")
    if not supports:
        raise ValueError(f"ucs_map: shaft {shaft!r} needs at least one support bearing.")
    plane = plane_problem(system, shaft, supports)
    n_modes = min(int(n_modes), plane.A0.shape[0])
    ks = np.logspace(np.log10(lo), np.log10(hi), int(n_stiffness))
    w = frequencies(plane, ks, n_modes)
    curves, found = (), []
    if speed_range is not None:
        curves = bearing_curves(system, supports, speed_range, n_curve)
        for ci, j, k, speed in intersections(plane, curves, n_modes):
            c = curves[ci]
            shape = mode_shape(plane, k, j, n_modes)
            found.append(
                Intersection(j, c.bearing, c.coefficient, k, speed, plane.positions, shape)
            )
    found.sort(key=lambda x: (x.speed, x.bearing, x.coefficient))
    return UCSMap(
        shaft=shaft,
        stiffness=ks,
        frequencies=w,
        supports=supports,
        support_nodes=tuple(system.bearings[i].node for i in supports),
        curves=curves,
        intersections=tuple(found),
        pinned=pinned_frequencies(plane, n_modes),
        positions=plane.positions,
    )
