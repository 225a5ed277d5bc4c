"""The journals of the fluid-film bearings in the static problem (``jaxrotor.analysis.statics``,
module docstring): Newton's method on ``r(p) = S p - g - F(p)`` from each journal's closed-form
equilibrium under its pinned load, differentiated implicitly (``lax.custom_root``)."""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from .._validate import FieldError
from ..elements.fluid_film_bearing import FLUID_FILM_BEARING, film_force, film_start, model_of
from ..model.system import System
from ._static_terms import stack

#: Newton's stopping rule: a step of at most this many clearances (quadratic convergence: the
#: iterate is then accurate to ~(step)^2 plus the rounding of the film forces).
NEWTON_STEP_TOL = 1e-9
#: Most Newton steps.
NEWTON_MAX_STEPS = 40


def solve_journals(system: System, speed: Any, ratios: Any, S: Any, g: Any) -> tuple[Any, ...]:
    """The journal positions ``p`` (n_b, 2) (m) of ``S p - g = F(p)`` at driving speed
    ``speed`` (``ratios``: ``system.speed_ratios()``; ``S``, ``g``: the structure condensed onto
    the journals' DOFs): ``(u, p, last, F, F_ok, spin)`` with ``u = p
    / c``, the last Newton step (clearances), the film forces (n_b, 2) at the solution, whether
    each film solve converged there (n_b,), and each journal's spin (+-1); ``journal_state`` gives
    their eccentricities, attitudes and the status."""
    films = system.items(FLUID_FILM_BEARING)
    for b in films:
        if model_of(b.geometry).film_force is None:
            raise FieldError(
                f"static_analysis: {FLUID_FILM_BEARING.owner(b)} is a {type(b.geometry).__name__}"
                f" ({model_of(b.geometry).name!r}), a bearing type without a static film "
                f"force (FilmModel.film_force): the static analysis cannot solve its journal. "
                f"Give its static load (field 'load', N), e.g. from a static analysis with a "
                f"linear support (jaxrotor.Bearing) in its place.",
                field="load",
            )
    spins = dict(zip(system.topology.shaft_names, system.topology.spin, strict=True))
    speeds = jnp.stack([jnp.abs(ratios[system.shaft_index(b.shaft)]) * speed for b in films])
    spin = jnp.asarray([float(spins[b.shaft]) for b in films])
    groups: dict = {}
    for j, b in enumerate(films):
        groups.setdefault(FLUID_FILM_BEARING.group(b), []).append(j)
    groups = {key: np.array(js) for key, js in groups.items()}
    geoms = {key: stack([films[j].geometry for j in js]) for key, js in groups.items()}
    clear = jnp.stack([b.geometry.clearance for b in films])
    # tilting pads: the pivots (global frame), whose gaps ``1 - e_phi . u`` limit the steps
    pads = [(j, b.geometry.pivots()) for j, b in enumerate(films) if hasattr(b.geometry, "pivots")]

    def forces(pp):  # (n_b, 2) -> film forces (n_b, 2) and converged
        out = [None] * len(films)
        oks = []  # (bearing, converged)
        for key, js in groups.items():
            Fg, okg = jax.vmap(film_force)(geoms[key], speeds[js], pp[js], spin[js])
            for j, Fj, okj in zip(js, Fg, okg, strict=True):
                out[j] = Fj
                oks.append((j, okj))
        return jnp.stack(out), jnp.stack([ok for _, ok in sorted(oks, key=lambda t: t[0])])

    def residual(u):  # u = p / c, (n_b, 2)
        pp = u * clear[:, None]
        return (S @ pp.reshape(-1) - g).reshape(-1, 2) - forces(pp)[0]

    def start():  # each journal's closed-form equilibrium under its pinned load
        out = [None] * len(films)
        for key, js in groups.items():
            xy = jax.vmap(film_start)(geoms[key], speeds[js], g.reshape(-1, 2)[js], spin[js])
            for j, vj in zip(js, xy, strict=True):
                out[j] = vj
        return jnp.stack(out) / clear[:, None]

    def newton(f_, u0):
        def cond(state):
            _, step, k = state
            return (step > NEWTON_STEP_TOL) & (k < NEWTON_MAX_STEPS)

        def body(state):
            u, _, k = state

            def flat(v):
                r = f_(v.reshape(-1, 2)).reshape(-1)
                return r, r

            J, r = jax.jacfwd(flat, has_aux=True)(u.reshape(-1))  # the residual with it
            du = -jnp.linalg.solve(J, r).reshape(-1, 2)
            radius = jnp.sqrt(jnp.sum(u * u, axis=1))
            new = jnp.sqrt(jnp.sum((u + du) ** 2, axis=1))
            limit = 0.5 * (1.0 + radius)
            alpha = jnp.where(
                new > limit, (limit - radius) / jnp.maximum(new - radius, 1e-300), 1.0
            )
            for j, piv in pads:  # no pivot gap falls below half its value
                e_phi = jnp.stack([jnp.cos(piv), jnp.sin(piv)], axis=-1)
                gap, approach = 1.0 - e_phi @ u[j], e_phi @ du[j]
                reach = 0.5 * gap / jnp.where(approach > 0, approach, 1.0)
                alpha = alpha.at[j].set(jnp.min(jnp.where(approach > 0, reach, 1.0)))
            alpha = jnp.clip(jnp.min(alpha), 0.0, 1.0)
            step = alpha * jnp.max(jnp.sqrt(jnp.sum(du * du, axis=1)))
            step = jnp.where(jnp.isfinite(step), step, jnp.inf)
            return u + alpha * du, step, k + 1

        u, step, _ = lax.while_loop(cond, body, (u0, jnp.array(jnp.inf), jnp.array(0)))
        return u, step

    def tangent_solve(lin, y):
        J = jax.jacfwd(lambda v: lin(v.reshape(-1, 2)).reshape(-1))(y.reshape(-1))
        return jnp.linalg.solve(J, y.reshape(-1)).reshape(-1, 2)

    u0 = lax.stop_gradient(start())
    u, last = lax.custom_root(residual, u0, newton, tangent_solve, has_aux=True)
    p = u * clear[:, None]
    film_F, film_ok = forces(p)
    return u, p, last, film_F, film_ok, spin


def journal_state(
    system: System, u: Any, p: Any, last: Any, film_F: Any, film_ok: Any, spin: Any
) -> tuple[Any, Any, Any, Any]:
    """Eccentricities and attitudes (n_b,), in each shaft's sense of rotation, of the journals
    solved by ``solve_journals``, and whether Newton and every film solve converged with the
    eccentricities below the plain journals' ``max_eccentricity`` (tilting pads: every loaded
    pad's film above ``min_film``, in the film solve's status), and that status per bearing
    (its film solve converged, the eccentricity below the limit)."""
    films = system.items(FLUID_FILM_BEARING)
    ecc = jnp.sqrt(jnp.sum(u * u, axis=1))
    load = -film_F
    ang = jnp.arctan2(spin * p[:, 1], p[:, 0]) - jnp.arctan2(spin * load[:, 1], load[:, 0])
    att = jnp.mod(ang + jnp.pi, 2 * jnp.pi) - jnp.pi
    # tilting pads: no eccentricity limit (their pads' films are checked against min_film)
    max_e = jnp.asarray([getattr(b.geometry, "max_eccentricity", np.inf) for b in films])
    each = film_ok & (ecc < max_e)
    ok = (lax.stop_gradient(last) <= NEWTON_STEP_TOL) & jnp.all(each)
    return ecc, att, ok, each
