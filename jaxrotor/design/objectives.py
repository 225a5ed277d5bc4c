r"""Differentiable peak-response objectives: "the largest orbit at a probe over a speed range".

For a probe (a node's lateral DOFs ``u, v``) and driving speeds ``Omega_j`` the orbit radius is
the exact torus maximum over the harmonics of every shaft
(``jaxrotor.analysis.orbits.max_radius_multi``,
physics notes 3.1)::

    r(p, Omega) = max_phi sum_k |Z_k(p, Omega)^T u(phi)|,   D(p, Omega, w_k) Z_k = F_k(p, w_k)

with ``Z_k`` the coefficient matrices of harmonic k (``jaxrotor.analysis.harmonic``). The
objectives are
functions of the whole model pytree ``p = (system, unbalances)`` — mesh stiffness and damping,
bearing coefficients (constants or speed tables), disk masses and inertias, shaft lengths and
diameters, material constants, gear geometry, unbalance magnitudes and angles — and
``jax.grad`` gives every derivative in one reverse pass:

* ``method="grid"``: ``P = max_j r(p, Omega_j)``. By the envelope (Danskin) theorem
  ``dP/dp = dr/dp (p, Omega_j*)`` at the argmax grid speed, exact wherever the argmax is unique;
  so the peak is found without gradients and ``r`` is differentiated at ``Omega_j*`` only. Note
  that this includes the effect of a critical speed *moving* relative to the fixed grid point:
  it is the derivative of the *sampled* peak.
* ``method="refine"``: the continuous peak ``max r`` over ``[Omega_0, Omega_N]``. The best
  ``n_candidates`` local maxima of the grid are bracketed by their grid neighbours and each
  bracket is zoomed (a grid of ``n_z`` points across it, keep the neighbours of the best point,
  repeat: the bracket shrinks by ``2/(n_z - 1) <= 1/2`` per step) to ``1e-9 Omega``; then
  ``P = r(p, stop_gradient(Omega*))`` and ``dP/dp = dr/dp`` at the true peak speed (envelope
  theorem: ``dr/dOmega = 0`` there, or ``Omega*`` is an end of the range). This is the peak
  *height* sensitivity, independent of where the grid points fall: use it for sensitivities.
  (The peak is flat, so ``Omega*`` itself is found only to ``~sqrt(eps)`` of the peak width;
  that leaves ``P`` exact to rounding and its gradient to ``~1e-7`` relative.)
* ``method="pnorm"``: the smooth maximum ``P_tau = (sum_j r_j^p)^{1/p}``, ``p = 1/tau``
  (log-sum-exp of ``ln r`` at temperature ``tau``). It is scale-free and bounded by
  ``max r <= P_tau <= N^tau max r``, i.e. a relative error in ``[0, N^tau - 1]``
  (``~ tau ln N``; N = grid size; ``smooth_max_bound``). In practice only the points near the
  peak count: for a resonance sampled by ``n_eff`` points within its half-power band the error
  is ``~ tau ln n_eff``. Smooth in p (no argmax switching), so gradient-based design converges
  more reliably; its gradient is the softmax-weighted mean of the gradients of all ``r_j`` (a
  reverse pass through the whole sweep).
* ``method="lse"``: ``P_T = T log sum_j exp(r_j / T)`` with an absolute temperature ``T`` (m):
  ``max r <= P_T <= max r + T ln N``.

The solves are those of ``jaxrotor.solve`` (as ``unbalance_response``: the block-tridiagonal
solver where it pays, with its backward-error check and a dense redo in the compiled code, and
the error estimate and status of every solve). Gradients are implicit (``jaxrotor.solve``):
the tangent and adjoint solves (``D^T lambda = dL/dZ``) reuse the factors, so a reverse pass
costs one extra solve per speed instead of differentiating through the factorisation. With
``throw=True`` (default) a concrete result whose solves failed (``jaxrotor.solve.status``)
raises ``SingularResponseError``; ``throw=False`` returns the status with the result. All entry
points are jit-compiled; the probes, the grid size and the method family are static, the speeds
and every parameter are traced, so new values of the same shapes reuse the compiled code.
:func:`peak_radius_grad` compiles one function for ``grid`` and ``refine`` and one for
``pnorm`` and ``lse`` (the method within a family is a run-time argument).

Reference: Danskin (1967), *The theory of max-min*; physics notes sections 2-3.
"""

from __future__ import annotations

import math
from functools import partial
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from .. import solve
from .._validate import is_traced
from ..analysis import orbits
from ..analysis.harmonic import SingularResponseError, check_unbalances, force_vectors
from ..model.system import System
from ..solve import status as st
from ..solve.grid import ProbeKey
from ..solve.grid import probe_keys as probe_keys

METHODS = ("grid", "refine", "pnorm", "lse")


# ----------------------------------------------------------------------------- validation
def check_speeds(system: System, speeds) -> jax.Array:
    """A strictly increasing, non-empty speed grid (rad/s) as a float64 array; traced grids are
    taken as they are (``jaxrotor.solve.check_grid``)."""
    return jnp.asarray(solve.check_grid(system, speeds, "objectives", increasing=True))


def _check_method(method: str, temperature) -> None:
    if method not in METHODS:
        raise ValueError(f"method: must be one of {METHODS}, got {method!r}.")
    if method in ("pnorm", "lse") and not is_traced(temperature):
        if not (np.ndim(temperature) == 0 and float(temperature) > 0):
            raise ValueError(
                f"temperature: the smooth maximum needs a temperature > 0 (relative for 'pnorm', "
                f"e.g. 0.01; metres for 'lse'), got {temperature!r}."
            )


def batch_size_for(
    system: System, n_speeds: int, batch_size: int | None, solver: str = "auto"
) -> int:
    """Speeds per vmapped batch: ``batch_size`` checked, or the default of the solver's storage
    (``jaxrotor.solve.default_batch_size``), at most ``n_speeds``."""
    if batch_size is None:
        solver = solve.choose_solver(system, solver)
        layout = solve.blocktri.block_layout(system) if solver == "block" else None
        batch_size = solve.default_batch_size(system.n_dof, len(system.shafts), layout=layout)
    if not (isinstance(batch_size, int) and batch_size >= 1):
        raise ValueError(f"batch_size: must be an int >= 1, got {batch_size!r}.")
    return int(min(batch_size, n_speeds))


def _concrete(x) -> bool:
    return not any(is_traced(v) for v in jax.tree_util.tree_leaves(x))


# ----------------------------------------------------------------------------- the pure core
def amplitudes_at(system: System, forces, speed, solver: str = "auto") -> jax.Array:
    """Complex amplitudes ``Z_k`` (n_h, n_dof) at one driving speed; pure and traceable.

    Solves ``(K - w_k^2 M + i w_k (C + G)) Z_k = w_k^2 F_k`` for each harmonic (shaft) k with
    ``w_k = |r_k| Omega`` (``jaxrotor.solve.solve_at_speed``); ``forces`` from
    ``harmonic.force_vectors``. No dense redo of a failed block solve here (one speed, no batch):
    use ``solve.solve_batch`` for that, or ``solver="dense"``.
    """
    obj = solve.solver_object(system, solver)
    return solve.solve_at_speed(system, forces, speed, obj).amplitudes


def probe_dofs(system: System, probes: tuple[ProbeKey, ...]) -> np.ndarray:
    """(n_p, 2) global indices of ``u, v`` of each probe (static)."""
    return np.array([[system.dof(s, n, "u"), system.dof(s, n, "v")] for s, n in probes])


_probe_dofs = probe_dofs


def probe_solutions(
    system: System, forces, speeds, batch_size: int, solver: str, tol=1e-6, select=None
):
    """``select(SpeedSolution of a batch)`` over ``speeds`` in batches, with the status of each
    speed: ``(selected (n_speeds, ...), status (n_speeds,))``; pure and traceable.

    The solves of ``jaxrotor.solve.solve_batch``; ``select`` keeps what the caller needs of each
    batch (default: the amplitudes), so the full amplitudes of a long grid are never stored. A
    block solve that fails its backward-error check sets ``status.BLOCK_UNCHECKED``; the public
    entry points then solve again with the dense LU on the host (``_with_dense_retry``), which
    keeps the compiled program free of a second (dense) copy of the solve and its gradient.
    """
    select = (lambda sol: sol.amplitudes) if select is None else select

    def batch(sb):
        sol = solve.solve_batch(system, forces, sb, solver, tol=tol)
        return select(sol), st.reduce(sol.status, axis=1)

    return solve.map_batches(batch, speeds, batch_size)


def _radii_from_amplitudes(z, dofs: np.ndarray) -> jax.Array:
    """Exact max orbit radius from amplitudes (..., n_h, n_dof) -> (..., n_p)."""
    zp = z[..., dofs]  # (..., n_h, n_p, 2)
    zp = jnp.moveaxis(zp, -3, -2)  # (..., n_p, n_h, 2)
    coeffs = jnp.stack([zp.real, -zp.imag], axis=-1)  # (..., n_p, n_h, 2, 2)
    return orbits.max_radius_multi(coeffs)


def radii_and_status(
    system: System,
    unbalances,
    speeds,
    probes: tuple[ProbeKey, ...],
    batch_size: int,
    solver: str = "dense",
    tol=1e-6,
):
    """Exact max orbit radius (n_p, n_speeds) and status (n_speeds,); pure and traceable."""
    forces = force_vectors(system, unbalances)
    dofs = probe_dofs(system, probes)
    radii, code = probe_solutions(
        system,
        forces,
        speeds,
        batch_size,
        solver,
        tol,
        select=lambda sol: _radii_from_amplitudes(sol.amplitudes, dofs),
    )
    return radii.T, code


def probe_radii_unjitted(
    system: System,
    unbalances,
    speeds,
    probes: tuple[ProbeKey, ...],
    batch_size: int,
    solver: str = "auto",
) -> jax.Array:
    """Exact max orbit radius (n_p, n_speeds) at each probe and speed; pure and traceable."""
    solver = solve.choose_solver(system, solver)
    return radii_and_status(system, unbalances, speeds, probes, batch_size, solver)[0]


batched_map = solve.grid.batched_map


def smooth_max(x, temperature, *, kind: str = "pnorm", axis: int = -1) -> jax.Array:
    r"""Smooth maximum of ``x`` along ``axis`` with a bounded error above the true maximum.

    * ``kind="pnorm"`` (``x >= 0``): ``(sum x^p)^(1/p)``, ``p = 1/temperature``;
      ``max x <= value <= N^temperature max x`` (relative error ``<= N^tau - 1 ~ tau ln N``).
    * ``kind="lse"``: ``T log sum exp(x/T)``, ``T = temperature`` in the units of x;
      ``max x <= value <= max x + T ln N``.

    Both are computed stably around ``m = stop_gradient(max x)`` (an exact identity, so the
    gradient is the softmax-weighted mean of the gradients of x); an all-zero input gives 0 with
    a zero gradient.
    """
    x = jnp.asarray(x)
    m = lax.stop_gradient(jnp.max(x, axis=axis, keepdims=True))
    if kind == "lse":
        t = temperature
        return (m + t * jnp.log(jnp.sum(jnp.exp((x - m) / t), axis=axis, keepdims=True))).squeeze(
            axis
        )
    if kind != "pnorm":
        raise ValueError(f"smooth_max: kind must be 'pnorm' or 'lse', got {kind!r}.")
    p = 1.0 / temperature
    safe_m = jnp.where(m > 0, m, 1.0)
    ratio = x / safe_m
    pos = ratio > 0
    powered = jnp.where(pos, jnp.exp(p * jnp.log(jnp.where(pos, ratio, 1.0))), 0.0)
    total = jnp.sum(powered, axis=axis, keepdims=True)
    out = jnp.where(m > 0, m * jnp.exp(jnp.log(jnp.where(m > 0, total, 1.0)) / p), 0.0)
    return out.squeeze(axis)


def smooth_max_bound(n: int, temperature: float, *, kind: str = "pnorm") -> float:
    """Largest possible overshoot of :func:`smooth_max` over ``n`` points: relative
    (``n^tau - 1``) for ``"pnorm"``, absolute (``T ln n``) for ``"lse"``."""
    if kind == "pnorm":
        return float(n**temperature - 1.0)
    return float(temperature * math.log(n))


def _zoom_size(n_s: int, n_p: int, n_c: int) -> tuple[int, int]:
    """Points per candidate bracket in a zoom step, and the (padded) batch of speeds per step."""
    n_z = max(5, n_s // (n_p * n_c))
    return n_z, max(n_s, n_p * n_c * n_z)


def _search_peaks(
    system,
    unbalances,
    speeds,
    probes,
    batch_size: int,
    n_candidates: int,
    n_zoom,
    rtol: float = 1e-9,
    solver: str = "dense",
    tol=1e-6,
):
    """Peak speed (n_p,) of each probe's r(Omega) over [Omega_0, Omega_N], and the status (or
    over every speed evaluated); no gradient.

    Step 0 evaluates the grid and takes the ``n_candidates`` largest local maxima (range ends
    included) with brackets ``[Omega_{j-1}, Omega_{j+1}]``. Each of up to ``n_zoom`` further steps
    evaluates ``n_z`` equally spaced points across every bracket and keeps the neighbours of the
    best point (the bracket shrinks by ``2/(n_z - 1) <= 1/2``), until every bracket is narrower
    than ``rtol Omega``. A zoom step evaluates the same number of speeds as the grid (padded), so
    one loop body does both and the sweep is compiled once. ``n_zoom = 0`` returns the grid
    argmax. Assumes r is unimodal inside the bracket of the best grid maximum (a peak resolved
    by the grid); a second, higher peak hidden between two grid points is not found.
    """
    system, unbalances = lax.stop_gradient((system, unbalances))
    n_s, n_p = speeds.shape[0], len(probes)
    n_c = min(n_candidates, n_s)
    n_z, n_b = _zoom_size(n_s, n_p, n_c)
    grid = jnp.concatenate([speeds, jnp.full((n_b - n_s,), speeds[-1])])
    frac = jnp.linspace(0.0, 1.0, n_z)
    rows = jnp.arange(n_p)[:, None, None]
    slots = jnp.arange(n_p * n_c * n_z).reshape(n_p, n_c, n_z)

    def from_grid(r):
        r = r[:, :n_s]
        left = jnp.concatenate([jnp.full((n_p, 1), -jnp.inf), r[:, :-1]], axis=1)
        right = jnp.concatenate([r[:, 1:], jnp.full((n_p, 1), -jnp.inf)], axis=1)
        score = jnp.where((r >= left) & (r >= right), r, -jnp.inf)
        _, j = lax.top_k(score, n_c)
        return (
            speeds[jnp.maximum(j - 1, 0)],
            speeds[jnp.minimum(j + 1, n_s - 1)],
            speeds[j],
            jnp.take_along_axis(r, j, axis=1),
        )

    def zoom_points(lo, hi):
        return lo[..., None] + (hi - lo)[..., None] * frac  # (n_p, n_c, n_z)

    def from_zoom(r, lo, hi, best_s, best_r):
        x = zoom_points(lo, hi)
        rz = jnp.where(jnp.isfinite(r[rows, slots]), r[rows, slots], -jnp.inf)
        z = jnp.argmax(rz, axis=-1)[..., None]
        xs, rs = jnp.take_along_axis(x, z, -1)[..., 0], jnp.take_along_axis(rz, z, -1)[..., 0]
        lo2 = jnp.take_along_axis(x, jnp.maximum(z - 1, 0), -1)[..., 0]
        hi2 = jnp.take_along_axis(x, jnp.minimum(z + 1, n_z - 1), -1)[..., 0]
        take = rs > best_r
        return lo2, hi2, jnp.where(take, xs, best_s), jnp.where(take, rs, best_r)

    def cond(state):
        k, lo, hi = state[0], state[1], state[2]
        wide = jnp.any(hi - lo > rtol * jnp.maximum(jnp.abs(hi), 1.0))
        return (k == 0) | ((k <= n_zoom) & wide)

    def body(state):
        k, lo, hi, best_s, best_r, code = state
        pts = jnp.concatenate(
            [zoom_points(lo, hi).reshape(-1), jnp.full((n_b - n_p * n_c * n_z,), speeds[-1])]
        )
        r, c = radii_and_status(
            system, unbalances, jnp.where(k == 0, grid, pts), probes, batch_size, solver, tol
        )
        init, step = from_grid(r), from_zoom(r, lo, hi, best_s, best_r)
        new = (jnp.where(k == 0, a, b) for a, b in zip(init, step, strict=True))
        return (k + 1, *new, code | st.reduce(c))

    zeros = jnp.zeros((n_p, n_c))
    init = (0, zeros, zeros, zeros, zeros, jnp.int32(0))
    _, _, _, best_s, best_r, code = lax.while_loop(cond, body, init)
    best = jnp.argmax(best_r, axis=1)[:, None]
    return jnp.take_along_axis(best_s, best, 1)[:, 0], code


def _peak_at_search(
    system, unbalances, speeds, probes, batch_size, n_candidates, n_zoom, solver, tol
):
    """``grid``/``refine``: r(p, stop_gradient(Omega*)) (n_p,), Omega* (n_p,) (envelope) and
    the status."""
    s_star, code = _search_peaks(
        system, unbalances, speeds, probes, batch_size, n_candidates, n_zoom, 1e-9, solver, tol
    )
    s_star = lax.stop_gradient(s_star)
    r, c = radii_and_status(system, unbalances, s_star, probes, len(probes), solver, tol)
    return jnp.diagonal(r), s_star, code | st.reduce(c)


_BRANCH = {"grid": "peak", "refine": "peak", "pnorm": "smooth", "lse": "smooth"}


def _peak_branch(
    system,
    unbalances,
    speeds,
    probes,
    branch: str,
    k,
    temperature,
    n_zoom,
    batch_size: int,
    n_candidates: int,
    solver: str = "dense",
    tol=1e-6,
):
    """The two compiled shapes of the objective; ``k`` (index into ``METHODS``) may be traced.
    Returns the value (n_p,), the peak speed (n_p,) and the status (n_p,) of each probe.

    ``branch="peak"`` serves ``grid`` (no zoom) and ``refine``; ``branch="smooth"`` serves
    ``pnorm`` and ``lse`` (both reductions of one sweep; the one not chosen gets temperature 1 so
    that it stays finite and cannot poison the gradient through the selection).
    """
    if branch == "peak":
        value, s_arg, code = _peak_at_search(
            system,
            unbalances,
            speeds,
            probes,
            batch_size,
            n_candidates,
            jnp.where(k == 1, n_zoom, 0),
            solver,
            tol,
        )
    else:
        radii, c = radii_and_status(system, unbalances, speeds, probes, batch_size, solver, tol)
        s_arg = speeds[jnp.argmax(lax.stop_gradient(radii), axis=1)]
        vp = smooth_max(radii, jnp.where(k == 2, temperature, 1.0), kind="pnorm", axis=1)
        vl = smooth_max(radii, jnp.where(k == 3, temperature, 1.0), kind="lse", axis=1)
        value, code = jnp.where(k == 2, vp, vl), st.reduce(c)
    finite = jnp.isfinite(lax.stop_gradient(value))
    return value, s_arg, code | st.flag(~finite, st.NON_FINITE)


def peak_radius_unjitted(
    system: System,
    unbalances,
    speeds,
    probes: tuple[ProbeKey, ...],
    *,
    method: str = "grid",
    temperature=0.01,
    batch_size: int = 64,
    n_candidates: int = 2,
    n_zoom: int = 60,
    solver: str = "auto",
    singular_tol=1e-6,
):
    """Peak radius (n_p,), the speed of each peak (n_p,) and the status of each (n_p,); pure
    and traceable.

    For the smooth maxima the speed returned is the grid argmax (a smooth maximum has no
    maximiser). ``grid`` and ``refine`` evaluate the radius, with gradient, only at the peak
    speed found by a gradient-free search (envelope theorem); the smooth maxima differentiate the
    whole sweep. The status is the or of every solve's status (``jaxrotor.solve.status``).
    """
    return _peak_branch(
        system,
        unbalances,
        speeds,
        probes,
        _BRANCH[method],
        METHODS.index(method),
        temperature,
        n_zoom,
        batch_size,
        n_candidates,
        solve.choose_solver(system, solver),
        singular_tol,
    )


_STATIC = ("probes", "branch", "batch_size", "n_candidates", "solver")
_peak_jit = jax.jit(_peak_branch, static_argnames=_STATIC)
_radii_jit = jax.jit(radii_and_status, static_argnames=("probes", "batch_size", "solver"))


@partial(jax.jit, static_argnames=_STATIC)
def _peak_grad_jit(
    system,
    unbalances,
    speeds,
    probes,
    branch,
    k,
    temperature,
    n_zoom,
    batch_size,
    n_candidates,
    solver,
    tol,
):
    def f(params):
        v, s, c = _peak_branch(
            *params,
            speeds,
            probes,
            branch,
            k,
            temperature,
            n_zoom,
            batch_size,
            n_candidates,
            solver,
            tol,
        )
        return v, (v, s, c)

    jac, (value, speed, code) = jax.jacrev(f, has_aux=True)((system, unbalances))
    leaves = jax.tree.leaves(jac)
    finite = jnp.stack([jnp.all(jnp.isfinite(x.reshape(x.shape[0], -1)), axis=1) for x in leaves])
    code = code | st.flag(~jnp.all(finite, axis=0), st.NON_FINITE)
    return value, speed, code, jac


def _traced_args(method, temperature, n_zoom):
    return (
        _BRANCH[method],
        jnp.asarray(METHODS.index(method), jnp.int32),
        jnp.asarray(temperature, jnp.float64),
        jnp.asarray(n_zoom, jnp.int32),
    )


def _raise_if_bad(code, speeds, what: str, tol: float) -> None:
    """Host side, concrete results only: raise where a status failed (naming the speeds of the
    failed solves for a sweep; the failure kind for a peak)."""
    if not _concrete(code):
        return
    code = np.asarray(code)
    if what == "probe_radii":
        if not _concrete(speeds):
            speeds = np.full(code.shape, np.nan)
        st.raise_if_failed(what, code, np.asarray(speeds), tol=tol)
    elif np.any(st.failed(code)):
        raise SingularResponseError(
            f"{what}: the result is not trustworthy ({st.describe(np.bitwise_or.reduce(code))}): "
            f"a singular dynamic stiffness at an undamped resonance on the speed grid, or a "
            f"bearing table that does not cover the speeds. Add damping, move the grid off the "
            f"resonance or extend the table; jaxrotor.unbalance_response names the speeds. "
            f"Pass throw=False to get the value with its status."
        )


def _check_search(n_candidates, n_zoom) -> None:
    if not (isinstance(n_candidates, int) and n_candidates >= 1):
        raise ValueError(f"n_candidates: must be an int >= 1, got {n_candidates!r}.")
    if not (isinstance(n_zoom, int) and n_zoom >= 0):
        raise ValueError(f"n_zoom: must be an int >= 0, got {n_zoom!r}.")


def _with_dense_retry(run, solver: str, code_of):
    """``run(solver)``, and for concrete results whose block solves failed their check
    (``status.BLOCK_UNCHECKED``) ``run("dense")`` with ``status.REFINED_DENSE`` set."""
    out = run(solver)
    code = code_of(out)
    if solver == "block" and _concrete(code):
        if np.any((np.asarray(code) & st.BLOCK_UNCHECKED) != 0):
            out = run("dense")
            return out, code_of(out) | st.REFINED_DENSE
    return out, code


def _prepared(system, unbalances, speeds, probes, batch_size, solver):
    keys, single = probe_keys(system, probes)
    unbalances = check_unbalances(system, unbalances)
    speeds = check_speeds(system, speeds)
    solver = solve.choose_solver(system, solver)
    batch = batch_size_for(system, speeds.shape[0], batch_size, solver)
    return keys, single, unbalances, speeds, batch, solver


# ----------------------------------------------------------------------------- public API
def probe_radii(
    system: System,
    unbalances,
    speeds,
    probes,
    *,
    batch_size: int | None = None,
    throw: bool = True,
    singular_tol: float = 1e-6,
    solver: str = "auto",
):
    """Exact maximum orbit radius (m) at each probe and driving speed: (n_p, n_speeds).

    ``probes``: ``Probe``/``(shaft, node)`` or a sequence of them (a single probe gives
    (n_speeds,)). Differentiable w.r.t. ``system`` and ``unbalances`` (all leaves).
    ``throw=True``: raise ``SingularResponseError`` naming the speeds whose solves failed
    (concrete inputs); ``throw=False``: return ``(radii, status)`` with the int32 (n_speeds,)
    status codes (``jaxrotor.solve.status``), usable under ``jit``/``vmap``/``grad``.
    ``solver``: as ``unbalance_response``.
    """
    keys, single, unbalances, speeds, batch, solver = _prepared(
        system, unbalances, speeds, probes, batch_size, solver
    )
    (out, _), code = _with_dense_retry(
        lambda which: _radii_jit(
            system,
            unbalances,
            speeds,
            probes=keys,
            batch_size=batch,
            solver=which,
            tol=singular_tol,
        ),
        solver,
        lambda r: r[1],
    )
    code = code | st.flag(~jnp.all(jnp.isfinite(out), axis=0), st.NON_FINITE)
    if throw:
        _raise_if_bad(code, speeds, "probe_radii", singular_tol)
    out = out[0] if single else out
    return out if throw else (out, code)


def peak_radius(
    system: System,
    unbalances,
    speeds,
    probes,
    *,
    method: str = "grid",
    temperature=0.01,
    batch_size: int | None = None,
    n_candidates: int = 2,
    n_zoom: int = 60,
    return_speed: bool = False,
    throw: bool = True,
    singular_tol: float = 1e-6,
    solver: str = "auto",
):
    r"""Peak orbit radius (m) of each probe over the driving ``speeds`` (rad/s).

    Args:
      system, unbalances: the model; every leaf is differentiable (``jax.grad`` over either,
        or :func:`peak_radius_grad` for all of them in one compiled call).
      speeds: (n,) strictly increasing driving speeds (rad/s).
      probes: ``Probe``/``(shaft, node)`` (scalar result) or a sequence (result (n_p,)).
      method: ``"grid"`` (max over the grid), ``"refine"`` (continuous peak, refined between the
        grid points), ``"pnorm"`` or ``"lse"`` (smooth maxima); see the module docstring for the
        gradients and error bounds.
      temperature: smooth-max temperature: relative ``tau`` for ``"pnorm"`` (overshoot
        ``<= n^tau - 1``), metres for ``"lse"`` (overshoot ``<= T ln n``).
      n_candidates, n_zoom: ``"refine"`` settings (grid maxima refined; most zoom steps).
      return_speed: also return the speed (rad/s) of each peak (grid argmax for smooth maxima).
      throw: ``True``: raise ``SingularResponseError`` when a (concrete) solve failed or the
        result is not finite; ``False``: also return the status of each probe (the or over
        every solve used, ``jaxrotor.solve.status``) as the last element of a tuple.
      singular_tol, solver: as ``unbalance_response``.

    Example::

        peak = jr.objectives.peak_radius(system, unbalances, speeds, ("pinion", 4))
        d = jax.grad(jr.objectives.peak_radius)(system, unbalances, speeds, ("pinion", 4))
    """
    _check_method(method, temperature)
    _check_search(n_candidates, n_zoom)
    keys, single, unbalances, speeds, batch, solver = _prepared(
        system, unbalances, speeds, probes, batch_size, solver
    )
    (value, speed, _), code = _with_dense_retry(
        lambda which: _peak_jit(
            system,
            unbalances,
            speeds,
            keys,
            *_traced_args(method, temperature, n_zoom),
            batch,
            n_candidates,
            which,
            singular_tol,
        ),
        solver,
        lambda r: r[2],
    )
    if throw:
        _raise_if_bad(code, speeds, "peak_radius", singular_tol)
    if single:
        value, speed, code = value[0], speed[0], code[0]
    out = (value, speed) if return_speed else (value,)
    if not throw:
        out = (*out, code)
    return out[0] if len(out) == 1 else out


class PeakGradient(NamedTuple):
    """Peak values with their gradients w.r.t. every leaf of the model.

    ``value`` and ``speed`` have shape (n_p,) (scalars for a single probe); ``system`` and
    ``unbalances`` are pytrees shaped like the model whose leaves carry a leading (n_p,) axis
    (none for a single probe): ``system.bearings[2].kxx[i]`` is ``d peak_i / d kxx``.
    ``status``: int32 per probe (``jaxrotor.solve.status``; non-finite gradients count).
    """

    value: Any
    speed: Any
    system: Any
    unbalances: Any
    status: Any = None


def peak_radius_grad(
    system: System,
    unbalances,
    speeds,
    probes,
    *,
    method: str = "grid",
    temperature=0.01,
    batch_size: int | None = None,
    n_candidates: int = 2,
    n_zoom: int = 60,
    throw: bool = True,
    singular_tol: float = 1e-6,
    solver: str = "auto",
) -> PeakGradient:
    """Peaks of :func:`peak_radius` and their gradients w.r.t. ALL parameters, compiled once.

    ``jax.jacrev`` over the probes: one reverse pass per probe, every parameter at once. The
    compiled function is shared by ``grid`` and ``refine`` and by ``pnorm`` and ``lse`` (the
    method is a run-time argument inside each pair), per model structure, probe set and grid
    size. ``throw``: as :func:`peak_radius` (the status is always in ``PeakGradient.status``).
    """
    _check_method(method, temperature)
    _check_search(n_candidates, n_zoom)
    keys, single, unbalances, speeds, batch, solver = _prepared(
        system, unbalances, speeds, probes, batch_size, solver
    )
    (value, speed, _, (g_sys, g_unb)), code = _with_dense_retry(
        lambda which: _peak_grad_jit(
            system,
            unbalances,
            speeds,
            keys,
            *_traced_args(method, temperature, n_zoom),
            batch,
            n_candidates,
            which,
            singular_tol,
        ),
        solver,
        lambda r: r[2],
    )
    if throw:
        _raise_if_bad(code, speeds, "peak_radius_grad", singular_tol)
    if single:
        value, speed, code = value[0], speed[0], code[0]
        g_sys, g_unb = jax.tree_util.tree_map(lambda x: x[0], (g_sys, g_unb))
    return PeakGradient(value, speed, g_sys, g_unb, code)
