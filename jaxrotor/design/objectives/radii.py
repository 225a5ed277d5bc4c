"""Exact maximum orbit radii at probes over a speed grid: the pure core (batched solves, radii
from amplitudes) and the public ``probe_radii``."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from ... import solve
from ...analysis import orbits
from ...analysis.harmonic import force_vectors
from ...model.components import Unbalance
from ...model.system import System
from ...solve import SpeedSolution
from ...solve import status as st
from ...solve.grid import ProbeKey
from .failures import raise_if_bad, with_dense_retry
from .inputs import ProbeSpec, prepare

batched_map = solve.grid.batched_map


def amplitudes_at(
    system: System, forces: jax.Array, speed: ArrayLike, solver: str = "auto"
) -> jax.Array:
    """Complex amplitudes ``Z_k`` (n_h, n_dof) at one driving speed; pure and traceable.

    Solves ``(K - w_k^2 M + i w_k (C + G)) Z_k = w_k^2 F_k`` for each harmonic (shaft) k with
    ``w_k = |r_k| Omega`` (``jaxrotor.solve.solve_at_speed``); ``forces`` from
    ``harmonic.force_vectors``. No dense redo of a failed block solve here (one speed, no batch):
    use ``solve.solve_batch`` for that, or ``solver="dense"``.
    """
    obj = solve.solver_object(system, solver)
    return solve.solve_at_speed(system, forces, speed, obj).amplitudes


def probe_dofs(system: System, probes: tuple[ProbeKey, ...]) -> np.ndarray:
    """(n_p, 2) global indices of ``u, v`` of each probe (static)."""
    return np.array([[system.dof(s, n, "u"), system.dof(s, n, "v")] for s, n in probes])


def probe_solutions(
    system: System,
    forces: jax.Array,
    speeds: ArrayLike,
    batch_size: int,
    solver: str,
    tol: ArrayLike = 1e-6,
    select: Callable[[SpeedSolution], Any] | None = None,
) -> tuple[Any, jax.Array]:
    """``select(SpeedSolution of a batch)`` over ``speeds`` in batches, with the status of each
    speed: ``(selected (n_speeds, ...), status (n_speeds,))``; pure and traceable.

    The solves of ``jaxrotor.solve.solve_batch``; ``select`` keeps what the caller needs of each
    batch (default: the amplitudes), so the full amplitudes of a long grid are never stored. A
    block solve that fails its backward-error check sets ``status.BLOCK_UNCHECKED``; the public
    entry points then solve again with the dense LU on the host (``failures.with_dense_retry``),
    which keeps the compiled program free of a second (dense) copy of the solve and its gradient.
    """
    select = (lambda sol: sol.amplitudes) if select is None else select

    def batch(sb):
        sol = solve.solve_batch(system, forces, sb, solver, tol=tol)
        return select(sol), st.reduce(sol.status, axis=1)

    return solve.map_batches(batch, speeds, batch_size)


def radii_from_amplitudes(z: jax.Array, dofs: np.ndarray) -> jax.Array:
    """Exact max orbit radius from amplitudes (..., n_h, n_dof) -> (..., n_p)."""
    zp = z[..., dofs]  # (..., n_h, n_p, 2)
    zp = jnp.moveaxis(zp, -3, -2)  # (..., n_p, n_h, 2)
    coeffs = jnp.stack([zp.real, -zp.imag], axis=-1)  # (..., n_p, n_h, 2, 2)
    return orbits.max_radius_multi(coeffs)


def radii_and_status(
    system: System,
    unbalances: Sequence[Unbalance],
    speeds: ArrayLike,
    probes: tuple[ProbeKey, ...],
    batch_size: int,
    solver: str = "dense",
    tol: ArrayLike = 1e-6,
) -> tuple[jax.Array, jax.Array]:
    """Exact max orbit radius (n_p, n_speeds) and status (n_speeds,); pure and traceable."""
    forces = force_vectors(system, unbalances)
    dofs = probe_dofs(system, probes)
    radii, code = probe_solutions(
        system,
        forces,
        speeds,
        batch_size,
        solver,
        tol,
        select=lambda sol: radii_from_amplitudes(sol.amplitudes, dofs),
    )
    return radii.T, code


def probe_radii_unjitted(
    system: System,
    unbalances: Sequence[Unbalance],
    speeds: ArrayLike,
    probes: tuple[ProbeKey, ...],
    batch_size: int,
    solver: str = "auto",
) -> jax.Array:
    """Exact max orbit radius (n_p, n_speeds) at each probe and speed; pure and traceable."""
    solver = solve.choose_solver(system, solver)
    return radii_and_status(system, unbalances, speeds, probes, batch_size, solver)[0]


_radii_jit = jax.jit(radii_and_status, static_argnames=("probes", "batch_size", "solver"))


def probe_radii(
    system: System,
    unbalances: Sequence[Unbalance],
    speeds: ArrayLike,
    probes: ProbeSpec | Sequence[ProbeSpec],
    *,
    batch_size: int | None = None,
    throw: bool = True,
    singular_tol: float = 1e-6,
    solver: str = "auto",
) -> jax.Array | tuple[jax.Array, jax.Array]:
    """Exact maximum orbit radius (m) at each probe and driving speed: (n_p, n_speeds).

    ``probes``: ``Probe``/``(shaft, node)`` or a sequence of them (a single probe gives
    (n_speeds,)). Differentiable w.r.t. ``system`` and ``unbalances`` (all leaves).
    ``throw=True``: raise ``SingularResponseError`` naming the speeds whose solves failed
    (concrete inputs); ``throw=False``: return ``(radii, status)`` with the int32 (n_speeds,)
    status codes (``jaxrotor.solve.status``), usable under ``jit``/``vmap``/``grad``.
    ``solver``: as ``unbalance_response``.
    """
    keys, single, unbalances, speeds, batch, solver = prepare(
        system, unbalances, speeds, probes, batch_size, solver
    )
    (out, _), code = with_dense_retry(
        lambda which: _radii_jit(
            system,
            unbalances,
            speeds,
            probes=keys,
            batch_size=batch,
            solver=which,
            tol=singular_tol,
        ),
        solver,
        lambda r: r[1],
    )
    code = code | st.flag(~jnp.all(jnp.isfinite(out), axis=0), st.NON_FINITE)
    if throw:
        raise_if_bad(code, speeds, "probe_radii", singular_tol)
    out = out[0] if single else out
    return out if throw else (out, code)
