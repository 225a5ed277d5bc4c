"""Multi-frequency unbalance response over a speed grid (seed paper Eqs. 6-10, done right).

Each shaft s spins at ``Omega_s = r_s Omega`` (signed). An unbalance ``m e`` (kg m) on shaft s at
angle ``phi`` (rad, in global axes at t = 0, from +X towards +Y) turns with its shaft, so its force
``m e w_s^2 [cos(phi + Omega_s t), sin(phi + Omega_s t)]`` has frequency ``w_s = |Omega_s|`` and
complex amplitude (``f = Re(F e^{i w_s t})``, ``sigma = sign(Omega_s)``)::

    F_u = m e w_s^2 e^{i sigma phi},     F_v = -i sigma m e w_s^2 e^{i sigma phi}

Every shaft's unbalances excite the WHOLE coupled system at that shaft's own frequency, with every
shaft's gyroscopics at its own signed speed and every bearing at its own shaft's speed. So for
each driving speed and each harmonic k (one per shaft), with ``D`` from ``jaxrotor.assembly``::

    D(Omega, w_k) Z_k = F_k,        q(t) = sum_k Re(Z_k e^{i w_k t})

which is the paper's Eq. (8) in complex form: with ``a = Re Z_1``, ``b = -Im Z_1`` (and c, d for
the driven harmonic) ``q = a cos w1 t + b sin w1 t + c cos w2 t + d sin w2 t`` (Eq. 7). A solver
that excites a driven-shaft unbalance at the driver's frequency (as ROSS 2.3 does for geared
rotors) gets both the frequency and the resonances wrong.

The sweep is one compiled computation: ``lax.map`` over the speed grid in batches (each batch
vmapped), one LU solve per (speed, harmonic), no matrix inverse, no Python loop over speeds. Peak
memory is ``batch x harmonics x n_dof^2`` for the factorisations plus the result,
``speeds x harmonics x n_dof``.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from . import orbits
from ._pytree import pytree_dataclass
from ._validate import float_array, is_traced, node_index, positive
from .assembly import assemble_unjitted, check_speed_range
from .components import Shaft
from .system import System


class SingularResponseError(ValueError):
    """The dynamic stiffness is singular or nearly so at some speeds (an undamped resonance)."""


@pytree_dataclass(meta=("shaft", "node"))
class Unbalance:
    """Unbalance ``magnitude`` (kg m; 1 g mm = 1e-6 kg m) at ``angle`` (rad) on a shaft node.

    The angle is the unbalance's position in global axes at t = 0, measured from +X towards +Y;
    unbalances on different shafts with the same angle are "in phase" (as in the seed paper).
    """

    shaft: str
    node: int
    magnitude: Any
    angle: Any = 0.0

    def __post_init__(self):
        owner = f"Unbalance(shaft={self.shaft!r}, node={self.node})"
        m = positive(self.magnitude, "magnitude", owner, allow_zero=True, unit="kg m")
        a = float_array(self.angle, "angle", owner)
        for f, v in (("magnitude", m), ("angle", a)):
            if np.shape(v) != ():
                raise ValueError(f"{owner}: field '{f}' must be a scalar.")
        object.__setattr__(self, "magnitude", m)
        object.__setattr__(self, "angle", a)


def _check_unbalances(system: System, unbalances) -> tuple[Unbalance, ...]:
    unbalances = tuple(unbalances)
    if not unbalances:
        raise ValueError("unbalances: give at least one jaxrotor.Unbalance.")
    for u in unbalances:
        if not isinstance(u, Unbalance):
            raise ValueError(f"unbalances: expected jaxrotor.Unbalance objects, got "
                             f"{type(u).__name__}.")
        owner = f"Unbalance(shaft={u.shaft!r}, node={u.node})"
        i = system.topology.shaft_index(u.shaft, owner)
        node_index(u.node, system.topology.n_nodes[i], "node", owner, u.shaft)
    return unbalances


def force_vectors(system: System, unbalances) -> jax.Array:
    """Complex force amplitudes per unit ``w^2``: (n_shafts, n_dof), row k = harmonic of shaft k."""
    n_h = len(system.shafts)
    f = jnp.zeros((n_h, system.n_dof), dtype=jnp.complex128)
    if not unbalances:
        return f
    k = np.array([system.shaft_index(u.shaft) for u in unbalances])
    iu = np.array([system.dof(u.shaft, u.node, "u") for u in unbalances])
    sigma = jnp.asarray([float(system.topology.spin[i]) for i in k])
    me = jnp.stack([jnp.asarray(u.magnitude) for u in unbalances])
    ang = jnp.stack([jnp.asarray(u.angle) for u in unbalances])
    fu = me * jnp.exp(1j * sigma * ang)
    f = f.at[k, iu].add(fu)
    return f.at[k, iu + 1].add(-1j * sigma * fu)


def _solve_one(system: System, forces, speed):
    """Z (n_h, n_dof), residual (n_h,) and pivot ratio (n_h,) at one driving speed."""
    mats = assemble_unjitted(system, speed)
    w = jnp.abs(system.speed_ratios()) * speed
    cg = mats.C + mats.G

    def per_harmonic(wk, fk):
        d = mats.K - wk**2 * mats.M + 1j * wk * cg
        rhs = wk**2 * fk
        lu, piv = jax.scipy.linalg.lu_factor(d)
        z = jax.scipy.linalg.lu_solve((lu, piv), rhs)
        du = jnp.abs(jnp.diagonal(lu))
        pivot_ratio = jnp.min(du) / jnp.max(du)
        scale = jnp.linalg.norm(rhs) + jnp.linalg.norm(d, ord=jnp.inf) * jnp.linalg.norm(z)
        resid = jnp.linalg.norm(d @ z - rhs) / jnp.where(scale > 0, scale, 1.0)
        return z, resid, pivot_ratio

    return jax.vmap(per_harmonic)(w, forces)


def _sweep(system: System, unbalances, speeds, batch_size: int):
    forces = force_vectors(system, unbalances)
    return jax.lax.map(lambda s: _solve_one(system, forces, s), speeds, batch_size=batch_size)


_sweep_jit = jax.jit(_sweep, static_argnames=("batch_size",))


def default_batch_size(n_dof: int, n_harmonics: int, budget_bytes: float = 64e6) -> int:
    """Speeds per vmapped batch so that the factorisations of a batch stay within a budget."""
    per_speed = 3 * 16 * n_harmonics * n_dof**2
    return int(max(1, min(256, budget_bytes // per_speed)))


@pytree_dataclass()
class Response:
    """Unbalance response over a speed grid.

    Attributes:
      system: the system solved (uncoupled variant if ``coupled=False`` was asked).
      speeds: (n_speeds,) driving speeds (rad/s).
      ratios: (n_h,) signed speed ratio of each harmonic's shaft (harmonic k = shaft k).
      amplitudes: complex (n_speeds, n_h, n_dof): ``q = sum_k Re(Z_k e^{i |r_k| Omega t})``.
      residual: (n_speeds, n_h) relative residual of each solve (backward error).
      pivot_ratio: (n_speeds, n_h) smallest/largest LU pivot magnitude (near 0: near-singular).
    """

    system: System
    speeds: Any
    ratios: Any
    amplitudes: Any
    residual: Any
    pivot_ratio: Any

    @property
    def frequencies(self):
        """(n_speeds, n_h) excitation frequency of each harmonic (rad/s)."""
        return jnp.abs(self.ratios)[None, :] * self.speeds[:, None]

    def dof_amplitudes(self, shaft: str, node: int, dof: str | int):
        """Complex amplitude of one DOF, (n_speeds, n_h)."""
        return self.amplitudes[:, :, self.system.dof(shaft, node, dof)]

    def complex_amplitudes(self, shaft: str, node: int):
        """Complex ``[U, V]`` of a node per harmonic: (n_speeds, n_h, 2)."""
        i = self.system.dof(shaft, node, "u")
        return self.amplitudes[:, :, i : i + 2]

    def coefficients(self, shaft: str, node: int):
        """Orbit coefficient matrices ``[[a1, b1], [a2, b2]]`` per harmonic: (n_speeds, n_h, 2, 2).

        Row 0 horizontal (u), row 1 vertical (v); column 0 the cos coefficient ``Re Z``, column 1
        the sin coefficient ``-Im Z``. For a two-shaft train, harmonic 0 gives the paper's
        (a1, b1, a2, b2) and harmonic 1 its (c1, d1, c2, d2).
        """
        z = self.complex_amplitudes(shaft, node)
        return jnp.stack([z.real, -z.imag], axis=-1)

    def paper_coefficients(self, shaft: str, node: int) -> dict[str, Any]:
        """The seed paper's a1, b1, a2, b2 (driver harmonic) and c1, d1, c2, d2 (driven)."""
        if len(self.system.shafts) != 2:
            raise ValueError("paper_coefficients: defined for two-shaft systems; use "
                             "coefficients() for any number of harmonics.")
        c = self.coefficients(shaft, node)
        return {"a1": c[:, 0, 0, 0], "b1": c[:, 0, 0, 1], "a2": c[:, 0, 1, 0],
                "b2": c[:, 0, 1, 1], "c1": c[:, 1, 0, 0], "d1": c[:, 1, 0, 1],
                "c2": c[:, 1, 1, 0], "d2": c[:, 1, 1, 1]}

    def max_radius(self, shaft: str, node: int):
        """Exact maximum orbit radius (m) over independent harmonic phases, (n_speeds,)."""
        return orbits.max_radius_multi(self.coefficients(shaft, node))

    def min_radius(self, shaft: str, node: int):
        """Exact minimum orbit radius (m), two harmonics (n_speeds,)."""
        c = self.coefficients(shaft, node)
        if c.shape[1] == 1:
            return orbits.min_radius(c[:, 0], jnp.zeros_like(c[:, 0]))
        if c.shape[1] != 2:
            raise ValueError("min_radius: defined for one or two harmonics.")
        return orbits.min_radius(c[:, 0], c[:, 1])

    def peak_to_peak(self, shaft: str, node: int):
        """Peak-to-peak orbit size ``2 r_max`` (m), as engineers report it, (n_speeds,)."""
        return 2.0 * self.max_radius(shaft, node)

    def time_history(self, shaft: str, node: int, t, speed_index: int):
        """``q1(t), q2(t)`` (m) at one grid speed: array (len(t), 2)."""
        t = jnp.asarray(t, dtype=jnp.float64)
        z = self.complex_amplitudes(shaft, node)[speed_index]  # (n_h, 2)
        w = self.frequencies[speed_index]  # (n_h,)
        ph = jnp.exp(1j * w[None, :] * t[:, None])  # (nt, n_h)
        return jnp.real(ph @ z)


def uncoupled(system: System) -> System:
    """The paper's "uncoupled" model: gear meshes removed, each shaft keeping its speed ratio."""
    ratios = np.asarray(system.speed_ratios())
    shafts = [
        Shaft(s.name, s.lengths, s.outer_diameters, s.inner_diameters, s.material,
              speed_ratio=None if i == 0 and s.speed_ratio is None else float(ratios[i]),
              shear=s.shear, rotary_inertia=s.rotary_inertia)
        for i, s in enumerate(system.shafts)
    ]
    return System(shafts=shafts, disks=system.disks, bearings=system.bearings,
                  inter_shaft_bearings=system.inter_shaft_bearings, gears=())


def unbalance_response(system: System, unbalances, speeds, *, coupled: bool = True,
                       batch_size: int | None = None, check: bool = True,
                       singular_tol: float = 1e-8) -> Response:
    """Unbalance response of ``system`` over driving ``speeds`` (rad/s).

    Args:
      system: the rotor train.
      unbalances: ``Unbalance`` objects on any shafts.
      speeds: (n,) driving speeds (rad/s, >= 0).
      coupled: ``False`` removes the gear meshes (each shaft on its own, seed Figs. 9-10).
      batch_size: speeds per vmapped batch (default from a 64 MB budget).
      check: with concrete inputs, raise ``SingularResponseError`` where a solve is singular or
        nearly so (relative residual above ``singular_tol`` or non-finite amplitudes), naming the
        speeds, instead of returning meaningless numbers.

    Returns:
      ``Response``. Example (isotropic Jeffcott-like rotor; see tests for the closed form)::

        resp = jr.unbalance_response(system, [jr.Unbalance("rotor", 2, 1e-4)], speeds)
        pp = resp.peak_to_peak("rotor", 2)
    """
    if not coupled:
        system = uncoupled(system)
    unbalances = _check_unbalances(system, unbalances)
    traced = is_traced(speeds)
    if not traced:
        speeds = np.atleast_1d(np.asarray(speeds, dtype=np.float64))
        if speeds.ndim != 1 or speeds.size == 0:
            raise ValueError("speeds: give a non-empty 1-D array of driving speeds (rad/s).")
        check_speed_range(system, speeds)
    speeds = jnp.asarray(speeds, dtype=jnp.float64)
    n_h = len(system.shafts)
    if batch_size is None:
        batch_size = default_batch_size(system.n_dof, n_h)
    batch_size = int(min(batch_size, speeds.shape[0]))
    z, resid, piv = _sweep_jit(system, unbalances, speeds, batch_size=batch_size)
    resp = Response(system=system, speeds=speeds, ratios=system.speed_ratios(), amplitudes=z,
                    residual=resid, pivot_ratio=piv)
    if check and not traced and not is_traced(z):
        _raise_if_singular(resp, singular_tol)
    return resp


def _raise_if_singular(resp: Response, tol: float) -> None:
    z = np.asarray(resp.amplitudes)
    resid = np.asarray(resp.residual)
    finite = np.all(np.isfinite(z), axis=2)
    bad = (~finite) | ~(resid <= tol)
    if not np.any(bad):
        return
    si, hi = np.nonzero(bad)
    sp = np.asarray(resp.speeds)
    names = [s.name for s in resp.system.shafts]
    lines = [f"  speed {sp[i]:.6g} rad/s ({sp[i] * 30 / np.pi:.6g} rpm), harmonic of shaft "
             f"{names[h]!r}: residual {resid[i, h]:.2e}, pivot ratio "
             f"{np.asarray(resp.pivot_ratio)[i, h]:.2e}" for i, h in list(zip(si, hi))[:8]]
    raise SingularResponseError(
        "unbalance_response: the dynamic stiffness is singular or nearly singular (an undamped "
        "resonance on the speed grid, or a free body with no support) at:\n" + "\n".join(lines)
        + "\nAdd damping (bearings or mesh), support every shaft, or move the grid off the "
        "resonance; pass check=False to get the raw numbers."
    )
