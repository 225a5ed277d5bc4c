"""Global matrices of a system and its dynamic stiffness, assembled with static scatter indices.

For a driving speed Omega (rad/s, >= 0) each shaft s spins at ``Omega_s = r_s Omega`` (signed
ratios from ``System.speed_ratios``). The equation of motion is::

    M q'' + (C(Omega) + G(Omega)) q' + K(Omega) q = f(t)

* ``M``: shaft consistent mass + rigid disks (constant);
* ``K``: shaft bending/shear/torsion + bearings (each at its own shaft's speed |Omega_s|) +
  inter-shaft bearings + gear meshes;
* ``C``: bearing, inter-shaft bearing and mesh damping;
* ``G = sum_s Omega_s G_s``: gyroscopic (skew), each shaft at its own signed speed.

The dynamic stiffness at excitation frequency w (rad/s) is
``D = K - w^2 M + i w (C + G)``: the response to ``f = Re(F e^{i w t})`` is ``q = Re(Z e^{i w t})``
with ``D Z = F``.

Element matrices are computed for one element and batched with ``vmap``; the global matrices are
built with ``.at[rows, cols].add`` from index arrays computed once per trace from the static
topology (numpy), so assembly is one compiled kernel with no Python loop over elements.
"""

from __future__ import annotations

from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ._validate import is_traced, speed_values
from .components import InterShaftBearing
from .elements.bearing import COEFFICIENTS, interpolate_coefficients, relative
from .elements.disk import disk_element
from .elements.gear import gear_mesh_element
from .elements.shaft import shaft_elements
from .system import DOFS_PER_NODE, System


class Matrices(NamedTuple):
    """Global matrices (n_dof x n_dof, SI) at one driving speed; see the module docstring."""

    M: jax.Array
    K: jax.Array
    C: jax.Array
    G: jax.Array


def _scatter(n: int, idx: np.ndarray, blocks: jax.Array) -> jax.Array:
    """Sum element blocks (b, m, m) into an n x n matrix at DOFs idx (b, m)."""
    rows = np.repeat(idx, idx.shape[1], axis=1).reshape(-1)
    cols = np.tile(idx, (1, idx.shape[1])).reshape(-1)
    return jnp.zeros((n, n), dtype=blocks.dtype).at[rows, cols].add(blocks.reshape(-1))


class _Dense:
    """Dense n x n storage (the default); ``jaxrotor.blocktri.BlockLayout`` is the other one."""

    def __init__(self, n: int):
        self.n = n

    def zeros(self, dtype=jnp.float64) -> jax.Array:
        return jnp.zeros((self.n, self.n), dtype=dtype)

    def scatter(self, idx: np.ndarray, blocks: jax.Array) -> jax.Array:
        return _scatter(self.n, idx, blocks)


def _shaft_element_dofs(system: System) -> tuple[np.ndarray, np.ndarray]:
    """(element DOF indices (n_el, 10), shaft index of each element) for all shafts."""
    idx, owner = [], []
    for s, (off, n_nodes) in enumerate(
        zip(system.topology.offsets, system.topology.n_nodes, strict=True)
    ):
        e = np.arange(n_nodes - 1)
        idx.append(off + DOFS_PER_NODE * e[:, None] + np.arange(10)[None, :])
        owner.append(np.full(n_nodes - 1, s))
    return np.concatenate(idx), np.concatenate(owner)


def _shaft_matrices(system: System, ratios, out):
    """Shaft contributions: M, K and G per unit driving speed (sum of r_s G_s)."""
    idx, owner = _shaft_element_dofs(system)
    ms, ks, gs = [], [], []
    for sh in system.shafts:  # one vmapped kernel per shaft (flags are per shaft, static)
        mat = sh.material
        m, k, g = shaft_elements(
            sh.lengths,
            sh.outer_diameters,
            sh.inner_diameters,
            mat.rho,
            mat.E,
            mat.G,
            shear=sh.shear,
            rotary_inertia=sh.rotary_inertia,
        )
        ms.append(m), ks.append(k), gs.append(g)
    m, k, g = jnp.concatenate(ms), jnp.concatenate(ks), jnp.concatenate(gs)
    g = g * ratios[owner][:, None, None]
    return out.scatter(idx, m), out.scatter(idx, k), out.scatter(idx, g)


def _disk_matrices(system: System, ratios, out):
    if not system.disks:
        z = out.zeros()
        return z, z
    idx = np.stack([system.node_dofs(d.shaft, d.node) for d in system.disks])
    owner = np.array([system.shaft_index(d.shaft) for d in system.disks])
    m, g = jax.vmap(disk_element)(
        jnp.stack([jnp.asarray(d.mass) for d in system.disks]),
        jnp.stack([jnp.asarray(d.Ip) for d in system.disks]),
        jnp.stack([jnp.asarray(d.It) for d in system.disks]),
    )
    g = g * ratios[owner][:, None, None]
    return out.scatter(idx, m), out.scatter(idx, g)


def _table(b):
    """(speeds (n,), coefficients (8, n)) of a bearing; n = 1 for constant coefficients."""
    if b.speeds is None:
        return jnp.zeros((1,)), jnp.stack([jnp.reshape(getattr(b, f), (1,)) for f in COEFFICIENTS])
    return jnp.asarray(b.speeds), jnp.stack([jnp.asarray(getattr(b, f)) for f in COEFFICIENTS])


def _groups(items) -> dict[tuple, list[int]]:
    """Bearings grouped by (table length, clamp) so each group is one vmapped interpolation."""
    groups: dict[tuple, list[int]] = {}
    for i, b in enumerate(items):
        n = 1 if b.speeds is None else int(np.shape(b.speeds)[0])
        groups.setdefault((n, b.clamp), []).append(i)
    return groups


def _bearing_coefficients(items, shaft_speeds):
    """K, C (len(items), 2, 2) of bearings at their speeds (len(items),)."""
    ks, cs, order = [], [], []
    for (_, clamp), members in _groups(items).items():
        sp, tab = zip(*(_table(items[i]) for i in members), strict=True)
        k, c = jax.vmap(partial(interpolate_coefficients, clamp=clamp))(
            jnp.stack(sp), jnp.stack(tab), shaft_speeds[np.array(members)]
        )
        ks.append(k), cs.append(c), order.extend(members)
    inv = np.argsort(np.array(order))
    return jnp.concatenate(ks)[inv], jnp.concatenate(cs)[inv]


def _bearing_matrices(system: System, speed, ratios, out):
    k_tot, c_tot = out.zeros(), out.zeros()
    if system.bearings:
        idx = np.stack([system.node_dofs(b.shaft, b.node)[:2] for b in system.bearings])
        owner = np.array([system.shaft_index(b.shaft) for b in system.bearings])
        k, c = _bearing_coefficients(system.bearings, jnp.abs(ratios[owner]) * speed)
        k_tot, c_tot = k_tot + out.scatter(idx, k), c_tot + out.scatter(idx, c)
    if system.inter_shaft_bearings:
        isb = system.inter_shaft_bearings
        idx = np.stack(
            [
                np.concatenate(
                    [
                        system.node_dofs(b.shaft_a, b.node_a)[:2],
                        system.node_dofs(b.shaft_b, b.node_b)[:2],
                    ]
                )
                for b in isb
            ]
        )
        speeds = jnp.stack([_isb_speed(system, b, speed, ratios) for b in isb])
        k, c = _bearing_coefficients(isb, speeds)
        k_tot = k_tot + out.scatter(idx, jax.vmap(relative)(k))
        c_tot = c_tot + out.scatter(idx, jax.vmap(relative)(c))
    return k_tot, c_tot


def _isb_speed(system: System, b, speed, ratios):
    if b.speed_shaft is not None:
        return jnp.abs(ratios[system.shaft_index(b.speed_shaft)]) * speed
    ra, rb = ratios[system.shaft_index(b.shaft_a)], ratios[system.shaft_index(b.shaft_b)]
    return jnp.abs(ra - rb) * speed


def _gear_matrices(system: System, out):
    if not system.gears:
        z = out.zeros()
        return z, z
    idx, flank = [], []
    for g in system.gears:
        a, b = (
            system.node_dofs(g.driving_shaft, g.driving_node),
            system.node_dofs(g.driven_shaft, g.driven_node),
        )
        idx.append([a[0], a[1], b[0], b[1], a[4], b[4]])
        flank.append(system.topology.spin[system.shaft_index(g.driving_shaft)])
    leaf = lambda f: jnp.stack([jnp.asarray(getattr(g, f)) for g in system.gears])  # noqa: E731
    k, c = jax.vmap(gear_mesh_element)(
        leaf("driving_base_radius"),
        leaf("driven_base_radius"),
        leaf("pressure_angle"),
        leaf("center_angle"),
        leaf("stiffness"),
        leaf("damping"),
        jnp.asarray(flank, dtype=jnp.float64),
    )
    idx = np.asarray(idx)
    return out.scatter(idx, k), out.scatter(idx, c)


def constant_matrices(system: System, layout=None) -> Matrices:
    """The speed-independent parts: ``M``, ``K`` and ``C`` of shafts, disks and gear meshes, and
    ``G`` per unit driving speed (each shaft's ``G_s`` times its signed ratio).

    ``layout``: ``None`` for dense n x n matrices, or a ``jaxrotor.blocktri.BlockLayout`` for
    block-tridiagonal storage (n_blocks, 3, b, b) of the same matrices.
    """
    ratios = system.speed_ratios()
    out = _Dense(system.n_dof) if layout is None else layout
    m_s, k_s, g_s = _shaft_matrices(system, ratios, out)
    m_d, g_d = _disk_matrices(system, ratios, out)
    k_g, c_g = _gear_matrices(system, out)
    return Matrices(M=m_s + m_d, K=k_s + k_g, C=c_g, G=g_s + g_d)


def bearing_matrices(system: System, speed, layout=None):
    """``(K, C)`` of the bearings and inter-shaft bearings at driving speed ``speed``."""
    speed = jnp.asarray(speed, dtype=jnp.float64)
    out = _Dense(system.n_dof) if layout is None else layout
    return _bearing_matrices(system, speed, system.speed_ratios(), out)


def combine(const: Matrices, bearings, speed) -> Matrices:
    """The matrices at ``speed`` from ``constant_matrices`` and ``bearing_matrices``."""
    k_b, c_b = bearings
    return Matrices(M=const.M, K=const.K + k_b, C=const.C + c_b, G=speed * const.G)


def assemble_unjitted(system: System, speed, layout=None, const: Matrices | None = None):
    """``assemble`` without the jit boundary, for use inside other traced functions.

    ``layout``: ``None`` for dense n x n matrices, or a ``jaxrotor.blocktri.BlockLayout`` for
    block-tridiagonal storage (n_blocks, 3, b, b) of the same matrices. ``const``: the
    ``constant_matrices`` of the same layout, if already computed (a sweep computes them once,
    outside its loop over speeds).
    """
    speed = jnp.asarray(speed, dtype=jnp.float64)
    if const is None:
        const = constant_matrices(system, layout)
    return combine(const, bearing_matrices(system, speed, layout), speed)


_assemble_jit = jax.jit(assemble_unjitted)


def assemble(system: System, speed) -> Matrices:
    """Global ``M, K, C, G`` of ``system`` at driving speed ``speed`` (rad/s).

    ``G`` already includes each shaft's signed speed (``G = sum_s Omega_s G_s``). Compiled once per
    system structure; new parameter values of the same shapes reuse the compiled code. Bearing
    speed tables are checked against the speed when it is concrete (``ValueError`` otherwise).

    Example:
      >>> import jaxrotor as jr
      >>> shaft = jr.Shaft("rotor", lengths=[0.5, 0.5], outer_diameters=[0.05, 0.05])
      >>> mats = jr.assemble(jr.System(shafts=[shaft]), speed=0.0)
      >>> mats.M.shape
      (15, 15)
    """
    check_speed_range(system, speed)
    return _assemble_jit(system, speed)


def dynamic_stiffness_unjitted(system: System, speed, frequency) -> jax.Array:
    from .solve.stiffness import dynamic_stiffness as form  # the one place D is formed

    return form(assemble_unjitted(system, speed), jnp.asarray(frequency, dtype=jnp.float64))


_dynamic_stiffness_jit = jax.jit(dynamic_stiffness_unjitted)


def dynamic_stiffness(system: System, speed, frequency) -> jax.Array:
    """Complex dynamic stiffness ``D = K - w^2 M + i w (C + G)`` at driving speed ``speed`` and
    excitation frequency ``frequency`` = w (both rad/s)."""
    check_speed_range(system, speed)
    return _dynamic_stiffness_jit(system, speed, frequency)


def check_speed_range(system: System, speeds) -> None:
    """Raise ``ValueError`` if a concrete driving speed is negative or outside a bearing table.

    Traced speeds are not checked here; there, out-of-table coefficients are NaN (see
    ``jaxrotor.elements.bearing``) and callers that return results check for them.
    """
    if is_traced(speeds):
        return
    sp = np.atleast_1d(speed_values(speeds, "speed"))
    if not np.all(np.isfinite(sp)):
        raise ValueError("speed: the driving speeds must be finite numbers (rad/s).")
    if np.any(sp < 0):
        raise ValueError(
            f"speed: driving speeds must be >= 0 rad/s (got min {sp.min()}); the spin direction "
            f"is set by the shafts' speed_ratio, not by the sign of the speed."
        )
    items = [(b, f"Bearing(shaft={b.shaft!r}, node={b.node})") for b in system.bearings]
    items += [
        (b, f"InterShaftBearing({b.shaft_a!r} node {b.node_a}, {b.shaft_b!r} node " f"{b.node_b})")
        for b in system.inter_shaft_bearings
    ]
    if not any(b.speeds is not None and not b.clamp for b, _ in items):
        return
    ratios = system.speed_ratios()
    if is_traced(ratios):
        return
    ratios = np.asarray(ratios)
    for b, owner in items:
        if b.speeds is None or b.clamp or is_traced(b.speeds):
            continue
        if isinstance(b, InterShaftBearing):
            if b.speed_shaft is not None:
                r = abs(ratios[system.shaft_index(b.speed_shaft)])
            else:
                r = abs(
                    ratios[system.shaft_index(b.shaft_a)] - ratios[system.shaft_index(b.shaft_b)]
                )
        else:
            r = abs(ratios[system.shaft_index(b.shaft)])
        own = r * sp
        lo, hi = float(np.asarray(b.speeds)[0]), float(np.asarray(b.speeds)[-1])
        tol = 1e-9 * max(abs(hi), 1.0)
        if own.min() < lo - tol or own.max() > hi + tol:
            raise ValueError(
                f"{owner}: its speed table covers {lo:.6g}..{hi:.6g} rad/s "
                f"({lo * 30 / np.pi:.6g}..{hi * 30 / np.pi:.6g} rpm) but the requested driving "
                f"speeds put its shaft at {own.min():.6g}..{own.max():.6g} rad/s. Extend the "
                f"table, narrow the speed range, or build the bearing with clamp=True to hold "
                f"the end values."
            )
