r"""Unbalance tolerance: the largest residual unbalance per correction plane such that, for ANY
unbalance angles, every probe stays within its vibration limit over the whole speed range.

**Worst case over the angles, in closed form.** Plane j (on shaft s_j, spin sign sigma_j) carries
an unbalance of magnitude U_j >= 0 at an unknown angle alpha_j. The response is linear in the
unbalances and a plane only excites the harmonic of its own shaft, w_j = |r_{s_j}| Omega
(:mod:`jaxrotor.analysis.harmonic`). With ``Z_j`` (complex 2-vector, m per kg m) the response of a
probe
node to plane j at unit magnitude and angle 0, an angle alpha_j multiplies it by
``e^{i sigma_j alpha_j}``, so the node moves as::

    q(t) = sum_j U_j Re(e^{i (sigma_j alpha_j + w_j t)} Z_j).

For a unit vector ``u = (cos phi, sin phi)`` each term of ``u.q(t)`` is at most its modulus::

    u.q(t) = sum_j U_j Re(e^{i(...)} u^T Z_j) <= sum_j U_j |u^T Z_j| = sum_j U_j h_j(phi),

with ``h_j(phi) = |u^T Z_j| = |M_j^T u|`` the support function of plane j's unit orbit ellipse
(``M_j = [Re Z_j, -Im Z_j]``, notes 3.1). Equality holds at t = 0 for the angles
``alpha_j = -sigma_j arg(u^T Z_j)``: every plane has its own angle, so all the phases can be
aligned at once — planes on the same shaft (same harmonic) add in phase, planes on different
shafts are aligned at t = 0 whatever the speed ratio (rational or not; no torus argument is
needed). Since ``|q| = max_u u.q``, swapping the suprema gives the worst-case maximum radius::

    R*(U) = sup_{alpha, t} |q(t)| = max_{phi in [0, pi)} sum_j U_j h_j(phi)

(pi-periodic because ``h_j(phi + pi) = h_j(phi)``). It is
:func:`jaxrotor.analysis.orbits.max_radius_multi`
of the stacked matrices ``U_j M_j`` (exact, 1-D). A radial probe at a fixed angle phi_p reads at
most ``sum_j U_j h_j(phi_p)`` and at least its negative, so its worst-case peak-to-peak is
``2 sum_j U_j h_j(phi_p)``: exact when the planes share one frequency, and the supremum over
time when the shaft frequencies are incommensurate (otherwise an upper bound, notes 3.2).
With no probe angle the limit is applied to ``2 R*`` (every probe orientation; the convention of
``Response.peak_to_peak``). The tests check that random angles never exceed the bound (Monte
Carlo) and that the angles of :func:`worst_case_angles` attain it in a full response solve.

**The optimisation.** For every phi the worst case is linear in U, so the admissible set
``{U >= 0 : 2 sum_j U_j h_pj(Omega, phi) <= L_p for all speeds, probes, phi}`` is convex and
down-closed (an intersection of half-spaces with non-negative coefficients). Two answers:

* ``method="proportional"`` (default): ``U = s w`` for given weights w (default: each plane's own
  single-plane allowance, so every plane gets the same fraction of it). The largest s is the closed
  form ``s* = min_{Omega, p} L_p / worst_pp(w)`` (:func:`scale_factor`, exact, differentiable).
  This is also the max-min fair answer ``max min_j U_j / w_j`` (the set is down-closed).
* ``method="lp"``: maximise ``c.U`` (default ``c_j = 1/w_j``) subject to ``minimum <= U`` and
  the constraints, by a small exact simplex (Bland's rule; no scipy at run time). Probe angles,
  if given, give the rows exactly. For any direction the semi-infinite family is handled by a
  grid of ``n_phi`` directions plus cutting planes: the support function of the centrally
  symmetric attainable set obeys ``F(phi) >= F(phi*) cos(phi - phi*)`` (``F(phi) >= u(phi).x*``
  with ``x*`` the farthest point), so the grid solution exceeds the exact limit by at most the
  factor ``1/cos(pi/(2 n_phi))`` (3.0e-4 for n_phi = 64); rows at the exact worst directions of
  the violated (speed, probe) pairs are then added until the exact worst case is within 1e-10
  of the limits, and the result is scaled by the exact :func:`scale_factor` (feasible exactly).

The speed range is sampled: resolve the resonance peaks with the grid (the worst case between
grid speeds is not checked).

References: physics notes sections 3.1 and 4; API 617 / 684 (A1 limit, 4W/N) and ISO 21940-11
through :mod:`jaxrotor.design.standards`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ... import solve, units
from ..._pytree import pytree_dataclass
from ..._validate import is_traced
from ...analysis import orbits
from ...analysis.harmonic import Unbalance, unbalance_response
from ...model.case import Model, Probe
from ...model.system import System
from .. import standards


class Plane(NamedTuple):
    """A correction plane: where a residual unbalance (free angle) sits."""

    name: str
    shaft: str
    node: int


@pytree_dataclass(meta=("planes", "probes", "harmonics", "spins"))
class Influence:
    """Unit-unbalance orbit coefficients of every (plane, probe) pair over a speed grid.

    Attributes:
      planes, probes: the correction planes and probes (static).
      harmonics: harmonic (= shaft index) each plane excites; spins: its shaft's spin sign.
      speeds: (n_s,) driving speeds (rad/s).
      coefficients: (n_s, n_probes, n_planes, 2, 2) orbit matrices ``M = [Re Z, -Im Z]`` (rows u,
        v) of the probe node per unit unbalance (1 kg m) at angle 0, in m / (kg m).
      status: (n_s,) int32 status of the solves per speed (``jaxrotor.solve.status``).
    """

    planes: tuple[Plane, ...]
    probes: tuple[Probe, ...]
    harmonics: tuple[int, ...]
    spins: tuple[int, ...]
    speeds: Any
    coefficients: Any
    status: Any = None

    def complex_amplitudes(self):
        """(n_s, n_probes, n_planes, 2) complex ``Z = a - i b`` per unit unbalance."""
        c = self.coefficients
        return c[..., 0] - 1j * c[..., 1]

    def within(self, lo: float, hi: float) -> Influence:
        """The same influence restricted to the grid speeds in [lo, hi] (rad/s)."""
        sp = np.asarray(self.speeds)
        keep = np.flatnonzero((sp >= lo) & (sp <= hi))
        if keep.size == 0:
            raise ValueError(
                f"Influence.within: no grid speed in [{lo}, {hi}] rad/s (grid "
                f"{sp.min():.6g}..{sp.max():.6g})."
            )
        return dataclasses.replace(
            self, speeds=self.speeds[keep], coefficients=self.coefficients[keep]
        )


def _check_planes(system: System, planes) -> tuple[Plane, ...]:
    planes = tuple(Plane(*p) for p in planes)
    if not planes:
        raise ValueError("planes: give at least one Plane(name, shaft, node).")
    seen = {}
    for p in planes:
        system.dof(p.shaft, p.node, "u")  # ValueError naming the shaft / node
        key = (p.shaft, p.node)
        if key in seen:
            raise ValueError(
                f"planes: {p.name!r} and {seen[key]!r} are both at shaft "
                f"{p.shaft!r} node {p.node}; merge them into one plane."
            )
        seen[key] = p.name
    return planes


def _check_probes(system: System, probes) -> tuple[Probe, ...]:
    probes = tuple(Probe(*p) for p in probes)
    if not probes:
        raise ValueError("probes: give at least one Probe(name, shaft, node).")
    for p in probes:
        system.dof(p.shaft, p.node, "u")
    return probes


def influence_coefficients(
    system: System,
    planes: Sequence[Plane],
    probes: Sequence[Probe],
    speeds,
    *,
    coupled: bool = True,
    batch_size: int | None = None,
    throw: bool = True,
    check: bool | None = None,
) -> Influence:
    """Orbit coefficients of every probe per unit unbalance in every plane, over ``speeds``.

    Uses :func:`jaxrotor.unbalance_response` (so the same physics, singularity checks and
    gradients). Planes on different shafts excite different harmonics and share one solve; planes
    on the same shaft need one solve each, so the sweep runs ``max planes per shaft`` times, every
    time with all planes present (zero magnitude for the others), which compiles once.

    The grid is checked, padded and batched by ``unbalance_response`` (``jaxrotor.solve.grid``).
    ``throw``: as ``unbalance_response`` (``check``: its former name); the status of the solves
    per speed (the or over the plane groups) is ``Influence.status``.
    """
    planes = _check_planes(system, planes)
    probes = _check_probes(system, probes)
    harmonics = tuple(system.shaft_index(p.shaft) for p in planes)
    spins = tuple(int(system.topology.spin[k]) for k in harmonics)
    rank = [harmonics[:j].count(harmonics[j]) for j in range(len(planes))]
    grid = solve.check_grid(system, speeds, "influence_coefficients")
    throw = throw if check is None else check
    columns: list[Any] = [None] * len(planes)
    code = jnp.zeros(grid.shape, dtype=jnp.int32)
    for g in range(max(rank) + 1):
        ub = [
            Unbalance(p.shaft, p.node, 1.0 if rank[j] == g else 0.0, 0.0)
            for j, p in enumerate(planes)
        ]
        resp = unbalance_response(
            system, ub, grid, coupled=coupled, batch_size=batch_size, throw=throw
        )
        code = code | resp.status
        per_probe = [resp.coefficients(p.shaft, p.node) for p in probes]  # (n, n_h, 2, 2)
        for j in range(len(planes)):
            if rank[j] == g:
                columns[j] = jnp.stack([c[:, harmonics[j]] for c in per_probe], axis=1)
    return Influence(
        planes=planes,
        probes=probes,
        harmonics=harmonics,
        spins=spins,
        speeds=jnp.asarray(grid),
        coefficients=jnp.stack(columns, axis=2),
        status=code,
    )


# ----------------------------------------------------------------------------- worst case
def superpose(influence: Influence, magnitudes, angles):
    """Orbit matrices per harmonic of every probe for unbalances ``U_j`` at angles ``alpha_j``.

    By linearity ``Z_k = sum_{j on shaft k} U_j e^{i sigma_j alpha_j} Z_j``; returns
    ``[Re Z_k, -Im Z_k]`` of shape (n_s, n_probes, n_harmonics, 2, 2) (harmonic k = shaft k), e.g.
    for :func:`jaxrotor.analysis.orbits.max_radius_multi` (the orbit's maximum radius at these
    angles).
    """
    u = _as_magnitudes(influence, magnitudes)
    a = jnp.asarray(angles, dtype=jnp.float64)
    if a.shape != u.shape:
        raise ValueError(
            f"angles: expected shape {u.shape}, one angle (rad) per plane, got " f"{a.shape}."
        )
    harm = np.asarray(influence.harmonics)
    onehot = jnp.asarray(harm[:, None] == np.arange(harm.max() + 1)[None, :], jnp.float64)
    rot = u * jnp.exp(1j * jnp.asarray(influence.spins, jnp.float64) * a)
    zk = jnp.einsum("spjd,j,jk->spkd", influence.complex_amplitudes(), rot, onehot)
    return jnp.stack([zk.real, -zk.imag], axis=-1)


def _safe_norm(v):
    sq = jnp.sum(v * v, axis=-1)
    pos = sq > 0
    return jnp.where(pos, jnp.sqrt(jnp.where(pos, sq, 1.0)), 0.0)


def _support(coefficients, phi):
    """h_j(phi) = |M_j^T u(phi)|: coefficients (..., P, 2, 2), phi (...,) -> (..., P)."""
    c, s = jnp.cos(phi)[..., None, None], jnp.sin(phi)[..., None, None]
    return _safe_norm(coefficients[..., 0, :] * c + coefficients[..., 1, :] * s)


@jax.jit
def _worst_pp_any(coefficients, magnitudes):
    return 2.0 * orbits.max_radius_multi(magnitudes[:, None, None] * coefficients)


@jax.jit
def _worst_pp_probe(coefficients, magnitudes, probe_angles):
    h = _support(coefficients, jnp.broadcast_to(probe_angles, coefficients.shape[:2]))
    return 2.0 * jnp.sum(magnitudes * h, axis=-1)


def _as_magnitudes(influence: Influence, magnitudes, name: str = "magnitudes"):
    u = jnp.asarray(magnitudes, dtype=jnp.float64)
    n = len(influence.planes)
    if u.shape != (n,):
        raise ValueError(
            f"{name}: expected shape ({n},), one value (kg m) per plane "
            f"{[p.name for p in influence.planes]}, got {u.shape}."
        )
    if not is_traced(u) and (not np.all(np.isfinite(np.asarray(u))) or np.any(np.asarray(u) < 0)):
        raise ValueError(
            f"{name}: unbalance magnitudes must be finite and >= 0 kg m, got "
            f"{np.asarray(u).tolist()}."
        )
    return u


def _as_angles(influence: Influence, probe_angles):
    if probe_angles is None:
        return None
    a = jnp.asarray(probe_angles, dtype=jnp.float64)
    if a.shape != (len(influence.probes),):
        raise ValueError(
            f"probe_angles: expected shape ({len(influence.probes)},), one angle "
            f"(rad from +X towards +Y) per probe, or None for any direction; got "
            f"{a.shape}."
        )
    return a


def worst_case_peak_to_peak(influence: Influence, magnitudes, *, probe_angles=None):
    """Worst case over all unbalance angles of each probe's peak-to-peak (m), (n_s, n_probes).

    ``2 max_phi sum_j U_j h_j(phi)`` (``probe_angles=None``: any probe orientation, ``2 R*``) or
    ``2 sum_j U_j h_j(phi_p)`` for radial probes at ``probe_angles`` (module docstring). Linear in
    the magnitudes (kg m, >= 0) for a fixed direction; differentiable (Danskin's theorem).
    """
    u = _as_magnitudes(influence, magnitudes)
    a = _as_angles(influence, probe_angles)
    if a is None:
        return _worst_pp_any(influence.coefficients, u)
    return _worst_pp_probe(influence.coefficients, u, a)


def scale_factor(influence: Influence, magnitudes, limits, *, probe_angles=None):
    """Largest ``s`` such that ``s x magnitudes`` keeps every probe within ``limits`` (m p-p)
    for all angles and speeds: ``min_{Omega, p} L_p / worst_pp(magnitudes)`` (closed form)."""
    lim = _as_limits(influence, limits)
    pp = worst_case_peak_to_peak(influence, magnitudes, probe_angles=probe_angles)
    return jnp.min(jnp.where(pp > 0, lim / jnp.where(pp > 0, pp, 1.0), jnp.inf))


def _as_limits(influence: Influence, limits):
    lim = jnp.asarray(limits, dtype=jnp.float64)
    n = len(influence.probes)
    lim = jnp.broadcast_to(lim, (n,)) if lim.ndim == 0 else lim
    if lim.shape != (n,):
        raise ValueError(
            f"limits: expected one peak-to-peak limit (m) per probe, shape ({n},), "
            f"got {lim.shape}."
        )
    if not is_traced(lim) and not np.all(np.asarray(lim) > 0):
        raise ValueError(
            f"limits: vibration limits must be > 0 m p-p, got "
            f"{np.asarray(lim).tolist()} (um values? use jaxrotor.units.um_to_m)."
        )
    return lim


class WorstCase(NamedTuple):
    """Unbalance angles that realise the worst case at one speed and probe (at t = 0)."""

    angles: np.ndarray  #: (n_planes,) unbalance angles alpha_j (rad)
    direction: float  #: phi* (rad): q(0) = (peak_to_peak / 2) (cos phi*, sin phi*)
    peak_to_peak: float  #: the worst-case p-p (m), = 2 |q(0)|


def worst_case_angles(
    influence: Influence,
    magnitudes,
    speed_index: int,
    probe_index: int,
    *,
    probe_angle: float | None = None,
) -> WorstCase:
    """The angles ``alpha_j = -sigma_j arg(u*^T Z_j)`` that attain the worst case (module doc).

    ``probe_angle=None``: the worst direction phi* (grid of 4096 + golden-section refinement, to
    ~1e-15 relative in the value); otherwise the given probe direction.
    """
    u_mag = np.asarray(_as_magnitudes(influence, magnitudes))
    z = np.asarray(influence.complex_amplitudes()[speed_index, probe_index])  # (P, 2)

    def f(phi):
        phi = np.asarray(phi, dtype=np.float64)
        proj = np.cos(phi)[..., None] * z[:, 0] + np.sin(phi)[..., None] * z[:, 1]
        return np.sum(u_mag * np.abs(proj), axis=-1)

    if probe_angle is None:
        n = 4096
        grid = np.arange(n) * np.pi / n
        k = int(np.argmax(f(grid)))
        lo, hi = grid[k] - np.pi / n, grid[k] + np.pi / n
        r = (math.sqrt(5.0) - 1.0) / 2.0
        for _ in range(80):  # golden section on the bracketing cells
            a, b = hi - r * (hi - lo), lo + r * (hi - lo)
            if f(a) >= f(b):
                hi = b
            else:
                lo = a
        phi = 0.5 * (lo + hi)
    else:
        phi = float(probe_angle)
    proj = np.cos(phi) * z[:, 0] + np.sin(phi) * z[:, 1]
    angles = -np.asarray(influence.spins, dtype=np.float64) * np.angle(proj)
    return WorstCase(angles, float(phi), float(2.0 * f(phi)))


# ----------------------------------------------------------------------------- optimisation
def single_plane_limits(influence: Influence, limits, *, probe_angles=None) -> np.ndarray:
    """Permissible unbalance of each plane on its own (the others zero), kg m, (n_planes,).

    ``min_{Omega, p} L_p / (2 s1(M_pj))`` (any direction) or ``L_p / (2 h_pj(phi_p))``; ``inf`` for
    a plane that moves none of the probes.
    """
    lim = np.asarray(_as_limits(influence, limits))
    c = influence.coefficients
    a = _as_angles(influence, probe_angles)
    if a is None:
        unit = np.asarray(orbits.max_radius_multi(c[..., None, :, :]))  # s1: (n_s, n_p, P)
    else:
        unit = np.asarray(_support(c, jnp.broadcast_to(a, c.shape[:2])))
    worst = 2.0 * unit.max(axis=0)  # (n_p, P)
    with np.errstate(divide="ignore"):
        return np.min(np.where(worst > 0, lim[:, None] / worst, np.inf), axis=0)


def _lp_max(c, A, b, *, max_iter: int = 5000):
    """max c.y s.t. A y <= b, y >= 0 (b >= 0, so y = 0 is a vertex): simplex on the active set.

    At a vertex the active rows B (n of them) satisfy G_B y = h_B; multipliers lambda solve
    G_B^T lambda = c. All lambda >= 0: optimal. Else drop the active row i with lambda_i < 0 and
    move along G_B d = -e_i (c.d = -lambda_i > 0) to the first blocking row (ratio test). Bland's
    rule (smallest row index for both choices) prevents cycling.
    """
    m, n = A.shape
    G = np.vstack([A, -np.eye(n)])
    h = np.concatenate([b, np.zeros(n)])
    basis = list(range(m, m + n))
    y = np.zeros(n)
    tol = 1e-12 * max(1.0, float(np.abs(c).max()))
    for _ in range(max_iter):
        gb = G[basis]
        lam = np.linalg.solve(gb.T, c)
        cand = [k for k in range(n) if lam[k] < -tol]
        if not cand:
            return y
        i = min(cand, key=lambda k: basis[k])
        e = np.zeros(n)
        e[i] = -1.0
        d = np.linalg.solve(gb, e)
        g = G @ d
        mask = g > 1e-12 * max(1.0, float(np.abs(d).max()))
        mask[basis] = False
        if not mask.any():
            raise ValueError(
                "permissible_unbalance: the problem is unbounded: some plane moves "
                "none of the probes (give it an upper bound, or add a probe on its "
                "shaft)."
            )
        slack = np.maximum(h - G @ y, 0.0)
        ratio = np.where(mask, slack / np.where(mask, g, 1.0), np.inf)
        t = ratio.min()
        r = int(np.flatnonzero(mask & (ratio <= t * (1 + 1e-12) + 1e-300))[0])
        y = np.maximum(y + t * d, 0.0)
        basis[i] = r
    raise RuntimeError("permissible_unbalance: the LP did not converge (cycling?); report this.")


@dataclasses.dataclass(frozen=True)
class Tolerance:
    """Result of :func:`permissible_unbalance` (SI: kg m, m p-p, rad/s).

    Attributes:
      influence: the unit-unbalance coefficients used.
      limits: (n_probes,) p-p limits (m); probe_angles: (n_probes,) or None (any direction).
      method: "proportional" or "lp"; weights: (n_planes,) the proportional weights / LP scaling.
      magnitudes: (n_planes,) permissible residual unbalance per plane (kg m).
      scale: proportional: ``magnitudes = scale x weights``; LP: the final exact scale-up factor.
      single_plane: (n_planes,) each plane's allowance on its own.
      peak_to_peak: (n_speeds, n_probes) worst-case p-p over all angles at ``magnitudes``.
    """

    influence: Influence
    limits: np.ndarray
    probe_angles: np.ndarray | None
    method: str
    weights: np.ndarray
    magnitudes: np.ndarray
    scale: float
    single_plane: np.ndarray
    peak_to_peak: np.ndarray

    @property
    def utilisation(self) -> np.ndarray:
        """(n_speeds, n_probes) worst-case p-p / limit (its maximum is 1 at the binding point)."""
        return self.peak_to_peak / self.limits[None, :]

    @property
    def binding(self) -> tuple[float, str]:
        """(driving speed in rad/s, probe name) where the worst case reaches its limit."""
        i, p = np.unravel_index(int(np.argmax(self.utilisation)), self.utilisation.shape)
        return float(np.asarray(self.influence.speeds)[i]), self.influence.probes[p].name

    def __str__(self) -> str:
        speed, probe = self.binding
        lines = [
            f"Permissible residual unbalance ({self.method}); binding: probe {probe!r} at "
            f"{float(units.rad_s_to_rpm(speed)):.0f} rpm (driver)",
            f"  {'plane':<24}{'shaft':<12}{'U (g mm)':>12}{'alone (g mm)':>14}",
        ]
        for p, u, s in zip(self.influence.planes, self.magnitudes, self.single_plane, strict=True):
            lines.append(
                f"  {p.name:<24}{p.shaft:<12}{float(units.kgm_to_gmm(u)):>12.4g}"
                f"{float(units.kgm_to_gmm(s)):>14.4g}"
            )
        return "\n".join(lines)


def permissible_unbalance(
    influence: Influence,
    limits,
    *,
    weights=None,
    method: str = "proportional",
    objective=None,
    minimum=None,
    probe_angles=None,
    n_phi: int = 64,
) -> Tolerance:
    """Largest residual unbalance per plane keeping every probe's worst case within its limit.

    Args:
      influence: from :func:`influence_coefficients` (planes, probes, speed grid).
      limits: (n_probes,) peak-to-peak limits (m), e.g. :func:`api_probe_limits`.
      weights: (n_planes,) > 0 shape of the allocation (kg m); default the single-plane
        allowances (:func:`single_plane_limits`).
      method: "proportional" (``U = s w``, closed form) or "lp" (maximise ``objective . U``).
      objective: (n_planes,) >= 0 LP objective; default ``1 / weights``.
      minimum: (n_planes,) lower bounds for the LP (kg m); default 0 (an LP vertex may leave a
        plane at 0 when planes compete for the same probe).
      probe_angles: (n_probes,) radial probe directions (rad), or None for any direction.
      n_phi: LP direction grid on [0, pi) (see the module docstring for the rigorous bound).
    """
    lim = np.asarray(_as_limits(influence, limits))
    ang = _as_angles(influence, probe_angles)
    alone = single_plane_limits(influence, lim, probe_angles=ang)
    names = [p.name for p in influence.planes]
    if weights is None:
        if not np.all(np.isfinite(alone)):
            bad = [n for n, a in zip(names, alone, strict=True) if not np.isfinite(a)]
            raise ValueError(
                f"permissible_unbalance: planes {bad} move none of the probes, so "
                f"no limit bounds them; add a probe on their shaft or drop them."
            )
        w = alone
    else:
        w = np.asarray(_as_magnitudes(influence, weights, "weights"))
        if not np.all(w > 0):
            raise ValueError("weights: give > 0 weights (kg m) for every plane.")
    if method == "proportional":
        s = float(scale_factor(influence, w, lim, probe_angles=ang))
        u = s * w
    elif method == "lp":
        u, s = _solve_lp(influence, lim, ang, w, objective, minimum, n_phi)
    else:
        raise ValueError(f"method must be 'proportional' or 'lp', got {method!r}.")
    pp = np.asarray(worst_case_peak_to_peak(influence, u, probe_angles=ang))
    return Tolerance(
        influence,
        lim,
        None if ang is None else np.asarray(ang),
        method,
        w,
        np.asarray(u),
        s,
        alone,
        pp,
    )


def _worst_directions(coefficients, magnitudes, n_grid: int = 256, n_iter: int = 60):
    """phi* maximising sum_j U_j |u^T Z_j| for every leading index: (..., P, 2, 2) -> (...).

    Grid on [0, pi) plus golden section on the two cells around the best grid point (numpy).
    """
    z = coefficients[..., 0] - 1j * coefficients[..., 1]  # (..., P, 2)

    def f(phi):  # phi (..., G) -> (..., G)
        proj = (
            np.cos(phi)[..., None] * z[..., None, :, 0]
            + np.sin(phi)[..., None] * z[..., None, :, 1]
        )
        return np.sum(magnitudes * np.abs(proj), axis=-1)

    step = np.pi / n_grid
    grid = np.broadcast_to(np.arange(n_grid) * step, (*z.shape[:-2], n_grid))
    best = np.take_along_axis(grid, np.argmax(f(grid), axis=-1)[..., None], axis=-1)
    lo, hi = best - step, best + step
    r = (math.sqrt(5.0) - 1.0) / 2.0
    for _ in range(n_iter):
        a, b = hi - r * (hi - lo), lo + r * (hi - lo)
        left = f(a) >= f(b)
        hi, lo = np.where(left, b, hi), np.where(left, lo, a)
    return 0.5 * (lo + hi)[..., 0]


def _solve_lp(influence, lim, ang, w, objective, minimum, n_phi, tol=1e-10, max_rounds=40):
    """LP on a direction grid, then cutting planes at the exact worst directions (module doc)."""
    if not (isinstance(n_phi, int) and n_phi >= 4):
        raise ValueError(f"n_phi must be an int >= 4, got {n_phi!r}.")
    c = influence.coefficients
    if ang is None:
        phis = jnp.arange(n_phi) * (jnp.pi / n_phi)
        h = _support(c[:, :, None], jnp.broadcast_to(phis, (*c.shape[:2], n_phi)))
    else:
        h = _support(c, jnp.broadcast_to(ang, c.shape[:2]))[:, :, None]
    # Rows: 2 sum_j U_j h_j / L_p <= 1, in scaled variables x_j = U_j / w_j.
    scale_rows = 2.0 * w[None, :] / lim[:, None]  # (n_p, P)
    a = (np.asarray(h) * scale_rows[None, :, None, :]).reshape(-1, len(w))
    a = a[np.any(a > 0, axis=1)]
    obj = (
        1.0 / w
        if objective is None
        else np.asarray(_as_magnitudes(influence, objective, "objective"))
    )
    lo = (
        np.zeros(len(w))
        if minimum is None
        else np.asarray(_as_magnitudes(influence, minimum, "minimum")) / w
    )
    c_np = np.asarray(c)
    for _ in range(max_rounds):
        b = 1.0 - a @ lo
        if np.any(b < 0):
            raise ValueError(
                f"minimum: the lower bounds alone exceed the limits (worst case "
                f"{float((a @ lo).max()):.4g} x the limit); lower them."
            )
        u = (lo + _lp_max(obj * w, a, b)) * w
        if ang is not None:
            break
        util = np.asarray(worst_case_peak_to_peak(influence, u)) / lim[None, :]
        bad = np.argwhere(util > 1.0 + tol)
        if bad.size == 0:
            break
        cb = c_np[bad[:, 0], bad[:, 1]]  # (n_bad, P, 2, 2)
        phi = _worst_directions(cb, u)
        hb = np.asarray(_support(jnp.asarray(cb), jnp.asarray(phi)))  # (n_bad, P)
        a = np.vstack([a, hb * scale_rows[bad[:, 1]]])
    s = float(scale_factor(influence, u, lim, probe_angles=ang))
    return s * u, s


# ----------------------------------------------------------------------------- models, standards
def api_probe_limits(system: System, probes: Sequence[Probe], mcs, *, cap=None) -> np.ndarray:
    """API A1 limit (m p-p) at each probe, at the maximum continuous speed of the probe's shaft:
    ``A1 = 25.4 um sqrt(12000 / N_s)`` with ``N_s = |r_s| mcs`` (``mcs``: driving speed, rad/s)."""
    ratios = np.abs(np.asarray(system.speed_ratios()))
    speeds = [ratios[system.shaft_index(Probe(*p).shaft)] * float(mcs) for p in probes]
    return np.asarray(standards.api_vibration_limit(np.asarray(speeds), cap=cap))


def model_planes(model: Model) -> tuple[Plane, ...]:
    """One plane per unbalance location of a model, named ``"<shaft> node <n>"``."""
    out: dict[tuple[str, int], Plane] = {}
    for u in model.unbalances:
        out.setdefault((u.shaft, u.node), Plane(f"{u.shaft} node {u.node}", u.shaft, u.node))
    return tuple(out.values())


def model_tolerance(
    model: Model,
    *,
    planes: Sequence[Plane] | None = None,
    mcs=None,
    speeds=None,
    n_speeds: int = 200,
    limits=None,
    cap=None,
    **kwargs,
) -> Tolerance:
    """:func:`permissible_unbalance` for a :class:`~jaxrotor.model.case.Model`, with its defaults.

    Planes: the model's unbalance locations (:func:`model_planes`); probes: the model's probes;
    speeds: ``n_speeds`` evenly over ``model.speed_range``; ``mcs``: maximum continuous driving
    speed (rad/s), default ``model.rated_speed``; limits: API A1 at each probe's shaft MCS
    (:func:`api_probe_limits`, optional ``cap``). Other keywords go to
    :func:`permissible_unbalance`.
    """
    planes = model_planes(model) if planes is None else planes
    if speeds is None:
        if model.speed_range is None:
            raise ValueError(f"Model {model.name!r} has no speed_range; pass speeds (rad/s).")
        speeds = np.linspace(*model.speed_range, n_speeds)
    if limits is None:
        mcs = model.rated_speed if mcs is None else mcs
        if mcs is None:
            raise ValueError(f"Model {model.name!r} has no rated_speed; pass mcs (rad/s).")
        limits = api_probe_limits(model.system, model.probes, mcs, cap=cap)
    infl = influence_coefficients(model.system, planes, model.probes, speeds)
    return permissible_unbalance(infl, limits, **kwargs)


def shaft_mass(system: System, shaft: str) -> float:
    """Mass (kg) of a shaft's elements plus the disks on it."""
    return float(sum(m for _, m in _mass_points(system, shaft)))


def _mass_points(system: System, shaft: str) -> list[tuple[float, float]]:
    s = system.shafts[system.shaft_index(shaft)]
    x = s.node_positions()
    n = s.n_elements
    rho = np.broadcast_to(np.asarray(s.material.rho, dtype=np.float64), (n,))
    area = np.pi / 4.0 * (np.asarray(s.outer_diameters) ** 2 - np.asarray(s.inner_diameters) ** 2)
    pts = [(0.5 * (x[e] + x[e + 1]), rho[e] * area[e] * (x[e + 1] - x[e])) for e in range(n)]
    for kind, items in system.components():  # disks, and any kind with a static mass
        for it in items:
            (s_, node), *more = kind.node_refs(it)
            if s_ == shaft and not more and kind.static_mass(it):
                pts.append((x[node], kind.static_mass(it)))
    return pts


def journal_loads(system: System, shaft: str) -> dict[int, float]:
    """Static journal loads (kg) of a rigid shaft on its two bearings: ``{bearing node: load}``.

    Rigid-body statics of the element and disk masses (gravity only; meshes ignored). The
    supports are the nodes of every element kind that carries static load to ground
    (``ElementKind.static_load``: bearings, ...). ValueError unless the shaft has exactly two
    such nodes (statically determinate).
    """
    nodes = sorted(
        {
            n
            for kind, items in system.components()
            if kind.static_load
            for it in items
            for s_, n in kind.node_refs(it)
            if s_ == shaft
        }
    )
    if len(nodes) != 2:
        raise ValueError(
            f"journal_loads: shaft {shaft!r} has bearings at nodes {nodes}; static "
            f"loads need exactly two (give the plane loads explicitly)."
        )
    x = system.shafts[system.shaft_index(shaft)].node_positions()
    xa, xb = x[nodes[0]], x[nodes[1]]
    pts = _mass_points(system, shaft)
    total = sum(m for _, m in pts)
    rb = sum(m * (xi - xa) for xi, m in pts) / (xb - xa)
    return {nodes[0]: total - rb, nodes[1]: rb}


def plane_loads(system: System, planes: Sequence[Plane]) -> np.ndarray:
    """API ``W`` of each plane (kg): the shaft mass for a shaft's only plane; otherwise the static
    load of the nearest journal (:func:`journal_loads`), shared equally by the planes nearest to
    it (a journal with no plane nearest gives its load to the nearest plane). The loads of a
    shaft's planes sum to its mass; ValueError if a journal load is not positive (overhung
    rotor: give the loads explicitly)."""
    planes = tuple(Plane(*p) for p in planes)
    out = np.zeros(len(planes))
    for shaft in dict.fromkeys(p.shaft for p in planes):
        idx = [j for j, p in enumerate(planes) if p.shaft == shaft]
        if len(idx) == 1:
            out[idx[0]] = shaft_mass(system, shaft)
            continue
        loads = journal_loads(system, shaft)
        if min(loads.values()) <= 0:
            raise ValueError(
                f"plane_loads: shaft {shaft!r} has journal loads {loads} kg (one "
                f"is not positive: overhung); give plane loads explicitly."
            )
        x = system.shafts[system.shaft_index(shaft)].node_positions()
        nearest = {j: min(loads, key=lambda k, j=j: abs(x[planes[j].node] - x[k])) for j in idx}
        for node, w in loads.items():
            mine = [j for j in idx if nearest[j] == node]
            mine = mine or [min(idx, key=lambda j, node=node: abs(x[planes[j].node] - x[node]))]
            for j in mine:
                out[j] += w / len(mine)
    return out


class ComparisonRow(NamedTuple):
    """One plane of :class:`StandardsComparison` (SI)."""

    plane: str
    shaft: str
    load: float  #: API W (kg)
    shaft_speed: float  #: maximum continuous speed of the shaft (rad/s)
    tolerance: float  #: optimised permissible residual unbalance (kg m)
    api: float  #: API 617 / 684 ``multiplier x 6350 W/N`` (kg m)
    iso: float  #: ISO 21940-11 U_per of the shaft, allocated by load share (kg m)


@dataclasses.dataclass(frozen=True)
class StandardsComparison:
    """Optimised tolerances vs API 4W/N and an ISO 21940-11 grade; the worst-case utilisation
    (max over speeds and probes of worst-case p-p / limit) of each allocation."""

    rows: tuple[ComparisonRow, ...]
    grade: str
    api_multiplier: float
    utilisation: dict[str, float]
    binding: dict[str, tuple[float, str]]

    def __str__(self) -> str:
        api = "4W/N" if self.api_multiplier == 1.0 else f"{self.api_multiplier:g} x 4W/N"
        head = (
            f"  {'plane':<20}{'W (kg)':>9}{'N (rpm)':>9}{'optimum':>11}{'API ' + api:>12}"
            f"{'ISO ' + self.grade:>11}{'opt/API':>9}{'opt/ISO':>9}"
        )
        lines = ["Residual unbalance per plane (g mm)", head]
        for r in self.rows:
            t, a, i = (float(units.kgm_to_gmm(v)) for v in (r.tolerance, r.api, r.iso))
            lines.append(
                f"  {r.plane:<20}{r.load:>9.2f}"
                f"{float(units.rad_s_to_rpm(r.shaft_speed)):>9.0f}{t:>11.4g}{a:>12.4g}"
                f"{i:>11.4g}{t / a:>9.3f}{t / i:>9.3f}"
            )
        lines.append("Worst case over all angles, max over speeds and probes of p-p / limit:")
        for k, v in self.utilisation.items():
            sp, pr = self.binding[k]
            lines.append(
                f"  {k:<10}{v:>8.3f}   (probe {pr!r} at "
                f"{float(units.rad_s_to_rpm(sp)):.0f} rpm driver)"
            )
        return "\n".join(lines)


def compare_with_standards(
    tolerance: Tolerance,
    system: System,
    mcs,
    *,
    grade="G2.5",
    api_multiplier: float = 1.0,
    loads=None,
) -> StandardsComparison:
    """Compare a :class:`Tolerance` with API 4W/N and ISO 21940-11 for the same rotors.

    ``mcs``: maximum continuous driving speed (rad/s); each shaft's N is ``|r_s| mcs``. ``loads``:
    API W per plane (kg), default :func:`plane_loads`; the ISO total of each shaft (its mass,
    :func:`shaft_mass`) is split over its planes in the same proportions (the ISO bearing-plane
    allocation ``U L_B / L`` is the static load share). Utilisation > 1 means that some angles
    of that allocation exceed a limit.
    """
    infl = tolerance.influence
    planes = infl.planes
    w = plane_loads(system, planes) if loads is None else np.asarray(loads, dtype=np.float64)
    ratios = np.abs(np.asarray(system.speed_ratios()))
    n = np.array([ratios[k] * float(mcs) for k in infl.harmonics])
    api = np.asarray(standards.api_unbalance(w, n, multiplier=api_multiplier))
    iso = np.zeros(len(planes))
    for shaft in dict.fromkeys(p.shaft for p in planes):
        idx = [j for j, p in enumerate(planes) if p.shaft == shaft]
        total = standards.iso_permissible_unbalance(grade, shaft_mass(system, shaft), n[idx[0]])
        iso[idx] = np.asarray(standards.allocate(total, w[idx]))
    util, binding = {}, {}
    sets = {"optimum": tolerance.magnitudes, "API": api, "ISO": iso}
    for key, mags in sets.items():
        pp = np.asarray(worst_case_peak_to_peak(infl, mags, probe_angles=tolerance.probe_angles))
        ratio = pp / tolerance.limits[None, :]
        i, p = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
        util[key] = float(ratio[i, p])
        binding[key] = (float(np.asarray(infl.speeds)[i]), infl.probes[p].name)
    rows = tuple(
        ComparisonRow(
            p.name,
            p.shaft,
            float(w[j]),
            float(n[j]),
            float(tolerance.magnitudes[j]),
            float(api[j]),
            float(iso[j]),
        )
        for j, p in enumerate(planes)
    )
    grade_name = grade if isinstance(grade, str) else f"G{grade * 1e3:g}"
    return StandardsComparison(rows, grade_name, float(api_multiplier), util, binding)
