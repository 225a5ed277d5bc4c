r"""Differentiable API margins: the first forward mode's log decrement at ``Q_A``, the
amplification factor and the separation margin of a critical speed, as functions of every
leaf of the model (bearing coefficients and tables, disk masses and inertias, shaft lengths and
diameters, material constants, the applied cross-coupling), with their gradients, and the
ranked table "what to change to pass".

* **Log decrement.** ``delta = -2 pi Re(lambda) / Im(lambda)`` of the pair of ``eigenpair``
  (the first forward mode at the MCS with the cross-coupling at ``Q_A``); its gradient is the
  first-order perturbation of the eigenvalue, ``d lambda = -psi^T dQ phi`` with the left
  eigenvector ``psi`` (``log_dec_gradient``): one reverse pass through the assembly for every
  leaf.
* **Amplification factor** of the response ``A(Omega; p)`` at a probe: the continuous peak
  ``Omega_c`` (``A'(Omega_c) = 0``) and half-power speeds ``Omega_1,2``
  (``A(Omega_i) = A(Omega_c)/sqrt(2)``) are refined by Newton's method (``A'``, ``A''`` from
  ``response.z_derivatives``) to ``XTOL``, and ``AF = Omega_c / (Omega_2 - Omega_1)``. By the
  implicit function theorem and the envelope theorem (``dA_c/dp = A_p(Omega_c)``)::

      dOmega_c/dp = -A'_p(Omega_c) / A''(Omega_c)
      dOmega_i/dp = -(A_p(Omega_i) - A_p(Omega_c)/sqrt(2)) / A'(Omega_i)

  computed as the gradient of the first-order surrogate
  ``Omega_c - A'(Omega_c; p)/A''*``, ``Omega_i - (A(Omega_i; p) - A(Omega_c; p)/sqrt(2))/A'*``
  (stars: values at the root, no gradient), whose value and first derivatives are those of
  the exact functions. The test unbalance is held fixed (a load case, not a design variable).
  Bearing tables are piecewise linear in speed: the derivative w.r.t. a table row is that of the
  segment the point lies in.
* **Separation margin**: ``actual - required`` (``standards.separation_margin`` and
  ``required_separation_margin``) of ``Omega_c`` on the shaft's own speed; its gradient
  through ``Omega_c`` and ``AF`` (0 where the required margin is capped or AF < 2.5).

The table ranks ``S = p_scale df/dp`` (the change of the quantity when the parameter changes by
100 % of its value, to first order; for a zero-valued parameter, of a reference value of its
family: ``jaxrotor.design.sensitivity.parameters``).
"""

from __future__ import annotations

import copy
import math
from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax
from jax.typing import ArrayLike

from ...assembly import assemble, assemble_unjitted, frequency_kinds
from ...model.system import System
from ..sensitivity import Parameter, flatten, parameters
from . import response

#: Newton stops when the step is below this (relative speed).
XTOL = 1e-13
MAX_ITER = 50
HALF = 1.0 / math.sqrt(2.0)


class Gradient(NamedTuple):
    """A margin, its value and its gradient (a pytree shaped like the system)."""

    label: str
    value: float
    system: System  #: d value / d leaf, shaped like the system


# ----------------------------------------------------------------------------- log decrement
@jax.jit
def _left_form_grad(system, speed, lam, phi, psi):
    """Gradient w.r.t. the system's leaves of ``[Re, Im] psi^T Q(lambda; p) phi`` with
    ``Q = lambda^2 M + lambda (C + G) + K`` assembled at ``speed`` (``lam``, ``phi``, ``psi``
    held fixed): the assembly's reverse pass alone."""

    def form(s):
        mats = assemble_unjitted(s, speed)
        q = lam * lam * mats.M + lam * (mats.C + mats.G) + mats.K
        v = psi @ (q @ phi)
        return jnp.stack([jnp.real(v), jnp.imag(v)])

    return jax.jacrev(form)(system)


def log_dec_gradient(
    system_cc: System, speed: float, lam0: complex, phi0: np.ndarray, solver: str, n_cc: int
) -> tuple[float, float, System]:
    """``(delta, backward error, d delta / d leaves)`` of the converged pair ``(lam0, phi0)``
    of ``system_cc`` (the system with the cross-coupling bearings at ``Q_A`` appended) at
    ``speed``: the first-order perturbation of a simple eigenvalue,
    ``d lambda = -psi^T dQ phi`` with the left eigenvector ``psi`` normalised by
    ``psi^T Q'(lambda) phi = 1`` (one dense bordered solve of ``eigenpair``'s Jacobian,
    transposed, on the host), and ``d delta = -2 pi (Re dlam Im lam - Re lam Im dlam) /
    Im(lam)^2``. ``solver`` and ``n_cc`` are not used (kept for the callers)."""
    del solver, n_cc
    mats = assemble(system_cc, speed)
    M, K = np.asarray(mats.M), np.asarray(mats.K)
    D = np.asarray(mats.C) + np.asarray(mats.G)
    lam, phi = complex(lam0), np.asarray(phi0, dtype=complex)
    q = lam * lam * M + lam * D + K
    n = phi.size
    jac = np.zeros((n + 1, n + 1), complex)
    jac[:n, :n] = q
    jac[:n, n] = (2.0 * lam * M + D) @ phi
    jac[n, :n] = np.conj(phi) / np.sum(np.abs(phi) ** 2)
    rhs = np.zeros(n + 1, complex)
    rhs[n] = 1.0
    psi = np.linalg.solve(jac.T, rhs)[:n]
    scale = (abs(lam) ** 2 * np.abs(M) + abs(lam) * np.abs(D) + np.abs(K)) @ np.abs(phi)
    err = float(np.max(np.abs(q @ phi)) / max(float(np.max(scale)), np.finfo(float).tiny))
    g = _left_form_grad(system_cc, jnp.asarray(speed), lam, jnp.asarray(phi), jnp.asarray(psi))
    re, im = lam.real, lam.imag

    def d_delta(x):
        d_re, d_im = -x[0], -x[1]  # d lambda = -psi^T dQ phi
        return -2.0 * np.pi * (d_re * im - re * d_im) / im**2

    grad = jax.tree_util.tree_map(lambda x: d_delta(np.asarray(x)), g)
    return float(-2.0 * np.pi * re / im), err, grad


# ----------------------------------------------------------------------------- AF and SM
@partial(jax.jit, static_argnames=("solver",))
def _derivs(system, force, ratio, speed, dofs, solver):
    obj = response.solve.solver_object(system, solver)
    z = response.z_derivatives(system, force, ratio, speed, obj)
    return tuple(x[0] for x in response.amplitude_derivatives(*z, dofs[None]))


def _newton(system, force, ratio, dofs, solver, speed, kind, target=0.0):
    """Host Newton on ``A' = 0`` (kind "peak") or ``A = target`` (kind "level")."""
    for _ in range(MAX_ITER):
        a, d1, d2 = (float(x) for x in _derivs(system, force, ratio, speed, dofs, solver))
        step = d1 / d2 if kind == "peak" else (a - target) / d1
        speed -= step
        if abs(step) <= XTOL * abs(speed):
            break
    else:
        raise ValueError(f"api617 sensitivity: Newton on the {kind} did not converge.")
    return speed


class AFPoints(NamedTuple):
    """The continuous peak and half-power points of one response curve (driver rad/s)."""

    critical: float
    lower: float
    upper: float
    peak: float  #: A at the peak (m p-p)
    d2_peak: float  #: A'' at the peak
    d1_lower: float  #: A' at the half-power points
    d1_upper: float

    @property
    def factor(self) -> float:
        return self.critical / (self.upper - self.lower)


#: Three driver speeds (rad/s): a peak and its two half-power points ``(N_c, N_1, N_2)``.
Speeds3 = tuple[float, float, float]


def af_points(
    system: System, force: ArrayLike, ratio: float, dofs: ArrayLike, solver: str, guess: Speeds3
) -> AFPoints:
    """Refine the peak and the half-power points from ``guess = (N_c, N_1, N_2)`` (driver
    speeds, e.g. the local-grid values of ``unbalance``)."""
    force, dofs = jnp.asarray(force), jnp.asarray(dofs)
    c = _newton(system, force, ratio, dofs, solver, guess[0], "peak")
    peak, _, d2c = (float(x) for x in _derivs(system, force, ratio, c, dofs, solver))
    lo = _newton(system, force, ratio, dofs, solver, guess[1], "level", HALF * peak)
    hi = _newton(system, force, ratio, dofs, solver, guess[2], "level", HALF * peak)
    d1l = float(_derivs(system, force, ratio, lo, dofs, solver)[1])
    d1h = float(_derivs(system, force, ratio, hi, dofs, solver)[1])
    return AFPoints(c, lo, hi, peak, d2c, d1l, d1h)


def _required(af, side):
    """``required_separation_margin`` in jnp (the branch of ``side`` is static)."""
    shape = 0.17 * (1.0 - 1.0 / (af - 1.5))
    cap = 0.16 if side == "below" else 0.26
    base = shape if side == "below" else 0.10 + shape
    return jnp.where(af < 2.5, 0.0, jnp.minimum(cap, base))


def _amp_dense(system, force, ratio, speed, dofs):
    """``A(speed)`` at one location by a dense solve (``jnp.linalg.solve``: differentiable to
    any order, which the mixed derivative ``A'_p`` needs)."""
    w = ratio * speed
    mats = assemble_unjitted(system, speed, frequency=w if frequency_kinds(system) else None)
    d = mats.K - w**2 * mats.M + 1j * w * (mats.C + mats.G)
    z = jnp.linalg.solve(d, (w**2 * force.astype(jnp.complex128))[:, None])[:, 0]
    return response.amplitude(z[dofs[None]])[0]


@jax.jit
def _af_sm_and_grad(system, force, ratio, dofs, pts, stars, bounds, side, req_side):
    """``[AF, SM margin]`` and their Jacobian w.r.t. the system; ``side`` (0 below, 1 above,
    2 inside) and ``req_side`` (0 below, 1 above) are traced: one compile for every case."""

    def f(s):
        c, lo, hi = pts
        d2c, d1l, d1h = stars
        # the three points in one loop (one trace of the assembly and the solve; a loop, not
        # a vmap: concurrent LAPACK LU calls can deadlock jaxlib 0.10's CPU thread pool)
        a, d1 = lax.map(
            lambda om: jax.jvp(lambda o: _amp_dense(s, force, ratio, o, dofs), (om,), (1.0,)),
            pts,
        )
        a_c, a_l, a_h, d1c = a[0], a[1], a[2], d1[0]
        c_p = c - d1c / d2c
        lo_p = lo - (a_l - HALF * a_c) / d1l
        hi_p = hi - (a_h - HALF * a_c) / d1h
        af = c_p / (hi_p - lo_p)
        n_c = ratio * c_p
        mos, mcs = bounds
        actual = jnp.where(side == 0, (mos - n_c) / n_c, (n_c - mcs) / mcs)
        actual = jnp.where(side == 2, 0.0, actual)
        req = jnp.where(req_side == 0, _required(af, "below"), _required(af, "above"))
        return jnp.stack([af, actual - req])

    return f(system), jax.jacrev(f)(system)


def af_sm_gradients(
    system: System,
    force: ArrayLike,
    ratio: float,
    dofs: ArrayLike,
    points: AFPoints,
    min_speed: float,
    max_speed: float,
) -> tuple[np.ndarray, tuple[System, System], str]:
    """``([AF, SM margin], [dAF/d leaves, dmargin/d leaves])`` at refined ``points`` (driver
    speeds; ``min_speed``, ``max_speed``: MAS and MCS on the probe shaft's scale)."""
    n_c = ratio * points.critical
    side = "below" if n_c < min_speed else ("above" if n_c > max_speed else "inside")
    req_side = (
        side if side != "inside" else ("below" if n_c - min_speed < max_speed - n_c else "above")
    )
    values, jac = _af_sm_and_grad(
        system,
        jnp.asarray(force),
        jnp.asarray(ratio),
        jnp.asarray(dofs),
        jnp.asarray([points.critical, points.lower, points.upper]),
        jnp.asarray([points.d2_peak, points.d1_lower, points.d1_upper]),
        jnp.asarray([min_speed, max_speed]),
        jnp.asarray(("below", "above", "inside").index(side)),
        jnp.asarray(("below", "above").index(req_side)),
    )
    values = np.asarray(values)
    af_grad = jax.tree_util.tree_map(lambda x: x[0], jac)
    sm_grad = jax.tree_util.tree_map(lambda x: x[1], jac)
    return values, (af_grad, sm_grad), side


def continuous_af(
    system: System, force: ArrayLike, ratio: float, dofs: ArrayLike, solver: str, guess: Speeds3
) -> float:
    """The continuous AF (``af_points(...).factor``), for finite-difference checks."""
    return af_points(system, force, ratio, dofs, solver, guess).factor


# ----------------------------------------------------------------------------- the table
class Ranked(NamedTuple):
    """One row of the sensitivity table."""

    quantity: str
    parameter: str
    where: str
    value: float  #: the parameter (SI)
    derivative: float  #: d quantity / d parameter (SI)
    sensitivity: float  #: scale x derivative (module docstring)


def ranked(gradients: list[Gradient], system: System, top: int = 8) -> list[Ranked]:
    """The ``top`` parameters of each gradient by ``|S|``."""
    params: tuple[Parameter, ...] = parameters(system, ())
    rows = []
    for g in gradients:
        d = flatten((g.system, ()), params)
        s = np.array([p.scale for p in params]) * d
        s = np.where(np.isfinite(s), s, 0.0)
        for j in np.argsort(-np.abs(s))[:top]:
            if s[j] == 0:
                continue
            p = params[j]
            rows.append(Ranked(g.label, p.name, p.where, p.value, float(d[j]), float(s[j])))
    return rows


def drop_cross_coupling(grad: System, n_cc: int) -> System:
    """A gradient of the system with ``n_cc`` cross-coupling bearings appended, without them
    (the shape of the model's system)."""
    out = copy.copy(grad)
    object.__setattr__(out, "bearings", tuple(grad.bearings[: len(grad.bearings) - n_cc]))
    return out


def cross_coupling_derivative(grad: System, system_cc: System, n_cc: int) -> float:
    """``d delta / d ln Q`` at ``Q_A``: the cross-coupling bearings scaled together."""
    total = 0.0
    for b, gb in zip(system_cc.bearings[-n_cc:], grad.bearings[-n_cc:], strict=True):
        total += float(b.kxy) * float(gb.kxy) + float(b.kyx) * float(gb.kyx)
    return total
