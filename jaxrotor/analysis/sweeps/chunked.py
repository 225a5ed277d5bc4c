"""The speed grid in chunks of one compiled call each, filled into host arrays
(``chunked_unbalance_response``)."""

from __future__ import annotations

from collections.abc import Sequence

import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh
from jax.typing import ArrayLike

from ... import solve
from ..._validate import any_traced
from ...model.components import Unbalance
from ...model.system import System
from ...solve import SpeedSolution
from .. import harmonic
from ..harmonic import Response, prepare_response, raise_if_singular
from .devices import to_host
from .layout import call_layout
from .progress import ProgressCallback
from .sharded import run_sweep


def chunked_unbalance_response(
    system: System,
    unbalances: Sequence[Unbalance],
    speeds: ArrayLike,
    *,
    chunk: int = 1024,
    mesh: Mesh | None = None,
    progress: ProgressCallback | None = None,
    coupled: bool = True,
    batch_size: int | None = None,
    throw: bool = True,
    singular_tol: float = 1e-6,
    solver: str = "auto",
    check: bool | None = None,
) -> Response:
    """``jaxrotor.unbalance_response`` over ``speeds`` (rad/s), ``chunk`` speeds per compiled call.

    Solves the same equations (``harmonic`` module docstring) with the same compiled sweep, so the
    result equals ``unbalance_response`` to rounding (tested to 1e-12). All full chunks and the
    padded last chunk share one compilation. Peak memory: the result on the host plus, on the
    device, one chunk's results and one batch's working set (see the module docstring).

    Args:
      system, unbalances, coupled, throw, singular_tol, solver: as ``unbalance_response``
        (block solves that fail their check are redone densely on the host, or in the
        compiled code when the system or the unbalances are traced).
      speeds: (n,) concrete driving speeds (rad/s, >= 0).
      chunk: speeds per compiled call (default 1024, at most ``n``), rounded up by less than one
        speed per batch so that each device's share is a whole number of equal batches
        (``layout.call_layout``).
      batch_size: speeds per vmapped batch on each device; default as ``unbalance_response``
        (1 on several CPU devices of one process), at most the speeds per device in a chunk.
      mesh: ``None`` (default device) or a 1-D mesh with axis ``"speeds"`` (``speed_mesh()``):
        each chunk is split over its devices.
      progress: ``progress(done, total)`` after each chunk (speeds finished, ``n``), e.g.
        ``text_progress()``.

    Returns:
      ``Response`` whose arrays are host numpy arrays (JAX arrays when the system or the
      unbalances are traced, e.g. under ``jax.grad``).

    Example::

      >>> import numpy as np, jaxrotor as jr
      >>> from jaxrotor.examples import jeffcott
      >>> from jaxrotor.analysis.sweeps import chunked_unbalance_response
      >>> m = jeffcott.build()
      >>> grid = np.linspace(0.0, 1000.0, 10)
      >>> resp = chunked_unbalance_response(m.system, m.unbalances, grid, chunk=4)
      >>> ref = jr.unbalance_response(m.system, m.unbalances, grid)
      >>> bool(np.allclose(resp.amplitudes, ref.amplitudes, rtol=1e-12, atol=0))
      True
    """
    owner = "chunked_unbalance_response"
    system, unbalances, sp, solver, throw, _ = prepare_response(
        system, unbalances, speeds, owner, coupled, solver, throw, check, traced_ok=False
    )
    n = sp.size
    size, batch = call_layout(system, chunk, n, batch_size, mesh, owner, solver)
    traced = any_traced((system, unbalances))
    n_h, n_dof = len(system.shafts), system.n_dof
    shapes = ((n, n_h, n_dof), (n, n_h), (n, n_h), (n, n_h), (n, n_h))
    dtypes = (np.complex128, np.float64, np.float64, np.float64, np.int32)
    host = None if traced else [np.empty(s, d) for s, d in zip(shapes, dtypes, strict=True)]
    parts: list[tuple] = []

    def collect(lo: int, out) -> None:
        m = min(size, n - lo)
        if traced:
            parts.append(tuple(x[:m] for x in out))
        else:
            for dst, x in zip(host, out, strict=True):
                dst[lo : lo + m] = to_host(x)[:m]
        if progress is not None:
            progress(lo + m, n)

    # One chunk in flight at a time: two concurrent executions would run two batched LU kernels
    # at once, which deadlocks jaxlib 0.10.2 on CPU (see ``layout.call_layout``); chunk i + 1 is
    # only dispatched once chunk i has been copied out.
    for lo in range(0, n, size):
        collect(
            lo,
            run_sweep(
                system,
                unbalances,
                solve.grid.window(sp, lo, size),
                batch,
                mesh,
                solver,
                fallback=traced,
                singular_tol=singular_tol,
            ),
        )

    if traced:
        out = SpeedSolution(*(jnp.concatenate(xs) for xs in zip(*parts, strict=True)))
        resp = Response.from_solution(system, jnp.asarray(sp), out, solver)
    else:
        label, host = solver, SpeedSolution(*host)
        if solver == "block":
            host, label = solve.redo_dense(
                system,
                lambda: harmonic.force_vectors(system, unbalances),
                sp,
                host,
                batch,
                singular_tol,
                harmonic.BLOCK_BACKWARD_TOL,
            )
        resp = Response.from_solution(system, sp, host, label)
    if throw and not traced:
        raise_if_singular(resp, singular_tol, owner)
    return resp
