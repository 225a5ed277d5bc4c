"""The bearing types of the ``fluid_film_bearing`` element
(``jaxrotor.elements.fluid_film_bearing``) and its film at one speed in the global frame.

A type is one entry of ``MODELS`` (``FilmModel``: its geometry class of ``jaxrotor.bearings``,
its frame mirror, its ``operating_point``, ``film_force`` and closed-form ``start``).
``film_state``, ``film_force`` and ``film_start`` mirror a shaft spinning about -Z into the
solver's frame (journal spinning from x towards y) and back (``S = diag(1, -1)``: ``K = S K' S``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

from .._validate import FieldError
from ..bearings import journal
from ..bearings.journal import PlainJournal


class FilmModel(NamedTuple):
    """One bearing type: how the element computes its film.

    Attributes:
      name: the model-file ``type``.
      geometry: the geometry class (a pytree dataclass of ``jaxrotor.bearings``).
      rotation_frame: ``(geometry, spin) -> geometry`` in the frame the solver takes (journal
        spinning from x towards y): the identity for ``spin = 1``, the mirror ``y -> -y`` of
        the geometry's angles for ``spin = -1`` (traced, arithmetic in ``spin``).
      operating_point: ``(geometry, speed, load) -> jaxrotor.bearings.Equilibrium`` at one
        speed (rad/s > 0), traceable and differentiable.
      film_force: ``(geometry, speed, s) -> (F (2,), converged)``, the film force on the
        journal at ``s = (x, y, xdot, ydot)`` (SI) in the solver's frame.
      start: ``(geometry, speed, load) -> (x, y)`` (m, solver's frame): a closed-form estimate
        of the equilibrium (a start for Newton's method).
    """

    name: str
    geometry: type
    rotation_frame: Callable[[Any, Any], Any]
    operating_point: Callable[[Any, Any, Any], Any]
    film_force: Callable[[Any, Any, Any], Any]
    start: Callable[[Any, Any, Any], Any]


def _plain_rotation_frame(geometry: PlainJournal, spin: Any) -> PlainJournal:
    """Arcs ``[a, e]`` (from +X towards +Y) -> ``[-(a + e), e]`` for a shaft spinning about -Z
    (the arc ``[a, a + e]`` is ``[-(a + e), -a]`` measured clockwise)."""
    arcs = jnp.asarray(geometry.arcs, dtype=jnp.float64)
    lead = jnp.where(spin > 0, arcs[:, 0], -(arcs[:, 0] + arcs[:, 1]))
    leaves, treedef = jax.tree_util.tree_flatten(geometry)
    out = jax.tree_util.tree_unflatten(treedef, leaves)  # a copy, not re-validated
    object.__setattr__(out, "arcs", jnp.stack([lead, arcs[:, 1]], axis=1))
    return out


#: The bearing types, by model-file ``type``.
MODELS: dict[str, FilmModel] = {
    "plain": FilmModel(
        "plain",
        PlainJournal,
        _plain_rotation_frame,
        journal.operating_point,
        journal.film_force_unchecked,
        journal.equilibrium_start,
    ),
}


def model_of(geometry: Any, owner: str = "FluidFilmBearing") -> FilmModel:
    """The ``FilmModel`` of a geometry object (``ValueError`` for an unknown type)."""
    for m in MODELS.values():
        if type(geometry) is m.geometry:
            return m
    raise FieldError(
        f"{owner}: field 'geometry' is a {type(geometry).__name__}; give a bearing geometry of "
        f"jaxrotor.bearings, one of {[m.geometry.__name__ for m in MODELS.values()]}.",
        field="geometry",
    )


class FilmState(NamedTuple):
    """The film at one speed, in the global frame (``film_state``).

    Attributes:
      K, C: (2, 2) stiffness and damping (N/m, N s/m), NaN where not ``converged``.
      x, y: journal centre (m) relative to the bearing centre.
      eccentricity: eccentricity ratio.
      attitude: attitude angle (rad) from the load to the line of centres, in the direction of
        the shaft's rotation.
      converged: speed > 0, Newton and the cavitation solves converged, eccentricity below the
        geometry's ``max_eccentricity``.
    """

    K: jax.Array
    C: jax.Array
    x: jax.Array
    y: jax.Array
    eccentricity: jax.Array
    attitude: jax.Array
    converged: jax.Array


def film_state(geometry: Any, speed: Any, load: Any, spin: Any) -> FilmState:
    """Equilibrium and coefficients of ONE bearing in the global frame (traceable).

    ``speed``: the journal's speed magnitude (rad/s); ``load`` (2,): force on the journal (N,
    global); ``spin``: +1 (shaft spinning about +Z) or -1. Where the film has no solution
    (``speed <= 0``, load beyond capacity) ``K`` and ``C`` are NaN and ``converged`` False (a
    speed <= 0 is replaced by 1 rad/s before the solve: no division by zero is traced).
    """
    model = model_of(geometry)
    spin = jnp.asarray(spin, dtype=jnp.float64)
    s = jnp.stack([jnp.ones_like(spin), spin])
    moving = speed > 0
    safe = jnp.where(moving, speed, 1.0)
    eq = model.operating_point(model.rotation_frame(geometry, spin), safe, s * load)
    ok = moving & eq.converged
    mirror = s[:, None] * s[None, :]
    K = jnp.where(ok, eq.K * mirror, jnp.nan)
    C = jnp.where(ok, eq.C * mirror, jnp.nan)
    return FilmState(K, C, eq.x, spin * eq.y, eq.eccentricity, eq.attitude, ok)


def film_force(geometry: Any, speed: Any, xy: Any, spin: Any) -> tuple[jax.Array, jax.Array]:
    """The static film force (N, (2,), global) on the journal at centre ``xy`` (m, global) and
    whether the film solve converged (traceable; ``speed`` > 0)."""
    model = model_of(geometry)
    spin = jnp.asarray(spin, dtype=jnp.float64)
    s = jnp.stack([jnp.ones_like(spin), spin])
    state = jnp.concatenate([s * xy, jnp.zeros(2)])
    F, ok = model.film_force(model.rotation_frame(geometry, spin), speed, state)
    return s * F, ok


def film_start(geometry: Any, speed: Any, load: Any, spin: Any) -> jax.Array:
    """A closed-form estimate (m, (2,), global) of the journal's equilibrium position under
    ``load`` (the bearing type's ``start``): where Newton's method on a coupled static problem
    starts (``jaxrotor.analysis.statics``)."""
    model = model_of(geometry)
    spin = jnp.asarray(spin, dtype=jnp.float64)
    s = jnp.stack([jnp.ones_like(spin), spin])
    return s * model.start(model.rotation_frame(geometry, spin), speed, s * load)


#: ``film_state`` compiled on its own (one speed): the host-side capacity check.
film_state_jit = jax.jit(film_state)
