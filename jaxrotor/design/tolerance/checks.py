"""Validation of the tolerance inputs (unbalance magnitudes, probe angles, vibration limits)
against an :class:`~.influence.Influence`: a ValueError naming the argument and the fix."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from ..._validate import is_traced
from .influence import Influence


def as_magnitudes(
    influence: Influence, magnitudes: ArrayLike, name: str = "magnitudes"
) -> jax.Array:
    u = jnp.asarray(magnitudes, dtype=jnp.float64)
    n = len(influence.planes)
    if u.shape != (n,):
        raise ValueError(
            f"{name}: expected shape ({n},), one value (kg m) per plane "
            f"{[p.name for p in influence.planes]}, got {u.shape}."
        )
    if not is_traced(u) and (not np.all(np.isfinite(np.asarray(u))) or np.any(np.asarray(u) < 0)):
        raise ValueError(
            f"{name}: unbalance magnitudes must be finite and >= 0 kg m, got "
            f"{np.asarray(u).tolist()}."
        )
    return u


def as_angles(influence: Influence, probe_angles: ArrayLike | None) -> jax.Array | None:
    if probe_angles is None:
        return None
    a = jnp.asarray(probe_angles, dtype=jnp.float64)
    if a.shape != (len(influence.probes),):
        raise ValueError(
            f"probe_angles: expected shape ({len(influence.probes)},), one angle "
            f"(rad from +X towards +Y) per probe, or None for any direction; got "
            f"{a.shape}."
        )
    return a


def as_limits(influence: Influence, limits: ArrayLike) -> jax.Array:
    lim = jnp.asarray(limits, dtype=jnp.float64)
    n = len(influence.probes)
    lim = jnp.broadcast_to(lim, (n,)) if lim.ndim == 0 else lim
    if lim.shape != (n,):
        raise ValueError(
            f"limits: expected one peak-to-peak limit (m) per probe, shape ({n},), "
            f"got {lim.shape}."
        )
    if not is_traced(lim) and not np.all(np.asarray(lim) > 0):
        raise ValueError(
            f"limits: vibration limits must be > 0 m p-p, got "
            f"{np.asarray(lim).tolist()} (um values? use jaxrotor.units.um_to_m)."
        )
    return lim
