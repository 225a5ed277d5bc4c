r"""Implicit time-integration schemes of the Newmark family, their accuracy, and the step rule.

Both schemes advance ``M q'' + C q' + K q = f(t)`` from ``(d_n, v_n, a_n)`` at ``t_n`` to
``t_{n+1} = t_n + h`` with the Newmark updates::

    d_{n+1} = d_n + h v_n + h^2 ((1/2 - beta) a_n + beta a_{n+1})
    v_{n+1} = v_n + h ((1 - gamma) a_n + gamma a_{n+1})

and the equation of motion imposed at the intermediate times of the generalised-alpha method
(Chung & Hulbert, "A time integration algorithm for structural dynamics with improved numerical
dissipation: the generalized-alpha method", J. Appl. Mech. 60 (1993) 371-375, Eqs. 3-5)::

    M a_{n+1-alpha_m} + [C v + K d - f]_{n+1-alpha_f} = 0,
    x_{n+1-alpha} = (1 - alpha) x_{n+1} + alpha x_n.

The force and, for time-varying matrices, the products ``C(t) v`` and ``K(t) d`` are all
interpolated between ``t_n`` and ``t_{n+1}`` with the same weights (Erlicher, Bonaventura &
Bursi, "The analysis of the generalized-alpha method for non-linear dynamic problems", Comput.
Mech. 28 (2002) 83-104, take the internal forces this way): then a constant-coefficient forced
response has no force-phase error (evaluating ``f`` at ``t_n + (1 - alpha_f) h`` instead adds
``alpha_f (1 - alpha_f) (w h)^2 / 2`` to the response, 1 % at ``w h = 0.3``).

* ``Newmark()``: the average-acceleration (trapezoidal) rule, ``alpha_m = alpha_f = 0``,
  ``beta = 1/4``, ``gamma = 1/2``. Unconditionally stable, second order, no numerical damping:
  for a linear system it is the trapezoidal rule on the first-order form, so it conserves every
  quadratic invariant (the energy ``v^T M v / 2 + d^T K d / 2`` of an undamped system with a skew
  gyroscopic matrix) exactly, up to rounding.
* ``GeneralizedAlpha(rho_inf)``: ``alpha_m = (2 rho_inf - 1) / (rho_inf + 1)``, ``alpha_f =
  rho_inf / (rho_inf + 1)``, ``gamma = 1/2 - alpha_m + alpha_f``, ``beta = (1 - alpha_m +
  alpha_f)^2 / 4`` (Chung & Hulbert Eqs. 17, 25, 26): unconditionally stable, second order, and
  the spectral radius falls to ``rho_inf`` (0 <= rho_inf <= 1) as ``omega h -> infinity``, so the
  unresolved modes of a finite-element model (stiff bearings on small masses, near-massless
  nodes) are damped out while the resolved ones keep almost all their amplitude.

Accuracy and the step rule. Both schemes shift the frequency of a free mode: a mode of
frequency ``omega`` oscillates at ``omega_bar`` with the relative period error
``omega / omega_bar - 1`` (trapezoidal: ``omega_bar h = 2 arctan(omega h / 2)``, error
``(omega h)^2 / 12`` to leading order). ``step_size(scheme, max_frequency, period_error)``
returns the largest step whose period error at ``max_frequency`` is ``period_error``, computed
from the scheme's amplification matrix (``period_error_at``, by bisection), so every retained
frequency ``<= max_frequency`` is reproduced with a relative period error ``<= period_error``:

    h = x* / omega_max,    x* = omega h where the period error equals the tolerance
    (Newmark: x* ~ sqrt(12 tol); tol = 1e-3 gives x* = 0.1095, i.e. 57 steps per period).

A steady forced response is off by as little: the scheme's steady state under ``F e^{i w t}``
is the exact response of the same matrices at a slightly warped frequency
(``steady_state_factors``; the trapezoidal rule's is ``(2/h) tan(w h / 2)``, Tustin's warping).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from jax.typing import ArrayLike


@dataclasses.dataclass(frozen=True)
class Scheme:
    """The four parameters of a Newmark-family scheme (static: part of the compiled program)."""

    name: str
    alpha_m: float
    alpha_f: float
    beta: float
    gamma: float

    def coefficients(self, h: ArrayLike) -> tuple[ArrayLike, ArrayLike, float]:
        """``(m0, c0, k0)`` of the effective matrix ``A = m0 M + c0 C + k0 K`` that multiplies the
        displacement increment ``d_{n+1} - d_n`` (``h`` may be traced)."""
        m0 = (1.0 - self.alpha_m) / (self.beta * h * h)
        c0 = (1.0 - self.alpha_f) * self.gamma / (self.beta * h)
        return m0, c0, 1.0 - self.alpha_f


def Newmark() -> Scheme:  # noqa: N802 (a scheme constructor, named like a class)
    """The average-acceleration (trapezoidal) Newmark rule: beta = 1/4, gamma = 1/2."""
    return Scheme("newmark", 0.0, 0.0, 0.25, 0.5)


def GeneralizedAlpha(rho_inf: float = 0.9) -> Scheme:  # noqa: N802
    """Chung & Hulbert's generalised-alpha scheme with high-frequency spectral radius
    ``rho_inf`` (0 <= rho_inf <= 1; 1 is non-dissipative, 0 annihilates the highest modes in one
    step). Default 0.9: resolved modes lose little (algorithmic damping ratio ~1e-7 at 57 steps
    per period: it is third order in ``omega h``), unresolved ones decay by 10 % per step."""
    rho = float(rho_inf)
    if not (0.0 <= rho <= 1.0) or not math.isfinite(rho):
        raise ValueError(
            f"GeneralizedAlpha: rho_inf must be between 0 and 1 (the spectral radius at "
            f"infinite frequency), got {rho_inf!r}."
        )
    am = (2.0 * rho - 1.0) / (rho + 1.0)
    af = rho / (rho + 1.0)
    gamma = 0.5 - am + af
    beta = 0.25 * (1.0 - am + af) ** 2
    return Scheme(f"generalized-alpha(rho_inf={rho:g})", am, af, beta, gamma)


def check_scheme(scheme: Scheme, owner: str) -> Scheme:
    if not isinstance(scheme, Scheme):
        raise ValueError(
            f"{owner}: scheme must be transient.Newmark() or transient.GeneralizedAlpha(rho_inf), "
            f"got {scheme!r}."
        )
    return scheme


def amplification(scheme: Scheme, omega_h: float, zeta: float = 0.0) -> np.ndarray:
    """The 3 x 3 amplification matrix of ``(d, h v, h^2 a)`` for ``q'' + 2 zeta w q' + w^2 q = 0``
    with ``w h = omega_h`` (numpy): ``x_{n+1} = A x_n``."""
    am, af, b, g = scheme.alpha_m, scheme.alpha_f, scheme.beta, scheme.gamma
    k, c = omega_h**2, 2.0 * zeta * omega_h  # in units of h: K h^2, C h
    # unknowns y = (d1, h v1, h^2 a1); equations: equilibrium, displacement and velocity updates
    lhs = np.array([[(1 - af) * k, (1 - af) * c, 1 - am], [1.0, 0.0, -b], [0.0, 1.0, -g]])
    rhs = np.array([[-af * k, -af * c, -am], [1.0, 1.0, 0.5 - b], [0.0, 1.0, 1.0 - g]])
    return np.linalg.solve(lhs, rhs)


def _principal(scheme: Scheme, omega_h: float, zeta: float = 0.0) -> complex:
    """The principal (oscillating) root ``rho e^{i omega_bar h}``, ``Im >= 0``: of the three
    roots, the pair with the largest imaginary part (the third, spurious root is real)."""
    lam = np.linalg.eigvals(amplification(scheme, omega_h, zeta))
    top = lam[np.argmax(np.abs(lam.imag))]
    return complex(top.real, abs(top.imag))


def period_error_at(scheme: Scheme, omega_h: float) -> float:
    """Relative period error ``omega / omega_bar - 1`` of an undamped mode with ``omega h =
    omega_h`` (``omega_bar h`` = the argument of the principal eigenvalue of ``amplification``)."""
    if omega_h <= 0:
        return 0.0
    lam = _principal(scheme, omega_h)
    return omega_h / math.atan2(lam.imag, lam.real) - 1.0


def damping_ratio_at(scheme: Scheme, omega_h: float) -> float:
    """Algorithmic damping ratio ``-ln|lambda| / arg(lambda)`` of an undamped mode with ``omega h
    = omega_h`` (0 for Newmark and for ``rho_inf = 1``)."""
    if omega_h <= 0:
        return 0.0
    lam = _principal(scheme, omega_h)
    return -math.log(abs(lam)) / math.atan2(lam.imag, lam.real)


def max_omega_h(scheme: Scheme, period_error: float) -> float:
    """The ``omega h`` at which the relative period error of ``scheme`` equals ``period_error``
    (bisection on ``period_error_at``, monotone on (0, 2)), to 1e-12 relative."""
    if not (0.0 < period_error < 0.1):
        raise ValueError(
            f"period_error must be in (0, 0.1) (a relative period error; 1e-3 is the default), "
            f"got {period_error!r}."
        )
    lo, hi = 0.0, 2.0
    while hi - lo > 1e-12 * hi:
        mid = 0.5 * (lo + hi)
        if period_error_at(scheme, mid) > period_error:
            hi = mid
        else:
            lo = mid
    return lo


def step_size(scheme: Scheme, max_frequency: float, period_error: float = 1e-3) -> float:
    """The accuracy rule: the largest step ``h`` (s) at which every frequency up to
    ``max_frequency`` (rad/s) keeps a relative period error ``<= period_error``:
    ``h = max_omega_h(scheme, period_error) / max_frequency``.

    Example (Newmark: ``omega h = sqrt(12 tol)`` to leading order, 57 steps per period at 1e-3):
      >>> import math
      >>> from jaxrotor.analysis.transient import Newmark, step_size
      >>> h = step_size(Newmark(), 2 * math.pi * 100.0, 1e-3)   # up to 100 Hz
      >>> round(h * 1e6, 2), round(1 / (100.0 * h), 1)           # us, steps per period
      (174.42, 57.3)
    """
    if not (max_frequency > 0 and math.isfinite(max_frequency)):
        raise ValueError(
            f"max_frequency must be a positive frequency (rad/s), got {max_frequency}."
        )
    return max_omega_h(scheme, period_error) / max_frequency


def steady_state_factors(scheme: Scheme, w: float, h: float) -> tuple[complex, complex]:
    """The scheme's exact steady state under the force ``F e^{i w t}`` (constant matrices).

    With ``d_n = D z^n``, ``z = e^{i w h}``, the scheme gives ``(K + s_v C + s_a M) D = F``;
    this returns ``(s_a, s_v)``, which tend to ``(-w^2, i w)`` as ``h -> 0`` (the continuous
    dynamic stiffness ``K - w^2 M + i w C``). For Newmark ``s_v = i w_t`` and ``s_a = -w_t^2``
    with Tustin's ``w_t = (2/h) tan(w h / 2)``. Derivation: the updates give ``A = s D``,
    ``V = r D`` with ``s = (z - 1) / (h^2 (beta z + 1/2 - beta + ((1 - gamma) + gamma z) /
    (z - 1)))`` and ``r = h ((1 - gamma) + gamma z) s / (z - 1)``; the equilibrium at
    ``n + 1 - alpha`` multiplies M by ``mu_m = (1 - alpha_m) z + alpha_m`` and C, K and the
    (interpolated) force by ``mu_f = (1 - alpha_f) z + alpha_f``, which cancels.
    """
    am, af, b, g = scheme.alpha_m, scheme.alpha_f, scheme.beta, scheme.gamma
    z = complex(math.cos(w * h), math.sin(w * h))
    vel = (1.0 - g) + g * z
    s = (z - 1.0) / (h * h * (b * z + 0.5 - b + vel / (z - 1.0)))
    r = h * vel * s / (z - 1.0)
    mu_m, mu_f = (1.0 - am) * z + am, (1.0 - af) * z + af
    return s * mu_m / mu_f, r
