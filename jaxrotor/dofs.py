"""The node DOF layout, in one place: which DOFs a node has and where each one sits.

Every node of every shaft carries ``PER_NODE`` DOFs in the order ``NAMES``::

    [u, v, theta_x, theta_y, theta_z]

``u``, ``v``: lateral displacements along global X and Y (m); ``theta_x``, ``theta_y``: rotations
about X and Y (rad); ``theta_z``: twist about the shaft axis (rad). Global DOFs are numbered
shaft by shaft, node by node, ``PER_NODE`` per node. Every module that needs the layout (element
kernels, assembly, masks, solvers, mode labels) takes it from here, so adding a DOF (e.g. an axial
one) is a change in this file plus the kernels that act on it.
"""

from __future__ import annotations

import numpy as np

#: DOF names of a node, in local order.
NAMES: tuple[str, ...] = ("u", "v", "theta_x", "theta_y", "theta_z")
#: DOFs per node.
PER_NODE: int = len(NAMES)
#: Accepted spellings of each DOF name.
ALIASES: dict[str, int] = {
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
#: Local index of the twist DOF theta_z.
TORSION: int = ALIASES["theta_z"]
#: Local slice of the lateral translations [u, v].
TRANSLATION: slice = slice(ALIASES["u"], ALIASES["v"] + 1)
#: Local indices of the lateral (bending) DOFs [u, v, theta_x, theta_y].
LATERAL: tuple[int, ...] = (ALIASES["u"], ALIASES["v"], ALIASES["theta_x"], ALIASES["theta_y"])
#: Local indices of the bending rotations [theta_x, theta_y] (gyroscopic coupling).
ROTATION: tuple[int, ...] = (ALIASES["theta_x"], ALIASES["theta_y"])


def node_mask(kind: str) -> np.ndarray:
    """Boolean (PER_NODE,) mask of one node: 'lateral', 'torsional' or 'translational'."""
    local = {
        "lateral": LATERAL,
        "torsional": (TORSION,),
        "translational": tuple(range(PER_NODE))[TRANSLATION],
    }
    if kind not in local:
        raise ValueError(f"dof mask: kind must be one of {sorted(local)}, got {kind!r}.")
    mask = np.zeros(PER_NODE, dtype=bool)
    mask[list(local[kind])] = True
    return mask


def mask(kind: str, n_dof: int) -> np.ndarray:
    """Boolean (n_dof,) mask of the ``kind`` DOFs of every node (see ``node_mask``)."""
    return np.tile(node_mask(kind), n_nodes(n_dof))


def n_nodes(n_dof: int) -> int:
    """Number of nodes of ``n_dof`` global DOFs."""
    return n_dof // PER_NODE


def first_dof(node: int | np.ndarray) -> int | np.ndarray:
    """Global index of a node's first DOF from its global node number."""
    return PER_NODE * node


def node_dofs(first: int) -> np.ndarray:
    """The PER_NODE global indices of the node whose first DOF is ``first``."""
    return first + np.arange(PER_NODE)


def translational(first: int) -> slice:
    """Global slice of the lateral translations [u, v] of the node whose first DOF is ``first``."""
    return slice(first + TRANSLATION.start, first + TRANSLATION.stop)


def torsional_indices(n_dof: int) -> np.ndarray:
    """Global indices of every node's theta_z."""
    return np.arange(n_nodes(n_dof)) * PER_NODE + TORSION


def element_dofs(first: int, n_nodes_: int) -> np.ndarray:
    """Global indices of ``n_nodes_`` consecutive nodes from the DOF ``first`` (a shaft element
    has 2: ``2 PER_NODE`` indices)."""
    return first + np.arange(n_nodes_ * PER_NODE)
