"""The static film force of a tilting-pad bearing at a given journal position, every pad at its
own tilt equilibrium (``jaxrotor.bearings.tilting``, module docstring), and a start for Newton's
method on a coupled static problem (``jaxrotor.analysis.statics``).

At the journal position ``(X, Y)`` (units c) pad k's tilt equilibrium is the root ``s_k`` of its
moment ``F_k(r_par,k e_phi + s_k e_perp) . e_perp = 0`` (``r_par,k = e_phi . (X, Y) + m / (1 -
m)``; an unloaded pad, with no root on its range, is marked ``s_k = -1`` and carries nothing,
as in ``static_equations``). The roots are found by ``pad_tilt`` and differentiated implicitly
(``lax.custom_root``: each pad's moment depends on its own ``s_k`` only, so the tangent system
is diagonal), so the force ``sum_k F_k`` is differentiable with respect to the journal position
(its Jacobian is the condensed static stiffness of ``newton_tilting``) and to the geometry.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
from jax import lax

from .. import _common
from ._equilibrium import newton_start, pad_tilt
from ._film import full_film, pad_force, pad_frames, relative_positions, thinnest_film
from ._geometry import TiltingPad

#: ONE pad's force (``pad_force``) as a compiled unit: traced once per program and reused by
#: every call below (the tilt solve's residual, its tangent, the force at the solution).
_pad_force = jax.jit(pad_force)


def static_film_force(bearing: TiltingPad, speed: Any, state: Any) -> tuple[jax.Array, jax.Array]:
    """The static film force (N, (2,)) on the journal at ``state = (x, y, xdot, ydot)`` (SI;
    the rates are ignored: the pads at rest at their tilt equilibria) and whether every pad's
    tilt and film solve converged with each loaded pad's film above ``min_film`` (traceable,
    differentiable; ``speed`` > 0 rad/s; pinned pads: at zero tilt)."""
    speed = jnp.asarray(speed, dtype=jnp.float64)
    return _static_film_force(bearing, speed, jnp.asarray(state, dtype=jnp.float64))


@jax.jit
def _static_film_force(bearing: TiltingPad, speed: Any, state: Any):
    """``static_film_force`` as a compiled unit: traced once per program however often a
    static solve calls it (its Newton iterations, their Jacobians, the force at the solution)."""
    state = jnp.asarray(state, dtype=jnp.float64)
    X = state[:2] / bearing.clearance
    phi, e_phi, e_perp = pad_frames(bearing)
    scale = bearing.scale(speed)
    if bearing.pinned:
        r = relative_positions(bearing, X)
        F, ok, _ = jax.vmap(lambda ph, rk: _pad_force(bearing, ph, rk, jnp.zeros(2)))(phi, r)
        thin = jnp.min(thinnest_film(bearing, r))
        return scale * F.sum(0), jnp.all(ok) & (thin > bearing.min_film)
    m = bearing.preload
    r_par = e_phi @ X + m / (1.0 - m)

    def forces(s):  # (n,) -> pad forces (n, 2), converged (n,)
        r = r_par[:, None] * e_phi + s[:, None] * e_perp
        F, ok, _ = jax.vmap(lambda ph, rk: _pad_force(bearing, ph, rk, jnp.zeros(2)))(phi, r)
        return F, ok

    def residual(s):  # a loaded pad's moment; an unloaded one (s = -1) held there
        loaded = lax.stop_gradient(s > 0)
        F, _ = forces(s)
        return jnp.where(loaded, jnp.einsum("ki,ki->k", F, e_perp), s + 1.0)

    tilt = jax.vmap(lambda ph, ep, eq, rp, f0: pad_tilt(bearing, ph, ep, eq, rp, -1.0, f0))

    def solve(f, s0):
        s, _, _, _, ok, _ = tilt(phi, e_phi, e_perp, r_par, full_film(bearing))
        return s, jnp.all(ok).astype(s.dtype)  # aux: a float (custom_root's JVP)

    s0 = -jnp.ones(bearing.n_pads)
    s, tilt_ok = lax.custom_root(residual, s0, solve, _common.tangent_solve, has_aux=True)
    loaded = lax.stop_gradient(s > 0)
    F, film_ok = forces(s)
    F = jnp.where(loaded[:, None], F, 0.0)
    r = r_par[:, None] * e_phi + s[:, None] * e_perp
    thin = jnp.min(jnp.where(loaded, thinnest_film(bearing, r), jnp.inf))
    films_ok = jnp.all(jnp.where(loaded, film_ok, True)) & (thin > bearing.min_film)
    ok = (lax.stop_gradient(tilt_ok) > 0.5) & films_ok
    return scale * F.sum(0), ok


def equilibrium_start(bearing: TiltingPad, speed: Any, load: Any) -> jax.Array:
    """A start (m, (2,)) for Newton's method on a coupled static problem: the journal displaced
    along ``load`` by a tenth of the clearance (``newton_start``; a closed form: the coupled
    Newton's method then finds the pads' tilts at every iterate, ``static_film_force``)."""
    w_bar = jnp.asarray(load, dtype=jnp.float64) / bearing.scale(speed)
    return lax.stop_gradient(newton_start(bearing, w_bar)[:2] * bearing.clearance)
