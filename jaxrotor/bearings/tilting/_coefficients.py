"""The coefficients of a tilting-pad bearing (``jaxrotor.bearings.tilting``, module docstring):
the equilibrium and the full journal + pad-tilt matrices at one speed (``operating_point``),
their condensation at an excitation frequency (``condense``, ``frequency_coefficients``), the
checked, batched entry point (``coefficients``) and the generalized film forces
(``film_force``)."""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from ... import _validate, _xla
from .. import _common
from ._equilibrium import (
    NEWTON_STEP_TOL,
    newton_pinned,
    newton_start,
    newton_tilting,
    static_equations,
)
from ._film import full_film, pad_force, pad_frames, relative_positions, thinnest_film
from ._geometry import TiltingEquilibrium, TiltingPad


def full_matrices(bearing: TiltingPad, speed, A, B):
    """``K_full``, ``C_full`` from the pads' Jacobians ``A``, ``B`` (n, 2, 2) with respect to
    their relative position and rate (module docstring)."""
    n = bearing.n_pads
    _, _, e_perp = pad_frames(bearing)
    rp = bearing.lever()
    c = bearing.clearance
    S = bearing.scale(speed)
    # J_k = [I_2, r_p e_perp e_k^T]: the pad-relative displacement (m) per generalized coordinate
    Jmap = jnp.zeros((n, 2, n + 2)).at[:, :, :2].set(jnp.eye(2))
    Jmap = Jmap.at[jnp.arange(n), :, 2 + jnp.arange(n)].set(rp * e_perp)
    K_full = -(S / c) * jnp.einsum("kia,kij,kjb->ab", Jmap, A, Jmap)
    C_full = -(S / (c * speed)) * jnp.einsum("kia,kij,kjb->ab", Jmap, B, Jmap)
    return K_full, C_full


def operating_point(bearing: TiltingPad, speed: Any, load: Any) -> TiltingEquilibrium:
    """Equilibrium and coefficients at ONE speed (rad/s) under ``load`` (2,) N: traceable,
    differentiable (implicit function theorem through ``lax.custom_root``), no input checks and
    no raising; see ``coefficients`` for the checked, batched entry point."""
    load = jnp.asarray(load, dtype=jnp.float64)
    c = bearing.clearance
    w_bar = load / bearing.scale(speed)

    def residual(u):
        return static_equations(bearing, u, w_bar)[0]

    def solve(f, u0):
        if bearing.pinned:
            u, step = newton_pinned(bearing, w_bar, u0)
            return u, (step, full_film(bearing))
        return newton_tilting(bearing, w_bar, u0)

    u0 = lax.stop_gradient(newton_start(bearing, w_bar))
    u, (last_step, film) = lax.custom_root(residual, u0, solve, _common.tangent_solve, has_aux=True)
    newton_ok = lax.stop_gradient(last_step) <= NEWTON_STEP_TOL

    phi, _, e_perp = pad_frames(bearing)
    r = relative_positions(bearing, u)
    loaded = lax.stop_gradient(jnp.einsum("ki,ki->k", r, e_perp) > 0) | bearing.pinned

    def one(ph, rk, film_k):
        def f(s):
            F, ok, _ = pad_force(bearing, ph, s[:2], s[2:], film_k)
            return F, ok

        Jk, ok = jax.jacfwd(f, has_aux=True)(jnp.concatenate([rk, jnp.zeros(2)]))
        return Jk[:, :2], Jk[:, 2:], ok

    A, B, film_ok = jax.vmap(one)(phi, r, lax.stop_gradient(film))
    A = jnp.where(loaded[:, None, None], A, 0.0)
    B = jnp.where(loaded[:, None, None], B, 0.0)
    K_full, C_full = full_matrices(bearing, speed, A, B)
    if bearing.pinned:
        K, C = K_full[:2, :2], C_full[:2, :2]
    else:
        K, C = _condense(K_full, C_full, speed, bearing.pad_inertia)

    x, y = u[0] * c, u[1] * c
    rp = bearing.lever()
    tilt = jnp.where(loaded, u[2:] * c / rp, 0.0) if not bearing.pinned else jnp.zeros_like(phi)
    e, attitude, sommerfeld = _common.summary(bearing, speed, u, load)
    h_min = jnp.where(loaded, thinnest_film(bearing, r), jnp.inf)
    film_ok = jnp.all(jnp.where(loaded, film_ok, True))
    converged = newton_ok & film_ok & jnp.all(h_min > bearing.min_film)
    return TiltingEquilibrium(
        K, C, x, y, e, attitude, sommerfeld, converged, tilt, K_full, C_full, loaded, h_min
    )


def _condense(K_full, C_full, w, inertia):
    """``Z_jj - sum_k Z_jk Z_kj / Z_kk`` of ``Z = K + i w C - w^2 diag(0, 0, I_p..)``: the 2 x 2
    K(w) = Re, C(w) = Im / w (module docstring)."""
    Z = K_full + 1j * w * C_full
    Zkk = jnp.diagonal(Z)[2:] - w**2 * inertia
    # an unloaded pad (its rows and columns exactly zero, no inertia) carries nothing: dropped
    Zkk = jnp.where(Zkk == 0, 1.0, Zkk)
    Zr = Z[:2, :2] - jnp.einsum("ik,kj->ij", Z[:2, 2:] / Zkk[None, :], Z[2:, :2])
    return jnp.real(Zr), jnp.imag(Zr) / w


def condense(K_full: Any, C_full: Any, frequency: Any, pad_inertia: Any = 0.0):
    """The frequency-dependent 2 x 2 coefficients ``(K(w), C(w))`` from the full journal +
    pad-tilt matrices (module docstring), at ONE excitation frequency ``w`` > 0 (rad/s);
    traceable and differentiable."""
    return _condense(jnp.asarray(K_full), jnp.asarray(C_full), frequency, pad_inertia)


@jax.jit
def _frequency_batch(K_full, C_full, frequencies, inertia):
    per_speed = jax.vmap(_condense, in_axes=(None, None, 0, None))
    return jax.vmap(per_speed, in_axes=(0, 0, None, None))(K_full, C_full, frequencies, inertia)


def frequency_coefficients(bearing: TiltingPad, result: TiltingEquilibrium, frequencies: Any):
    """K(w), C(w) (each (n_speeds, n_freq, 2, 2)) at the excitation ``frequencies`` (rad/s, >
    0) for every speed of ``result`` (from ``coefficients``), with the bearing's pad inertia.
    A pinned bearing's coefficients do not depend on the frequency (no pad DOFs).

    Example: at w = speed this gives the synchronous coefficients again (the bearing of the
    ``TiltingPad`` example), to rounding: the two are different compiled programs, which round
    the condensation differently (cond(Z_pp) eps relative to the largest coefficient, ~1e-13
    here; checked to 1e-10):
      >>> import math
      >>> import numpy as np
      >>> from jaxrotor.bearings import TiltingPad, coefficients, frequency_coefficients
      >>> b = TiltingPad(diameter=0.1, length=0.05, clearance=75e-6, viscosity=0.02,
      ...                n_pads=4, pad_arc=math.radians(80), pivot_angle=math.radians(45),
      ...                preload=0.3)
      >>> r = coefficients(b, 300.0, [0.0, -5000.0])
      >>> K, C = frequency_coefficients(b, r, [150.0, 300.0])
      >>> err = np.abs(K[0, 1] - r.K[0]).max() / np.abs(r.K[0]).max()  # normwise: kxy ~ 0
      >>> K.shape, bool(err < 1e-10)
      ((1, 2, 2, 2), True)
    """
    w = np.atleast_1d(_validate.speed_values(frequencies, "frequency_coefficients", "frequencies"))
    if w.size == 0 or not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise _validate.FieldError(
            f"frequency_coefficients: field 'frequencies' must be finite and > 0 rad/s, got "
            f"{w.tolist()}.",
            field="frequencies",
        )
    n = bearing.n_pads + 2
    K_full = jnp.reshape(jnp.asarray(result.K_full), (-1, n, n))
    C_full = jnp.reshape(jnp.asarray(result.C_full), (-1, n, n))
    if bearing.pinned:
        shape = (K_full.shape[0], w.size, 2, 2)
        return (
            np.array(np.broadcast_to(np.asarray(K_full)[:, None, :2, :2], shape)),
            np.array(np.broadcast_to(np.asarray(C_full)[:, None, :2, :2], shape)),
        )
    K, C = _frequency_batch(K_full, C_full, jnp.asarray(w), jnp.asarray(bearing.pad_inertia))
    return np.asarray(K), np.asarray(C)


@_xla.jit_hot  # Newton over Reynolds solves: run-time bound (jaxrotor._xla)
def _batch(bearing: TiltingPad, speeds: jax.Array, loads: jax.Array) -> TiltingEquilibrium:
    return jax.vmap(operating_point, in_axes=(None, 0, 0))(bearing, speeds, loads)


def coefficients(bearing: TiltingPad, speeds: Any, load: Any) -> TiltingEquilibrium:
    """Static equilibrium (journal and pad tilts) and the synchronous coefficients at each
    speed, with the full journal + pad-tilt matrices (``TiltingEquilibrium``).

    One compiled call for the whole speed grid (``vmap`` of ``operating_point``). With concrete
    inputs, raises ``ValueError`` naming the field for a load the film cannot carry at some
    speed (a pad film below ``bearing.min_film``: ``load``), for loaded pads that cannot hold the
    journal (fewer than two, or all on one line, the others unloaded: ``preload``), for an
    equilibrium not found (``load``) and for bad speeds or loads; under ``jit``/``grad`` the
    status is in ``converged``.

    Args:
      bearing: the ``TiltingPad``.
      speeds: journal speed(s), rad/s, > 0.
      load: (2,) or (n_speeds, 2) static load on the journal (N).
    """
    concrete = not _validate.any_traced((bearing, speeds, load))
    if not concrete:
        return _common.traced_batch(_batch, bearing, speeds, load)
    speeds_h = np.atleast_1d(_common.check_speed(speeds))
    load_h = _common.check_load(load, speeds_h.size)
    out = jax.tree_util.tree_map(
        np.asarray, _batch(bearing, jnp.asarray(speeds_h), jnp.asarray(load_h))
    )
    bad = np.flatnonzero(~out.converged)
    if bad.size:
        i = int(bad[0])
        more = f" (and {bad.size - 1} more speeds)" if bad.size > 1 else ""
        where = f"load {load_h[i].tolist()} N at speed {speeds_h[i]:.6g} rad/s{more}"
        state = (
            f"eccentricity {float(out.eccentricity[i]):.3g}, Sommerfeld number "
            f"{float(out.sommerfeld[i]):.3g}, thinnest film {float(np.min(out.min_film[i])):.3g} c"
        )
        if np.min(out.min_film[i]) <= bearing.min_film:
            raise _validate.FieldError(
                f"coefficients: the film cannot carry the {where}: no equilibrium with every "
                f"pad's film above min_film = {bearing.min_film} c ({state}). Lower the load or "
                f"raise the speed, viscosity, length or diameter, or reduce the clearance.",
                field="load",
            )
        piv = np.asarray(bearing.pivots())[out.loaded[i]]
        held = (
            piv.size >= 2
            and np.linalg.matrix_rank(np.stack([np.cos(piv), np.sin(piv)]), tol=1e-6) == 2
        )
        if not bearing.pinned and not held:
            raise _validate.FieldError(
                f"coefficients: under the {where} only pad(s) "
                f"{np.flatnonzero(out.loaded[i]).tolist()} stay loaded: a tilting pad's force "
                f"passes through its pivot, so these cannot hold the journal across their "
                f"pivot line (the others have no tilt equilibrium and carry nothing; {state}). "
                f"Raise the preload (typically 0.2-0.5) or use more pads.",
                field="preload",
            )
        raise _validate.FieldError(
            f"coefficients: no equilibrium found for the {where} ({state}; pads loaded: "
            f"{out.loaded[i].tolist()}). Newton's method did not converge: with little preload "
            f"or an offset pivot a pad near unloading can snap between carrying load and "
            f"swinging open, leaving no equilibrium of the model; raise the preload or change "
            f"the load or speed.",
            field="load",
        )
    return out


def film_force(
    bearing: TiltingPad,
    speed: Any,
    q: Any,
    qdot: Any = None,
) -> jax.Array:
    """The generalized film forces ``(F_x, F_y, M_1..M_n)`` (N, N m) at the generalized
    coordinates ``q = (x, y, alpha_1..alpha_n)`` (m, rad) and rates ``qdot`` (default 0), speed
    ``speed`` rad/s (traceable; no checks). ``K_full = -d/dq``, ``C_full = -d/dqdot`` of this
    at the equilibrium."""
    q = jnp.asarray(q, dtype=jnp.float64)
    qdot = jnp.zeros_like(q) if qdot is None else jnp.asarray(qdot, dtype=jnp.float64)
    return _film_force_jit(bearing, jnp.asarray(speed, dtype=jnp.float64), q, qdot)


@_xla.jit_hot  # Reynolds solves of every pad: run-time bound (jaxrotor._xla)
def _film_force_jit(bearing: TiltingPad, speed, q, qdot):
    c = bearing.clearance
    phi, _, e_perp = pad_frames(bearing)
    rp = bearing.lever()
    m = bearing.preload
    _, e_phi, _ = pad_frames(bearing)
    r = q[None, :2] / c + (m / (1 - m)) * e_phi + (rp * q[2:] / c)[:, None] * e_perp
    rdot = (qdot[None, :2] + (rp * qdot[2:])[:, None] * e_perp) / (c * speed)
    F = jax.vmap(lambda ph, rk, vk: pad_force(bearing, ph, rk, vk)[0])(phi, r, rdot)
    S = bearing.scale(speed)
    return S * jnp.concatenate([F.sum(0), rp * jnp.einsum("ki,ki->k", F, e_perp)])
