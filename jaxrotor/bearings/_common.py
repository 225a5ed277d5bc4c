"""What the bearing types of ``jaxrotor.bearings`` share (``journal.PlainJournal``,
``tilting.TiltingPad``): the checks of the film's fields, the force scale, the checked speeds and
loads of ``coefficients``, the equilibrium's summary numbers, and the Newton loop and implicit
tangent solve of ``operating_point``. Internal: the bearing modules call these; users call
theirs."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NoReturn

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from .. import _validate
from . import reynolds


def check_film(bearing: Any, owner: str) -> None:
    """``diameter``, ``length``, ``clearance`` (m) and ``viscosity`` (Pa s) > 0, stored as
    float64 (``FieldError`` naming the field)."""
    for name in ("diameter", "length", "clearance"):
        object.__setattr__(
            bearing, name, _validate.positive(getattr(bearing, name), name, owner, unit="m")
        )
    object.__setattr__(
        bearing, "viscosity", _validate.positive(bearing.viscosity, "viscosity", owner, unit="Pa s")
    )


def check_counts(bearing: Any, owner: str, lows: tuple[tuple[str, int], ...]) -> None:
    """Each static count ``(name, low)`` (``n_theta``, ``n_z``, ...) is an integer >= low."""
    for name, low in lows:
        v = getattr(bearing, name)
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < low:
            raise _validate.FieldError(
                f"{owner}: field '{name}' must be an integer >= {low}, got {v!r}.",
                field=name,
            )


def check_cavitation(bearing: Any, owner: str) -> None:
    """``cavitation`` is one of ``reynolds.CAVITATION``."""
    if bearing.cavitation not in reynolds.CAVITATION:
        raise _validate.FieldError(
            f"{owner}: field 'cavitation' must be one of {reynolds.CAVITATION}, got "
            f"{bearing.cavitation!r}.",
            field="cavitation",
        )


def raise_thick_film(owner: str, clearance: str) -> NoReturn:
    """The clearance is not small against the journal radius (``clearance``: its value and
    ratio, as text): ``FieldError`` on 'clearance'."""
    raise _validate.FieldError(
        f"{owner}: field 'clearance' is {clearance}; the thin-film (Reynolds) model needs "
        f"c/R << 1 (typically 1e-3). Check the value and its units (m).",
        field="clearance",
    )


def force_scale(bearing: Any, speed: Any) -> jax.Array:
    """The force scale ``mu speed R L (R/c)^2`` (N) of the dimensionless film forces."""
    R = 0.5 * bearing.diameter
    return bearing.viscosity * speed * R * bearing.length * (R / bearing.clearance) ** 2


def check_speed(speed: Any) -> np.ndarray:
    """The concrete journal speeds of ``coefficients``: finite and > 0 rad/s."""
    s = _validate.speed_values(speed, "coefficients", "speeds")
    if s.size == 0 or not np.all(np.isfinite(s)) or np.any(s <= 0):
        raise _validate.FieldError(
            f"coefficients: field 'speeds' must be finite and > 0 rad/s (the journal spins "
            f"counter-clockwise, from x towards y; mirror the model for the other sense); got "
            f"{s.tolist()}.",
            field="speeds",
        )
    return s


def check_load(load: Any, n_speeds: int) -> np.ndarray:
    """The concrete static load of ``coefficients``: (2,) or (n_speeds, 2) N, not zero;
    returned as (n_speeds, 2)."""
    load_h = _validate.float_array(load, "load", "coefficients")
    if not (np.ndim(load_h) in (1, 2) and np.shape(load_h)[-1] == 2):
        raise _validate.FieldError(
            "coefficients: field 'load' must have shape (2,) or (n_speeds, 2) (N).", field="load"
        )
    load_h = np.broadcast_to(np.asarray(load_h), (n_speeds, 2))
    if np.any(np.hypot(load_h[:, 0], load_h[:, 1]) == 0):
        raise _validate.FieldError(
            "coefficients: field 'load' is zero; give the static load the bearing carries (N), "
            "e.g. (0, -m g): it sets the eccentricity, on which the coefficients depend.",
            field="load",
        )
    return load_h


def traced_batch(batch: Callable, bearing: Any, speeds: Any, load: Any) -> Any:
    """``coefficients`` under a transformation: ``batch`` (a jitted ``vmap`` of
    ``operating_point``) over the speeds, the load broadcast to each (no checks)."""
    speeds = jnp.atleast_1d(jnp.asarray(speeds, dtype=jnp.float64))
    load = jnp.broadcast_to(jnp.asarray(load, dtype=jnp.float64), (speeds.shape[0], 2))
    return batch(bearing, speeds, load)


def summary(bearing: Any, speed: Any, u: jax.Array, load: jax.Array) -> tuple[jax.Array, ...]:
    """The eccentricity ``|(X, Y)|`` of the journal at ``u = (X, Y, ...)`` (units c), the
    attitude angle (rad, from the load's direction to the journal's displacement, in the
    direction of rotation) and the Sommerfeld number ``mu N L D (R/c)^2 / W``."""
    e = jnp.sqrt(u[:2] @ u[:2])
    attitude = (
        jnp.mod(jnp.arctan2(u[1], u[0]) - jnp.arctan2(load[1], load[0]) + jnp.pi, 2 * jnp.pi)
        - jnp.pi
    )
    wmag = jnp.sqrt(load @ load)
    R = 0.5 * bearing.diameter
    c = bearing.clearance
    sommerfeld = (
        bearing.viscosity * speed / (2 * jnp.pi) * bearing.length * bearing.diameter * (R / c) ** 2
    ) / wmag
    return e, attitude, sommerfeld


def newton_loop(
    body: Callable, u0: jax.Array, tol: float, max_steps: int
) -> tuple[jax.Array, jax.Array]:
    """``lax.while_loop`` of a Newton ``body((u, step, k)) -> (u, step, k)`` from ``u0`` while
    the last step is above ``tol`` and fewer than ``max_steps`` were taken; returns ``(u,
    size of the last step)`` (``inf`` before the first)."""

    def cond(state):
        _, step, k = state
        return (step > tol) & (k < max_steps)

    u, step, _ = lax.while_loop(cond, body, (u0, jnp.array(jnp.inf), jnp.array(0)))
    return u, step


def tangent_solve(g: Callable, y: jax.Array) -> jax.Array:
    """``lax.custom_root``'s tangent solve: the linear map ``g``'s dense Jacobian, solved."""
    return jnp.linalg.solve(jax.jacfwd(g)(y), y)
