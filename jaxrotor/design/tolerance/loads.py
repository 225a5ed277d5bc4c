"""Static loads for the API formulas: shaft masses, rigid-shaft journal loads and the load ``W``
of each correction plane."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ...model.system import System
from .influence import Plane


def shaft_mass(system: System, shaft: str) -> float:
    """Mass (kg) of a shaft's elements plus the disks on it."""
    return float(sum(m for _, m in mass_points(system, shaft)))


def mass_points(system: System, shaft: str) -> list[tuple[float, float]]:
    s = system.shafts[system.shaft_index(shaft)]
    x = s.node_positions()
    n = s.n_elements
    rho = np.broadcast_to(np.asarray(s.material.rho, dtype=np.float64), (n,))
    area = np.pi / 4.0 * (np.asarray(s.outer_diameters) ** 2 - np.asarray(s.inner_diameters) ** 2)
    pts = [(0.5 * (x[e] + x[e + 1]), rho[e] * area[e] * (x[e + 1] - x[e])) for e in range(n)]
    for kind, items in system.components():  # disks, and any kind with a static mass
        for it in items:
            (s_, node), *more = kind.node_refs(it)
            if s_ == shaft and not more and kind.static_mass(it):
                pts.append((x[node], kind.static_mass(it)))
    return pts


def journal_loads(system: System, shaft: str) -> dict[int, float]:
    """Static journal loads (kg) of a rigid shaft on its two bearings: ``{bearing node: load}``.

    Rigid-body statics of the element and disk masses (gravity only; meshes ignored). The
    supports are the nodes of every element kind that carries static load to ground
    (``ElementKind.static_load``: bearings, ...). ValueError unless the shaft has exactly two
    such nodes (statically determinate).
    """
    nodes = sorted(
        {
            n
            for kind, items in system.components()
            if kind.static_load
            for it in items
            for s_, n in kind.node_refs(it)
            if s_ == shaft
        }
    )
    if len(nodes) != 2:
        raise ValueError(
            f"journal_loads: shaft {shaft!r} has bearings at nodes {nodes}; static "
            f"loads need exactly two (give the plane loads explicitly)."
        )
    x = system.shafts[system.shaft_index(shaft)].node_positions()
    xa, xb = x[nodes[0]], x[nodes[1]]
    pts = mass_points(system, shaft)
    total = sum(m for _, m in pts)
    rb = sum(m * (xi - xa) for xi, m in pts) / (xb - xa)
    return {nodes[0]: total - rb, nodes[1]: rb}


def plane_loads(system: System, planes: Sequence[Plane]) -> np.ndarray:
    """API ``W`` of each plane (kg): the shaft mass for a shaft's only plane; otherwise the static
    load of the nearest journal (:func:`journal_loads`), shared equally by the planes nearest to
    it (a journal with no plane nearest gives its load to the nearest plane). The loads of a
    shaft's planes sum to its mass; ValueError if a journal load is not positive (overhung
    rotor: give the loads explicitly)."""
    planes = tuple(Plane(*p) for p in planes)
    out = np.zeros(len(planes))
    for shaft in dict.fromkeys(p.shaft for p in planes):
        idx = [j for j, p in enumerate(planes) if p.shaft == shaft]
        if len(idx) == 1:
            out[idx[0]] = shaft_mass(system, shaft)
            continue
        loads = journal_loads(system, shaft)
        if min(loads.values()) <= 0:
            raise ValueError(
                f"plane_loads: shaft {shaft!r} has journal loads {loads} kg (one "
                f"is not positive: overhung); give plane loads explicitly."
            )
        x = system.shafts[system.shaft_index(shaft)].node_positions()
        nearest = {j: min(loads, key=lambda k, j=j: abs(x[planes[j].node] - x[k])) for j in idx}
        for node, w in loads.items():
            mine = [j for j in idx if nearest[j] == node]
            mine = mine or [min(idx, key=lambda j, node=node: abs(x[planes[j].node] - x[node]))]
            for j in mine:
                out[j] += w / len(mine)
    return out
