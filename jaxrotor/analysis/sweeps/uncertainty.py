r"""Monte Carlo over uncertain parameters: statistics of the unbalance response over samples
(``monte_carlo``, ``MonteCarloStatistics``).

Each sample is a value of any pytree of parameters (bearing coefficients, mesh stiffness, disk
masses, unbalances, ...); ``build(sample) -> (system, unbalances)`` turns one into a model, in
JAX operations (it is traced once, under ``jax.vmap`` over a chunk of samples). Every sample
changes the matrices, so unlike ``monte_carlo_unbalance_response`` (many unbalance sets on ONE
rotor, by superposition) each sample is a full sweep; the samples stream through ONE compiled
program in chunks of ``sample_chunk``::

    radii[s, i, p] = max orbit radius at probe p, speed i, of the model build(sample s)

(``Response.max_radius``: the exact maximum over the harmonics' independent phases; for one
harmonic the ellipse's semi-major axis ``(|U + iV| + |U - iV|) / 2`` in closed form, which is
what ``max_radius`` finds by its search, ``orbits.ellipse_axes``). Only these
radii come back to the host (8 bytes per sample, speed and probe; the amplitudes of a chunk
live on the device only), and the statistics over the samples are computed from them exactly:
mean, standard deviation, percentiles, the probability of exceeding a vibration limit per probe
and speed, and the distribution of each sample's peak over the grid. ``keep_samples=True``
also returns the radii of every sample.

Block solves that fail their backward-error check (``jaxrotor.solve``) are redone with the
dense LU for the samples concerned (a second compiled program, run only when needed), so every
radius meets the same accuracy contract as ``unbalance_response``; samples whose solves are
singular (error estimate above ``singular_tol``), outside a bearing table or non-finite raise
``SingularResponseError`` (``throw=False``: they are counted in ``failed`` and left out of
the statistics).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from ... import solve
from ...model.components import Unbalance
from ...model.system import System
from ...solve import status as st
from .. import harmonic
from .layout import positive_int
from .progress import ProgressCallback

Builder = Callable[[Any], tuple[System, Sequence[Unbalance]]]


def scale_leaves(tree: Any, factors: dict[str, Any]) -> Any:
    """A copy of ``tree`` (a ``System``, unbalances, any pytree) with every leaf whose key path
    starts with a prefix of ``factors`` multiplied by that prefix's factor (traceable: the
    factors may be a sample's tracers), e.g. ``{".bearings[0].k": s}`` scales ``kxx``,
    ``kxy``, ``kyx``, ``kyy`` of the first bearing (key paths: ``jax.tree_util.keystr``;
    ``".bearings[1"`` would also match ``".bearings[10]"``, and ``".bearings[0]"`` the
    speeds of a bearing's coefficient table too). ``ValueError`` if a prefix matches no
    leaf."""
    hits = dict.fromkeys(factors, 0)

    def visit(path, leaf):
        key = jax.tree_util.keystr(path)
        out = leaf
        for prefix, f in factors.items():
            if key.startswith(prefix):
                hits[prefix] += 1
                out = out * f
        return out

    out = jax.tree_util.tree_map_with_path(visit, tree)
    missing = [p for p, k in hits.items() if k == 0]
    if missing:
        keys = [jax.tree_util.keystr(p) for p, _ in jax.tree_util.tree_flatten_with_path(tree)[0]]
        raise ValueError(
            f"scale_leaves: no leaf's key path starts with {missing}; the leaves are "
            f"{keys[:12]}{' ...' if len(keys) > 12 else ''}."
        )
    return out


class MonteCarloStatistics:
    """Statistics over the samples of the maximum orbit radius per probe and speed.

    Attributes:
      speeds: (n_speeds,) driving speeds (rad/s).
      probes: ``((shaft, node), ...)`` in the order of the last axis.
      n_samples: samples evaluated; ``n_used`` of them entered the statistics (the others
        failed: ``failed``).
      mean, std: (n_speeds, n_probes) mean and standard deviation (ddof=1) of the radius (m).
      quantiles: (len(percentiles), n_speeds, n_probes) the percentiles ``percentiles`` (m;
        linear interpolation, ``numpy.percentile``).
      exceedance: (n_speeds, n_probes) fraction of samples whose radius exceeds ``limit``
        (``None`` without a limit).
      peak: (n_used, n_probes) each sample's largest radius over the grid (m).
      peak_exceedance: (n_probes,) fraction of samples whose peak exceeds ``limit``.
      failed: (n_failed,) indices of the samples left out (``throw=False`` only).
      redone: samples whose block solves failed their check and were redone with the dense LU.
      samples: (n_used, n_speeds, n_probes) every radius, with ``keep_samples=True``, else None.
      error_estimate: the largest estimated relative error of any solve used.
    """

    def __init__(self, **kw: Any) -> None:
        self.__dict__.update(kw)

    def percentile(self, q: float) -> np.ndarray:
        """(n_speeds, n_probes) the percentile ``q`` (one of those computed)."""
        for i, p in enumerate(self.percentiles):
            if np.isclose(p, q):
                return self.quantiles[i]
        raise ValueError(
            f"MonteCarloStatistics: percentile {q} was not computed; the percentiles are "
            f"{list(self.percentiles)} (pass percentiles= to monte_carlo)."
        )

    def __repr__(self) -> str:
        return (
            f"MonteCarloStatistics({self.n_used} of {self.n_samples} samples, "
            f"{len(self.speeds)} speeds, probes {list(self.probes)})"
        )


def _chunk_program(
    build: Builder,
    chunk: Any,
    speeds: jax.Array,
    probes: tuple[tuple[str, int], ...],
    batch_size: int,
    solver: str,
    singular_tol: jax.Array,
):
    """(radii (S, n, P), status (S, n), residual max (S,), error max (S,)) of a sample chunk."""

    def one(sample):
        system, unbalances = build(sample)
        out = harmonic.response_sweep_unjitted(
            system, unbalances, speeds, batch_size, solver, False, singular_tol
        )
        resp = harmonic.Response.from_solution(system, speeds, out, solver)
        if len(system.shafts) == 1:  # one harmonic: the ellipse's semi-major axis, closed form
            z = jnp.stack([resp.complex_amplitudes(s, n)[:, 0] for s, n in probes], axis=-1)
            u, v = z[:, 0], z[:, 1]
            radii = 0.5 * (jnp.abs(u + 1j * v) + jnp.abs(u - 1j * v))
        else:  # the exact maximum over the harmonics' independent phases (a search)
            radii = jnp.stack([resp.max_radius(s, n) for s, n in probes], axis=-1)
        return radii, resp.status, jnp.max(out.residual), jnp.max(out.error_estimate)

    return jax.vmap(one)(chunk)


_chunk_jit = jax.jit(_chunk_program, static_argnames=("build", "probes", "batch_size", "solver"))


def monte_carlo(
    build: Builder,
    samples: Any,
    speeds: ArrayLike,
    probes: Any,
    *,
    limit: float | None = None,
    percentiles: Sequence[float] = (5.0, 50.0, 95.0),
    sample_chunk: int = 8,
    batch_size: int | None = None,
    keep_samples: bool = False,
    progress: ProgressCallback | None = None,
    throw: bool = True,
    singular_tol: float = 1e-6,
    solver: str = "auto",
) -> MonteCarloStatistics:
    """Statistics of the maximum orbit radius at ``probes`` over parameter ``samples``.

    Args:
      build: ``build(sample) -> (system, unbalances)``, in JAX operations on the sample's
        leaves (traced once per chunk shape; pass the same function object to reuse the
        compiled program). Every sample must give the same structure (element counts, nodes).
      samples: a pytree whose leaves have a leading axis of ``n_samples`` (numpy arrays); sample
        ``s`` is ``tree_map(lambda x: x[s], samples)``.
      speeds: (n_speeds,) concrete driving speeds (rad/s, >= 0).
      probes: ``(shaft, node)`` pairs or ``Probe`` objects.
      limit: vibration limit on the radius (m): ``exceedance`` and ``peak_exceedance``.
      percentiles: percentiles to compute (0-100).
      sample_chunk: samples per compiled call (the last chunk is padded with copies of the last
        sample, whose results are dropped, so every chunk runs the same program).
      batch_size: speeds per vmapped batch of each sample (default: the 64 MB working-set
        budget of ``unbalance_response`` shared by the chunk's samples).
      keep_samples: also return every sample's radii (``samples``).
      progress: ``progress(done, total)`` after each chunk (samples finished, ``n_samples``).
      throw, singular_tol, solver: as ``unbalance_response``.

    Returns:
      ``MonteCarloStatistics`` (host numpy arrays).

    Example (Jeffcott rotor, stiffness +-10 %)::

      >>> import numpy as np, jaxrotor as jr
      >>> from jaxrotor.examples import jeffcott
      >>> from jaxrotor.analysis.sweeps import monte_carlo
      >>> from jaxrotor.analysis.sweeps import monte_carlo, scale_leaves
      >>> m = jeffcott.build()
      >>> def build(s):  # s: {"k": stiffness factor, "m": disk mass factor}
      ...     factors = {".bearings[0].k": s["k"], ".disks[0]": s["m"]}
      ...     return scale_leaves(m.system, factors), m.unbalances
      >>> rng = np.random.default_rng(0)
      >>> samples = {"k": rng.uniform(0.9, 1.1, 16), "m": rng.uniform(0.98, 1.02, 16)}
      >>> stats = monte_carlo(build, samples, [300.0, 320.0], [("rotor", 0)], limit=1e-3)
      >>> stats.mean.shape, stats.quantiles.shape, stats.exceedance.shape
      ((2, 1), (3, 2, 1), (2, 1))
    """
    owner = "monte_carlo"
    if not callable(build):
        raise ValueError(f"{owner}: build must be a function sample -> (system, unbalances).")
    leaves, treedef = jax.tree_util.tree_flatten(samples)
    if not leaves:
        raise ValueError(f"{owner}: samples: give a pytree with at least one array leaf.")
    leaves = [np.asarray(x) for x in leaves]
    sizes = {x.shape[0] if x.ndim else None for x in leaves}
    if len(sizes) != 1 or None in sizes:
        raise ValueError(
            f"{owner}: samples: every leaf needs the same leading axis (one entry per sample); "
            f"got leading sizes {sorted(map(str, sizes))}."
        )
    n_s = sizes.pop()
    if n_s == 0:
        raise ValueError(f"{owner}: samples: give at least one sample.")
    for x in leaves:
        if np.issubdtype(x.dtype, np.number) and not np.all(np.isfinite(x)):
            raise ValueError(f"{owner}: samples must be finite.")
    pct = np.asarray(percentiles, dtype=np.float64).reshape(-1)
    if np.any((pct < 0) | (pct > 100)):
        raise ValueError(f"{owner}: percentiles must be within [0, 100], got {list(pct)}.")
    if limit is not None and not (np.isfinite(limit) and limit > 0):
        raise ValueError(f"{owner}: limit must be a positive radius (m), got {limit!r}.")
    chunk = min(positive_int(sample_chunk, "sample_chunk", owner), n_s)

    first = jax.tree_util.tree_unflatten(treedef, [x[0] for x in leaves])
    system0, unbalances0 = build(first)
    _, _, sp, name, _, keys = harmonic.prepare_response(
        system0, unbalances0, speeds, owner, solver=solver, traced_ok=False, probes=probes
    )
    n, n_h = sp.size, len(system0.shafts)
    if batch_size is None:
        batch_size = max(1, solve.solver_batch_size(system0, name, n_h) // chunk)
    batch = solve.equal_batches(n, positive_int(batch_size, "batch_size", owner))
    tol = jnp.asarray(singular_tol, jnp.float64)
    grid = jax.device_put(sp)

    def run(idx: np.ndarray, which: str):
        part = jax.tree_util.tree_unflatten(treedef, [jax.device_put(x[idx]) for x in leaves])
        out = _chunk_jit(build, part, grid, keys, batch, which, tol)
        return [np.asarray(x) for x in out]

    radii = np.empty((n_s, n, len(keys)))
    code = np.empty((n_s, n), dtype=np.int32)
    err = np.empty(n_s)
    redone = 0
    for lo in range(0, n_s, chunk):
        m = min(chunk, n_s - lo)
        idx = np.minimum(np.arange(lo, lo + chunk), n_s - 1)
        r, c, resid, e = run(idx, name)
        if name == "block":
            bad = np.any((c & st.BLOCK_UNCHECKED) != 0, axis=1) | ~(
                resid <= harmonic.BLOCK_BACKWARD_TOL
            )
            if np.any(bad[:m]):  # redo the chunk's failed samples with the dense LU
                rd, cd, _, ed = run(idx, "dense")
                r, e = np.where(bad[:, None, None], rd, r), np.where(bad, ed, e)
                c = np.where(bad[:, None], cd | st.REFINED_DENSE, c)
                redone += int(np.sum(bad[:m]))
        radii[lo : lo + m], code[lo : lo + m], err[lo : lo + m] = r[:m], c[:m], e[:m]
        if progress is not None:
            progress(lo + m, n_s)

    failed = np.flatnonzero(np.any(st.failed(code), axis=1))
    if throw and failed.size:
        s = int(failed[0])
        ratios = np.abs(np.asarray(system0.speed_ratios()))
        st.raise_if_failed(
            f"{owner} (sample {s}; {failed.size} of {n_s} samples failed)",
            np.repeat(code[s][:, None], n_h, axis=1),
            sp,
            tol=singular_tol,
            harmonics=tuple(
                (x.name, float(q)) for x, q in zip(system0.shafts, ratios, strict=True)
            ),
            error_estimate=np.full((n, n_h), err[s]),
            pivot_ratio=np.full((n, n_h), np.nan),
        )
    used = np.setdiff1d(np.arange(n_s), failed)
    if used.size == 0:
        raise ValueError(f"{owner}: every sample failed (status codes {np.unique(code)}).")
    good = radii[used]
    peak = good.max(axis=1)
    return MonteCarloStatistics(
        speeds=sp,
        probes=keys,
        n_samples=n_s,
        n_used=int(used.size),
        percentiles=tuple(float(p) for p in pct),
        mean=good.mean(axis=0),
        std=good.std(axis=0, ddof=1) if used.size > 1 else np.zeros(good.shape[1:]),
        quantiles=np.percentile(good, pct, axis=0),
        exceedance=None if limit is None else np.mean(good > limit, axis=0),
        peak=peak,
        peak_exceedance=None if limit is None else np.mean(peak > limit, axis=0),
        failed=failed,
        redone=redone,
        samples=good if keep_samples else None,
        error_estimate=float(np.max(err[used])),
        limit=limit,
    )
