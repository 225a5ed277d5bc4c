"""``to_ross``: a ROSS 2.x rotor from a jaxrotor ``Model`` (or ``System``), to cross-check in
ROSS. The inverse of ``from_ross`` (docs/ross.md, the conventions table): ``from_ross(
to_ross(model), interpolation="linear")`` gives back the model's matrices to rounding.

Mapped: each shaft element -> ``ross.ShaftElement`` (``L``, ``idl = idr``, ``odl = odr``, the
material as ``ross.Material(rho, E, G_s)``, ``shear_effects``, ``rotary_inertia = gyroscopic``);
``Disk`` -> ``DiskElement(n, m, Id=It, Ip)``; ``Bearing`` -> ``BearingElement`` (the 8
coefficients, ``frequency`` = the speed table); ``GearMesh`` with tooth counts ->
``GearElement``s at its two nodes (carrying the mass of the ``Disk`` there, if any) and a
``ross.MultiRotor`` per mesh, nested from the driver outwards; ``Coupling`` -> a
``CouplingElement`` in the ROSS rotor's shaft elements, so shafts joined end to start by
couplings become one ROSS rotor (``ross_chains``; its nodes numbered on, a coupling taking one
slot between the last node of one shaft and the first of the next). What ROSS cannot represent
raises ``ValueError``: other element kinds (inter-shaft bearings, fluid films, ...), mesh
damping, a mesh without tooth counts (ROSS sets the speed ratio from them), a driver not turning
about +Z, a shaft with an explicit ``speed_ratio``, a coupling that does not join the last node
of one shaft to the first of another.

Bearing tables: ROSS fits its own curve to a table (a cubic smoothing spline with ``s = rows``
for 4 or more rows, a parabola through 3, a line through 2) and extrapolates outside it. So ROSS
evaluates a ``"linear"`` table of 3 or more rows, or a ``"spline"`` one of 4 or more, differently
between the rows (and at them by the smoothing, ~1 N/m): exactly only at constant coefficients,
2-row tables and ``"spline"`` 3-row tables.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...elements.coupling import DAMPINGS, STIFFNESSES
from ...model.case import Model
from ...model.components import Disk
from ...model.system import System

_COEFFS = ("kxx", "kxy", "kyx", "kyy", "cxx", "cxy", "cyx", "cyy")


def to_ross(model: Model | System, *, material_name: str = "jaxrotor") -> Any:
    """A ``ross.Rotor`` (one shaft) or ``ross.MultiRotor`` (a gear train) of ``model``.

    Args:
      model: a ``Model`` (its ``speed_range`` and ``rated_speed`` become ROSS's ``min_w``,
        ``max_w``, ``rated_w``) or a ``System``; concrete values (not traced).
      material_name: prefix of the ROSS material names (ROSS names have no spaces).

    Returns:
      The ROSS rotor. Shafts appear in ROSS's order: each ``MultiRotor`` is (the driving side,
      the driven side), so a train's shafts are listed depth-first from the driver
      (``ross_shaft_order`` gives that order); ROSS's node numbers on each shaft are
      jaxrotor's.

    Raises:
      ImportError: ROSS is not installed (``pip install ross-rotordynamics``).
      ValueError: what ROSS cannot represent (module docstring), naming the component.
    """
    import ross as rs

    system = model.system if isinstance(model, Model) else model
    params: dict[str, Any] = {}
    if isinstance(model, Model):
        if model.speed_range is not None:
            params["min_w"], params["max_w"] = (float(x) for x in model.speed_range)
        if model.rated_speed is not None:
            params["rated_w"] = float(model.rated_speed)
    _check_speeds(system)
    chains = ross_chains(system)
    gears = {}
    for g in system.gears:
        gears[(g.driving_shaft, g.driving_node)] = (g, "driving")
        gears[(g.driven_shaft, g.driven_node)] = (g, "driven")
    for kind, items in system.components():
        if kind.name in ("disk", "bearing", "gear", "coupling") or not items:
            continue
        raise ValueError(
            f"to_ross: {kind.owner(items[0])}: ROSS has no equivalent of jaxrotor's "
            f"{kind.label} (kind {kind.name!r}); remove it (or, for a fluid film, tabulate it: "
            f"jaxrotor.tabulate_fluid_film) to export."
        )
    heads = {s: chain[0] for chain in chains.values() for s in chain}
    offsets = {}
    for chain in chains.values():
        at = 0
        for s in chain:
            offsets[s] = at
            at += system.shafts[system.shaft_index(s)].n_nodes
    rotors = {
        head: _rotor(rs, system, chain, offsets, gears, material_name, params if i == 0 else {})
        for i, (head, chain) in enumerate(chains.items())
    }
    return _train(rs, system, system.shafts[0].name, rotors, heads, offsets, params)


def ross_chains(system: System) -> dict[str, list[str]]:
    """The shafts of each ROSS rotor of ``to_ross``, by its first shaft: chains of shafts joined
    end to start by couplings (one shaft without couplings), in ``ross_shaft_order``."""
    after: dict[str, tuple[str, Any]] = {}
    before: dict[str, str] = {}
    for c in system.items("coupling"):
        ends = []
        for a, na, b, nb in ((c.shaft_a, c.node_a, c.shaft_b, c.node_b),
                             (c.shaft_b, c.node_b, c.shaft_a, c.node_a)):  # fmt: skip
            if na == system.shaft_nodes(a) - 1 and nb == 0:
                ends.append((a, b))
        if len(ends) != 1 or ends[0][0] in after or ends[0][1] in before:
            raise ValueError(
                f"to_ross: {_owner(c)}: ROSS's "
                f"CouplingElement joins two consecutive nodes of one rotor, so a coupling must "
                f"join the last node of one shaft to the first node of another, each shaft end "
                f"coupled once."
            )
        a, b = ends[0]
        after[a], before[b] = (b, c), a
    out: dict[str, list[str]] = {}

    def visit(name: str) -> None:
        while name in before:
            name = before[name]
        chain = [name]
        while chain[-1] in after:
            chain.append(after[chain[-1]][0])
        out[name] = chain
        for g in system.gears:  # depth-first through the meshes driven from the chain
            if g.driving_shaft in chain:
                visit(g.driven_shaft)

    visit(system.shafts[0].name)
    return out


def _owner(c: Any) -> str:
    return f"Coupling({c.shaft_a!r} node {c.node_a}, {c.shaft_b!r} node {c.node_b})"


def ross_shaft_order(system: System) -> list[str]:
    """Shaft names in the order of ``to_ross``'s ROSS rotor: depth-first through the gear
    meshes from the driver, each shaft's meshes in ``System.gears`` order; shafts coupled end
    to start (``ross_chains``) follow each other."""
    return [s for chain in ross_chains(system).values() for s in chain]


def _check_speeds(system: System) -> None:
    s0 = system.shafts[0]
    if s0.speed_ratio is not None and float(s0.speed_ratio) != 1.0:
        raise ValueError(
            f"to_ross: Shaft {s0.name!r} (the driver) has speed_ratio={float(s0.speed_ratio)}; "
            f"ROSS's rotor turns about +Z at the analysis speed. Use speed_ratio=None (1)."
        )
    for s in system.shafts[1:]:
        if s.speed_ratio is not None:
            raise ValueError(
                f"to_ross: Shaft {s.name!r} has an explicit speed_ratio; ROSS couples shafts only "
                f"through gear meshes (ross.MultiRotor)."
            )
    reached = {s0.name}
    for g in system.gears:  # the speed plan is a tree from the driver (System checks it)
        if g.driving_shaft not in reached and g.driven_shaft in reached:
            raise ValueError(
                f"to_ross: GearMesh {g.driving_shaft!r} -> {g.driven_shaft!r} is driven from its "
                f"driven side; ROSS's MultiRotor runs the driven rotor from the driving one. "
                f"Swap the mesh's driving and driven gears, listing meshes from the driver out."
            )
        reached.add(g.driven_shaft)
        if g.driving_teeth is None:
            raise ValueError(
                f"to_ross: GearMesh {g.driving_shaft!r} -> {g.driven_shaft!r} has no tooth "
                f"counts; ROSS sets the speed ratio from them (gear_ratio = z1/z2). Give "
                f"driving_teeth and driven_teeth."
            )
        if float(g.damping) != 0.0:
            raise ValueError(
                f"to_ross: GearMesh {g.driving_shaft!r} -> {g.driven_shaft!r} has damping "
                f"{float(g.damping)} N s/m; ROSS's gear mesh has none."
            )


def _material(rs, shaft, i: int, prefix: str, cache: dict):
    vals = tuple(
        float(np.broadcast_to(np.asarray(getattr(shaft.material, k)), (shaft.n_elements,))[i])
        for k in ("rho", "E", "G")
    )
    if vals not in cache:
        name = f"{prefix}_{shaft.name}_{len(cache)}".replace(" ", "_")
        cache[vals] = rs.Material(name=name, rho=vals[0], E=vals[1], G_s=vals[2])
    return cache[vals]


def _coupling(rs, c: Any, left: str, n: int):
    """ROSS's ``CouplingElement`` in slot ``n`` of coupling ``c``, its ``_l`` side on shaft
    ``left``. ROSS reads ``Id = 0`` as ``Ip / 2``, so a hub with ``Ip > 0`` needs ``It > 0``."""
    sides = ("a", "b") if c.shaft_a == left else ("b", "a")
    kw = {k: float(getattr(c, k)) for k in (*STIFFNESSES, *DAMPINGS)}
    for ross_side, ours in zip(("l", "r"), sides, strict=True):
        m, ip, it = (float(getattr(c, f"{f}_{ours}")) for f in ("mass", "Ip", "It"))
        if ip > 0 and it == 0:
            raise ValueError(
                f"to_ross: {_owner(c)}: It_{ours} = 0 with Ip_{ours} = {ip} kg m^2; ROSS's "
                f"CouplingElement reads Id = 0 as Ip / 2. Give It_{ours} > 0, or the hub as a Disk."
            )
        kw |= {f"m_{ross_side}": m, f"Ip_{ross_side}": ip, f"Id_{ross_side}": it}
    return rs.CouplingElement(n=n, **kw)


def _rotor(rs, system, chain, offsets, gears: dict, prefix: str, params: dict):
    """The ROSS rotor of the coupled shafts ``chain`` (nodes numbered on by ``offsets``)."""
    elements: list = []
    for j, name in enumerate(chain):
        if j:
            c = next(c for c in system.items("coupling") if {c.shaft_a, c.shaft_b} == {
                chain[j - 1], name})  # fmt: skip
            elements.append(_coupling(rs, c, chain[j - 1], offsets[name] - 1))
        elements += _shaft_elements(rs, system, name, offsets[name], prefix)
    disks, bearings = [], []
    for name in chain:
        d, b = _attached(rs, system, name, offsets[name], gears)
        disks += d
        bearings += b
    return rs.Rotor(elements, disks, bearings, **params)


def _shaft_elements(rs, system: System, name: str, offset: int, prefix: str) -> list:
    shaft = system.shafts[system.shaft_index(name)]
    cache: dict = {}
    lengths = np.asarray(shaft.lengths, dtype=np.float64)
    d_o = np.broadcast_to(np.asarray(shaft.outer_diameters, dtype=np.float64), lengths.shape)
    d_i = np.broadcast_to(np.asarray(shaft.inner_diameters, dtype=np.float64), lengths.shape)
    return [
        rs.ShaftElement(
            L=float(lengths[i]),
            idl=float(d_i[i]),
            odl=float(d_o[i]),
            material=_material(rs, shaft, i, prefix, cache),
            n=offset + i,
            shear_effects=bool(shaft.shear),
            rotary_inertia=bool(shaft.rotary_inertia),
            gyroscopic=bool(shaft.rotary_inertia),
        )
        for i in range(lengths.size)
    ]


def _attached(rs, system: System, name: str, offset: int, gears: dict) -> tuple[list, list]:
    """ROSS's disks, gears and bearings on shaft ``name``, its node k ROSS's ``offset + k``."""
    disks_at: dict[int, list[Disk]] = {}
    for d in system.disks:
        if d.shaft == name:
            disks_at.setdefault(int(d.node), []).append(d)
    disks = []
    for node, ds in sorted(disks_at.items()):
        if (name, node) in gears:
            continue
        disks += [
            rs.DiskElement(n=offset + node, m=float(d.mass), Id=float(d.It), Ip=float(d.Ip))
            for d in ds
        ]
    for (shaft_name, node), (g, side) in gears.items():
        if shaft_name != name:
            continue
        ds = disks_at.get(node, [])
        if len(ds) > 1:
            raise ValueError(
                f"to_ross: {len(ds)} Disks on shaft {name!r} node {node}, where a gear of "
                f"GearMesh {g.driving_shaft!r} -> {g.driven_shaft!r} sits; ROSS's GearElement is "
                f"one disk. Merge them into one Disk."
            )
        m, it, ip = (float(ds[0].mass), float(ds[0].It), float(ds[0].Ip)) if ds else (0.0,) * 3
        alpha = float(g.pressure_angle)
        rb = float(g.driving_base_radius if side == "driving" else g.driven_base_radius)
        teeth = g.driving_teeth if side == "driving" else g.driven_teeth
        disks.append(
            rs.GearElement(
                n=offset + node,
                m=m,
                Id=it,
                Ip=ip,
                n_teeth=int(teeth),
                base_diameter=2 * rb,
                pr_angle=alpha,
            )
        )
    bearings = []
    for b in system.bearings:
        if b.shaft != name:
            continue
        if b.speeds is None:
            kw = {k: float(getattr(b, k)) for k in _COEFFS}
        else:
            kw = {k: np.asarray(getattr(b, k), dtype=np.float64).tolist() for k in _COEFFS}
            kw["frequency"] = np.asarray(b.speeds, dtype=np.float64).tolist()
        bearings.append(rs.BearingElement(n=offset + int(b.node), **kw))
    return disks, bearings


def _train(rs, system: System, name: str, rotors: dict, heads, offsets, params: dict):
    """The ROSS rotor of the chain starting at shaft ``name`` and everything it drives:
    ``MultiRotor(this, child)`` for each of its meshes in turn (so the driving gear is on the
    first rotor, as ROSS needs)."""
    out = rotors[heads[name]]
    spin = dict(zip(system.topology.shaft_names, system.topology.spin, strict=True))
    for g in system.gears:
        if heads[g.driving_shaft] != heads[name]:
            continue
        child = _train(rs, system, heads[g.driven_shaft], rotors, heads, offsets, {})
        alpha, s = float(g.pressure_angle), spin[g.driving_shaft]
        theta = float(g.center_angle) - (1 - s) * (math.pi / 2 - alpha)
        nodes = (offsets[g.driving_shaft] + g.driving_node, offsets[g.driven_shaft] + g.driven_node)
        out = rs.MultiRotor(
            out,
            child,
            coupled_nodes=tuple(int(n) for n in nodes),
            gear_mesh_stiffness=float(g.stiffness),
            orientation_angle=theta,
        )
        for k, v in params.items():  # MultiRotor takes no speed range of its own
            setattr(out, k, v)
            out.parameters[k] = v
    return out
