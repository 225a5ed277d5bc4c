"""Speed grids: checks, padding to compiled sizes, batches, and probe normalisation.

Every compiled sweep has a fixed grid length and batch size; these helpers decide them in one
place (``unbalance_response``, the objectives, fitting, the chunked, sharded and Monte Carlo
sweeps, the tolerance influence coefficients).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax
from jax.typing import ArrayLike

from .._validate import is_traced, speed_values

if TYPE_CHECKING:
    from ..model.system import System


def check_grid(
    system: System,
    speeds: ArrayLike,
    owner: str,
    *,
    increasing: bool = False,
    traced_ok: bool = True,
) -> np.ndarray | jax.Array:
    """A concrete grid as a float64 numpy (n,) array (validated), or a traced one as is.

    Raises ``ValueError`` for an empty or non-1-D grid, non-finite or negative speeds, speeds
    outside a bearing table (``assembly.check_speed_range``), a grid that is not strictly
    increasing (``increasing=True``), or a traced grid where ``traced_ok`` is False.
    """
    from ..assembly import check_speed_range  # the solve layer sits below assembly's users

    if is_traced(speeds):
        if not traced_ok:
            raise ValueError(
                f"{owner}: speeds must be concrete (the grid is split on the host); "
                f"inside jit use jaxrotor.unbalance_response."
            )
        return jnp.atleast_1d(jnp.asarray(speeds, dtype=jnp.float64))
    sp = np.atleast_1d(speed_values(speeds, owner))
    if sp.ndim != 1 or sp.size == 0:
        raise ValueError(f"{owner}: speeds: give a non-empty 1-D array of driving speeds (rad/s).")
    if increasing and sp.size > 1 and np.any(np.diff(sp) <= 0):
        raise ValueError(
            f"{owner}: speeds: the driving speeds must be strictly increasing (rad/s)."
        )
    check_speed_range(system, sp)
    return sp


def grid_bucket(n: int) -> int:
    """The padded length a concrete speed grid of ``n`` points is solved at (``n`` itself
    inside ``jit``): 1, 2, 4, 8, 16, then four sizes per octave, ``2^p (5, 6, 7, 8) / 4``
    (20, 24, 28, 32, 40, 48, ..., 512, 640, 768, 896, 1024, ...).

    Every grid length compiles its own sweep, so the grid is padded (with its last speed, the
    padded results dropped) to the next of these sizes: any length between two sizes reuses one
    compiled sweep, at a cost of at most 25 % more solves (under 14 % above 16 speeds' octave,
    6.5 % for 600 speeds -> 640).
    """
    if n <= 16:
        return 1 << max(0, n - 1).bit_length()
    step = 1 << ((n - 1).bit_length() - 3)  # a quarter of the octave's lower end
    return -(-n // step) * step


def bucket_batch(n_padded: int, batch_size: int) -> int:
    """The largest batch size, at most ``batch_size``, that divides ``n_padded`` speeds."""
    b = max(1, min(int(batch_size), n_padded))
    while n_padded % b:
        b -= 1
    return b


def equal_batches(n: int, batch_size: int) -> int:
    """The batch size, at most ``batch_size``, that splits ``n`` speeds into the fewest equal
    batches (so the padding to whole batches is less than one speed per batch)."""
    k = -(-n // max(1, min(batch_size, n)))
    return -(-n // k)


def pad_rows(x: np.ndarray | jax.Array, size: int) -> np.ndarray | jax.Array:
    """``x`` padded along axis 0 with copies of its last row to length ``size`` (numpy stays
    numpy, JAX stays JAX); ``x`` itself when it is long enough."""
    n = x.shape[0]
    if n >= size:
        return x
    if isinstance(x, np.ndarray):
        return np.concatenate([x, np.repeat(x[-1:], size - n, axis=0)])
    return jnp.concatenate([x, jnp.broadcast_to(x[-1:], (size - n, *x.shape[1:]))])


def window(x: np.ndarray, lo: int, size: int) -> np.ndarray:
    """``x[lo:lo + size]`` along axis 0, padded with copies of its last row to ``size``."""
    return pad_rows(x[lo : lo + size], size)


def map_batches(f: Callable[[Any], Any], xs: jax.Array, batch_size: int) -> Any:
    """``f`` (a function of a BATCH, leading axis) over ``xs`` in batches of ``batch_size``.

    The input is padded with its last entry to a whole number of batches, so the computation is
    ONE ``lax.map`` (no remainder branch: ``lax.map(..., batch_size=b)`` would trace ``f`` twice
    when ``b`` does not divide ``len(xs)``, and with jaxlib 0.10's CPU LAPACK kernels two
    concurrent LU calls can deadlock a 2-thread pool); one batch is a plain call. The padded
    results are dropped.
    """
    n = xs.shape[0]
    if n <= batch_size:
        return f(xs)
    n_b = -(-n // batch_size)
    padded = pad_rows(xs, n_b * batch_size)
    ys = lax.map(f, padded.reshape(n_b, batch_size, *xs.shape[1:]))
    return jax.tree_util.tree_map(lambda y: y.reshape(-1, *y.shape[2:])[:n], ys)


def batched_map(f: Callable[[Any], Any], xs: jax.Array, batch_size: int) -> Any:
    """``f`` (a function of ONE entry) over the leading axis of ``xs`` in vmapped batches."""
    return map_batches(jax.vmap(f), xs, batch_size)


ProbeKey = tuple[str, int]


def probe_keys(
    system: System, probes: Any, owner: str = "probes"
) -> tuple[tuple[ProbeKey, ...], bool]:
    """Normalise probes to ``((shaft, node), ...)`` and say whether a single probe was given.

    Accepts a ``jaxrotor.model.case.Probe`` (or any object with ``shaft`` and ``node``), a
    ``(shaft, node)`` pair, or a sequence of them; raises ``ValueError`` naming the probe.
    """

    def is_probe(p: Any) -> bool:
        return hasattr(p, "shaft") and hasattr(p, "node")

    single = is_probe(probes) or (
        isinstance(probes, tuple) and len(probes) == 2 and isinstance(probes[0], str)
    )
    items = [probes] if single else list(probes)
    if not items:
        raise ValueError(f"{owner}: give at least one probe, e.g. [('driver', 3)].")
    keys = []
    for p in items:
        if is_probe(p):
            key = (str(p.shaft), int(p.node))
        elif isinstance(p, Sequence) and len(p) == 2 and isinstance(p[0], str):
            key = (p[0], int(p[1]))
        else:
            raise ValueError(
                f"{owner}: each probe must be a jaxrotor.model.case.Probe or a (shaft, node) pair, "
                f"got {p!r}."
            )
        system.dof(key[0], key[1], "u")  # raises ValueError naming shaft/node
        keys.append(key)
    return tuple(keys), single
