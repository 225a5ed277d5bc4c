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
of each arc) are in the global frame, from +X towards +Y, whatever the shaft's spin. The
solver of ``jaxrotor.bearings`` takes a journal spinning from x towards y; for a shaft
spinning about -Z (a counter-rotating pinion) the element solves the mirror image (``y -> -y``,
``S = diag(1, -1)``): arcs ``[a, e] -> [-(a + e), e]``, load ``W -> S W``, and gives
``K = S K' S``, ``C = S C' S``. So the default 360-degree arc (groove at +Y, at the top) stays
at the top for both senses of rotation.

**The static load** ``load`` (N, (2,), global x, y) is the force the rotor applies TO the
journal (gravity on a horizontal rotor: ``(0, -W)``), as in ``jaxrotor.bearings``. Give it, or
fill it from the static analysis of the train (``jaxrotor.analysis.statics``:
``with_static_loads``). It is constant over a sweep.

**Where the film has no solution** (zero speed, or a load beyond what the film carries at that
speed: eccentricity above ``geometry.max_eccentricity``), ``K`` and ``C`` are NaN in traced code,
which the solves flag (``status.OUT_OF_TABLE``); with concrete speeds every entry point raises
before computing (``check_speeds``: ``FieldError`` naming the field), never a silent NaN. The
capacity check evaluates the equilibrium at the lowest requested shaft speed (the film's
capacity grows with speed: the Sommerfeld number is proportional to it).

**Bearing types.** ``geometry`` holds a ``jaxrotor.bearings.PlainJournal`` today (model-file
``type = "plain"``); a type is one entry of ``MODELS`` (its geometry class, its frame mirror,
its ``operating_point`` and ``film_force``; ``jaxrotor.elements._film_models``), so a
tilting-pad bearing is one more entry.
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
from ..bearings.viscosity import walther_viscosity
from ._film_models import MODELS as MODELS
from ._film_models import FilmModel as FilmModel
from ._film_models import FilmState as FilmState
from ._film_models import film_force as film_force
from ._film_models import film_start as film_start
from ._film_models import film_state as film_state
from ._film_models import film_state_jit as film_state_jit
from ._film_models import model_of as model_of
from .bearing import Bearing
from .protocol import ElementKind, Field, register

# ------------------------------------------------------------------ the component
_DEFAULT_ARCS = np.asarray(PlainJournal.__dataclass_fields__["arcs"].default, dtype=np.float64)


@pytree_dataclass(meta=("shaft", "node"))
class FluidFilmBearing:
    """Fluid-film bearing to ground at a shaft node, its coefficients computed from its geometry
    at its own shaft's speed (see the module docstring).

    Attributes:
      shaft, node: where the journal is.
      geometry: the bearing (``jaxrotor.bearings.PlainJournal``: diameter, length, clearance,
        viscosity, arcs, mesh). Its angles are in the global frame, from +X towards +Y.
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
        """The arcs (rad), or ``None`` for the default 360-degree arc (not written to files)."""
        a = self.geometry.arcs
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
    def max_eccentricity(self) -> float:
        return self.geometry.max_eccentricity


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
        Field("type", "str", default="plain", doc='bearing type: "plain" (PlainJournal)'),
        Field("diameter", "num", unit="mm", required=True, check="positive"),
        Field("length", "num", unit="mm", required=True, check="positive"),
        Field("clearance", "num", unit="um", required=True, check="positive", doc="radial"),
        Field("viscosity", "num", check="positive", doc="Pa s"),
        Field("nu_40", "num", unit="cSt", check="positive", write=False, doc="at 40 degC"),
        Field("nu_100", "num", unit="cSt", check="positive", write=False, doc="at 100 degC"),
        Field("oil_density", "num", check="positive", write=False, doc="kg/m^3"),
        Field("temperature", "num", unit="degC", write=False, doc="effective film temperature"),
        Field("load", "nums", doc="N, (x, y) on the journal"),
        Field("arcs", "nums", unit="deg", doc="[leading edge, extent] pairs"),
        Field("n_theta", "int", default=PlainJournal.__dataclass_fields__["n_theta"].default),
        Field("n_z", "int", default=PlainJournal.__dataclass_fields__["n_z"].default),
        Field("cavitation", "str", default="reynolds"),
        Field(
            "max_eccentricity",
            "num",
            default=PlainJournal.__dataclass_fields__["max_eccentricity"].default,
        ),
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
        kind = values.pop("type")
        if kind not in MODELS:
            fail("type", f"must be one of {list(MODELS)}, got {kind!r}.")
        walther = ("nu_40", "nu_100", "oil_density", "temperature")
        given = [k for k in walther if k in values]
        keys = {f.name: f.file_key for f in self.schema}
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
        if "arcs" in values:
            arcs = np.asarray(values["arcs"], dtype=np.float64)
            if arcs.size % 2:
                fail("arcs_deg", "must hold [leading edge, extent] pairs (an even count).")
            values["arcs"] = arcs.reshape(-1, 2)
        load = values.pop("load", None)
        # a PlainJournal FieldError names its field, which the reader places at the file key
        geometry = PlainJournal(**{k: v for k, v in values.items() if k not in _SITE})
        return FluidFilmBearing(values["shaft"], values["node"], geometry=geometry, load=load)


_SITE = ("shaft", "node")


# ------------------------------------------------------------------ tabulated mode
def tabulate_fluid_film(system: Any, speeds: Any, *, clamp: bool = False) -> Any:
    """``system`` with every ``FluidFilmBearing`` replaced by a tabulated ``Bearing``: the
    tabulated mode (see the module docstring).

    ``speeds``: driving speeds (rad/s, > 0, strictly increasing); each bearing's table is at
    its own shaft's speeds ``|r_s| speeds`` (one compiled call of
    ``jaxrotor.bearings.coefficients`` per bearing, in the shaft's frame of rotation). With
    concrete inputs, a speed or load the film cannot carry raises ``ValueError`` naming it.
    Called inside a differentiated function, the tables are differentiable functions of the
    geometry. ``clamp``: the tables' ``clamp`` (hold the end values outside them).
    """
    from .. import bearings

    items = system.items(FLUID_FILM_BEARING)
    if not items:
        return system
    ratios = np.asarray(system.speed_ratios())
    spins = dict(zip(system.topology.shaft_names, system.topology.spin, strict=True))
    grid = np.asarray(speeds, dtype=np.float64) if not is_traced(speeds) else speeds
    out = []
    for b in items:
        owner = FLUID_FILM_BEARING.owner(b)
        if b.load is None:
            FLUID_FILM_BEARING.params(b)  # raises, naming 'load'
        own = abs(float(ratios[system.shaft_index(b.shaft)])) * grid
        spin = spins[b.shaft]
        model = model_of(b.geometry, owner)
        s = np.array([1.0, float(spin)])
        geometry = model.rotation_frame(b.geometry, float(spin))
        try:
            eq = bearings.coefficients(geometry, own, s * b.load)
        except FieldError as exc:
            raise FieldError(f"{owner}: {exc}", field=exc.field) from None
        mirror = np.outer(s, s)
        K, C = eq.K * mirror, eq.C * mirror
        coeffs = {
            f"{m}{i}{j}": X[:, a, c]
            for m, X in (("k", K), ("c", C))
            for a, i in enumerate("xy")
            for c, j in enumerate("xy")
        }
        out.append(Bearing(b.shaft, b.node, speeds=own, clamp=clamp, **coeffs))
    return system.replace_components(
        {"fluid_film_bearing": (), "bearing": (*system.bearings, *out)}
    )


FLUID_FILM_BEARING = register(FluidFilmBearingKind())
