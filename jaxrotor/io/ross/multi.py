"""Geared ROSS trains: the shafts and gear meshes of a ``ross.MultiRotor`` (``rotor_tree``, by
attribute) and the jaxrotor ``GearMesh`` of each ROSS mesh (``gear_mesh``).

ROSS 2.3.0 couples two rotors per ``MultiRotor(driving_rotor, driven_rotor, coupled_nodes,
gear_mesh_stiffness, orientation_angle, position)``; either rotor may itself be a
``MultiRotor`` (trains of more shafts). ROSS numbers the driven rotor's nodes after the driving
rotor's (``driven_nodes``) and runs the driven rotor at ``-mesh.gear_ratio`` (the tooth ratio
``z1/z2``) times the speed of the driving ``MultiRotor``'s own reference, its first shaft. Its
mesh (Stringer 2008, ``MultiRotor.coupling_matrix``) for a spur mesh (helix angle 0) is
``k h h^T`` on ``[x1, y1, theta1, x2, y2, theta2]`` with ``h = [sin(a - t), cos(a - t), r_b1,
-sin(a - t), -cos(a - t), -r_b2]`` (``a``: the driving gear's pressure angle, ``t``:
``orientation_angle``, ``r_b = pitch_diameter/2 cos(a)``). So:

* lateral: jaxrotor's line of action ``psi = gamma + s (pi/2 - alpha)`` equals ROSS's
  ``t + pi/2 - a`` with ``gamma = t + (1 - s)(pi/2 - a)`` (``s``: spin of the driving gear's
  shaft; ``gamma = t`` for a driving shaft turning about +Z);
* twist: ROSS's ``theta`` on each shaft is jaxrotor's ``theta_z`` times the shaft's spin
  direction (+1 / -1): on a counter-rotating shaft the twist has the opposite sign. Lateral
  results are identical.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from ...model.components import GearMesh
from .records import class_names


class RossMesh(NamedTuple):
    """One ROSS gear mesh between imported shafts (indices into the shaft list), as
    ``ross.MultiRotor`` states it: ``coupled_nodes`` (the driving gear's node on its shaft, the
    driven gear's node on its shaft, each in that shaft's own numbering from 0),
    ``gear_mesh_stiffness`` (N/m) and ``orientation_angle`` (rad)."""

    driving: int
    driven: int
    coupled_nodes: tuple[int, int]
    gear_mesh_stiffness: float
    orientation_angle: float = 0.0


def is_multi(rotor: Any) -> bool:
    return "MultiRotor" in class_names(rotor)


def rotor_tree(rotor: Any) -> tuple[list[Any], list[RossMesh]]:
    """The single-shaft ``ross.Rotor``s of a ``MultiRotor`` (driving side first, as ROSS orders
    its DOFs) and its meshes, driver first (so each mesh's driving shaft has its speed)."""
    leaves, meshes, _ = _walk(rotor)
    return leaves, meshes


def _walk(rotor: Any):
    """(leaves, meshes, locate): ``locate(n)`` maps node ``n`` of ``rotor``'s numbering to
    (leaf index, node on that leaf)."""
    if not is_multi(rotor):
        return [rotor], [], lambda n: (0, int(n))
    for attr in ("rotors", "mesh", "driven_nodes"):
        if not hasattr(rotor, attr):
            raise ValueError(f"from_ross: a ross.MultiRotor without '{attr}' (not ROSS 2.x?).")
    driving, driven = rotor.rotors["driving"], rotor.rotors["driven"]
    a_leaves, a_meshes, a_locate = _walk(driving)
    b_leaves, b_meshes, b_locate = _walk(driven)
    d_node = int(rotor.driven_nodes[0]) - int(driven.nodes[0])
    in_driven = {int(n) for n in rotor.driven_nodes}
    off = len(a_leaves)

    def locate(n):
        if int(n) in in_driven:
            leaf, node = b_locate(int(n) - d_node)
            return leaf + off, node
        return a_locate(n)

    mesh = rotor.mesh
    owner = f"ross MultiRotor {getattr(rotor, 'tag', None)!r}"
    _check_mesh(rotor, mesh, owner)
    (i, n1), (j, n2) = a_locate(mesh.driving_gear.n), locate(mesh.driven_gear.n)
    if i != 0:
        raise ValueError(
            f"{owner}: the driving gear is on shaft {i} of the driving MultiRotor, not on its "
            f"first shaft; ROSS runs the driven rotor at gear_ratio x the driving MultiRotor's "
            f"reference speed (its first shaft's), which then is not the driving gear's shaft "
            f"speed. Nest the MultiRotors so that each driving gear is on the first shaft of its "
            f"driving rotor."
        )
    here = RossMesh(i, j, (n1, n2), float(mesh.stiffness), float(rotor.orientation_angle))
    shifted = [m._replace(driving=m.driving + off, driven=m.driven + off) for m in b_meshes]
    return [*a_leaves, *b_leaves], [*a_meshes, here, *shifted], locate


def _check_mesh(rotor: Any, mesh: Any, owner: str) -> None:
    for flag, what in (
        ("update_mesh_stiffness", "a mesh stiffness updated with the mesh angle"),
        ("square_varying_stiffness", "a square-wave time-varying mesh stiffness"),
    ):
        if getattr(rotor, flag, False):
            raise ValueError(
                f"{owner}: {flag}=True ({what}); jaxrotor's GearMesh has a constant stiffness. "
                f"Build the MultiRotor with {flag}=False to import it."
            )


def gear_mesh(
    m: RossMesh, names: list[str], gears: list[dict[int, dict]], spins: list[int]
) -> GearMesh:
    """The ``GearMesh`` of ROSS mesh ``m``: gears from the shafts' ``GearElement`` records
    (``gears[shaft][node]``), tooth counts (ROSS's ``gear_ratio``), base radii as ROSS's mesh
    matrix uses them, and the centre angle giving ROSS's line of action (module docstring)."""
    (n1, n2), recs = m.coupled_nodes, []
    for shaft, node, side in ((m.driving, n1, "driving"), (m.driven, n2, "driven")):
        rec = gears[shaft].get(node)
        if rec is None:
            raise ValueError(
                f"ross gear mesh {names[m.driving]!r} node {n1} -> {names[m.driven]!r} node {n2}: "
                f"the {side} shaft {names[shaft]!r} has no GearElement on node {node}."
            )
        recs.append(rec)
    g1, g2 = recs
    for g in recs:
        if g.get("helix_angle") not in (None, 0.0):
            raise ValueError(
                f"{g['owner']}: helix_angle={g['helix_angle']} rad (a helical gear); jaxrotor's "
                f"GearMesh is a spur mesh. Set helix_angle=0 in ROSS to import it."
            )
        if g.get("n_teeth") is None or not float(g["n_teeth"]).is_integer():
            raise ValueError(f"{g['owner']}: n_teeth={g.get('n_teeth')!r} must be an integer.")
    alpha = _pressure_angle(g1)
    if _pressure_angle(g2) != alpha:
        raise ValueError(
            f"{g2['owner']}: pressure angle {_pressure_angle(g2)} rad differs from the driving "
            f"gear's {alpha} rad ({g1['owner']}); gears in mesh share one pressure angle (ROSS "
            f"uses the driving gear's for both)."
        )
    s = spins[m.driving]
    gamma = m.orientation_angle + (1 - s) * (math.pi / 2 - alpha)
    return GearMesh(
        driving_shaft=names[m.driving],
        driving_node=n1,
        driven_shaft=names[m.driven],
        driven_node=n2,
        driving_base_radius=float(_pitch_diameter(g1) / 2 * np.cos(alpha)),
        driven_base_radius=float(_pitch_diameter(g2) / 2 * np.cos(alpha)),
        stiffness=m.gear_mesh_stiffness,
        pressure_angle=alpha,
        center_angle=gamma,
        driving_teeth=int(g1["n_teeth"]),
        driven_teeth=int(g2["n_teeth"]),
    )


def _pressure_angle(g: dict) -> float:
    return math.radians(20.0) if g.get("pr_angle") is None else float(g["pr_angle"])


def _pitch_diameter(g: dict) -> float:
    """ROSS's ``pitch_diameter`` as ``GearElement.__init__`` sets it: from the base diameter
    when given (``2 (d_b / 2) / cos(pr_angle)``), else as given. A ROSS object has no
    ``base_diameter``, only the ``pitch_diameter`` it computed."""
    if g.get("base_diameter"):
        return float(2 * (float(g["base_diameter"]) / 2) / np.cos(_pressure_angle(g)))
    if g.get("pitch_diameter"):
        return float(g["pitch_diameter"])
    raise ValueError(f"{g['owner']}: a GearElement needs pitch_diameter or base_diameter.")
