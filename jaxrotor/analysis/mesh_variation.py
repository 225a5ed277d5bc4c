r"""Mesh-stiffness variation: parametric response by harmonic balance, and its stability.

The mesh stiffness varies with the tooth-pair alternation, ``k_m(t) = k_bar + sum_n k_n
cos(n w_m t + phi_n)``, ``w_m = z_1 |Omega_1|`` (``MeshStiffnessVariation``). With
``kappa_n = k_n e^{i phi_n} / 2`` (``kappa_-n = conj(kappa_n)``) and ``H = h h^T`` on the mesh
DOFs (seed Eq. A.4), the equations of motion

    M q'' + (C + G) q' + (K + dk(t) H) q = f(t),   dk(t) = sum_{0<|n|<=N} kappa_n e^{i n w_m t}

couple an excitation at w (an unbalance or a runout at a shaft's speed) to the frequencies
``nu_p = w + p w_m`` of all p (the operator is real, so ``Re`` of the complex solution solves the
real problem; negative ``nu_p`` are allowed). Harmonic balance keeps ``|p| <= P`` (the order)::

    D(nu_p) Z_p + H sum_n kappa_n Z_{p-n} = F delta_p0 - kappa_p E h,     p = -P..P

(``E``: a runout's prescribed mesh deflection, which the varying stiffness modulates too;
``jaxrotor.elements.gear.mesh_deflection_force``). One dense ``(2P+1) n`` solve per (speed, base
harmonic) by ``solve.linear_solve`` (the error estimate and status of the solve package).
Truncation: ``truncation`` is the largest edge harmonic ``|Z_{+-P}|`` relative to the largest
``|Z_p|`` (lateral DOFs); the ladder decays geometrically, by about ``|kappa| / |D|`` per step,
so the neglected harmonics are smaller than the edge ones. ``parametric_response`` raises where
it exceeds ``truncation_tol`` (raise the order).

Stability (Hill's method, ``floquet_exponents``): the free equations have solutions
``e^{lambda t} sum_p Z_p e^{i p w_m t}``; ``lambda`` are the eigenvalues of the linearised Hill
matrix of order P. Each Floquet exponent appears once per p (shifted by ``i p w_m``); the
representative of an eigenvector is trusted where its energy sits in ``|p| < P``. A positive real
part is a parametric instability: the periodic harmonic-balance solution exists there but is not
what the machine does (the motion grows). ``parametric_response`` computes it per speed and
raises ``ParametricInstabilityError`` naming the speeds (``throw=False``: ``unstable``).

Transmission error under the varying stiffness (``transmission_errors``, of the varying mesh):
harmonic n of the TE is one more base harmonic, ``w = n w_m``, forced by ``-(k_bar + i w c_m)
E_n h`` at p = 0 and modulated like a runout (``-kappa_p E_n h``). Its ladder holds the rung
p = -n, of frequency exactly 0 (the product of the stiffness variation and the TE has a mean:
a static mesh deflection), where ``D(0) = K`` is singular: the gear train's free twist, a rigid
rotation ``phi`` of the shafts in the ratio of their base radii that deflects no mesh (``h . phi =
0``), has no stiffness. The block matrix ``A`` of that ladder then has the null vector ``phi``
at rung -n (and zero elsewhere: ``K phi = 0``, and the coupling ``H phi = h (h . phi) = 0``
sends nothing from it to the other rungs), and the load is orthogonal to it (every force acts
through ``h``: ``phi^T h = 0``): the ladder has solutions, unique but for a mean rotation
``c phi`` that carries no mesh, bearing or lateral force. We take the one with zero mean rotation,
``phi^T Z_-n = 0``, by solving ``(A + sigma psi phi^T) Z = rhs`` at that rung (a rank-r shift
with the right and left null vectors ``phi``, ``psi`` of ``K``, from its SVD at the first speed,
``rigid_modes``; ``sigma = ||K||_2`` keeps the conditioning of the rest): a solution of ``A Z =
rhs`` with ``phi^T Z = 0`` solves it, and it is nonsingular, so that is the one it gives. The
free twist is checked per speed (``twist_check``: the larger of ``|psi^H rhs| / |rhs|`` at the
zero rung, the load's projection on it, and ``max(|K phi|, |psi^H K|) / ||K||_2``, that it is
still K's null space at this speed; ``parametric_response`` raises above ``TWIST_TOL``). The
same zero-mean solution is the minimum-norm solution of the singular ladder (its null space is
``phi`` at that rung), which the tests compare against (numpy's SVD least squares).

Not covered: a transmission error of another mesh than the varying one (its frequencies are not
commensurate with the ladder), frequency-dependent elements (a ``ValueError``).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import scipy.linalg
from jax.typing import ArrayLike

from .. import solve
from .._pytree import pytree_dataclass
from .._validate import any_traced
from ..assembly import bearing_matrices, combine, constant_matrices, frequency_kinds
from ..model.excitations import (
    GearRunout,
    MeshStiffnessVariation,
    TransmissionError,
    with_mesh_teeth,
)
from ..model.system import System
from ..solve import Dense, dynamic_stiffness, grid, linear_solve, stiffness_bound
from .gear_excitation import check_excitations, excitation, mesh_data
from .harmonic import check_unbalances


class ParametricInstabilityError(ValueError):
    """The mesh-stiffness variation makes the train parametrically unstable at some speeds."""


def _kappa(var: MeshStiffnessVariation) -> jax.Array:
    a = jnp.asarray(var.amplitudes, jnp.float64)
    return 0.5 * a * jnp.exp(1j * jnp.asarray(var.phases, jnp.float64))


def _mesh_matrix(system: System, var: MeshStiffnessVariation) -> tuple[jax.Array, jax.Array]:
    """``(H (n, n), h (n,))``: ``h h^T`` and ``h`` of the varying mesh on the global DOFs."""
    m = mesh_data(system, var.mesh)
    h = jnp.zeros(system.n_dof).at[m["idx"]].set(m["h"])
    return jnp.outer(h, h), h


def _shift(L: int, d: int) -> np.ndarray:
    """``S[p, p - d] = 1`` on the ladder indices 0..L-1."""
    return np.eye(L, k=-d)


#: Largest ``twist_check``: the relative projection ``|psi^H rhs| / |rhs|`` of a zero-frequency
#: rung's load on the free twist, and the relative residuals ``|K phi| / ||K||``, ``|psi^H K| /
#: ||K||`` at each speed. All are zero in exact arithmetic (the load acts through h, and h . phi =
#: 0; phi is K's null space); computed, they are the SVD's error in phi (``~ n eps ||K|| /
#: s_gap``: ~1e-13 where the smallest elastic singular value is above 1e-3 of the largest) and
#: the products' rounding. A load that drives the free twist (a torque on the train at w = 0), or
#: a twist that K holds at another speed, gives O(1e-3) or more.
TWIST_TOL = 1e-8
#: Singular values of K below ``RIGID_RTOL n eps ||K||_2`` are its free twists (``rigid_modes``):
#: computed, a true zero comes out at ~ eps ||K||_2; the elastic ones of a rotor train are above
#: 1e-8 ||K||_2 (a shaft's torsion against its bearings' stiffness).
RIGID_RTOL = 1e3


def rigid_modes(system: System, speed: float) -> tuple[np.ndarray, np.ndarray, float]:
    """``(psi (n, r), phi (n, r), ||K||_2)``: the left and right null vectors of ``K`` at
    ``speed`` (on the host, by SVD; singular values below ``RIGID_RTOL n eps ||K||_2``),
    orthonormal: the gear train's free twists (one per set of shafts that gears join and nothing
    holds in torsion)."""
    from ..assembly import assemble

    K = np.asarray(assemble(system, float(speed)).K)
    u, sv, vh = np.linalg.svd(K)
    null = sv <= RIGID_RTOL * K.shape[0] * np.finfo(float).eps * sv[0]
    return u[:, null], vh[null].conj().T, float(sv[0])


def _ladder(system, forces, defl, var, order, speed, tol, zero_rung, rigid):
    """The harmonic-balance solves of every base harmonic at one speed: ``(Z (n_h, L, n),
    backward error, error estimate, status, twist check (n_h,))``. ``zero_rung`` (n_h,): the rung of
    frequency 0 of each base harmonic (-1: none), where ``rigid = (psi, phi, sigma)`` shifts the
    free twist (module docstring)."""
    L = 2 * order + 1
    n = system.n_dof
    speed = jnp.asarray(speed, jnp.float64)
    mats = combine(constant_matrices(system), bearing_matrices(system, speed), speed)
    H, h = _mesh_matrix(system, var)
    kappa = _kappa(var)
    k1 = system.shaft_index(system.gears[var.mesh].driving_shaft)
    w_m = var.teeth * jnp.abs(system.speed_ratios()[k1]) * speed
    p = jnp.arange(-order, order + 1, dtype=jnp.float64)
    lateral = np.tile(system.dof_mask("translational"), L)
    coupling = jnp.zeros((L * n, L * n), jnp.complex128)
    coupling_abs = jnp.zeros((L * n, L * n))
    for d in range(1, var.n_harmonics + 1):
        if d >= L:
            break
        for sgn, kap in ((1, kappa[d - 1]), (-1, jnp.conj(kappa[d - 1]))):
            s = jnp.asarray(_shift(L, sgn * d))
            coupling = coupling + jnp.kron(s, kap * H)
            coupling_abs = coupling_abs + jnp.kron(s, jnp.abs(kap) * jnp.abs(H))
    coupling_abs = jax.lax.stop_gradient(coupling_abs)
    psi, phi, sigma = (jax.lax.stop_gradient(jnp.asarray(x)) for x in rigid)
    twist = sigma * psi @ phi.conj().T  # (n, n): the rank-r shift of the free twist
    k_abs = jnp.where(sigma > 0, sigma, 1.0)
    residual = jax.lax.stop_gradient(
        jnp.maximum(
            jnp.max(jnp.abs(mats.K @ phi), initial=0.0),
            jnp.max(jnp.abs(psi.T @ mats.K), initial=0.0),
        )
        / k_abs
    )

    def one(rho, f0, f1, f2, e, zr):
        w = rho * speed
        at_zero = jnp.arange(L) == zr  # (L,): the rung of frequency 0 (none: all False)
        nus = jnp.where(at_zero, 0.0, w + p * w_m)
        d = jax.vmap(lambda nu: dynamic_stiffness(mats, nu))(nus)  # (L, n, n)
        b = jax.vmap(lambda nu: stiffness_bound(mats, jnp.abs(nu)))(nus)
        shift = at_zero.astype(jnp.float64)
        a = (
            jax.scipy.linalg.block_diag(*[d[i] for i in range(L)])
            + coupling
            + jnp.kron(jnp.diag(shift), twist)
        )
        bound = (
            jax.scipy.linalg.block_diag(*[b[i] for i in range(L)])
            + coupling_abs
            + jnp.kron(jnp.diag(shift), jnp.abs(twist))
        )
        rhs = jnp.zeros((L, n), jnp.complex128).at[order].set(f0 + w * f1 + w**2 * f2)
        for dd in range(1, var.n_harmonics + 1):
            if dd > order:
                break
            rhs = rhs.at[order + dd].add(-kappa[dd - 1] * e * h)
            rhs = rhs.at[order - dd].add(-jnp.conj(kappa[dd - 1]) * e * h)
        r0 = jnp.sum(jnp.where(at_zero[:, None], rhs, 0.0), axis=0)  # the zero rung's load
        scale = jnp.max(jnp.abs(rhs))
        leak = jnp.max(jnp.abs(psi.conj().T @ r0), initial=0.0) / jnp.where(scale > 0, scale, 1)
        leak = jnp.where(jnp.any(at_zero), jnp.maximum(leak, residual), 0.0)
        sol = linear_solve(Dense(), a, rhs.reshape(-1)[:, None], bound, lateral, tol)
        z = sol.value[:, 0].reshape(L, n)
        return z, sol.backward_error[0], sol.error_estimate[0], sol.status[0], leak

    e = defl[:, var.mesh]
    args = (forces.ratios, forces.static, forces.rate, forces.inertial, e, zero_rung)
    return jax.vmap(one)(*args)


def _sweep(system, unbalances, runouts, tes, var, speeds, order, tol, zero_rung, rigid):
    forces, defl = excitation(system, unbalances, runouts, tes)
    out = jax.lax.map(
        lambda s: _ladder(system, forces, defl, var, order, s, tol, zero_rung, rigid), speeds
    )
    return out, forces.ratios


_sweep_jit = jax.jit(_sweep, static_argnames=("order",))


def _zero_rungs(system: System, tes: tuple, order: int) -> np.ndarray:
    """(n_h,) the ladder index of the frequency-0 rung of each base harmonic, -1 for none: TE
    harmonic n (base ``n w_m``) has it at p = -n when n <= order."""
    rungs = [-1] * len(system.shafts)
    for te in tes:
        rungs += [order - n if n <= order else -1 for n in range(1, te.n_harmonics + 1)]
    return np.asarray(rungs, dtype=np.int32)


@pytree_dataclass(meta=("order",))
class ParametricResponse:
    """Harmonic-balance response with a varying mesh stiffness over a speed grid.

    Attributes:
      system: the system; speeds: (S,) driving speeds (rad/s).
      ratios: (n_h,) base frequency per unit speed of each base harmonic (the shafts' 1x, then
        each transmission error's ``n z_1 |r_1|``).
      tooth_ratio: ``z_1 |r_1|``: the mesh frequency per unit driving speed.
      amplitudes: complex (S, n_h, 2P+1, n_dof): ``q = Re sum_k sum_p Z_kp e^{i (w_k + p w_m) t}``.
      error_estimate, status: (S, n_h) of each ladder solve (``jaxrotor.solve``).
      truncation: (S,) the largest ``|Z_{+-P}| / max_p |Z_p|`` (lateral DOFs).
      max_real_exponent: (S,) the largest real part of the trusted Floquet exponents (1/s), or
        None where not computed; unstable: (S,) where it is positive.
      order: P.
      twist_check: (S, n_h) of each ladder with a zero-frequency rung (0 without one; module
        docstring, ``TWIST_TOL``): at rounding level where the free twist is unloaded and free.
    """

    system: System
    speeds: Any
    ratios: Any
    tooth_ratio: Any
    amplitudes: Any
    error_estimate: Any
    status: Any
    truncation: Any
    max_real_exponent: Any = None
    unstable: Any = None
    order: int = 1
    twist_check: Any = None

    def frequencies(self) -> jax.Array:
        """(S, n_h, 2P+1) the frequency (rad/s, signed) of each ladder harmonic."""
        p = jnp.arange(-self.order, self.order + 1)
        w = self.ratios[None, :, None] * self.speeds[:, None, None]
        return w + p[None, None, :] * self.tooth_ratio * self.speeds[:, None, None]


def floquet_exponents(
    M: ArrayLike,
    C: ArrayLike,
    K: ArrayLike,
    H: ArrayLike,
    kappa: ArrayLike,
    w_m: float,
    order: int,
) -> tuple[np.ndarray, np.ndarray]:
    """Hill's method on the host: ``(lambda, central)`` of ``M q'' + C q' + (K + dk(t) H) q = 0``
    with ``dk = sum_n kappa_n e^{i n w_m t} + c.c.`` (``kappa`` (N,) complex), order P.

    Linearised with ``Y_p = (lambda + i p w_m) Z_p``: ``lambda [Z; M Y] = [Y - i p w_m Z;
    -K Z - C Y - i p w_m M Y - H sum_n kappa_n Z_{p-n}]``, a generalised eigenproblem of size
    ``2 n (2P+1)`` (scipy's QZ). ``central``: the representatives in the fundamental strip
    ``|Im lambda| <= w_m / 2`` whose eigenvector's energy (``|Z|^2``) is mostly (> 1/2) in
    ``|p| < P``: the converged Floquet exponents (each appears shifted by ``i p w_m`` for every
    p); the rest are copies or truncation artefacts (near ``|Im| ~ P w_m``, moving with P).
    """
    M, C, K, H = (np.asarray(x, dtype=np.complex128) for x in (M, C, K, H))
    kappa = np.atleast_1d(np.asarray(kappa, dtype=np.complex128))
    n, L = M.shape[0], 2 * order + 1
    p = np.arange(-order, order + 1)
    eye = np.eye(n)
    A = np.zeros((2 * n * L, 2 * n * L), dtype=np.complex128)
    B = np.zeros_like(A)
    for i, pi in enumerate(p):
        z, y = slice(2 * n * i, 2 * n * i + n), slice(2 * n * i + n, 2 * n * (i + 1))
        A[z, z] = -1j * pi * w_m * eye
        A[z, y] = eye
        A[y, z] = -K
        A[y, y] = -C - 1j * pi * w_m * M
        B[z, z] = eye
        B[y, y] = M
        for d, kap in enumerate(kappa, start=1):
            for sgn, kk in ((1, kap), (-1, np.conj(kap))):
                j = i - sgn * d
                if 0 <= j < L:
                    A[y, slice(2 * n * j, 2 * n * j + n)] -= kk * H
    lam, vec = scipy.linalg.eig(A, B)
    energy = np.stack([np.sum(np.abs(vec[2 * n * i : 2 * n * i + n]) ** 2, 0) for i in range(L)])
    inner = energy[1:-1].sum(0) if L > 2 else energy[order : order + 1].sum(0)
    central = inner > 0.5 * energy.sum(0)
    # one representative per exponent: the fundamental strip |Im lambda| <= w_m / 2 (the
    # truncation artefacts sit near the ladder's edge, |Im| ~ P w_m, and move with P)
    strip = np.abs(lam.imag) <= 0.5 * w_m * (1 + 1e-6)
    return lam, central & strip & np.isfinite(lam)


def parametric_response(
    system: System,
    speeds: ArrayLike,
    variation: MeshStiffnessVariation,
    *,
    unbalances: Iterable[Any] = (),
    runouts: Iterable[GearRunout] = (),
    transmission_errors: Iterable[TransmissionError] = (),
    order: int = 2,
    stability: bool = True,
    throw: bool = True,
    singular_tol: float = 1e-6,
    truncation_tol: float = 1e-6,
) -> ParametricResponse:
    """Response to unbalances, runouts and transmission errors with the mesh stiffness varying
    (module docstring).

    Args:
      system, speeds: as ``gear_response`` (speeds > 0).
      variation: the ``MeshStiffnessVariation`` of one mesh.
      unbalances, runouts: the excitations at the shafts' speeds.
      transmission_errors: the static TE of the varying mesh (its tooth count that of the
        variation): base harmonics ``n w_m``, whose ladders hold a zero-frequency rung solved
        with zero mean rotation of the free twist (module docstring; needs a concrete system:
        the free twist is found on the host).
      order: P >= 1, harmonics ``w + p w_m`` for ``|p| <= P``.
      stability: compute the Floquet exponents per speed (host, QZ of size ``2 n (2P+1)``).
      throw: raise on a failed solve (``SingularResponseError``), a truncation above
        ``truncation_tol`` (``ValueError``: raise the order) or a parametric instability
        (``ParametricInstabilityError``), naming the speeds.
    """
    if not isinstance(variation, MeshStiffnessVariation):
        raise ValueError(
            f"parametric_response: variation must be a jaxrotor.analysis.mesh_variation."
            f"MeshStiffnessVariation, got {type(variation).__name__}."
        )
    if isinstance(order, bool) or not isinstance(order, int) or order < 1:
        raise ValueError(f"parametric_response: order must be an int >= 1, got {order!r}.")
    if frequency_kinds(system):
        raise ValueError(
            "parametric_response: frequency-dependent elements are not supported (their "
            "matrices would be needed at every ladder frequency); use constant elements."
        )
    unbalances = tuple(unbalances)
    if unbalances:
        unbalances = check_unbalances(system, unbalances)
    runouts, tes = check_excitations(system, runouts, transmission_errors)
    variation = with_mesh_teeth(system, variation)  # the mesh index; teeth=None: the mesh's
    for te in tes:
        if (te.mesh, te.teeth) != (variation.mesh, variation.teeth):
            raise ValueError(
                f"parametric_response: a TransmissionError of mesh {te.mesh} with {te.teeth} "
                f"teeth under the variation of mesh {variation.mesh} ({variation.teeth} teeth): "
                f"only the varying mesh's own transmission error is supported (its harmonics "
                f"are multiples of the mesh frequency); solve the other one with gear_response."
            )
    if not (unbalances or runouts or tes):
        raise ValueError("parametric_response: give unbalances, runouts or transmission errors.")
    speeds = grid.check_grid(system, speeds, "parametric_response", traced_ok=False)
    if np.any(speeds <= 0):
        raise ValueError("parametric_response: speeds must be > 0 rad/s.")
    zero_rung = _zero_rungs(system, tes, order)
    n = system.n_dof
    rigid = (np.zeros((n, 0)), np.zeros((n, 0)), 0.0)
    if np.any(zero_rung >= 0):
        if any_traced(system):
            raise ValueError(
                "parametric_response: a transmission error under a varying stiffness needs the "
                "train's free twist, found on the host (SVD of K): call it with a concrete "
                "system (not under jax.grad or jax.jit of its parameters)."
            )
        rigid = rigid_modes(system, float(speeds[0]))
    (z, _, err, code, leak), ratios = _sweep_jit(
        system,
        unbalances,
        runouts,
        tes,
        variation,
        jnp.asarray(speeds),
        order,
        singular_tol,
        jnp.asarray(zero_rung),
        rigid,
    )
    lat = system.dof_mask("translational")
    za = np.abs(np.asarray(z)[..., lat])  # (S, n_h, L, n_lat)
    size = za.max(axis=(1, 2, 3))
    edge = np.maximum(za[:, :, 0].max(axis=(1, 2)), za[:, :, -1].max(axis=(1, 2)))
    trunc = np.where(size > 0, edge / np.where(size > 0, size, 1.0), 0.0)
    concrete = not any_traced((system, unbalances, runouts, variation))
    max_re = unstable = None
    if stability and concrete:
        max_re, unstable = stability_margin(system, variation, speeds, order)
    resp = ParametricResponse(
        system=system,
        speeds=jax.device_put(speeds),
        ratios=ratios,
        tooth_ratio=variation.teeth
        * abs(
            float(
                system.speed_ratios()[
                    system.shaft_index(system.gears[variation.mesh].driving_shaft)
                ]
            )
        ),
        amplitudes=z,
        error_estimate=err,
        status=code,
        truncation=trunc,
        max_real_exponent=max_re,
        unstable=unstable,
        order=order,
        twist_check=leak,
    )
    if throw and concrete:
        solve.status.raise_if_failed(
            "parametric_response",
            np.asarray(code),
            speeds,
            tol=singular_tol,
            error_estimate=np.asarray(err),
        )
        if unstable is not None and np.any(unstable):
            bad = np.flatnonzero(unstable)
            raise ParametricInstabilityError(
                f"parametric_response: parametric instability (a Floquet exponent with real "
                f"part up to {max_re[bad].max():.3e} 1/s > 0) at {bad.size} speed(s) "
                f"{np.round(speeds[bad], 3).tolist()[:8]} rad/s: the periodic response does not "
                f"exist there (the motion grows). Add damping, reduce the stiffness variation, "
                f"or move the speed; throw=False returns the values with `unstable`."
            )
        bad = np.flatnonzero(np.asarray(leak).max(axis=1) > TWIST_TOL)
        if bad.size:
            raise ValueError(
                f"parametric_response: the free twist of the train is loaded at a zero-frequency "
                f"rung, or K holds it at another speed (twist_check "
                f"{np.asarray(leak)[bad].max():.2e} > TWIST_TOL {TWIST_TOL:.0e}) at {bad.size} "
                f"speed(s) {np.round(speeds[bad], 3).tolist()[:8]} rad/s: the zero-mean static "
                f"response is not defined there. Check what loads or holds the gears' torsion."
            )
        bad = np.flatnonzero(trunc > truncation_tol)
        if bad.size:
            raise ValueError(
                f"parametric_response: the harmonic-balance ladder of order {order} is not "
                f"converged at {bad.size} speed(s) {np.round(speeds[bad], 3).tolist()[:8]} rad/s "
                f"(edge harmonics {trunc[bad].max():.2e} of the largest > truncation_tol "
                f"{truncation_tol:.1e}); raise the order."
            )
    return resp


def stability_margin(
    system: System, variation: MeshStiffnessVariation, speeds: np.ndarray, order: int
) -> tuple[np.ndarray, np.ndarray]:
    """``(max_real_exponent (S,), unstable (S,))`` by ``floquet_exponents`` per speed.

    Unstable where the largest trusted real part exceeds ``1e-9 max|lambda|`` (the QZ
    eigenvalues' rounding, ``n eps ||A||``, is far below it)."""
    from ..assembly import assemble

    variation = with_mesh_teeth(system, variation)
    m = mesh_data(system, variation.mesh)  # on the host: no small programs to compile
    h = np.zeros(system.n_dof)
    h[m["idx"]] = np.asarray(m["h"])
    H = np.outer(h, h)
    kappa = 0.5 * np.asarray(variation.amplitudes) * np.exp(1j * np.asarray(variation.phases))
    k1 = system.shaft_index(system.gears[variation.mesh].driving_shaft)
    r1 = abs(float(system.speed_ratios()[k1]))
    out, flag = [], []
    for s in np.asarray(speeds, dtype=float):
        mats = assemble(system, s)
        M, K, C = (np.asarray(x) for x in (mats.M, mats.K, mats.C + mats.G))
        lam, central = floquet_exponents(M, C, K, H, kappa, variation.teeth * r1 * s, order)
        w_m = variation.teeth * r1 * s
        scale = float(np.max(np.abs(lam[np.isfinite(lam)])))
        # the free twist of the gears: a defective lambda = 0 (and its copies i p w_m), whose
        # computed values scatter by ~sqrt(eps) scale; not a motion the excitation can grow
        lattice = np.abs(lam.imag - w_m * np.round(lam.imag / w_m)) + np.abs(lam.real)
        lam = lam[central & (lattice > 1e-6 * scale)]
        top = float(np.max(lam.real)) if lam.size else -np.inf
        out.append(top)
        flag.append(top > 1e-9 * scale)
    return np.asarray(out), np.asarray(flag)
