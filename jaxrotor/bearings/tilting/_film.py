"""ONE pad's film (``jaxrotor.bearings.tilting``): the pads' frames, a pad's dimensionless force
from ``jaxrotor.bearings.reynolds``, the journal's position relative to each pad, and each
pad's thinnest film."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from .. import reynolds
from ._geometry import TiltingPad


def pad_frames(bearing: TiltingPad):
    """Pivot angles, e_phi (n, 2) and e_perp (n, 2)."""
    phi = bearing.pivots()
    e_phi = jnp.stack([jnp.cos(phi), jnp.sin(phi)], axis=-1)
    e_perp = jnp.stack([-jnp.sin(phi), jnp.cos(phi)], axis=-1)
    return phi, e_phi, e_perp


def pad_force(bearing: TiltingPad, phi, r, rdot, film=None):
    """Dimensionless force (2,) of ONE pad (pivot ``phi``) on the journal at the relative
    position ``r`` and rate ``rdot`` (units c and c speed), whether its solve converged, and its
    film region (``reynolds.solve_pad``'s ``film``: the start of the next solve nearby)."""
    m = bearing.preload
    a = jnp.stack([1.0 / (1.0 - m), -r[0], -r[1]])
    adot = jnp.stack([jnp.zeros_like(rdot[0]), -rdot[0], -rdot[1]])
    kappa = (bearing.diameter / bearing.length) ** 2
    s = reynolds.solve_pad(
        a,
        adot,
        phi - bearing.offset * bearing.pad_arc,
        bearing.pad_arc,
        kappa,
        n_theta=bearing.n_theta,
        n_z=bearing.n_z,
        cavitation=bearing.cavitation,
        film=film,
    )
    return -0.5 * s.loads[1:], s.converged, (s.pressure[1:-1, :-1] > 0).astype(s.loads.dtype)


def full_film(bearing: TiltingPad) -> jax.Array:
    """The start of a cold solve for every pad: (n_pads, n_theta - 1, n_z) of ones."""
    return jnp.ones((bearing.n_pads, bearing.n_theta - 1, bearing.n_z))


def relative_positions(bearing: TiltingPad, u: jax.Array) -> jax.Array:
    """(n, 2) positions ``r_k`` of the journal relative to each pad's centre of curvature
    (units c) for the unknowns ``u = (X, Y, delta_1..delta_n)`` (or ``(X, Y)`` when pinned)."""
    _, e_phi, e_perp = pad_frames(bearing)
    m = bearing.preload
    r = u[None, :2] + (m / (1.0 - m)) * e_phi
    if not bearing.pinned:
        r = r + u[2:, None] * e_perp
    return r


def thinnest_film(bearing: TiltingPad, r: jax.Array) -> jax.Array:
    """(n,) thinnest film of each pad, ``min over the arc of 1/(1-m) - r . e(theta)`` (units
    c): the largest of ``r . e(theta)`` is |r| where r points into the arc, else at an end."""
    phi, _, _ = pad_frames(bearing)
    lead = phi - bearing.offset * bearing.pad_arc
    ends = jnp.stack([lead, lead + bearing.pad_arc], axis=-1)  # (n, 2)
    at_ends = r[:, 0:1] * jnp.cos(ends) + r[:, 1:2] * jnp.sin(ends)
    ang = jnp.arctan2(r[:, 1], r[:, 0])
    inside = jnp.mod(ang - lead, 2 * jnp.pi) <= bearing.pad_arc
    norm = jnp.sqrt(jnp.sum(r * r, axis=-1))
    peak = jnp.where(inside, norm, jnp.max(at_ends, axis=-1))
    return 1.0 / (1.0 - bearing.preload) - peak
