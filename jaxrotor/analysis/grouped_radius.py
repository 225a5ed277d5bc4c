"""The exact largest orbit radius of a multi-harmonic orbit whose harmonics fall into groups
(``max_radius_grouped``): the harmonics of one group are phase-locked (one transmission error's
tooth-mesh harmonics: a trigonometric polynomial in one angle, maximised exactly), different
groups combine with independent phases (the worst case over their relative angles). Used by
``jaxrotor.analysis.gear_excitation`` for the dynamic mesh force and the orbits."""

from __future__ import annotations

from collections.abc import Sequence
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax
from jax.typing import ArrayLike

from . import orbits


def _trig_max(c: jax.Array, orders: np.ndarray, n_grid: int = 32, n_newton: int = 8) -> jax.Array:
    """``max_theta sum_n Re(c_n e^{i m_n theta})`` for c (..., N), integer orders m (N,).

    Grid of ``n_grid max(m)`` points on [0, 2 pi) (spacing a fraction ``1 / n_grid`` of the
    shortest period), then Newton steps from the best grid point, each accepted only if it
    raises the value (so the result is never below the grid maximum); the value at the
    stopped-gradient maximiser (Danskin's theorem gives the gradient of the max)."""
    m = jnp.asarray(orders, jnp.float64)
    n_pts = n_grid * int(np.max(orders))
    th = jnp.arange(n_pts) * (2 * jnp.pi / n_pts)
    cs = lax.stop_gradient(c)

    def f(t, cc):
        return jnp.sum(jnp.real(cc * jnp.exp(1j * m * t[..., None])), axis=-1)

    vals = f(th[None, :] if cs.ndim == 1 else th, cs[..., None, :])
    t = th[jnp.argmax(vals, axis=-1)]
    best = jnp.max(vals, axis=-1)

    def newton(_, state):  # a loop, not unrolled: a third of the compile time, same values
        t, best = state
        e = jnp.exp(1j * m * t[..., None])
        d1 = jnp.sum(jnp.real(1j * m * cs * e), axis=-1)
        d2 = jnp.sum(jnp.real(-(m**2) * cs * e), axis=-1)
        step = jnp.where(d2 < 0, -d1 / jnp.where(d2 < 0, d2, -1.0), 0.0)
        step = jnp.clip(step, -jnp.pi / n_pts, jnp.pi / n_pts)
        v = f(t + step, cs)
        better = v > best
        return jnp.where(better, t + step, t), jnp.where(better, v, best)

    t, _ = lax.fori_loop(0, n_newton, newton, (t, best))
    return f(lax.stop_gradient(t), c)


@partial(jax.jit, static_argnames=("groups", "orders"))
def extremes(forces: jax.Array, groups: tuple, orders: tuple) -> tuple[jax.Array, jax.Array]:
    """``(max_t W(t), max_t -W(t))`` of ``_peak_over_groups`` (one compiled program)."""
    return tuple(_peak_over_groups(forces, groups, orders, s) for s in (1.0, -1.0))


def _peak_over_groups(forces: jax.Array, groups: tuple, orders: tuple, sign: float) -> jax.Array:
    """``max_t sign * sum_k Re(F_k e^{i w_k t})`` for (..., n_h) complex ``forces``: the sum over
    groups of each group's maximum (a one-harmonic group: ``|F|``)."""
    g, o = np.asarray(groups), np.asarray(orders)
    total = 0.0
    for gid in np.unique(g):
        idx = np.flatnonzero(g == gid)
        c = sign * forces[..., idx]
        if idx.size == 1:
            total = total + orbits.safe_sqrt(c.real[..., 0] ** 2 + c.imag[..., 0] ** 2)
        else:
            total = total + _trig_max(c, o[idx])
    return total


def max_radius_grouped(
    coeffs: ArrayLike, groups: Sequence[int], orders: Sequence[int], n_grid: int = 128
) -> jax.Array:
    r"""Exact ``max |sum_k M_k p(m_k theta_g(k))|`` over one angle per group, (...).

    ``coeffs`` (..., K, 2, 2) harmonic coefficient matrices (``Response.coefficients``),
    harmonic k in group ``groups[k]`` with multiple ``orders[k]`` of the group's angle. Without
    a group of several harmonics this is ``orbits.max_radius_multi`` (independent ellipses).
    Otherwise ``r_max = max_u sum_g h_g(u)`` (support functions; notes 3.1) with
    ``h_g(u) = max_theta u . x_g(theta)`` for a multi-harmonic group curve ``x_g``: a grid of
    ``n_grid`` directions on [0, 2 pi) times ``32 max(m)`` angles per group, then Newton on the
    joint (direction, group angles) problem from the best grid point, steps accepted only if
    they raise the value; the value at the stopped-gradient maximiser (Danskin).
    """
    M = jnp.asarray(coeffs, jnp.float64)
    groups, orders = tuple(int(g) for g in groups), tuple(int(o) for o in orders)
    g = np.asarray(groups)
    if all(np.sum(g == i) == 1 for i in np.unique(g)):
        return orbits.max_radius_multi(M)
    x = _grouped_search(lax.stop_gradient(M), groups, orders, n_grid)
    return _grouped_value(lax.stop_gradient(x), M, groups, orders)


def _split(groups: tuple, orders: tuple) -> tuple[np.ndarray, list[np.ndarray], np.ndarray]:
    g = np.asarray(groups)
    ids = np.unique(g)
    multi = [i for i in ids if np.sum(g == i) > 1]
    single = np.flatnonzero(~np.isin(g, multi))
    return single, [np.flatnonzero(g == i) for i in multi], np.asarray(orders)


@partial(jax.jit, static_argnames=("groups", "orders"))
def _grouped_value(x, Mv, groups, orders):
    """``sum_single |M_k^T u| + sum_g u . x_g(theta_g)`` at x (..., 1 + G): direction, angles."""
    single, locked, o = _split(groups, orders)
    u = jnp.stack([jnp.cos(x[..., 0]), jnp.sin(x[..., 0])], axis=-1)  # (..., 2)
    total = 0.0
    if single.size:
        v = jnp.einsum("...kij,...i->...kj", Mv[..., single, :, :], u)
        total = total + jnp.sum(orbits.safe_sqrt(jnp.sum(v * v, axis=-1)), axis=-1)
    for gi, idx in enumerate(locked):
        th = x[..., 1 + gi][..., None] * jnp.asarray(o[idx], jnp.float64)  # (..., n)
        p = jnp.stack([jnp.cos(th), jnp.sin(th)], axis=-1)  # (..., n, 2)
        pos = jnp.einsum("...kij,...kj->...i", Mv[..., idx, :, :], p)
        total = total + jnp.sum(pos * u, axis=-1)
    return total


@partial(jax.jit, static_argnames=("groups", "orders", "n_grid"))
def _grouped_search(Ms, groups, orders, n_grid):
    single, locked, o = _split(groups, orders)
    lead = Ms.shape[:-3]
    phi = jnp.arange(n_grid) * (2 * jnp.pi / n_grid)
    u = jnp.stack([jnp.cos(phi), jnp.sin(phi)], axis=-1)  # (P, 2)
    score = jnp.zeros((*lead, n_grid))
    starts = [jnp.broadcast_to(phi, (*lead, n_grid))]
    if single.size:
        v = jnp.einsum("...kij,pi->...pkj", Ms[..., single, :, :], u)
        score = score + jnp.sum(jnp.sqrt(jnp.sum(v * v, axis=-1)), axis=-1)
    for idx in locked:
        nq = 32 * int(np.max(o[idx]))
        th = jnp.arange(nq) * (2 * jnp.pi / nq)
        ang = th[:, None] * jnp.asarray(o[idx], jnp.float64)[None, :]  # (Q, n)
        p = jnp.stack([jnp.cos(ang), jnp.sin(ang)], axis=-1)  # (Q, n, 2)
        pos = jnp.einsum("...kij,qkj->...qi", Ms[..., idx, :, :], p)  # (..., Q, 2)
        proj = jnp.einsum("...qi,pi->...pq", pos, u)  # (..., P, Q)
        score = score + jnp.max(proj, axis=-1)
        starts.append(th[jnp.argmax(proj, axis=-1)])
    best_i = jnp.argmax(score, axis=-1)
    x = jnp.stack([jnp.take_along_axis(s, best_i[..., None], -1)[..., 0] for s in starts], -1)
    flat_x = x.reshape(-1, x.shape[-1])
    flat_M = Ms.reshape(-1, *Ms.shape[-3:])
    best = jnp.max(score, axis=-1).reshape(-1)

    def value(xx, mm):
        return _grouped_value(xx, mm, groups, orders)

    grad_f, hess_f = jax.vmap(jax.grad(value)), jax.vmap(jax.hessian(value))
    limit = 2 * jnp.pi / n_grid

    def newton(_, state):
        xs, bs = state
        gr, he = grad_f(xs, flat_M), hess_f(xs, flat_M)
        concave = jnp.all(jnp.linalg.eigvalsh(he) < 0, axis=-1)
        safe = jnp.where(concave[:, None, None], he, -jnp.eye(he.shape[-1]))
        step = -jnp.linalg.solve(safe, gr[..., None])[..., 0]
        step = jnp.where(concave[:, None], jnp.clip(step, -limit, limit), 0.0)
        v = jax.vmap(value)(xs + step, flat_M)
        better = v > bs
        return jnp.where(better[:, None], xs + step, xs), jnp.where(better, v, bs)

    flat_x, _ = lax.fori_loop(0, 8, newton, (flat_x, best))
    return flat_x.reshape(x.shape)


# ----------------------------------------------------------------------------- entry point
