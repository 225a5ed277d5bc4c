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
vmapped), one LU solve per (speed, harmonic), no matrix inverse, no Python loop over speeds.
The solves are those of ``jaxrotor.solve`` (one package for every analysis). Two solvers
(``choose_solver``): the dense LU with partial pivoting of the n x n dynamic stiffness (O(n^3)
per solve), and the default for all but small models, the block-tridiagonal LU of
``jaxrotor.solve.blocktri`` (O(n b^2) with blocks of b DOFs: b = 5 on a single shaft, 10 on the
geared turbo-chiller), whose every solve is refined once and checked, with a dense redo where
the check fails. Peak memory is one batch's matrices and factorisations (``n^2`` numbers per
matrix dense, ``3 n b`` block; ``working_bytes_per_speed``) plus the result, ``speeds x
harmonics x n_dof``. Gradients (``jax.grad``/``jax.jacfwd`` with respect to any physical
parameter: bearing coefficients, mesh stiffness, unbalances, ...) flow through the solves (by
implicit differentiation in the block solver).

Accuracy check: LU with partial pivoting is backward stable, so a residual is tiny even at an
exact undamped resonance, where the amplitudes are meaningless. Each solve therefore also returns
an estimate of the relative error of its amplitudes (``Response.error_estimate``; see
``jaxrotor.solve.solvers``) and a status code per speed (``Response.status``, computed in the
traced code: ``jaxrotor.solve.status``). ``unbalance_response`` raises ``SingularResponseError``
naming the speeds where the estimate exceeds ``singular_tol`` (or a bearing table does not
cover the speed, or the result is not finite), or with ``throw=False`` returns the status.
"""

from __future__ import annotations

import copy
from collections.abc import Iterable, Sequence
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from .. import dofs, solve
from .._pytree import pytree_dataclass
from .._validate import any_traced, is_traced, node_index
from ..model.components import Shaft, Unbalance
from ..model.system import System
from ..solve import SpeedSolution, grid
from . import orbits


def check_unbalances(system: System, unbalances: Iterable[Unbalance]) -> tuple[Unbalance, ...]:
    """The unbalances as a tuple, validated against ``system`` (``ValueError`` naming the
    unbalance and the fix)."""
    unbalances = tuple(unbalances)
    if not unbalances:
        raise ValueError("unbalances: give at least one jaxrotor.Unbalance.")
    for u in unbalances:
        if not isinstance(u, Unbalance):
            raise ValueError(
                f"unbalances: expected jaxrotor.Unbalance objects, got " f"{type(u).__name__}."
            )
        owner = f"Unbalance(shaft={u.shaft!r}, node={u.node})"
        i = system.topology.shaft_index(u.shaft, owner)
        node_index(u.node, system.topology.n_nodes[i], "node", owner, u.shaft)
    return unbalances


_check_unbalances = check_unbalances
SingularResponseError = solve.SingularResponseError
#: Names kept from before the solve package (``jaxrotor.solve`` holds them).
SOLVERS = solve.SOLVERS
BLOCK_BACKWARD_TOL = solve.BLOCK_BACKWARD_TOL
choose_solver = solve.choose_solver
grid_bucket = solve.grid_bucket
bucket_batch = solve.bucket_batch
equal_batches = solve.equal_batches
working_bytes_per_speed = solve.working_bytes_per_speed
default_batch_size = solve.default_batch_size


def force_vectors(system: System, unbalances: Sequence[Unbalance]) -> jax.Array:
    """Complex force amplitudes per unit ``w^2``: (n_shafts, n_dof), row k = harmonic of shaft k.

    With concrete magnitudes and angles the vectors are built in numpy (the same IEEE
    operations) and moved to a JAX array with ``jax.device_put`` (``jnp.asarray`` of a numpy
    array compiles a small program per shape), so a fresh process compiles nothing for them.
    """
    n_h = len(system.shafts)
    leaves = [(u.magnitude, u.angle) for u in unbalances]
    xp: Any = jnp if any_traced(leaves) else np
    f = xp.zeros((n_h, system.n_dof), dtype=xp.complex128)
    if not unbalances:
        return jax.device_put(f) if xp is np else f
    k = np.array([system.shaft_index(u.shaft) for u in unbalances])
    iu = np.array([system.dof(u.shaft, u.node, "u") for u in unbalances])
    iv = np.array([system.dof(u.shaft, u.node, "v") for u in unbalances])
    sigma = xp.asarray([float(system.topology.spin[i]) for i in k])
    me = xp.stack([xp.asarray(u.magnitude) for u in unbalances])
    ang = xp.stack([xp.asarray(u.angle) for u in unbalances])
    fu = me * xp.exp(1j * sigma * ang)
    if xp is np:
        np.add.at(f, (k, iu), fu)
        np.add.at(f, (k, iv), -1j * sigma * fu)
        return jax.device_put(f)  # no XLA program (jnp.asarray of numpy compiles one)
    f = f.at[k, iu].add(fu)
    return f.at[k, iv].add(-1j * sigma * fu)


def _sweep(
    system: System,
    unbalances: Sequence[Unbalance],
    speeds: ArrayLike,
    batch_size: int,
    solver: str = "dense",
    fallback: bool = False,
    singular_tol: float = 1e-6,
) -> SpeedSolution:
    """The unbalances' solves over the grid (``jaxrotor.solve.speed.sweep``): ONE ``lax.map``
    over batches of ``batch_size`` speeds, each batch vmapped, the grid padded to whole batches
    (``jaxrotor.solve.grid.map_batches``). ``fallback`` (block solver only, for traced calls
    where the host cannot redo a solve): a batch in which any solve fails the backward-error
    check is solved again with the dense LU in the compiled code."""
    forces = force_vectors(system, unbalances)
    return solve.sweep(system, forces, speeds, batch_size, solver, fallback, singular_tol)


_sweep_jit = jax.jit(_sweep, static_argnames=("batch_size", "solver", "fallback"))
#: The compiled sweep of ``unbalance_response`` (``_sweep`` under ``jax.jit``; static:
#: ``batch_size``, ``solver``, ``fallback``), for the drivers in ``jaxrotor.analysis.sweeps``.
response_sweep = _sweep_jit
#: The uncompiled sweep, for use inside other traced code (``jax.shard_map`` bodies).
response_sweep_unjitted = _sweep


@pytree_dataclass(meta=("solver",))
class Response:
    """Unbalance response over a speed grid.

    Attributes:
      system: the system solved (uncoupled variant if ``coupled=False`` was asked).
      speeds: (n_speeds,) driving speeds (rad/s).
      ratios: (n_h,) signed speed ratio of each harmonic's shaft (harmonic k = shaft k).
      amplitudes: complex (n_speeds, n_h, n_dof): ``q = sum_k Re(Z_k e^{i |r_k| Omega t})``.
      residual: (n_speeds, n_h) relative residual of each solve (backward error, ~1e-16).
      pivot_ratio: (n_speeds, n_h) smallest/largest LU pivot magnitude (near 0: near-singular).
      error_estimate: (n_speeds, n_h) estimated relative error of the lateral (u, v)
        ``amplitudes``, normwise over the nodes (~1e-14 typically, O(1) at an undamped
        resonance). ``throw=True`` raises where it exceeds ``singular_tol``.
      status: int32 (n_speeds,) status code per speed, the bitwise or over the harmonics
        (``jaxrotor.solve.status``: 0 ok, 1 refined dense, 2 near-singular, 4 outside a
        bearing table, 8 non-finite); computed in the traced code.
      harmonic_status: int32 (n_speeds, n_h) the same per harmonic.
      solver: how the solves were done: ``"dense"``, ``"block"``, or ``"block+dense:N"`` when N
        speeds failed the block solver's backward-error check and were redone densely.
    """

    system: System
    speeds: Any
    ratios: Any
    amplitudes: Any
    residual: Any
    pivot_ratio: Any
    error_estimate: Any = None
    solver: str = "dense"
    status: Any = None
    harmonic_status: Any = None

    @classmethod
    def from_solution(
        cls, system: System, speeds: ArrayLike, sol: SpeedSolution, solver: str = "dense"
    ) -> Response:
        """The response of a sweep's ``jaxrotor.solve.SpeedSolution`` (speeds, harmonics)."""
        code = sol.status
        if isinstance(code, np.ndarray):
            per_speed = np.bitwise_or.reduce(code, axis=1)
        elif not is_traced(code):  # on the host: no XLA program to compile for a reduction
            per_speed = jax.device_put(np.bitwise_or.reduce(np.asarray(code), axis=1))
        else:
            per_speed = solve.status.reduce(code, axis=1)
        return cls(
            system=system,
            speeds=speeds,
            ratios=system.speed_ratios(),
            amplitudes=sol.amplitudes,
            residual=sol.residual,
            pivot_ratio=sol.pivot_ratio,
            error_estimate=sol.error_estimate,
            solver=solver,
            status=per_speed,
            harmonic_status=code,
        )

    @property
    def ok(self) -> jax.Array | np.ndarray:
        """(n_speeds,) True where the status has no error bit (``jaxrotor.solve.status``)."""
        return ~solve.status.failed(self.status)

    @property
    def frequencies(self) -> jax.Array:
        """(n_speeds, n_h) excitation frequency of each harmonic (rad/s)."""
        return jnp.abs(self.ratios)[None, :] * self.speeds[:, None]

    def dof_amplitudes(self, shaft: str, node: int, dof: str | int) -> jax.Array:
        """Complex amplitude of one DOF, (n_speeds, n_h)."""
        return self.amplitudes[:, :, self.system.dof(shaft, node, dof)]

    def own_amplitudes(self, kind: str, index: int) -> jax.Array:
        """Complex amplitudes of the DOFs owned by element ``index`` of ``kind`` (a pedestal
        mass's ``u, v``; ``System.own_dofs``, in the kind's ``own_dofs`` order):
        (n_speeds, n_h, n_owned)."""
        return self.amplitudes[:, :, self.system.own_dofs(kind, index)]

    def complex_amplitudes(self, shaft: str, node: int) -> jax.Array:
        """Complex ``[U, V]`` of a node per harmonic: (n_speeds, n_h, 2)."""
        return self.amplitudes[:, :, dofs.translational(self.system.dof(shaft, node, 0))]

    def coefficients(self, shaft: str, node: int) -> jax.Array:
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
            raise ValueError(
                "paper_coefficients: defined for two-shaft systems; use "
                "coefficients() for any number of harmonics."
            )
        c = self.coefficients(shaft, node)
        return {
            "a1": c[:, 0, 0, 0],
            "b1": c[:, 0, 0, 1],
            "a2": c[:, 0, 1, 0],
            "b2": c[:, 0, 1, 1],
            "c1": c[:, 1, 0, 0],
            "d1": c[:, 1, 0, 1],
            "c2": c[:, 1, 1, 0],
            "d2": c[:, 1, 1, 1],
        }

    def max_radius(self, shaft: str, node: int) -> jax.Array:
        """Exact maximum orbit radius (m) over independent harmonic phases, (n_speeds,).

        ``max |sum_k M_k p(th_k)|`` over independent ``th_k`` (``orbits.max_radius_multi``): the
        supremum over time for incommensurate shaft speeds and the worst case over assembly
        phases otherwise (physics notes 3.2). Two shafts with the same speed magnitude (a ratio
        of exactly +-1) give two harmonics of the same frequency whose phases are locked; their
        sum is then one ellipse and this value is an upper bound (add their ``coefficients``
        first for the exact radius).
        """
        return orbits.max_radius_multi(self.coefficients(shaft, node))

    def min_radius(self, shaft: str, node: int) -> jax.Array:
        """Exact minimum orbit radius (m), two harmonics (n_speeds,)."""
        c = self.coefficients(shaft, node)
        if c.shape[1] == 1:
            return orbits.min_radius(c[:, 0], jnp.zeros_like(c[:, 0]))
        if c.shape[1] != 2:
            raise ValueError("min_radius: defined for one or two harmonics.")
        return orbits.min_radius(c[:, 0], c[:, 1])

    def peak_to_peak(self, shaft: str, node: int) -> jax.Array:
        """Peak-to-peak orbit size ``2 r_max`` (m), as engineers report it, (n_speeds,)."""
        return 2.0 * self.max_radius(shaft, node)

    def time_history(self, shaft: str, node: int, t: ArrayLike, speed_index: int) -> jax.Array:
        """``q1(t), q2(t)`` (m) at one grid speed: array (len(t), 2)."""
        t = jnp.asarray(t, dtype=jnp.float64)
        z = self.complex_amplitudes(shaft, node)[speed_index]  # (n_h, 2)
        w = self.frequencies[speed_index]  # (n_h,)
        ph = jnp.exp(1j * w[None, :] * t[:, None])  # (nt, n_h)
        return jnp.real(ph @ z)


def _with_ratio(shaft: Shaft, ratio) -> Shaft:
    """Copy of ``shaft`` with ``speed_ratio`` set, not re-validated (``ratio`` may be traced)."""
    out = copy.copy(shaft)
    object.__setattr__(out, "speed_ratio", ratio)
    return out


def uncoupled(system: System) -> System:
    """The paper's "uncoupled" model: gear meshes removed, each shaft keeping its speed ratio.

    Generic over element kinds (``jaxrotor.elements``): each kind keeps, drops or replaces its
    components (``ElementKind.uncouple``; gear meshes are dropped). Every shaft but the driver
    gets an explicit ``speed_ratio`` equal to its geared ratio ``System.speed_ratios()``, which
    stays a function of the (removed) gears' base radii, so the uncoupled response is
    differentiable with respect to them too, and this works on traced systems. The spin
    directions are those of the coupled system.
    """
    ratios = system.speed_ratios()
    spin = system.topology.spin
    shafts = list(system.shafts)
    kept = {
        kind.name: tuple(x for x in map(kind.uncouple, items) if x is not None)
        for kind, items in system.components()
    }
    # Validate the structure with concrete placeholder ratios (the static spin signs) ...
    placeholders = [
        s if i == 0 else _with_ratio(s, np.float64(spin[i])) for i, s in enumerate(shafts)
    ]
    out = system.replace_components(kept, shafts=placeholders)
    # ... then put in the actual (possibly traced) ratios; the topology depends only on signs.
    real = tuple(s if i == 0 else _with_ratio(s, ratios[i]) for i, s in enumerate(shafts))
    object.__setattr__(out, "shafts", real)
    return out


class Prepared(NamedTuple):
    """The checked inputs of an unbalance-response entry point (``prepare_response``)."""

    system: System
    unbalances: tuple[Unbalance, ...]
    speeds: Any
    solver: str
    throw: bool
    probes: tuple[tuple[str, int], ...] | None


def prepare_response(
    system: System,
    unbalances: Iterable[Unbalance],
    speeds: ArrayLike,
    owner: str,
    coupled: bool = True,
    solver: str = "auto",
    throw: bool = True,
    check: bool | None = None,
    *,
    traced_ok: bool = True,
    probes: Any = None,
) -> Prepared:
    """The checks every unbalance-response entry point (``unbalance_response``, the sweep
    drivers of ``jaxrotor.analysis.sweeps``) starts with, in this order: ``throw`` (``check``,
    its former name, wins when given), the system solved (``uncoupled`` for ``coupled=False``),
    the unbalances (``check_unbalances``), the speed grid (``jaxrotor.solve.check_grid``: numpy
    unless traced; a traced grid raises unless ``traced_ok``), the probes if given
    (``jaxrotor.solve.probe_keys``, ``((shaft, node), ...)``) and the solver
    (``choose_solver``). Raises ``ValueError`` naming ``owner`` and the field."""
    throw = throw if check is None else check
    if not coupled:
        system = uncoupled(system)
    unbalances = check_unbalances(system, unbalances)
    speeds = grid.check_grid(system, speeds, owner, traced_ok=traced_ok)
    keys = None if probes is None else solve.probe_keys(system, probes, owner)[0]
    return Prepared(system, unbalances, speeds, choose_solver(system, solver), throw, keys)


def unbalance_response(
    system: System,
    unbalances: Iterable[Unbalance],
    speeds: ArrayLike,
    *,
    coupled: bool = True,
    batch_size: int | None = None,
    throw: bool = True,
    singular_tol: float = 1e-6,
    solver: str = "auto",
    check: bool | None = None,
) -> Response:
    """Unbalance response of ``system`` over driving ``speeds`` (rad/s).

    Solves, for every speed ``Omega`` and every shaft k (harmonic k, frequency
    ``w_k = |r_k| Omega``), ``(K - w_k^2 M + i w_k (C + G)) Z_k = w_k^2 F_k`` with all matrices
    at ``Omega`` (see the module docstring): one compiled computation over the grid.

    Args:
      system: the rotor train.
      unbalances: ``Unbalance`` objects on any shafts.
      speeds: (n,) driving speeds (rad/s, >= 0). At speed 0 the response is 0.
      coupled: ``False`` removes the gear meshes (each shaft on its own, seed Figs. 9-10).
      batch_size: speeds per vmapped batch (default from a 64 MB budget). Peak memory is about
        ``batch_size x (32 n_h + 64) n_dof^2`` bytes plus the result.
      throw: with concrete inputs, raise ``SingularResponseError`` where a solve is singular or
        nearly so (estimated relative error of the amplitudes, ``Response.error_estimate``,
        above ``singular_tol``), a bearing table does not cover the speed, or the amplitudes
        are not finite, naming the speeds, instead of returning meaningless numbers;
        ``throw=False`` returns the raw values with ``Response.status`` (also the behaviour
        inside ``jit``/``vmap``/``grad``, where nothing can be raised: check ``status``).
      check: the former name of ``throw`` (kept; ``throw`` wins when ``check`` is None).
      singular_tol: the largest acceptable estimated relative error (default 1e-6).
      solver: ``"auto"`` (default), ``"block"`` or ``"dense"``; see ``choose_solver``. The
        block-tridiagonal solver costs O(n_dof) per solve instead of O(n_dof^3); every one of
        its solves is checked (backward error at most ``BLOCK_BACKWARD_TOL``) and any that fail
        are redone with the dense LU: on the host for concrete inputs, in the compiled code
        (``lax.cond`` per batch) when called inside ``jit``/``grad``. Both solvers give the
        same amplitudes to rounding and the same gradients.

    Returns:
      ``Response``. Example: the isotropic Jeffcott rotor of ``jaxrotor.examples.jeffcott``
      (physics notes 5.1) at r = w/w_n = 2 has ``|Z| = e r^2 / sqrt((1 - r^2)^2 + (2 zeta r)^2)``
      = 133.286 um, lagging the unbalance by 178.472 deg::

        >>> import numpy as np, jaxrotor as jr
        >>> from jaxrotor.examples import jeffcott
        >>> m = jeffcott.build()
        >>> resp = jr.unbalance_response(m.system, m.unbalances, [2 * jeffcott.natural_frequency()])
        >>> z = resp.dof_amplitudes("rotor", 0, "u")[0, 0]
        >>> round(float(abs(z)) * 1e6, 3), round(float(-np.angle(z, deg=True)), 3)
        (133.286, 178.472)
    """
    system, unbalances, speeds, solver, throw, _ = prepare_response(
        system, unbalances, speeds, "unbalance_response", coupled, solver, throw, check
    )

    def run(padded, **static):
        return _sweep_jit(system, unbalances, padded, **static, singular_tol=singular_tol), None

    out, label, speeds, _, concrete = solve.grid_sweep(
        system,
        speeds,
        run,
        lambda _: force_vectors(system, unbalances),
        inputs=unbalances,
        solver=solver,
        n_harmonics=len(system.shafts),
        batch_size=batch_size,
        singular_tol=singular_tol,
        backward_tol=BLOCK_BACKWARD_TOL,  # read at call time (tests set it)
    )
    resp = Response.from_solution(system, speeds, out, label)
    if throw and concrete:
        raise_if_singular(resp, singular_tol)
    return resp


def raise_if_singular(resp: Response, tol: float, owner: str = "unbalance_response") -> None:
    """Host side: raise ``SingularResponseError`` naming the (speed, harmonic) pairs whose
    solves failed (status with an error bit; non-finite amplitudes count too)."""
    code = np.asarray(resp.harmonic_status)
    solve.status.raise_if_failed(
        owner,
        code,
        np.asarray(resp.speeds),
        tol=tol,
        harmonics=tuple(
            (s.name, abs(float(r))) for s, r in zip(resp.system.shafts, resp.ratios, strict=True)
        ),
        error_estimate=resp.error_estimate,
        pivot_ratio=resp.pivot_ratio,
    )
