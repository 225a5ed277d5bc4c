"""Multi-frequency unbalance response over a speed grid (seed paper Eqs. 6-10, done right).

Each shaft s spins at ``Omega_s = r_s Omega`` (signed). An unbalance ``m e`` (kg m) on shaft s at
angle ``phi`` (rad, in global axes at t = 0, from +X towards +Y) turns with its shaft, so its force
``m e w_s^2 [cos(phi + Omega_s t), sin(phi + Omega_s t)]`` has frequency ``w_s = |Omega_s|`` and
complex amplitude (``f = Re(F e^{i w_s t})``, ``sigma = sign(Omega_s)``)::

    F_u = m e w_s^2 e^{i sigma phi},     F_v = -i sigma m e w_s^2 e^{i sigma phi}

Every shaft's unbalances excite the WHOLE coupled system at that shaft's own frequency, with every
shaft's gyroscopics at its own signed speed and every bearing at its own shaft's speed. So for
each driving speed and each harmonic k (one per shaft), with ``D`` from ``jaxrotor.assembly``::

    D(Omega, w_k) Z_k = F_k,        q(t) = sum_k Re(Z_k e^{i w_k t})

which is the paper's Eq. (8) in complex form: with ``a = Re Z_1``, ``b = -Im Z_1`` (and c, d for
the driven harmonic) ``q = a cos w1 t + b sin w1 t + c cos w2 t + d sin w2 t`` (Eq. 7). A solver
that excites a driven-shaft unbalance at the driver's frequency (as ROSS 2.3 does for geared
rotors) gets both the frequency and the resonances wrong.

The sweep is one compiled computation: ``lax.map`` over the speed grid in batches (each batch
vmapped), one LU solve per (speed, harmonic), no matrix inverse, no Python loop over speeds.
Two solvers (``choose_solver``): the dense LU with partial pivoting of the n x n dynamic
stiffness (O(n^3) per solve), and the default for all but small models, the block-tridiagonal
LU of ``jaxrotor.blocktri`` (O(n b^2) with blocks of b DOFs: b = 5 on a single shaft, 10 on the
geared turbo-chiller), whose every solve is refined once and checked, with a dense redo where
the check fails. Peak memory is one batch's matrices and factorisations (``n^2`` numbers per
matrix dense, ``3 n b`` block; ``working_bytes_per_speed``) plus the result, ``speeds x
harmonics x n_dof``. Gradients (``jax.grad``/``jax.jacfwd`` with respect to any physical
parameter: bearing coefficients, mesh stiffness, unbalances, ...) flow through the solves (by
implicit differentiation in the block solver).

Accuracy check: LU with partial pivoting is backward stable, so a residual is tiny even at an
exact undamped resonance, where the amplitudes are meaningless. Each solve therefore also returns
an estimate of the relative error of its amplitudes (``Response.error_estimate``; see
``_solve_one``), and ``unbalance_response`` raises ``SingularResponseError`` naming the speeds
where it exceeds ``singular_tol``.
"""

from __future__ import annotations

import copy
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from . import blocktri, dofs, orbits
from ._pytree import pytree_dataclass
from ._validate import any_traced, is_traced, node_index, speed_values
from .assembly import assemble_unjitted, check_speed_range, constant_matrices
from .components import Shaft, Unbalance
from .system import System


class SingularResponseError(ValueError):
    """The dynamic stiffness is singular or nearly so at some speeds (an undamped resonance)."""


def _check_unbalances(system: System, unbalances) -> tuple[Unbalance, ...]:
    unbalances = tuple(unbalances)
    if not unbalances:
        raise ValueError("unbalances: give at least one jaxrotor.Unbalance.")
    for u in unbalances:
        if not isinstance(u, Unbalance):
            raise ValueError(
                f"unbalances: expected jaxrotor.Unbalance objects, got " f"{type(u).__name__}."
            )
        owner = f"Unbalance(shaft={u.shaft!r}, node={u.node})"
        i = system.topology.shaft_index(u.shaft, owner)
        node_index(u.node, system.topology.n_nodes[i], "node", owner, u.shaft)
    return unbalances


def force_vectors(system: System, unbalances) -> jax.Array:
    """Complex force amplitudes per unit ``w^2``: (n_shafts, n_dof), row k = harmonic of shaft k."""
    n_h = len(system.shafts)
    f = jnp.zeros((n_h, system.n_dof), dtype=jnp.complex128)
    if not unbalances:
        return f
    k = np.array([system.shaft_index(u.shaft) for u in unbalances])
    iu = np.array([system.dof(u.shaft, u.node, "u") for u in unbalances])
    iv = np.array([system.dof(u.shaft, u.node, "v") for u in unbalances])
    sigma = jnp.asarray([float(system.topology.spin[i]) for i in k])
    me = jnp.stack([jnp.asarray(u.magnitude) for u in unbalances])
    ang = jnp.stack([jnp.asarray(u.angle) for u in unbalances])
    fu = me * jnp.exp(1j * sigma * ang)
    f = f.at[k, iu].add(fu)
    return f.at[k, iv].add(-1j * sigma * fu)


#: Unit roundoff of float64 (2^-53): the relative rounding of each entry of K, M, C, G and F.
_ROUNDOFF = float(np.finfo(np.float64).eps) / 2.0
#: Seed of the two fixed random-sign probe vectors of the error estimate (deterministic).
_PROBE_SEED = 20050101


def _probe_signs(n: int) -> np.ndarray:
    """Two fixed +-1 vectors (n, 2), built once per trace in numpy (static)."""
    return np.random.default_rng(_PROBE_SEED).choice([-1.0, 1.0], size=(n, 2))


def _solve_one(system: System, forces, speed, const=None):
    """Z (n_h, n_dof) and the diagnostics (n_h,) each at one driving speed.

    Per harmonic k: ``D_k Z_k = w_k^2 F_k`` with ``D_k = K - w_k^2 M + i w_k (C + G)``, one LU
    factorisation (partial pivoting) and one solve; no inverse. A harmonic whose frequency is 0
    (speed 0) has no force, so ``Z_k = 0``: it is solved with ``M`` (positive definite) in place
    of ``D_k = K``, which is singular for every free-floating twist (all geared trains).
    The diagnostics are described in ``_diagnostics``.
    """
    mats = assemble_unjitted(system, speed, const=const)
    w = jnp.abs(system.speed_ratios()) * speed
    cg = mats.C + mats.G

    def factor_solve(wk, fk):
        d = mats.K - wk**2 * mats.M + 1j * wk * cg
        d = jnp.where(wk == 0, mats.M.astype(d.dtype), d)
        lu, piv = jax.scipy.linalg.lu_factor(d)
        return jax.scipy.linalg.lu_solve((lu, piv), wk**2 * fk), lu, piv

    z, lu, piv = jax.vmap(factor_solve)(w, forces)
    return (z, *_diagnostics(system.n_dof, mats.K, mats.M, cg, w, forces, z, lu, piv))


def _diagnostics(n_dof: int, K, M, CG, w, forces, z, lu, piv):
    """``(residual, pivot_ratio, error_estimate)``, each (n_h,), of the solves of one speed.

    No gradient flows through them. With ``|D| <= |K| + w^2 |M| + w |C + G|`` entrywise and
    ``r = w^2 F - (K Z - w^2 M Z + i w (C + G) Z)`` (the residual against the unrounded data):

    * ``residual``: normwise backward error ``|r|_inf / |(|K| + w^2 |M| + w |C + G|) |Z| +
      |w^2 F||_inf`` (~1e-16: LU with partial pivoting is backward stable, so this stays small
      even at an exact resonance).
    * ``pivot_ratio``: smallest / largest |U_ii| of the LU factors (a rough singularity flag).
    * ``error_estimate``: estimated relative error ``|dZ|_inf / |Z|_inf`` of the lateral
      amplitudes (the u, v DOFs that orbits are made of; rotations and twists are left out, so
      that the free rigid-body twist of a geared train, nearly singular at low speed but never
      excited and without lateral motion, does not count). A backward-stable solve is exact for
      a matrix within roundoff of ``D``, and ``D`` itself carries the roundoff of forming
      ``K - w^2 M + i w (C + G)``; the resulting error is ``dZ = D^-1 dr`` with
      ``|dr| <~ u ((|K| + w^2 |M| + w |C + G|) |Z| + |w^2 F|)`` componentwise (u = 2^-53), plus
      the iterative-refinement correction ``D^-1 r`` of the computed solution. ``D^-1`` is
      applied, with the same LU factors, to ``r`` and to two fixed random-sign versions of the
      componentwise bound (statistical condition estimation: Kenney & Laub 1994, SIAM J. Sci.
      Comput. 15, 36-61; Higham, "Accuracy and Stability of Numerical Algorithms", 2nd ed.,
      SIAM 2002, chapters 7, 12 and 15); the largest wins. It costs one extra triangular solve
      with 3 right-hand sides per harmonic, is invariant to the scaling of the DOFs (a stiff
      element next to a light node does not trigger it), is ~1e-14 for damped models, and
      reaches O(1) at an undamped resonance on the grid, where ``D`` is singular to working
      precision.

    The products with ``K, M, C + G`` (shared by the harmonics) are real matrix products with
    the harmonics as columns, which is cheaper than a complex product with each ``D``.
    """
    K, M, CG, w, forces, z, lu = (lax.stop_gradient(x) for x in (K, M, CG, w, forces, z, lu))
    zt = z.T  # (n_dof, n_h)
    rhs = (w[:, None] ** 2 * forces).T

    def real_times(a, x):
        return a @ x.real + 1j * (a @ x.imag)

    r = rhs - (real_times(K, zt) - w**2 * real_times(M, zt) + 1j * w * real_times(CG, zt))
    az = jnp.abs(zt)
    mag = jnp.abs(K) @ az + w**2 * (jnp.abs(M) @ az) + w * (jnp.abs(CG) @ az) + jnp.abs(rhs)
    r_max, mag_max = jnp.max(jnp.abs(r), axis=0), jnp.max(mag, axis=0)
    resid = jnp.where(
        mag_max > 0,
        r_max / jnp.where(mag_max > 0, mag_max, 1.0),
        jnp.where(r_max == 0, 0.0, jnp.inf),
    )
    du = jnp.abs(jnp.diagonal(lu, axis1=-2, axis2=-1))
    pivot_ratio = jnp.min(du, axis=-1) / jnp.max(du, axis=-1)
    signs = jnp.asarray(_probe_signs(n_dof))
    # (n_h, n_dof, 3): the residual and the two signed componentwise bounds of each harmonic
    probes = jnp.concatenate(
        [r.T[:, :, None], (_ROUNDOFF * mag.T)[:, :, None] * signs[None]], axis=2
    )
    dz = jax.vmap(lambda f, p, b: jax.scipy.linalg.lu_solve((f, p), b))(lu, piv, probes)
    lateral = np.flatnonzero(dofs.mask("translational", n_dof))
    dz_uv = jnp.abs(dz[:, lateral, :])
    zmax = jnp.max(az[lateral], axis=0)
    err = jnp.max(dz_uv, axis=(1, 2)) / jnp.where(zmax > 0, zmax, 1.0)
    err = jnp.where(
        zmax > 0, err, jnp.where(jnp.all(jnp.isfinite(dz_uv), axis=(1, 2)), 0.0, jnp.inf)
    )
    return resid, pivot_ratio, err


def _solve_one_block(system: System, layout, forces, speed, const=None):
    """``_solve_one`` with the block-tridiagonal solver (``jaxrotor.blocktri``).

    Same equations, same outputs (global DOF order) and the same three diagnostics, computed on
    the block storage (``blocktri.solve_checked``): the solve is refined once, ``residual`` is
    the backward error of the refined solution, which the caller checks against
    ``BLOCK_BACKWARD_TOL`` before trusting it (there is no pivoting across blocks), and the
    error estimate applies the block factors to the same kind of probes as the dense path.
    """
    mats = assemble_unjitted(system, speed, layout=layout, const=const)
    pad = jnp.asarray(layout.padding_identity())
    w = jnp.abs(system.speed_ratios()) * speed
    cg = mats.C + mats.G
    f_blk = jax.vmap(layout.to_blocks)(forces)  # (n_h, nb, b)
    lateral = np.zeros(layout.size, dtype=bool)
    lateral[layout.position] = dofs.mask("translational", system.n_dof)
    lateral = lateral.reshape(layout.n_blocks, layout.block)
    abs_k, abs_m, abs_cg = (jnp.abs(lax.stop_gradient(a)) for a in (mats.K, mats.M, cg))

    def one(wk, fk):
        d = mats.K - wk**2 * mats.M + 1j * wk * cg + pad
        d = jnp.where(wk == 0, (mats.M + pad).astype(d.dtype), d)
        ws = lax.stop_gradient(wk)
        bound = jnp.where(ws == 0, abs_m, abs_k + ws**2 * abs_m + ws * abs_cg)
        z, (resid, piv, err) = blocktri.solve_checked(d, (wk**2 * fk)[..., None], bound, lateral)
        return layout.from_blocks(z[..., 0]), resid[0], piv[0], err[0]

    if w.shape[0] == 1:  # one harmonic: no vmap (less to trace and lower)
        return tuple(x[None] for x in one(w[0], f_blk[0]))
    return jax.vmap(one)(w, f_blk)


#: Solvers of ``unbalance_response``: see ``choose_solver``.
SOLVERS = ("auto", "block", "dense")
#: Largest backward error of a refined block-tridiagonal solve that is accepted as is (about 45
#: unit roundoffs; a dense LU with partial pivoting gives 1e-16 to 1e-15). Solves above it, or
#: non-finite ones, are re-solved with the dense LU.
BLOCK_BACKWARD_TOL = 1e-14
#: ``solver="auto"`` takes the block solver when it needs at most this fraction of the dense
#: LU's estimated flops (``BlockLayout.dense_cost_ratio`` >= 1 / fraction).
_AUTO_MIN_GAIN = 3.0


def choose_solver(system: System, solver: str = "auto") -> str:
    """``"block"`` or ``"dense"``: the solver ``unbalance_response`` uses for ``system``.

    * ``"dense"``: one LU with partial pivoting of the full ``n x n`` dynamic stiffness per
      (speed, harmonic), O(n^3).
    * ``"block"``: the block-tridiagonal LU of ``jaxrotor.blocktri`` on the node ordering that
      makes the matrices block-tridiagonal (gear meshes and inter-shaft bearings included),
      O(n b^2) with blocks of ``b`` DOFs; refined once and checked (``BLOCK_BACKWARD_TOL``);
      any solve that fails the check is redone with the dense LU.
    * ``"auto"`` (default): ``"block"`` when its estimated cost is at most a third of the dense
      one (a single shaft of 7 nodes or more, the turbo-chiller, ROSS's examples), else
      ``"dense"`` (small models, where the dense LU is as fast and compiles sooner).
    """
    if solver not in SOLVERS:
        raise ValueError(f"solver: must be one of {SOLVERS}, got {solver!r}.")
    if solver != "auto":
        return solver
    gain = blocktri.block_layout(system).dense_cost_ratio
    return "block" if gain >= _AUTO_MIN_GAIN else "dense"


def _sweep(
    system: System,
    unbalances,
    speeds,
    batch_size: int,
    solver: str = "dense",
    fallback: bool = False,
):
    """The solver's ``_solve_one`` over the grid: ``lax.map`` over batches of ``batch_size``
    speeds (each batch vmapped).

    The grid is padded (with its last speed) to a whole number of batches, so the computation
    is ONE scan whose iterations run one after the other. ``lax.map`` would otherwise solve the
    remainder in a separate branch that XLA may run at the same time as the scan; with jaxlib
    0.10's CPU LAPACK kernels, which wait for helpers from the same intra-op thread pool
    (``ParallelBatchMap``), two concurrent LU calls can take every thread of a small pool and
    deadlock (observed on 2 cores). The padded speeds are dropped from the result.

    ``fallback`` (block solver only, for traced calls where the host cannot redo a solve): a
    batch in which any solve fails the backward-error check is solved again with the dense LU
    (``lax.cond``; under an outer ``vmap`` both branches run).
    """
    forces = force_vectors(system, unbalances)
    n = speeds.shape[0]
    n_pad = -n % batch_size
    if n_pad:
        speeds = jnp.concatenate([speeds, jnp.broadcast_to(speeds[-1], (n_pad,))])
    # the speed-independent matrices once, outside the loop over speeds
    const_dense = constant_matrices(system) if solver == "dense" or fallback else None
    dense = jax.vmap(lambda s: _solve_one(system, forces, s, const_dense))
    if solver == "dense":
        body = dense
    else:
        layout = blocktri.block_layout(system)
        const = constant_matrices(system, layout)
        block = jax.vmap(lambda s: _solve_one_block(system, layout, forces, s, const))
        if fallback:

            def body(sb):
                out = block(sb)
                bad = jnp.any(~(out[1] <= BLOCK_BACKWARD_TOL))
                return lax.cond(bad, dense, lambda _: out, sb)

        else:
            body = block
    out = lax.map(body, speeds.reshape(-1, batch_size))
    return tuple(x.reshape(-1, *x.shape[2:])[:n] for x in out)


_sweep_jit = jax.jit(_sweep, static_argnames=("batch_size", "solver", "fallback"))


def _redo_dense(system: System, unbalances, speeds: np.ndarray, out, batch_size: int):
    """Host side: re-solve with the dense LU the speeds where a block solve failed its check.

    ``out`` = (Z, residual, pivot ratio, error estimate) of the block sweep. Returns the
    outputs (unchanged arrays if nothing failed, else numpy arrays with the failed speeds
    replaced) and the ``Response.solver`` label (``"block"`` or ``"block+dense:N"``). The
    redone speeds are padded to a power of two so that only a few sizes are ever compiled.
    """
    bad = np.flatnonzero(~np.all(np.asarray(out[1]) <= BLOCK_BACKWARD_TOL, axis=1))
    if bad.size == 0:
        return out, "block"
    m = 1 << int(np.ceil(np.log2(bad.size)))
    sp = np.concatenate([speeds[bad], np.repeat(speeds[bad[-1:]], m - bad.size)])
    batch = 1 << int(np.log2(min(batch_size, m)))  # a power of two, so it divides m
    redo = _sweep_jit(system, unbalances, jnp.asarray(sp), batch_size=batch, solver="dense")
    fixed = []
    for x, y in zip(out, redo, strict=True):
        x = np.array(x)
        x[bad] = np.asarray(y)[: bad.size]
        fixed.append(x)
    return tuple(fixed), f"block+dense:{bad.size}"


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


def working_bytes_per_speed(n_dof: int, n_harmonics: int, layout=None) -> int:
    """Bytes of working matrices one speed of a batch needs (the budget ``default_batch_size``
    divides).

    Dense: a complex ``D`` and its LU factors per harmonic (2 x 16 n^2 bytes each) and eight
    real n x n matrices (``M, K, C, G``, ``C + G`` and the magnitudes of the error estimate).
    Block (``layout`` given): the same count of block-storage arrays (``n_blocks x 3 x b^2``
    numbers each) plus the factors (2 complex ``n_blocks x b^2`` per harmonic).
    """
    if layout is None:
        return (2 * 16 * n_harmonics + 8 * 8) * n_dof**2
    nb, b = layout.n_blocks, layout.block
    return (2 * 16 * n_harmonics + 8 * 8) * 3 * nb * b**2 + 2 * 16 * n_harmonics * nb * b**2


def default_batch_size(
    n_dof: int, n_harmonics: int, budget_bytes: float = 64e6, layout=None
) -> int:
    """Speeds per vmapped batch so that the working matrices of a batch stay within a budget
    (``working_bytes_per_speed``; at most 256 speeds)."""
    per_speed = working_bytes_per_speed(n_dof, n_harmonics, layout)
    return int(max(1, min(256, budget_bytes // per_speed)))


@pytree_dataclass(meta=("solver",))
class Response:
    """Unbalance response over a speed grid.

    Attributes:
      system: the system solved (uncoupled variant if ``coupled=False`` was asked).
      speeds: (n_speeds,) driving speeds (rad/s).
      ratios: (n_h,) signed speed ratio of each harmonic's shaft (harmonic k = shaft k).
      amplitudes: complex (n_speeds, n_h, n_dof): ``q = sum_k Re(Z_k e^{i |r_k| Omega t})``.
      residual: (n_speeds, n_h) relative residual of each solve (backward error, ~1e-16).
      pivot_ratio: (n_speeds, n_h) smallest/largest LU pivot magnitude (near 0: near-singular).
      error_estimate: (n_speeds, n_h) estimated relative error of the lateral (u, v)
        ``amplitudes``, normwise over the nodes (~1e-14 typically, O(1) at an undamped
        resonance). ``check=True`` raises where it exceeds ``singular_tol``.
      solver: how the solves were done: ``"dense"``, ``"block"``, or ``"block+dense:N"`` when N
        speeds failed the block solver's backward-error check and were redone densely.
    """

    system: System
    speeds: Any
    ratios: Any
    amplitudes: Any
    residual: Any
    pivot_ratio: Any
    error_estimate: Any = None
    solver: str = "dense"

    @classmethod
    def from_sweep(cls, system: System, speeds, out, solver: str = "dense") -> Response:
        """The response of a sweep's ``(Z, residual, pivot ratio, error estimate)``."""
        z, resid, piv, err = out
        return cls(
            system=system,
            speeds=speeds,
            ratios=system.speed_ratios(),
            amplitudes=z,
            residual=resid,
            pivot_ratio=piv,
            error_estimate=err,
            solver=solver,
        )

    @property
    def frequencies(self):
        """(n_speeds, n_h) excitation frequency of each harmonic (rad/s)."""
        return jnp.abs(self.ratios)[None, :] * self.speeds[:, None]

    def dof_amplitudes(self, shaft: str, node: int, dof: str | int):
        """Complex amplitude of one DOF, (n_speeds, n_h)."""
        return self.amplitudes[:, :, self.system.dof(shaft, node, dof)]

    def complex_amplitudes(self, shaft: str, node: int):
        """Complex ``[U, V]`` of a node per harmonic: (n_speeds, n_h, 2)."""
        return self.amplitudes[:, :, dofs.translational(self.system.dof(shaft, node, 0))]

    def coefficients(self, shaft: str, node: int):
        """Orbit coefficient matrices ``[[a1, b1], [a2, b2]]`` per harmonic: (n_speeds, n_h, 2, 2).

        Row 0 horizontal (u), row 1 vertical (v); column 0 the cos coefficient ``Re Z``, column 1
        the sin coefficient ``-Im Z``. For a two-shaft train, harmonic 0 gives the paper's
        (a1, b1, a2, b2) and harmonic 1 its (c1, d1, c2, d2).
        """
        z = self.complex_amplitudes(shaft, node)
        return jnp.stack([z.real, -z.imag], axis=-1)

    def paper_coefficients(self, shaft: str, node: int) -> dict[str, Any]:
        """The seed paper's a1, b1, a2, b2 (driver harmonic) and c1, d1, c2, d2 (driven)."""
        if len(self.system.shafts) != 2:
            raise ValueError(
                "paper_coefficients: defined for two-shaft systems; use "
                "coefficients() for any number of harmonics."
            )
        c = self.coefficients(shaft, node)
        return {
            "a1": c[:, 0, 0, 0],
            "b1": c[:, 0, 0, 1],
            "a2": c[:, 0, 1, 0],
            "b2": c[:, 0, 1, 1],
            "c1": c[:, 1, 0, 0],
            "d1": c[:, 1, 0, 1],
            "c2": c[:, 1, 1, 0],
            "d2": c[:, 1, 1, 1],
        }

    def max_radius(self, shaft: str, node: int):
        """Exact maximum orbit radius (m) over independent harmonic phases, (n_speeds,).

        ``max |sum_k M_k p(th_k)|`` over independent ``th_k`` (``orbits.max_radius_multi``): the
        supremum over time for incommensurate shaft speeds and the worst case over assembly
        phases otherwise (physics notes 3.2). Two shafts with the same speed magnitude (a ratio
        of exactly +-1) give two harmonics of the same frequency whose phases are locked; their
        sum is then one ellipse and this value is an upper bound (add their ``coefficients``
        first for the exact radius).
        """
        return orbits.max_radius_multi(self.coefficients(shaft, node))

    def min_radius(self, shaft: str, node: int):
        """Exact minimum orbit radius (m), two harmonics (n_speeds,)."""
        c = self.coefficients(shaft, node)
        if c.shape[1] == 1:
            return orbits.min_radius(c[:, 0], jnp.zeros_like(c[:, 0]))
        if c.shape[1] != 2:
            raise ValueError("min_radius: defined for one or two harmonics.")
        return orbits.min_radius(c[:, 0], c[:, 1])

    def peak_to_peak(self, shaft: str, node: int):
        """Peak-to-peak orbit size ``2 r_max`` (m), as engineers report it, (n_speeds,)."""
        return 2.0 * self.max_radius(shaft, node)

    def time_history(self, shaft: str, node: int, t, speed_index: int):
        """``q1(t), q2(t)`` (m) at one grid speed: array (len(t), 2)."""
        t = jnp.asarray(t, dtype=jnp.float64)
        z = self.complex_amplitudes(shaft, node)[speed_index]  # (n_h, 2)
        w = self.frequencies[speed_index]  # (n_h,)
        ph = jnp.exp(1j * w[None, :] * t[:, None])  # (nt, n_h)
        return jnp.real(ph @ z)


def _with_ratio(shaft: Shaft, ratio) -> Shaft:
    """Copy of ``shaft`` with ``speed_ratio`` set, not re-validated (``ratio`` may be traced)."""
    out = copy.copy(shaft)
    object.__setattr__(out, "speed_ratio", ratio)
    return out


def uncoupled(system: System) -> System:
    """The paper's "uncoupled" model: gear meshes removed, each shaft keeping its speed ratio.

    Generic over element kinds (``jaxrotor.elements``): each kind keeps, drops or replaces its
    components (``ElementKind.uncouple``; gear meshes are dropped). Every shaft but the driver
    gets an explicit ``speed_ratio`` equal to its geared ratio ``System.speed_ratios()``, which
    stays a function of the (removed) gears' base radii, so the uncoupled response is
    differentiable with respect to them too, and this works on traced systems. The spin
    directions are those of the coupled system.
    """
    ratios = system.speed_ratios()
    spin = system.topology.spin
    shafts = list(system.shafts)
    kept = {
        kind.name: tuple(x for x in map(kind.uncouple, items) if x is not None)
        for kind, items in system.components()
    }
    # Validate the structure with concrete placeholder ratios (the static spin signs) ...
    placeholders = [
        s if i == 0 else _with_ratio(s, np.float64(spin[i])) for i, s in enumerate(shafts)
    ]
    out = system.replace_components(kept, shafts=placeholders)
    # ... then put in the actual (possibly traced) ratios; the topology depends only on signs.
    real = tuple(s if i == 0 else _with_ratio(s, ratios[i]) for i, s in enumerate(shafts))
    object.__setattr__(out, "shafts", real)
    return out


def unbalance_response(
    system: System,
    unbalances,
    speeds,
    *,
    coupled: bool = True,
    batch_size: int | None = None,
    check: bool = True,
    singular_tol: float = 1e-6,
    solver: str = "auto",
) -> Response:
    """Unbalance response of ``system`` over driving ``speeds`` (rad/s).

    Solves, for every speed ``Omega`` and every shaft k (harmonic k, frequency
    ``w_k = |r_k| Omega``), ``(K - w_k^2 M + i w_k (C + G)) Z_k = w_k^2 F_k`` with all matrices
    at ``Omega`` (see the module docstring): one compiled computation over the grid.

    Args:
      system: the rotor train.
      unbalances: ``Unbalance`` objects on any shafts.
      speeds: (n,) driving speeds (rad/s, >= 0). At speed 0 the response is 0.
      coupled: ``False`` removes the gear meshes (each shaft on its own, seed Figs. 9-10).
      batch_size: speeds per vmapped batch (default from a 64 MB budget). Peak memory is about
        ``batch_size x (32 n_h + 64) n_dof^2`` bytes plus the result.
      check: with concrete inputs, raise ``SingularResponseError`` where a solve is singular or
        nearly so (estimated relative error of the amplitudes, ``Response.error_estimate``,
        above ``singular_tol``, or non-finite amplitudes), naming the speeds, instead of
        returning meaningless numbers; ``check=False`` returns the raw values.
      singular_tol: the largest acceptable estimated relative error (default 1e-6).
      solver: ``"auto"`` (default), ``"block"`` or ``"dense"``; see ``choose_solver``. The
        block-tridiagonal solver costs O(n_dof) per solve instead of O(n_dof^3); every one of
        its solves is checked (backward error at most ``BLOCK_BACKWARD_TOL``) and any that fail
        are redone with the dense LU: on the host for concrete inputs, in the compiled code
        (``lax.cond`` per batch) when called inside ``jit``/``grad``. Both solvers give the
        same amplitudes to rounding and the same gradients.

    Returns:
      ``Response``. Example: the isotropic Jeffcott rotor of ``jaxrotor.examples.jeffcott``
      (physics notes 5.1) at r = w/w_n = 2 has ``|Z| = e r^2 / sqrt((1 - r^2)^2 + (2 zeta r)^2)``
      = 133.286 um, lagging the unbalance by 178.472 deg::

        >>> import numpy as np, jaxrotor as jr
        >>> from jaxrotor.examples import jeffcott
        >>> m = jeffcott.build()
        >>> resp = jr.unbalance_response(m.system, m.unbalances, [2 * jeffcott.natural_frequency()])
        >>> z = resp.dof_amplitudes("rotor", 0, "u")[0, 0]
        >>> round(float(abs(z)) * 1e6, 3), round(float(-np.angle(z, deg=True)), 3)
        (133.286, 178.472)
    """
    if not coupled:
        system = uncoupled(system)
    unbalances = _check_unbalances(system, unbalances)
    traced = is_traced(speeds)
    if not traced:
        speeds = np.atleast_1d(speed_values(speeds, "unbalance_response"))
        if speeds.ndim != 1 or speeds.size == 0:
            raise ValueError("speeds: give a non-empty 1-D array of driving speeds (rad/s).")
        check_speed_range(system, speeds)
    speeds = jnp.asarray(speeds, dtype=jnp.float64)
    n_h = len(system.shafts)
    solver = choose_solver(system, solver)
    layout = blocktri.block_layout(system) if solver == "block" else None
    if batch_size is None:
        batch_size = default_batch_size(system.n_dof, n_h, layout=layout)
    n = speeds.shape[0]
    if traced:  # the shape is fixed by the caller's trace: no padding needed
        grid, batch_size = speeds, equal_batches(n, int(batch_size))
    else:  # pad to a bucket size, so that nearby grid lengths share one compiled sweep
        n_pad = grid_bucket(n)
        grid = jnp.concatenate([speeds, jnp.broadcast_to(speeds[-1], (n_pad - n,))])
        batch_size = bucket_batch(n_pad, int(batch_size))
    concrete = not traced and not any_traced((system, unbalances))
    out = _sweep_jit(
        system,
        unbalances,
        grid,
        batch_size=batch_size,
        solver=solver,
        fallback=solver == "block" and not concrete,
    )
    out = tuple(x[:n] for x in out)
    label = solver
    if solver == "block" and concrete:
        out, label = _redo_dense(system, unbalances, np.asarray(speeds), out, batch_size)
        out = tuple(jnp.asarray(x) for x in out)
    resp = Response.from_sweep(system, speeds, out, label)
    if check and concrete:
        _raise_if_singular(resp, singular_tol)
    return resp


def _raise_if_singular(resp: Response, tol: float) -> None:
    z = np.asarray(resp.amplitudes)
    err = np.asarray(resp.error_estimate)
    finite = np.all(np.isfinite(z), axis=2)
    bad = (~finite) | ~(err <= tol)
    if not np.any(bad):
        return
    si, hi = np.nonzero(bad)
    sp = np.asarray(resp.speeds)
    names = [s.name for s in resp.system.shafts]
    piv = np.asarray(resp.pivot_ratio)
    lines = [
        f"  speed {sp[i]:.9g} rad/s ({sp[i] * 30 / np.pi:.9g} rpm), harmonic of shaft "
        f"{names[h]!r} (frequency {abs(float(resp.ratios[h])) * sp[i]:.9g} rad/s): "
        f"estimated relative error {err[i, h]:.2e}, pivot ratio {piv[i, h]:.2e}"
        + ("" if finite[i, h] else ", non-finite amplitudes")
        for i, h in list(zip(si, hi, strict=True))[:8]
    ]
    more = f"\n  ... and {len(si) - 8} more" if len(si) > 8 else ""
    raise SingularResponseError(
        "unbalance_response: the dynamic stiffness is singular or nearly singular (an undamped "
        f"resonance on the speed grid, or a free body with no support) at {len(si)} "
        "(speed, harmonic) pair(s):\n"
        + "\n".join(lines)
        + more
        + f"\nThe amplitudes there are not accurate to the requested {tol:.1e} (singular_tol). "
        "Add damping (bearings or mesh), support every shaft, or move the grid off the "
        "resonance; pass check=False to get the raw numbers."
    )
