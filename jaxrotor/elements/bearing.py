"""Eight-coefficient bearings: constant or tabulated against shaft speed, to ground or inter-shaft.

A bearing acts on the lateral DOFs ``[u, v]`` (m) of a node with the force on the shaft::

    f = -[[kxx, kxy], [kyx, kyy]] [u, v]^T - [[cxx, cxy], [cyx, cyy]] [u', v']^T

(N/m and N·s/m). An inter-shaft bearing between node a and node b acts on the relative motion
``[u_a - u_b, v_a - v_b]``, so its 4 x 4 matrices on ``[u_a, v_a, u_b, v_b]`` are
``[[k, -k], [-k, k]]`` (Hibner 1975, "Dynamic response of viscous-damped multi-shaft jet
engines", J. Aircraft 12, 305-312).

Speed tables: each coefficient is given at strictly increasing speeds (rad/s, magnitude of the
speed the table refers to) and interpolated linearly, which is differentiable with respect to
the table values. A speed outside the table is an error unless the bearing was built with
``clamp=True`` (then the end values are held). Inside traced code the out-of-range check cannot
raise, so out-of-range entries become NaN there and the public entry points report them.
"""

from __future__ import annotations

import jax.numpy as jnp

COEFFICIENTS = ("kxx", "kxy", "kyx", "kyy", "cxx", "cxy", "cyx", "cyy")


def interpolate_coefficients(speeds, table, speed, clamp):
    """Coefficients at ``speed`` from a table.

    Args:
      speeds: (n,) strictly increasing table speeds (rad/s); n = 1 means constant coefficients.
      table: (8, n) coefficients in the order of ``COEFFICIENTS``.
      speed: scalar speed (rad/s, >= 0).
      clamp: hold the end values outside the table (static bool); otherwise NaN there.

    Returns:
      ``(K, C)``, each 2 x 2.
    """
    n = speeds.shape[0]
    if n == 1:
        values = table[:, 0]
    else:
        # Linear interpolation, as jnp.interp but one segment search for all 8 rows (a compare
        # and sum over the n - 2 interior knots; cheaper to compile than n-row searchsorted).
        i = jnp.sum(speed >= speeds[1:-1])
        x0, x1 = speeds[i], speeds[i + 1]
        t = jnp.clip((speed - x0) / (x1 - x0), 0.0, 1.0)
        values = table[:, i] * (1.0 - t) + table[:, i + 1] * t
        if not clamp:
            tol = 1e-9 * jnp.maximum(jnp.abs(speeds[-1]), 1.0)
            outside = (speed < speeds[0] - tol) | (speed > speeds[-1] + tol)
            values = jnp.where(outside, jnp.nan, values)
    k = values[:4].reshape(2, 2)
    c = values[4:].reshape(2, 2)
    return k, c


def relative(k):
    """4 x 4 inter-shaft matrix on ``[u_a, v_a, u_b, v_b]`` from a 2 x 2 coefficient matrix."""
    return jnp.block([[k, -k], [-k, k]])
