"""Energy labels of mode shapes (package docstring, "Labels"): the torsional share, the forward
share judged against each shaft's own spin (and, ``global_forward_share``, against the global
+Z axis), the lateral share, and the whirl sign they give.

``xp`` arguments take ``jax.numpy`` (traced) or ``numpy`` (host).
"""

from __future__ import annotations

from types import ModuleType

import jax.numpy as jnp
import numpy as np
from numpy.typing import ArrayLike

from ... import dofs
from ...model.system import System
from .eigen import Array

NO_LATERAL = 1e-9  # lateral energy share below which a mode has no whirl direction


def _dof_masks(system: System):
    """(spin sign per DOF, twist mask) as numpy arrays (static topology); an element-owned DOF
    has the spin of its element's first node's shaft."""
    spin = np.asarray(system.topology.spin, dtype=np.float64)[system.topology.dof_shafts()]
    twist = system.dof_mask("torsional")
    return spin, twist


def _forward_part(system: System, phi, xp=jnp):
    """The forward-whirling part (global +Z sense) of the lateral motion of phi (n_dof, m): of
    each node, and of each element's owned lateral pairs (u, v) and (theta_x, theta_y)."""
    n = system.topology.n_node_dof
    nodes = _forward_pairs(phi[:n].reshape(-1, dofs.PER_NODE, phi.shape[-1]), xp)
    if not system.topology.owned:
        return nodes.reshape(phi.shape)
    own = phi[n:]
    f = xp.zeros(own.shape, dtype=nodes.dtype)
    at = 0
    for o in system.topology.owned:
        local = {d: at + i for i, d in enumerate(o.names)}
        at += len(o.names)
        for a, b, turn in (("u", "v", False), ("theta_x", "theta_y", True)):
            if a not in local:
                continue
            ia, ib = local[a], local[b]
            x, y = (own[ib], -own[ia]) if turn else (own[ia], own[ib])
            g = 0.5 * (x + 1j * y)
            ga, gb = (1j * g, g) if turn else (g, -1j * g)
            f = _set(f, ia, ga, xp)
            f = _set(f, ib, gb, xp)
    return xp.concatenate([nodes.reshape(n, phi.shape[-1]), f])


def _set(f, i: int, value, xp):
    if xp is np:
        f[i] = value
        return f
    return f.at[i].set(value)


def _forward_pairs(p, xp=jnp):
    """The forward parts of node blocks p (n_nodes, PER_NODE, m), same shape."""
    iu, iv, itx, ity = (dofs.ALIASES[n] for n in ("u", "v", "theta_x", "theta_y"))
    u, v, tx, ty = p[:, iu], p[:, iv], p[:, itx], p[:, ity]
    uf = 0.5 * (u + 1j * v)
    af = 0.5 * (ty - 1j * tx)  # slope pair (theta_y, -theta_x) turns like (u, v)
    if xp is np:
        f = np.zeros(p.shape, dtype=uf.dtype)
        f[:, iu], f[:, iv], f[:, itx], f[:, ity] = uf, -1j * uf, 1j * af, af
    else:
        f = jnp.zeros(p.shape, dtype=uf.dtype)
        f = f.at[:, iu].set(uf).at[:, iv].set(-1j * uf).at[:, itx].set(1j * af).at[:, ity].set(af)
    return f


def _energy(M, phi, xp=jnp):
    """Per-DOF kinetic-energy density Re(conj(phi) * (M phi)), shape (n_dof, m)."""
    return xp.real(xp.conj(phi) * (M.astype(phi.dtype) @ phi))


def energy_labels(
    system: System, M: Array, phi: Array, xp: ModuleType = jnp
) -> tuple[Array, Array, Array]:
    """(torsional share, forward share (own-shaft sense), lateral share) of each column of phi.
    ``xp``: ``jax.numpy`` (traced) or ``numpy`` (host)."""
    spin, twist = _dof_masks(system)
    e = _energy(M, phi, xp)
    total = e.sum(0)
    tors = xp.where(twist[:, None], e, 0.0).sum(0) / total
    lat_phi = xp.where(twist[:, None], 0.0, phi)
    fwd_phi = _forward_part(system, phi, xp)
    e_f, e_b = _energy(M, fwd_phi, xp), _energy(M, lat_phi - fwd_phi, xp)
    plus = spin[:, None] > 0
    own_f = xp.where(plus, e_f, e_b).sum(0)
    own_b = xp.where(plus, e_b, e_f).sum(0)
    lat = own_f + own_b
    fshare = xp.where(lat > 0, own_f / xp.where(lat > 0, lat, 1.0), 0.5)
    return tors, fshare, lat / total


def global_forward_share(system: System, M: Array, phi: Array, xp: ModuleType = np) -> Array:
    """Share of the lateral kinetic energy of each column of phi whirling in the global +Z sense
    (the driving shaft's spin with a positive ``speed_ratio``), whatever each shaft's own spin:
    ROSS's frame (it calls a mode forward or backward against the global frame; a counter-
    rotating shaft's forward whirl is backward there). 1/2 without lateral motion."""
    _, twist = _dof_masks(system)
    lat_phi = xp.where(twist[:, None], 0.0, phi)
    fwd_phi = _forward_part(system, phi, xp)
    e_f = _energy(M, fwd_phi, xp).sum(0)
    e_b = _energy(M, lat_phi - fwd_phi, xp).sum(0)
    lat = e_f + e_b
    return xp.where(lat > 0, e_f / xp.where(lat > 0, lat, 1.0), 0.5)


def whirl_sign(fshare: ArrayLike, lat: ArrayLike) -> np.ndarray:
    """+1 (forward) where the forward share exceeds 1/2, else -1; 0 where the lateral share is
    below ``NO_LATERAL`` (no whirl direction)."""
    w = np.where(np.asarray(fshare) > 0.5, 1, -1)
    return np.where(np.asarray(lat) < NO_LATERAL, 0, w)
