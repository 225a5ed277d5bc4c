"""The sweep over the devices of a mesh: one compiled call with the speed grid split over the
``"speeds"`` axis (``jax.shard_map``); ``run_sweep`` is the one-call sweep of every driver."""

from __future__ import annotations

from collections.abc import Sequence

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding
from jax.sharding import PartitionSpec as P
from jax.typing import ArrayLike

from ... import solve
from ..._validate import any_traced
from ...model.components import Unbalance
from ...model.system import System
from ...solve import SpeedSolution
from .. import harmonic
from ..harmonic import Response, prepare_response, raise_if_singular
from .devices import AXIS, speed_mesh, to_host
from .layout import call_layout


def _sharded_sweep(
    system: System,
    unbalances: Sequence[Unbalance],
    speeds: jax.Array,
    batch_size: int,
    mesh: Mesh,
    solver: str,
    fallback: bool,
    singular_tol: ArrayLike = 1e-6,
) -> tuple[jax.Array, ...]:
    """``harmonic.response_sweep`` on each device's part of ``speeds`` (system and forces
    replicated)."""

    def body(system, unbalances, speeds, tol):
        return harmonic.response_sweep_unjitted(
            system, unbalances, speeds, batch_size, solver, fallback, tol
        )

    return jax.shard_map(body, mesh=mesh, in_specs=(P(), P(), P(AXIS), P()), out_specs=P(AXIS))(
        system, unbalances, speeds, singular_tol
    )


_sharded_sweep_jit = jax.jit(
    _sharded_sweep, static_argnames=("batch_size", "mesh", "solver", "fallback")
)


def run_sweep(
    system: System,
    unbalances: Sequence[Unbalance],
    speeds: np.ndarray,
    batch_size: int,
    mesh: Mesh | None,
    solver: str = "dense",
    fallback: bool = False,
    singular_tol: float = 1e-6,
) -> SpeedSolution:
    """The ``SpeedSolution`` of ``speeds``, on one device or over a mesh.

    ``solver``: ``"block"`` or ``"dense"``; ``fallback``: redo failed block solves densely in
    the compiled code (``jaxrotor.solve.speed.solve_batch``).
    """
    kw = dict(batch_size=batch_size, solver=solver, fallback=fallback and solver == "block")
    tol = jnp.asarray(singular_tol, jnp.float64)
    if mesh is None:
        return harmonic.response_sweep(
            system, unbalances, jnp.asarray(speeds), **kw, singular_tol=tol
        )
    speeds = jax.device_put(speeds, NamedSharding(mesh, P(AXIS)))
    return SpeedSolution(
        *_sharded_sweep_jit(system, unbalances, speeds, mesh=mesh, **kw, singular_tol=tol)
    )


def sharded_unbalance_response(
    system: System,
    unbalances: Sequence[Unbalance],
    speeds: ArrayLike,
    *,
    mesh: Mesh | None = None,
    coupled: bool = True,
    batch_size: int | None = None,
    throw: bool = True,
    singular_tol: float = 1e-6,
    solver: str = "auto",
    check: bool | None = None,
) -> Response:
    """``jaxrotor.unbalance_response`` with the speed grid split over the devices of ``mesh``.

    One compiled call: ``speeds`` is placed with ``NamedSharding(mesh, PartitionSpec("speeds"))``
    (padded with copies of the last speed to whole batches on every device, see
    ``chunked_unbalance_response``) and each device
    runs the sweep on its part (``jax.shard_map``); system and unbalances are replicated. The
    result equals the single-device sweep (tested to 1e-12).

    Args:
      mesh: a 1-D mesh with axis ``"speeds"``; default ``speed_mesh()`` (all devices).
      batch_size: as ``chunked_unbalance_response``.
      solver: as ``unbalance_response``; block solves that fail their check are redone
        densely in the compiled code (``lax.cond`` per batch), so the result stays sharded.
      The others: as ``unbalance_response``.

    Returns:
      ``Response`` whose arrays stay sharded over the mesh along the speed axis when no padding
      was needed (otherwise dropping the padding gathers them onto every device).
    """
    owner = "sharded_unbalance_response"
    system, unbalances, sp, solver, throw, _ = prepare_response(
        system, unbalances, speeds, owner, coupled, solver, throw, check, traced_ok=False
    )
    mesh = speed_mesh() if mesh is None else mesh
    n = sp.size
    size, batch = call_layout(system, n, n, batch_size, mesh, owner, solver)
    out = run_sweep(
        system,
        unbalances,
        solve.grid.window(sp, 0, size),
        batch,
        mesh,
        solver,
        fallback=True,
        singular_tol=singular_tol,
    )
    if size != n:
        out = SpeedSolution(*(x[:n] for x in out))
    resp = Response.from_solution(system, jnp.asarray(sp), out, solver)
    if throw and not any_traced((system, unbalances)):
        host = SpeedSolution(*(to_host(x) for x in out))
        raise_if_singular(Response.from_solution(system, sp, host, solver), singular_tol, owner)
    return resp
