r"""Orbit coefficients -> exact radii, the paper's Eq. (26), time sampling, ellipse axes.

A node orbit with two (or K) unbalance harmonics is (Lee & Ha, Eqs. 9-10)

    q(t) = A p(th1) + B p(th2),   p(th) = [cos th, sin th]^T,   th_i = w_i t,

with ``A = [[a1, b1], [a2, b2]]`` and ``B = [[c1, d1], [c2, d2]]`` of shape ``(..., 2, 2)``
(row 0 = horizontal q1, row 1 = vertical q2; column 0 = cos, column 1 = sin coefficient).
All functions broadcast ``A`` against ``B`` over the leading axes, compute in float64, are
differentiable and jit/vmap-able. The compiled kernels are the phase search (one compile per
shape, reused under ``grad``) and the small differentiable evaluations; the radius functions
themselves are thin wrappers (wrap your pipeline in ``jax.jit`` as usual).

Exact radii (physics notes 3.1). The support function of the centred ellipse E_M = {M p} is
``h_M(u) = max_th u.(M p(th)) = |M^T u|``; for ``u = (cos phi, sin phi)``

    h_M(phi)^2 = p0 + p1 cos 2phi + p2 sin 2phi,   S = M M^T,
    p0 = (Sxx + Syy)/2,  p1 = (Sxx - Syy)/2,  p2 = Sxy.

* Max over independent phases (the torus): ``max |A p1 + B p2| = max_u max_th u.(A p1 + B p2)
  = max_phi [h_A(phi) + h_B(phi)]``, a 1-D, pi-periodic problem; the maximising phases are
  ``p(th_i*) = M_i^T u* / |M_i^T u*|`` (then ``q* = r u*``). K harmonics: ``max_phi sum_k h_k``.
* Min: ``E2 = -E2``, so ``min |x + y| = dist(E1, E2)``. Two centred ellipses cross (min 0) or
  are nested; for ``K1 in K2`` the gap is ``min_u (h_K2 - h_K1)`` (``K1 + tD in K2`` iff
  ``h_K1 + t <= h_K2``). Hence ``r_min = max(0, min(h_A - h_B), min(h_B - h_A))``.

Numerics: a grid of ``n_grid`` points on [0, pi), brackets where F' changes sign, then
safeguarded Newton (``rtsafe``, Press et al., Numerical Recipes 9.4) in the best brackets (all
of them for two harmonics, see ``_argmax_support``); the best candidate wins. Kinks of ``h``
(rank-deficient M) only occur at minima of ``h`` (support functions satisfy ``h + h'' >= 0``),
so brackets never lose a maximum of ``sum h`` to a kink, and bisection handles the kink minima
of the min problem. The value is ``F(stop_gradient(phi*))``: by Danskin's (envelope) theorem
its gradient is the gradient of the max. Square roots use a double-``where`` so that gradients
are finite (zero) at ``A = B = 0``.

References: Lee & Ha (JSV, about 2005) Eqs. (9)-(26) (seed paper); physics notes sections 3, 5;
Rao, Rotor Dynamics (major/minor axes of a one-frequency orbit).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
from jax import lax
from jax.typing import ArrayLike

Array = jax.Array


class OrbitExtremum(NamedTuple):
    """Maximum radius with its maximising direction and phases (all shape ``(...)``)."""

    radius: Array  #: r_max
    phi: Array  #: direction angle of q* = r u*, u* = (cos phi, sin phi)
    theta1: Array  #: phase th1* of harmonic 1 (atan2 of A^T u*)
    theta2: Array  #: phase th2* of harmonic 2 (atan2 of B^T u*)


class ClosedFormRadii(NamedTuple):
    """Eq. (26) of the paper. ``r_min`` is NaN exactly where ``r_min_real`` is False."""

    r_max: Array
    r_min: Array
    r_min_real: Array


class EllipseAxes(NamedTuple):
    """One-frequency orbit: semi-axes, major-axis angle in (-pi/2, pi/2], whirl (+1/-1/0)."""

    major: Array
    minor: Array
    angle: Array
    whirl: Array


# ----------------------------------------------------------------------------- helpers
def _coeffs(M, name: str) -> Array:
    """Float64 coefficient array of shape (..., 2, 2); ValueError otherwise (before tracing)."""
    M = jnp.asarray(M)
    if jnp.iscomplexobj(M):
        raise ValueError(f"{name}: orbit coefficients must be real (a = Re z, b = -Im z).")
    if M.dtype != jnp.float64:
        M = M.astype(jnp.float64)
    if M.ndim < 2 or M.shape[-2:] != (2, 2):
        raise ValueError(f"{name}: expected shape (..., 2, 2) [[a1, b1], [a2, b2]], got {M.shape}.")
    return M


def safe_sqrt(x: Array) -> Array:
    """sqrt(max(x, 0)) with a finite (zero) gradient at x <= 0 (double-where trick)."""
    pos = x > 0
    return jnp.where(pos, jnp.sqrt(jnp.where(pos, x, 1.0)), 0.0)


def _safe_div(n: Array, d: Array) -> Array:
    """n / d, and 0 where d == 0 (finite gradient)."""
    nz = d != 0
    return jnp.where(nz, n / jnp.where(nz, d, 1.0), 0.0)


def _support_vectors(Ms: Array, phi: Array) -> tuple[Array, Array, Array, Array]:
    """v = M_k^T u(phi) and v' = M_k^T u'(phi), u = (cos, sin), u' = (-sin, cos), as their
    components (v0, v1, v0', v1'), each (..., P, K), for Ms (..., K, 2, 2), phi (..., P).
    Written elementwise: the 2x2 products are too small for dot_general to pay off."""
    c, s = jnp.cos(phi)[..., None], jnp.sin(phi)[..., None]
    m00, m01 = Ms[..., None, :, 0, 0], Ms[..., None, :, 0, 1]
    m10, m11 = Ms[..., None, :, 1, 0], Ms[..., None, :, 1, 1]
    return m00 * c + m10 * s, m01 * c + m11 * s, m10 * c - m00 * s, m11 * c - m01 * s


def _support_sum(Ms: Array, w: Array, phi: Array) -> Array:
    """F(phi) = sum_k w_k |M_k^T u(phi)|; w (..., K), phi (..., P) -> (..., P). Differentiable."""
    v0, v1, _, _ = _support_vectors(Ms, phi)
    return jnp.sum(w[..., None, :] * safe_sqrt(v0 * v0 + v1 * v1), axis=-1)


def _support_derivs(Ms: Array, w: Array, phi: Array) -> tuple[Array, Array, Array]:
    """F, F', F'' of F = sum_k w_k h_k (search only, no gradient), h = |v|, v'' = -v:
    h' = v.v'/h,  h'' = (|v'|^2 - |v|^2)/h - (v.v')^2/h^3  (0 where h = 0)."""
    v0, v1, d0, d1 = _support_vectors(Ms, phi)
    g, vdv = v0 * v0 + v1 * v1, v0 * d0 + v1 * d1
    ih = jnp.where(g > 0, lax.rsqrt(g), 0.0)
    wk = w[..., None, :]
    h2 = (d0 * d0 + d1 * d1 - g) * ih - vdv * vdv * ih * ih * ih
    return tuple(jnp.sum(wk * x, axis=-1) for x in (g * ih, vdv * ih, h2))


def _argmax_support(Ms: Array, w: Array, n_grid: int, n_iter: int) -> Array:
    """Global maximiser phi* in [0, pi) of F = sum_k w_k h_k (no gradient flows through it).

    Grid phi_j = j pi/n_grid; every bracket [phi_j, phi_j+1] with F'(phi_j) > 0 >= F'(phi_j+1)
    holds a local maximum (F' jumps only upward at a kink of +h, and a kink of -h is itself a
    maximum). The m = max(4, 2K) valid brackets with the highest end values are refined. For
    K = 2 that is all of them: squaring F' = 0 gives g_A'^2 g_B = g_B'^2 g_A, a trigonometric
    polynomial of degree 3 in 2phi, so there are at most 3 smooth local maxima (unless it
    vanishes identically, as for h_A = h_B or two circles: then F is 0, 2h_A or constant), plus
    the kinks of -h (min mode).
    rtsafe: Newton if it stays in the bracket, F'' < 0 and the step at least halves, else
    bisection; the bracket shrinks on the sign of F'; a lane freezes once its step is below
    1e-15 rad (or F' = 0); at most n_iter steps. The best grid or refined point wins.
    """
    lead, m = Ms.shape[:-3], min(n_grid, max(4, 2 * Ms.shape[-3]))
    step = jnp.pi / n_grid
    grid = jnp.broadcast_to(jnp.arange(n_grid) * step, (*lead, n_grid))
    f_grid, d1_grid, _ = _support_derivs(Ms, w, grid)
    valid = (d1_grid > 0) & (jnp.roll(d1_grid, -1, axis=-1) <= 0)
    score = jnp.where(valid, jnp.maximum(f_grid, jnp.roll(f_grid, -1, axis=-1)), -jnp.inf)
    score, idx = lax.top_k(score, m)
    lo = jnp.take_along_axis(grid, idx, axis=-1)
    # start at x = lo with F'' = 0 as a placeholder: the first step is a bisection
    x, hi, d1 = lo, lo + step, jnp.take_along_axis(d1_grid, idx, axis=-1)
    zero = jnp.zeros_like(x)
    state = (0, x, lo, hi, zero + step, zero + step, d1, zero, score, ~jnp.isfinite(score))

    def cond(state):
        return (state[0] < n_iter) & ~jnp.all(state[-1])

    def body(state):
        it, x, lo, hi, dx, dxold, d1, d2, f, done = state
        newton = _safe_div(d1, d2)
        in_bracket = ((x - hi) * d2 - d1) * ((x - lo) * d2 - d1) < 0
        ok = in_bracket & (d2 < 0) & (jnp.abs(2.0 * d1) <= jnp.abs(dxold * d2))
        dx_new = jnp.where(ok, newton, 0.5 * (hi - lo))
        x_new = jnp.where(ok, x - newton, 0.5 * (lo + hi))
        f_new, d1_new, d2_new = _support_derivs(Ms, w, x_new)
        up = d1_new > 0
        lo, hi = jnp.where(up, x_new, lo), jnp.where(up, hi, x_new)
        keep = lambda a, b: jnp.where(done, a, b)  # noqa: E731
        x, f, dx, dxold = keep(x, x_new), keep(f, f_new), keep(dx, dx_new), keep(dxold, dx)
        d1, d2 = keep(d1, d1_new), keep(d2, d2_new)
        done = done | (jnp.abs(dx_new) <= 1e-15) | (d1_new == 0)
        return it + 1, x, lo, hi, dx, dxold, d1, d2, f, done

    _, x, *_, f, _ = lax.while_loop(cond, body, state)
    f = jnp.where(jnp.isfinite(score), f, -jnp.inf)
    cand, vals = jnp.concatenate([grid, x], axis=-1), jnp.concatenate([f_grid, f], axis=-1)
    phi = jnp.take_along_axis(cand, jnp.argmax(vals, axis=-1)[..., None], axis=-1)[..., 0]
    return jnp.mod(phi, jnp.pi)


def _validate_search(n_grid: int, n_iter: int) -> None:
    if not (isinstance(n_grid, int) and n_grid >= 8):
        raise ValueError(f"n_grid must be an int >= 8 (default 64), got {n_grid!r}.")
    if not (isinstance(n_iter, int) and n_iter >= 1):
        raise ValueError(f"n_iter must be an int >= 1 (default 40), got {n_iter!r}.")


def _problem(parts: tuple[Array, ...], mode: str) -> tuple[Array, Array]:
    """Stack the harmonics (one (..., K, 2, 2) array, or several (..., 2, 2) ones) and set the
    weights: mode "max" maximises sum_k h_k; "min" stacks the two problems max(h_B - h_A) and
    max(h_A - h_B) along a new axis (..., 2, K=2, 2, 2)."""
    if len(parts) == 1:
        Ms = parts[0]
    else:
        Ms = jnp.stack(jnp.broadcast_arrays(*parts), axis=-3)
    if mode == "min":
        Ms = jnp.stack([Ms, Ms], axis=-4)
        return Ms, jnp.broadcast_to(jnp.array([[-1.0, 1.0], [1.0, -1.0]]), Ms.shape[:-2])
    return Ms, jnp.ones(Ms.shape[:-2])


# The compiled kernels: the phase search (called on stop_gradient'ed inputs, so under grad it
# receives plain values and reuses its compiled form) and the small differentiable evaluation.
@partial(jax.jit, static_argnames=("mode", "n_grid", "n_iter"))
def _search(parts, mode: str, n_grid: int = 64, n_iter: int = 40) -> Array:
    return _argmax_support(*_problem(parts, mode), n_grid, n_iter)


@partial(jax.jit, static_argnames=("mode",))
def _value(parts, phi: Array, mode: str) -> Array:
    Ms, w = _problem(parts, mode)
    F = _support_sum(Ms, w, phi[..., None])[..., 0]
    if mode == "min":  # F = max(h_B - h_A), max(h_A - h_B): r_min = max(0, -F...)
        return jnp.maximum(0.0, jnp.max(-F, axis=-1))
    return 2.0 * F if mode == "pp" else F


def _radius(parts, mode: str, n_grid: int = 64, n_iter: int = 40) -> tuple[Array, Array]:
    """(radius, phi*); gradient by Danskin's theorem (phi* held fixed)."""
    frozen = tuple(lax.stop_gradient(p) if isinstance(p, jax.core.Tracer) else p for p in parts)
    phi = _search(frozen, mode="min" if mode == "min" else "max", n_grid=n_grid, n_iter=n_iter)
    return _value(parts, phi, mode=mode), phi


# ----------------------------------------------------------------------------- exact radii
def max_radius_multi(Ms: Sequence[ArrayLike], *, n_grid: int = 64, n_iter: int = 40) -> Array:
    r"""Exact max over independent phases of ``|sum_k M_k p(th_k)|``: ``max_phi sum_k h_Mk(phi)``.

    Args:
      Ms: ``(..., K, 2, 2)`` harmonic coefficient matrices ``[[a1, b1], [a2, b2]]`` (any unit).
      n_grid, n_iter: static search settings (grid on [0, pi), rtsafe iterations per bracket).

    Returns ``(...)`` radii, accurate to ~1e-15 relative. This is the torus maximum: the worst
    case over the (unknown) relative angular positions of incommensurate harmonics, and the
    supremum along the trajectory for irrational speed ratios (notes 3.2). For K = 1 it is
    s1(M), Rao's semi-major axis. Gradient by Danskin's theorem; finite at ``Ms = 0`` (zero).
    """
    _validate_search(n_grid, n_iter)
    Ms = _coeffs(Ms, "Ms")
    if Ms.ndim < 3:
        raise ValueError(f"Ms: expected shape (..., K, 2, 2), got {Ms.shape}.")
    return _radius((Ms,), "max", n_grid, n_iter)[0]


def max_radius(A: ArrayLike, B: ArrayLike) -> Array:
    r"""Exact maximum orbit radius ``max_{th1, th2} |A p(th1) + B p(th2)|``, shape ``(...)``.

    ``= max_phi [h_A(phi) + h_B(phi)]``, ``h_M(phi) = |M^T u| = sqrt(p0 + p1 cos2phi + p2 sin2phi)``
    (notes 3.1; see the module docstring). Unlike Eq. (26) (:func:`closed_form_radii`, an upper
    bound) this is exact. Worked example: ``A = diag(1, .5)``, ``B = diag(.5, 1)`` gives
    ``2 sqrt(5/8) = 1.5811``; Eq. (26) gives ``sqrt(3) = 1.7321``. Accurate to ~1e-15 relative;
    gradient by Danskin's theorem, finite everywhere (zero at ``A = B = 0``).
    """
    return _radius((_coeffs(A, "A"), _coeffs(B, "B")), "max")[0]


def peak_to_peak(A: ArrayLike, B: ArrayLike) -> Array:
    """Engineers' peak-to-peak amplitude ``2 max_radius(A, B)`` (worst probe orientation)."""
    return _radius((_coeffs(A, "A"), _coeffs(B, "B")), "pp")[0]


@jax.jit
def _phases(A: Array, B: Array, phi: Array) -> tuple[Array, Array]:
    Ms, _ = _problem((A, B), "max")
    v0, v1, _, _ = _support_vectors(Ms, phi[..., None])
    th = jnp.arctan2(v1[..., 0, :], v0[..., 0, :])  # atan2(0, 0) = 0
    return th[..., 0], th[..., 1]


def max_radius_phases(A: ArrayLike, B: ArrayLike) -> OrbitExtremum:
    """:func:`max_radius` with the maximiser: ``q* = A p(theta1) + B p(theta2) = r (cos phi,
    sin phi)``, where ``p(theta_i) = M_i^T u*/|M_i^T u*|`` (theta_i = 0 where ``M_i^T u* = 0``)."""
    A, B = _coeffs(A, "A"), _coeffs(B, "B")
    r, phi = _radius((A, B), "max")
    return OrbitExtremum(r, phi, *_phases(A, B, phi))


def min_radius(A: ArrayLike, B: ArrayLike) -> Array:
    r"""Exact minimum orbit radius ``min_{th1, th2} |A p(th1) + B p(th2)|``, shape ``(...)``.

    ``r_min = max(0, min_phi(h_A - h_B), min_phi(h_B - h_A))`` (notes 3.1, proof in the module
    docstring): 0 when the ellipses E_A, E_B cross (the usual case for comparable components,
    with zero gradient), the gap between nested ellipses otherwise; ``s2(A)`` if ``B = 0``.
    It is not a "minor axis" unless one component dominates. Gradient by Danskin's theorem.
    """
    return _radius((_coeffs(A, "A"), _coeffs(B, "B")), "min")[0]


@jax.jit
def probe_peak_to_peak(A: ArrayLike, B: ArrayLike, probe_angle: ArrayLike) -> Array:
    r"""Worst-case p-p read by a radial probe at ``probe_angle`` (rad from +X toward +Y).

    The probe reads ``x(t) = u.q(t)``; over the torus ``max x = h_A + h_B = -min x`` (the orbit
    set is centrally symmetric), so p-p ``= 2 [h_A(phi) + h_B(phi)]``; its max over the angle
    is :func:`peak_to_peak`.
    """
    Ms, _ = _problem((_coeffs(A, "A"), _coeffs(B, "B")), "max")
    phi = jnp.asarray(probe_angle, jnp.float64)
    lead = jnp.broadcast_shapes(Ms.shape[:-3], phi.shape)
    Ms = jnp.broadcast_to(Ms, (*lead, *Ms.shape[-3:]))
    phi = jnp.broadcast_to(phi, lead)[..., None]
    return 2.0 * _support_sum(Ms, jnp.ones(Ms.shape[:-2]), phi)[..., 0]


# ----------------------------------------------------------------------------- Eq. (26)
@jax.jit
def closed_form_radii(A: ArrayLike, B: ArrayLike) -> ClosedFormRadii:
    r"""The paper's Eq. (26) exactly as published (upper signs -> ``r_max``, lower -> ``r_min``).

    ``r^2 = 1/2 {S +- sqrt(P1^2 + 4Q1^2) +- sqrt(P2^2 + 4Q2^2) +- 2(ac)[al/N_ab + ga/N_gd]
    -+ 2(bd)[al/N_ab - ga/N_gd] +- 2(ad)[be/N_ab - de/N_gd] +- 2(bc)[be/N_ab + de/N_gd]}``
    with ``S = sum of all eight squares``, ``P1 = a1^2 - b1^2 + a2^2 - b2^2``, ``Q1 = a1b1 + a2b2``
    (P2, Q2 with c, d), ``(ac) = a1c1 + a2c2`` etc., ``al = (ac) - (bd)``, ``be = (ad) + (bc)``,
    ``ga = (ac) + (bd)``, ``de = (bc) - (ad)``, ``N_ab = sqrt(al^2 + be^2)``, ``N_gd`` likewise.

    What it is (notes 3; checked in the tests to 1e-12): the upper sign equals
    ``sqrt(s1(A)^2 + s1(B)^2 + 2 s1(A^T B))`` (s1 = largest singular value; ``N_ab`` and
    ``N_gd`` are ``s1 - s2`` and ``s1 + s2`` of ``A^T B``, in an order set by the sign of
    ``det(A^T B)``, so ``N_ab + N_gd = 2 s1``); conditions (18)-(25) fix 2th1, 2th2, th1 + th2
    and th1 - th2 independently, so Eq. (26) maximises three terms of r^2 separately and is a
    rigorous **upper bound** on the true maximum (:func:`max_radius`). It is exact for a single
    harmonic (B = 0 or A = 0) and for two circular whirls (any radii, phases, senses); e.g.
    ``A = diag(1, .5)``, ``B = diag(.5, 1)``: Eq. (26) ``sqrt(3)``, true ``2 sqrt(5/8)``
    (+9.5 %). The lower sign equals ``sqrt(s2(A)^2 + s2(B)^2 - 2 s1(A^T B))``, usually
    imaginary and, where real, generally not the true minimum (exact for circular whirls).

    0/0 limits: ``al = be = 0`` (e.g. two forward circles, or B = 0) or ``ga = de = 0`` (forward
    plus backward circle): the offending ratios are replaced by 0. That is the continuous
    limit: the al/N_ab, be/N_ab ratios enter only as ``2[(ac) - (bd)] al/N_ab + 2[(ad) + (bc)]
    be/N_ab = 2 N_ab -> 0`` (likewise ``2 N_gd`` for ga, de), so the value stays exact.

    Returns ``ClosedFormRadii(r_max, r_min, r_min_real)``; ``r_min_real`` is False where the
    lower-sign radicand is negative beyond rounding (``< -1e-12 S``), and there ``r_min`` is
    NaN (nowhere else); a radicand within rounding of 0 gives ``r_min = 0``.
    """
    Ms, _ = _problem((_coeffs(A, "A"), _coeffs(B, "B")), "max")
    a1, b1, a2, b2 = (Ms[..., 0, i, j] for i in (0, 1) for j in (0, 1))
    c1, d1, c2, d2 = (Ms[..., 1, i, j] for i in (0, 1) for j in (0, 1))
    S = a1**2 + b1**2 + c1**2 + d1**2 + a2**2 + b2**2 + c2**2 + d2**2
    root1 = safe_sqrt((a1**2 - b1**2 + a2**2 - b2**2) ** 2 + 4 * (a1 * b1 + a2 * b2) ** 2)
    root2 = safe_sqrt((c1**2 - d1**2 + c2**2 - d2**2) ** 2 + 4 * (c1 * d1 + c2 * d2) ** 2)
    ac, bd = a1 * c1 + a2 * c2, b1 * d1 + b2 * d2
    ad, bc = a1 * d1 + a2 * d2, b1 * c1 + b2 * c2
    al, be, ga, de = ac - bd, ad + bc, ac + bd, bc - ad
    n_ab, n_gd = safe_sqrt(al**2 + be**2), safe_sqrt(ga**2 + de**2)
    ra, rb = _safe_div(al, n_ab), _safe_div(be, n_ab)  # 0/0 -> 0
    rg, rd = _safe_div(ga, n_gd), _safe_div(de, n_gd)
    cross = 2 * ac * (ra + rg) - 2 * bd * (ra - rg) + 2 * ad * (rb - rd) + 2 * bc * (rb + rd)
    rad_max = S + root1 + root2 + cross
    rad_min = S - root1 - root2 - cross
    real = rad_min >= -1e-12 * S
    r_max = safe_sqrt(rad_max) / jnp.sqrt(2.0)
    r_min = jnp.where(real, safe_sqrt(rad_min) / jnp.sqrt(2.0), jnp.nan)
    return ClosedFormRadii(r_max, r_min, real)


# ----------------------------------------------------------------------------- time sampling
@jax.jit
def orbit_displacement(A: ArrayLike, B: ArrayLike, theta1: ArrayLike, theta2: ArrayLike) -> Array:
    """``q = A p(theta1) + B p(theta2)`` (Eqs. 9-10), shape ``(..., 2)``; angles broadcast."""
    A, B = _coeffs(A, "A"), _coeffs(B, "B")
    p1 = jnp.stack([jnp.cos(theta1), jnp.sin(theta1)], axis=-1)
    p2 = jnp.stack([jnp.cos(theta2), jnp.sin(theta2)], axis=-1)
    return jnp.einsum("...ij,...j->...i", A, p1) + jnp.einsum("...ij,...j->...i", B, p2)


def _sampled(A, B, speed_ratio, phase, samples_per_rev: int, revolutions: int, reduce_max: bool):
    for name, n in (("samples_per_rev", samples_per_rev), ("revolutions", revolutions)):
        if not (isinstance(n, int) and n >= 1):
            raise ValueError(f"{name} must be a static int >= 1, got {n!r}.")
    A, B = _coeffs(A, "A"), _coeffs(B, "B")
    ratio = jnp.asarray(speed_ratio, jnp.float64)
    phase = jnp.asarray(phase, jnp.float64)
    lead = jnp.broadcast_shapes(A.shape[:-2], B.shape[:-2], ratio.shape, phase.shape)
    A, B = jnp.broadcast_to(A, (*lead, 2, 2)), jnp.broadcast_to(B, (*lead, 2, 2))
    ratio, phase = (
        jnp.broadcast_to(ratio, lead)[..., None],
        jnp.broadcast_to(phase, lead)[..., None],
    )
    frac1 = jnp.arange(samples_per_rev) / samples_per_rev  # th1 / 2pi within one revolution
    th1 = 2 * jnp.pi * frac1
    A_, B_ = A[..., None, :, :], B[..., None, :, :]

    def one_rev(rev, best):
        turns2 = ratio * (rev + frac1)  # th2 / 2pi, reduced mod 1 before the trig functions
        th2 = 2 * jnp.pi * (turns2 - jnp.floor(turns2)) + phase
        q = orbit_displacement(A_, B_, th1, th2)
        r = safe_sqrt(jnp.sum(q * q, axis=-1))
        return jnp.maximum(best, r.max(-1)) if reduce_max else jnp.minimum(best, r.min(-1))

    init = jnp.full(lead, -jnp.inf if reduce_max else jnp.inf)
    return lax.fori_loop(0, revolutions, one_rev, init)


@partial(jax.jit, static_argnames=("samples_per_rev", "revolutions"))
def sampled_max_radius(
    A: ArrayLike,
    B: ArrayLike,
    speed_ratio: ArrayLike,
    samples_per_rev: int,
    revolutions: int,
    phase: ArrayLike = 0.0,
) -> Array:
    r"""The paper's "full numerical approach": max of r(t) sampled along the real trajectory.

    Samples Eqs. (9)-(10) at ``th1_k = 2 pi k / samples_per_rev``, ``k = 0 .. samples_per_rev *
    revolutions - 1`` (driver revolutions), ``th2_k = speed_ratio th1_k + phase``. ``speed_ratio``
    (= w2/w1, may be negative) and ``phase`` broadcast over the leading axes (differentiable).

    Notes 3.2: the trajectory is the line th2 = n th1 + phase on the torus, so this is always
    <= :func:`max_radius`. For irrational n the line is dense and the result converges to the
    torus max as revolutions and samples grow; for n = p/q (coprime) the motion repeats every q
    driver revolutions and at each th1 visits q values of th2 spaced 2pi/q, so it converges to
    the trajectory max, which can fall short of the torus max (for an integer ratio it depends on
    ``phase``; the torus max is the worst case over assembly phases). It converges to the
    trajectory max, not to Eq. (26). Memory is O(leading size x samples_per_rev); the loop over
    revolutions is a ``fori_loop``.
    """
    return _sampled(A, B, speed_ratio, phase, samples_per_rev, revolutions, True)


@partial(jax.jit, static_argnames=("samples_per_rev", "revolutions"))
def sampled_min_radius(
    A: ArrayLike,
    B: ArrayLike,
    speed_ratio: ArrayLike,
    samples_per_rev: int,
    revolutions: int,
    phase: ArrayLike = 0.0,
) -> Array:
    """Min of r(t) sampled as in :func:`sampled_max_radius`; always >= :func:`min_radius`."""
    return _sampled(A, B, speed_ratio, phase, samples_per_rev, revolutions, False)


# ----------------------------------------------------------------------------- one frequency
@partial(jax.jit, static_argnames=("line_rtol",))
def ellipse_axes(A: ArrayLike, *, line_rtol: float = 1e-10) -> EllipseAxes:
    r"""Semi-axes, major-axis angle and whirl sense of the one-frequency orbit ``q = A p(w t)``.

    Complex amplitudes (convention ``q = Re(z e^{i w t})``, i.e. ``a = Re z``, ``b = -Im z``):
    ``X = a1 - i b1``, ``Y = a2 - i b2``. Then ``q1 + i q2 = z+ e^{iwt} + z- e^{-iwt}`` with the
    forward (counter-clockwise) circle ``z+ = (X + iY)/2`` and backward ``z- = conj(X - iY)/2``:

        R+ = |X + iY|/2 = sqrt((a1 + b2)^2 + (a2 - b1)^2)/2,
        R- = |X - iY|/2 = sqrt((a1 - b2)^2 + (a2 + b1)^2)/2,
        major = R+ + R- = s1(A),   minor = |R+ - R-| = |det A|/major = s2(A)   (Rao),

    since ``R+^2 - R-^2 = a1 b2 - a2 b1 = det A``. The major axis points along
    ``angle = (arg z+ + arg z-)/2 = atan2(2 Sxy, Sxx - Syy)/2``, ``S = A A^T``, in (-pi/2, pi/2]
    (0 for a circle). ``whirl = +1`` forward (the point moves from +X toward +Y, the sense of a
    +Z spin; ``q = (cos wt, sin wt)`` is forward) iff ``det A > 0``, ``-1`` backward, ``0`` for a
    straight line (``minor <= line_rtol major``, or A = 0).
    """
    A = _coeffs(A, "A")
    a1, b1, a2, b2 = A[..., 0, 0], A[..., 0, 1], A[..., 1, 0], A[..., 1, 1]
    r_fwd = 0.5 * safe_sqrt((a1 + b2) ** 2 + (a2 - b1) ** 2)
    r_bwd = 0.5 * safe_sqrt((a1 - b2) ** 2 + (a2 + b1) ** 2)
    major = r_fwd + r_bwd
    det = a1 * b2 - a2 * b1
    minor = _safe_div(jnp.abs(det), major)
    y, x = 2 * (a1 * a2 + b1 * b2), (a1**2 + b1**2) - (a2**2 + b2**2)
    nz = (x != 0) | (y != 0)
    angle = 0.5 * jnp.where(nz, jnp.arctan2(y, jnp.where(nz, x, 1.0)), 0.0)
    angle = jnp.where(angle <= -jnp.pi / 2, angle + jnp.pi, angle)
    whirl = jnp.where(minor <= line_rtol * major, 0, jnp.sign(det)).astype(jnp.int32)
    return EllipseAxes(major, minor, angle, whirl)
