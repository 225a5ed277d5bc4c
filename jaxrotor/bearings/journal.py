r"""Plain journal bearings (full 360 degrees or partial arcs): film force, static equilibrium,
and the 8 stiffness and 8 damping coefficients by differentiation.

Frame: x, y fixed in the bearing; the journal spins counter-clockwise (from x towards y) at
``speed`` > 0 rad/s; angles are from the x axis in the direction of rotation. The journal
centre at (x, y) with velocity (xdot, ydot) sees the film ``h = c - x cos(theta) - y
sin(theta)``. The film force ON THE JOURNAL is::

    F(x, y, xdot, ydot) = -int int p (cos theta, sin theta) R dtheta dz
                        = mu speed R L (R/c)^2 Fbar(x/c, y/c, xdot/(c speed), ydot/(c speed))

with ``p`` from ``jaxrotor.bearings.reynolds`` (one solve per arc, ``vmap``-ed over the arcs).
A static ``load`` W (N, the force applied TO the journal by the rotor, e.g. (0, -m g)) is
carried where ``F + W = 0``; that equilibrium is found by Newton's method on (x/c, y/c) with
the exact Jacobian (``jax.jacfwd`` of the film force), started from the short-bearing (Ocvirk)
solution, and differentiated implicitly (``jax.lax.custom_root``), so derivatives of anything
computed at the equilibrium with respect to the geometry are exact. The dynamic coefficients
are the exact Jacobians of the film force there::

    K = -dF/d(x, y),  C = -dF/d(xdot, ydot)   (2 x 2 each; K[i, j] = k_ij, i the force)

so that ``F ~ F_0 - K q - C qdot`` for small motions q about the equilibrium (the convention
of ``jaxrotor.Bearing``'s kxx..cyy). The eccentricity ratio is ``|(x, y)| / c`` and the
attitude angle the angle from the load's direction to the line of centres, measured in the
direction of rotation (Childs 1993, Turbomachinery Rotordynamics, ch. 3).

Sommerfeld number: ``S = mu N L D (R/c)^2 / W`` with N = speed / (2 pi) rev/s, so that
``|Fbar| = 1 / (pi S)`` at the equilibrium.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from .. import _validate, _xla
from .._pytree import pytree_dataclass
from . import _common, reynolds

_OWNER = "PlainJournal"

#: Newton's stopping rule for the equilibrium: stop after a step of at most this size (in
#: units of the clearance). Newton converges quadratically, so the iterate returned is then
#: accurate to ~(step)^2 plus the rounding of the film force (~cond(K) eps).
NEWTON_STEP_TOL = 1e-9
#: Most Newton steps for the equilibrium.
NEWTON_MAX_STEPS = 40


@pytree_dataclass(meta=("n_theta", "n_z", "cavitation", "max_eccentricity"))
class PlainJournal:
    """A plain (cylindrical) journal bearing: full 360 degrees or one or more partial arcs.

    Attributes (SI):
      diameter: journal diameter D (m).
      length: bearing length L (m).
      clearance: radial clearance c (m).
      viscosity: dynamic viscosity mu of the film (Pa s), e.g. from
        ``jaxrotor.bearings.walther_viscosity`` at an effective temperature.
      arcs: (n_arcs, 2) ``[leading edge, extent]`` of each arc (rad; angles from x in the
        direction of rotation). P = 0 at both ends of each arc (axial grooves at ambient
        pressure). Default: one 360-degree arc with its groove at the top (theta = pi/2),
        for a load along -y.
      n_theta: grid intervals along each arc (static).
      n_z: grid intervals along the half length (static; the film is symmetric in z).
      cavitation: "reynolds" (Swift-Stieber, complementarity; default) or "gumbel"
        (half-Sommerfeld reference), see ``jaxrotor.bearings.reynolds``.
      max_eccentricity: equilibria beyond this eccentricity ratio are reported as loads the
        film cannot carry at that speed (the film is then thinner than the mesh resolves).

    Example:
      >>> import numpy as np
      >>> from jaxrotor.bearings import PlainJournal, coefficients
      >>> b = PlainJournal(diameter=0.1, length=0.05, clearance=75e-6, viscosity=0.02)
      >>> r = coefficients(b, speeds=[300.0, 600.0], load=[0.0, -5000.0])
      >>> np.round(r.eccentricity, 3), r.K.shape
      (array([0.542, 0.383]), (2, 2, 2))
    """

    diameter: Any
    length: Any
    clearance: Any
    viscosity: Any
    arcs: Any = ((math.pi / 2, 2 * math.pi),)
    n_theta: int = 120
    n_z: int = 10
    cavitation: str = "reynolds"
    max_eccentricity: float = 0.95

    def __post_init__(self) -> None:
        _common.check_film(self, _OWNER)
        arcs = self.arcs
        if not _validate.is_traced(arcs):
            arcs = _validate.float_array(arcs, "arcs", _OWNER)
            host = np.asarray(arcs)
            if host.ndim != 2 or host.shape[1] != 2 or host.shape[0] < 1:
                raise _validate.FieldError(
                    f"{_OWNER}: field 'arcs' must be a list of [leading edge, extent] pairs "
                    f"(rad), shape (n_arcs, 2); got shape {host.shape}.",
                    field="arcs",
                )
            ext = host[:, 1]
            if np.any(ext <= 0) or np.any(ext > 2 * np.pi + 1e-12) or ext.sum() > 2 * np.pi + 1e-9:
                raise _validate.FieldError(
                    f"{_OWNER}: field 'arcs' has extents {ext.tolist()} rad; each must be in "
                    f"(0, 2 pi] and together at most 2 pi (the arcs may not overlap).",
                    field="arcs",
                )
            start = np.mod(host[:, 0], 2 * np.pi)
            order = np.argsort(start)
            ends = start[order] + ext[order]
            nxt = np.append(start[order][1:], start[order][0] + 2 * np.pi)
            if np.any(ends > nxt + 1e-9):
                raise _validate.FieldError(
                    f"{_OWNER}: field 'arcs' has overlapping arcs (leading edges "
                    f"{host[:, 0].tolist()}, extents {ext.tolist()} rad).",
                    field="arcs",
                )
            object.__setattr__(self, "arcs", arcs)
        _common.check_counts(self, _OWNER, (("n_theta", 8), ("n_z", 2)))
        _common.check_cavitation(self, _OWNER)
        if not 0.0 < float(self.max_eccentricity) < 1.0:
            raise _validate.FieldError(
                f"{_OWNER}: field 'max_eccentricity' must be in (0, 1), got "
                f"{self.max_eccentricity!r}.",
                field="max_eccentricity",
            )
        if not any(_validate.is_traced(v) for v in (self.clearance, self.diameter)):
            ratio = np.asarray(self.clearance) / (0.5 * np.asarray(self.diameter))
            if np.any(ratio >= 0.05):
                _common.raise_thick_film(
                    _OWNER, f"{np.asarray(self.clearance)} m, {ratio:.3g} of the journal radius"
                )

    def scale(self, speed: Any) -> jax.Array:
        """The force scale ``mu speed R L (R/c)^2`` (N) of ``Fbar``."""
        return _common.force_scale(self, speed)


def dimensionless_force(bearing: PlainJournal, q: jax.Array) -> tuple[jax.Array, jax.Array]:
    """``Fbar`` (2,) at ``q = (x/c, y/c, xdot/(c speed), ydot/(c speed))`` and whether every
    arc's cavitation solve converged (traceable; no input checks)."""
    kappa = (bearing.diameter / bearing.length) ** 2
    a = jnp.stack([jnp.ones_like(q[0]), -q[0], -q[1]])
    adot = jnp.stack([jnp.zeros_like(q[2]), -q[2], -q[3]])
    arcs = jnp.asarray(bearing.arcs)

    def one(arc):
        s = reynolds.solve_pad(
            a,
            adot,
            arc[0],
            arc[1],
            kappa,
            n_theta=bearing.n_theta,
            n_z=bearing.n_z,
            cavitation=bearing.cavitation,
        )
        return s.loads, s.converged

    loads, ok = jax.vmap(one)(arcs)
    return -0.5 * loads.sum(0)[1:], jnp.all(ok)


def film_force(
    bearing: PlainJournal, speed: Any, x: Any, y: Any, xdot: Any = 0.0, ydot: Any = 0.0
) -> jax.Array:
    """The film force (N, shape (2,)) on the journal at centre (x, y) m moving at (xdot,
    ydot) m/s, journal speed ``speed`` rad/s. Traceable; with concrete inputs the position
    must lie inside the clearance circle and the speed be > 0.

    Example:
      >>> from jaxrotor.bearings import PlainJournal, film_force
      >>> b = PlainJournal(diameter=0.1, length=0.05, clearance=75e-6, viscosity=0.02)
      >>> [round(float(f)) for f in film_force(b, 300.0, 0.0, -40e-6)]
      [3840, 2925]
    """
    c = bearing.clearance
    if not _validate.any_traced((speed, x, y, c)):
        _common.check_speed(speed)
        e = math.hypot(float(x), float(y)) / float(np.asarray(c))
        if e >= 1.0:
            raise _validate.FieldError(
                f"film_force: the journal centre ({float(x):.3g}, {float(y):.3g}) m is at "
                f"eccentricity ratio {e:.3g} >= 1, outside the clearance circle (c = "
                f"{float(np.asarray(c)):.3g} m).",
                field="x",
            )
    s = jnp.stack([jnp.asarray(v, dtype=jnp.float64) for v in (x, y, xdot, ydot)])
    return _film_force_jit(bearing, jnp.asarray(speed, dtype=jnp.float64), s)


@_xla.jit_hot  # a Reynolds solve: run-time bound (jaxrotor._xla)
def _film_force_jit(bearing: PlainJournal, speed: jax.Array, s: jax.Array) -> jax.Array:
    return film_force_unchecked(bearing, speed, s)[0]


class Equilibrium(NamedTuple):
    """The static equilibrium and the dynamic coefficients at one or more speeds.

    Attributes (leading axis: speeds):
      K: (..., 2, 2) stiffness ``-dF/d(x, y)`` (N/m), ``[[kxx, kxy], [kyx, kyy]]``.
      C: (..., 2, 2) damping ``-dF/d(xdot, ydot)`` (N s/m).
      x, y: journal centre (m).
      eccentricity: eccentricity ratio.
      attitude: attitude angle (rad) from the load direction to the line of centres, in the
        direction of rotation.
      sommerfeld: Sommerfeld number ``mu N L D (R/c)^2 / W``.
      converged: whether Newton's method and every cavitation solve converged and the
        eccentricity is below ``max_eccentricity`` (``coefficients`` raises otherwise).
    """

    K: jax.Array
    C: jax.Array
    x: jax.Array
    y: jax.Array
    eccentricity: jax.Array
    attitude: jax.Array
    sommerfeld: jax.Array
    converged: jax.Array


def _ocvirk_start(bearing: PlainJournal, w_bar: jax.Array) -> jax.Array:
    """Start for Newton: the short-bearing (Ocvirk) equilibrium for the same load, with the
    eccentricity ratio capped at 0.9 (Ocvirk over-predicts the load capacity, so its ratio
    is below the finite bearing's)."""
    lam = (bearing.length / bearing.diameter) ** 2
    wmag = jnp.sqrt(w_bar[0] ** 2 + w_bar[1] ** 2)

    def capacity(e):
        return lam * e / (1 - e * e) ** 2 * jnp.sqrt(16 * e * e + jnp.pi**2 * (1 - e * e))

    def bisect(_, lohi):
        lo, hi = lohi
        mid = 0.5 * (lo + hi)
        big = capacity(mid) > wmag
        return jnp.where(big, lo, mid), jnp.where(big, mid, hi)

    lo, hi = lax.fori_loop(0, 50, bisect, (jnp.zeros_like(wmag), 0.999 * jnp.ones_like(wmag)))
    e0 = jnp.minimum(0.5 * (lo + hi), 0.9)
    phi0 = jnp.arctan2(jnp.pi * jnp.sqrt(1 - e0 * e0), 4 * e0)
    psi0 = jnp.arctan2(w_bar[1], w_bar[0]) + phi0
    return jnp.stack([e0 * jnp.cos(psi0), e0 * jnp.sin(psi0)])


def equilibrium_start(bearing: PlainJournal, speed: Any, load: Any) -> jax.Array:
    """A closed-form estimate (m, (2,)) of the journal centre under ``load`` (2,) N at ``speed``
    rad/s: the short-bearing (Ocvirk) equilibrium, its eccentricity ratio capped at 0.9. It
    starts Newton's method in ``operating_point`` and in coupled static problems
    (``jaxrotor.analysis.statics``, through ``jaxrotor.elements.fluid_film_bearing``).
    Traceable; no checks."""
    return _ocvirk_start(bearing, load / bearing.scale(speed)) * bearing.clearance


def _newton(residual, u0: jax.Array):
    """Newton's method on ``residual(u) = 0`` (u = (x/c, y/c)), each step shortened to stay
    half-way inside the clearance circle; returns (u, size of the last step)."""

    def body(state):
        u, _, k = state
        J, r = jax.jacfwd(lambda v: (lambda f: (f, f))(residual(v)), has_aux=True)(u)
        du = -jnp.linalg.solve(J, r)
        radius = jnp.sqrt(u @ u)
        limit = 0.5 * (1.0 + radius)
        new = jnp.sqrt((u + du) @ (u + du))
        alpha = jnp.where(new > limit, (limit - radius) / jnp.maximum(new - radius, 1e-300), 1.0)
        alpha = jnp.clip(alpha, 0.0, 1.0)
        step = alpha * jnp.sqrt(du @ du)
        step = jnp.where(jnp.isfinite(step), step, jnp.inf)
        return u + alpha * du, step, k + 1

    return _common.newton_loop(body, u0, NEWTON_STEP_TOL, NEWTON_MAX_STEPS)


def operating_point(bearing: PlainJournal, speed: Any, load: Any) -> Equilibrium:
    """Equilibrium and coefficients at ONE speed (rad/s) under ``load`` (2,) N: traceable,
    differentiable (implicit function theorem through ``lax.custom_root``), no input checks
    and no raising; see ``coefficients`` for the checked, batched entry point."""
    load = jnp.asarray(load, dtype=jnp.float64)
    c = bearing.clearance
    w_bar = load / bearing.scale(speed)

    def residual(u):
        return dimensionless_force(bearing, jnp.concatenate([u, jnp.zeros(2)]))[0] + w_bar

    def solve(f, u0):
        return _newton(f, u0)

    u0 = lax.stop_gradient(_ocvirk_start(bearing, w_bar))
    u, last_step = lax.custom_root(residual, u0, solve, _common.tangent_solve, has_aux=True)
    newton_ok = lax.stop_gradient(last_step) <= NEWTON_STEP_TOL
    x, y = u[0] * c, u[1] * c

    def force(s):  # s = (x, y, xdot, ydot), SI
        return film_force_unchecked(bearing, speed, s)

    J, film_ok = jax.jacfwd(force, has_aux=True)(jnp.stack([x, y, 0.0 * x, 0.0 * y]))
    K, C = -J[:, :2], -J[:, 2:]
    e, attitude, sommerfeld = _common.summary(bearing, speed, u, load)
    converged = newton_ok & film_ok & (e < bearing.max_eccentricity)
    return Equilibrium(K, C, x, y, e, attitude, sommerfeld, converged)


def film_force_unchecked(
    bearing: PlainJournal, speed: Any, s: jax.Array
) -> tuple[jax.Array, jax.Array]:
    """``film_force`` of ``s = (x, y, xdot, ydot)`` with the solve status as aux."""
    c = bearing.clearance
    q = jnp.stack([s[0] / c, s[1] / c, s[2] / (c * speed), s[3] / (c * speed)])
    F_bar, ok = dimensionless_force(bearing, q)
    return bearing.scale(speed) * F_bar, ok


@_xla.jit_hot  # Newton over Reynolds solves: run-time bound (jaxrotor._xla)
def _batch(bearing: PlainJournal, speeds: jax.Array, loads: jax.Array) -> Equilibrium:
    return jax.vmap(operating_point, in_axes=(None, 0, 0))(bearing, speeds, loads)


def coefficients(bearing: PlainJournal, speeds: Any, load: Any) -> Equilibrium:
    """Static equilibrium and the 8 stiffness and damping coefficients at each speed.

    One compiled call for the whole speed grid (``vmap`` of ``operating_point``). With
    concrete inputs, raises ``ValueError`` naming the field for a load the film cannot carry
    at some speed (no equilibrium below ``bearing.max_eccentricity``) and for bad speeds or
    loads; under ``jit``/``grad`` the status is in ``converged``.

    Args:
      bearing: the ``PlainJournal``.
      speeds: journal speed(s), rad/s, > 0.
      load: (2,) or (n_speeds, 2) static load on the journal (N), e.g. (0, -W) for gravity.

    Example:
      >>> import numpy as np
      >>> from jaxrotor.bearings import PlainJournal, coefficients
      >>> b = PlainJournal(diameter=0.1, length=0.05, clearance=75e-6, viscosity=0.02)
      >>> r = coefficients(b, 300.0, [0.0, -5000.0])
      >>> np.round(r.K / 1e8, 2)
      array([[[ 1.41,  0.49],
              [-2.44,  1.86]]])
    """
    concrete = not _validate.any_traced((bearing, speeds, load))
    if concrete:
        speeds_h = np.atleast_1d(_common.check_speed(speeds))
        load_h = _common.check_load(load, speeds_h.size)
        out = _batch(bearing, jnp.asarray(speeds_h), jnp.asarray(load_h))
        bad = np.flatnonzero(~np.asarray(out.converged))
        if bad.size:
            i = int(bad[0])
            raise _validate.FieldError(
                f"coefficients: the film cannot carry the load {load_h[i].tolist()} N at "
                f"speed {speeds_h[i]:.6g} rad/s (and {bad.size - 1} more speeds): no "
                f"equilibrium with eccentricity ratio below max_eccentricity = "
                f"{bearing.max_eccentricity} (reached "
                f"{float(np.asarray(out.eccentricity)[i]):.3g}, Sommerfeld number "
                f"{float(np.asarray(out.sommerfeld)[i]):.3g}). Lower the load or raise the "
                f"speed, viscosity, length or diameter, or reduce the clearance; for a partial "
                f"arc, check that the load points onto the arc.",
                field="load",
            )
        return jax.tree_util.tree_map(np.asarray, out)
    return _common.traced_batch(_batch, bearing, speeds, load)
