"""The API test unbalance of one critical speed: where it goes, how large, at which angles.

Placement of the test unbalance (API 617 9th ed. 6.8.2.7 as summarised in ROSS PR #1377,
7th ed. 2.6.2.7; the rule below is this module's reading, **[std, uncertain]**): on the shaft
of the mode, from the undamped mode shape at its critical speed, with lateral amplitude
``a_n = sqrt(|u_n|^2 + |v_n|^2)`` at node n:

* the antinodes are the local maxima of ``a_n`` along the shaft (its ends included; the first
  node of a plateau) of at least ``ANTINODE_MIN`` (1/2) of the largest, among the nodes that
  carry mass (``NODE_MASS_MIN``);
* one antinode between the supports: one unbalance there, with ``W`` = the mass of the shaft
  and its disks (the sum of the journal static loads);
* several antinodes: one unbalance at each, ``W`` = the static load of the support journal
  nearest to it (rigid-shaft statics on the shaft's two supports);
* an antinode outside the supports (overhang): ``W`` = the mass outboard of the nearest
  support (shaft elements and disks);
* magnitude ``U = multiplier x 6350 W / N`` g mm (``standards.api_unbalance``,
  ``multiplier = 2``), N the MCS of the shaft; angle: the phase of the mode's forward whirl
  component ``(u + i sigma v)/2`` at the antinode, relative to the first antinode, so that the
  set excites the mode (in-phase lobes get the same angle, opposite lobes 180 deg).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ...model.components import Unbalance
from ...model.system import System
from .. import standards
from ..tolerance.loads import mass_points, shaft_mass
from . import tracking, ucs
from .spec import Api617Spec

#: A local maximum of the mode's lateral amplitude is an antinode when it is at least this
#: fraction of the largest.
ANTINODE_MIN = 0.5
#: Nodes whose lumped mass (half of each adjacent element plus the disks) is below this
#: fraction of the heaviest node's carry no unbalance.
NODE_MASS_MIN = 1e-6


class Placement(NamedTuple):
    """The test unbalance of one mode: one entry per antinode."""

    shaft: str
    nodes: tuple[int, ...]
    magnitudes: tuple[float, ...]  #: kg m
    angles: tuple[float, ...]  #: rad
    loads: tuple[float, ...]  #: the W of each (kg)
    rule: str  #: "single antinode", "antinodes" or "overhung" (any antinode outboard)

    def unbalances(self) -> list[Unbalance]:
        return [
            Unbalance(self.shaft, n, m, a)
            for n, m, a in zip(self.nodes, self.magnitudes, self.angles, strict=True)
        ]


def supports_of(system: System, spec: Api617Spec, shaft: str) -> tuple[int, ...]:
    """The support bearings of ``shaft``: ``spec.supports`` on it, else ``ucs.default_supports``."""
    if spec.supports is not None:
        mine = tuple(i for i in spec.supports if system.bearings[i].shaft == shaft)
        if mine:
            return mine
    return ucs.default_supports(system, shaft)


def _journal_loads(system: System, shaft: str, supports: tuple[int, ...]) -> dict[int, float]:
    nodes = sorted({system.bearings[i].node for i in supports})
    if len(nodes) != 2:
        raise ValueError(
            f"api617: shaft {shaft!r} has supports at nodes {nodes}; the journal loads of a "
            f"mode with several antinodes need exactly two (give [api617] supports)."
        )
    x = system.shafts[system.shaft_index(shaft)].node_positions()
    pts = mass_points(system, shaft)
    total = sum(m for _, m in pts)
    rb = sum(m * (xi - x[nodes[0]]) for xi, m in pts) / (x[nodes[1]] - x[nodes[0]])
    return {nodes[0]: total - rb, nodes[1]: rb}


def _nodal_masses(system: System, shaft: str) -> np.ndarray:
    """Lumped nodal masses (kg) of a shaft: half of each adjacent element, plus the static
    mass of every one-node component (disks) at the node."""
    s = system.shafts[system.shaft_index(shaft)]
    n = s.n_elements
    rho = np.broadcast_to(np.asarray(s.material.rho, dtype=np.float64), (n,))
    area = np.pi / 4.0 * (np.asarray(s.outer_diameters) ** 2 - np.asarray(s.inner_diameters) ** 2)
    m_el = rho * area * np.asarray(s.lengths)
    out = np.zeros(n + 1)
    out[:-1] += 0.5 * m_el
    out[1:] += 0.5 * m_el
    for kind, items in system.components():
        for it in items:
            (s_, node), *more = kind.node_refs(it)
            if s_ == shaft and not more and kind.static_mass(it):
                out[node] += kind.static_mass(it)
    return out


def place_unbalance(
    system: System, spec: Api617Spec, crit: tracking.Critical, supports: tuple[int, ...]
) -> Placement:
    """The test unbalance of one critical speed (module docstring, "Placement")."""
    shaft = crit.shaft
    i = system.shaft_index(shaft)
    n_nodes = system.shaft_nodes(shaft)
    sigma = system.topology.spin[i]
    u = np.array([crit.shape[system.dof(shaft, n, "u")] for n in range(n_nodes)])
    v = np.array([crit.shape[system.dof(shaft, n, "v")] for n in range(n_nodes)])
    x = system.shafts[i].node_positions()
    # only nodes that carry mass can hold an unbalance (a massless stub's free end follows the
    # rotor but is no place for a correction weight)
    lumped = _nodal_masses(system, shaft)
    massive = lumped >= NODE_MASS_MIN * lumped.max()
    a = np.where(massive, np.sqrt(np.abs(u) ** 2 + np.abs(v) ** 2), -np.inf)
    left = np.concatenate([[-np.inf], a[:-1]])
    right = np.concatenate([a[1:], [-np.inf]])
    # local maxima (the first node of a plateau) of at least ANTINODE_MIN of the largest
    anti = [n for n in range(n_nodes) if a[n] > left[n] and a[n] >= right[n]]
    anti = [n for n in anti if a[n] >= ANTINODE_MIN * a.max()]
    sup_nodes = sorted({system.bearings[j].node for j in supports})
    x_lo, x_hi = x[sup_nodes[0]], x[sup_nodes[-1]]
    pts = mass_points(system, shaft)
    loads, outboard = [], False
    for n in anti:
        if x[n] < x_lo or x[n] > x_hi:
            outboard = True
            side = (lambda xi: xi < x_lo) if x[n] < x_lo else (lambda xi: xi > x_hi)
            loads.append(float(sum(m for xi, m in pts if side(xi))))
        elif len(anti) == 1:
            loads.append(shaft_mass(system, shaft))
        else:
            journals = _journal_loads(system, shaft, supports)
            near = min(journals, key=lambda j: abs(x[j] - x[n]))
            loads.append(float(journals[near]))
    rule = "overhung" if outboard else ("single antinode" if len(anti) == 1 else "antinodes")
    ratio = abs(float(np.asarray(system.speed_ratios())[i]))
    mcs = spec.max_speed * ratio
    mags = [
        float(standards.api_unbalance(w, mcs, multiplier=spec.unbalance_multiplier)) for w in loads
    ]
    phase = np.angle(0.5 * (u[anti] + 1j * sigma * v[anti]))
    angles = tuple(float(np.mod(sigma * (p - phase[0]), 2 * np.pi)) for p in phase)
    return Placement(shaft, tuple(anti), tuple(mags), angles, tuple(loads), rule)
