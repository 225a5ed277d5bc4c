r"""Fitting model parameters (mesh stiffness, bearing coefficients, ...) to measured responses.

Data: complex amplitudes of the probes' lateral displacements, per shaft harmonic (order
tracking at 1x of each shaft), over a speed range: ``Z_obs[s, k, p, d]`` for speed s, harmonic k
(shaft k's 1x), probe p and direction d = u (X), v (Y), as ``jaxrotor.analysis.harmonic`` defines
them
(``q = Re(Z e^{i w_k t})``: amplitude and phase). Model: ``Z(theta)`` from the same solve
(``jaxrotor.design.objectives.amplitudes_at``). Weighted residuals, real and imaginary parts::

    r(theta) = [Re, Im] (Z(theta) - Z_obs) / sigma,        cost = |r|^2 / 2

with ``sigma`` the standard deviation of each real and imaginary part of the noise, so that
``cost`` is half the chi-square and, for Gaussian noise, its minimiser is the maximum
likelihood estimate.

Parameters are fitted in log space: a selected scalar ``p`` becomes ``p = p0 exp(theta)``
(``theta = 0`` is the starting model; the sign of ``p0`` is kept, ``p0 = 0`` cannot be fitted).
Steps in ``theta`` are relative changes, so stiffnesses of 1e8 N/m and dampings of 1e3 N s/m are
on one scale. Parameters are selected by name (glob patterns on the names of
``jaxrotor.design.sensitivity.parameters``, e.g. ``["gears[0].stiffness", "bearings[*].kxx"]``) or
by a
predicate on ``Parameter``.

Methods (each iteration is ONE jit-compiled step, shared by both methods):

* ``"lm"`` (default): Levenberg-Marquardt with Marquardt's scaling,
  ``(J^T J + lambda diag(J^T J)) delta = -J^T r``; ``J = dr/dtheta`` by forward mode
  (``jax.jacfwd``: one tangent per parameter; the tangent solves reuse the LU factors), a step
  is kept if it lowers the cost (then ``lambda /= 3``), else ``lambda *= 4``. Quadratic
  convergence near the optimum for the few parameters of a fit.
* ``"adam"``: ``optax.adam`` on the cost with the gradient ``J^T r`` (learning rate in
  ``theta``, i.e. a relative step).

Stages: a lightly damped resonance that the starting model puts at the wrong speed makes the
least-squares landscape non-convex (the misfit around the misplaced peak stays huge until the
parameters are within a few per cent). So ``fit`` first minimises a Cauchy loss
``sum c^2/2 ln(1 + r^2/c^2)`` (``robust=c``, default 3 sigma; iteratively reweighted
Gauss-Newton), which discounts those residuals and lets the rest of the data pull the parameters
into the basin, then finishes with plain least squares (maximum likelihood, covariance). Each
parameter is searched within ``[p0 / max_change, p0 max_change]``.

Uncertainty and identifiability, from the Gauss-Newton Hessian at the solution
(``J = U diag(s) V^T``): covariance of ``theta`` = ``(J^T J)^-1 = V diag(1/s^2) V^T``, so
``log_std = sqrt(diag)`` is the standard error of ``ln p`` (~ the relative standard error of
p), ``correlation`` its normalised form, ``condition_number = (s_max/s_min)^2``. A parameter is
*not identifiable* if it has a component above 0.1 in a direction with
``s < rcond s_max`` (the data do not constrain it at all: it has no effect on the measured
response, or only in a fixed combination with other parameters) or if ``log_std > max_log_std``
(the data constrain it too weakly: e.g. a bearing far from every probe, or a mesh stiffness
when the speed range never brings a harmonic near the coupled torsional mode), or if the fit ends
on the edge of its search box ``[p0 / max_change, p0 max_change]``. ``fit`` then raises
``IdentifiabilityError`` naming the parameters and what the data do fix (or returns a flagged
result with ``on_unidentifiable="flag"``). With the true ``sigma`` the covariance needs no
scaling (``chi2_reduced ~ 1``); ``scale_covariance=True`` multiplies it by ``chi2_reduced``
when the noise level is unknown.

Reference: Nocedal & Wright, *Numerical Optimization* (2nd ed., Springer 2006), sections 10.3
(Levenberg-Marquardt) and 10.1 (Gauss-Newton covariance); Bard, *Nonlinear Parameter
Estimation* (1974), ch. 7 (identifiability from the information matrix).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from functools import partial
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax

from ...analysis.harmonic import check_unbalances, force_vectors
from ...model.system import System
from .. import objectives
from ..sensitivity import Parameter, glob_pattern, parameters


class IdentifiabilityError(ValueError):
    """The measurements do not determine some of the selected parameters (``.result`` holds
    the flagged ``FitResult`` or ``Identifiability``)."""

    def __init__(self, message: str, result: Any = None):
        super().__init__(message)
        self.result = result


class Measurement(NamedTuple):
    """Measured complex amplitudes at probes over a speed range.

    Attributes:
      speeds: (n_s,) driving speeds (rad/s).
      probes: ``((shaft, node), ...)`` (n_p probes).
      values: complex (n_s, n_h, n_p, 2): the ``u, v`` amplitudes of each probe per shaft
        harmonic (harmonic k = 1x of shaft k), ``q = Re(Z e^{i w_k t})``.
      sigma: standard deviation (m) of the real and of the imaginary part of each value's noise,
        broadcastable to ``values``; > 0.
    """

    speeds: Any
    probes: tuple[tuple[str, int], ...]
    values: Any
    sigma: Any


# ----------------------------------------------------------------------------- model output
def predict_unjitted(
    system: System, unbalances, speeds, probes, batch_size: int, solver: str = "auto"
) -> jax.Array:
    """Complex ``u, v`` amplitudes (n_s, n_h, n_p, 2) at the probes; pure and traceable.

    The solves of ``jaxrotor.solve`` (``objectives.probe_solutions``: the block solver where it
    pays, with the dense redo of failed block solves)."""
    forces = force_vectors(system, unbalances)
    dofs = objectives.probe_dofs(system, probes)
    solver = objectives.solve.choose_solver(system, solver)
    z, _ = objectives.probe_solutions(
        system, forces, speeds, batch_size, solver, select=lambda sol: sol.amplitudes[..., dofs]
    )
    return z


_predict_jit = jax.jit(predict_unjitted, static_argnames=("probes", "batch_size"))


def predict(
    system: System, unbalances, speeds, probes, *, batch_size: int | None = None
) -> jax.Array:
    """Model amplitudes in the layout of ``Measurement.values``: complex (n_s, n_h, n_p, 2)."""
    keys, _ = objectives.probe_keys(system, probes)
    unbalances = check_unbalances(system, unbalances)
    speeds = objectives.check_speeds(system, speeds)
    return _predict_jit(
        system,
        unbalances,
        speeds,
        keys,
        objectives.batch_size_for(system, speeds.shape[0], batch_size),
    )


def synthetic_measurement(
    system: System,
    unbalances,
    speeds,
    probes,
    *,
    noise: float = 0.02,
    floor: float = 0.02,
    seed: int = 0,
    batch_size: int | None = None,
) -> Measurement:
    """Measurements computed with the model plus complex Gaussian noise.

    Noise: ``Z_obs = Z + sigma (n1 + i n2)``, ``n1, n2 ~ N(0, 1)``, with
    ``sigma = noise |Z'| / sqrt(2)`` (so the rms complex error is ``noise`` times the amplitude,
    e.g. 2 % in amplitude and ~1.1 deg in phase) and ``|Z'| = max(|Z|, floor x max over speeds
    of |Z|)`` per probe, harmonic and direction (a floor so that near-zero amplitudes are not
    weighted as exact).
    """
    if not (noise >= 0 and floor > 0):
        raise ValueError(
            f"synthetic_measurement: need noise >= 0 and floor > 0, got "
            f"noise={noise!r}, floor={floor!r}."
        )
    keys, _ = objectives.probe_keys(system, probes)
    speeds = np.asarray(objectives.check_speeds(system, speeds))
    z = np.asarray(predict(system, unbalances, speeds, keys, batch_size=batch_size))
    mag = np.maximum(np.abs(z), floor * np.max(np.abs(z), axis=0, keepdims=True))
    sigma = noise * mag / np.sqrt(2.0)
    rng = np.random.default_rng(seed)
    eps = rng.standard_normal(z.shape) + 1j * rng.standard_normal(z.shape)
    if noise == 0:  # exact data, weighted as if the noise were 1 %
        return Measurement(speeds, keys, z, 0.01 * mag / np.sqrt(2.0))
    return Measurement(speeds, keys, z + sigma * eps, sigma)


# ----------------------------------------------------------------------------- selection
def select(system: System, unbalances, which) -> tuple[Parameter, ...]:
    """The parameters chosen by ``which`` (glob patterns on names, or a predicate), validated."""
    params = parameters(system, tuple(unbalances))
    if callable(which):
        chosen = [p for p in params if which(p)]
    else:
        pats = [which] if isinstance(which, str) else list(which)
        chosen = []
        for pat in pats:
            hit = [p for p in params if glob_pattern(pat).match(p.name)]
            if not hit:
                raise ValueError(
                    f"fit: the selection {pat!r} matches no parameter; names look like "
                    f"'gears[0].stiffness', 'bearings[2].kxx', 'shafts[0].outer_diameters[3]' "
                    f"(jaxrotor.design.sensitivity.parameters lists them all)."
                )
            chosen += [p for p in hit if p not in chosen]
    if not chosen:
        raise ValueError("fit: the selection chose no parameter.")
    zero = [p.name for p in chosen if p.value == 0]
    if zero:
        raise ValueError(
            f"fit: {zero} are 0; parameters are fitted in log space (p = p0 exp(theta)), so a "
            f"starting value of 0 cannot move. Start them from a small non-zero guess."
        )
    return tuple(chosen)


def _apply(params, treedef, sel: tuple[tuple[int, tuple[int, ...]], ...], theta):
    """Model with ``p = p0 exp(theta)`` for the selected entries ``sel`` of the leaves."""
    leaves = list(params)
    for k, (li, idx) in enumerate(sel):
        leaf = jnp.asarray(leaves[li], dtype=jnp.float64)
        factor = jnp.exp(theta[k])
        leaves[li] = leaf * factor if not idx else leaf.at[idx].multiply(factor)
    return jax.tree_util.tree_unflatten(treedef, leaves)


# ----------------------------------------------------------------------------- the step
class _State(NamedTuple):
    theta: Any  # accepted (LM) / best (Adam) parameters
    cost: Any
    r: Any
    J: Any
    lam: Any
    trial: Any  # where the next step evaluates
    opt: Any  # optax state (Adam)
    accepted: Any
    step_norm: Any
    predicted: Any  # cost decrease a full Gauss-Newton step from theta would give


_ADAM = optax.inject_hyperparams(optax.adam)(learning_rate=0.05)


@partial(jax.jit, static_argnames=("treedef", "sel", "probes", "batch_size"))
def _step(
    state: _State,
    is_lm,
    robust,
    bound,
    leaves,
    speeds,
    values,
    inv_sigma,
    treedef,
    sel,
    probes,
    batch_size,
):
    """One optimisation step: residuals and Jacobian at ``state.trial``, then LM or Adam.

    ``robust``: Cauchy scale c (in units of sigma) or inf for least squares. With c finite the
    cost is ``sum c^2/2 ln(1 + r^2/c^2)`` and the step is the iteratively reweighted
    Gauss-Newton one: ``r, J`` scaled by ``sqrt(w)``, ``w = 1/(1 + r^2/c^2)``. Trial points are
    projected onto the box ``|theta| <= bound``.
    """

    def residuals(theta):
        system, unbalances = _apply(leaves, treedef, sel, theta)
        d = predict_unjitted(system, unbalances, speeds, probes, batch_size) - values
        d = d * inv_sigma
        r = jnp.concatenate([d.real.ravel(), d.imag.ravel()])
        return r, r

    J, r = jax.jacfwd(residuals, has_aux=True)(state.trial)
    finite_c = jnp.isfinite(robust)
    c2 = jnp.where(finite_c, robust, 1.0) ** 2
    cost = jnp.where(finite_c, 0.5 * c2 * jnp.sum(jnp.log1p(r * r / c2)), 0.5 * jnp.sum(r * r))
    sw = jnp.where(finite_c, 1.0 / jnp.sqrt(1.0 + r * r / c2), 1.0)
    r, J = sw * r, sw[:, None] * J
    better = jnp.isfinite(cost) & (cost < state.cost)
    # Levenberg-Marquardt: keep the trial if it is better, then propose the next one.
    theta = jnp.where(better, state.trial, state.theta)
    r_acc = jnp.where(better, r, state.r)
    J_acc = jnp.where(better, J, state.J)
    cost_acc = jnp.where(better, cost, state.cost)
    lam = jnp.where(better, jnp.maximum(state.lam / 3.0, 1e-12), state.lam * 4.0)
    H = J_acc.T @ J_acc
    g = J_acc.T @ r_acc
    dH = jnp.diagonal(H)
    dH = jnp.maximum(dH, 1e-12 * jnp.max(dH) + 1e-300)
    delta = -jnp.linalg.solve(H + lam * jnp.diag(dH), g)
    gn = jnp.linalg.solve(H + 1e-12 * jnp.diag(dH), g)
    predicted = 0.5 * jnp.dot(g, gn)
    lm = _State(
        theta,
        cost_acc,
        r_acc,
        J_acc,
        lam,
        jnp.clip(theta + delta, -bound, bound),
        state.opt,
        better,
        jnp.max(jnp.abs(delta)),
        predicted,
    )
    # Adam: always move from the trial; remember the best point seen.
    updates, opt = _ADAM.update(J.T @ r, state.opt, state.trial)
    adam = _State(
        theta,
        cost_acc,
        r_acc,
        J_acc,
        state.lam,
        jnp.clip(state.trial + updates, -bound, bound),
        opt,
        better,
        jnp.max(jnp.abs(updates)),
        predicted,
    )
    return jax.tree_util.tree_map(lambda a, b: jnp.where(is_lm, a, b), lm, adam)


# ----------------------------------------------------------------------------- analysis
class Identifiability(NamedTuple):
    """What the data determine, from the weighted Jacobian ``J`` at a parameter point.

    Attributes:
      names: the fitted parameters.
      log_std: (n,) standard errors of ``ln p`` (inf: not determined).
      correlation: (n, n) correlation matrix of ``ln p`` (NaN rows for undetermined ones).
      condition_number: ``(s_max/s_min)^2`` of ``J^T J``.
      singular_values: (n,) of ``J``, descending; ``null_directions``: (n, k) unit vectors of
        ``theta`` the data do not constrain (``s < rcond s_max``).
      identifiable: (n,) bool per parameter; ``message``: what is wrong and what to do ("" if
        all are identifiable).
    """

    names: tuple[str, ...]
    log_std: np.ndarray
    correlation: np.ndarray
    condition_number: float
    singular_values: np.ndarray
    null_directions: np.ndarray
    identifiable: np.ndarray
    message: str


def _analyse(
    J: np.ndarray,
    names,
    params: Sequence[Parameter],
    *,
    scale: float,
    max_log_std: float,
    rcond: float,
    theta: np.ndarray | None = None,
    bound: float = math.inf,
) -> Identifiability:
    n = J.shape[1]
    at_bound = (np.abs(theta) >= bound * (1 - 1e-9)) if theta is not None else np.zeros(n, bool)
    _, s, vt = np.linalg.svd(J, full_matrices=False)
    smax = s[0] if s.size and s[0] > 0 else 0.0
    null = (s <= rcond * smax) if smax > 0 else np.ones(n, bool)
    inv = np.where(null, 0.0, 1.0 / np.where(null, 1.0, s) ** 2)
    cov = (vt.T * inv) @ vt * scale
    V0 = vt[null].T  # (n, k)
    free = np.any(np.abs(V0) > 0.1, axis=1) if V0.size else np.zeros(n, bool)
    std = np.sqrt(np.maximum(np.diagonal(cov), 0.0))
    std = np.where(free, np.inf, std)
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(std, std)
    corr[free, :] = np.nan
    corr[:, free] = np.nan
    weak = ~free & (std > max_log_std)
    ok = ~(free | weak | at_bound)
    smin = s[-1] if s.size else 0.0
    cond = float((smax / smin) ** 2) if smin > 0 else math.inf
    lines = []
    for j in np.flatnonzero(free):
        p = params[j]
        lines.append(
            f"  {names[j]} ({p.where}): not determined at all: the measured responses "
            f"do not change with it, alone or in some combination with the others."
        )
    for col in V0.T:
        big = np.flatnonzero(np.abs(col) > 0.1)
        if len(big) > 1:
            combo = " ".join(f"{col[j]:+.2f} ln({names[j]})" for j in big)
            lines.append(f"  the data leave free the combination {combo}.")
    for j in np.flatnonzero(weak):
        p = params[j]
        lines.append(
            f"  {names[j]} ({p.where}): poorly determined: standard error of "
            f"ln(p) {std[j]:.3g} > max_log_std = {max_log_std:g} (a factor "
            f"{math.exp(min(std[j], 50.0)):.3g} at one sigma)."
        )
    for j in np.flatnonzero(at_bound & ~(free | weak)):
        p = params[j]
        lines.append(
            f"  {names[j]} ({p.where}): ran to the edge of its search range (a factor "
            f"{math.exp(bound):.3g} from its start): the data pull it without limit, "
            f"so its standard error ({std[j]:.3g} in ln p, from the local slope) "
            f"means nothing."
        )
    msg = ""
    if lines:
        msg = (
            "The measurements cannot determine these parameters:\n"
            + "\n".join(lines)
            + "\nFix them at their nominal values (leave them out of the selection), or "
            "measure where they act: a probe near the bearing, a speed range through the "
            "modes they move, or excitation of the motion they resist (torsion for a mesh "
            "stiffness)."
        )
    return Identifiability(tuple(names), std, corr, cond, s, V0, ok, msg)


# ----------------------------------------------------------------------------- results
class FitResult(NamedTuple):
    """Outcome of :func:`fit`.

    Attributes:
      system, unbalances: the model with the fitted values.
      names, initial, values: the fitted parameters, their starting and fitted values (SI).
      log_std, correlation, condition_number, identifiable, message: see ``Identifiability``
        (at the solution).
      cost: final ``|r|^2 / 2``; ``chi2_reduced``: ``2 cost / (m - n)`` (~1 if ``sigma`` is
        right and the model fits).
      n_iter, converged, method, history: iterations, convergence flag, method, cost per step.
    """

    system: System
    unbalances: tuple
    names: tuple[str, ...]
    initial: np.ndarray
    values: np.ndarray
    log_std: np.ndarray
    correlation: np.ndarray
    condition_number: float
    identifiable: np.ndarray
    message: str
    cost: float
    chi2_reduced: float
    n_iter: int
    converged: bool
    method: str
    history: np.ndarray

    def summary(self, truth: Sequence[float] | None = None) -> str:
        """Table of initial and fitted values with 1-sigma relative errors (and the error vs
        ``truth`` if given)."""
        head = f"{'parameter':28} {'initial':>11} {'fitted':>11} {'+-1sd':>8}"
        head += f" {'true':>11} {'error':>8}" if truth is not None else ""
        lines = [head]
        for j, n in enumerate(self.names):
            sd = self.log_std[j]
            row = (
                f"{n:28} {self.initial[j]:>11.4g} {self.values[j]:>11.4g} "
                f"{(100 * sd if np.isfinite(sd) else np.inf):>7.2f}%"
            )
            if truth is not None:
                row += f" {truth[j]:>11.4g} {100 * (self.values[j] / truth[j] - 1):>+7.2f}%"
            lines.append(row)
        lines.append(
            f"cost {self.cost:.6g}, chi2/dof {self.chi2_reduced:.4f}, cond(J^T J) "
            f"{self.condition_number:.3g}, {self.n_iter} iterations ({self.method}), "
            f"converged {self.converged}"
        )
        return "\n".join(lines)


def _problem(system, unbalances, measurement: Measurement, which, batch_size):
    if not isinstance(measurement, Measurement):
        raise ValueError("measurement: give a jaxrotor.design.fit.Measurement.")
    unbalances = check_unbalances(system, unbalances)
    keys, _ = objectives.probe_keys(system, measurement.probes)
    speeds = objectives.check_speeds(system, measurement.speeds)
    values = jnp.asarray(measurement.values, dtype=jnp.complex128)
    n_h = len(system.shafts)
    want = (speeds.shape[0], n_h, len(keys), 2)
    if values.shape != want:
        raise ValueError(
            f"measurement.values: shape {values.shape}, expected {want} "
            f"(speeds, harmonics = shafts, probes, [u, v])."
        )
    sigma = np.broadcast_to(np.asarray(measurement.sigma, dtype=np.float64), want)
    if not np.all(sigma > 0) or not np.all(np.isfinite(sigma)):
        raise ValueError("measurement.sigma: every standard deviation must be finite and > 0.")
    params = select(system, unbalances, which)
    leaves, treedef = jax.tree_util.tree_flatten((system, unbalances))
    leaves = [jnp.asarray(x, dtype=jnp.float64) for x in leaves]
    sel = tuple((p.leaf, p.index) for p in params)
    return dict(
        leaves=leaves,
        speeds=speeds,
        values=values,
        inv_sigma=jnp.asarray(1.0 / sigma),
        treedef=treedef,
        sel=sel,
        probes=keys,
        batch_size=objectives.batch_size_for(system, speeds.shape[0], batch_size),
    ), params


def _init_state(n: int, lam: float, lr: float) -> _State:
    z = jnp.zeros(n)
    opt = _ADAM.init(z)
    opt.hyperparams["learning_rate"] = _f64(lr)
    return _State(
        z,
        _f64(jnp.inf),
        jnp.zeros(1),
        jnp.zeros((1, n)),
        _f64(lam),
        z,
        opt,
        jnp.asarray(False),
        _f64(jnp.inf),
        _f64(jnp.inf),
    )


def _f64(x) -> jax.Array:
    """A strongly typed float64 scalar (a weakly typed one would give the step a new cache
    entry, i.e. a recompilation, once its outputs come back strongly typed)."""
    return jnp.asarray(x, dtype=jnp.float64)


def _shape_state(state: _State, m: int, n: int) -> _State:
    return state._replace(r=jnp.zeros(m), J=jnp.zeros((m, n)))


def identifiability(
    system: System,
    unbalances,
    measurement: Measurement,
    which,
    *,
    max_log_std: float = 0.5,
    rcond: float = 1e-10,
    batch_size: int | None = None,
) -> Identifiability:
    """Would these measurements determine the selected parameters? (design check, no fit)

    Evaluates the weighted Jacobian at the given model (the nominal parameters) with the
    compiled fit step and analyses it as :func:`fit` does at its solution.
    """
    prob, params = _problem(system, unbalances, measurement, which, batch_size)
    m = 2 * int(np.prod(prob["values"].shape))
    state = _shape_state(_init_state(len(params), 1e-2, 0.05), m, len(params))
    state = _step(state, jnp.asarray(True), _f64(jnp.inf), _f64(jnp.inf), *_args(prob))
    return _analyse(
        np.asarray(state.J),
        [p.name for p in params],
        params,
        scale=1.0,
        max_log_std=max_log_std,
        rcond=rcond,
    )


def _args(prob) -> tuple:
    return (
        prob["leaves"],
        prob["speeds"],
        prob["values"],
        prob["inv_sigma"],
        prob["treedef"],
        prob["sel"],
        prob["probes"],
        prob["batch_size"],
    )


def _run_stage(
    state: _State,
    is_lm: bool,
    robust: float,
    bound: float,
    args,
    max_iter: int,
    ftol: float,
    xtol: float,
    history: list,
) -> tuple[_State, bool, int]:
    """Iterate the compiled step from ``state.theta`` (re-evaluated) until converged."""
    state = state._replace(
        cost=_f64(jnp.inf), trial=state.theta, lam=_f64(1e-2), accepted=jnp.asarray(False)
    )
    flag, c, b = jnp.asarray(is_lm), _f64(robust), _f64(bound)
    for it in range(1, max_iter + 1):
        prev = float(state.cost)
        state = _step(state, flag, c, b, *args)
        cost = float(state.cost)
        history.append(cost)
        if not math.isfinite(cost):
            raise objectives.SingularResponseError(
                "fit: the model response is not finite at the starting parameters (a singular "
                "dynamic stiffness on the speed grid, or a bearing table that does not cover "
                "the speeds)."
            )
        if not is_lm:
            continue
        if float(state.predicted) <= ftol * cost:
            return state, True, it  # not even a full Gauss-Newton step would lower the cost
        if bool(state.accepted) and math.isfinite(prev):
            if (prev - cost) <= ftol * cost or float(state.step_norm) < xtol:
                return state, True, it
        if float(state.lam) > 1e10:
            return state, False, it  # every step rejected
    if is_lm:
        return state, False, max_iter
    # Adam: converged when a Gauss-Newton step from the best point would gain < 1e-6 relative.
    return state, float(state.predicted) <= 1e-6 * float(state.cost), max_iter


def fit(
    system: System,
    unbalances,
    measurement: Measurement,
    which: Sequence[str] | str | Callable[[Parameter], bool],
    *,
    method: str = "lm",
    robust: float | None = 3.0,
    max_change: float = 100.0,
    max_iter: int | None = None,
    ftol: float = 1e-10,
    xtol: float = 1e-8,
    learning_rate: float = 0.05,
    max_log_std: float = 0.5,
    rcond: float = 1e-10,
    scale_covariance: bool = False,
    on_unidentifiable: str = "raise",
    batch_size: int | None = None,
) -> FitResult:
    """Fit the selected parameters to measured complex amplitudes (see the module docstring).

    Args:
      system, unbalances: the starting model (``theta = 0``); unselected leaves stay fixed.
      measurement: ``Measurement`` (e.g. from :func:`synthetic_measurement`).
      which: glob patterns on parameter names (``"gears[0].stiffness"``, ``"bearings[*].kxx"``
        ...) or a predicate on ``jaxrotor.design.sensitivity.Parameter``.
      method: ``"lm"`` (Levenberg-Marquardt, default) or ``"adam"`` (optax).
      robust: Cauchy scale (in units of sigma) of a first, robust stage; ``None`` skips it. A
        lightly damped resonance that the starting model puts at the wrong speed gives a few
        huge residuals whose least-squares landscape has local minima; the Cauchy loss
        ``c^2/2 ln(1 + r^2/c^2)`` discounts them, the rest of the data pull the parameters into
        the basin, and a final least-squares stage (always run) gives the maximum-likelihood
        estimate and its covariance.
      max_change: each parameter is searched within ``[p0 / max_change, p0 max_change]`` (a box
        in ``theta``). A parameter that ends on the edge is reported as not identifiable: the
        data pull it without limit (e.g. a mesh stiffness heading for a rigid mesh), and far
        outside a physical range the solve also loses accuracy.
      max_iter: iteration limit per stage (default 50 for LM, 500 for Adam).
      ftol, xtol: LM stops when a full Gauss-Newton step would lower the cost by less than
        ``ftol`` relative, or an accepted step lowered it by less than that or changed every
        ``theta`` by less than ``xtol``.
      learning_rate: Adam's step size in ``theta`` (relative change per step). Adam runs
        ``max_iter`` steps per stage and counts as converged if a Gauss-Newton step from its best
        point would lower the cost by less than 1e-6 relative.
      max_log_std, rcond: identifiability thresholds (see ``Identifiability``).
      scale_covariance: multiply the covariance by ``chi2_reduced`` (unknown noise level).
      on_unidentifiable: ``"raise"`` (``IdentifiabilityError``) or ``"flag"`` (return the
        result with ``identifiable`` False entries and the ``message``).

    Returns ``FitResult``. One compiled step serves both methods, both stages and every
    starting point of the same problem shape; each iteration costs one sweep with ``n``
    forward-mode tangents.
    """
    if method not in ("lm", "adam"):
        raise ValueError(f"fit: method must be 'lm' or 'adam', got {method!r}.")
    if on_unidentifiable not in ("raise", "flag"):
        raise ValueError(
            f"fit: on_unidentifiable must be 'raise' or 'flag', got " f"{on_unidentifiable!r}."
        )
    if robust is not None and not robust > 0:
        raise ValueError(
            f"fit: robust must be a Cauchy scale > 0 (in sigmas) or None, got " f"{robust!r}."
        )
    if not max_change > 1:
        raise ValueError(f"fit: max_change must be > 1 (a factor), got {max_change!r}.")
    if max_iter is None:
        max_iter = 50 if method == "lm" else 500
    bound = math.log(max_change)
    prob, params = _problem(system, unbalances, measurement, which, batch_size)
    n = len(params)
    m = 2 * int(np.prod(prob["values"].shape))
    state = _shape_state(_init_state(n, 1e-2, learning_rate), m, n)
    history: list[float] = []
    n_iter = 0
    for c in ([robust] if robust is not None else []) + [math.inf]:
        state, converged, k = _run_stage(
            state, method == "lm", c, bound, _args(prob), max_iter, ftol, xtol, history
        )
        n_iter += k
    theta = np.asarray(state.theta)
    fitted = _apply(prob["leaves"], prob["treedef"], prob["sel"], jnp.asarray(theta))
    chi2 = 2.0 * float(state.cost) / max(m - n, 1)
    ident = _analyse(
        np.asarray(state.J),
        [p.name for p in params],
        params,
        scale=chi2 if scale_covariance else 1.0,
        max_log_std=max_log_std,
        rcond=rcond,
        theta=theta,
        bound=bound,
    )
    initial = np.array([p.value for p in params])
    result = FitResult(
        fitted[0],
        tuple(fitted[1]),
        ident.names,
        initial,
        initial * np.exp(theta),
        ident.log_std,
        ident.correlation,
        ident.condition_number,
        ident.identifiable,
        ident.message,
        float(state.cost),
        chi2,
        n_iter,
        converged,
        method,
        np.asarray(history),
    )
    if ident.message and on_unidentifiable == "raise":
        raise IdentifiabilityError("fit: " + ident.message, result)
    if not converged:
        warnings.warn(
            f"fit: {method} did not converge within {max_iter} iterations (final "
            f"stage); raise max_iter or start closer. The result is returned with "
            f"converged=False.",
            RuntimeWarning,
            stacklevel=2,
        )
    return result
