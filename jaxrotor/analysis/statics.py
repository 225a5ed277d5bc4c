r"""Static analysis of a train: gravity and gear-mesh loads, shaft deflections, bearing reactions,
and the journal loads and eccentricities of fluid-film bearings.

**Equations.** On the lateral DOFs ``q`` (``u, v, theta_x, theta_y`` of every node; the twists
are left out: statically, a free twist carries the mesh torque)::

    K q = f_g + f_m + sum_b P_b^T F_b(P_b q)

* ``K``: the shafts' stiffness plus every element kind's ``K`` at the driving speed ``Omega``
  (tabulated bearings at their own shaft's speed, inter-shaft bearings, foundations; a
  frequency-dependent kind at zero frequency), except the gear meshes (their force is an input,
  below) and the fluid-film bearings (nonlinear, below).
* ``f_g = M a``: gravity, ``a`` the acceleration ``gravity`` (m/s^2, global x, y; default
  ``(0, -9.80665)``, +Y up) on the lateral translations of a rigid-body translation, ``M`` the
  consistent mass of the shafts plus the disks (``assembly.constant_matrices``). ``M a`` is the
  work-equivalent load of the distributed weight (``rho A L g / 2`` and ``+-rho A g L^2 / 12``
  per element end, the same for Euler-Bernoulli and Timoshenko elements: their translation shape
  functions integrate to ``L/2`` and ``+-L^2/12``), so the nodal deflections are those of the
  continuous beam (exact for these elements, whose shape functions solve the homogeneous beam
  equations: Tong 1969).
* ``f_m``: the gear mesh forces from the transmitted power. Mesh j carries ``P_j`` (W, >= 0,
  from the driving to the driven gear) at the driving gear's speed ``Omega_1 = |r_1| Omega``:
  torque ``T = P_j / Omega_1``, tooth force ``F_n = T / r_b1`` along the line of action ``n =
  (cos psi, sin psi)`` (``jaxrotor.elements.gear``). With the driving torque turning gear 1 in
  its sense of rotation, the mesh pushes the driving gear with ``-F_n n`` and the driven gear
  with ``+F_n n``: a tangential component ``F_t = F_n cos(alpha) = T / r_p1`` (perpendicular
  to the line of centres, opposing the driving gear's motion at the pitch point) and a
  separating component ``F_r = F_n sin(alpha) = F_t tan(alpha)`` (along the line of centres,
  pushing the gears apart). Spur gears: no tilting moment.
* ``F_b``: the film force of each fluid-film bearing (``jaxrotor.elements.fluid_film_bearing``)
  at the journal's position ``P_b q`` (its node's ``u, v``), at its own shaft's speed; for a
  tilting-pad bearing with every pad at its tilt equilibrium at that position
  (``jaxrotor.bearings.tilting.static_film_force``: the tilts by their own Newton's method,
  differentiated implicitly), so its load-eccentricity relation is that of
  ``jaxrotor.bearings.coefficients``.

**Solution.** Let ``p`` be the journal positions (2 per fluid-film bearing) and ``i`` the other
lateral DOFs. Eliminating ``i`` (the structure is linear there)::

    S p - g = F(p),    S = K_pp - K_pi K_ii^-1 K_ip,    g = f_p - K_pi K_ii^-1 f_i

``g_b`` is the load on journal b if the journals were pinned at the bearing centres. On a statically
determinate shaft (two supports) ``S = 0`` and each journal carries the lever-rule load of the rigid
shaft; on three or more supports the load shares depend on the bearings' nonlinear load-eccentricity
relations, and the coupled system is solved by Newton's method on ``r(p) = S p - g - F(p)``
(Jacobian ``S + K_film(p)``, the films' exact stiffness), started at each journal's short-bearing
(Ocvirk) equilibrium under its pinned load (a tilting-pad journal: a tenth of the clearance
along it), each step shortened to stay half-way inside every clearance circle (tilting pads:
no pivot's gap ``c - e_phi . p`` falling below half its value; a load between pads moves the
journal past the clearance circle); stop after a step of at most ``NEWTON_STEP_TOL``
clearances. The solution is
differentiated implicitly (``jax.lax.custom_root``), so derivatives of the journal loads,
eccentricities and deflections with respect to the geometry, the masses or the power are exact.
Without fluid-film bearings the solve is linear (``K q = f``). Reactions: the force of each
load-carrying element (``ElementKind.static_load``) on its shaft, ``-K_e q_e`` for a linear one,
``F_b`` for a film.

Example:
  >>> import jaxrotor as jr
  >>> shaft = jr.Shaft("rotor", lengths=[0.25] * 4, outer_diameters=[0.05] * 4)
  >>> system = jr.System(shafts=[shaft], disks=[jr.Disk("rotor", 1, mass=20.0, Ip=0.1, It=0.05)],
  ...     bearings=[jr.Bearing("rotor", n, kxx=1e8, kyy=1e8) for n in (0, 4)])
  >>> st = jr.static_analysis(system, 300.0)
  >>> [round(float(w), 3) for w in st.journal_load[:, 1]]  # N, lever rule of 20 kg + shaft
  [-222.513, -124.447]
"""

from __future__ import annotations

from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from .._validate import FieldError, any_traced, float_array, is_traced, speed_values
from ..assembly import check_speed_range, constant_matrices
from ..elements.fluid_film_bearing import FLUID_FILM_BEARING
from ..model.system import System
from ._journal_newton import NEWTON_MAX_STEPS as NEWTON_MAX_STEPS
from ._journal_newton import NEWTON_STEP_TOL as NEWTON_STEP_TOL
from ._journal_newton import journal_state, solve_journals
from ._static_terms import element_blocks, linear_kinds, mesh_forces, scatter

#: Standard gravity (m/s^2), ISO 80000-3.
STANDARD_GRAVITY = 9.80665


class Statics(NamedTuple):
    """The static state of a train (``static_analysis``); supports in ``System.components()``
    order (every element of a kind with ``static_load``).

    Attributes:
      displacement: (n_dof,) static displacement (m, rad); twists 0.
      load: (n_dof,) applied static load (N, N m): gravity plus the mesh forces.
      mesh_force: (n_gears, 2) force (N, global x, y) of each mesh on its driving gear; the
        driven gear gets the opposite.
      reaction: (n_supports, 2) force of each support on its shaft (N).
      journal_load: (n_supports, 2) load each support carries, ``-reaction`` (for a fluid-film
        bearing: its ``load``, the force on the journal that the film balances).
      position: (n_supports, 2) the journal centre (the node's ``u, v``, m).
      eccentricity: (n_supports,) eccentricity ratio of a fluid-film bearing; NaN for others.
      attitude: (n_supports,) attitude angle (rad) of a fluid-film bearing, from the load to the
        line of centres in the sense of rotation; NaN for others.
      converged: Newton and every film solve converged, eccentricities below the bearings'
        ``max_eccentricity`` (``static_analysis`` raises otherwise with ``throw=True``).
      supports: the supports' descriptions (``ElementKind.owner``), static.
      kinds: the supports' kind names, static.
      film_converged: (n_supports,) each fluid-film bearing's film solve converged at the
        solution with its eccentricity below ``max_eccentricity`` (tilting pads: each loaded
        pad's film above ``min_film``); True for the other supports.
    """

    displacement: Any
    load: Any
    mesh_force: Any
    reaction: Any
    journal_load: Any
    position: Any
    eccentricity: Any
    attitude: Any
    converged: Any
    supports: tuple[str, ...] = ()
    kinds: tuple[str, ...] = ()
    film_converged: Any = None

    def table(self) -> str:
        """The supports as text: load (N), its magnitude, position (µm), eccentricity."""
        rows = ["support                                   Wx (N)      Wy (N)     |W| (N)"
                "   x (um)    y (um)   ecc."]  # fmt: skip
        for j, name in enumerate(self.supports):
            w, xy = np.asarray(self.journal_load[j]), np.asarray(self.position[j]) * 1e6
            e = float(np.asarray(self.eccentricity[j]))
            rows.append(
                f"{name[:40]:40s} {w[0]:11.4g} {w[1]:11.4g} {np.hypot(*w):11.4g} "
                f"{xy[0]:9.3f} {xy[1]:9.3f} " + ("    -" if np.isnan(e) else f"{e:6.4f}")
            )
        return "\n".join(rows)


# ------------------------------------------------------------------ the solve
def static_analysis_unjitted(
    system: System, speed: Any, power: Any, gravity: Any
) -> tuple[Statics, Any]:
    """``static_analysis`` without the checks and the jit boundary (traceable, for use inside a
    differentiated function, e.g. ``with_static_loads`` before a sweep); returns the result and
    the last Newton step (clearances)."""
    speed = jnp.asarray(speed, dtype=jnp.float64)
    n = system.n_dof
    kinds_ = dict(system.components())
    # K: shafts and constant kinds (meshes zeroed) + the linear speed-dependent kinds
    meshes = {k.name: tuple(map(k.zeroed, its)) for k, its in kinds_.items() if k.sets_speed_ratio}
    const = constant_matrices(system.with_items(meshes) if meshes else system)
    K = const.K
    blocks = {}
    for kind in [k for k, _ in system.components() if k.static_load or k in linear_kinds(system)]:
        if kind is FLUID_FILM_BEARING:
            continue
        blocks[kind.name] = element_blocks(system, kind, speed)
        if kind in linear_kinds(system):
            K = K + scatter(n, *blocks[kind.name])
    # loads
    names = np.array([d for _, _, d in system.dof_table()])  # node and owned DOFs
    gravity = jnp.asarray(gravity, dtype=jnp.float64)
    rigid = jnp.where(names == "u", gravity[0], 0.0) + jnp.where(names == "v", gravity[1], 0.0)
    f_mesh, mesh_force = mesh_forces(system, speed, power)
    f = const.M @ rigid + f_mesh
    lat = np.flatnonzero(system.dof_mask("lateral"))
    films = system.items(FLUID_FILM_BEARING)
    ratios = system.speed_ratios()
    p_dofs = np.array(
        [system.dof(b.shaft, b.node, d) for b in films for d in (0, 1)], dtype=int
    ).reshape(-1)
    i_dofs = np.setdiff1d(lat, p_dofs)
    Kii = K[np.ix_(i_dofs, i_dofs)]
    q = jnp.zeros(n)
    if not films:
        q = q.at[i_dofs].set(jnp.linalg.solve(Kii, f[i_dofs]))
        p = jnp.zeros((0, 2))
        last = jnp.zeros(())
        film_F = jnp.zeros((0, 2))
        ecc = att = jnp.zeros((0,))
        ok = jnp.array(True)
        film_each = jnp.zeros((0,), dtype=bool)
    else:
        Kip = K[np.ix_(i_dofs, p_dofs)]
        Kpi, Kpp = K[np.ix_(p_dofs, i_dofs)], K[np.ix_(p_dofs, p_dofs)]
        X = jnp.linalg.solve(Kii, jnp.concatenate([Kip, f[i_dofs][:, None]], axis=1))
        S = Kpp - Kpi @ X[:, :-1]
        g = f[p_dofs] - Kpi @ X[:, -1]
        u, p, last, film_F, film_ok, spin = solve_journals(system, speed, ratios, S, g)
        q = q.at[p_dofs].set(p.reshape(-1))
        q = q.at[i_dofs].set(X[:, -1] - X[:, :-1] @ p.reshape(-1))
        ecc, att, ok, film_each = journal_state(system, u, p, last, film_F, film_ok, spin)
    # reactions of the supports, in components() order
    reactions, positions, eccs, atts, fine = [], [], [], [], []
    for kind, items in system.components():
        if not kind.static_load:
            continue
        if kind is FLUID_FILM_BEARING:
            reactions.append(film_F)
            positions.append(p)
            eccs.append(ecc)
            atts.append(att)
            fine.append(film_each)
            continue
        idx, kb = blocks[kind.name]
        force = -jnp.einsum("eij,ej->ei", kb, q[idx])
        first = np.array([system.dof(*kind.node_refs(it)[0], 0) for it in items])
        pos = [np.flatnonzero(idx[e] == first[e]) for e in range(len(items))]
        if any(len(x) != 1 or first[e] + 1 not in idx[e] for e, x in enumerate(pos)):
            continue  # a support that does not act on its node's translations
        cols = np.array([[x[0], int(np.flatnonzero(idx[e] == first[e] + 1)[0])]
                         for e, x in enumerate(pos)])  # fmt: skip
        rows = np.arange(len(items))[:, None]
        reactions.append(force[rows, cols])
        positions.append(q[idx][rows, cols])
        eccs.append(jnp.full(len(items), jnp.nan))
        atts.append(jnp.full(len(items), jnp.nan))
        fine.append(jnp.ones(len(items), dtype=bool))
    cat = lambda xs, shape: jnp.concatenate(xs) if xs else jnp.zeros(shape)  # noqa: E731
    reaction = cat(reactions, (0, 2))
    result = Statics(
        displacement=q,
        load=f,
        mesh_force=mesh_force,
        reaction=reaction,
        journal_load=-reaction,
        position=cat(positions, (0, 2)),
        eccentricity=cat(eccs, (0,)),
        attitude=cat(atts, (0,)),
        converged=ok,
        film_converged=cat(fine, (0,)),
        supports=tuple(
            k.owner(it) for k, its in system.components() if k.static_load for it in its
        ),
        kinds=tuple(k.name for k, its in system.components() if k.static_load for it in its),
    )
    return result, last


def _arrays_only(system: System, speed: Any, power: Any, gravity: Any) -> tuple[Statics, Any]:
    result, last = static_analysis_unjitted(system, speed, power, gravity)
    return result._replace(supports=(), kinds=()), last  # jit returns arrays only


_statics_jit = jax.jit(_arrays_only)


def _power_vector(system: System, power: Any) -> Any:
    n = len(system.gears)
    if power is None:
        return jnp.zeros(n)
    if is_traced(power):
        return jnp.broadcast_to(power, (n,))
    p = float_array(power, "power", "static_analysis")
    if np.ndim(p) == 0:
        p = np.full(n, float(p))
    if np.shape(p) != (n,):
        raise FieldError(
            f"static_analysis: field 'power' has shape {np.shape(p)}; give one power (W) per "
            f"gear mesh ({n} in this system), or one number for all.",
            field="power",
        )
    if np.any(np.asarray(p) < 0):
        raise FieldError(
            f"static_analysis: field 'power' must be >= 0 W (power flows from each mesh's "
            f"driving gear to its driven gear); got {np.asarray(p).tolist()}. For the reverse "
            f"flow, swap the mesh's driving and driven gears.",
            field="power",
        )
    if n == 0 and np.size(p):
        raise FieldError(
            "static_analysis: field 'power' is given but the system has no gear mesh.",
            field="power",
        )
    return jnp.asarray(p)


def static_analysis(
    system: System,
    speed: ArrayLike,
    *,
    power: ArrayLike | None = None,
    gravity: ArrayLike = (0.0, -STANDARD_GRAVITY),
    throw: bool = True,
) -> Statics:
    """The static state of ``system`` at driving speed ``speed`` (rad/s): deflections, support
    reactions, journal loads and eccentricities (see the module docstring).

    Args:
      system: the train; its fluid-film bearings need no ``load`` (it is what this computes).
      speed: driving speed (rad/s); > 0 with fluid-film bearings or transmitted power.
      power: power (W, >= 0) through each gear mesh (``System.gears`` order), or one number for
        all; ``None``: no mesh load (gravity only).
      gravity: (2,) acceleration of gravity (m/s^2, global x, y).
      throw: raise ``ValueError`` if Newton's method or a film solve failed (concrete inputs);
        ``False``: return with ``converged`` (usable under ``jit``, ``grad``).

    One compiled computation per system structure; differentiable with respect to every
    parameter (``jax.grad`` of any output), the journal positions implicitly.
    """
    concrete = not any_traced((system, speed, power, gravity))
    power = _power_vector(system, power)
    if concrete:
        sp = speed_values(speed, "static_analysis", "speed")
        if sp.shape != () or not np.isfinite(sp) or sp < 0:
            raise FieldError(
                f"static_analysis: field 'speed' must be one finite driving speed >= 0 (rad/s), "
                f"got {speed!r}.",
                field="speed",
            )
        films = system.items(FLUID_FILM_BEARING)
        if (films or np.any(np.asarray(power) > 0)) and not sp > 0:
            raise FieldError(
                "static_analysis: field 'speed' is 0; a fluid film carries no load at rest and "
                "a transmitted power needs a speed (torque = power / speed). Give the operating "
                "speed (rad/s).",
                field="speed",
            )
        g = float_array(gravity, "gravity", "static_analysis", shape=(2,))
        gravity = np.asarray(g)
        rest = system.replace_components({FLUID_FILM_BEARING.name: ()}) if films else system
        check_speed_range(rest, sp)
    result, last = _statics_jit(system, speed, power, jnp.asarray(gravity, dtype=jnp.float64))
    names = tuple(
        kind.owner(it) for kind, items in system.components() if kind.static_load for it in items
    )
    kinds_ = tuple(
        kind.name for kind, items in system.components() if kind.static_load for it in items
    )
    result = result._replace(supports=names, kinds=kinds_)
    if concrete:
        result = jax.tree_util.tree_map(np.asarray, result)
        result = result._replace(supports=names, kinds=kinds_)
        if throw:
            check_converged(result, float(sp), float(last))
    return result


def check_converged(result: Statics, speed: float, last: float) -> None:
    """Raise ``FieldError`` (naming the fluid-film bearings whose film cannot carry their share
    of the load, else Newton's method) if the concrete ``result`` of ``static_analysis`` at
    driving ``speed`` (rad/s; ``last``: its last Newton step, clearances) did not converge."""
    if bool(result.converged):
        return
    films = [j for j, k in enumerate(result.kinds) if k == FLUID_FILM_BEARING.name]
    failed = [j for j in films if not bool(result.film_converged[j])]
    detail = "; ".join(
        f"{result.supports[j]}: load {np.round(result.journal_load[j], 1).tolist()} N, "
        f"eccentricity {float(result.eccentricity[j]):.3g}"
        for j in (failed or films)
    )
    what = (
        f"the film of {', '.join(result.supports[j] for j in failed)} cannot carry its share of "
        f"the load there ({detail}; the film solve failed or, for a plain journal, the "
        f"eccentricity passed max_eccentricity; for a tilting-pad bearing a pad's film "
        f"fell below min_film or a pad found no tilt equilibrium)"
        if failed
        else f"Newton's method did not converge ({detail})"
    )
    raise FieldError(
        f"static_analysis: no static equilibrium found at speed {speed:.6g} rad/s "
        f"(last Newton step {last:.3g} clearances): {what}. Raise the speed or "
        f"the bearings' capacity (viscosity, length, diameter; smaller clearance), or "
        f"lower the load.",
        field="speed",
    )


def with_static_loads(system: System, statics: Statics) -> System:
    """``system`` with each fluid-film bearing's ``load`` set to its journal load in
    ``statics`` (a ``static_analysis`` of the same system); traced values stay traced, so a
    design objective can run the statics and the sweep in one differentiated function."""
    films = system.items(FLUID_FILM_BEARING)
    at = [j for j, k in enumerate(statics.kinds) if k == FLUID_FILM_BEARING.name]
    if len(at) != len(films):
        raise ValueError(
            f"with_static_loads: the statics have {len(at)} fluid-film bearings but the system "
            f"has {len(films)}; pass the static_analysis of this system."
        )
    new = []
    for b, j in zip(films, at, strict=True):
        out = jax.tree_util.tree_unflatten(*reversed(jax.tree_util.tree_flatten(b)))
        object.__setattr__(out, "load", statics.journal_load[j])
        new.append(out)
    return system.with_items({FLUID_FILM_BEARING.name: tuple(new)})
