r"""Fitting a fluid-film bearing's geometry to given stiffness and damping coefficients.

The problem of issue 13, item 6: a drawing-less bearing known only by its 8 coefficients at one
or more speeds (the seed paper's Table 2, at the rated speed), and the static load it carries
(``jaxrotor.analysis.statics``). Which geometry of a given type (clearance, length, viscosity,
...) gives those coefficients? Then the bearing can be evaluated at every other speed.

Model. ``K(p), C(p)`` of ``jaxrotor.elements.fluid_film_bearing.film_state`` (the film's
equilibrium under the load at the speed, the coefficients by exact differentiation, in the
global frame of a shaft spinning in the sense ``spin``). Residuals, per speed, relative to the
size of each target matrix (so that a small cross term is not fitted to a relative accuracy the
data cannot have, and stiffness and damping weigh alike)::

    r = [vec(K(p) - K*) / |K*|_F, vec(C(p) - C*) / |C*|_F]      (8 per speed)

Parameters in log space, ``p = p0 exp(theta)`` (relative steps), each within ``[p0 /
max_change, p0 max_change]``. Levenberg-Marquardt with Marquardt's scaling (Nocedal & Wright,
*Numerical Optimization*, 2nd ed., 2006, sec. 10.3) on ``J = dr/dtheta`` by forward-mode
differentiation of the whole chain (the equilibrium's Newton solve is implicitly
differentiated): exact Jacobians, no finite differences. One compiled program per geometry
structure evaluates ``(r, J)``.

Identifiability (``jaxrotor.design.fit.identify.analyse``): from the singular values of ``J`` at
the solution; with the residual's own size as the noise level (``sigma^2 = |r|^2 / (m - n)``,
the misfit the model cannot remove), ``log_std`` is the standard error of ``ln p``. A
combination the 8 coefficients do not fix (e.g. the viscosity and the clearance enter a plain
journal's coefficients partly through the Sommerfeld number ``mu N L D (R/c)^2 / W``) shows as a
small singular value and a large correlation.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..._validate import FieldError
from ...elements.fluid_film_bearing import film_state
from ..sensitivity import Parameter
from .identify import Identifiability, analyse

#: The coefficient names, in the order of the residual vector (per speed).
COEFFICIENTS = ("kxx", "kxy", "kyx", "kyy", "cxx", "cxy", "cyx", "cyy")


class GeometryFit(NamedTuple):
    """The result of ``fit_geometry``.

    Attributes:
      geometry: the fitted geometry (same type as the start).
      names: the fitted fields.
      values: (n,) their fitted values (SI).
      K, C: (n_speeds, 2, 2) the fitted bearing's coefficients (global frame).
      relative_residual: (n_speeds, 8) ``(model - target) / |target|`` per coefficient
        (``COEFFICIENTS`` order; NaN where the target is 0).
      normwise_residual: (n_speeds, 2) ``|K - K*|_F / |K*|_F`` and the same for C.
      eccentricity: (n_speeds,) the journal's eccentricity ratio at each speed.
      cost: final ``|r|^2 / 2``; iterations: LM iterations; converged: the step criterion met.
      identifiability: ``Identifiability`` at the solution.
    """

    geometry: Any
    names: tuple[str, ...]
    values: np.ndarray
    K: np.ndarray
    C: np.ndarray
    relative_residual: np.ndarray
    normwise_residual: np.ndarray
    eccentricity: np.ndarray
    cost: float
    iterations: int
    converged: bool
    identifiability: Identifiability

    def table(self, label: str = "") -> str:
        """The fitted values and the residual per coefficient, as text."""
        rows = [f"{label} fitted: " + ", ".join(
            f"{n} = {v:.4g}" for n, v in zip(self.names, self.values, strict=True)
        )]  # fmt: skip
        for i in range(self.relative_residual.shape[0]):
            rows.append(
                "  residual (model / target - 1): "
                + " ".join(
                    f"{c} {100 * r:+.1f}%"
                    for c, r in zip(COEFFICIENTS, self.relative_residual[i], strict=True)
                )
                + f"; normwise K {100 * self.normwise_residual[i, 0]:.1f}%, C "
                f"{100 * self.normwise_residual[i, 1]:.1f}%; eccentricity "
                f"{self.eccentricity[i]:.3f}"
            )
        ident = self.identifiability
        rows.append(
            "  standard error of ln p (misfit as noise): "
            + ", ".join(f"{n} {s:.3g}" for n, s in zip(self.names, ident.log_std, strict=True))
            + f"; cond(J^T J) = {ident.condition_number:.3g}; identifiable: "
            + ("all" if bool(np.all(ident.identifiable)) else "NO")
        )
        return "\n".join(rows)


def _with(geometry: Any, names: Sequence[str], values: Any) -> Any:
    """A copy of ``geometry`` with the fields ``names`` set (traced values allowed)."""
    return dataclasses.replace(geometry, **dict(zip(names, values, strict=True)))


def _evaluate_impl(theta, p0, geometry, names, speeds, load, spin, targets):
    """``(r, J, K, C, eccentricity, converged)`` at ``theta`` (compiled per structure)."""
    k_t, c_t = targets
    nk = jnp.sqrt(jnp.sum(k_t**2, axis=(1, 2)))[:, None, None]
    nc = jnp.sqrt(jnp.sum(c_t**2, axis=(1, 2)))[:, None, None]

    def resid(th):
        g = _with(geometry, names, [p0[i] * jnp.exp(th[i]) for i in range(len(names))])
        st = jax.vmap(lambda w: film_state(g, w, load, spin))(speeds)
        r = jnp.concatenate(
            [((st.K - k_t) / nk).reshape(-1, 4), ((st.C - c_t) / nc).reshape(-1, 4)], axis=1
        )
        r = r.reshape(-1)
        return r, (r, st.K, st.C, st.eccentricity, st.converged)

    jac, aux = jax.jacfwd(resid, has_aux=True)(theta)  # one trace: the primal comes as aux
    return (aux[0], jac, *aux[1:])


_evaluate = jax.jit(_evaluate_impl, static_argnames=("names",))


def fit_geometry(
    geometry: Any,
    *,
    speeds: Any,
    load: Any,
    K: Any,
    C: Any,
    spin: float = 1.0,
    fit: Sequence[str] = ("clearance", "length", "viscosity"),
    max_change: float = 10.0,
    max_iter: int = 60,
    tol: float = 1e-10,
    rcond: float = 1e-8,
    max_log_std: float = 1.0,
) -> GeometryFit:
    """Fit the fields ``fit`` of ``geometry`` (a ``jaxrotor.bearings`` geometry) so that its
    coefficients at the journal ``speeds`` (rad/s, > 0) under the static ``load`` (N, (2,),
    on the journal, global) match ``K``, ``C`` ((n_speeds, 2, 2) or (2, 2); N/m, N s/m, global
    frame of a shaft spinning in the sense ``spin``); see the module docstring.

    Raises ``ValueError`` (naming the field) for a field that is not a scalar of the geometry, a
    zero target matrix, or a fit whose model has no equilibrium at the start.
    """
    owner = "fit_geometry"
    names = tuple(fit)
    if not names:
        raise FieldError(
            f"{owner}: field 'fit' is empty; name the geometry fields to fit.", field="fit"
        )
    for n in names:
        if not hasattr(geometry, n) or np.ndim(getattr(geometry, n)) != 0:
            raise FieldError(
                f"{owner}: field 'fit' names {n!r}, not a scalar field of "
                f"{type(geometry).__name__}.",
                field="fit",
            )
    w = np.atleast_1d(np.asarray(speeds, dtype=np.float64))
    if w.ndim != 1 or not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise FieldError(
            f"{owner}: field 'speeds' must be journal speeds > 0 (rad/s).", field="speeds"
        )
    k_t = np.broadcast_to(np.asarray(K, dtype=np.float64), (w.size, 2, 2))
    c_t = np.broadcast_to(np.asarray(C, dtype=np.float64), (w.size, 2, 2))
    for name, x in (("K", k_t), ("C", c_t)):
        if not np.all(np.isfinite(x)) or np.any(np.sum(x**2, axis=(1, 2)) == 0):
            raise FieldError(
                f"{owner}: field {name!r} must be finite, non-zero 2x2 matrices.", field=name
            )
    if not (max_change > 1):
        raise FieldError(
            f"{owner}: field 'max_change' must exceed 1, got {max_change}.", field="max_change"
        )
    p0 = np.array([float(getattr(geometry, n)) for n in names])
    bound = math.log(max_change)
    args = (
        jnp.asarray(p0),
        geometry,
        names,
        jnp.asarray(w),
        jnp.asarray(load, dtype=jnp.float64),
        jnp.asarray(float(spin)),
        (jnp.asarray(k_t), jnp.asarray(c_t)),
    )

    def evaluate(theta):
        out = _evaluate(jnp.asarray(theta), *args)
        return tuple(np.asarray(x) for x in out)

    theta = np.zeros(len(names))
    r, J, Km, Cm, ecc, ok = evaluate(theta)
    if not np.all(ok) or not np.all(np.isfinite(r)):
        raise FieldError(
            f"{owner}: the starting geometry has no film equilibrium under the load at every "
            f"speed (eccentricity {np.asarray(ecc).tolist()}); start from a geometry that "
            f"carries it (smaller clearance, larger length or viscosity).",
            field="geometry",
        )
    cost = 0.5 * float(r @ r)
    lam, it, converged = 1e-3, 0, False
    for it in range(1, max_iter + 1):  # noqa: B007
        g = J.T @ r
        H = J.T @ J
        d = np.diag(H).copy()
        d[d == 0] = 1.0
        accepted = False
        for _ in range(30):
            step = -np.linalg.solve(H + lam * np.diag(d), g)
            trial = np.clip(theta + step, -bound, bound)
            r1, J1, Km1, Cm1, ecc1, ok1 = evaluate(trial)
            c1 = 0.5 * float(r1 @ r1) if np.all(ok1) and np.all(np.isfinite(r1)) else math.inf
            if c1 < cost:
                accepted = True
                small = np.max(np.abs(trial - theta)) < tol or cost - c1 < tol * max(cost, 1e-300)
                theta, r, J, Km, Cm, ecc, cost = trial, r1, J1, Km1, Cm1, ecc1, c1
                lam = max(lam / 3.0, 1e-12)
                break
            lam *= 4.0
        if not accepted or small:
            converged = True
            break
    values = p0 * np.exp(theta)
    m, n = r.size, len(names)
    sigma2 = float(r @ r) / max(m - n, 1)
    params = [
        Parameter(nm, 0, (), float(v), f"geometry.{nm}", "log", float(v))
        for nm, v in zip(names, values, strict=True)
    ]
    ident = analyse(
        J,
        names,
        params,
        scale=sigma2,
        max_log_std=max_log_std,
        rcond=rcond,
        theta=theta,
        bound=bound,
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.concatenate(
            [
                (Km - k_t).reshape(-1, 4) / k_t.reshape(-1, 4),
                (Cm - c_t).reshape(-1, 4) / c_t.reshape(-1, 4),
            ],
            axis=1,
        )
    rel = np.where(
        np.concatenate([k_t.reshape(-1, 4), c_t.reshape(-1, 4)], axis=1) == 0, np.nan, rel
    )
    normwise = np.stack(
        [
            np.sqrt(np.sum((Km - k_t) ** 2, axis=(1, 2)) / np.sum(k_t**2, axis=(1, 2))),
            np.sqrt(np.sum((Cm - c_t) ** 2, axis=(1, 2)) / np.sum(c_t**2, axis=(1, 2))),
        ],
        axis=1,
    )
    return GeometryFit(
        _with(geometry, names, [float(v) for v in values]),
        names,
        values,
        Km,
        Cm,
        rel,
        normwise,
        np.asarray(ecc),
        cost,
        it,
        converged,
        ident,
    )
