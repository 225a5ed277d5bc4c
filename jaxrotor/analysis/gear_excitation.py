r"""Gear excitations: runout and static transmission error, with unbalances, in one response.

The seed paper's gear force ``{Q^G}`` "is generally a function of gear unbalances, geometrical
eccentricities and transmission errors" (section 2, after Eq. 3); it then keeps the unbalances
only. Both other sources are a prescribed mesh deflection ``epsilon(t)`` along the line of
action, added to the elastic one of Eq. (A.4): ``delta = h . q + epsilon``. The mesh force
``W = k_m delta + c_m delta'`` then gives the excitation (``elements.gear.mesh_deflection_force``,
where the derivation is)::

    M q'' + (C + G) q' + K q = -h (k_m epsilon + c_m epsilon')
    ->  F = -(k_m + i w c_m) E h     for  epsilon = Re(E e^{i w t})

* **Runout** (``GearRunout``): gear j's geometric centre ``e_j(t)`` turns with its shaft s
  (signed speed ``Omega_s = sigma w_s``), ``e_j = e [cos(phi + Omega_s t), sin(phi + Omega_s
  t)]``, complex ``E_x = e e^{i sigma phi}``, ``E_y = -i sigma E_x`` (as an unbalance), and
  ``epsilon = n . (e_1 - e_2)``: a harmonic at ``w_s``, the same harmonic as shaft s's
  unbalances (the same frequency and a fixed phase), so runout and unbalance combine in one
  solve per shaft.
* **Transmission error** (``TransmissionError``): ``epsilon = -e``, harmonic n of mesh j at
  ``n z_1 |Omega_1|`` with ``E = -a_n e^{i phi_n}``; one more harmonic of the same compiled solve
  each.

Each harmonic k is a right-hand side ``F0 + w F1 + w^2 F2`` at ``w_k = rho_k Omega``
(``jaxrotor.solve.Harmonics``), solved by the solve package like the unbalance harmonics: one
compiled sweep, the error estimate and status per (speed, harmonic), implicit differentiation.

Outputs (``GearResponse``): the dynamic mesh force ``W_dyn = (k_m + i w c_m)(h . Z + E)`` per
harmonic, the dynamic factor ``K_v = max_t (W_s + W_dyn(t)) / W_s`` for the static mesh force
``W_s = T_1 / r_b1`` (constant driving torque), the bearing forces, and orbit radii. Phases: the
harmonics of one transmission error are phase-locked (fixed by the tooth profile), so their sum
is maximised over the mesh cycle exactly (a trigonometric polynomial in one angle); harmonics of
different sources (each shaft, each transmission error) are combined with independent phases,
the worst case over the gears' relative angular positions (the convention of
``Response.max_radius``; for coprime tooth counts the shafts' harmonics are commensurate with
the mesh frequency and this is an upper bound over one hunting period).

References: Lee & Ha (seed) Eq. (A.4); Ozguven & Houser, J. Sound Vib. 121 (1988) 383-411
(transmission error as a displacement excitation, the dynamic factor).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from .. import solve
from .._pytree import pytree_dataclass
from .._validate import any_traced, is_traced
from ..assembly import element_dof_indices
from ..elements.bearing import BEARING
from ..elements.gear import GEAR, mesh_vector
from ..model.excitations import GearRunout, TransmissionError, with_mesh_teeth
from ..model.system import System
from ..solve import Harmonics, grid
from .grouped_radius import extremes, max_radius_grouped
from .harmonic import Response, check_unbalances, force_vectors, raise_if_singular


# ----------------------------------------------------------------------------- inputs
def _items(items: Any, cls: type, field: str) -> tuple:
    items = () if items is None else items
    if isinstance(items, cls):
        items = (items,)
    items = tuple(items)
    for it in items:
        if not isinstance(it, cls):
            raise ValueError(
                f"gear_response: field '{field}' must hold jaxrotor.{cls.__name__} objects, got "
                f"{type(it).__name__}."
            )
    return items


def check_excitations(
    system: System, runouts: Iterable[GearRunout], transmission_errors: Iterable[TransmissionError]
) -> tuple[tuple[GearRunout, ...], tuple[TransmissionError, ...]]:
    """The runouts and transmission errors as tuples, their mesh indices checked and the
    transmission errors' tooth counts settled against their meshes (``teeth=None``: the
    mesh's ``driving_teeth``; both given: equal; ``excitations.with_mesh_teeth``)."""
    runouts = _items(runouts, GearRunout, "runouts")
    tes = _items(transmission_errors, TransmissionError, "transmission_errors")
    n = len(system.gears)
    for it in (*runouts, *tes):
        if it.mesh >= n:
            raise ValueError(
                f"{type(it).__name__}(mesh={it.mesh}): the system has {n} gear mesh(es) "
                f"(indices 0..{n - 1} of System.gears)."
            )
    return runouts, tuple(with_mesh_teeth(system, te) for te in tes)


def harmonic_plan(
    system: System, transmission_errors: Sequence[TransmissionError]
) -> tuple[tuple[str, ...], tuple[int, ...], tuple[int, ...]]:
    """Static description of the harmonics: ``(labels, groups, orders)``.

    Harmonics 0..n_shafts-1 are the shafts' running frequencies (unbalance, runout); then, for
    each transmission error t, its N harmonics ``n z_1 |Omega_1|``. ``groups[k]``: harmonics
    with one group id are phase-locked (one transmission error); each shaft harmonic is its own
    group. ``orders[k]``: the multiple n of the group's fundamental (1 for shaft harmonics)."""
    labels = [f"1x {s.name}" for s in system.shafts]
    groups = list(range(len(labels)))
    orders = [1] * len(labels)
    for t, te in enumerate(transmission_errors):
        for n in range(1, te.n_harmonics + 1):
            labels.append(f"{n}x mesh {te.mesh} (TE {t})")
            groups.append(len(system.shafts) + t)
            orders.append(n)
    return tuple(labels), tuple(groups), tuple(orders)


def mesh_data(system: System, j: int) -> dict[str, Any]:
    """Mesh j through its element kind: params and constants, global DOFs, ``h`` and ``n``."""
    item = system.gears[j]
    spin = dict(zip(system.topology.shaft_names, system.topology.spin, strict=True))
    p = {**GEAR.params(item), **GEAR.constants(item, spin)}
    f0, f1 = GEAR.deflection_force(p)
    return {
        "item": item,
        "p": p,
        "idx": element_dof_indices(system, GEAR, j, item),
        "f0": f0,
        "f1": f1,
        "n": GEAR.line_of_action(p),
        "h": mesh_vector(
            p["driving_base_radius"],
            p["driven_base_radius"],
            p["pressure_angle"],
            p["center_angle"],
            p["flank"],
        ),
    }


def excitation(
    system: System,
    unbalances: Sequence[Any],
    runouts: Sequence[GearRunout],
    transmission_errors: Sequence[TransmissionError],
) -> tuple[Harmonics, jax.Array]:
    """The harmonics' right-hand sides (``solve.Harmonics``) and the prescribed mesh deflections
    ``E`` (n_h, n_meshes) complex (m), traceable in every leaf."""
    n_s, n_dof, n_g = len(system.shafts), system.n_dof, len(system.gears)
    plan = harmonic_plan(system, transmission_errors)[0]
    n_h = len(plan)
    ratios = jnp.abs(system.speed_ratios())
    rho = [ratios[i] for i in range(n_s)]
    inertial = jnp.zeros((n_h, n_dof), jnp.complex128)
    if unbalances:
        inertial = inertial.at[:n_s].set(jnp.asarray(force_vectors(system, unbalances)))
    defl = jnp.zeros((n_h, n_g), jnp.complex128)
    spin = system.topology.spin
    used = sorted({it.mesh for it in (*runouts, *transmission_errors)})
    meshes = {j: mesh_data(system, j) for j in used}
    for r in runouts:
        m = meshes[r.mesh]
        shaft = m["item"].driving_shaft if r.gear == "driving" else m["item"].driven_shaft
        k = system.shaft_index(shaft)
        sigma = float(spin[k])
        ex = r.magnitude * jnp.exp(1j * sigma * jnp.asarray(r.angle, jnp.float64))
        eps = m["n"][0] * ex + m["n"][1] * (-1j * sigma * ex)
        defl = defl.at[k, r.mesh].add(eps if r.gear == "driving" else -eps)
    row = n_s
    for te in transmission_errors:
        m = meshes[te.mesh]
        k1 = system.shaft_index(m["item"].driving_shaft)
        a = jnp.asarray(te.amplitudes, jnp.float64)
        ph = jnp.asarray(te.phases, jnp.float64)
        n = te.n_harmonics
        defl = defl.at[row : row + n, te.mesh].add(-a * jnp.exp(1j * ph))
        rho += [float(i * te.teeth) * ratios[k1] for i in range(1, n + 1)]
        row += n
    static = jnp.zeros((n_h, n_dof), jnp.complex128)
    rate = jnp.zeros((n_h, n_dof), jnp.complex128)
    for j, m in meshes.items():
        e = defl[:, j][:, None]
        static = static.at[:, m["idx"]].add(e * m["f0"][None, :])
        rate = rate.at[:, m["idx"]].add(e * m["f1"][None, :])
    return Harmonics(jnp.stack(rho), static, rate, inertial), defl


# ----------------------------------------------------------------------------- the sweep
def _sweep(system, unbalances, runouts, tes, speeds, batch_size, solver, fallback, tol):
    forces, defl = excitation(system, unbalances, runouts, tes)
    return solve.sweep(system, forces, speeds, batch_size, solver, fallback, tol), forces, defl


_sweep_jit = jax.jit(_sweep, static_argnames=("batch_size", "solver", "fallback"))


# ----------------------------------------------------------------------------- the result
@pytree_dataclass(meta=("labels", "groups", "orders"))
class GearResponse:
    """Response to unbalances, gear runouts and transmission errors over a speed grid.

    Attributes:
      response: the ``Response`` of the harmonics (its ``ratios``: each harmonic's frequency per
        unit driving speed, ``rho_k >= 0``; ``amplitudes`` (n_speeds, n_h, n_dof); error
        estimates and status per (speed, harmonic)).
      deflections: (n_h, n_meshes) complex prescribed mesh deflection ``E`` of each harmonic (m).
      labels: (n_h,) what each harmonic is (``"1x driver"``, ``"2x mesh 0 (TE 0)"``).
      groups, orders: phase-locked groups and each harmonic's multiple of its group's
        fundamental (``harmonic_plan``).
    """

    response: Response
    deflections: Any
    labels: tuple = ()
    groups: tuple = ()
    orders: tuple = ()

    @property
    def speeds(self) -> Any:
        return self.response.speeds

    @property
    def system(self) -> System:
        return self.response.system

    @property
    def frequencies(self) -> jax.Array:
        """(n_speeds, n_h) each harmonic's frequency (rad/s)."""
        return self.response.frequencies

    def mesh_force(self, mesh: int = 0) -> jax.Array:
        """Complex dynamic mesh force (N) per harmonic, (n_speeds, n_h): ``W_dyn = (k_m + i w
        c_m)(h . Z + E)``, positive = more tooth compression; the time history is ``sum_k
        Re(W_k e^{i w_k t})``."""
        return _mesh_force(self, mesh)

    def _group_matrix(self) -> np.ndarray:
        g = np.asarray(self.groups)
        ids = np.unique(g)
        return (g[None, :] == ids[:, None]).astype(np.float64)

    def peak_mesh_force(self, mesh: int = 0) -> jax.Array:
        """(n_speeds,) ``max_t W_dyn(t)`` (N): each phase-locked group maximised over its cycle
        exactly, groups added (independent phases; module docstring)."""
        return extremes(self.mesh_force(mesh), self.groups, self.orders)[0]

    def dynamic_factor(self, torque: ArrayLike, mesh: int = 0, *, throw: bool = True) -> jax.Array:
        """(n_speeds,) ``K_v = max_t (W_s + W_dyn(t)) / W_s``, ``W_s = T_1 / r_b1`` (N) the static
        mesh force of a driving torque ``torque`` (N m, > 0) at every speed.

        The linear mesh holds while the teeth stay in contact, ``min_t (W_s + W_dyn) > 0``.
        ``throw=True`` with concrete values raises ``ValueError`` naming the speeds where it
        does not (the teeth separate and the result would be meaningless); ``contact_margin``
        gives that minimum.
        """
        ws = self.static_mesh_force(torque, mesh)
        kv = 1.0 + self.peak_mesh_force(mesh) / ws
        if throw and not any_traced((self, torque)):
            margin = np.asarray(self.contact_margin(torque, mesh))
            bad = np.flatnonzero(margin <= 0)
            if bad.size:
                sp = np.asarray(self.speeds)[bad]
                raise ValueError(
                    f"dynamic_factor: mesh {mesh}: the teeth separate (min_t W < 0) at "
                    f"{bad.size} speed(s) {np.round(sp, 3).tolist()[:8]} rad/s; the linear "
                    f"mesh model does not hold there. Raise the torque or lower the excitation; "
                    f"throw=False returns the values."
                )
        return kv

    def static_mesh_force(self, torque: ArrayLike, mesh: int = 0) -> jax.Array:
        """``W_s = T_1 / r_b1`` (N)."""
        if not is_traced(torque) and not float(np.asarray(torque)) > 0:
            raise ValueError(f"dynamic_factor: torque must be > 0 N m, got {torque!r}.")
        return torque / self.system.gears[mesh].driving_base_radius

    def contact_margin(self, torque: ArrayLike, mesh: int = 0) -> jax.Array:
        """(n_speeds,) ``min_t (W_s + W_dyn(t)) / W_s``: > 0 while the teeth stay in contact."""
        ws = self.static_mesh_force(torque, mesh)
        low = extremes(self.mesh_force(mesh), self.groups, self.orders)[1]
        return 1.0 - low / ws

    def bearing_forces(self, index: int) -> jax.Array:
        """Complex force (N) of bearing ``index`` (``System.bearings``) on its support, per
        harmonic: ``(K_b + i w C_b) Z`` at the bearing's own shaft speed, (n_speeds, n_h, 2)."""
        return _bearing_forces(self, index)

    def _bearing_forces(self, index: int) -> jax.Array:
        system = self.system
        item = system.bearings[index]
        spin = dict(zip(system.topology.shaft_names, system.topology.spin, strict=True))
        p = {**BEARING.params(item), **BEARING.constants(item, spin)}
        owners = np.array([system.shaft_index(s) for s in BEARING.speed_shafts(item)])
        r = system.speed_ratios()[owners]
        group = BEARING.group(item)
        kc = jax.vmap(lambda s: BEARING.coefficients(p, r, s, group))(self.speeds)
        z = self.response.amplitudes[:, :, element_dof_indices(system, BEARING, index, item)]
        w = self.frequencies[..., None, None]
        d = kc[0][:, None] + 1j * w * kc[1][:, None]
        return jnp.einsum("shij,shj->shi", d, z)

    def _mesh_force(self, mesh: int) -> jax.Array:
        m = mesh_data(self.system, mesh)
        z = self.response.amplitudes[:, :, m["idx"]]
        delta = z @ m["h"].astype(z.dtype) + self.deflections[None, :, mesh]
        w = self.frequencies
        return (m["p"]["stiffness"] + 1j * w * m["p"]["damping"]) * delta

    def max_radius(self, shaft: str, node: int) -> jax.Array:
        """Exact maximum orbit radius (m), (n_speeds,): over the phase-locked groups' cycles and
        independent phases between groups (``max_radius_grouped``)."""
        return max_radius_grouped(self.response.coefficients(shaft, node), self.groups, self.orders)

    def peak_to_peak(self, shaft: str, node: int) -> jax.Array:
        """``2 r_max`` (m), (n_speeds,)."""
        return 2.0 * self.max_radius(shaft, node)


_mesh_force = jax.jit(GearResponse._mesh_force, static_argnames=("mesh",))
_bearing_forces = jax.jit(GearResponse._bearing_forces, static_argnames=("index",))


# ----------------------------------------------------------------------------- maxima
def gear_response(
    system: System,
    speeds: ArrayLike,
    *,
    unbalances: Iterable[Any] = (),
    runouts: Iterable[GearRunout] = (),
    transmission_errors: Iterable[TransmissionError] = (),
    batch_size: int | None = None,
    throw: bool = True,
    singular_tol: float = 1e-6,
    solver: str = "auto",
) -> GearResponse:
    """Response of ``system`` to unbalances, gear runouts and static transmission errors.

    For each driving speed ``Omega`` and harmonic k (``harmonic_plan``: each shaft's running
    frequency, then each transmission error's ``n z_1 |Omega_1|``)::

        (K - w_k^2 M + i w_k (C + G)) Z_k = w_k^2 F_unb,k - (k_m + i w_k c_m) E_k h

    with all matrices at ``Omega`` (module docstring), as one compiled sweep of the solve
    package (``solve.Harmonics``). Speeds must be > 0 when runouts or transmission errors are
    given (at rest nothing turns, and the free twist of the gears makes ``K`` singular).

    Args:
      system: the rotor train (with at least one gear mesh for runout / transmission error).
      speeds: (n,) driving speeds (rad/s).
      unbalances, runouts, transmission_errors: the excitations (any may be empty, not all).
      batch_size, throw, singular_tol, solver: as ``unbalance_response``.

    Returns ``GearResponse``.
    """
    unbalances = tuple(unbalances)
    if unbalances:
        unbalances = check_unbalances(system, unbalances)
    runouts, tes = check_excitations(system, runouts, transmission_errors)
    if not (unbalances or runouts or tes):
        raise ValueError(
            "gear_response: give at least one excitation (unbalances, runouts or "
            "transmission_errors)."
        )
    traced = is_traced(speeds)
    speeds = grid.check_grid(system, speeds, "gear_response")
    if (runouts or tes) and not traced and np.any(speeds <= 0):
        raise ValueError(
            "gear_response: speeds must be > 0 rad/s with runouts or transmission errors (at "
            "rest the mesh deflection is static and the free twist of the gears makes K "
            "singular); drop the zero speed from the grid."
        )
    labels, groups, orders = harmonic_plan(system, tes)
    solver = solve.choose_solver(system, solver)

    def run(padded, **static):
        out, forces, defl = _sweep_jit(
            system, unbalances, runouts, tes, padded, **static, tol=singular_tol
        )
        return out, (forces, defl)

    out, label, speeds, (forces, defl), concrete = solve.grid_sweep(
        system,
        speeds,
        run,
        lambda aux: aux[0],
        inputs=(unbalances, runouts, tes),
        solver=solver,
        n_harmonics=len(labels),
        batch_size=batch_size,
        singular_tol=singular_tol,
        backward_tol=solve.BLOCK_BACKWARD_TOL,
    )
    resp = Response.from_solution(system, speeds, out, label)
    object.__setattr__(resp, "ratios", forces.ratios)
    if throw and concrete:
        _raise_if_singular(resp, labels, singular_tol)
    return GearResponse(
        response=resp, deflections=defl, labels=labels, groups=groups, orders=orders
    )


def _raise_if_singular(resp: Response, labels: tuple[str, ...], tol: float) -> None:
    code = np.asarray(resp.harmonic_status)
    solve.status.raise_if_failed(
        "gear_response",
        code,
        np.asarray(resp.speeds),
        tol=tol,
        harmonics=tuple(zip(labels, np.asarray(resp.ratios).tolist(), strict=True)),
        error_estimate=resp.error_estimate,
        pivot_ratio=resp.pivot_ratio,
    )


__all__ = [
    "GearResponse",
    "GearRunout",
    "TransmissionError",
    "excitation",
    "gear_response",
    "harmonic_plan",
    "max_radius_grouped",
    "raise_if_singular",
]
