"""Smooth maxima with a bounded error above the true maximum (p-norm and log-sum-exp)."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
from jax import lax
from jax.typing import ArrayLike


def smooth_max(
    x: ArrayLike, temperature: ArrayLike, *, kind: str = "pnorm", axis: int = -1
) -> jax.Array:
    r"""Smooth maximum of ``x`` along ``axis`` with a bounded error above the true maximum.

    * ``kind="pnorm"`` (``x >= 0``): ``(sum x^p)^(1/p)``, ``p = 1/temperature``;
      ``max x <= value <= N^temperature max x`` (relative error ``<= N^tau - 1 ~ tau ln N``).
    * ``kind="lse"``: ``T log sum exp(x/T)``, ``T = temperature`` in the units of x;
      ``max x <= value <= max x + T ln N``.

    Both are computed stably around ``m = stop_gradient(max x)`` (an exact identity, so the
    gradient is the softmax-weighted mean of the gradients of x); an all-zero input gives 0 with
    a zero gradient.
    """
    x = jnp.asarray(x)
    m = lax.stop_gradient(jnp.max(x, axis=axis, keepdims=True))
    if kind == "lse":
        t = temperature
        return (m + t * jnp.log(jnp.sum(jnp.exp((x - m) / t), axis=axis, keepdims=True))).squeeze(
            axis
        )
    if kind != "pnorm":
        raise ValueError(f"smooth_max: kind must be 'pnorm' or 'lse', got {kind!r}.")
    p = 1.0 / temperature
    safe_m = jnp.where(m > 0, m, 1.0)
    ratio = x / safe_m
    pos = ratio > 0
    powered = jnp.where(pos, jnp.exp(p * jnp.log(jnp.where(pos, ratio, 1.0))), 0.0)
    total = jnp.sum(powered, axis=axis, keepdims=True)
    out = jnp.where(m > 0, m * jnp.exp(jnp.log(jnp.where(m > 0, total, 1.0)) / p), 0.0)
    return out.squeeze(axis)


def smooth_max_bound(n: int, temperature: float, *, kind: str = "pnorm") -> float:
    """Largest possible overshoot of :func:`smooth_max` over ``n`` points: relative
    (``n^tau - 1``) for ``"pnorm"``, absolute (``T ln n``) for ``"lse"``."""
    if kind == "pnorm":
        return float(n**temperature - 1.0)
    return float(temperature * math.log(n))
