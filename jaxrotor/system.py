"""The system: shafts plus the components that load and couple them, with the DOF map.

Global DOF numbering: shafts in the order given, nodes in order along each shaft, 5 DOFs per node
``[u, v, theta_x, theta_y, theta_z]``. ``System.dof(shaft, node, dof)`` gives a global index.

Speeds: the first shaft is the driver. Its speed ratio is 1 unless its ``speed_ratio`` says
otherwise (e.g. -1 to spin about -Z). Every other shaft either gets its ratio through gear meshes
(``Omega_driven = -Omega_driving r_b1 / r_b2``, counter-rotation) or has an explicit signed
``speed_ratio`` (shafts coupled only by bearings). ``System.speed_ratios()`` returns the signed
ratios as a traced array (they depend on the base radii, which are parameters); the spin
*directions* are static and fixed when the system is built.
"""

from __future__ import annotations

from typing import Any

import jax.numpy as jnp
import numpy as np

from ._pytree import pytree_dataclass
from ._validate import is_traced, node_index
from .components import Bearing, Disk, GearMesh, InterShaftBearing, Shaft

DOF_NAMES = ("u", "v", "theta_x", "theta_y", "theta_z")
DOFS_PER_NODE = 5
_DOF_ALIASES = {
    "u": 0,
    "x": 0,
    "v": 1,
    "y": 1,
    "theta_x": 2,
    "tx": 2,
    "theta_y": 3,
    "ty": 3,
    "theta_z": 4,
    "tz": 4,
}


@pytree_dataclass(meta=("shaft_names", "n_nodes", "offsets", "spin", "plan"), eq=True)
class Topology:
    """Static structure derived from a system (hashable; part of the jit cache key).

    ``plan`` gives, in evaluation order, how each shaft's speed ratio is found:
    ``("driver", i)``, ``("explicit", i)`` or ``("gear", i, from_shaft, gear_index)``.
    """

    shaft_names: tuple[str, ...]
    n_nodes: tuple[int, ...]
    offsets: tuple[int, ...]
    spin: tuple[int, ...]
    plan: tuple[tuple, ...]

    @property
    def n_dof(self) -> int:
        return self.offsets[-1] + DOFS_PER_NODE * self.n_nodes[-1]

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
        raise ValueError(
            f"System: field '{field}' must be a list of jaxrotor.{kind.__name__} objects (or a "
            f"single one), got {type(items).__name__}."
        )
    try:
        items = tuple(items)
    except TypeError:  # e.g. a 0-d numpy array
        raise ValueError(
            f"System: field '{field}' must be a list of jaxrotor.{kind.__name__} objects."
        ) from None
    for it in items:
        if not isinstance(it, kind):
            raise ValueError(
                f"System: field '{field}' must hold jaxrotor.{kind.__name__} objects, got "
                f"{type(it).__name__}."
            )
    return items


@pytree_dataclass(meta=("topology",))
class System:
    """A rotor train: any number of shafts coupled by gear meshes and inter-shaft bearings.

    Args:
      shafts: the shafts; the first is the driver (its speed is "the speed" everywhere).
      disks, bearings, inter_shaft_bearings, gears: components referring to shafts by name.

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
    topology: Topology = None  # derived; do not pass

    def __post_init__(self):
        shafts = _as_tuple(self.shafts, Shaft, "shafts")
        if not shafts:
            raise ValueError("System: field 'shafts' is empty; give at least one jaxrotor.Shaft.")
        names = tuple(s.name for s in shafts)
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"System: shaft names must be unique; repeated: {dup}.")
        disks = _as_tuple(self.disks, Disk, "disks")
        bearings = _as_tuple(self.bearings, Bearing, "bearings")
        isb = _as_tuple(self.inter_shaft_bearings, InterShaftBearing, "inter_shaft_bearings")
        gears = _as_tuple(self.gears, GearMesh, "gears")
        n_nodes = tuple(s.n_nodes for s in shafts)
        offsets = tuple(int(x) for x in np.cumsum([0, *n_nodes[:-1]]) * DOFS_PER_NODE)
        probe = Topology(names, n_nodes, offsets, (), ())

        def check(shaft, node, owner, sfield="shaft", nfield="node"):
            i = probe.shaft_index(shaft, owner, sfield)
            node_index(node, n_nodes[i], nfield, owner, shaft)

        for d in disks:
            check(d.shaft, d.node, f"Disk(shaft={d.shaft!r}, node={d.node})")
        for b in bearings:
            check(b.shaft, b.node, f"Bearing(shaft={b.shaft!r}, node={b.node})")
        for b in isb:
            owner = f"InterShaftBearing({b.shaft_a!r}, {b.shaft_b!r})"
            check(b.shaft_a, b.node_a, owner, "shaft_a", "node_a")
            check(b.shaft_b, b.node_b, owner, "shaft_b", "node_b")
            if b.speed_shaft is not None:
                probe.shaft_index(b.speed_shaft, owner, "speed_shaft")
        for g in gears:
            owner = f"GearMesh({g.driving_shaft!r} -> {g.driven_shaft!r})"
            check(g.driving_shaft, g.driving_node, owner, "driving_shaft", "driving_node")
            check(g.driven_shaft, g.driven_node, owner, "driven_shaft", "driven_node")
        plan, spin = _speed_plan(shafts, gears, probe)
        object.__setattr__(self, "shafts", shafts)
        object.__setattr__(self, "disks", disks)
        object.__setattr__(self, "bearings", bearings)
        object.__setattr__(self, "inter_shaft_bearings", isb)
        object.__setattr__(self, "gears", gears)
        object.__setattr__(self, "topology", Topology(names, n_nodes, offsets, spin, plan))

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
        if isinstance(dof, str):
            if dof not in _DOF_ALIASES:
                raise ValueError(f"System.dof: dof {dof!r} is not one of {DOF_NAMES}.")
            dof = _DOF_ALIASES[dof]
        if not 0 <= int(dof) < DOFS_PER_NODE:
            raise ValueError(f"System.dof: dof {dof} is outside 0..4 {DOF_NAMES}.")
        return self.topology.offsets[i] + DOFS_PER_NODE * node + int(dof)

    def node_dofs(self, shaft: str | int, node: int) -> np.ndarray:
        """The 5 global indices of a node, in the order ``DOF_NAMES``."""
        return self.dof(shaft, node, 0) + np.arange(DOFS_PER_NODE)

    def dof_table(self) -> list[tuple[str, int, str]]:
        """``(shaft, node, dof name)`` of every global DOF, in global order."""
        return [(s.name, n, d) for s in self.shafts for n in range(s.n_nodes) for d in DOF_NAMES]

    def dof_mask(self, kind: str) -> np.ndarray:
        """Boolean mask of 'lateral' (u, v, theta_x, theta_y) or 'torsional' (theta_z) DOFs."""
        per_node = np.array([kind == "lateral"] * 4 + [kind == "torsional"])
        if kind not in ("lateral", "torsional"):
            raise ValueError(f"dof_mask: kind must be 'lateral' or 'torsional', got {kind!r}.")
        return np.tile(per_node, self.n_dof // DOFS_PER_NODE)

    # ----------------------------------------------------------------------------- speeds
    def speed_ratios(self):
        """Signed speed of each shaft per unit driving speed, shape (n_shafts,) (traced)."""
        ratios: list[Any] = [None] * len(self.shafts)
        for step in self.topology.plan:
            kind, i = step[0], step[1]
            if kind == "driver":
                r = self.shafts[i].speed_ratio
                ratios[i] = jnp.asarray(1.0 if r is None else r, dtype=jnp.float64)
            elif kind == "explicit":
                ratios[i] = jnp.asarray(self.shafts[i].speed_ratio, dtype=jnp.float64)
            else:
                _, _, j, k = step
                g = self.gears[k]
                rb1, rb2 = g.driving_base_radius, g.driven_base_radius
                if self.topology.shaft_names[i] == g.driven_shaft:
                    ratios[i] = -ratios[j] * rb1 / rb2
                else:
                    ratios[i] = -ratios[j] * rb2 / rb1
        return jnp.stack(ratios)

    def shaft_nodes(self, shaft: str | int) -> int:
        return self.topology.n_nodes[self.shaft_index(shaft)]


def _speed_plan(shafts, gears, topo: Topology):
    """Order in which shaft speed ratios are found, and the static spin direction of each."""
    n = len(shafts)
    spin: list[int | None] = [None] * n
    plan: list[tuple] = []
    for s in shafts:
        if is_traced(s.speed_ratio):
            raise ValueError(
                f"Shaft '{s.name}': field 'speed_ratio' is traced (the System is being built "
                f"inside jit/grad/vmap); its sign sets the static spin direction, so it must be "
                f"concrete when the System is built. Build the System outside the transformation "
                f"and pass it in: its speed_ratio is then a differentiable leaf."
            )
    r0 = shafts[0].speed_ratio
    spin[0] = 1 if r0 is None or float(r0) > 0 else -1
    plan.append(("driver", 0))
    edges = []
    for k, g in enumerate(gears):
        a = topo.shaft_index(g.driving_shaft)
        b = topo.shaft_index(g.driven_shaft)
        edges.append((a, b, k))
    for i in range(1, n):
        if shafts[i].speed_ratio is not None:
            geared = [k for a, b, k in edges if i in (a, b)]
            if geared:
                raise ValueError(
                    f"Shaft '{shafts[i].name}': it has an explicit 'speed_ratio' and is also "
                    f"driven through gear mesh {geared[0]}; remove 'speed_ratio' (the gear "
                    f"geometry sets it) or remove the mesh."
                )
            spin[i] = 1 if float(shafts[i].speed_ratio) > 0 else -1
            plan.append(("explicit", i))
    # Breadth-first through the gear graph from every shaft whose speed is known.
    frontier = [i for i in range(n) if spin[i] is not None]
    used: set[int] = set()
    while frontier:
        j = frontier.pop(0)
        for a, b, k in edges:
            if k in used or j not in (a, b):
                continue
            other = b if j == a else a
            used.add(k)
            if spin[other] is not None:
                raise ValueError(
                    f"GearMesh {k} ({shafts[a].name!r} -> {shafts[b].name!r}) closes a loop of "
                    f"gears (or joins two shafts whose speeds are already set); gear loops are "
                    f"not supported. Remove the mesh or the explicit speed_ratio."
                )
            spin[other] = -spin[j]
            plan.append(("gear", other, j, k))
            frontier.append(other)
    missing = [shafts[i].name for i in range(n) if spin[i] is None]
    if missing:
        raise ValueError(
            f"Shafts {missing} have no speed: give each a signed 'speed_ratio' (relative to the "
            f"driving shaft '{shafts[0].name}') or connect it to the train with a GearMesh."
        )
    return tuple(plan), tuple(int(s) for s in spin)
