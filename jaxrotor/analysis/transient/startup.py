r"""Torsional start-up of a motor-driven train: ``start_up``, ``StartUp``.

The torsional model is the theta_z DOFs of the train with the gear centres held (the
``lateral="fixed"`` model of ``jaxrotor.torsional_frequencies``): ``M_t``, ``K_t``, ``C_t`` are
the theta_z rows and columns of the assembled matrices (shaft torsion, disk polar inertias, the
gear mesh's ``k_m s^2 [r_b1, r_b2]^T [r_b1, r_b2]`` and its damping). The angles are absolute
(the rigid-body rotation included), so the speed comes out of the equations of motion::

    M_t theta'' + C_t theta' + K_t theta = e_m sigma_m T_m(sigma_m theta_m', ...)
                                           - sum_l e_l sigma_l T_l(sigma_l theta_l', ...)

``sigma``: the spin sense of the node's shaft (+1 about +Z, -1 about -Z, a counter-rotating
driven shaft); ``T_m`` the motor torque, ``T_l`` the absorbed load torques (``torques``). The
model is linear but for the torques, which depend on the speeds (and, for a synchronous motor,
on the angle and the time); the integrator solves them implicitly at every step (a k x k Newton
iteration on the torque DOFs, ``integrator``). The train starts from rest.

Outputs, at every saved sample:

* the torque in each shaft element, ``sigma_s k_e (theta_i - theta_{i+1})`` with ``k_e = G J /
  L`` (``-K_t[i, i+1]``): positive when the element carries torque towards its higher node in
  the shaft's spin sense (power flowing that way);
* the torque of each gear mesh on its driving gear, ``r_b1 (k_m delta + c_m delta')`` with the
  torsional compression ``delta = s (r_b1 theta_1 + r_b2 theta_2)`` (``jaxrotor.elements.gear``):
  positive when it transmits power;
* the speed of each shaft (its node 0, in its spin sense), and the motor and load torques.

Rated torque ratios refer each element to the torque it carries at the rated point, ``T_rated
|r_motor| / |r_s|`` (the same power at every shaft's speed). ``StartUp.passages`` gives where
the excitation lines cross the torsional natural frequencies: each shaft's 1x and, for a
synchronous motor, twice the slip frequency.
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
from ...model.system import System
from . import integrator, reduction, signals
from .operators import Operators, check_time_domain, speed_dofs
from .profiles import Table
from .runup import check_int, check_run, make_plan
from .schemes import GeneralizedAlpha, Scheme, check_scheme, step_size
from .torques import LOADS, MOTORS, SynchronousMotor


@pytree_dataclass(meta=("shaft", "node"))
class Drive:
    """A torque model acting at a node: ``(shaft, node, model)``."""

    shaft: str
    node: int
    model: Any


def _drives(system: System, items, kinds, what: str, owner: str) -> tuple[Drive, ...]:
    if isinstance(items, Drive) or (
        isinstance(items, tuple) and len(items) == 3 and isinstance(items[0], str)
    ):
        items = [items]
    out = []
    for it in items:
        if not (isinstance(it, tuple | list) and len(it) == 3):
            raise ValueError(f"{owner}: each {what} is (shaft, node, torque model), got {it!r}.")
        shaft, node, model = it
        system.dof(shaft, node, "theta_z")  # raises naming the shaft/node
        if not isinstance(model, kinds):
            raise ValueError(
                f"{owner}: the {what} model must be one of "
                f"{[k.__name__ for k in kinds]} (jaxrotor.analysis.transient.torques), got "
                f"{type(model).__name__}."
            )
        out.append(Drive(shaft, int(node), model))
    if not out:
        raise ValueError(f"{owner}: give at least one {what}.")
    return tuple(out)


def torsional_dofs(system: System) -> np.ndarray:
    """Global indices of every theta_z: of the nodes (in node order), then of the element-owned
    DOFs (``System.dof_mask``)."""
    return np.flatnonzero(system.dof_mask("torsional"))


def torsional_operators(system: System) -> Operators:
    """``M_t, K_t, C_t`` (traced): the theta_z block of the assembled constant matrices."""
    tz = torsional_dofs(system)
    const = assembly.constant_matrices(system)
    pick = np.ix_(tz, tz)
    m, k, c = const.M[pick], const.K[pick], const.C[pick]
    return Operators(m, k, c, jnp.zeros_like(m), None, system, (), False)


def element_rows(system: System, k_t: jax.Array) -> tuple[jax.Array, tuple[tuple[str, int], ...]]:
    """Rows (n_el, n_t) giving each shaft element's torque from the twists, and the labels
    ``(shaft, first node)`` of the elements."""
    spin = system.topology.spin
    rows, labels, pos = [], [], 0
    n_t = k_t.shape[0]
    for s, (shaft, n_nodes) in enumerate(zip(system.shafts, system.topology.n_nodes, strict=True)):
        for i in range(n_nodes - 1):
            a, b = pos + i, pos + i + 1
            ke = -k_t[a, b]
            rows.append(spin[s] * ke * (jnp.zeros(n_t).at[a].set(1.0).at[b].set(-1.0)))
            labels.append((shaft.name, i))
        pos += n_nodes
    return jnp.stack(rows), tuple(labels)


def mesh_torque_rows(system: System) -> tuple[jax.Array, jax.Array, jax.Array]:
    """Rows (n_g, n_t) of ``r_b1 delta`` (torsional compression times the driving base radius)
    and the meshes' stiffness and damping."""
    n_t = len(torsional_dofs(system))
    spin = dict(zip(system.topology.shaft_names, system.topology.spin, strict=True))
    first = {
        s.name: off // dofs.PER_NODE
        for s, off in zip(system.shafts, system.topology.offsets, strict=True)
    }
    rows, ks, cs = [], [], []
    for g in system.gears:
        a = first[g.driving_shaft] + g.driving_node
        b = first[g.driven_shaft] + g.driven_node
        sgn = float(spin[g.driving_shaft])
        rb1, rb2 = jnp.asarray(g.driving_base_radius), jnp.asarray(g.driven_base_radius)
        rows.append(jnp.zeros(n_t).at[a].set(sgn * rb1 * rb1).at[b].set(sgn * rb1 * rb2))
        ks.append(jnp.asarray(g.stiffness, dtype=jnp.float64))
        cs.append(jnp.asarray(g.damping, dtype=jnp.float64))
    if not rows:
        z = jnp.zeros((0,))
        return jnp.zeros((0, n_t)), z, z
    return jnp.stack(rows), jnp.stack(ks), jnp.stack(cs)


@pytree_dataclass(meta=("element_labels", "mesh_labels", "scheme", "n_modes", "plan"))
class StartUp:
    """The result of ``start_up`` (module docstring for the signs).

    Attributes:
      times: (n,) s. shaft_speeds: (n, n_shafts) rad/s, each shaft's node 0 in its spin sense.
      motor_speed: (n,) rad/s. motor_torque, load_torque: (n,) and (n, n_loads) N m.
      element_torques: (n, n_elements) N m, every shaft element (``element_labels``).
      mesh_torques: (n, n_meshes) N m on each mesh's driving gear (``mesh_labels``).
      rated_torques: (n_elements,) and mesh_rated: (n_meshes,) the rated-point torques, or None.
      residual: (n - 1,) relative residual of the last step of each sample. step: h (s).
    """

    times: Any
    shaft_speeds: Any
    motor_speed: Any
    motor_torque: Any
    load_torque: Any
    element_torques: Any
    mesh_torques: Any
    residual: Any
    step: Any
    rated_torques: Any = None
    mesh_rated: Any = None
    element_labels: tuple[tuple[str, int], ...] = ()
    mesh_labels: tuple[str, ...] = ()
    scheme: str = ""
    n_modes: int = 0
    plan: tuple[int, int, int] = (0, 0, 0)

    def peak_torques(self) -> jax.Array:
        """(n_elements,) largest ``|torque|`` of each shaft element over the run (N m)."""
        xp = signals.array_module(self.element_torques)
        return xp.max(xp.abs(self.element_torques), axis=0)

    def peak_mesh_torques(self) -> jax.Array:
        """(n_meshes,) largest ``|torque|`` of each gear mesh (N m)."""
        xp = signals.array_module(self.mesh_torques)
        return xp.max(xp.abs(self.mesh_torques), axis=0)

    def peak_ratios(self) -> tuple[jax.Array, jax.Array]:
        """Peak / rated torque of every shaft element and mesh (``rated_torque`` needed)."""
        if self.rated_torques is None:
            raise ValueError("StartUp.peak_ratios: run start_up with rated_torque=... (N m).")
        return self.peak_torques() / self.rated_torques, self.peak_mesh_torques() / self.mesh_rated

    def cycles_above(self, element: int, threshold: float) -> int:
        """Number of half-cycles (local maxima of ``|torque|``) of a shaft element above
        ``threshold`` (N m), on the saved samples (numpy)."""
        x = np.abs(np.asarray(self.element_torques)[:, element])
        peaks = (x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:]) & (x[1:-1] > threshold)
        return int(np.sum(peaks))

    def driving_profile(self, system: System) -> Table:
        """The driving speed this start-up found, as a ``profiles.Table`` for ``run_up``: the
        lateral run-up at the free speed of the torsional equations of motion (issue item 2:
        "free"). ``Omega(t)`` is the first shaft's speed divided by its ``|speed ratio|``, at
        the saved samples, torsional vibration included (the unbalances then turn with the
        shaft's actual angle, to the Table's piecewise-linear interpolation). The coupling is
        one way: the lateral motion's reaction on the spin (the unbalance forces' torque
        about the axis, second order in the orbit) is left out. A momentary reversal of the
        first shaft near standstill (its torsional vibration while the train is still at rest)
        is clipped to 0: the lateral model's spin sense is fixed (numpy; concrete runs)."""
        r0 = abs(float(np.asarray(system.speed_ratios())[0]))
        w = np.asarray(self.shaft_speeds)[:, 0] / r0
        return Table(np.asarray(self.times, dtype=float), np.maximum(w, 0.0))

    def passages(
        self, natural_frequencies: ArrayLike, ratios: ArrayLike, motor: Any = None
    ) -> list[dict]:
        """Where the excitation lines cross the natural frequencies (rad/s): each shaft's 1x
        (``ratios``: |speed ratio| per shaft relative to the motor's shaft) and, for a
        ``SynchronousMotor``, twice the slip frequency. A list of ``{"line", "frequency",
        "time", "motor_speed"}`` (numpy; first crossing of each)."""
        t = np.asarray(self.times)
        w = np.asarray(self.motor_speed)
        lines = {f"1x shaft {i}": abs(float(r)) * w for i, r in enumerate(np.asarray(ratios))}
        if isinstance(motor, SynchronousMotor):
            lines["2x slip"] = np.asarray(motor.pulsation_frequency(w))
        out = []
        for name, x in lines.items():
            for f in np.asarray(natural_frequencies):
                d = x - f
                hit = np.flatnonzero(np.sign(d[1:]) != np.sign(d[:-1]))
                if hit.size:
                    i = hit[0]
                    out.append(
                        {
                            "line": name,
                            "frequency": float(f),
                            "time": float(t[i + 1]),
                            "motor_speed": float(w[i + 1]),
                        }
                    )
        return out


def _start_up_core(system, motor, loads, basis, plan, scheme, duration):
    tz = torsional_dofs(system)
    full = torsional_operators(system)
    if basis is None:
        ops, to_state = full, None
    else:
        b = jnp.asarray(basis)
        ops = Operators(
            b.T @ full.M @ b, b.T @ full.K @ b, b.T @ full.C @ b, None, None, system, (), False
        )
        to_state = b
    local = {int(g): i for i, g in enumerate(tz)}
    spin = dict(zip(system.topology.shaft_names, system.topology.spin, strict=True))
    drives = (motor, *loads)
    n_t = len(tz)
    e_rows = (
        jnp.zeros((len(drives), n_t))
        .at[np.arange(len(drives)), [local[system.dof(d.shaft, d.node, "theta_z")] for d in drives]]
        .set(1.0)
    )
    sig = jnp.asarray([float(spin[d.shaft]) for d in drives])
    sign = jnp.asarray([1.0] + [-1.0] * len(loads))  # motor drives, loads brake

    def state_rows(x):
        return x if to_state is None else x @ to_state

    def tau(theta, omega, t):
        vals = [d.model(sig[i] * omega[i], sig[i] * theta[i], t) for i, d in enumerate(drives)]
        return sign * sig * jnp.stack(vals)

    el_rows, _ = element_rows(system, full.K)
    m_rows, m_k, m_c = mesh_torque_rows(system)
    first = np.array([off // dofs.PER_NODE for off in system.topology.offsets])
    spd_rows = (
        jnp.zeros((len(first), n_t))
        .at[np.arange(len(first)), first]
        .set(jnp.asarray(system.topology.spin, dtype=jnp.float64))
    )
    el_s, m_s, spd_s, e_s = (state_rows(x) for x in (el_rows, m_rows, spd_rows, e_rows))
    h = jnp.asarray(duration, dtype=jnp.float64) / plan.n_steps

    def force(t, s, ds, th):  # no external force but the torques
        return jnp.zeros(0)

    def output(d, v, a, t, s):
        tq = tau(e_s @ d, e_s @ v, t) * sign * sig  # back to each model's own sense
        motor_speed = sig[0] * (e_s[0] @ v)
        return t, spd_s @ v, motor_speed, el_s @ d, m_k * (m_s @ d) + m_c * (m_s @ v), tq

    zero = jnp.zeros(ops.size)
    (t, speeds, w_m, el, mesh, tq), res = integrator.integrate(
        ops,
        scheme,
        plan,
        h,
        None,
        force,
        output,
        zero,
        zero,
        integrator.Torque(e_s, tau),
        force_matrix=jnp.zeros((ops.size, 0)),
    )
    return t, speeds, w_m, el, mesh, tq, res, h


_core_jit = jax.jit(_start_up_core, static_argnames=("plan", "scheme"))


def start_up(
    system: System,
    motor: tuple,
    loads: Sequence[tuple] | tuple,
    duration: float,
    *,
    rated_torque: float | None = None,
    scheme: Scheme | None = None,
    max_frequency: float | None = None,
    n_frequencies: int = 2,
    period_error: float = 1e-3,
    n_steps: int | None = None,
    decimate: int | None = None,
    newton: int = 4,
    modes: int | reduction.Reduction | None = None,
) -> StartUp:
    """Torsional start-up from rest over ``duration`` (s) (module docstring).

    Args:
      motor: ``(shaft, node, model)`` with a motor model of ``torques`` (``InductionMotor``,
        ``TableMotor``, ``SynchronousMotor``, ``ConstantTorque``).
      loads: one or more ``(shaft, node, model)`` load torques (``QuadraticLoad``,
        ``TableLoad``, ``ConstantTorque``).
      rated_torque: the motor's rated torque (N m) for the peak ratios.
      max_frequency, n_frequencies, period_error: the step rule (``schemes.step_size``);
        default ``max_frequency``: the highest of the ``n_frequencies`` lowest torsional
        natural frequencies (gear centres fixed) and, for a synchronous motor, its
        pulsation at standstill.
      n_steps, decimate: an explicit plan (needed under ``jax.grad`` with a traced duration).
      newton: Newton iterations per step for the torques (quadratic convergence; 4 reach
        rounding for the smooth curves here).
      modes: None (the full torsional model), or a number of torsional modes (plus the static
        correction of the motor and load torques), or a ``reduction.Reduction`` of the
        torsional DOFs.
    """
    owner = "start_up"
    check_time_domain(system, owner)
    if set(speed_dofs(system)) & set(torsional_dofs(system).tolist()):
        raise ValueError(f"{owner}: a speed-dependent element acts on theta_z DOFs.")
    (motor,) = _drives(system, [motor], MOTORS, "motor", owner)
    loads = _drives(system, loads, LOADS, "load", owner)
    scheme = check_scheme(GeneralizedAlpha(0.9) if scheme is None else scheme, owner)
    newton = check_int(newton, "newton", owner)
    concrete = not any_traced((system, motor, loads, duration))
    red = None
    tz = torsional_dofs(system)
    if modes is not None:
        if isinstance(modes, reduction.Reduction):
            red = modes
        else:
            if not concrete:
                raise ValueError(f"{owner}: under a transformation give a Reduction as modes=.")
            mats = assembly.assemble(system, 0.0)
            pick = np.ix_(tz, tz)
            loads_t = np.zeros((len(tz), 1 + len(loads)))
            for j, d in enumerate((motor, *loads)):
                loads_t[list(tz).index(system.dof(d.shaft, d.node, "theta_z")), j] = 1.0
            red = reduction.modal_basis(
                system,
                check_int(modes, "modes", owner),
                loads=loads_t,
                M=np.asarray(mats.M)[pick],
                K=np.asarray(mats.K)[pick],
            )
    if n_steps is None:
        if is_traced(duration):
            raise ValueError(f"{owner}: with a traced duration give n_steps= and decimate=.")
        if max_frequency is None:
            from ..modal import torsional_frequencies

            w = torsional_frequencies(system, lateral="fixed", n_modes=n_frequencies)
            w_max = float(np.max(w)) if w.size else 0.0
            if isinstance(motor.model, SynchronousMotor):
                w_max = max(w_max, float(motor.model.pulsation_frequency(0.0)))
            if w_max <= 0:
                raise ValueError(f"{owner}: give max_frequency= (rad/s); the model has none.")
        else:
            w_max = float(max_frequency)
        h_max = step_size(scheme, w_max, period_error)
        if decimate is None:
            decimate = max(1, int(2 * math.pi / (w_max * h_max) / 10))
        plan = make_plan(float(duration), h_max, decimate, None, 1, newton)
    else:
        n_steps = check_int(n_steps, "n_steps", owner)
        decimate = check_int(1 if decimate is None else decimate, "decimate", owner)
        if n_steps % decimate:
            raise ValueError(f"{owner}: n_steps={n_steps} must be a multiple of decimate.")
        plan = integrator.Plan(1, n_steps // decimate, decimate, 1, newton)
    basis = None if red is None else jax.device_put(np.asarray(red.basis))
    out = _core_jit(system, motor, loads, basis, plan, scheme, duration)
    ratios = system.speed_ratios()
    if concrete:  # results on the host: post-processing compiles nothing
        out = tuple(np.asarray(x) for x in out)
        ratios = np.asarray(ratios)
        check_run(owner, out[6], out[3], out[4])
    t, speeds, w_m, el, mesh, tq, res, h = out
    rated = mesh_rated = None
    if rated_torque is not None:
        xp = signals.array_module(ratios)
        r_m = xp.abs(ratios[system.shaft_index(motor.shaft)])
        per_shaft = rated_torque * r_m / xp.abs(ratios)
        idx = np.array([system.shaft_index(s) for s, _ in element_rows_labels(system)])
        rated = per_shaft[idx]
        mesh_rated = (
            xp.stack([per_shaft[system.shaft_index(g.driving_shaft)] for g in system.gears])
            if system.gears
            else xp.zeros(0)
        )
    return StartUp(
        times=t,
        shaft_speeds=speeds,
        motor_speed=w_m,
        motor_torque=tq[:, 0],
        load_torque=tq[:, 1:],
        element_torques=el,
        mesh_torques=mesh,
        residual=res,
        step=h,
        rated_torques=rated,
        mesh_rated=mesh_rated,
        element_labels=element_rows_labels(system),
        mesh_labels=tuple(f"{g.driving_shaft} -> {g.driven_shaft}" for g in system.gears),
        scheme=scheme.name,
        n_modes=0 if red is None else red.n_modes,
        plan=(plan.n_segments, plan.samples, plan.decimate),
    )


def element_rows_labels(system: System) -> tuple[tuple[str, int], ...]:
    return tuple(
        (s.name, i)
        for s, n in zip(system.shafts, system.topology.n_nodes, strict=True)
        for i in range(n - 1)
    )
