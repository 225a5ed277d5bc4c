"""The linear parts of the static problem (``jaxrotor.analysis.statics``): each element's static
stiffness block, their scatter into ``K``, the kinds that add to the constant matrices, and the
gear mesh forces from the transmitted power."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from ..assembly import element_dof_indices
from ..elements import ElementKind
from ..elements.fluid_film_bearing import FLUID_FILM_BEARING
from ..elements.gear import mesh_vector
from ..model.system import System


def element_blocks(system: System, kind: ElementKind, speed: Any) -> tuple[np.ndarray, Any]:
    """``(idx (n_el, m), K (n_el, m, m))``: each element's stiffness at driving speed ``speed``
    (a frequency-dependent kind at zero frequency), in element order; one vmap per group."""
    items = system.items(kind)
    topo = system.topology
    spin = dict(zip(topo.shaft_names, topo.spin, strict=True))
    ratios = system.speed_ratios()
    groups: dict = {}
    for i, it in enumerate(items):
        groups.setdefault(kind.group(it), []).append(i)
    m = len(element_dof_indices(system, kind, 0, items[0]))
    blocks = [None] * len(items)
    for group, members in groups.items():
        ps = [{**kind.params(items[i]), **kind.constants(items[i], spin)} for i in members]
        stacked = {k: jnp.stack([jnp.asarray(p[k], dtype=jnp.float64) for p in ps]) for k in ps[0]}
        owners = np.array(
            [[system.shaft_index(s) for s in kind.speed_shafts(items[i])] for i in members]
        )
        sp = speed if (kind.speed_dependent or kind.frequency_dependent) else None

        def call(p, r, g=group, sp=sp):
            if kind.frequency_dependent:
                return kind.kernel(p, r, sp, g, frequency=jnp.zeros(()))
            return kind.kernel(p, r, sp, g)

        out = jax.vmap(call)(stacked, ratios[owners])
        k = out.get("K", jnp.zeros((len(members), m, m)))
        for j, i in enumerate(members):
            blocks[i] = k[j]
    idx = np.stack([element_dof_indices(system, kind, i, it) for i, it in enumerate(items)])
    return idx, jnp.stack(blocks)


def scatter(n: int, idx: np.ndarray, blocks: Any) -> Any:
    rows = np.repeat(idx, idx.shape[1], axis=1).reshape(-1)
    cols = np.tile(idx, (1, idx.shape[1])).reshape(-1)
    return jnp.zeros((n, n)).at[rows, cols].add(blocks.reshape(-1))


def linear_kinds(system: System) -> list[ElementKind]:
    """Kinds whose stiffness is in the static ``K`` beyond the constant matrices: speed- or
    frequency-dependent ones, except the fluid-film bearings."""
    return [
        k
        for k, _ in system.components()
        if (k.speed_dependent or k.frequency_dependent) and k is not FLUID_FILM_BEARING
    ]


def mesh_forces(system: System, speed: Any, power: Any) -> tuple[Any, Any]:
    """``(f (n_dof,), F (n_gears, 2))``: the mesh loads on the lateral DOFs and each mesh's
    force on its driving gear (module docstring)."""
    n = system.n_dof
    f = jnp.zeros(n)
    gears = system.gears
    if not gears:
        return f, jnp.zeros((0, 2))
    ratios = system.speed_ratios()
    spin = dict(zip(system.topology.shaft_names, system.topology.spin, strict=True))
    out = []
    for j, g in enumerate(gears):
        h = mesh_vector(
            g.driving_base_radius,
            g.driven_base_radius,
            g.pressure_angle,
            g.center_angle,
            float(spin[g.driving_shaft]),
        )
        omega_1 = jnp.abs(ratios[system.shaft_index(g.driving_shaft)]) * speed
        moving = omega_1 > 0
        f_n = jnp.where(moving, power[j] / jnp.where(moving, omega_1, 1.0), 0.0)
        f_n = f_n / g.driving_base_radius
        force = -f_n * h[:2]  # on the driving gear
        a = system.dof(g.driving_shaft, g.driving_node, 0)
        b = system.dof(g.driven_shaft, g.driven_node, 0)
        f = f.at[a : a + 2].add(force).at[b : b + 2].add(-force)
        out.append(force)
    return f, jnp.stack(out)


def stack(trees: Sequence[Any]) -> Any:
    return jax.tree_util.tree_map(lambda *xs: jnp.stack([jnp.asarray(x) for x in xs]), *trees)
