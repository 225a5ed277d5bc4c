"""Modal analysis: damped eigenvalues and mode shapes, Campbell data, critical speeds, torsion.

State space at driving speed Omega, with ``M = L L^T`` (Cholesky) and ``y = L^T q``::

    d/dt [y, y'] = [[0, I], [-L^-1 K L^-T, -L^-1 (C + G) L^-T]] [y, y']

Eigenvalues ``lambda = -zeta w_n + i w_d`` come in conjugate pairs; a mode is reported once, with
``w_d > 0``, and its shape ``phi = L^-T y`` is scaled so that its largest entry is 1 (real). The
free motion is ``q(t) = Re(phi e^{lambda t})``.

Labels, per mode:

* ``torsional_share``: share of the modal kinetic energy ``Re(phi^H M phi)`` in the twist DOFs
  ``theta_z`` (M has no lateral-torsional coupling, so shares add to 1); a mode is "torsional"
  when the share exceeds 0.5, "lateral" otherwise.
* ``forward_share``: at each node the lateral motion ``(U, V)`` splits into a forward circle
  ``|U + iV|/2`` (turning from +X to +Y) and a backward circle ``|U - iV|/2``. Forward and
  backward are judged against each node's own shaft spin (a counter-rotating driven shaft whirls
  forward when it turns about -Z). ``forward_share`` = forward energy / (forward + backward);
  ``whirl`` = +1 (forward) if it exceeds 0.5, -1 otherwise.

Reference: Friswell, Penny, Garvey & Lees, "Dynamics of Rotating Machines", CUP 2010, ch. 3 and 6.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .assembly import assemble_unjitted, check_speed_range
from .system import DOFS_PER_NODE, System


class Modes(NamedTuple):
    """Modes at one speed, ordered by damped natural frequency (ascending).

    Attributes:
      eigenvalues: complex (n,) ``lambda`` (1/s).
      frequencies: damped natural frequencies ``Im(lambda)`` (rad/s).
      natural_frequencies: undamped natural frequencies ``|lambda|`` (rad/s).
      damping_ratios: ``-Re(lambda)/|lambda|``.
      log_decrements: ``2 pi zeta / sqrt(1 - zeta^2)`` (API 684 stability measure).
      shapes: complex (n_dof, n) mode shapes, columns scaled to a largest entry of 1.
      torsional_share: (n,) kinetic-energy share in theta_z DOFs.
      forward_share: (n,) share of the lateral motion whirling forward (own-shaft sense).
      whirl: (n,) +1 forward, -1 backward.
    """

    eigenvalues: np.ndarray
    frequencies: np.ndarray
    natural_frequencies: np.ndarray
    damping_ratios: np.ndarray
    log_decrements: np.ndarray
    shapes: np.ndarray
    torsional_share: np.ndarray
    forward_share: np.ndarray
    whirl: np.ndarray

    @property
    def kinds(self) -> list[str]:
        """'torsional' or 'lateral' for each mode."""
        return ["torsional" if s > 0.5 else "lateral" for s in self.torsional_share]

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.frequencies / (2 * np.pi)


def _spin_per_dof(system: System) -> np.ndarray:
    spin = np.repeat(np.array(system.topology.spin, dtype=np.float64),
                     np.array(system.topology.n_nodes))
    return spin


def _eig_one(system: System, speed, damped: bool, with_shapes: bool):
    """Eigen-decomposition at one speed (traced)."""
    mats = assemble_unjitted(system, speed)
    n = system.n_dof
    chol = jnp.linalg.cholesky(mats.M)
    solve = lambda b: jax.scipy.linalg.solve_triangular(chol, b, lower=True)  # noqa: E731
    kt = solve(solve(mats.K).T).T
    cg = mats.G + (mats.C if damped else 0.0 * mats.C)
    ct = solve(solve(cg).T).T
    a = jnp.block([[jnp.zeros((n, n)), jnp.eye(n)], [-kt, -ct]])
    lam, vec = jnp.linalg.eig(a)
    # one of each conjugate pair: the n eigenvalues with the largest imaginary part
    order = jnp.argsort(-lam.imag)[:n]
    lam, y = lam[order], vec[:n, order]
    phi = jax.scipy.linalg.solve_triangular(chol.T.astype(y.dtype), y, lower=False)
    energy = jnp.real(jnp.conj(phi) * (mats.M.astype(phi.dtype) @ phi))  # (n_dof, n)
    is_tz = np.tile(np.arange(DOFS_PER_NODE) == 4, n // DOFS_PER_NODE)
    tors = energy[is_tz].sum(0) / energy.sum(0)
    uu = phi[0::DOFS_PER_NODE]
    vv = phi[1::DOFS_PER_NODE]
    fwd = jnp.abs(uu + 1j * vv) ** 2
    bwd = jnp.abs(uu - 1j * vv) ** 2
    spin = jnp.asarray(_spin_per_dof(system))[:, None]
    own_fwd = jnp.where(spin > 0, fwd, bwd).sum(0)
    own_bwd = jnp.where(spin > 0, bwd, fwd).sum(0)
    fshare = own_fwd / jnp.maximum(own_fwd + own_bwd, 1e-300)
    return lam, (phi if with_shapes else None), tors, fshare


_eig_jit = jax.jit(_eig_one, static_argnames=("damped", "with_shapes"))


def _sweep(system, speeds, damped):
    return jax.lax.map(lambda s: _eig_one(system, s, damped, False), speeds)


_sweep_jit = jax.jit(_sweep, static_argnames=("damped",))


def _select(lam, tors, fshare, phi=None, *, n_modes=None, min_frequency=None):
    """Drop rigid-body and overdamped roots, sort by frequency, keep n_modes."""
    lam = np.asarray(lam)
    scale = max(np.max(np.abs(lam)), 1.0)
    tol = 1e-7 * scale if min_frequency is None else min_frequency
    keep = np.flatnonzero(lam.imag > tol)
    keep = keep[np.argsort(lam.imag[keep], kind="stable")]
    if n_modes is not None:
        keep = keep[:n_modes]
    return keep


def _modes_from(lam, phi, tors, fshare, keep) -> Modes:
    lam = np.asarray(lam)[keep]
    wn = np.abs(lam)
    zeta = -lam.real / wn
    shapes = None
    if phi is not None:
        shapes = np.asarray(phi)[:, keep]
        big = np.argmax(np.abs(shapes), axis=0)
        shapes = shapes / shapes[big, np.arange(shapes.shape[1])]
    fs = np.asarray(fshare)[keep]
    return Modes(
        eigenvalues=lam,
        frequencies=lam.imag,
        natural_frequencies=wn,
        damping_ratios=zeta,
        log_decrements=2 * np.pi * zeta / np.sqrt(np.clip(1 - zeta**2, 1e-300, None)),
        shapes=shapes,
        torsional_share=np.asarray(tors)[keep],
        forward_share=fs,
        whirl=np.where(fs > 0.5, 1, -1),
    )


def modal(system: System, speed=0.0, *, n_modes: int | None = None, damped: bool = True,
          min_frequency: float | None = None) -> Modes:
    """Damped (or undamped, ``damped=False``: C dropped, gyroscopics kept) modes at a speed.

    Rigid-body and overdamped roots (no oscillation, ``Im(lambda) <= min_frequency`` rad/s) are
    dropped; by default the threshold is 1e-7 of the largest eigenvalue magnitude.
    """
    check_speed_range(system, speed)
    lam, phi, tors, fshare = _eig_jit(system, jnp.asarray(speed, jnp.float64), damped=damped,
                                      with_shapes=True)
    keep = _select(lam, tors, fshare, n_modes=n_modes, min_frequency=min_frequency)
    return _modes_from(lam, phi, tors, fshare, keep)


class Campbell(NamedTuple):
    """Campbell data: modes tracked by frequency order at each speed.

    Arrays have shape (n_speeds, n_modes); entries are NaN where a speed has fewer modes than
    ``n_modes`` above the rigid-body threshold. ``speeds`` are driving speeds (rad/s) and
    ``speed_ratios`` the signed shaft ratios, so shaft s runs at ``|speed_ratios[s]| speeds``.
    """

    speeds: np.ndarray
    frequencies: np.ndarray
    damping_ratios: np.ndarray
    log_decrements: np.ndarray
    torsional_share: np.ndarray
    forward_share: np.ndarray
    whirl: np.ndarray
    speed_ratios: np.ndarray


def campbell(system: System, speeds, *, n_modes: int = 12, damped: bool = True,
             min_frequency: float | None = None) -> Campbell:
    """Modes over a grid of driving speeds (rad/s), compiled once, mapped over the grid."""
    speeds = np.atleast_1d(np.asarray(speeds, dtype=np.float64))
    check_speed_range(system, speeds)
    lam, _, tors, fshare = _sweep_jit(system, jnp.asarray(speeds), damped=damped)
    shape = (speeds.size, n_modes)
    out = {k: np.full(shape, np.nan) for k in ("f", "z", "d", "t", "fs")}
    whirl = np.zeros(shape, dtype=int)
    for i in range(speeds.size):
        keep = _select(lam[i], tors[i], fshare[i], n_modes=n_modes, min_frequency=min_frequency)
        m = _modes_from(lam[i], None, tors[i], fshare[i], keep)
        k = len(keep)
        out["f"][i, :k], out["z"][i, :k], out["d"][i, :k] = (
            m.frequencies, m.damping_ratios, m.log_decrements)
        out["t"][i, :k], out["fs"][i, :k], whirl[i, :k] = (
            m.torsional_share, m.forward_share, m.whirl)
    return Campbell(speeds, out["f"], out["z"], out["d"], out["t"], out["fs"], whirl,
                    np.asarray(system.speed_ratios()))


class CriticalSpeed(NamedTuple):
    """An undamped critical speed: driving speed where a natural frequency meets a 1x line."""

    speed: float  # driving speed (rad/s)
    shaft: str  # whose 1x excitation line is crossed
    shaft_speed: float  # that shaft's speed (rad/s) = natural frequency
    mode: int  # mode index (frequency order) at the crossing
    whirl: int  # +1 forward, -1 backward
    torsional_share: float


def critical_speeds(system: System, speed_range, *, n_grid: int = 200, n_modes: int = 12,
                    shafts: tuple[str, ...] | None = None, refine: int = 4) -> list[CriticalSpeed]:
    """Undamped critical speeds in ``speed_range = (lo, hi)`` (driving speed, rad/s).

    For each shaft s (default: all), the critical speeds are the driving speeds Omega at which an
    undamped natural frequency (gyroscopics and speed-dependent bearing stiffness included, damping
    dropped) equals that shaft's running frequency ``|r_s| Omega`` (the intersections of the
    Campbell diagram with the shaft's 1x line). Found by a grid search on the frequency-ordered
    branches, refined by secant steps with fresh eigen-solves.
    """
    lo, hi = (float(x) for x in speed_range)
    if not 0 <= lo < hi:
        raise ValueError(f"critical_speeds: speed_range must be (lo, hi) with 0 <= lo < hi, "
                         f"got {speed_range}.")
    grid = np.linspace(lo, hi, n_grid)
    camp = campbell(system, grid, n_modes=n_modes, damped=False)
    ratios = np.abs(camp.speed_ratios)
    names = [s.name for s in system.shafts]
    chosen = names if shafts is None else list(shafts)
    found: list[CriticalSpeed] = []
    for name in chosen:
        r = ratios[system.shaft_index(name)]
        g = camp.frequencies - r * grid[:, None]
        for j in range(n_modes):
            gj = g[:, j]
            for i in np.flatnonzero((np.sign(gj[:-1]) * np.sign(gj[1:]) < 0)):
                a, b, fa, fb = grid[i], grid[i + 1], gj[i], gj[i + 1]
                x = a - fa * (b - a) / (fb - fa)
                for _ in range(refine):
                    fx = _branch(system, x, j, n_modes) - r * x
                    if not np.isfinite(fx) or fx == 0:
                        break
                    if np.sign(fx) == np.sign(fa):
                        a, fa = x, fx
                    else:
                        b, fb = x, fx
                    x = a - fa * (b - a) / (fb - fa)
                m = modal(system, x, n_modes=n_modes, damped=False)
                found.append(CriticalSpeed(float(x), name, float(r * x), j, int(m.whirl[j]),
                                           float(m.torsional_share[j])))
    return sorted(found, key=lambda c: c.speed)


def _branch(system, speed, j, n_modes):
    m = modal(system, speed, n_modes=n_modes, damped=False)
    return m.frequencies[j] if j < len(m.frequencies) else np.nan


def torsional_frequencies(system: System, speed=0.0, *, n_modes: int = 4,
                          lateral: str = "coupled") -> np.ndarray:
    """Torsional natural frequencies (rad/s) of the train, lowest first.

    ``lateral="coupled"``: undamped modes of the full lateral-torsional model whose kinetic
    energy is mostly torsional (torsional share > 0.5). ``lateral="fixed"``: the pure torsional
    model (only theta_z DOFs kept, gear centres fixed), as in a classical torsional analysis.
    """
    if lateral == "coupled":
        m = modal(system, speed, damped=False)
        f = m.natural_frequencies[m.torsional_share > 0.5]
        return f[:n_modes]
    if lateral != "fixed":
        raise ValueError(f"torsional_frequencies: lateral must be 'coupled' or 'fixed', got "
                         f"{lateral!r}.")
    check_speed_range(system, speed)
    w = np.sqrt(np.clip(_torsion_only(system, jnp.asarray(speed, jnp.float64)), 0, None))
    w = np.sort(np.asarray(w))
    w = w[w > 1e-6 * max(w.max(), 1.0)]
    return w[:n_modes]


@jax.jit
def _torsion_only(system, speed):
    mats = assemble_unjitted(system, speed)
    tz = np.flatnonzero(np.tile(np.arange(DOFS_PER_NODE) == 4, system.n_dof // DOFS_PER_NODE))
    m, k = mats.M[np.ix_(tz, tz)], mats.K[np.ix_(tz, tz)]
    chol = jnp.linalg.cholesky(m)
    solve = lambda b: jax.scipy.linalg.solve_triangular(chol, b, lower=True)  # noqa: E731
    kt = solve(solve(k).T).T
    return jnp.linalg.eigvalsh(0.5 * (kt + kt.T))
