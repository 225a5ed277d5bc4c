r"""Large unbalance-response sweeps: chunked grids, Monte Carlo unbalance sets, several devices.

``jaxrotor.unbalance_response`` solves a whole speed grid in one compiled call. Its memory is the
result, ``speeds x harmonics x n_dof`` complex amplitudes (16 bytes each), plus a working set of
``batch x (32 n_h + 64) n_dof^2`` bytes (``harmonic.default_batch_size``). Use this module when
that is too much for one call, when many unbalance sets run on the same rotor, or when several
devices should share the work:

* ``chunked_unbalance_response``: the grid in chunks of ``chunk`` speeds. Every chunk goes through
  the same compiled sweep (the last one is padded to the full chunk size with copies of the last
  speed, so nothing recompiles, and the padding is dropped). The results are filled into host
  (numpy) arrays, so a device holds one chunk at a time.
  A ``progress(done, total)`` callback is called after every chunk; ``text_progress()`` makes a
  text progress bar.
* ``monte_carlo_unbalance_response``: many unbalance sets (magnitudes and angles) at fixed
  locations. The response is linear in each unbalance's complex coefficient
  ``c_j = m_j e^{i sigma_j phi_j}`` (``sigma_j``: spin sign of its shaft; see
  ``jaxrotor.analysis.harmonic``), so for sample ``s`` and harmonic ``k``::

      Z_k(Omega; s) = sum_{j on shaft k} c_sj Z_j(Omega),

  where ``Z_j`` is the response to a unit unbalance (1 kg m at angle 0) at location ``j``. The
  sweep therefore factorises each ``D(Omega, w_k)`` once and solves it for one right-hand side
  per location (``vmap`` over the locations batches only the triangular solves: the assembly and
  the LU factors do not depend on the force), and the samples are one ``einsum``. The cost is
  one sweep plus a few triangular solves, not one sweep per sample.
* ``sharded_unbalance_response`` and ``mesh=`` of the two functions above: the speed grid is split
  over the devices of a 1-D ``jax.sharding.Mesh`` whose axis is called ``"speeds"``
  (``speed_mesh()``), ``NamedSharding(mesh, PartitionSpec("speeds"))``; every device runs the
  same compiled sweep on its part of the grid (``jax.shard_map``), so the results equal the
  single-device sweep. Monte Carlo sample batches are split over the same mesh axis.

These are host-side drivers for concrete speed grids. ``chunked_unbalance_response`` also works
under ``jax.grad`` with respect to the system and the unbalances (the chunks are then kept as JAX
arrays and concatenated; tested against central differences). With ``jax.distributed`` (one
process per host or GPU) the same calls run over the devices of every process; results come back
gathered onto every process (``multihost_utils.process_allgather``), except the still-sharded
arrays that ``sharded_unbalance_response`` returns.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from typing import Any, TextIO

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding
from jax.sharding import PartitionSpec as P

from .. import solve
from .._pytree import pytree_dataclass
from .._validate import any_traced, is_traced
from ..model.system import System
from ..solve import SpeedSolution
from ..solve import status as st
from . import harmonic, orbits
from .harmonic import Response, Unbalance, check_unbalances, raise_if_singular, uncoupled

#: Name of the mesh axis that speed grids and Monte Carlo samples are split over.
AXIS = "speeds"

#: ``progress(done, total)``: called after each chunk with the number of speeds finished.
ProgressCallback = Callable[[int, int], None]


# ============================================================================= devices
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


def _mesh_size(mesh: Mesh | None, owner: str) -> int:
    if mesh is None:
        return 1
    if not isinstance(mesh, Mesh) or tuple(mesh.axis_names) != (AXIS,):
        raise ValueError(
            f"{owner}: mesh must be a 1-D jax.sharding.Mesh with the axis "
            f"{AXIS!r} (build it with jaxrotor.analysis.sweeps.speed_mesh()); got {mesh!r}."
        )
    return int(mesh.devices.size)


def _sharded_sweep(
    system: System,
    unbalances,
    speeds,
    batch_size: int,
    mesh: Mesh,
    solver: str,
    fallback: bool,
    singular_tol=1e-6,
):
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


def _run_sweep(
    system: System,
    unbalances,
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


# ============================================================================= shared checks
def _prepare(system: System, unbalances, speeds, coupled: bool, owner: str):
    if not coupled:
        system = uncoupled(system)
    unbalances = check_unbalances(system, unbalances)
    return system, unbalances, solve.check_grid(system, speeds, owner, traced_ok=False)


def _positive_int(x, field: str, owner: str) -> int:
    if isinstance(x, bool) or not isinstance(x, int | np.integer) or x < 1:
        raise ValueError(f"{owner}: {field} must be a positive integer, got {x!r}.")
    return int(x)


def _layout(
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
    n_dev = _mesh_size(mesh, owner)
    local = -(-min(_positive_int(chunk, "chunk", owner), n) // n_dev)
    if batch_size is None:
        here = (
            []
            if mesh is None
            else [d for d in mesh.devices.flat if d.process_index == jax.process_index()]
        )
        cpu_devices = len(here) > 1 and all(d.platform == "cpu" for d in here)
        n_h = len(system.shafts)
        layout = solve.blocktri.block_layout(system) if solver == "block" else None
        batch_size = (
            1 if cpu_devices else solve.default_batch_size(system.n_dof, n_h, layout=layout)
        )
    batch = solve.equal_batches(local, _positive_int(batch_size, "batch_size", owner))
    return -(-local // batch) * batch * n_dev, batch


def _host(x) -> np.ndarray:
    """A JAX array as one numpy array on this host; gathers shards held by other processes."""
    if isinstance(x, jax.Array) and not x.is_fully_addressable:
        from jax.experimental import multihost_utils

        return np.asarray(multihost_utils.process_allgather(x, tiled=True))
    return np.asarray(x)


# ============================================================================= speed grids
def chunked_unbalance_response(
    system: System,
    unbalances: Sequence[Unbalance],
    speeds,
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
        (``_layout``).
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
    throw = throw if check is None else check
    system, unbalances, sp = _prepare(system, unbalances, speeds, coupled, owner)
    solver = harmonic.choose_solver(system, solver)
    n = sp.size
    size, batch = _layout(system, chunk, n, batch_size, mesh, owner, solver)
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
                dst[lo : lo + m] = _host(x)[:m]
        if progress is not None:
            progress(lo + m, n)

    # One chunk in flight at a time: two concurrent executions would run two batched LU kernels
    # at once, which deadlocks jaxlib 0.10.2 on CPU (see ``_layout``); chunk i + 1 is only
    # dispatched once chunk i has been copied out.
    for lo in range(0, n, size):
        collect(
            lo,
            _run_sweep(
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
            forces = harmonic.force_vectors(system, unbalances)
            host, label = solve.redo_dense(
                system, forces, sp, host, batch, singular_tol, harmonic.BLOCK_BACKWARD_TOL
            )
        resp = Response.from_solution(system, sp, host, label)
    if throw and not traced:
        raise_if_singular(resp, singular_tol, owner)
    return resp


def sharded_unbalance_response(
    system: System,
    unbalances: Sequence[Unbalance],
    speeds,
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
    throw = throw if check is None else check
    system, unbalances, sp = _prepare(system, unbalances, speeds, coupled, owner)
    solver = harmonic.choose_solver(system, solver)
    mesh = speed_mesh() if mesh is None else mesh
    n = sp.size
    size, batch = _layout(system, n, n, batch_size, mesh, owner, solver)
    out = _run_sweep(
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
        host = SpeedSolution(*(_host(x) for x in out))
        raise_if_singular(Response.from_solution(system, sp, host, solver), singular_tol, owner)
    return resp


def text_progress(
    label: str = "sweep", *, file: TextIO | None = None, width: int = 30
) -> ProgressCallback:
    """A ``progress(done, total)`` callback drawing a one-line text bar with elapsed time and ETA.

    Writes to ``file`` (default ``sys.stderr`` at call time), redrawing the line with ``\\r``
    and ending it when ``done == total``.
    """
    start = time.perf_counter()

    def report(done: int, total: int) -> None:
        out = sys.stderr if file is None else file
        frac = done / total if total else 1.0
        filled = int(width * frac)
        elapsed = time.perf_counter() - start
        eta = elapsed * (total - done) / done if done else float("nan")
        out.write(
            f"\r{label} [{'#' * filled}{'-' * (width - filled)}] {done}/{total} speeds, "
            f"{elapsed:.1f} s elapsed, ETA {eta:.1f} s"
        )
        if done >= total:
            out.write("\n")
        out.flush()

    return report


# ============================================================================= Monte Carlo
@pytree_dataclass(meta=("nodes",))
class MonteCarloResponse:
    """Unbalance responses of many unbalance sets at selected nodes.

    Attributes:
      system: the system solved (uncoupled variant if ``coupled=False`` was asked).
      speeds: (n_speeds,) driving speeds (rad/s).
      ratios: (n_h,) signed speed ratio of each harmonic's shaft (harmonic k = shaft k).
      nodes: ``((shaft, node), ...)`` the nodes kept, in the order of ``amplitudes``' axis 3.
      amplitudes: complex (n_samples, n_speeds, n_h, n_nodes, 2): ``[U, V]`` of each node per
        harmonic, as ``Response.complex_amplitudes``.
      error_estimate: (n_speeds, n_h) the largest estimated relative error of the unit-unbalance
        solves (``Response.error_estimate``); a sample's error is at most this times
        ``sum_j |c_j| |Z_j| / |sum_j c_j Z_j|`` (its cancellation factor).
      status: int32 (n_speeds,) status code of the unit solves per speed
        (``jaxrotor.solve.status``), the or over harmonics and locations.
    """

    system: System
    speeds: Any
    ratios: Any
    nodes: tuple[tuple[str, int], ...]
    amplitudes: Any
    error_estimate: Any
    status: Any = None

    def _node(self, shaft: str, node: int) -> int:
        try:
            return self.nodes.index((shaft, int(node)))
        except ValueError:
            raise ValueError(
                f"MonteCarloResponse: node {node} of shaft {shaft!r} was not kept; "
                f"the nodes are {list(self.nodes)} (pass it in nodes=)."
            ) from None

    def complex_amplitudes(self, shaft: str, node: int):
        """Complex ``[U, V]`` of a node per harmonic: (n_samples, n_speeds, n_h, 2)."""
        return self.amplitudes[:, :, :, self._node(shaft, node), :]

    def coefficients(self, shaft: str, node: int):
        """Orbit coefficients ``[[a1, b1], [a2, b2]]`` per harmonic: (n_samples, n_speeds, n_h,
        2, 2), as ``Response.coefficients``."""
        z = self.complex_amplitudes(shaft, node)
        return jnp.stack([z.real, -z.imag], axis=-1)

    def max_radius(self, shaft: str, node: int):
        """Exact maximum orbit radius (m) per sample and speed, (n_samples, n_speeds); see
        ``Response.max_radius``."""
        return orbits.max_radius_multi(self.coefficients(shaft, node))

    def peak_to_peak(self, shaft: str, node: int):
        """Peak-to-peak orbit size ``2 r_max`` (m), (n_samples, n_speeds)."""
        return 2.0 * self.max_radius(shaft, node)


def _unit_solve(system: System, unit_forces, owner, dofs: np.ndarray, speed, solver: str, tol):
    """Unit-unbalance amplitudes at ``dofs`` (n_unb, n_out) and diagnostics (n_h,) at a speed.

    ``vmap`` over the unbalance locations of ``solve.solve_at_speed``: only the right-hand sides
    are batched, so the matrices and their factors are computed once per harmonic.
    """
    obj = solve.solver_object(system, solver)
    sol = jax.vmap(solve.solve_at_speed, in_axes=(None, 0, None, None, None, None))(
        system, unit_forces, speed, obj, None, tol
    )
    zsel = sol.amplitudes[np.arange(owner.size), owner][:, dofs]
    return (
        zsel,
        jnp.max(sol.residual, axis=0),
        sol.pivot_ratio[0],
        jnp.max(sol.error_estimate, axis=0),
        st.reduce(sol.status, axis=0),
    )


def _unit_sweep(
    system: System,
    unbalances,
    speeds,
    dofs: tuple[int, ...],
    batch_size: int,
    solver: str = "dense",
    singular_tol=1e-6,
):
    owner = np.array([system.shaft_index(u.shaft) for u in unbalances])
    unit = jnp.stack(
        [harmonic.force_vectors(system, [Unbalance(u.shaft, u.node, 1.0, 0.0)]) for u in unbalances]
    )
    idx = np.asarray(dofs)
    return solve.grid.batched_map(
        lambda s: _unit_solve(system, unit, owner, idx, s, solver, singular_tol), speeds, batch_size
    )


_unit_sweep_jit = jax.jit(_unit_sweep, static_argnames=("dofs", "batch_size", "solver"))


def _sharded_unit_sweep(
    system, unbalances, speeds, dofs, batch_size, mesh, solver="dense", singular_tol=1e-6
):
    def body(system, unbalances, speeds, tol):
        return _unit_sweep(system, unbalances, speeds, dofs, batch_size, solver, tol)

    return jax.shard_map(body, mesh=mesh, in_specs=(P(), P(), P(AXIS), P()), out_specs=P(AXIS))(
        system, unbalances, speeds, singular_tol
    )


_sharded_unit_sweep_jit = jax.jit(
    _sharded_unit_sweep, static_argnames=("dofs", "batch_size", "mesh", "solver")
)


@jax.jit
def _combine(coef, onehot, unit):
    """(S, J) unbalance coefficients x (J, H) harmonic of each x (P, J, O) unit responses."""
    return jnp.einsum("sj,jh,pjo->spho", coef, onehot, unit)


def _sample_array(x, name: str, shape: tuple[int, int], owner: str) -> np.ndarray:
    if is_traced(x):
        raise ValueError(
            f"{owner}: {name} must be concrete (the samples are split on the host); "
            f"for gradients use jaxrotor.unbalance_response."
        )
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim == 1 and shape[1] == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[1] != shape[1] or (shape[0] and arr.shape[0] != shape[0]):
        want = f"({shape[0] or 'n_samples'}, {shape[1]})"
        raise ValueError(
            f"{owner}: {name} must have shape {want} (one row per sample, one "
            f"column per unbalance), got {arr.shape}."
        )
    if arr.shape[0] == 0 or not np.all(np.isfinite(arr)):
        raise ValueError(f"{owner}: {name} must be finite, with at least one sample.")
    return arr


def monte_carlo_unbalance_response(
    system: System,
    unbalances: Sequence[Unbalance],
    speeds,
    magnitudes,
    angles=None,
    *,
    nodes: Sequence[tuple[str, int]],
    chunk: int = 256,
    sample_chunk: int = 256,
    mesh: Mesh | None = None,
    progress: ProgressCallback | None = None,
    coupled: bool = True,
    batch_size: int | None = None,
    throw: bool = True,
    singular_tol: float = 1e-6,
    solver: str = "auto",
    check: bool | None = None,
) -> MonteCarloResponse:
    """Unbalance responses of ``n_samples`` unbalance sets at fixed locations, at ``nodes``.

    Sample ``s`` puts ``magnitudes[s, j]`` (kg m) at ``angles[s, j]`` (rad) at the shaft and node
    of ``unbalances[j]`` (whose own magnitude and angle are ignored, except that ``angles=None``
    takes each ``unbalances[j].angle``). By superposition (module docstring) its amplitudes are
    ``Z_k(s) = sum_{j on shaft k} m_sj e^{i sigma_j phi_sj} Z_j``, ``Z_j`` the unit-unbalance
    responses: equal to ``unbalance_response`` of that set to rounding (tested to 1e-12).

    Args:
      system, coupled, batch_size, throw, singular_tol: as ``unbalance_response``
        (``check``: the former name of ``throw``).
      solver: as ``unbalance_response``; a speed chunk in which a block solve fails its
        check is redone with the dense LU.
      unbalances: ``Unbalance`` objects giving the locations (shaft, node).
      speeds: (n_speeds,) concrete driving speeds (rad/s, >= 0).
      magnitudes: (n_samples, n_unbalances) kg m (1 g mm = 1e-6 kg m), >= 0.
      angles: (n_samples, n_unbalances) rad, or ``None``.
      nodes: ``(shaft, node)`` pairs (or ``Probe`` objects) whose u, v amplitudes are kept.
      chunk: speeds per compiled unit-response call (default 256; rounded as in
        ``chunked_unbalance_response``).
      sample_chunk: samples per compiled combination call (default 256); with a mesh, each
        sample chunk is split over the devices.
      mesh: ``None`` or a 1-D mesh with axis ``"speeds"`` (``speed_mesh()``): speed chunks and
        sample chunks are split over its devices.
      progress: ``progress(done, total)`` after each speed chunk (speeds finished, ``n_speeds``).

    Returns:
      ``MonteCarloResponse`` (host numpy arrays): amplitudes (n_samples, n_speeds, n_h,
      n_nodes, 2), i.e. ``n_samples x n_speeds x n_h x n_nodes x 32`` bytes.
    """
    owner = "monte_carlo_unbalance_response"
    throw = throw if check is None else check
    system, unbalances, sp = _prepare(system, unbalances, speeds, coupled, owner)
    if any_traced((system, unbalances)):
        raise ValueError(
            f"{owner}: evaluates concrete inputs (a host loop over chunks); for "
            f"gradients use jaxrotor.unbalance_response (with jax.vmap over sets)."
        )
    n_unb = len(unbalances)
    mags = _sample_array(magnitudes, "magnitudes", (0, n_unb), owner)
    n_s = mags.shape[0]
    if np.any(mags < 0):
        raise ValueError(f"{owner}: magnitudes must be >= 0 (kg m); the direction is the angle.")
    if angles is None:
        angs = np.broadcast_to(np.array([float(u.angle) for u in unbalances]), mags.shape)
    else:
        angs = _sample_array(angles, "angles", (n_s, n_unb), owner)
    nodes = tuple(
        (str(p.shaft), int(p.node)) if hasattr(p, "shaft") else (str(p[0]), int(p[1]))
        for p in nodes
    )
    if not nodes:
        raise ValueError(f"{owner}: nodes: give at least one (shaft, node) to keep.")
    dofs = tuple(system.dof(s, nd, d) for s, nd in nodes for d in ("u", "v"))

    n_dev = _mesh_size(mesh, owner)
    n, n_h = sp.size, len(system.shafts)
    solver = harmonic.choose_solver(system, solver)
    size, batch = _layout(system, chunk, n, batch_size, mesh, owner, solver)
    s_size = -(-min(_positive_int(sample_chunk, "sample_chunk", owner), n_s) // n_dev) * n_dev
    k = np.array([system.shaft_index(u.shaft) for u in unbalances])
    sigma = np.array([float(system.topology.spin[i]) for i in k])
    coef = mags * np.exp(1j * sigma * angs)  # (n_s, n_unb)
    onehot = jnp.asarray(np.eye(n_h)[k])  # (n_unb, n_h)
    if mesh is not None:
        onehot = jax.device_put(onehot, NamedSharding(mesh, P()))

    out = np.empty((n_s, n, n_h, len(nodes), 2), dtype=np.complex128)
    err = np.empty((n, n_h))
    piv = np.empty((n, n_h))
    resid = np.empty((n, n_h))
    code = np.empty((n, n_h), dtype=np.int32)
    tol = jnp.asarray(singular_tol, jnp.float64)
    for lo in range(0, n, size):
        m = min(size, n - lo)
        chunk_speeds = solve.grid.window(sp, lo, size)

        def unit_sweep(which, chunk_speeds=chunk_speeds):
            if mesh is None:
                return _unit_sweep_jit(
                    system,
                    unbalances,
                    jnp.asarray(chunk_speeds),
                    dofs=dofs,
                    batch_size=batch,
                    solver=which,
                    singular_tol=tol,
                )
            placed = jax.device_put(chunk_speeds, NamedSharding(mesh, P(AXIS)))
            unit, *diag = _sharded_unit_sweep_jit(
                system,
                unbalances,
                placed,
                dofs=dofs,
                batch_size=batch,
                mesh=mesh,
                solver=which,
                singular_tol=tol,
            )
            return jax.device_put(unit, NamedSharding(mesh, P())), *diag  # replicated

        unit, *diag = unit_sweep(solver)
        redone = solver == "block" and (
            np.any((_host(diag[3]) & st.BLOCK_UNCHECKED) != 0)
            or not np.all(_host(diag[0]) <= harmonic.BLOCK_BACKWARD_TOL)
        )
        if redone:
            unit, *diag = unit_sweep("dense")  # a block solve failed its check: redo the chunk
        for dst, x in zip((resid, piv, err, code), diag, strict=True):
            dst[lo : lo + m] = _host(x)[:m]
        if redone:
            code[lo : lo + m] |= st.REFINED_DENSE
        for s0 in range(0, n_s, s_size):
            c = solve.grid.window(coef, s0, s_size)
            c = jnp.asarray(c) if mesh is None else jax.device_put(c, NamedSharding(mesh, P(AXIS)))
            z = _host(_combine(c, onehot, unit))  # (s_size, size, n_h, 2 n_nodes)
            ms = min(s_size, n_s - s0)
            out[s0 : s0 + ms, lo : lo + m] = z[:ms, :m].reshape(ms, m, n_h, len(nodes), 2)
        if progress is not None:
            progress(lo + m, n)

    if throw:
        ratios = np.abs(np.asarray(system.speed_ratios()))
        st.raise_if_failed(
            owner,
            code,
            sp,
            tol=singular_tol,
            harmonics=tuple((s.name, float(r)) for s, r in zip(system.shafts, ratios, strict=True)),
            error_estimate=err,
            pivot_ratio=piv,
        )
    return MonteCarloResponse(
        system=system,
        speeds=sp,
        ratios=system.speed_ratios(),
        nodes=nodes,
        amplitudes=out,
        error_estimate=err,
        status=np.bitwise_or.reduce(code, axis=1),
    )
