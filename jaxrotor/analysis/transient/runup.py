r"""Run-up and coast-down through the criticals: ``run_up``, ``RunUp``.

The driving speed ``Omega(t)`` is prescribed (``profiles.Ramp`` or ``profiles.Table``); shaft s
turns at ``r_s Omega(t)`` through the angle ``r_s theta(t)``, ``theta = int_0^t Omega dt``.
The equation integrated (``operators``) is::

    M q'' + (C(Omega) + Omega G) q' + (K(Omega) + Omega' G) q = f(t)

with every speed-dependent element at its own shaft's instantaneous speed and the unbalance
forces from the physical definition. An unbalance ``m e`` at angle ``phi_0`` (global axes,
t = 0) on shaft s sits at ``phi = phi_0 + r_s theta(t)``; the force it puts on its node is
minus the mass times the acceleration of its offset ``e (cos phi, sin phi)``::

    f_u = m e (phi'^2 cos phi + phi'' sin phi),   f_v = m e (phi'^2 sin phi - phi'' cos phi)

with ``phi' = r_s Omega``, ``phi'' = r_s Omega'``: the centrifugal term and the tangential
term of the angular acceleration. At constant speed this is exactly the harmonic force of
``jaxrotor.analysis.harmonic`` (``F_u = m e w^2 e^{i sigma phi_0}``, ``F_v = -i sigma F_u``).

The rigid-body twist of the train is left free (the prescribed speed is the nominal rotation;
``q`` is the motion about it): unbalance forces have no component along it.

Step and sampling (``schemes.step_size``): ``h`` gives a relative period error of at most
``period_error`` up to ``max_frequency``, the highest frequency the run retains: by default the
highest 1x excitation frequency of the run (``max_s |r_s| max Omega``), the frequency of both
the forced response and of the free vibration a critical leaves behind. Modes above it (in the
full model, or kept in a reduced one) are not resolved: their response is quasi-static (the
scheme reproduces a static load exactly) and the generalised-alpha scheme damps their free
vibration; a reduced model should keep the modes up to ``max_frequency``.
The duration is split into ``n_segments x samples x decimate`` steps (``integrator.Plan``,
rounded up, so ``h`` is at most the rule's); a sample is saved every ``decimate`` steps
(default: about 10 per period of ``max_frequency``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from ... import assembly, dofs
from ..._pytree import pytree_dataclass
from ..._validate import any_traced, is_traced
from ...elements.gear import mesh_vector
from ...model.components import Unbalance
from ...model.system import System
from ...solve import grid
from ..harmonic import check_unbalances
from . import integrator, operators, reduction, signals
from .profiles import Ramp, Table, check_profile
from .schemes import GeneralizedAlpha, Scheme, check_scheme, step_size


def unbalance_columns(system: System, unbalances: Sequence[Unbalance]) -> np.ndarray:
    """Global DOFs ``(n_u, 2)`` (u, v) of each unbalance's node."""
    return np.array([[system.dof(u.shaft, u.node, d) for d in ("u", "v")] for u in unbalances])


def unbalance_forces(
    system: System,
    unbalances: Sequence[Unbalance],
    speed: ArrayLike,
    accel: ArrayLike,
    angle: ArrayLike,
) -> jax.Array:
    """(n_u, 2) forces ``(f_u, f_v)`` of the unbalances at driving speed ``speed``, rate
    ``accel`` and driver angle ``angle`` (module docstring)."""
    ratios = system.speed_ratios()
    idx = np.array([system.shaft_index(u.shaft) for u in unbalances])
    r = jnp.asarray(ratios)[idx]
    me = jnp.stack([jnp.asarray(u.magnitude, dtype=jnp.float64) for u in unbalances])
    phi0 = jnp.stack([jnp.asarray(u.angle, dtype=jnp.float64) for u in unbalances])
    phi = phi0 + r * angle
    w, dw = r * speed, r * accel
    c, s = jnp.cos(phi), jnp.sin(phi)
    return jnp.stack([me * (w * w * c + dw * s), me * (w * w * s - dw * c)], axis=-1)


def mesh_rows(system: System) -> tuple[np.ndarray, jax.Array, jax.Array, jax.Array]:
    """For each gear mesh: its 6 global DOFs ``[u1, v1, u2, v2, theta_z1, theta_z2]``, the mesh
    vector ``h`` (compression ``delta = h . q``), stiffness and damping (traced leaves)."""
    spin = dict(zip(system.topology.shaft_names, system.topology.spin, strict=True))
    idx, hs, ks, cs = [], [], [], []
    for g in system.gears:
        a = system.node_dofs(g.driving_shaft, g.driving_node)
        b = system.node_dofs(g.driven_shaft, g.driven_node)
        t = dofs.TRANSLATION
        idx.append(np.r_[a[t], b[t], a[dofs.TORSION], b[dofs.TORSION]])
        hs.append(
            mesh_vector(
                g.driving_base_radius,
                g.driven_base_radius,
                g.pressure_angle,
                g.center_angle,
                float(spin[g.driving_shaft]),
            )
        )
        ks.append(jnp.asarray(g.stiffness, dtype=jnp.float64))
        cs.append(jnp.asarray(g.damping, dtype=jnp.float64))
    if not idx:
        z = jnp.zeros((0,))
        return np.zeros((0, 6), dtype=np.int64), jnp.zeros((0, 6)), z, z
    return np.stack(idx), jnp.stack(hs), jnp.stack(ks), jnp.stack(cs)


@pytree_dataclass(meta=("probe_names", "scheme", "n_modes", "plan"))
class RunUp:
    """The result of ``run_up``: probe orbits against time and speed.

    Attributes:
      times: (n,) sample times (s), from 0.
      speeds: (n,) driving speed at each sample (rad/s).
      displacements: (n, n_probes, 2) ``(u, v)`` of each probe (m).
      mesh_forces: (n, n_meshes) dynamic mesh force ``k_m delta + c_m delta'`` of each gear
        mesh (N; the motion about the nominal rotation: its oscillation shows the torsional
        resonances the 1x lines cross).
      residual: (n - 1,) relative residual of the last step of each sample (``integrator``).
      step: the time step h (s).
      reduction_error: (n_probes,) steady-response error of the reduced model at each probe
        (``reduction.reduction_error``), or None for the full model.
      probe_names: the probes' names (static).
      scheme: the scheme's name; n_modes: modes of a reduced run (0: full model);
      plan: ``(n_segments, samples, decimate)``.
    """

    times: Any
    speeds: Any
    displacements: Any
    mesh_forces: Any
    residual: Any
    step: Any
    reduction_error: Any = None
    probe_names: tuple[str, ...] = ()
    scheme: str = ""
    n_modes: int = 0
    plan: tuple[int, int, int] = (0, 0, 0)

    def probe_index(self, probe: str | int) -> int:
        if isinstance(probe, int | np.integer):
            return int(probe)
        if probe not in self.probe_names:
            raise ValueError(f"RunUp: no probe {probe!r}; probes are {list(self.probe_names)}.")
        return self.probe_names.index(probe)

    def orbit(self, probe: str | int) -> jax.Array:
        """(n, 2) ``(u, v)`` of a probe (m)."""
        return self.displacements[:, self.probe_index(probe)]

    def radius(self, probe: str | int) -> jax.Array:
        """(n,) orbit radius ``sqrt(u^2 + v^2)`` (m); a safe square root (gradient 0 at 0)."""
        return signals.safe_norm(self.orbit(probe))

    def peak(self, probe: str | int) -> tuple[jax.Array, jax.Array, jax.Array]:
        """``(largest radius (m), driving speed (rad/s) and time (s) where it occurs)``. The
        radius is differentiable (the sample of the maximum)."""
        r = self.radius(probe)
        i = signals.array_module(r).argmax(r)
        return r[i], self.speeds[i], self.times[i]

    def envelope(self, probe: str | int, n_bins: int = 200) -> tuple[np.ndarray, np.ndarray]:
        """The run-up Bode plot: ``(mean speed, largest radius)`` of ``n_bins`` equal time
        windows (numpy)."""
        return signals.envelope(np.asarray(self.speeds), np.asarray(self.radius(probe)), n_bins)

    def waterfall(
        self, probe: str | int, window: int = 256, direction: str = "u"
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(speeds, frequencies (Hz), amplitudes (m))`` of a probe: Hann-windowed spectra of
        ``window`` samples, half overlapping (``signals.waterfall``)."""
        k = {"u": 0, "v": 1}
        if direction not in k:
            raise ValueError(f"RunUp.waterfall: direction must be 'u' or 'v', got {direction!r}.")
        x = np.asarray(self.orbit(probe))[:, k[direction]]
        return signals.waterfall(np.asarray(self.times), np.asarray(self.speeds), x, window)


def check_int(value: object, name: str, owner: str, low: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < low:
        raise ValueError(f"{owner}: {name} must be an integer >= {low}, got {value!r}.")
    return int(value)


#: Largest relative step residual a concrete run accepts (``run_up`` raises above it): the
#: segments' factors did not serve (too few segments or corrections for the change of the
#: matrices), or the run is not finite. Typical runs stay below 1e-11.
RESIDUAL_TOL = 1e-6


def check_run(owner: str, residual: ArrayLike, *arrays: ArrayLike) -> None:
    """Host side: raise ``ValueError`` if a concrete run is not finite or its step residual
    exceeds ``RESIDUAL_TOL`` (naming the fix)."""
    res = np.asarray(residual)
    if not all(np.all(np.isfinite(np.asarray(a))) for a in (res, *arrays)):
        raise ValueError(
            f"{owner}: the run is not finite (a bearing table that does not cover a shaft's "
            f"speed gives NaN coefficients, or the model is unstable at these speeds); check the "
            f"speed range and the model's stability (jaxrotor.modal)."
        )
    if res.size and float(res.max()) > RESIDUAL_TOL:
        raise ValueError(
            f"{owner}: the residual corrections did not converge (relative step residual "
            f"{float(res.max()):.2e} > {RESIDUAL_TOL:g}): the matrices change too much within a "
            f"segment; give more segments (smaller segment_samples) or more corrections."
        )


def divisor_segments(n_save: int, most: int = 64) -> int:
    """Samples per segment: the smallest divisor of ``n_save`` that gives at most ``most``
    segments."""
    return next(k for k in range(-(-n_save // most), n_save + 1) if n_save % k == 0)


def make_plan(
    duration: float,
    h_max: float,
    decimate: int,
    segment_samples: int | None,
    corrections: int,
    newton: int = 0,
) -> integrator.Plan:
    """The smallest plan whose step is at most ``h_max`` over ``duration``: saved samples every
    ``decimate`` steps, segments of ``segment_samples`` samples (default: at most 64 segments)."""
    n_steps = max(1, math.ceil(duration / h_max * (1.0 - 1e-12)))
    n_save = max(1, math.ceil(n_steps / decimate))
    if segment_samples is None:
        segment_samples = max(1, math.ceil(n_save / 64))
    n_seg = max(1, math.ceil(n_save / segment_samples))
    return integrator.Plan(n_seg, int(segment_samples), int(decimate), int(corrections), newton)


def _run_up_core(system, unbalances, profile, basis, plan, scheme, probes, duration):
    """The traced run (see ``run_up``)."""
    if basis is None:
        ops = operators.full_operators(system)
        to_state = None
    else:
        ops = operators.reduced_operators(system, basis)
        to_state = jnp.asarray(basis)
    n = system.n_dof
    cols = unbalance_columns(system, unbalances).reshape(-1)
    probe_rows = np.array([[system.dof(s, nd, d) for d in ("u", "v")] for s, nd in probes])
    mesh_idx, mesh_h, mesh_k, mesh_c = mesh_rows(system)

    def rows_of(index: np.ndarray, weights=None) -> jax.Array:
        """Rows (len, n_state) of global-DOF functionals (unit at ``index`` or ``weights``)."""
        out = jnp.zeros((index.shape[0], n))
        w = jnp.ones(index.shape) if weights is None else weights
        out = out.at[np.arange(index.shape[0])[:, None], index].add(w)
        return out if to_state is None else out @ to_state

    force_rows = rows_of(cols[:, None])  # (2 n_u, n_state): the force pattern transposed
    out_rows = rows_of(probe_rows.reshape(-1)[:, None])
    mesh_out = rows_of(mesh_idx, mesh_h) if mesh_idx.shape[0] else None
    h = jnp.asarray(duration, dtype=jnp.float64) / plan.n_steps

    def force(t, s, ds, th):  # the coefficients of the patterns force_rows.T
        return unbalance_forces(system, unbalances, s, ds, th).reshape(-1)

    def output(d, v, a, t, s):
        disp = (out_rows @ d).reshape(len(probes), 2)
        mesh = (
            jnp.zeros((0,))
            if mesh_out is None
            else mesh_k * (mesh_out @ d) + mesh_c * (mesh_out @ v)
        )
        return t, s, disp, mesh

    zero = jnp.zeros(ops.size)
    (t, s, disp, mesh), res = integrator.integrate(
        ops, scheme, plan, h, profile, force, output, zero, zero, force_matrix=force_rows.T
    )
    return t, s, disp, mesh, res, h


_core_jit = jax.jit(_run_up_core, static_argnames=("plan", "scheme", "probes"))


def run_up(
    system: System,
    unbalances: Sequence[Unbalance],
    profile: Ramp | Table,
    probes: Any,
    *,
    scheme: Scheme | None = None,
    max_frequency: float | None = None,
    period_error: float = 1e-3,
    n_steps: int | None = None,
    decimate: int | None = None,
    segment_samples: int | None = None,
    corrections: int = 2,
    modes: int | reduction.Reduction | None = None,
    reduction_speeds: int = 24,
) -> RunUp:
    """Run-up or coast-down of ``system`` along ``profile`` with the unbalance forces of
    ``unbalances`` (module docstring), from rest, in one compiled ``lax.scan``.

    Args:
      probes: where to record ``(u, v)``: ``jaxrotor.Probe``s or ``(shaft, node)`` pairs.
      scheme: ``schemes.GeneralizedAlpha(0.9)`` (default) or ``schemes.Newmark()``.
      max_frequency, period_error: the step rule (``schemes.step_size``); default
        ``max_frequency``: the highest 1x excitation frequency of the run.
      n_steps: the number of steps instead of the rule (then ``h = duration / n_steps``; give
        it, with ``decimate``, to call ``run_up`` under ``jax.grad`` with a traced duration).
      decimate: steps per saved sample (default: ~10 samples per period of ``max_frequency``).
      segment_samples: saved samples per factorisation of the effective matrix (default: at
        most 64 factorisations per run); ``corrections``: residual corrections per step. A
        concrete run raises ``ValueError`` if it is not finite or its step residual exceeds
        ``RESIDUAL_TOL`` (under a transformation: check ``RunUp.residual``).
      modes: ``None`` (full model), the number of modes of a modal reduction (at the profile's
        mid speed, with the static correction of every unbalance's load), or a
        ``reduction.Reduction``.
      reduction_speeds: speeds at which a reduced model's steady-response error is measured
        (0: not measured; host solves, outside the compiled run).

    Returns:
      ``RunUp``. Compiled once per (structure, plan, scheme, probes): new parameter values,
      profiles or durations of the same plan reuse the program.
    """
    owner = "run_up"
    operators.check_time_domain(system, owner)
    unbalances = check_unbalances(system, unbalances)
    profile = check_profile(profile, owner)
    scheme = check_scheme(GeneralizedAlpha(0.9) if scheme is None else scheme, owner)
    keys, _ = grid.probe_keys(system, probes, owner)
    names = tuple(
        getattr(p, "name", f"{s}:{n}") for p, (s, n) in zip(_as_list(probes), keys, strict=True)
    )
    corrections = check_int(corrections, "corrections", owner)
    duration = profile.end
    concrete = not any_traced((profile, system))
    red = None
    if modes is not None:
        if isinstance(modes, reduction.Reduction):
            red = modes
        else:
            if not concrete:
                raise ValueError(
                    f"{owner}: under a transformation give modes=transient.modal_basis(...) "
                    f"(computed outside it), not a number of modes."
                )
            lo, hi = profile.speed_bounds()
            red = reduction.modal_basis(
                system,
                check_int(modes, "modes", owner),
                speed=0.5 * (lo + hi),
                loads=reduction.load_patterns(system, unbalances),
            )
    if not is_traced(duration) and not any_traced(profile):
        lo, hi = profile.speed_bounds()
        assembly.check_speed_range(system, np.array([lo, hi]))
    if n_steps is None:
        if is_traced(duration):
            raise ValueError(f"{owner}: with a traced profile give n_steps= and decimate=.")
        lo, hi = profile.speed_bounds()
        w_exc = float(np.max(np.abs(np.asarray(system.speed_ratios())))) * hi
        w_max = w_exc if max_frequency is None else float(max_frequency)
        h_max = step_size(scheme, w_max, period_error)
        if decimate is None:
            decimate = max(1, int(2 * math.pi / (w_max * h_max) / 10))
        plan = make_plan(float(duration), h_max, decimate, segment_samples, corrections)
    else:
        n_steps = check_int(n_steps, "n_steps", owner)
        decimate = check_int(1 if decimate is None else decimate, "decimate", owner)
        if n_steps % decimate:
            raise ValueError(f"{owner}: n_steps={n_steps} must be a multiple of decimate.")
        n_save = n_steps // decimate
        seg = divisor_segments(n_save) if segment_samples is None else segment_samples
        if n_save % seg:
            raise ValueError(f"{owner}: the {n_save} samples must split into whole segments.")
        plan = integrator.Plan(n_save // seg, seg, decimate, corrections)
    basis = None if red is None else jax.device_put(np.asarray(red.basis))
    out = _core_jit(system, unbalances, profile, basis, plan, scheme, keys, duration)
    if concrete:  # results on the host: post-processing compiles nothing
        out = tuple(np.asarray(x) for x in out)
        check_run(owner, out[4], out[2], out[3])
    t, s, disp, mesh, res, h = out
    err = None
    if red is not None and concrete and reduction_speeds:
        lo, hi = profile.speed_bounds()
        speeds = np.linspace(max(lo, 1e-3 * hi), hi, reduction_speeds)
        err = reduction.reduction_error(system, unbalances, red, speeds, keys)
    return RunUp(
        times=t,
        speeds=s,
        displacements=disp,
        mesh_forces=mesh,
        residual=res,
        step=h,
        reduction_error=err,
        probe_names=names,
        scheme=scheme.name,
        n_modes=0 if red is None else red.n_modes,
        plan=(plan.n_segments, plan.samples, plan.decimate),
    )


def _as_list(probes):
    if hasattr(probes, "shaft") or (
        isinstance(probes, tuple) and len(probes) == 2 and isinstance(probes[0], str)
    ):
        return [probes]
    return list(probes)
