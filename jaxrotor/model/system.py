"""The system: shafts plus the components that load and couple them, with the DOF map.

Global DOF numbering: shafts in the order given, nodes in order along each shaft, the DOFs of
each node in the layout of ``jaxrotor.dofs`` (``[u, v, theta_x, theta_y, theta_z]``).
``System.dof(shaft, node, dof)`` gives a global index. Element-owned DOFs (a pedestal mass's
``u, v``; ``ElementKind.own_dofs``) follow all the node DOFs, element by element in kind and item
order: ``System.own_dof(kind, index, dof)`` gives their global index, ``System.dof_mask``
classifies them by kind with the node DOFs.

Components are element kinds (``jaxrotor.elements``): the built-in ones have their own keyword
(``disks``, ``bearings``, ``inter_shaft_bearings``, ``gears``); any registered kind can also be
given through ``elements``. ``System.items(kind)`` and ``System.components()`` iterate over them
generically.

Speeds: the first shaft is the driver. Its speed ratio is 1 unless its ``speed_ratio`` says
otherwise (e.g. -1 to spin about -Z). Every other shaft either gets its ratio through gear meshes
(``Omega_driven = -Omega_driving r_b1 / r_b2``, counter-rotation; ``z1 / z2`` when the mesh has
tooth counts) or has an explicit signed
``speed_ratio`` (shafts coupled only by bearings). ``System.speed_ratios()`` returns the signed
ratios as a traced array (they depend on the base radii, which are parameters); the spin
*directions* are static and fixed when the system is built.
"""

from __future__ import annotations

import copy
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .. import dofs
from .._pytree import pytree_dataclass
from .._validate import FieldError, any_traced, node_index
from ..elements import ElementKind, kind_of, kinds
from .components import Bearing, Disk, GearMesh, InterShaftBearing, Shaft
from .speed_plan import SpeedPlanError as SpeedPlanError
from .speed_plan import speed_plan

DOF_NAMES = dofs.NAMES
DOFS_PER_NODE = dofs.PER_NODE


class OwnedDofs(NamedTuple):
    """The DOFs one element owns (``ElementKind.own_dofs``), static: the kind's name, the
    element's index in ``System.items(kind)``, the local names (``jaxrotor.dofs.NAMES``), the
    shaft index and node of the element's first attached node, and the global index of the first
    owned DOF (the others follow, in ``names`` order)."""

    kind: str
    index: int
    names: tuple[str, ...]
    shaft: int
    node: int
    first: int


@pytree_dataclass(meta=("shaft_names", "n_nodes", "offsets", "spin", "plan", "owned"), eq=True)
class Topology:
    """Static structure derived from a system (hashable; part of the jit cache key).

    ``plan`` gives, in evaluation order, how each shaft's speed ratio is found:
    ``("driver", i)``, ``("explicit", i)``, ``("gear", i, from_shaft, gear_index)`` or
    ``("same", i, from_shaft)`` (a shaft coupling: ``ElementKind.same_speed``).
    ``owned``: the element-owned DOFs (``OwnedDofs``), in global order after the node DOFs.
    """

    shaft_names: tuple[str, ...]
    n_nodes: tuple[int, ...]
    offsets: tuple[int, ...]
    spin: tuple[int, ...]
    plan: tuple[tuple, ...]
    owned: tuple[OwnedDofs, ...] = ()

    @property
    def n_node_dof(self) -> int:
        """DOFs of the shaft nodes (the first ``n_node_dof`` global DOFs)."""
        return self.offsets[-1] + DOFS_PER_NODE * self.n_nodes[-1]

    @property
    def n_dof(self) -> int:
        """All DOFs: the nodes' and the element-owned ones."""
        return self.n_node_dof + sum(len(o.names) for o in self.owned)

    @property
    def owned_names(self) -> tuple[str, ...]:
        """Local name of each element-owned DOF, in global order (``jaxrotor.dofs.mask``)."""
        return tuple(d for o in self.owned for d in o.names)

    def dof_shafts(self) -> np.ndarray:
        """(n_dof,) shaft index of each global DOF: its node's shaft, or for an owned DOF the
        shaft of its element's first node (whose spin its whirl is judged against)."""
        nodes = np.repeat(np.arange(len(self.n_nodes)), np.asarray(self.n_nodes) * DOFS_PER_NODE)
        if not self.owned:
            return nodes
        own = np.concatenate([np.full(len(o.names), o.shaft) for o in self.owned])
        return np.concatenate([nodes, own])

    def shaft_index(self, name: str, owner: str = "", field: str = "shaft") -> int:
        try:
            return self.shaft_names.index(name)
        except ValueError:
            raise ValueError(
                f"{owner}: {field}={name!r} is not a shaft of this system; the shafts are "
                f"{list(self.shaft_names)}."
            ) from None


def _as_tuple(items: Any, kind: type, field: str) -> tuple:
    if isinstance(items, kind):  # one component given on its own
        return (items,)
    if isinstance(items, str | bytes | dict) or not hasattr(items, "__iter__"):
        raise FieldError(
            f"System: field '{field}' must be a list of jaxrotor.{kind.__name__} objects (or a "
            f"single one), got {type(items).__name__}.",
            field=field,
        )
    try:
        items = tuple(items)
    except TypeError:  # e.g. a 0-d numpy array
        raise FieldError(
            f"System: field '{field}' must be a list of jaxrotor.{kind.__name__} objects.",
            field=field,
        ) from None
    for it in items:
        if not isinstance(it, kind):
            raise FieldError(
                f"System: field '{field}' must hold jaxrotor.{kind.__name__} objects, got "
                f"{type(it).__name__}.",
                field=field,
            )
    return items


def _as_elements(items: Any) -> tuple:
    """The generic ``elements`` field: components of registered kinds."""
    if kind_of(items) is not None:
        return (items,)
    if isinstance(items, str | bytes | dict) or not hasattr(items, "__iter__"):
        raise FieldError(
            f"System: field 'elements' must be a list of components of registered element "
            f"kinds, got {type(items).__name__}.",
            field="elements",
        )
    items = tuple(items)
    for it in items:
        if kind_of(it) is None:
            raise FieldError(
                f"System: field 'elements' holds a {type(it).__name__}, which is not the "
                f"component of a registered element kind; register its kind with "
                f"jaxrotor.elements.register, or pass it through its own keyword.",
                field="elements",
            )
    return items


@pytree_dataclass(meta=("topology",))
class System:
    """A rotor train: any number of shafts coupled by gear meshes and inter-shaft bearings.

    Args:
      shafts: the shafts; the first is the driver (its speed is "the speed" everywhere).
      disks, bearings, inter_shaft_bearings, gears: components referring to shafts by name.
      elements: components of any other registered element kind (``jaxrotor.elements``);
        components of a built-in kind given here join their own field.

    Example:
      >>> import jaxrotor as jr
      >>> shaft = jr.Shaft("rotor", lengths=[0.25] * 4, outer_diameters=[0.05] * 4)
      >>> system = jr.System(shafts=[shaft],
      ...                    bearings=[jr.Bearing("rotor", 0, kxx=1e7, kyy=1e7),
      ...                              jr.Bearing("rotor", 4, kxx=1e7, kyy=1e7)])
      >>> system.n_dof, system.dof("rotor", 2, "v")
      (25, 11)
    """

    shafts: tuple[Shaft, ...]
    disks: tuple[Disk, ...] = ()
    bearings: tuple[Bearing, ...] = ()
    inter_shaft_bearings: tuple[InterShaftBearing, ...] = ()
    gears: tuple[GearMesh, ...] = ()
    elements: tuple[Any, ...] = ()
    topology: Topology = None  # derived; do not pass

    def __post_init__(self):
        shafts = _as_tuple(self.shafts, Shaft, "shafts")
        if not shafts:
            raise FieldError(
                "System: field 'shafts' is empty; give at least one jaxrotor.Shaft.", field="shafts"
            )
        names = tuple(s.name for s in shafts)
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"System: shaft names must be unique; repeated: {dup}.")
        own: dict[str, list] = {}
        for k in kinds():
            own[k.name] = list(
                _as_tuple(getattr(self, k.field), k.component, k.field) if k.field else ()
            )
        for it in _as_elements(self.elements):
            own[kind_of(it).name].append(it)
        n_nodes = tuple(s.n_nodes for s in shafts)
        offsets = tuple(int(x) for x in np.cumsum([0, *n_nodes[:-1]]) * DOFS_PER_NODE)
        probe = Topology(names, n_nodes, offsets, (), ())
        for k in kinds():
            for it in own[k.name]:
                owner = k.owner(it)
                for sfield, nfield in k.nodes:
                    shaft = getattr(it, sfield)
                    i = probe.shaft_index(shaft, owner, sfield)
                    node_index(getattr(it, nfield), n_nodes[i], nfield, owner, shaft)
                k.validate(it, probe.shaft_index)
        gears = tuple(it for k in kinds() if k.sets_speed_ratio for it in own[k.name])
        links = tuple(
            (*(s for s, _ in k.node_refs(it)[:2]), k.owner(it))
            for k in kinds()
            if k.same_speed
            for it in own[k.name]
        )
        plan, spin = speed_plan(shafts, gears, probe, links)
        owned = _owned_dofs(own, probe, offsets[-1] + DOFS_PER_NODE * n_nodes[-1])
        object.__setattr__(self, "shafts", shafts)
        for k in kinds():
            if k.field:
                object.__setattr__(self, k.field, tuple(own[k.name]))
        extra = tuple(it for k in kinds() if not k.field for it in own[k.name])
        object.__setattr__(self, "elements", extra)
        topology = Topology(names, n_nodes, offsets, spin, plan, owned)
        object.__setattr__(self, "topology", topology)

    # ----------------------------------------------------------------------------- components
    def items(self, kind: ElementKind | str) -> tuple:
        """The components of one element kind (a registered ``ElementKind`` or its name)."""
        kind = _kind_named(kind, "System.items")
        if kind.field:
            return getattr(self, kind.field)
        return tuple(it for it in self.elements if type(it) is kind.component)

    def components(self) -> list[tuple[ElementKind, tuple]]:
        """``(kind, components)`` of every registered kind with components here, in registry
        order."""
        return [(k, self.items(k)) for k in kinds() if self.items(k)]

    def with_items(self, new: dict[str, tuple]) -> System:
        """A copy with the components of the kinds named in ``new`` replaced by as many of the
        same structure (same nodes and groups; not re-validated, the values may be traced)."""
        out = copy.copy(self)
        for k in kinds():
            if k.name not in new:
                continue
            items = tuple(new[k.name])
            if len(items) != len(self.items(k)):
                raise ValueError(
                    f"System.with_items: kind {k.name!r} has {len(self.items(k))} components, "
                    f"got {len(items)}; use replace_components to change the structure."
                )
            if k.owns_dofs() and [k.own_dofs(a) for a in items] != [
                k.own_dofs(b) for b in self.items(k)
            ]:
                raise ValueError(
                    f"System.with_items: the new {k.label} own other DOFs than the old ones "
                    f"(own_dofs); use replace_components to change the structure."
                )
            if k.field:
                object.__setattr__(out, k.field, items)
            else:
                it = iter(items)
                elements = tuple(next(it) if type(e) is k.component else e for e in out.elements)
                object.__setattr__(out, "elements", elements)
        return out

    def component_summary(self) -> str:
        """The components by kind, with the kinds' report labels: ``"2 disks, 4 bearings"``."""
        return ", ".join(f"{len(items)} {k.label}" for k, items in self.components()) or "none"

    def replace_components(self, new: dict[str, tuple], shafts: Any = None) -> System:
        """A system with the components of the kinds named in ``new`` (kind name -> tuple)
        replaced (and the shafts, if given); validated like any ``System``."""
        fields: dict[str, Any] = {"shafts": self.shafts if shafts is None else shafts}
        extra = []
        for k in kinds():
            items = tuple(new.get(k.name, self.items(k)))
            if k.field:
                fields[k.field] = items
            else:
                extra += items
        return System(**fields, elements=tuple(extra))

    # ----------------------------------------------------------------------------- DOF map
    @property
    def n_dof(self) -> int:
        return self.topology.n_dof

    def shaft_index(self, shaft: str | int) -> int:
        if isinstance(shaft, int):
            if not 0 <= shaft < len(self.shafts):
                raise ValueError(f"shaft index {shaft} is outside 0..{len(self.shafts) - 1}.")
            return shaft
        return self.topology.shaft_index(shaft, "System")

    def dof(self, shaft: str | int, node: int, dof: str | int) -> int:
        """Global index of DOF ``dof`` ('u', 'v', 'theta_x', 'theta_y', 'theta_z' or 0..4)."""
        i = self.shaft_index(shaft)
        node_index(node, self.topology.n_nodes[i], "node", "System.dof", self.shafts[i].name)
        return self.topology.offsets[i] + DOFS_PER_NODE * node + dofs.local_index(dof, "System.dof")

    def own_dofs(self, kind: ElementKind | str, index: int) -> np.ndarray:
        """The global indices of the DOFs owned by element ``index`` of ``kind`` (its position
        in ``items(kind)``), in its ``own_dofs`` order; empty if it owns none."""
        kind = _kind_named(kind, "System.own_dofs")
        n = len(self.items(kind))
        if isinstance(index, bool) or not isinstance(index, int | np.integer) or not 0 <= index < n:
            raise ValueError(
                f"System.own_dofs: index must be an element of kind {kind.name!r}, 0..{n - 1}, "
                f"got {index!r}."
            )
        for o in self.topology.owned:
            if o.kind == kind.name and o.index == index:
                return o.first + np.arange(len(o.names))
        return np.zeros(0, dtype=np.int64)

    def own_dof(self, kind: ElementKind | str, index: int, dof: str | int) -> int:
        """Global index of the owned DOF ``dof`` (a name of ``jaxrotor.dofs.NAMES``) of element
        ``index`` of ``kind``."""
        kind = _kind_named(kind, "System.own_dof")
        idx = self.own_dofs(kind, index)
        name = dofs.NAMES[dofs.local_index(dof, "System.own_dof")]
        names = next(
            (o.names for o in self.topology.owned if o.kind == kind.name and o.index == index), ()
        )
        if name not in names:
            raise ValueError(
                f"System.own_dof: {kind.owner(self.items(kind)[index])} owns the DOFs "
                f"{list(names)}, not {name!r}."
            )
        return int(idx[names.index(name)])

    def node_dofs(self, shaft: str | int, node: int) -> np.ndarray:
        """The global indices of a node's DOFs, in the order ``DOF_NAMES``."""
        return dofs.node_dofs(self.dof(shaft, node, 0))

    def dof_table(self) -> list[tuple[str, int | None, str]]:
        """``(shaft, node, dof name)`` of every global DOF, in global order; an element-owned
        DOF is ``("<kind>[<index>]", None, dof name)``."""
        out: list[tuple[str, int | None, str]] = [
            (s.name, n, d) for s in self.shafts for n in range(s.n_nodes) for d in DOF_NAMES
        ]
        owned = self.topology.owned
        return out + [(f"{o.kind}[{o.index}]", None, d) for o in owned for d in o.names]

    def dof_mask(self, kind: str) -> np.ndarray:
        """Boolean mask of the 'lateral' (u, v, theta_x, theta_y), 'torsional' (theta_z) or
        'translational' (u, v) DOFs, of the nodes and the element-owned DOFs alike."""
        if kind not in ("lateral", "torsional", "translational"):
            raise ValueError(
                f"dof_mask: kind must be 'lateral', 'torsional' or 'translational', got {kind!r}."
            )
        return dofs.mask(kind, self.n_dof, self.topology.owned_names)

    # ----------------------------------------------------------------------------- speeds
    def speed_ratios(self) -> jax.Array:
        """Signed speed of each shaft per unit driving speed, shape (n_shafts,) (traced).

        With concrete ratios and gear radii the arithmetic is done in numpy (the same IEEE
        operations, so the same values) and only the result becomes a JAX array (by
        ``jax.device_put``, which compiles nothing): no small XLA programs are compiled for it
        in a fresh process.
        """
        leaves = [s.speed_ratio for s in self.shafts]
        leaves += [(g.driving_base_radius, g.driven_base_radius) for g in self.gears]
        xp: Any = jnp if any_traced(leaves) else np
        ratios: list[Any] = [None] * len(self.shafts)
        for step in self.topology.plan:
            kind, i = step[0], step[1]
            if kind == "driver":
                r = self.shafts[i].speed_ratio
                ratios[i] = xp.asarray(1.0 if r is None else r, dtype=xp.float64)
            elif kind == "explicit":
                ratios[i] = xp.asarray(self.shafts[i].speed_ratio, dtype=xp.float64)
            elif kind == "same":
                ratios[i] = ratios[step[2]]
            else:
                _, _, j, k = step
                g = self.gears[k]
                rb1, rb2 = g.ratio_terms(xp)  # tooth counts when given, else base radii
                if self.topology.shaft_names[i] == g.driven_shaft:
                    ratios[i] = -ratios[j] * rb1 / rb2
                else:
                    ratios[i] = -ratios[j] * rb2 / rb1
        return jax.device_put(xp.stack(ratios)) if xp is np else jnp.stack(ratios)

    def shaft_nodes(self, shaft: str | int) -> int:
        return self.topology.n_nodes[self.shaft_index(shaft)]


def _kind_named(kind: ElementKind | str, owner: str) -> ElementKind:
    """A registered kind from itself or its name (``ValueError`` naming the kinds)."""
    if not isinstance(kind, str):
        return kind
    found = [k for k in kinds() if k.name == kind]
    if not found:
        raise ValueError(
            f"{owner}: {kind!r} is not a registered element kind; kinds are "
            f"{[k.name for k in kinds()]}."
        )
    return found[0]


def _owned_dofs(own: dict[str, list], topo: Topology, first: int) -> tuple[OwnedDofs, ...]:
    """The element-owned DOFs of the components ``own`` (kind name -> items, in item order),
    numbered from ``first`` (after the node DOFs), kind by kind in registry order."""
    out = []
    for k in kinds():
        if not k.owns_dofs():
            continue
        by_group: dict = {}
        for j, it in enumerate(own[k.name]):
            owner = k.owner(it)
            names = dofs.owned_names(k.own_dofs(it), owner)
            group = k.group(it)
            if by_group.setdefault(group, names) != names:
                raise ValueError(
                    f"{owner}: owns the DOFs {list(names)} but another element of its group owns "
                    f"{list(by_group[group])}; kind {k.name!r} must put what its elements own in "
                    f"its group (ElementKind.group), since one group shares one kernel."
                )
            if not names:
                continue
            shaft, node = k.node_refs(it)[0]
            out.append(OwnedDofs(k.name, j, names, topo.shaft_index(shaft), node, first))
            first += len(names)
    return tuple(out)
