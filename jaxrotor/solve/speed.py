"""The solves of one driving speed, of a batch of speeds, and of a whole grid.

For each driving speed ``Omega`` and each harmonic k (shaft k, frequency ``w_k = |r_k| Omega``)::

    D(Omega, w_k) Z_k = w_k^2 F_k,      D = K - w^2 M + i w (C + G)   (solve.stiffness)

with ``F_k`` the force per unit ``w^2`` (``jaxrotor.analysis.harmonic.force_vectors``). The
matrices are those at ``Omega``; the frequency-dependent elements
(``ElementKind.frequency_dependent``) are evaluated per harmonic at its ``w_k``
(``assembly.frequency_matrices``, in the solver's storage) and added before ``D`` and its bound
are formed. One factorisation
per (speed, harmonic), by the solver chosen (``choose_solver``), with the error estimate and
status of ``jaxrotor.solve.solvers`` and the bearing-table check (``status.OUT_OF_TABLE``).
A grid is ONE ``lax.map`` over batches (each batch vmapped; ``grid.map_batches``). Block solves
that fail their backward-error check are redone with the dense LU: in the compiled code per
batch (``fallback=True``; ``lax.cond``, the dense branch under ``jax.checkpoint`` so that a
reverse pass stores no dense factors), or on the host (``redo_dense``). ``grid_sweep`` is the
driver of the response entry points: it pads the grid to a compiled size, runs their compiled
sweep, slices the padding off and redoes failed block solves on the host.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax
from jax.typing import ArrayLike

from .. import dofs
from .._validate import any_traced, is_traced
from . import blocktri
from . import status as st
from .grid import bucket_batch, equal_batches, grid_bucket, map_batches, pad_rows
from .solvers import Auto, BlockTridiagonal, Dense, linear_solve
from .stiffness import dynamic_stiffness, stiffness_bound

if TYPE_CHECKING:
    from ..assembly import Matrices
    from ..model.system import System

#: Solver names of the public entry points: see ``choose_solver``.
SOLVERS = ("auto", "block", "dense")


def choose_solver(system: System, solver: str = "auto") -> str:
    """``"block"`` or ``"dense"``: the solver the response entry points use for ``system``.

    * ``"dense"``: one LU with partial pivoting of the full ``n x n`` dynamic stiffness per
      (speed, harmonic), O(n^3) (``solve.Dense``).
    * ``"block"``: the block-tridiagonal LU of ``jaxrotor.solve.blocktri`` on the node ordering
      that makes the matrices block-tridiagonal (gear meshes and inter-shaft bearings included),
      O(n b^2) with blocks of ``b`` DOFs; refined once and checked (``BLOCK_BACKWARD_TOL``);
      any solve that fails the check is redone with the dense LU (``solve.BlockTridiagonal``).
    * ``"auto"`` (default): ``solve.Auto``: ``"block"`` when its estimated cost is at most a
      third of the dense one, else ``"dense"``.
    """
    if solver not in SOLVERS:
        raise ValueError(f"solver: must be one of {SOLVERS}, got {solver!r}.")
    if solver != "auto":
        return solver
    return "block" if isinstance(Auto().select(system), BlockTridiagonal) else "dense"


def solver_object(system: System, name: str) -> Dense | BlockTridiagonal:
    """The solver object of a solver name (``choose_solver``)."""
    name = choose_solver(system, name)
    return BlockTridiagonal(blocktri.block_layout(system)) if name == "block" else Dense()


class Harmonics(NamedTuple):
    """Right-hand sides of general harmonics (excitations other than unbalance: gear runout,
    transmission error, ``jaxrotor.analysis.gear_excitation``).

    Harmonic k has the frequency ``w_k = ratios[k] Omega`` (rad/s; ``ratios`` >= 0, per unit
    driving speed ``Omega``) and the complex force amplitude (``f(t) = Re(F e^{i w t})``)::

        F_k = static[k] + w_k rate[k] + w_k^2 inertial[k]

    so an unbalance is an ``inertial`` term (force per unit ``w^2``, the plain ``forces`` array
    of ``solve_at_speed``), a prescribed mesh deflection through a spring and a damper is
    ``static + w rate``. Each array is (n_h, n_dof) complex (``ratios`` (n_h,)); a pytree, so it
    passes through ``jit`` like the force array.
    """

    ratios: Any
    static: Any
    rate: Any
    inertial: Any


class SpeedSolution(NamedTuple):
    """Amplitudes and diagnostics of the solves: leading axes (speeds, harmonics).

    ``amplitudes`` complex (..., n_h, n_dof); ``residual`` (backward error), ``pivot_ratio``,
    ``error_estimate`` and ``status`` (int32 codes, ``jaxrotor.solve.status``) (..., n_h).
    """

    amplitudes: Any
    residual: Any
    pivot_ratio: Any
    error_estimate: Any
    status: Any


def working_bytes_per_speed(
    n_dof: int, n_harmonics: int, layout: blocktri.BlockLayout | None = None
) -> int:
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
    n_dof: int,
    n_harmonics: int,
    budget_bytes: float = 64e6,
    layout: blocktri.BlockLayout | None = None,
) -> int:
    """Speeds per vmapped batch so that the working matrices of a batch stay within a budget
    (``working_bytes_per_speed``; at most 256 speeds)."""
    per_speed = working_bytes_per_speed(n_dof, n_harmonics, layout)
    return int(max(1, min(256, budget_bytes // per_speed)))


def solver_batch_size(system: System, solver: str, n_harmonics: int) -> int:
    """``default_batch_size`` of ``system`` for a chosen solver (``"block"``: its block layout's
    working set; ``"dense"``) and ``n_harmonics`` harmonics."""
    layout = blocktri.block_layout(system) if solver == "block" else None
    return default_batch_size(system.n_dof, n_harmonics, layout=layout)


def lateral_mask(system: System | int, layout: blocktri.BlockLayout | None = None) -> np.ndarray:
    """Boolean mask of the u, v DOFs (what the error estimate measures) in a solver's storage:
    of ``system`` (nodes and element-owned DOFs), or of ``n_dof`` node DOFs (an int)."""
    if isinstance(system, int | np.integer):
        glob = dofs.mask("translational", int(system))
    else:
        glob = system.dof_mask("translational")
    if layout is None:
        return glob
    out = np.zeros(layout.size, dtype=bool)
    out[layout.position] = glob
    return out.reshape(layout.n_blocks, layout.block)


def solve_at_speed(
    system: System,
    forces: jax.Array,
    speed: ArrayLike,
    solver: Dense | BlockTridiagonal,
    const: Matrices | None = None,
    tol: float | jax.Array = 1e-6,
) -> SpeedSolution:
    """Amplitudes ``Z`` (n_h, n_dof) and diagnostics (n_h,) of every harmonic at one speed.

    ``forces`` (n_h, n_dof): force amplitudes per unit ``w^2``, harmonic k at shaft k's
    frequency ``|r_k| Omega``; or a ``Harmonics`` (any frequencies, forces ``F0 + w F1 + w^2
    F2``; a harmonic at ``w = 0`` with a static force ``F0 != 0`` is flagged
    ``status.NEAR_SINGULAR``: at rest the dynamic stiffness is ``K``, singular for the free
    twist of a geared train, and the at-rest substitute ``M`` would not solve it).
    ``solver``: ``Dense()`` or ``BlockTridiagonal(layout)``; ``const``:
    ``assembly.constant_matrices`` of its storage, if computed already (a sweep does it once,
    outside its loop). ``tol``: the largest acceptable estimated relative error
    (``status.NEAR_SINGULAR`` above). Frequency-dependent elements are evaluated at each
    harmonic's ``w_k``; non-finite matrices of theirs (outside a table of theirs) set
    ``status.OUT_OF_TABLE``.
    """
    from ..assembly import (
        add_parts,
        bearing_matrices,
        combine,
        constant_matrices,
        frequency_matrices,
        harmonic_kinds,
    )

    layout = getattr(solver, "layout", None)
    speed = jnp.asarray(speed, dtype=jnp.float64)
    if const is None:
        const = constant_matrices(system, layout)
    bearings = bearing_matrices(system, speed, layout)
    mats = combine(const, bearings, speed)
    # out-of-table bearing coefficients are NaN in traced code (jaxrotor.elements.bearing)
    finite = jnp.all(jnp.isfinite(bearings[0])) & jnp.all(jnp.isfinite(bearings[1]))
    table = st.flag(~finite, st.OUT_OF_TABLE)
    general = isinstance(forces, Harmonics)
    if general:
        w = jnp.asarray(forces.ratios, dtype=jnp.float64) * speed
        terms = (forces.static, forces.rate, forces.inertial)
    else:
        w = jnp.abs(system.speed_ratios()) * speed
        terms = (forces,)
    if layout is None:
        pad, to_storage, from_storage = None, (lambda f: f), (lambda x: x)
    else:
        pad = jnp.asarray(layout.padding_identity())
        to_storage, from_storage = layout.to_blocks, layout.from_blocks
    lateral = lateral_mask(system, layout)
    # static: without them (frequency-dependent kinds, tilting pads), nothing is traced
    by_frequency = bool(harmonic_kinds(system))

    def one(wk, *fk):
        mats_k, code = mats, None
        if by_frequency:  # the frequency-dependent elements at this harmonic's w_k
            parts = frequency_matrices(system, speed, wk, layout)
            mats_k = add_parts(mats, parts)
            finite_k = jnp.all(jnp.stack([jnp.all(jnp.isfinite(x)) for x in parts.values()]))
            code = st.flag(~finite_k, st.OUT_OF_TABLE)
        d = dynamic_stiffness(mats_k, wk, pad=pad, at_rest=True)
        bound = stiffness_bound(mats_k, wk, at_rest=True)
        if pad is not None:
            bound = jnp.where(wk == 0, bound + pad, bound)
        if general:
            rhs = fk[0] + wk * fk[1] + wk**2 * fk[2]
            static = st.flag((wk == 0) & jnp.any(fk[0] != 0), st.NEAR_SINGULAR)
            code = static if code is None else code | static
        else:
            rhs = wk**2 * fk[0]
        sol = linear_solve(solver, d, to_storage(rhs)[..., None], bound, lateral, tol)
        z = from_storage(sol.value[..., 0])
        out = z, sol.backward_error[0], sol.pivot_ratio[0], sol.error_estimate[0], sol.status[0]
        return out if code is None else (*out[:4], out[4] | code)

    if w.shape[0] == 1:  # one harmonic: no vmap (less to trace and lower)
        out = tuple(x[None] for x in one(w[0], *(f[0] for f in terms)))
    else:
        out = jax.vmap(one)(w, *terms)
    return SpeedSolution(*out[:4], out[4] | table)


def solve_batch(
    system: System,
    forces: jax.Array,
    speeds: jax.Array,
    solver: str,
    *,
    fallback: bool = False,
    tol: float | jax.Array = 1e-6,
    const: tuple[Matrices | None, Matrices | None] | None = None,
) -> SpeedSolution:
    """``solve_at_speed`` vmapped over a batch of ``speeds`` (leading axis).

    ``solver``: ``"dense"`` or ``"block"``. ``fallback`` (block only): if any solve of the batch
    fails its backward-error check, the batch is solved again with the dense LU (``lax.cond``;
    its status gets ``status.REFINED_DENSE``; under an outer ``vmap`` both branches run).
    ``const``: ``(block, dense)`` constant matrices (either may be ``None``).
    """
    c_block, c_dense = (None, None) if const is None else const
    dense_solver = Dense()

    def dense(sb, c):
        return jax.vmap(lambda s: solve_at_speed(system, forces, s, dense_solver, c, tol))(sb)

    if solver == "dense":
        return dense(speeds, c_dense)
    block_solver = BlockTridiagonal(blocktri.block_layout(system))
    out = jax.vmap(lambda s: solve_at_speed(system, forces, s, block_solver, c_block, tol))(speeds)
    if not fallback:
        return out

    def redo(sb, c):
        z = dense(sb, c)
        return z._replace(status=z.status | st.REFINED_DENSE)

    bad = jnp.any((out.status & st.BLOCK_UNCHECKED) != 0)
    return lax.cond(bad, jax.checkpoint(redo), lambda sb, c: out, speeds, c_dense)


def sweep(
    system: System,
    forces: jax.Array,
    speeds: jax.Array,
    batch_size: int,
    solver: str = "dense",
    fallback: bool = False,
    tol: float | jax.Array = 1e-6,
) -> SpeedSolution:
    """``solve_batch`` over a grid in batches of ``batch_size`` (``grid.map_batches``): one
    ``lax.map``; the speed-independent matrices are assembled once, outside it."""
    from ..assembly import constant_matrices

    layout = blocktri.block_layout(system) if solver == "block" else None
    c_block = constant_matrices(system, layout) if layout is not None else None
    c_dense = constant_matrices(system) if solver == "dense" or fallback else None
    return map_batches(
        lambda sb: solve_batch(
            system, forces, sb, solver, fallback=fallback, tol=tol, const=(c_block, c_dense)
        ),
        speeds,
        batch_size,
    )


sweep_jit = jax.jit(sweep, static_argnames=("batch_size", "solver", "fallback"))


def redo_dense(
    system: System,
    forces: jax.Array | Callable[[], jax.Array],
    speeds: np.ndarray,
    out: SpeedSolution,
    batch_size: int,
    tol: float | jax.Array = 1e-6,
    backward_tol: float | None = None,
) -> tuple[SpeedSolution, str]:
    """Host side: re-solve with the dense LU the speeds where a block solve failed its check.

    ``forces``: the force vectors, or a function that makes them (called only when a speed
    must be redone). ``out``: the block sweep's ``SpeedSolution``. Returns the solution
    (unchanged if nothing failed, else numpy arrays with the failed speeds replaced, their
    status with ``status.REFINED_DENSE``) and the ``Response.solver`` label (``"block"`` or
    ``"block+dense:N"``). The redone speeds are padded to a power of two so that only a few
    sizes are ever compiled.
    """
    failed = (np.asarray(out.status) & st.BLOCK_UNCHECKED) != 0
    if backward_tol is not None:  # the host's own check (read at call time)
        failed = failed | ~(np.asarray(out.residual) <= backward_tol)
    bad = np.flatnonzero(np.any(failed, axis=1))
    if bad.size == 0:
        return out, "block"
    if callable(forces):
        forces = forces()
    m = 1 << int(np.ceil(np.log2(bad.size)))
    sp = np.concatenate([speeds[bad], np.repeat(speeds[bad[-1:]], m - bad.size)])
    batch = 1 << int(np.log2(min(batch_size, m)))  # a power of two, so it divides m
    redo = sweep_jit(system, forces, jnp.asarray(sp), batch_size=batch, solver="dense", tol=tol)
    redo = redo._replace(status=np.asarray(redo.status) | st.REFINED_DENSE)
    fixed = []
    for x, y in zip(out, redo, strict=True):
        x = np.array(x)
        x[bad] = np.asarray(y)[: bad.size]
        fixed.append(x)
    return SpeedSolution(*fixed), f"block+dense:{bad.size}"


class GridSweep(NamedTuple):
    """What ``grid_sweep`` returns: the ``solution`` on the grid's speeds (JAX arrays), the
    ``Response.solver`` label (``"dense"``, ``"block"`` or ``"block+dense:N"``), the ``speeds``
    (a JAX array), ``aux`` (the compiled sweep's second output) and whether every input was
    ``concrete`` (no tracer: the host may raise)."""

    solution: SpeedSolution
    label: str
    speeds: Any
    aux: Any
    concrete: bool


def grid_sweep(
    system: System,
    speeds: np.ndarray | jax.Array,
    run: Callable[..., tuple[SpeedSolution, Any]],
    forces: Callable[[Any], jax.Array],
    *,
    inputs: Any,
    solver: str,
    n_harmonics: int,
    batch_size: int | None,
    singular_tol: float,
    backward_tol: float,
) -> GridSweep:
    """A response entry point's sweep of a checked grid (``grid.check_grid``), end to end.

    A concrete grid is padded with its last speed to ``grid_bucket`` speeds, in batches of the
    largest size at most ``batch_size`` that divides them (nearby grid lengths share one
    compiled sweep); a traced one keeps its length, in the fewest equal batches. ``run(padded,
    batch_size=, solver=, fallback=)`` is the compiled sweep: it returns the ``SpeedSolution``
    of the padded grid and anything else (``aux``); ``fallback`` (the dense redo in the compiled
    code) is set for block solves of traced inputs. With concrete ``system``, ``inputs`` (the
    excitations, a pytree) and speeds the padding is sliced off on the host (slicing a JAX
    array would compile a small program per shape) and block solves that fail their check
    (``backward_tol``, read by the caller at call time) are redone densely (``redo_dense``,
    with ``forces(aux)``, called only then).

    Args:
      solver: ``"block"`` or ``"dense"`` (``choose_solver``'s choice).
      n_harmonics: harmonics per speed (the default batch's working set,
        ``solver_batch_size``); ``batch_size``: ``None`` for that default.
      singular_tol: the status's limit on the estimated relative error (``redo_dense``).
    """
    traced = is_traced(speeds)
    if batch_size is None:
        batch_size = solver_batch_size(system, solver, n_harmonics)
    n = speeds.shape[0]
    if traced:  # the shape is fixed by the caller's trace: no padding needed
        padded, batch_size = speeds, equal_batches(n, int(batch_size))
    else:  # pad to a bucket size, so that nearby grid lengths share one compiled sweep
        n_pad = grid_bucket(n)
        padded = pad_rows(speeds, n_pad)
        batch_size = bucket_batch(n_pad, int(batch_size))
    concrete = not traced and not any_traced((system, inputs))
    out, aux = run(
        jnp.asarray(padded, jnp.float64),
        batch_size=batch_size,
        solver=solver,
        fallback=solver == "block" and not concrete,
    )
    label = solver
    if not concrete:
        out = SpeedSolution(*(x[:n] for x in out))
    else:
        # On the host, so that a fresh process compiles nothing after the sweep: slicing a JAX
        # array, and jnp.asarray of a numpy one, each compile a small program per shape.
        out = SpeedSolution(*(np.asarray(x)[:n] for x in out))
        if solver == "block":
            out, label = redo_dense(
                system, lambda: forces(aux), speeds, out, batch_size, singular_tol, backward_tol
            )
        out = SpeedSolution(*(jax.device_put(x) for x in out))
    speeds = speeds if traced else jax.device_put(speeds)
    return GridSweep(out, label, speeds, aux, concrete)
