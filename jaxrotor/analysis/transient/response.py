r"""Time response to given forces: ``time_response`` (ROSS's ``run_time_response``, compiled).

``M q'' + (C(Omega) + Omega G) q' + (K(Omega) + Omega' G) q = f(t)`` from ``(d0, v0)`` at
t = 0, at a constant driving speed or along a speed profile (``operators``), with the force
history given at uniform sample times (``forces[i]`` at ``times[i]``, linear in between). The
step is the sample spacing divided by ``substeps``; the displacements of every DOF (or of the
chosen ``dofs``) are returned at the sample times. No rule chooses the step here: the caller's
sampling is the step, as in ROSS (``schemes.period_error_at`` tells its accuracy).
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from ..._pytree import pytree_dataclass
from ..._validate import any_traced, float_array, is_traced
from ...model.system import System
from . import integrator, operators, reduction
from .profiles import Ramp, Table
from .runup import check_int, check_run, divisor_segments
from .schemes import GeneralizedAlpha, Scheme, check_scheme


@pytree_dataclass(meta=("dofs",))
class TimeResponse:
    """``times`` (n_t,) s, ``displacements`` (n_t, len(dofs)) m or rad, ``velocities`` (same),
    ``residual`` (n_t - 1,) of each sample's last step, ``step`` (s); ``dofs`` the global DOF
    indices recorded (static)."""

    times: Any
    displacements: Any
    velocities: Any
    residual: Any
    step: Any
    dofs: tuple[int, ...] = ()


def _time_response_core(system, profile, table, dt, basis, d0, v0, plan, scheme, dofs):
    if basis is None:
        ops = operators.full_operators(system)
        to_state, from_state = None, None
    else:
        ops = operators.reduced_operators(system, basis)
        b = jnp.asarray(basis)
        to_state, from_state = b, b.T
    h = dt / plan.decimate
    n_t = table.shape[0]
    tab = table if from_state is None else table @ from_state.T  # forces in the coordinates
    sel = np.asarray(dofs)

    def force(t, s, ds, th):
        x = t / dt
        i = jnp.clip(jnp.floor(x).astype(jnp.int32), 0, n_t - 2)
        frac = x - i
        return tab[i] * (1.0 - frac) + tab[i + 1] * frac

    def output(d, v, a, t, s):
        if to_state is None:
            return t, d[sel], v[sel]
        return t, to_state[sel] @ d, to_state[sel] @ v

    if from_state is not None:  # initial state projected (M-orthonormal basis: B^T M q)
        m_full = operators.full_operators(system).M
        d0, v0 = from_state @ (m_full @ d0), from_state @ (m_full @ v0)
    (t, d, v), res = integrator.integrate(ops, scheme, plan, h, profile, force, output, d0, v0)
    return t, d, v, res, h


_core_jit = jax.jit(_time_response_core, static_argnames=("plan", "scheme", "dofs"))


def time_response(
    system: System,
    speed: Any,
    forces: Any,
    times: Any,
    *,
    d0: Any = None,
    v0: Any = None,
    dofs: Any = None,
    substeps: int = 1,
    scheme: Scheme | None = None,
    corrections: int = 2,
    segment_samples: int | None = None,
    modes: reduction.Reduction | None = None,
) -> TimeResponse:
    """Response to the force history ``forces`` (n_t, n_dof; N, N m) at uniform ``times``
    (n_t,; from 0, s), from ``(d0, v0)`` (default rest), at the constant driving speed
    ``speed`` (rad/s) or along a ``Ramp``/``Table`` profile.

    ``substeps`` steps per sample interval; ``dofs`` the global DOFs recorded (default all);
    ``modes``: a ``reduction.Reduction`` to integrate the reduced model instead (the initial
    state is projected with ``B^T M``). Compiled once per (structure, n_t, substeps, dofs).
    """
    owner = "time_response"
    operators.check_time_domain(system, owner)
    scheme = check_scheme(GeneralizedAlpha(0.9) if scheme is None else scheme, owner)
    n = system.n_dof
    f = float_array(forces, "forces", owner)
    t = float_array(times, "times", owner)
    if np.ndim(t) != 1 or np.shape(t)[0] < 2:
        raise ValueError(f"{owner}: times must be 1-D with at least 2 samples (s).")
    if np.shape(f) != (np.shape(t)[0], n):
        raise ValueError(
            f"{owner}: forces must have shape (len(times), n_dof) = ({np.shape(t)[0]}, {n}), "
            f"got {np.shape(f)}."
        )
    if not is_traced(t):
        th = np.asarray(t)
        dt = (th[-1] - th[0]) / (len(th) - 1)
        if th[0] != 0 or not np.allclose(np.diff(th), dt, rtol=1e-9, atol=0):
            raise ValueError(f"{owner}: times must be uniform and start at 0.")
    xp = jnp if is_traced(t) else np  # concrete input: numpy (no small programs to compile)
    dt = (xp.asarray(t)[-1] - xp.asarray(t)[0]) / (np.shape(t)[0] - 1)
    if isinstance(speed, Ramp | Table):
        profile = speed
    else:
        w = float_array(speed, "speed", owner)
        if np.shape(w) != ():
            raise ValueError(f"{owner}: speed must be a number (rad/s) or a Ramp/Table profile.")
        end = float(np.asarray(t)[-1]) if not is_traced(t) else 1.0
        profile = Ramp(w, w, end)
    substeps = check_int(substeps, "substeps", owner)
    corrections = check_int(corrections, "corrections", owner)
    n_save = np.shape(t)[0] - 1
    if segment_samples is None:  # at most 64 factorisations
        seg = divisor_segments(n_save)
    else:
        seg = check_int(segment_samples, "segment_samples", owner)
    if n_save % seg:
        raise ValueError(f"{owner}: the {n_save} intervals must split into segments of {seg}.")
    plan = integrator.Plan(n_save // seg, seg, substeps, corrections)
    sel = tuple(range(n)) if dofs is None else tuple(int(i) for i in np.atleast_1d(dofs))
    z = np.zeros(n)
    d0 = z if d0 is None else float_array(d0, "d0", owner, shape=(n,))
    v0 = z if v0 is None else float_array(v0, "v0", owner, shape=(n,))
    basis = None if modes is None else jax.device_put(np.asarray(modes.basis))
    out = _core_jit(system, profile, f, dt, basis, d0, v0, plan, scheme, sel)
    if not any_traced((system, f, t, d0, v0, profile)):
        out = tuple(np.asarray(x) for x in out)
        check_run(owner, out[3], out[1], out[2])
    tt, d, v, res, h = out
    return TimeResponse(tt, d, v, res, h, sel)
