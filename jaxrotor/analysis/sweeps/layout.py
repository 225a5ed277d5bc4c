"""How a speed grid is cut into compiled calls and vmapped batches (the checks shared by the
sweep drivers are ``jaxrotor.analysis.harmonic.prepare_response``)."""

from __future__ import annotations

import jax
import numpy as np
from jax.sharding import Mesh

from ... import solve
from ...model.system import System
from .devices import mesh_size


def positive_int(x: object, field: str, owner: str) -> int:
    """``x`` as an int, or ``ValueError`` naming ``owner`` and ``field`` unless it is a positive
    integer (``bool`` is not)."""
    if isinstance(x, bool) or not isinstance(x, int | np.integer) or x < 1:
        raise ValueError(f"{owner}: {field} must be a positive integer, got {x!r}.")
    return int(x)


def call_layout(
    system: System,
    chunk: int,
    n: int,
    batch_size: int | None,
    mesh: Mesh | None,
    owner: str,
    solver: str = "dense",
) -> tuple[int, int]:
    """(speeds per compiled call, speeds per vmapped batch on each device).

    Each device's share of a call (``chunk``, at most ``n``, over the devices) is split into
    ``k`` equal batches of at most ``batch_size``, and rounded up to ``k x batch`` (fewer than
    ``k`` padded speeds), so that ``lax.map`` in the sweep has no remainder batch. A remainder
    is a second LU kernel independent of the main loop, and jaxlib 0.10.2's CPU LAPACK kernels
    deadlock when two run at once: each batched ``zgetrf`` spreads its batch over XLA's intra-op
    thread pool and blocks until that is done, so two of them on a 2-thread pool wait for each
    other (``jax::ParallelBatchMap``; observed here, 2 cores). For the same reason the default
    batch on several CPU devices of one process (``--xla_force_host_platform_device_count``),
    whose programs run concurrently on that one pool, is 1 speed: one matrix per LU call per
    device never waits on the pool, and the devices give the parallelism. GPUs and one device
    per process are not affected.
    """
    n_dev = mesh_size(mesh, owner)
    local = -(-min(positive_int(chunk, "chunk", owner), n) // n_dev)
    if batch_size is None:
        here = (
            []
            if mesh is None
            else [d for d in mesh.devices.flat if d.process_index == jax.process_index()]
        )
        cpu_devices = len(here) > 1 and all(d.platform == "cpu" for d in here)
        batch_size = (
            1 if cpu_devices else solve.solver_batch_size(system, solver, len(system.shafts))
        )
    batch = solve.equal_batches(local, positive_int(batch_size, "batch_size", owner))
    return -(-local // batch) * batch * n_dev, batch
