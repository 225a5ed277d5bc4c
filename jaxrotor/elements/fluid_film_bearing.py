r"""Fluid-film bearing from geometry: the 8 coefficients computed from the film at each speed.

The ``fluid_film_bearing`` element kind acts, like a ``Bearing``, on the lateral DOFs ``[u, v]``
of a shaft node with ``f = -K [u, v] - C [u', v']``, but its ``K`` and ``C`` are not given: they
are the exact Jacobians of the film force at the static equilibrium of the journal under its
static ``load``, at its own shaft's speed ``|r_s| Omega`` (``jaxrotor.bearings``: Reynolds
equation, equilibrium by Newton with implicit differentiation, ``K = -dF/dx``,
``C = -dF/dxdot``). The coefficients are computed inside the compiled assembly, at every speed
of a sweep, so every analysis is differentiable end to end with respect to the geometry
(geometry -> equilibrium -> coefficients -> sweep -> response).

**Two modes.** This element is the default, *in-sweep* mode: exact at every speed (no
interpolation), and the geometry, the viscosity and the load are leaves of the model, so
sensitivities, fitting and gradients reach them directly. For many evaluations of a large grid the
*tabulated* mode, ``tabulate_fluid_film(system, speeds)``, replaces each fluid-film bearing by a
plain ``jaxrotor.Bearing`` whose speed table is one compiled ``jaxrotor.bearings.coefficients`` call
over the bearing's own speeds: from then on it is an ordinary tabulated bearing (linear
interpolation, range check, ``clamp``), cheap per speed; called inside a differentiated function,
its table is still differentiable with respect to the geometry. The in-sweep mode is the default
because it has no interpolation error, no table to keep consistent with the geometry, and its model
file holds the geometry only.

**Frames.** The load and the geometry's angles (``PlainJournal.arcs``: leading edge and extent
of each arc; ``TiltingPad.pivot_angle``) are in the global frame, from +X towards +Y, whatever
the shaft's spin. The solver of ``jaxrotor.bearings`` takes a journal spinning from x towards y;
for a shaft spinning about -Z (a counter-rotating pinion) the element solves the mirror image
(``y -> -y``, ``S = diag(1, -1)``): arcs ``[a, e] -> [-(a + e), e]``, pivots ``phi -> -phi``,
load ``W -> S W``, and gives ``K = S K' S``, ``C = S C' S``. So the default 360-degree arc
(groove at +Y, at the top) stays at the top for both senses of rotation. A tilting pad's
``offset`` is measured from its leading edge in the shaft's direction of rotation.

**The static load** ``load`` (N, (2,), global x, y) is the force the rotor applies TO the
journal (gravity on a horizontal rotor: ``(0, -W)``), as in ``jaxrotor.bearings``. Give it, or
fill it from the static analysis of the train (``jaxrotor.analysis.statics``:
``with_static_loads``). It is constant over a sweep.

**Where the film has no solution** (zero speed, or a load beyond what the film carries at that
speed: eccentricity above ``geometry.max_eccentricity``, or a pad film below
``geometry.min_film``), ``K`` and ``C`` are NaN in traced code,
which the solves flag (``status.OUT_OF_TABLE``); with concrete speeds every entry point raises
before computing (``check_speeds``: ``FieldError`` naming the field), never a silent NaN. The
capacity check evaluates the equilibrium at the lowest requested shaft speed (the film's
capacity grows with speed: the Sommerfeld number is proportional to it).

**Bearing types.** ``geometry`` holds a ``jaxrotor.bearings.PlainJournal`` (model-file
``type = "plain"``) or a ``jaxrotor.bearings.TiltingPad`` (``type = "tilting"``); a type is one
entry of ``MODELS`` (its geometry class, its frame mirror, its ``operating_point`` and
``film_force``; ``jaxrotor.elements._film_models``). A tilting-pad bearing's assembled K and C
are its *synchronously reduced* coefficients: the pad tilts condensed at the frequency of its
own shaft's speed (``TiltingEquilibrium.K``, ``C``; the modal analyses and the transient use
these). In a harmonic response, a harmonic at another frequency w (another shaft's, a gear
harmonic, a runout or transmission-error harmonic) gets K(w), C(w), the pad tilts condensed at
w (``jaxrotor.bearings.frequency_coefficients``): the kind is ``frequency_corrected`` for
tilting-pad groups, and ``assembly.frequency_matrices`` adds ``K(w) - K(speed)``, ``C(w) -
C(speed)`` per harmonic (exactly zero at the synchronous frequency, so the synchronous
response is unchanged; plain journals do not depend on the frequency). The static analysis
(``jaxrotor.analysis.statics``) solves the journals of both types (tilting pads: each pad at
its tilt equilibrium, ``jaxrotor.bearings.tilting``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable, Mapping
from typing import Any, NoReturn

import jax
import jax.numpy as jnp
import numpy as np

from .. import dofs
from .._pytree import pytree_dataclass
from .._validate import FieldError, float_array, is_traced
from ..bearings.journal import PlainJournal
from ._film_models import MODELS as MODELS
from ._film_models import FilmModel as FilmModel
from ._film_models import FilmState as FilmState
from ._film_models import film_force as film_force
from ._film_models import film_start as film_start
from ._film_models import film_state as film_state
from ._film_models import film_state_jit as film_state_jit
from ._film_models import frequency_correction as pad_tilt_correction
from ._film_models import geometry_from_file
from ._film_models import model_of as model_of
from ._film_table import tabulate_fluid_film as tabulate_fluid_film
from .protocol import ElementKind, Field, register


# ------------------------------------------------------------------ the component
def _geometry_field(name: str) -> property:
    """A read-only view of the geometry's field ``name`` (``None`` where its type has none)."""
    return property(lambda self: getattr(self.geometry, name, None))


_DEFAULT_ARCS = np.asarray(PlainJournal.__dataclass_fields__["arcs"].default, dtype=np.float64)


@pytree_dataclass(meta=("shaft", "node"))
class FluidFilmBearing:
    """Fluid-film bearing to ground at a shaft node, its coefficients computed from its geometry
    at its own shaft's speed (see the module docstring).

    Attributes:
      shaft, node: where the journal is.
      geometry: the bearing: a ``jaxrotor.bearings.PlainJournal`` (diameter, length,
        clearance, viscosity, arcs, mesh) or a ``jaxrotor.bearings.TiltingPad`` (pads: number,
        arc, pivot angle, preload, offset, inertia, thickness). Its angles are in the global
        frame, from +X towards +Y.
      load: (2,) static load on the journal (N, global x, y), e.g. ``(0, -m g)``; ``None`` until
        filled by the static analysis (``jaxrotor.analysis.statics.with_static_loads``).

    Example:
      >>> import jaxrotor as jr
      >>> from jaxrotor.bearings import PlainJournal
      >>> g = PlainJournal(diameter=0.1, length=0.05, clearance=75e-6, viscosity=0.02,
      ...                  n_theta=24, n_z=6)
      >>> b = jr.FluidFilmBearing("rotor", 0, geometry=g, load=(0.0, -5000.0))
      >>> float(b.clearance), b.type, b.load.tolist()
      (7.5e-05, 'plain', [0.0, -5000.0])
    """

    shaft: str
    node: int
    geometry: Any
    load: Any = None

    def __post_init__(self):
        owner = f"FluidFilmBearing(shaft={self.shaft!r}, node={self.node})"
        model_of(self.geometry, owner)
        for name in ("diameter", "length", "clearance", "viscosity"):
            if np.ndim(getattr(self.geometry, name)) != 0:
                raise FieldError(
                    f"{owner}: field 'geometry.{name}' must be a scalar, got shape "
                    f"{np.shape(getattr(self.geometry, name))}.",
                    field=name,
                )
        if self.load is not None:
            load = float_array(self.load, "load", owner, shape=None)
            if np.shape(load) != (2,):
                raise FieldError(
                    f"{owner}: field 'load' must be the (2,) static load (N) on the journal in "
                    f"global x, y, e.g. (0, -m g); got shape {np.shape(load)}.",
                    field="load",
                )
            if not is_traced(load) and not np.any(np.asarray(load) != 0):
                raise FieldError(
                    f"{owner}: field 'load' is zero; give the static load the bearing carries "
                    f"(N), e.g. (0, -m g), or fill it from the static analysis "
                    f"(jaxrotor.with_static_loads): the eccentricity, on which the "
                    f"coefficients depend, follows from it.",
                    field="load",
                )
            object.__setattr__(self, "load", load)

    # the geometry's fields, for the model file and for reading (``g.clearance`` == ...)
    @property
    def type(self) -> str:
        return model_of(self.geometry).name

    @property
    def diameter(self) -> Any:
        return self.geometry.diameter

    @property
    def length(self) -> Any:
        return self.geometry.length

    @property
    def clearance(self) -> Any:
        return self.geometry.clearance

    @property
    def viscosity(self) -> Any:
        return self.geometry.viscosity

    @property
    def arcs(self) -> Any:
        """The arcs (rad), or ``None`` for the default 360-degree arc (not written to files)
        and for a tilting-pad bearing."""
        a = getattr(self.geometry, "arcs", None)
        if a is None:
            return None
        if (
            not is_traced(a)
            and np.asarray(a, dtype=np.float64).tobytes() == _DEFAULT_ARCS.tobytes()
        ):
            return None
        return a

    @property
    def n_theta(self) -> int:
        return self.geometry.n_theta

    @property
    def n_z(self) -> int:
        return self.geometry.n_z

    @property
    def cavitation(self) -> str:
        return self.geometry.cavitation

    @property
    def max_eccentricity(self) -> float | None:
        """The plain journal's limit (``None`` for a tilting-pad bearing: ``min_film``)."""
        return getattr(self.geometry, "max_eccentricity", None)

    # the tilting-pad fields (``None`` for a plain journal, not written to its file table)
    n_pads = _geometry_field("n_pads")
    pad_arc = _geometry_field("pad_arc")
    pivot_angle = _geometry_field("pivot_angle")
    preload = _geometry_field("preload")
    offset = _geometry_field("offset")
    pad_inertia = _geometry_field("pad_inertia")
    pad_thickness = _geometry_field("pad_thickness")
    pinned = _geometry_field("pinned")
    min_film = _geometry_field("min_film")


# ------------------------------------------------------------------ the kind
class FluidFilmBearingKind(ElementKind):
    """The ``fluid_film_bearing`` kind: one shaft node to ground on ``[u, v]``; speed-dependent
    (its own shaft's speed); carries static load; kept in the uncoupled model."""

    name = "fluid_film_bearing"
    component = FluidFilmBearing
    label = "fluid-film bearings"
    nodes = (("shaft", "node"),)
    ground = True
    speed_dependent = True
    static_load = True
    schema = (
        Field("shaft", "shaft", required=True),
        Field("node", "node", required=True),
        Field(
            "type",
            "str",
            default="plain",
            doc='bearing type: "plain" (PlainJournal) or "tilting" (TiltingPad)',
        ),
        Field("diameter", "num", unit="mm", required=True, check="positive"),
        Field("length", "num", unit="mm", required=True, check="positive"),
        Field("clearance", "num", unit="um", required=True, check="positive", doc="radial"),
        Field("viscosity", "num", check="positive", doc="Pa s"),
        Field("nu_40", "num", unit="cSt", check="positive", write=False, doc="at 40 degC"),
        Field("nu_100", "num", unit="cSt", check="positive", write=False, doc="at 100 degC"),
        Field("oil_density", "num", check="positive", write=False, doc="kg/m^3"),
        Field("temperature", "num", unit="degC", write=False, doc="effective film temperature"),
        Field("load", "nums", doc="N, (x, y) on the journal"),
        Field("arcs", "nums", unit="deg", doc="plain: [leading edge, extent] pairs"),
        Field("n_pads", "int", doc="tilting: number of pads"),
        Field("pad_arc", "num", unit="deg", check="positive", doc="tilting: arc of each pad"),
        Field("pivot_angle", "num", unit="deg", doc="tilting: pivot of the first pad"),
        Field("preload", "num", doc="tilting: 1 - c / c_pad, in [0, 1)"),
        Field("offset", "num", doc="tilting: pivot from the leading edge, fraction of the arc"),
        Field("pad_inertia", "num", doc="tilting: kg m^2 about the pivot"),
        Field("pad_thickness", "num", unit="mm", doc="tilting: pad surface to pivot"),
        Field("pinned", "bool", doc="tilting: pads held at zero tilt"),
        Field("min_film", "num", doc="tilting: thinnest film (units of c) carried"),
        # the mesh and cavitation: the type's own defaults when absent
        Field("n_theta", "int", doc="intervals along each arc or pad"),
        Field("n_z", "int", doc="intervals along the half length"),
        Field("cavitation", "str"),
        Field("max_eccentricity", "num", doc="plain: largest eccentricity ratio carried"),
    )

    def owner(self, item: FluidFilmBearing) -> str:
        return f"FluidFilmBearing(shaft={item.shaft!r}, node={item.node})"

    def element_dofs(self, first: tuple[int, ...]) -> np.ndarray:
        return dofs.node_dofs(first[0])[dofs.TRANSLATION]

    def group(self, item: FluidFilmBearing) -> Hashable:
        leaves, treedef = jax.tree_util.tree_flatten(item.geometry)
        return (model_of(item.geometry).name, treedef, tuple(np.shape(x) for x in leaves))

    def params(self, item: FluidFilmBearing) -> Mapping[str, Any]:
        if item.load is None:
            raise FieldError(
                f"{self.owner(item)}: field 'load' is None; give the static load on the journal "
                f"(N, global x, y), or fill it from the static analysis: "
                f"system = jaxrotor.with_static_loads(system, speed, ...).",
                field="load",
            )
        leaves = jax.tree_util.tree_leaves(item.geometry)
        return {"load": item.load, **{f"geometry_{i}": x for i, x in enumerate(leaves)}}

    def constants(self, item: FluidFilmBearing, spin: Mapping[str, int]) -> Mapping[str, float]:
        return {"spin": float(spin[item.shaft])}

    def kernel(self, p: Mapping[str, Any], ratios: Any, speed: Any, group: Hashable) -> dict:
        _, treedef, shapes = group
        geometry = jax.tree_util.tree_unflatten(
            treedef, [p[f"geometry_{i}"] for i in range(len(shapes))]
        )
        st = film_state(geometry, self.table_speed(ratios) * speed, p["load"], p["spin"])
        return {"K": st.K, "C": st.C}

    def frequency_corrected(self, group: Hashable) -> bool:
        """Tilting pads: K(w), C(w) at a harmonic's frequency (``frequency_correction``)."""
        return group[0] == "tilting"

    def frequency_correction(
        self, p: Mapping[str, Any], ratios: Any, speed: Any, group: Hashable, frequency: Any
    ) -> dict:
        _, treedef, shapes = group
        geometry = jax.tree_util.tree_unflatten(
            treedef, [p[f"geometry_{i}"] for i in range(len(shapes))]
        )
        own = self.table_speed(ratios) * speed
        dK, dC = pad_tilt_correction(geometry, own, p["load"], p["spin"], frequency)
        return {"K": dK, "C": dC}

    def check_speeds(self, item: FluidFilmBearing, speeds: np.ndarray, ratios: np.ndarray) -> None:
        """Zero speed, or a load the film cannot carry at the lowest shaft speed: ``FieldError``
        (the capacity grows with speed, so the lowest speed is the one to check)."""
        owner = self.owner(item)
        if item.load is None:
            self.params(item)  # raises, naming 'load'
        if any(is_traced(x) for x in (*jax.tree_util.tree_leaves(item.geometry), item.load)):
            return
        low = float(np.min(self.table_speed(ratios) * speeds))
        if not low > 0:
            raise FieldError(
                f"{owner}: the requested driving speeds put its shaft at {low:.6g} rad/s; a fluid "
                f"film carries no load at zero speed (its coefficients do not exist there). Start "
                f"the speed grid (field 'speeds') above 0, e.g. at a tenth of the rated speed, or "
                f"use a tabulated Bearing with clamp=True (jaxrotor.tabulate_fluid_film).",
                field="speeds",
            )
        spin = 1.0 if ratios[0] > 0 else -1.0
        st = film_state_jit(item.geometry, jnp.asarray(low), jnp.asarray(item.load), spin)
        if not bool(st.converged) and not isinstance(item.geometry, PlainJournal):
            # the type's own message (pads' films, pads that cannot hold the journal)
            from .. import bearings

            s = np.array([1.0, spin])
            frame = model_of(item.geometry).rotation_frame(item.geometry, spin)
            try:
                bearings.coefficients(frame, low, s * np.asarray(item.load))
            except FieldError as exc:
                raise FieldError(
                    f"{owner}: at its shaft's lowest requested speed {low:.6g} rad/s: {exc}",
                    field=exc.field,
                ) from None
            raise FieldError(
                f"{owner}: field 'load' {np.asarray(item.load).tolist()} N: no film "
                f"equilibrium at its shaft's lowest requested speed {low:.6g} rad/s.",
                field="load",
            )
        if not bool(st.converged):
            raise FieldError(
                f"{owner}: field 'load' {np.asarray(item.load).tolist()} N is more than the film "
                f"can carry at its shaft's lowest requested speed {low:.6g} rad/s "
                f"({low * 30 / math.pi:.6g} rpm): no equilibrium with eccentricity ratio below "
                f"max_eccentricity = {item.geometry.max_eccentricity} (reached "
                f"{float(st.eccentricity):.3g}). Raise the lowest speed, lower the "
                f"load, or raise the viscosity, length or diameter, or reduce the clearance.",
                field="load",
            )

    def file_comment(self, item: FluidFilmBearing, at: Callable[[str, int], str]) -> str:
        return f"{at(item.shaft, item.node)}; clearance in µm, viscosity Pa s, load N"

    def zeroed(self, item: FluidFilmBearing) -> NoReturn:
        raise ValueError(
            f"{self.owner(item)}: a fluid-film bearing has no zero-matrix form (its coefficients "
            f"follow from the geometry); it is kept in the uncoupled model."
        )

    def from_file(
        self,
        values: dict[str, Any],
        raw: dict[str, Any],
        fail: Callable[[str | None, str], NoReturn],
    ) -> FluidFilmBearing:
        """The geometry from the file's fields; the viscosity from ``viscosity`` (Pa s) or from
        the Walther line (ASTM D341) through ``nu_40_cSt`` and ``nu_100_cSt`` at the effective
        ``temperature_degC``, with ``oil_density`` (kg/m^3)."""
        load = values.pop("load", None)
        site = {k: values.pop(k) for k in _SITE}
        keys = {f.name: f.file_key for f in self.schema}
        geometry = geometry_from_file(values, keys, fail)
        return FluidFilmBearing(site["shaft"], site["node"], geometry=geometry, load=load)


_SITE = ("shaft", "node")


FLUID_FILM_BEARING = register(FluidFilmBearingKind())
