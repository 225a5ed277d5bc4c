"""The worst case over the unbalance angles, in closed form (derivation in the package
docstring, :mod:`jaxrotor.design.tolerance`): superposition of the planes, the support function
``h_j(phi)``, the worst-case peak-to-peak, the scale factor and the angles that attain it."""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from ...analysis import orbits
from .checks import as_angles, as_limits, as_magnitudes
from .influence import Influence


def superpose(influence: Influence, magnitudes: ArrayLike, angles: ArrayLike) -> jax.Array:
    """Orbit matrices per harmonic of every probe for unbalances ``U_j`` at angles ``alpha_j``.

    By linearity ``Z_k = sum_{j on shaft k} U_j e^{i sigma_j alpha_j} Z_j``; returns
    ``[Re Z_k, -Im Z_k]`` of shape (n_s, n_probes, n_harmonics, 2, 2) (harmonic k = shaft k), e.g.
    for :func:`jaxrotor.analysis.orbits.max_radius_multi` (the orbit's maximum radius at these
    angles).
    """
    u = as_magnitudes(influence, magnitudes)
    a = jnp.asarray(angles, dtype=jnp.float64)
    if a.shape != u.shape:
        raise ValueError(
            f"angles: expected shape {u.shape}, one angle (rad) per plane, got " f"{a.shape}."
        )
    harm = np.asarray(influence.harmonics)
    onehot = jnp.asarray(harm[:, None] == np.arange(harm.max() + 1)[None, :], jnp.float64)
    rot = u * jnp.exp(1j * jnp.asarray(influence.spins, jnp.float64) * a)
    zk = jnp.einsum("spjd,j,jk->spkd", influence.complex_amplitudes(), rot, onehot)
    return jnp.stack([zk.real, -zk.imag], axis=-1)


def _safe_norm(v):
    sq = jnp.sum(v * v, axis=-1)
    pos = sq > 0
    return jnp.where(pos, jnp.sqrt(jnp.where(pos, sq, 1.0)), 0.0)


def support(coefficients: ArrayLike, phi: ArrayLike) -> jax.Array:
    """h_j(phi) = |M_j^T u(phi)|: coefficients (..., P, 2, 2), phi (...,) -> (..., P)."""
    c, s = jnp.cos(phi)[..., None, None], jnp.sin(phi)[..., None, None]
    return _safe_norm(coefficients[..., 0, :] * c + coefficients[..., 1, :] * s)


@jax.jit
def _worst_pp_any(coefficients, magnitudes):
    return 2.0 * orbits.max_radius_multi(magnitudes[:, None, None] * coefficients)


@jax.jit
def _worst_pp_probe(coefficients, magnitudes, probe_angles):
    h = support(coefficients, jnp.broadcast_to(probe_angles, coefficients.shape[:2]))
    return 2.0 * jnp.sum(magnitudes * h, axis=-1)


def worst_case_peak_to_peak(
    influence: Influence, magnitudes: ArrayLike, *, probe_angles: ArrayLike | None = None
) -> jax.Array:
    """Worst case over all unbalance angles of each probe's peak-to-peak (m), (n_s, n_probes).

    ``2 max_phi sum_j U_j h_j(phi)`` (``probe_angles=None``: any probe orientation, ``2 R*``) or
    ``2 sum_j U_j h_j(phi_p)`` for radial probes at ``probe_angles`` (package docstring). Linear in
    the magnitudes (kg m, >= 0) for a fixed direction; differentiable (Danskin's theorem).
    """
    u = as_magnitudes(influence, magnitudes)
    a = as_angles(influence, probe_angles)
    if a is None:
        return _worst_pp_any(influence.coefficients, u)
    return _worst_pp_probe(influence.coefficients, u, a)


def scale_factor(
    influence: Influence,
    magnitudes: ArrayLike,
    limits: ArrayLike,
    *,
    probe_angles: ArrayLike | None = None,
) -> jax.Array:
    """Largest ``s`` such that ``s x magnitudes`` keeps every probe within ``limits`` (m p-p)
    for all angles and speeds: ``min_{Omega, p} L_p / worst_pp(magnitudes)`` (closed form)."""
    lim = as_limits(influence, limits)
    pp = worst_case_peak_to_peak(influence, magnitudes, probe_angles=probe_angles)
    return jnp.min(jnp.where(pp > 0, lim / jnp.where(pp > 0, pp, 1.0), jnp.inf))


class WorstCase(NamedTuple):
    """Unbalance angles that realise the worst case at one speed and probe (at t = 0)."""

    angles: np.ndarray  #: (n_planes,) unbalance angles alpha_j (rad)
    direction: float  #: phi* (rad): q(0) = (peak_to_peak / 2) (cos phi*, sin phi*)
    peak_to_peak: float  #: the worst-case p-p (m), = 2 |q(0)|


def worst_case_angles(
    influence: Influence,
    magnitudes: ArrayLike,
    speed_index: int,
    probe_index: int,
    *,
    probe_angle: float | None = None,
) -> WorstCase:
    """The angles ``alpha_j = -sigma_j arg(u*^T Z_j)`` that attain the worst case (package doc).

    ``probe_angle=None``: the worst direction phi* (grid of 4096 + golden-section refinement, to
    ~1e-15 relative in the value); otherwise the given probe direction.
    """
    u_mag = np.asarray(as_magnitudes(influence, magnitudes))
    z = np.asarray(influence.complex_amplitudes()[speed_index, probe_index])  # (P, 2)

    def f(phi):
        phi = np.asarray(phi, dtype=np.float64)
        proj = np.cos(phi)[..., None] * z[:, 0] + np.sin(phi)[..., None] * z[:, 1]
        return np.sum(u_mag * np.abs(proj), axis=-1)

    if probe_angle is None:
        n = 4096
        grid = np.arange(n) * np.pi / n
        k = int(np.argmax(f(grid)))
        lo, hi = grid[k] - np.pi / n, grid[k] + np.pi / n
        r = (math.sqrt(5.0) - 1.0) / 2.0
        for _ in range(80):  # golden section on the bracketing cells
            a, b = hi - r * (hi - lo), lo + r * (hi - lo)
            if f(a) >= f(b):
                hi = b
            else:
                lo = a
        phi = 0.5 * (lo + hi)
    else:
        phi = float(probe_angle)
    proj = np.cos(phi) * z[:, 0] + np.sin(phi) * z[:, 1]
    angles = -np.asarray(influence.spins, dtype=np.float64) * np.angle(proj)
    return WorstCase(angles, float(phi), float(2.0 * f(phi)))


def worst_directions(
    coefficients: np.ndarray, magnitudes: np.ndarray, n_grid: int = 256, n_iter: int = 60
) -> np.ndarray:
    """phi* maximising sum_j U_j |u^T Z_j| for every leading index: (..., P, 2, 2) -> (...).

    Grid on [0, pi) plus golden section on the two cells around the best grid point (numpy).
    """
    z = coefficients[..., 0] - 1j * coefficients[..., 1]  # (..., P, 2)

    def f(phi):  # phi (..., G) -> (..., G)
        proj = (
            np.cos(phi)[..., None] * z[..., None, :, 0]
            + np.sin(phi)[..., None] * z[..., None, :, 1]
        )
        return np.sum(magnitudes * np.abs(proj), axis=-1)

    step = np.pi / n_grid
    grid = np.broadcast_to(np.arange(n_grid) * step, (*z.shape[:-2], n_grid))
    best = np.take_along_axis(grid, np.argmax(f(grid), axis=-1)[..., None], axis=-1)
    lo, hi = best - step, best + step
    r = (math.sqrt(5.0) - 1.0) / 2.0
    for _ in range(n_iter):
        a, b = hi - r * (hi - lo), lo + r * (hi - lo)
        left = f(a) >= f(b)
        hi, lo = np.where(left, b, hi), np.where(left, lo, a)
    return 0.5 * (lo + hi)[..., 0]
