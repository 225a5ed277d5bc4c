"""The compiled optimisation step shared by Levenberg-Marquardt and Adam, the fit problem it
works on, and the loop of one stage (robust or least squares) around it."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax
from jax.typing import ArrayLike

from ... import _xla, solve
from ...analysis.harmonic import SingularResponseError, check_unbalances
from ...model.components import Unbalance
from ...model.system import System
from .. import objectives
from ..sensitivity import Parameter
from .measurement import Measurement, predict_unjitted
from .selection import apply_theta, select


class StepState(NamedTuple):
    """The optimiser's state between compiled steps (every field a JAX array, or a tracer
    inside ``fit_step``)."""

    theta: jax.Array  # accepted (LM) / best (Adam) parameters
    cost: jax.Array
    r: jax.Array
    J: jax.Array
    lam: jax.Array
    trial: jax.Array  # where the next step evaluates
    opt: optax.OptState  # optax state (Adam)
    accepted: jax.Array
    step_norm: jax.Array
    predicted: jax.Array  # cost decrease a full Gauss-Newton step from theta would give


class Problem(NamedTuple):
    """A fit's data in the form ``fit_step`` takes (``step_args``): the model's leaves and
    structure, the measurement as arrays, and the static selection and layout."""

    leaves: list[jax.Array]
    speeds: jax.Array
    values: jax.Array
    inv_sigma: jax.Array
    treedef: jax.tree_util.PyTreeDef
    sel: tuple[tuple[int, tuple[int, ...]], ...]
    probes: tuple[tuple[str, int], ...]
    batch_size: int


ADAM = optax.inject_hyperparams(optax.adam)(learning_rate=0.05)


# called once per iteration, its Jacobian sweep run many times: run-time bound (jaxrotor._xla)
@_xla.jit_hot(static_argnames=("treedef", "sel", "probes", "batch_size"))
def fit_step(
    state: StepState,
    is_lm: jax.Array,
    robust: jax.Array,
    bound: jax.Array,
    leaves: Sequence[jax.Array],
    speeds: jax.Array,
    values: jax.Array,
    inv_sigma: jax.Array,
    treedef: jax.tree_util.PyTreeDef,
    sel: tuple[tuple[int, tuple[int, ...]], ...],
    probes: tuple[tuple[str, int], ...],
    batch_size: int,
) -> StepState:
    """One optimisation step: residuals and Jacobian at ``state.trial``, then LM or Adam.

    ``robust``: Cauchy scale c (in units of sigma) or inf for least squares. With c finite the
    cost is ``sum c^2/2 ln(1 + r^2/c^2)`` and the step is the iteratively reweighted
    Gauss-Newton one: ``r, J`` scaled by ``sqrt(w)``, ``w = 1/(1 + r^2/c^2)``. Trial points are
    projected onto the box ``|theta| <= bound``.
    """

    def residuals(theta):
        system, unbalances = apply_theta(leaves, treedef, sel, theta)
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
    lm = StepState(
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
    updates, opt = ADAM.update(J.T @ r, state.opt, state.trial)
    adam = StepState(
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


def build_problem(
    system: System,
    unbalances: Sequence[Unbalance],
    measurement: Measurement,
    which: Sequence[str] | str | Callable[[Parameter], bool],
    batch_size: int | None,
) -> tuple[Problem, tuple[Parameter, ...]]:
    if not isinstance(measurement, Measurement):
        raise ValueError("measurement: give a jaxrotor.design.fit.Measurement.")
    unbalances = check_unbalances(system, unbalances)
    keys, _ = solve.probe_keys(system, measurement.probes)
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
    return Problem(
        leaves=leaves,
        speeds=speeds,
        values=values,
        inv_sigma=jnp.asarray(1.0 / sigma),
        treedef=treedef,
        sel=sel,
        probes=keys,
        batch_size=objectives.batch_size_for(system, speeds.shape[0], batch_size),
    ), params


def init_state(n: int, lam: float, lr: float) -> StepState:
    z = jnp.zeros(n)
    opt = ADAM.init(z)
    opt.hyperparams["learning_rate"] = f64(lr)
    return StepState(
        z,
        f64(jnp.inf),
        jnp.zeros(1),
        jnp.zeros((1, n)),
        f64(lam),
        z,
        opt,
        jnp.asarray(False),
        f64(jnp.inf),
        f64(jnp.inf),
    )


def f64(x: ArrayLike) -> jax.Array:
    """A strongly typed float64 scalar (a weakly typed one would give the step a new cache
    entry, i.e. a recompilation, once its outputs come back strongly typed)."""
    return jnp.asarray(x, dtype=jnp.float64)


def shape_state(state: StepState, m: int, n: int) -> StepState:
    return state._replace(r=jnp.zeros(m), J=jnp.zeros((m, n)))


def step_args(prob: Problem) -> tuple:
    """``fit_step``'s data arguments, in its order (the fields of ``Problem``)."""
    return tuple(prob)


def run_stage(
    state: StepState,
    is_lm: bool,
    robust: float,
    bound: float,
    args: tuple,
    max_iter: int,
    ftol: float,
    xtol: float,
    history: list[float],
) -> tuple[StepState, bool, int]:
    """Iterate the compiled step from ``state.theta`` (re-evaluated) until converged."""
    state = state._replace(
        cost=f64(jnp.inf), trial=state.theta, lam=f64(1e-2), accepted=jnp.asarray(False)
    )
    flag, c, b = jnp.asarray(is_lm), f64(robust), f64(bound)
    for it in range(1, max_iter + 1):
        prev = float(state.cost)
        state = fit_step(state, flag, c, b, *args)
        cost = float(state.cost)
        history.append(cost)
        if not math.isfinite(cost):
            raise SingularResponseError(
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
