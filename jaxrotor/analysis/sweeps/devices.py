"""The device side of the sweeps: the 1-D ``"speeds"`` mesh and gathering results onto the host."""

from __future__ import annotations

from collections.abc import Sequence

import jax
import numpy as np
from jax.sharding import Mesh

#: Name of the mesh axis that speed grids and Monte Carlo samples are split over.
AXIS = "speeds"


def speed_mesh(devices: Sequence[jax.Device] | None = None) -> Mesh:
    """A 1-D mesh with axis ``"speeds"`` over ``devices`` (default: all devices, ``jax.devices()``).

    After ``jax.distributed.initialize()`` on every host, ``jax.devices()`` lists the devices of
    all hosts, so the same call builds a mesh that spans them.
    """
    devices = list(jax.devices() if devices is None else devices)
    if not devices:
        raise ValueError("speed_mesh: devices is empty; give at least one jax.Device.")
    return jax.make_mesh(
        (len(devices),), (AXIS,), devices=devices, axis_types=(jax.sharding.AxisType.Auto,)
    )


def mesh_size(mesh: Mesh | None, owner: str) -> int:
    """Devices in ``mesh`` (1 for ``None``); ``ValueError`` naming ``owner`` unless it is a 1-D
    mesh with the axis ``"speeds"``."""
    if mesh is None:
        return 1
    if not isinstance(mesh, Mesh) or tuple(mesh.axis_names) != (AXIS,):
        raise ValueError(
            f"{owner}: mesh must be a 1-D jax.sharding.Mesh with the axis "
            f"{AXIS!r} (build it with jaxrotor.analysis.sweeps.speed_mesh()); got {mesh!r}."
        )
    return int(mesh.devices.size)


def to_host(x: jax.Array | np.ndarray) -> np.ndarray:
    """A JAX array as one numpy array on this host; gathers shards held by other processes."""
    if isinstance(x, jax.Array) and not x.is_fully_addressable:
        from jax.experimental import multihost_utils

        return np.asarray(multihost_utils.process_allgather(x, tiled=True))
    return np.asarray(x)
