"""Many unbalance sets at fixed locations by superposition of unit-unbalance responses
(``monte_carlo_unbalance_response``, ``MonteCarloResponse``)."""

from __future__ import annotations

from collections.abc import Sequence

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding
from jax.sharding import PartitionSpec as P
from jax.typing import ArrayLike

from ... import solve
from ..._pytree import pytree_dataclass
from ..._validate import any_traced, is_traced
from ...model.components import Unbalance
from ...model.system import System
from ...solve import status as st
from .. import harmonic, orbits
from ..harmonic import prepare_response
from .devices import AXIS, mesh_size, to_host
from .layout import call_layout, positive_int
from .progress import ProgressCallback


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
    speeds: np.ndarray
    ratios: jax.Array
    nodes: tuple[tuple[str, int], ...]
    amplitudes: np.ndarray
    error_estimate: np.ndarray
    status: np.ndarray | None = None

    def _node(self, shaft: str, node: int) -> int:
        try:
            return self.nodes.index((shaft, int(node)))
        except ValueError:
            raise ValueError(
                f"MonteCarloResponse: node {node} of shaft {shaft!r} was not kept; "
                f"the nodes are {list(self.nodes)} (pass it in nodes=)."
            ) from None

    def complex_amplitudes(self, shaft: str, node: int) -> np.ndarray | jax.Array:
        """Complex ``[U, V]`` of a node per harmonic: (n_samples, n_speeds, n_h, 2)."""
        return self.amplitudes[:, :, :, self._node(shaft, node), :]

    def coefficients(self, shaft: str, node: int) -> jax.Array:
        """Orbit coefficients ``[[a1, b1], [a2, b2]]`` per harmonic: (n_samples, n_speeds, n_h,
        2, 2), as ``Response.coefficients``."""
        z = self.complex_amplitudes(shaft, node)
        return jnp.stack([z.real, -z.imag], axis=-1)

    def max_radius(self, shaft: str, node: int) -> jax.Array:
        """Exact maximum orbit radius (m) per sample and speed, (n_samples, n_speeds); see
        ``Response.max_radius``."""
        return orbits.max_radius_multi(self.coefficients(shaft, node))

    def peak_to_peak(self, shaft: str, node: int) -> jax.Array:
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
    speeds: ArrayLike,
    magnitudes: ArrayLike,
    angles: ArrayLike | None = None,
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
    system, unbalances, sp, solver, throw, _ = prepare_response(
        system, unbalances, speeds, owner, coupled, solver, throw, check, traced_ok=False
    )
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
    nodes = solve.probe_keys(system, nodes, f"{owner}: nodes")[0]
    dofs = tuple(system.dof(s, nd, d) for s, nd in nodes for d in ("u", "v"))

    n_dev = mesh_size(mesh, owner)
    n, n_h = sp.size, len(system.shafts)
    size, batch = call_layout(system, chunk, n, batch_size, mesh, owner, solver)
    s_size = -(-min(positive_int(sample_chunk, "sample_chunk", owner), n_s) // n_dev) * n_dev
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
            np.any((to_host(diag[3]) & st.BLOCK_UNCHECKED) != 0)
            or not np.all(to_host(diag[0]) <= harmonic.BLOCK_BACKWARD_TOL)
        )
        if redone:
            unit, *diag = unit_sweep("dense")  # a block solve failed its check: redo the chunk
        for dst, x in zip((resid, piv, err, code), diag, strict=True):
            dst[lo : lo + m] = to_host(x)[:m]
        if redone:
            code[lo : lo + m] |= st.REFINED_DENSE
        for s0 in range(0, n_s, s_size):
            c = solve.grid.window(coef, s0, s_size)
            c = jnp.asarray(c) if mesh is None else jax.device_put(c, NamedSharding(mesh, P(AXIS)))
            z = to_host(_combine(c, onehot, unit))  # (s_size, size, n_h, 2 n_nodes)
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
