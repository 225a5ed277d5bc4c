"""A complete analysis case: the system, its unbalances, the probes to report, and a speed range.

This is what a model file holds and what the command line runs. ``Model`` is a plain frozen
dataclass (not a pytree): the differentiable parts are ``system`` and ``unbalances``.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numpy as np

from .._validate import FieldError, float_array, node_index, positive
from .components import Unbalance
from .excitations import (
    GearExcitations,
    GearRunout,
    MeshStiffnessVariation,
    TransmissionError,
    with_mesh_teeth,
)
from .system import System


def _items(items, kinds: tuple[type, ...], field: str, what: str) -> tuple:
    """``items`` as a tuple whose entries are instances of ``kinds``; one ``Unbalance`` or
    ``Probe`` given on its own is accepted as a list of one."""
    if isinstance(items, Unbalance | Probe):
        return (items,)
    if isinstance(items, str | bytes | dict) or not hasattr(items, "__iter__"):
        raise FieldError(
            f"Model: field '{field}' must be a list of {what} objects, got {type(items).__name__}.",
            field=field,
        )
    try:
        items = tuple(items)
    except TypeError:  # e.g. a 0-d numpy array
        raise FieldError(
            f"Model: field '{field}' must be a list of {what} objects, got {type(items).__name__}.",
            field=field,
        ) from None
    for it in items:
        if not isinstance(it, kinds):
            raise FieldError(
                f"Model: field '{field}' must hold {what} objects, got {type(it).__name__}.",
                field=field,
            )
    return items


class Probe(NamedTuple):
    """A named measurement location: a node of a shaft (lateral displacement)."""

    name: str
    shaft: str
    node: int


@dataclasses.dataclass(frozen=True)
class Model:
    """System + unbalances + probes + analysis settings.

    Attributes:
      name: short identifier (used for output folders).
      system: the rotor train.
      unbalances: the unbalance set to analyse.
      probes: locations to report.
      speed_range: (lo, hi) driving speed range (rad/s) for the response sweep.
      rated_speed: rated driving speed (rad/s) for orbits and single-speed results.
      description: free text.
      assumptions: list of modelling assumptions (data the source does not give).
      gear_excitations: the gear runouts, transmission errors, mesh-stiffness variations and
        driving torque (``GearExcitations``), or None; reported by ``jaxrotor run`` when given.
        Their mesh indices are checked against ``system.gears`` and the tooth counts settled
        (``excitations.with_mesh_teeth``); one with nothing in it is None.
    """

    name: str
    system: System
    unbalances: tuple[Unbalance, ...]
    probes: tuple[Probe, ...] = ()
    speed_range: tuple[float, float] | None = None
    rated_speed: float | None = None
    description: str = ""
    assumptions: tuple[str, ...] = ()
    gear_excitations: GearExcitations | None = None

    def __post_init__(self):
        # The one validation of a Model: the file reader (jaxrotor.io.toml) builds its Model
        # through here too, turning these errors into located ModelFileErrors.
        if not isinstance(self.name, str) or not self.name.strip():
            raise FieldError(
                f"Model: field 'name' must be a non-empty string (used to name the report "
                f"folder), got {self.name!r}.",
                field="name",
            )
        owner = f"Model {self.name!r}"
        if not isinstance(self.system, System):
            raise FieldError(
                f"{owner}: field 'system' must be a jaxrotor.System, got "
                f"{type(self.system).__name__}.",
                field="system",
            )
        object.__setattr__(
            self,
            "unbalances",
            _items(self.unbalances, (Unbalance,), "unbalances", "jaxrotor.Unbalance"),
        )
        topo = self.system.topology
        for j, u in enumerate(self.unbalances):
            who = f"{owner}: unbalances[{j}]"
            i = topo.shaft_index(u.shaft, who)
            node_index(u.node, topo.n_nodes[i], "node", who, u.shaft)
        probes = []
        for j, p in enumerate(
            _items(self.probes, (tuple, list), "probes", "Probe(name, shaft, node)")
        ):
            if len(p) != 3:
                raise FieldError(
                    f"{owner}: field 'probes' entry {j} is {p!r}; give Probe(name, shaft, node).",
                    field="probes",
                )
            p = Probe(*p)
            if not isinstance(p.name, str) or not p.name:
                raise FieldError(
                    f"{owner}: field 'probes' entry {j} has name {p.name!r}; give a non-empty "
                    f"string.",
                    field="probes",
                )
            if p.name in (q.name for q in probes):
                raise FieldError(
                    f"{owner}: field 'probes' has the name {p.name!r} twice; probe names must "
                    f"be unique.",
                    field="probes",
                )
            if not isinstance(p.shaft, str):
                raise ValueError(
                    f"{owner}: probe {p.name!r} has shaft {p.shaft!r}; give the shaft's name."
                )
            i = topo.shaft_index(p.shaft, f"{owner}: probe {p.name!r}")
            node_index(p.node, topo.n_nodes[i], "node", f"{owner}: probe {p.name!r}", p.shaft)
            probes.append(Probe(p.name, p.shaft, int(p.node)))
        object.__setattr__(self, "probes", tuple(probes))
        if self.speed_range is not None:
            rng = float_array(self.speed_range, "speed_range", owner)
            if np.shape(rng) != (2,) or not 0 <= float(rng[0]) < float(rng[1]):
                raise FieldError(
                    f"{owner}: field 'speed_range' must be (lo, hi) rad/s with 0 <= lo < hi "
                    f"(finite), got {self.speed_range}.",
                    field="speed_range",
                )
            object.__setattr__(self, "speed_range", (float(rng[0]), float(rng[1])))
        if self.rated_speed is not None:
            rated = positive(self.rated_speed, "rated_speed", owner, unit="rad/s")
            if np.shape(rated) != ():
                raise FieldError(
                    f"{owner}: field 'rated_speed' must be a scalar (rad/s).", field="rated_speed"
                )
            object.__setattr__(self, "rated_speed", float(rated))
        if not isinstance(self.description, str):
            raise FieldError(f"{owner}: field 'description' must be a string.", field="description")
        if isinstance(self.assumptions, str):
            raise FieldError(
                f"{owner}: field 'assumptions' must be a list of strings, not one.",
                field="assumptions",
            )
        object.__setattr__(self, "assumptions", tuple(self.assumptions))
        if not all(isinstance(a, str) for a in self.assumptions):
            raise FieldError(
                f"{owner}: field 'assumptions' must hold strings only.", field="assumptions"
            )
        object.__setattr__(self, "gear_excitations", _gear_excitations(self, owner))

    def probe(self, name: str) -> Probe:
        for p in self.probes:
            if p.name == name:
                return p
        raise ValueError(
            f"Model {self.name!r}: no probe named {name!r}; probes are "
            f"{[p.name for p in self.probes]}."
        )


def _gear_excitations(model: Model, owner: str) -> GearExcitations | None:
    """``model.gear_excitations`` checked against its system (mesh indices, tooth counts, one
    variation per mesh, a positive torque); an empty one is None."""
    ex = model.gear_excitations
    if ex is None:
        return None
    if not isinstance(ex, GearExcitations):
        raise FieldError(
            f"{owner}: field 'gear_excitations' must be a jaxrotor.model.excitations."
            f"GearExcitations or None, got {type(ex).__name__}.",
            field="gear_excitations",
        )
    n = len(model.system.gears)
    parts = {}
    for field, cls in (
        ("runouts", GearRunout),
        ("transmission_errors", TransmissionError),
        ("variations", MeshStiffnessVariation),
    ):
        items = getattr(ex, field)
        items = (items,) if isinstance(items, cls) else tuple(items)
        out = []
        for j, it in enumerate(items):
            who = f"{owner}: gear_excitations.{field}[{j}]"
            if not isinstance(it, cls):
                raise FieldError(
                    f"{who} must be a {cls.__name__}, got {type(it).__name__}.",
                    field="gear_excitations",
                )
            if cls is GearRunout:
                if it.mesh >= n:
                    raise FieldError(
                        f"{who}: mesh {it.mesh}, but the system has {n} gear mesh(es).",
                        field="gear_excitations",
                    )
                out.append(it)
            else:
                out.append(with_mesh_teeth(model.system, it, who))
        parts[field] = tuple(out)
    meshes = [v.mesh for v in parts["variations"]]
    if len(set(meshes)) != len(meshes):
        raise FieldError(
            f"{owner}: gear_excitations.variations has two for one mesh ({meshes}); give one "
            f"MeshStiffnessVariation per mesh (all its harmonics in it).",
            field="gear_excitations",
        )
    torque = ex.torque
    if torque is not None:
        torque = float(positive(torque, "gear_excitations.torque", owner, unit="N m"))
    out = GearExcitations(torque=torque, **parts)
    return None if out.empty else out
