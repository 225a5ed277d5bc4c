"""The static equilibrium of journal and pads (``jaxrotor.bearings.tilting``, module docstring):
the static equations and their exact Jacobian, ONE pad's tilt equilibrium, and Newton's method
on the journal position (pads tilting, or pinned)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
from jax import lax

from .. import _common, journal
from ._film import full_film, pad_force, pad_frames, relative_positions, thinnest_film
from ._geometry import TiltingPad

#: Newton's stopping rule (units of the clearance, journal and pad unknowns alike), as in
#: ``journal.NEWTON_STEP_TOL``.
NEWTON_STEP_TOL = journal.NEWTON_STEP_TOL
#: Most Newton steps for the equilibrium.
NEWTON_MAX_STEPS = 60
#: Halvings of a Newton step that would thin a pad's film below half its current minimum.
_MAX_HALVINGS = 40
#: A pad's tilt equilibrium: most Newton steps, and the step that ends them (units of c).
_MAX_TILT_STEPS = 60
_TILT_TOL = 1e-13


def static_equations(bearing: TiltingPad, u: jax.Array, w_bar: jax.Array):
    """The static equations at ``u`` (the root ``lax.custom_root`` differentiates), their
    exact Jacobian, the solve status and the loaded pads.

    A loaded pad (``r_k . e_perp > 0``: every tilt equilibrium has its thinnest film behind
    the pivot, see ``pad_tilt``) contributes its force and its moment equation; an unloaded pad
    (no tilt equilibrium: it swings open and carries nothing) is marked by the solver with
    ``r_k . e_perp = -1`` and its row keeps it there."""
    phi, _, e_perp = pad_frames(bearing)
    r = relative_positions(bearing, u)

    def one(ph, rk):
        def f(v):
            F, ok, _ = pad_force(bearing, ph, v, jnp.zeros(2))
            return F, (F, ok)

        A, (F, ok) = jax.jacfwd(f, has_aux=True)(rk)
        return F, A, ok

    F, A, ok = jax.vmap(one)(phi, r)
    if bearing.pinned:
        return F.sum(0) + w_bar, A.sum(0), jnp.all(ok), jnp.ones(bearing.n_pads, dtype=bool)
    r_perp = jnp.einsum("ki,ki->k", r, e_perp)
    loaded = lax.stop_gradient(r_perp > 0)
    F = jnp.where(loaded[:, None], F, 0.0)
    A = jnp.where(loaded[:, None, None], A, 0.0)
    Ae = jnp.einsum("kij,kj->ki", A, e_perp)  # dF_k / d delta_k, (n, 2)
    eA = jnp.where(loaded[:, None], jnp.einsum("ki,kij->kj", e_perp, A), e_perp)
    eAe = jnp.where(loaded, jnp.einsum("ki,ki->k", e_perp, Ae), 1.0)
    res = jnp.concatenate(
        [F.sum(0) + w_bar, jnp.where(loaded, jnp.einsum("ki,ki->k", F, e_perp), r_perp + 1.0)]
    )
    n = bearing.n_pads
    J = jnp.zeros((n + 2, n + 2))
    J = J.at[:2, :2].set(A.sum(0)).at[:2, 2:].set(Ae.T).at[2:, :2].set(eA)
    J = J.at[2:, 2:].set(jnp.diag(eAe))
    return res, J, jnp.all(jnp.where(loaded, ok, True)), loaded


def newton_start(bearing: TiltingPad, w_bar: jax.Array) -> jax.Array:
    """Newton's start: the journal displaced along the load by a tenth of the clearance, the
    pads untilted (the tilting solver finds each pad's tilt at every iterate)."""
    wmag = jnp.sqrt(w_bar @ w_bar)
    xy = 0.1 * w_bar / jnp.where(wmag > 0, wmag, 1.0)
    if bearing.pinned:
        return xy
    return jnp.concatenate([xy, jnp.zeros(bearing.n_pads)])


def newton_pinned(bearing: TiltingPad, w_bar: jax.Array, u0: jax.Array):
    """Newton's method on the static equations of pinned pads (journal position only), each
    step shortened so that no pad's film falls below half its current minimum; returns (u,
    size of the last step)."""

    def body(state):
        u, _, k = state
        res, J, _, _ = static_equations(bearing, u, w_bar)
        du = -jnp.linalg.solve(J, res)
        h0 = jnp.min(thinnest_film(bearing, relative_positions(bearing, u)))

        def too_thin(carry):
            alpha, i = carry
            h = jnp.min(thinnest_film(bearing, relative_positions(bearing, u + alpha * du)))
            return ((h < 0.5 * h0) | ~jnp.isfinite(h)) & (i < _MAX_HALVINGS)

        def halve(carry):
            alpha, i = carry
            return 0.5 * alpha, i + 1

        alpha, _ = lax.while_loop(too_thin, halve, (jnp.array(1.0), jnp.array(0)))
        step = alpha * jnp.sqrt(du @ du)
        # a singular Jacobian stops the iteration at the last finite iterate (not converged)
        finite = jnp.isfinite(step)
        u_new = jnp.where(finite, u + alpha * du, u)
        return u_new, jnp.where(finite, step, jnp.inf), jnp.where(finite, k + 1, NEWTON_MAX_STEPS)

    return _common.newton_loop(body, u0, NEWTON_STEP_TOL, NEWTON_MAX_STEPS)


def pad_tilt(bearing: TiltingPad, phi, e_phi, e_perp, r_par, s0, film0):
    """ONE pad's tilt equilibrium at the journal's approach ``r_par = r . e_phi``: the ``s = r
    . e_perp`` where its moment ``m(s) = F . e_perp`` falls through zero, with its force and
    Jacobian there; returns ``(s, F, A, loaded, ok, film)`` (``film``: its film region, each
    solve starting from the previous one's).

    ``s`` ranges over ``[0, s_hi]``: at ``s_hi`` the thinnest film is ``min_film / 4`` (at
    the trailing edge, or where the film's minimum lies on the pad), the pressure peaks
    behind the pivot and ``m < 0``; below s = 0 the thinnest film would lie ahead of the pivot
    and the moment vanish only as the pad swings open. ``m`` rises to a maximum and then falls,
    concave, through its stable zero (``dm/ds < 0``: a tilt that closes the trailing edge turns
    the pad back), so Newton's method converges to it from any point past the maximum (from
    the left it lands right of the zero, from the right it stays there). A start before the
    maximum (``dm/ds >= 0``) restarts from ``s_hi``; reaching the maximum from there, or a
    Newton step of the falling branch below s = 0, means there is no zero on the pad's range:
    the pad is unloaded (a centrally pivoted pad the journal
    has moved away from swings open and carries nothing), F = A = 0. ``s0 < 0`` starts from
    ``s_hi``."""
    m = bearing.preload
    a0 = 1.0 / (1.0 - m)
    h_f = 0.25 * bearing.min_film
    th = (1.0 - bearing.offset) * bearing.pad_arc  # trailing edge, from the pivot
    # the thinnest film falls as s grows: it is h_f at the trailing edge (s_te) or, while the
    # film's minimum direction atan2(s, r_par) lies on the pad, at that minimum (s_in)
    s_te = (a0 - r_par * jnp.cos(th) - h_f) / jnp.sin(th)
    s_in = jnp.sqrt(jnp.maximum((a0 - h_f) ** 2 - r_par**2, 0.0))
    hi = jnp.where(jnp.arctan2(s_in, r_par) < th, s_in, s_te)
    feasible = hi > 0

    def evaluate(s, film):
        def f(v):
            F, ok, new = pad_force(bearing, phi, v, jnp.zeros(2), film)
            return F, (F, ok, new)

        A, (F, ok, new) = jax.jacfwd(f, has_aux=True)(r_par * e_phi + s * e_perp)
        return F, A, ok, new

    def cond(state):
        *_, k, done = state
        return ~done & (k < _MAX_TILT_STEPS)

    def body(state):
        s, restarted, loaded, _, _, _, film, k, _ = state
        F, A, ok, film = evaluate(s, film)
        mm, dm = F @ e_perp, e_perp @ (A @ e_perp)
        falling = dm < 0
        s_n = s - mm / jnp.where(falling, dm, -1.0)
        s_n = jnp.where(s_n > hi, 0.5 * (s + hi), s_n)
        restart = ~falling & ~restarted
        # the falling branch's zero lies below s = 0 (m < 0 there, concave), or, coming from
        # s_hi, the maximum is reached without a zero: no tilt equilibrium
        unloaded = (~falling & restarted) | (falling & (s_n < 0))
        s_next = jnp.where(restart, hi, s_n)
        done = unloaded | (jnp.abs(s_next - s) <= _TILT_TOL * (1.0 + jnp.abs(s)))
        s_keep = jnp.where(done, s, s_next)
        return s_keep, restarted | restart, loaded & ~unloaded, F, A, ok, film, k + 1, done

    s_start = jnp.where(s0 < 0, hi, jnp.clip(s0, 0.0, hi))
    zero = jnp.zeros((2, 2))
    state = (s_start, jnp.array(False), jnp.array(True), zero[0], zero, jnp.array(True))
    state = (*state, film0, jnp.array(0), ~feasible)
    s, _, loaded, F, A, ok, film, _, done = lax.while_loop(cond, body, state)
    # a root, not a stalled iteration: |m| at the rounding of F
    root = jnp.abs(F @ e_perp) <= 1e-8 * jnp.sqrt(F @ F)
    loaded = loaded & feasible
    ok = feasible & jnp.where(loaded, ok & done & root, True)
    return (
        jnp.where(loaded, s, -1.0),
        jnp.where(loaded, F, 0.0),
        jnp.where(loaded, A, 0.0),
        loaded,
        ok,
        film,
    )


def newton_tilting(bearing: TiltingPad, w_bar: jax.Array, u0: jax.Array):
    """The equilibrium of journal and tilting pads: Newton's method on the journal position,
    every pad at its own tilt equilibrium (``pad_tilt``) at each iterate. The pads' forces then
    act through their pivots, ``F_k = -f_k(r_k . e_phi) e_phi`` with ``f_k`` increasing (zero for
    an unloaded pad): the residual is ``-grad Psi`` of a convex potential, and its Jacobian is
    the condensed static stiffness ``sum_k (A - A e_perp e_perp^T A / (e_perp^T A e_perp))``.
    Globalisation: a step is shortened so that no pad's gap ``a0 - r . e_phi`` (its film at the
    pivot, untilted) falls below half its value, and accepted while ``Psi`` still falls along
    it (``-R . d <= 0`` at the trial point) or has levelled off (``|R_t . d| <= |R_0 . d| / 2``);
    past the minimum, the next trial is the secant zero of ``-R . d``, and half the step where a
    pad finds no tilt equilibrium (a film thinner than the bracket allows). Each iteration solves
    the pads once, at the trial point. Returns ``(u, size of the last step)``, ``u = (X, Y,
    delta_1..delta_n)``: a root of ``static_equations``, and its pads' film regions (the start
    of the coefficients' solves)."""
    phi, e_phi, e_perp = pad_frames(bearing)
    m = bearing.preload
    a0 = 1.0 / (1.0 - m)
    tilt = jax.vmap(lambda ph, ep, eq, rp, s0, f0: pad_tilt(bearing, ph, ep, eq, rp, s0, f0))

    def solve_pads(xy, s0, film0):
        r_par = e_phi @ xy + m / (1.0 - m)
        s, F, A, loaded, ok, film = tilt(phi, e_phi, e_perp, r_par, s0, film0)
        res = F.sum(0) + w_bar
        Ae = jnp.einsum("kij,kj->ki", A, e_perp)
        eA = jnp.einsum("ki,kij->kj", e_perp, A)
        eAe = jnp.einsum("ki,ki->k", e_perp, Ae)
        safe = jnp.where(loaded, eAe, 1.0)
        J = A.sum(0) - jnp.einsum("ki,kj->ij", Ae / safe[:, None], eA)
        return res, J, s, jnp.all(ok), film

    def direction(xy, res, J):
        d = -jnp.linalg.solve(J, res)
        gap = a0 - (e_phi @ xy + m / (1.0 - m))
        approach = e_phi @ d
        limits = jnp.where(approach > 0, 0.5 * gap / jnp.where(approach > 0, approach, 1.0), 1.0)
        return d, jnp.minimum(1.0, jnp.min(limits))

    def cond(state):
        *_, step, k, ok, _ = state
        return (step > NEWTON_STEP_TOL) & (k < NEWTON_MAX_STEPS) & ok

    def body(state):
        xy, res, s, film, d, alpha, _, k, _, first = state
        trial = xy + alpha * d
        res_t, J_t, s_t, ok_t, film_t = solve_pads(trial, s, film)
        slope0, slope_t = -(res @ d), -(res_t @ d)
        accept = first | (slope_t <= 0) | (jnp.abs(slope_t) <= 0.5 * jnp.abs(slope0))
        accept = ok_t & (accept | (alpha < 1e-3))
        # accepted: a new Newton direction from the trial point; else the secant trial (or
        # half the step, if a pad found no tilt equilibrium at the trial point)
        d_new, a_new = direction(trial, res_t, J_t)
        secant = alpha * jnp.clip(slope0 / (slope0 - slope_t), 0.05, 0.95)
        secant = jnp.where(ok_t, secant, 0.5 * alpha)
        step = jnp.where(first, jnp.inf, alpha * jnp.sqrt(d @ d))
        finite = jnp.where(accept, jnp.all(jnp.isfinite(d_new)), alpha > 1e-8)
        new = (
            jnp.where(accept, trial, xy),
            jnp.where(accept, res_t, res),
            jnp.where(accept, s_t, s),
            jnp.where(accept, film_t, film),
            jnp.where(accept, d_new, d),
            jnp.where(accept, a_new, secant),
            jnp.where(accept, step, jnp.inf),
        )
        return *new, k + 1, finite, jnp.array(False)

    n = bearing.n_pads
    zero2 = jnp.zeros(2)
    state = (u0[:2], zero2, -jnp.ones(n), full_film(bearing), zero2, jnp.array(0.0))
    state = (*state, jnp.array(jnp.inf), jnp.array(0), jnp.array(True), jnp.array(True))
    xy, _, s, film, _, _, step, _, ok, _ = lax.while_loop(cond, body, state)
    step = jnp.where(ok, step, jnp.inf)
    return jnp.concatenate([xy, s - e_perp @ xy]), (step, film)
