r"""The unbalance response of ONE harmonic at chosen locations and its speed derivatives
(traced; ``vmap``-ed over bearing cases and unbalance sets by the compiled entry points).

Each test-unbalance set of the API analysis lies on one shaft s, so only that shaft's harmonic
``w = |r_s| Omega`` is excited: ``D(Omega, w) Z = w^2 F`` (``jaxrotor.analysis.harmonic``), one
solve per speed with the system's solver (block-tridiagonal where it pays). The amplitude at a
location with complex ``(U, V)`` is the peak-to-peak orbit size (twice the semi-major axis)::

    A = 2 sqrt((|U|^2 + |V|^2 + |U^2 + V^2|) / 2)

(``Response.peak_to_peak`` for one harmonic). Its speed derivatives come from the derivatives of
``Z``: with ``D' = dD/dOmega`` (the assembled matrices differentiated in ``Omega``: bearing
tables, gyroscopics, ``w = |r_s| Omega``) and ``b = w^2 F``::

    D Z' = b' - D' Z,     D Z'' = b'' - 2 D' Z' - D'' Z

three solves with one operator, then ``A', A''`` along the Taylor path ``Z + t Z' + t^2 Z''/2``.
A bearing table is piecewise linear in speed, so ``A''`` jumps at its rows (the Newton
iterations of ``sensitivity.af_points`` use it away from them).

``amplitudes_at`` evaluates a batch of (case, set, speed) points (the global grid, the local
grids of the amplification factors, the zooms), all through one compiled program;
``z_derivatives`` and ``amplitude_derivatives`` give ``A'`` and ``A''`` for the
sensitivities (``sensitivity``).
"""

from __future__ import annotations

from collections.abc import Iterable
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from ... import solve
from ...assembly import assemble_unjitted, constant_matrices, frequency_kinds
from ...model.system import System
from ...solve import status as st
from ...solve.solvers import BlockTridiagonal, Dense, linear_solve
from ...solve.speed import lateral_mask
from ...solve.stiffness import dynamic_stiffness, stiffness_bound


def solver_name(system: System) -> str:
    """``"block"`` or ``"dense"`` for ``system`` (``jaxrotor.solve.choose_solver``); the compiled
    functions below take the name (static) and build the solver from the (traced) system."""
    return solve.choose_solver(system)


def _storage(solver):
    layout = getattr(solver, "layout", None)
    if layout is None:
        return None, None, (lambda f: f), (lambda x: x)
    pad = jnp.asarray(layout.padding_identity())
    return layout, pad, layout.to_blocks, layout.from_blocks


def amplitude(z: jax.Array) -> jax.Array:
    """Peak-to-peak orbit size ``2 r_max`` of single-harmonic ``(U, V)`` pairs ``z (..., 2)``
    (module docstring); smooth except at a circular orbit, where its gradient is taken as 0 in
    the ``|U^2 + V^2|`` term (the symmetric, central-difference value)."""
    u, v = z[..., 0], z[..., 1]
    a2 = jnp.abs(u) ** 2 + jnp.abs(v) ** 2
    s = u * u + v * v
    m2 = jnp.real(s) ** 2 + jnp.imag(s) ** 2
    pos = m2 > 0
    mod = jnp.where(pos, jnp.sqrt(jnp.where(pos, m2, 1.0)), 0.0)
    return 2.0 * jnp.sqrt(0.5 * (a2 + mod))


def solve_one(
    system: System,
    force: jax.Array,
    ratio: ArrayLike,
    speed: ArrayLike,
    solver: Dense | BlockTridiagonal,
    tol: float = 1e-6,
) -> tuple[jax.Array, jax.Array]:
    """``(Z (n_dof,), status)`` of the harmonic ``w = ratio speed`` forced by ``force``
    (n_dof,, per unit w^2): the solve of ``jaxrotor.solve.solve_at_speed`` for one harmonic."""
    layout, pad, to_storage, from_storage = _storage(solver)
    const = constant_matrices(system, layout)
    w = ratio * speed
    freq = w if frequency_kinds(system) else None
    mats = assemble_unjitted(system, speed, layout, const, frequency=freq)
    finite = jnp.all(jnp.isfinite(mats.K)) & jnp.all(jnp.isfinite(mats.C))
    d = dynamic_stiffness(mats, w, pad=pad, at_rest=True)
    bound = stiffness_bound(mats, w, at_rest=True)
    if pad is not None:
        bound = jnp.where(w == 0, bound + pad, bound)
    lateral = lateral_mask(system.n_dof, layout)
    sol = linear_solve(solver, d, to_storage(w**2 * force)[..., None], bound, lateral, tol)
    z = from_storage(sol.value[..., 0])
    return z, sol.status[0] | st.flag(~finite, st.OUT_OF_TABLE)


def z_derivatives(
    system: System,
    force: jax.Array,
    ratio: ArrayLike,
    speed: jax.Array,
    solver: Dense | BlockTridiagonal,
) -> tuple[jax.Array, jax.Array, jax.Array]:
    """``(Z, Z', Z'')`` (each (n_dof,)) at ``speed``: module docstring (no diagnostics; the
    solves are refined once). Differentiable w.r.t. the system's leaves (first order)."""
    layout, pad, to_storage, from_storage = _storage(solver)
    const = constant_matrices(system, layout)
    freq_dep = bool(frequency_kinds(system))

    def dmat(om):
        w = ratio * om
        mats = assemble_unjitted(system, om, layout, const, frequency=w if freq_dep else None)
        return dynamic_stiffness(mats, w, pad=pad)

    def d_and_d1(om):
        return jax.jvp(dmat, (om,), (jnp.ones_like(om),))

    (d, d1), (_, d2) = jax.jvp(d_and_d1, (speed,), (jnp.ones_like(speed),))
    f = to_storage(force.astype(jnp.complex128))[..., None]  # one column
    b0, b1, b2 = (ratio**2 * speed**2) * f, (2.0 * ratio**2 * speed) * f, (2.0 * ratio**2) * f

    def lsolve(rhs):
        return linear_solve(solver, d, rhs).value

    z0 = lsolve(b0)
    z1 = lsolve(b1 - solver.matvec(d1, z0))
    z2 = lsolve(b2 - 2.0 * solver.matvec(d1, z1) - solver.matvec(d2, z0))
    return tuple(from_storage(z[..., 0]) for z in (z0, z1, z2))


def amplitude_derivatives(
    z0: jax.Array, z1: jax.Array, z2: jax.Array, dofs: ArrayLike
) -> tuple[jax.Array, jax.Array, jax.Array]:
    """``(A, A', A'')`` at the locations ``dofs (n_loc, 2)`` from ``Z, Z', Z''``."""

    def along(t):
        return amplitude((z0 + t * z1 + 0.5 * t * t * z2)[dofs])

    def first(t):
        return jax.jvp(along, (t,), (jnp.ones_like(t),))

    t0 = jnp.zeros(())
    (a, a1), (_, a2) = jax.jvp(first, (t0,), (jnp.ones_like(t0),))
    return a, a1, a2


def _derivs(system, force, ratio, speed, dofs, solver):
    return amplitude_derivatives(*z_derivatives(system, force, ratio, speed, solver), dofs)


def _pick(stacked, i):
    return jax.tree_util.tree_map(lambda x: x[i], stacked)


#: Speeds per chunk of ``amplitudes_at``: the points of one (case, set) go in chunks of this
#: many (the last padded with its last speed), solved ``CHUNK_BATCH`` at a time.
CHUNK = 64
CHUNK_BATCH = 16
#: Chunks per compiled call (padded with copies of the last).
CHUNKS = 8


@partial(jax.jit, static_argnames=("solver",))
def _chunks(stacked, case, forces, ratios, speeds, dofs, solver):
    """Amplitudes ``(n_chunks, CHUNK, n_loc)`` and status ``(n_chunks, CHUNK)``: chunk g is case
    ``case[g]``'s system forced by ``forces[g]`` (harmonic ratio ``ratios[g]``) at the driver
    speeds ``speeds[g]``; the system and its constant matrices once per chunk, the speeds in
    ``lax.map`` batches of ``CHUNK_BATCH``."""

    def one(c, f, r, sp):
        system = _pick(stacked, c)
        obj = solve.solver_object(system, solver)

        def batch_fn(sb):
            z, code = jax.vmap(lambda s: solve_one(system, f, r, s, obj))(sb)
            return amplitude(z[:, dofs]), code

        return solve.map_batches(batch_fn, sp, CHUNK_BATCH)

    return jax.vmap(one)(case, forces, ratios, speeds)


def amplitudes_at(
    stacked: System,
    case: ArrayLike,
    sets: ArrayLike,
    speeds: ArrayLike,
    forces: ArrayLike,
    ratios: ArrayLike,
    dofs: ArrayLike,
    solver: str,
) -> tuple[np.ndarray, np.ndarray]:
    """Amplitudes ``(n_points, n_loc)`` at the locations ``dofs`` and the status ``(n_points,)``
    of a batch of points (host arrays): point k is unbalance set ``sets[k]`` of case ``case[k]``
    (``forces (n_cases, n_sets, n_dof)``, harmonic ratios ``ratios (n_cases, n_sets)``) at the
    driver speed ``speeds[k]``. The points of each (case, set) go in chunks of ``CHUNK``
    speeds, ``CHUNKS`` chunks per call: every call has one shape, whatever the points (the
    global grid, the local grids across the peaks, the zooms: one compiled program)."""
    case, sets = np.asarray(case, np.int32), np.asarray(sets, np.int32)
    speeds = np.asarray(speeds, np.float64)
    rows = []  # chunks (case, set, speeds (CHUNK,)); each point's (chunk, slot) in ``slot``
    slot = np.zeros((len(case), 2), np.int64)
    for key in dict.fromkeys(zip(case.tolist(), sets.tolist(), strict=True)):
        idx = np.flatnonzero((case == key[0]) & (sets == key[1]))
        for lo in range(0, idx.size, CHUNK):
            part = idx[lo : lo + CHUNK]
            sp = np.concatenate([speeds[part], np.full(CHUNK - part.size, speeds[part[-1]])])
            slot[part] = np.stack([np.full(part.size, len(rows)), np.arange(part.size)], axis=1)
            rows.append((key[0], key[1], sp))
    n_rows = len(rows)
    n_calls = -(-n_rows // CHUNKS)
    rows += [rows[-1]] * (n_calls * CHUNKS - n_rows)
    c = np.array([r[0] for r in rows], np.int32)
    k = np.array([r[1] for r in rows], np.int32)
    sp = np.stack([r[2] for r in rows])
    f, r = np.asarray(forces)[c, k], np.asarray(ratios)[c, k]
    dofs = jnp.asarray(dofs)
    amp, code = [], []
    for t in range(n_calls):
        cut = slice(t * CHUNKS, (t + 1) * CHUNKS)
        a, s = _chunks(stacked, c[cut], f[cut], r[cut], sp[cut], dofs, solver)
        amp.append(np.asarray(a))
        code.append(np.asarray(s))
    amp, code = np.concatenate(amp), np.concatenate(code)
    return amp[slot[:, 0], slot[:, 1]], code[slot[:, 0], slot[:, 1]]


def location_dofs(system: System, locations: Iterable[tuple[str, int]]) -> np.ndarray:
    """(n_loc, 2) global u, v indices of ``(shaft, node)`` locations."""
    return np.array([[system.dof(s, n, "u"), system.dof(s, n, "v")] for s, n in locations])
