"""The bearing types of the ``fluid_film_bearing`` element
(``jaxrotor.elements.fluid_film_bearing``) and its film at one speed in the global frame.

A type is one entry of ``MODELS`` (``FilmModel``: its geometry class of ``jaxrotor.bearings``,
its frame mirror, its ``operating_point``, ``film_force`` and closed-form ``start``): ``"plain"``
(``PlainJournal``) and ``"tilting"`` (``TiltingPad``: the synchronously reduced coefficients, the
pad tilts condensed at the journal's own speed, ``TiltingEquilibrium.K``, ``C``).
``film_state``, ``film_force`` and ``film_start`` mirror a shaft spinning about -Z into the
solver's frame (journal spinning from x towards y) and back (``S = diag(1, -1)``: ``K = S K' S``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, NamedTuple, NoReturn

import jax
import jax.numpy as jnp
import numpy as np

from .. import _xla
from .._validate import FieldError
from ..bearings import journal, tilting
from ..bearings.journal import PlainJournal
from ..bearings.tilting import TiltingPad
from ..bearings.viscosity import walther_viscosity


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
      film_force: ``(geometry, speed, s) -> (F (2,), converged)``, the static film force on
        the journal at ``s = (x, y, xdot, ydot)`` (SI) in the solver's frame (tilting pads: each
        pad at its tilt equilibrium); ``None`` for a type the static analysis does not solve
        (its ``load`` must be given).
      start: ``(geometry, speed, load) -> (x, y)`` (m, solver's frame): a closed-form estimate
        of the equilibrium (a start for Newton's method); ``None`` with ``film_force``.
    """

    name: str
    geometry: type
    rotation_frame: Callable[[Any, Any], Any]
    operating_point: Callable[[Any, Any, Any], Any]
    film_force: Callable[[Any, Any, Any], Any] | None
    start: Callable[[Any, Any, Any], Any] | None


def _plain_rotation_frame(geometry: PlainJournal, spin: Any) -> PlainJournal:
    """Arcs ``[a, e]`` (from +X towards +Y) -> ``[-(a + e), e]`` for a shaft spinning about -Z
    (the arc ``[a, a + e]`` is ``[-(a + e), -a]`` measured clockwise)."""
    arcs = jnp.asarray(geometry.arcs, dtype=jnp.float64)
    lead = jnp.where(spin > 0, arcs[:, 0], -(arcs[:, 0] + arcs[:, 1]))
    leaves, treedef = jax.tree_util.tree_flatten(geometry)
    out = jax.tree_util.tree_unflatten(treedef, leaves)  # a copy, not re-validated
    object.__setattr__(out, "arcs", jnp.stack([lead, arcs[:, 1]], axis=1))
    return out


def _tilting_rotation_frame(geometry: TiltingPad, spin: Any) -> TiltingPad:
    """Pivots ``phi -> -phi`` for a shaft spinning about -Z: the pads ``pivot_angle + 2 pi k /
    n`` (from +X towards +Y) are the pads ``-pivot_angle + 2 pi k / n`` of the mirror image.
    ``offset`` is measured from each pad's leading edge in the shaft's direction of rotation (a
    physical property of the pad), so it is the same in the mirror image."""
    pivot = jnp.asarray(geometry.pivot_angle, dtype=jnp.float64)
    leaves, treedef = jax.tree_util.tree_flatten(geometry)
    out = jax.tree_util.tree_unflatten(treedef, leaves)  # a copy, not re-validated
    object.__setattr__(out, "pivot_angle", jnp.where(spin > 0, pivot, -pivot))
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
    "tilting": FilmModel(
        "tilting",
        TiltingPad,
        _tilting_rotation_frame,
        tilting.operating_point,
        tilting.static_film_force,
        tilting.equilibrium_start,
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
        geometry's ``max_eccentricity`` (tilting pads: every loaded pad's film above
        ``min_film``, see ``jaxrotor.bearings.TiltingEquilibrium``).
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


#: The tilting-pad equilibrium as a compiled unit for the corrections: traced once per program
#: however many harmonic solves (and storages) ask for them.
_tilting_point = jax.jit(tilting.operating_point)


def frequency_correction(
    geometry: TiltingPad, speed: Any, load: Any, spin: Any, frequency: Any
) -> tuple[jax.Array, jax.Array]:
    """``(K(w) - K(speed), C(w) - C(speed))`` (global frame) of ONE tilting-pad bearing: its
    pad tilts condensed at the excitation frequency ``w`` = ``frequency`` (rad/s) instead of
    its journal's ``speed`` (``tilting.condense`` of the full matrices at the equilibrium;
    traceable). Exactly zero where ``w == speed`` (``film_state``'s K, C stand: the synchronous
    case is unchanged) and at ``w = 0`` (a static harmonic, solved at rest); pinned pads: zero
    (no pad DOFs); NaN where the film has no solution."""
    zero = jnp.zeros((2, 2))
    if geometry.pinned:
        return zero, zero
    model = model_of(geometry)
    spin = jnp.asarray(spin, dtype=jnp.float64)
    s = jnp.stack([jnp.ones_like(spin), spin])
    moving = speed > 0
    safe = jnp.where(moving, speed, 1.0)
    eq = _tilting_point(model.rotation_frame(geometry, spin), safe, s * load)
    other = (frequency != speed) & (frequency > 0)
    w = jnp.where(other, frequency, safe)
    K_w, C_w = tilting.condense(eq.K_full, eq.C_full, w, geometry.pad_inertia)
    K_s, C_s = tilting.condense(eq.K_full, eq.C_full, safe, geometry.pad_inertia)
    ok = moving & eq.converged
    mirror = s[:, None] * s[None, :]
    dK = jnp.where(other, (K_w - K_s) * mirror, zero)
    dC = jnp.where(other, (C_w - C_s) * mirror, zero)
    return jnp.where(ok, dK, jnp.nan), jnp.where(ok, dC, jnp.nan)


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
film_state_jit = _xla.jit_hot(film_state)  # Reynolds solves: run-time bound (jaxrotor._xla)


def geometry_from_file(
    values: dict[str, Any], keys: dict[str, str], fail: Callable[[str | None, str], NoReturn]
) -> Any:
    """The geometry of a ``[[fluid_film_bearing]]`` table from its SI ``values`` (the schema's
    field names; ``keys``: their file keys, for ``fail(key, reason)``): the type's class from
    ``type``, the viscosity from ``viscosity`` (Pa s) or from the Walther line (ASTM D341)
    through ``nu_40_cSt`` and ``nu_100_cSt`` at the effective ``temperature_degC``, with
    ``oil_density`` (kg/m^3). A key of another type is an error naming it."""
    kind = values.pop("type")
    if kind not in MODELS:
        fail("type", f"must be one of {list(MODELS)}, got {kind!r}.")
    walther = ("nu_40", "nu_100", "oil_density", "temperature")
    given = [k for k in walther if k in values]
    if "viscosity" in values:
        if given:
            fail(
                keys[given[0]],
                "give either 'viscosity' (Pa s) or the oil's Walther line "
                "(nu_40_cSt, nu_100_cSt, oil_density, temperature_degC), not both.",
            )
    elif len(given) == len(walther):
        t = values["temperature"]
        if not t > 0:
            fail("temperature_degC", "is below absolute zero.")
        values["viscosity"] = float(
            walther_viscosity(
                t, values["nu_40"], 313.15, values["nu_100"], 373.15, values["oil_density"]
            )
        )
    else:
        missing = [keys[k] for k in walther if k not in values]
        fail(
            None,
            "give the viscosity: 'viscosity' (Pa s), or the oil's Walther line with all of "
            f"nu_40_cSt, nu_100_cSt, oil_density, temperature_degC (missing: {missing}).",
        )
    for k in walther:
        values.pop(k, None)
    model = MODELS[kind]
    own = model.geometry.__dataclass_fields__
    for k in values:
        if k not in own:
            types = [t for t, m in MODELS.items() if k in m.geometry.__dataclass_fields__]
            fail(keys[k], f"is a key of type {' or '.join(map(repr, types))}, not {kind!r}.")
    for k, f in own.items():
        if f.default is dataclasses.MISSING and k not in values:
            fail(None, f"type {kind!r} needs the key '{keys[k]}' ({model.geometry.__name__}).")
    if "arcs" in values:
        arcs = np.asarray(values["arcs"], dtype=np.float64)
        if arcs.size % 2:
            fail("arcs_deg", "must hold [leading edge, extent] pairs (an even count).")
        values["arcs"] = arcs.reshape(-1, 2)
    # a geometry's FieldError names its field, which the reader places at the file key
    return model.geometry(**values)
