r"""The compiled time stepper: one ``lax.scan`` over segments, samples and steps.

Each step solves the scheme's equation (``schemes``) for the displacement increment
``Delta = d_{n+1} - d_n`` (incremental form: the absolute angles of a start-up grow to 1e4 rad,
the increments stay small)::

    A Delta = b,   A = m0 M + c0 C(t_{n+1}) + k0 K(t_{n+1})   (``Scheme.coefficients``)
    b = (1 - alpha_f) f_{n+1} + alpha_f (f - K d - C v)_n - M ((1 - alpha_m) a_hat + alpha_m a_n)
        - (1 - alpha_f) (K_{n+1} d_n + C_{n+1} v_hat)

with the predictors ``a_hat = -(v_n + h (1/2 - beta) a_n) / (beta h)`` and ``v_hat = v_n + h (1 -
gamma) a_n + h gamma a_hat`` (so that ``a_{n+1} = a_hat + Delta / (beta h^2)``, ``v_{n+1} =
v_hat + gamma Delta / (beta h)``); ``(f - K d - C v)_n`` is carried from the step before.

Factorisation. ``A`` changes every step when the matrices depend on the speed (gyroscopics
``Omega G``, ``Omega' G``, speed-table bearings). It is inverted once per *segment* (a fixed
number of saved samples), at the segment's mid-time speed (``A_ref``, LU through
``jaxrotor.solve.Dense``; the inverse carries the derivative ``-A^-1 dA A^-1``), and the
segment's step matrices are precomputed from it::

    P = A_ref^-1 B_ref   (b = B_ref x + (the change since the reference), x = (d, v, a[, (f - K
                          d - C v)_n][, c_{n+1}]): the state, the carried force, the force
                          coefficients c of f = F c; B_ref with the reference's K, C)
    H = A_ref^-1 G,   H_S = A_ref^-1 R^T

Each step solves the exact ``A(t_{n+1}) = A_ref + E``, ``E = e G + R^T D_S R`` (the change of
the gyroscopic and speed-dependent terms since the reference), by the fixed-point iteration
(residual correction written with the precomputed products)::

    Delta_0 = w = P x,   Delta_{i+1} = w + H (g - e Delta_i) + H_S (g_S - D_S R Delta_i)

with ``g``, ``g_S`` the change of the gyroscopic and speed-table terms of ``b`` since the
reference. It contracts by ``rho = |A_ref^-1 E|`` per correction: the error after ``c``
corrections is ``rho^(c+1)``. A step costs ``(3 + c) n^2`` (Newmark) or ``(4 + 1 + c) n^2``
(generalised-alpha: the carried force is updated from the equation of motion, ``(f - K d - C
v)_{n+1} = (M a_{n+1-alpha_m} - alpha_f (f - K d - C v)_n) / (1 - alpha_f)``, one product with
``M``) multiply-adds in ``c + 2`` matrix products (before: ``14 n^2`` in ``c + 3``).
The relative residual ``|b - A(t_{n+1}) Delta|_inf / |b|_inf`` with the exact matrices is
computed at the last step of every saved sample (``residual``: ``b`` and ``A`` from the matrices
themselves), so the run measures how well the segments' inverses served, their rounding
(~cond(A) EPS) included. A constant ``A`` (no gyroscopics, no speed tables: a torsional model)
is inverted once and needs no correction. Derivatives are those of the iteration (the
inverse's derivative is exact), which converge to the implicit derivative as the iterates do.

Nonlinear torques (start-up). A generalised force ``E^T tau(E d, E v, t)`` acting on a few DOFs
(``E``: k x n rows; ``tau_i`` depends on the i-th DOF's angle and speed only) is solved
implicitly: with ``W = A^-1 E^T`` (refined twice) the increment is
``Delta = A^-1 b + (1 - alpha_f) W tau_{n+1}`` and ``y = E Delta`` solves the k-dimensional
equation ``y = E A^-1 b + (1 - alpha_f) E W tau(E d_n + y, E v_hat + c y, t_{n+1})`` (``c =
gamma / (beta h)``), by a fixed number of Newton iterations (the Jacobian ``I - (1 - alpha_f) E
W diag(tau')``, the diagonal by one ``jax.jvp``). Only for a constant ``A``.

Memory. Samples are saved every ``decimate`` steps; the scan body of a sample and of a segment
are ``jax.checkpoint``-ed, so reverse-mode differentiation stores one state per segment and per
sample of the segment being recomputed, not one per step: memory ~ (segments + samples per
segment + decimate) x state + saved outputs, whatever the number of steps.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
from jax import lax

from ...solve import Dense
from .operators import Operators
from .schemes import Scheme

_DENSE = Dense()


class Plan(NamedTuple):
    """The static shape of a run: ``n_segments x samples x decimate`` steps."""

    n_segments: int
    samples: int
    decimate: int
    corrections: int = 1
    newton: int = 0

    @property
    def n_steps(self) -> int:
        return self.n_segments * self.samples * self.decimate

    @property
    def n_save(self) -> int:
        return self.n_segments * self.samples


class Torque(NamedTuple):
    """A nonlinear generalised force ``E^T tau(E d, E v, t)`` on a few DOFs (start-up)."""

    rows: Any  # (k, n) E
    tau: Callable[[jax.Array, jax.Array, jax.Array], jax.Array]


class _Segment(NamedTuple):
    """What a segment's steps share: ``A_ref^-1`` and the products precomputed from it (``P``,
    ``H``, ``H_S``), the exact matrices for the samples' residuals (``A_ref``, ``G``, ``M``
    stacked), the reference speed, rate and speed-dependent part, and ``W = A^-1 E^T``
    (torques)."""

    inverse: jax.Array
    p: jax.Array
    h: Any
    hs: Any
    ops: jax.Array  # (A_ref, G, M) stacked, or (A_ref, M) without gyroscopics
    speed: jax.Array
    accel: jax.Array
    part: Any
    w: Any


def _small_solve(a: jax.Array, b: jax.Array) -> jax.Array:
    """``a^-1 b`` for a small k x k ``a`` close to the identity (the torques' Newton matrix
    ``I - S diag(tau')``, ``S ~ h^2 / J``), by Gauss elimination unrolled over the static k:
    elementwise operations only, cheap to compile and to differentiate."""
    k = a.shape[0]
    a = jnp.concatenate([a, b[:, None]], axis=1)
    for i in range(k):
        a = a.at[i].set(a[i] / a[i, i])
        a = a - jnp.outer(jnp.where(jnp.arange(k) == i, 0.0, a[:, i]), a[i])
    return a[:, k]


@jax.custom_jvp
def _inverse(a: jax.Array) -> jax.Array:
    """``a^-1`` from ``jaxrotor.solve.Dense``'s LU, differentiable: ``d(a^-1) = -a^-1 da a^-1``
    (``Dense.init`` itself stops the derivative). Each step's solves are then products with the
    segment's precomputed matrices: a few large operations instead of triangular solves, which
    is what a ``lax.scan`` step on a CPU is limited by."""
    f = _DENSE.init(a)
    return _DENSE.apply(f, jnp.eye(a.shape[0], dtype=a.dtype))


@_inverse.defjvp
def _inverse_jvp(primals, tangents):
    (a,), (da,) = primals, tangents
    x = _inverse(a)
    return x, -(x @ (da @ x))


def integrate(
    ops: Operators,
    scheme: Scheme,
    plan: Plan,
    h: jax.Array,
    drive: Callable | None,
    force: Callable,
    output: Callable,
    d0: jax.Array,
    v0: jax.Array,
    torque: Torque | None = None,
    force_matrix: Any = None,
) -> tuple[Any, jax.Array]:
    """Integrate from ``(d0, v0)`` at t = 0 over ``plan.n_steps`` steps of ``h``.

    ``drive(t) -> (Omega, Omega', theta)`` (None for a speed-independent model), ``force(t,
    Omega, Omega', theta) -> f`` (n,), or the coefficients ``c`` (p,) of ``f = F c`` when the
    patterns ``force_matrix`` ``F`` (n, p) are given (the segments then precompute ``A^-1 F``);
    ``output(d, v, a, t, Omega) -> pytree`` saved at t = 0 and after every ``decimate`` steps.
    Returns ``(outputs, residual)``: the outputs stacked ``(n_save + 1, ...)`` and the relative
    residual ``(n_save,)`` of each sample's last step.
    """
    am, af, beta, gamma = scheme.alpha_m, scheme.alpha_f, scheme.beta, scheme.gamma
    m0, c0, k0 = scheme.coefficients(h)
    cv = gamma / (beta * h)
    interpolate = af != 0.0
    if torque is not None and ops.varying:
        raise ValueError("integrate: nonlinear torques need speed-independent matrices")
    gyro = ops.gyroscopic
    restrict = ops.restrict
    # the predictors, linear in (v, a): a_hat = a1 v + a2 a, v_hat = b1 v + b2 a, and the
    # mass term's argument x_m = (1 - alpha_m) a_hat + alpha_m a = u1 v + u2 a
    a1, a2 = -1.0 / (beta * h), -(0.5 - beta) / beta
    b1, b2 = 1.0 + h * gamma * a1, h * (1.0 - gamma) + h * gamma * a2
    u1, u2 = (1.0 - am) * a1, (1.0 - am) * a2 + am
    # (M, k0 K, k0 C, k0 G): the exact right-hand side of the residual, in one batched product
    stacked = jnp.stack([ops.M, k0 * ops.K, k0 * ops.C] + ([k0 * ops.G] if gyro else []))
    f_mat = None if force_matrix is None else jnp.asarray(force_matrix)

    def products_of(mats, xs):
        return jnp.einsum("kij,kj->ki", mats, jnp.stack(xs))

    def speed_at(t):
        if drive is None:
            z = jnp.zeros_like(t)
            return z, z, z
        return drive(t)

    def full_force(fc):
        return fc if f_mat is None else f_mat @ fc

    def tau_at(d, v, t):
        if torque is None:
            return None
        return torque.tau(torque.rows @ d, torque.rows @ v, t)

    def external(f, tau):
        return f if tau is None else f + torque.rows.T @ tau

    # ------------------------------------------------------------------ the initial state
    t0 = jnp.zeros_like(h)
    s0, ds0, th0 = speed_at(t0)
    part0 = ops.speed_part(s0)
    f0 = external(full_force(force(t0, s0, ds0, th0)), tau_at(d0, v0, t0))
    g0 = ops.apply(part0, s0, ds0, None, v0, d0)
    m_inv = _inverse(ops.M)
    acc0 = m_inv @ (f0 - g0)
    for _ in range(2):  # refined: rounding of the inverse
        acc0 = acc0 + m_inv @ (f0 - g0 - ops.M @ acc0)

    eye = jnp.eye(ops.size, dtype=ops.M.dtype)

    def segment_at(t):
        s, ds, _ = speed_at(t)
        part = ops.speed_part(s)
        a = ops.matrix(part, s, ds, m0, c0, k0)
        inv = _inverse(a)
        # b = B x + (the change of the speed-dependent terms since the reference) with the
        # reference's K, C (gyroscopic and speed-table terms in): B = [-k0 K, -(u1 M + k0 b1 C),
        # -(u2 M + k0 b2 C), alpha_f I, (1 - alpha_f) F]
        k_ref, c_ref = ops.K, ops.C
        if gyro:
            k_ref, c_ref = k_ref + ds * ops.G, c_ref + s * ops.G
        if part is not None:
            k_ref = k_ref + restrict.T @ (part[0] @ restrict)
            c_ref = c_ref + restrict.T @ (part[1] @ restrict)
        blocks = [-k0 * k_ref, -(u1 * ops.M + k0 * b1 * c_ref), -(u2 * ops.M + k0 * b2 * c_ref)]
        if interpolate:
            blocks.append(af * eye)
        if f_mat is not None:
            blocks.append((1.0 - af) * f_mat)
        mats = jnp.stack([a, ops.G, ops.M] if gyro else [a, ops.M])
        w = None
        if torque is not None:
            et = torque.rows.T
            w = inv @ et
            w = w + inv @ (et - a @ w)
            w = w + inv @ (et - a @ w)
        return _Segment(
            inv,
            inv @ jnp.concatenate(blocks, axis=1),
            inv @ ops.G if gyro else None,
            None if part is None else inv @ restrict.T,
            mats,
            s,
            ds,
            part,
            w,
        )

    def step(carry, k, seg: _Segment, final: bool):
        """One step; ``final``: also the exact residual (the last step of a sample)."""
        d, v, a, fg = carry
        t1 = (k + 1).astype(h.dtype) * h
        s1, ds1, th1 = speed_at(t1)
        part = ops.speed_part(s1)
        fc = force(t1, s1, ds1, th1)
        a_hat = a1 * v + a2 * a
        v_hat = b1 * v + b2 * a
        xs = [d, v, a] + ([fg] if interpolate else []) + ([fc] if f_mat is not None else [])
        w = seg.p @ jnp.concatenate(xs)
        if f_mat is None:
            w = w + (1.0 - af) * (seg.inverse @ fc)
        # A(t_{n+1}) - A_ref = e G + R^T D_S R, and the matching change of b: g, g_S
        delta = w
        if gyro:
            e = c0 * (s1 - seg.speed) + k0 * (ds1 - seg.accel)
            g = -k0 * ((s1 - seg.speed) * v_hat + (ds1 - seg.accel) * d)
        if part is not None:
            k_s, c_s = part
            dk, dc = k_s - seg.part[0], c_s - seg.part[1]
            g_s = -k0 * (dk @ (restrict @ d) + dc @ (restrict @ v_hat))
            d_s = c0 * dc + k0 * dk
        for _ in range(plan.corrections if ops.varying else 0):
            upd = w
            if gyro:
                upd = upd + seg.h @ (g - e * delta)
            if part is not None:
                upd = upd + seg.hs @ (g_s - d_s @ (restrict @ delta))
            delta = upd
        tau1 = None
        if torque is not None:
            rows = torque.rows
            y_lin, d_e, v_e = rows @ delta, rows @ d, rows @ v_hat
            s_mat = (1.0 - af) * (rows @ seg.w)

            def tau_y(y):
                return torque.tau(d_e + y, v_e + cv * y, t1)

            y = y_lin
            for _ in range(plan.newton):
                # tau_i depends on DOF i only: its Jacobian is diagonal, one JVP gives it
                tau, slope = jax.jvp(tau_y, (y,), (jnp.ones_like(y),))
                y = y - _small_solve(
                    jnp.eye(y.shape[0]) - s_mat * slope[None, :], y - y_lin - s_mat @ tau
                )
            tau1 = torque.tau(d_e + y, v_e + cv * y, t1)
            delta = delta + (1.0 - af) * (seg.w @ tau1)
        d1 = d + delta
        v1 = v_hat + cv * delta
        acc1 = a_hat + delta / (beta * h * h)
        if interpolate:
            # (f - K d - C v)_{n+1} from the equation of motion at t_{n+1-alpha}
            fg1 = (ops.M @ ((1.0 - am) * acc1 + am * a) - af * fg) / (1.0 - af)
        else:
            fg1 = fg
        if not final:
            return (d1, v1, acc1, fg1), None
        # the exact residual: b and A(t_{n+1}) Delta from the matrices themselves
        xm = u1 * v + u2 * a
        parts = [xm, d, v_hat] + ([s1 * v_hat + ds1 * d] if gyro else [])
        y = products_of(stacked, parts)
        rhs = (1.0 - af) * external(full_force(fc), tau1) - y[0] - jnp.sum(y[1:], axis=0)
        if interpolate:
            rhs = rhs + af * fg
        if gyro:
            z = products_of(seg.ops[:2], [delta, e * delta])
            a_delta = z[0] + z[1]
        else:
            a_delta = seg.ops[0] @ delta
        if part is not None:
            rhs = rhs - k0 * (restrict.T @ (k_s @ (restrict @ d) + c_s @ (restrict @ v_hat)))
            a_delta = a_delta + restrict.T @ (d_s @ (restrict @ delta))
        r = rhs - a_delta
        res = jnp.max(jnp.abs(r)) / jnp.maximum(jnp.max(jnp.abs(rhs)), jnp.finfo(h.dtype).tiny)
        return (d1, v1, acc1, fg1), (t1, s1, res)

    def sample(carry, j, seg):
        first = j * plan.decimate
        if plan.decimate > 1:
            carry, _ = lax.scan(
                lambda c, k: step(c, k, seg, False), carry, first + jnp.arange(plan.decimate - 1)
            )
        carry, (t, s, res) = step(carry, first + plan.decimate - 1, seg, True)
        d, v, a, _ = carry
        return carry, (output(d, v, a, t, s), res)

    sample = jax.checkpoint(sample)

    fixed = None if ops.varying else segment_at(t0)

    def segment(carry, i):
        first = i * plan.samples
        if fixed is None:
            mid = (first.astype(h.dtype) + 0.5 * plan.samples) * plan.decimate * h
            seg = segment_at(mid)
        else:
            seg = fixed
        return lax.scan(lambda c, j: sample(c, j, seg), carry, first + jnp.arange(plan.samples))

    segment = jax.checkpoint(segment)
    fg0 = f0 - g0
    carry0 = (d0, v0, acc0, fg0)
    _, (outs, res) = lax.scan(segment, carry0, jnp.arange(plan.n_segments))
    outs = jax.tree_util.tree_map(lambda x: x.reshape(plan.n_save, *x.shape[2:]), outs)
    first = output(d0, v0, acc0, t0, s0)
    outs = jax.tree_util.tree_map(lambda a, b: jnp.concatenate([a[None], b]), first, outs)
    return outs, res.reshape(plan.n_save)
