"""Permissible unbalance: the single-plane allowances, the proportional allocation (closed-form
scale factor) and the LP allocation (direction grid plus cutting planes, package docstring),
and their result :class:`Tolerance`."""

from __future__ import annotations

import dataclasses

import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from ... import units
from ...analysis import orbits
from .checks import as_angles, as_limits, as_magnitudes
from .influence import Influence
from .simplex import lp_max
from .worst_case import scale_factor, support, worst_case_peak_to_peak, worst_directions


def single_plane_limits(
    influence: Influence, limits: ArrayLike, *, probe_angles: ArrayLike | None = None
) -> np.ndarray:
    """Permissible unbalance of each plane on its own (the others zero), kg m, (n_planes,).

    ``min_{Omega, p} L_p / (2 s1(M_pj))`` (any direction) or ``L_p / (2 h_pj(phi_p))``; ``inf`` for
    a plane that moves none of the probes.
    """
    lim = np.asarray(as_limits(influence, limits))
    c = influence.coefficients
    a = as_angles(influence, probe_angles)
    if a is None:
        unit = np.asarray(orbits.max_radius_multi(c[..., None, :, :]))  # s1: (n_s, n_p, P)
    else:
        unit = np.asarray(support(c, jnp.broadcast_to(a, c.shape[:2])))
    worst = 2.0 * unit.max(axis=0)  # (n_p, P)
    with np.errstate(divide="ignore"):
        return np.min(np.where(worst > 0, lim[:, None] / worst, np.inf), axis=0)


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
    limits: ArrayLike,
    *,
    weights: ArrayLike | None = None,
    method: str = "proportional",
    objective: ArrayLike | None = None,
    minimum: ArrayLike | None = None,
    probe_angles: ArrayLike | None = None,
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
      n_phi: LP direction grid on [0, pi) (the package docstring gives the rigorous bound).
    """
    lim = np.asarray(as_limits(influence, limits))
    ang = as_angles(influence, probe_angles)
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
        w = np.asarray(as_magnitudes(influence, weights, "weights"))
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


def _solve_lp(influence, lim, ang, w, objective, minimum, n_phi, tol=1e-10, max_rounds=40):
    """LP on a direction grid, then cutting planes at the exact worst directions (package doc)."""
    if not (isinstance(n_phi, int) and n_phi >= 4):
        raise ValueError(f"n_phi must be an int >= 4, got {n_phi!r}.")
    c = influence.coefficients
    if ang is None:
        phis = jnp.arange(n_phi) * (jnp.pi / n_phi)
        h = support(c[:, :, None], jnp.broadcast_to(phis, (*c.shape[:2], n_phi)))
    else:
        h = support(c, jnp.broadcast_to(ang, c.shape[:2]))[:, :, None]
    # Rows: 2 sum_j U_j h_j / L_p <= 1, in scaled variables x_j = U_j / w_j.
    scale_rows = 2.0 * w[None, :] / lim[:, None]  # (n_p, P)
    a = (np.asarray(h) * scale_rows[None, :, None, :]).reshape(-1, len(w))
    a = a[np.any(a > 0, axis=1)]
    obj = (
        1.0 / w
        if objective is None
        else np.asarray(as_magnitudes(influence, objective, "objective"))
    )
    lo = (
        np.zeros(len(w))
        if minimum is None
        else np.asarray(as_magnitudes(influence, minimum, "minimum")) / w
    )
    c_np = np.asarray(c)
    for _ in range(max_rounds):
        b = 1.0 - a @ lo
        if np.any(b < 0):
            raise ValueError(
                f"minimum: the lower bounds alone exceed the limits (worst case "
                f"{float((a @ lo).max()):.4g} x the limit); lower them."
            )
        u = (lo + lp_max(obj * w, a, b)) * w
        if ang is not None:
            break
        util = np.asarray(worst_case_peak_to_peak(influence, u)) / lim[None, :]
        bad = np.argwhere(util > 1.0 + tol)
        if bad.size == 0:
            break
        cb = c_np[bad[:, 0], bad[:, 1]]  # (n_bad, P, 2, 2)
        phi = worst_directions(cb, u)
        hb = np.asarray(support(jnp.asarray(cb), jnp.asarray(phi)))  # (n_bad, P)
        a = np.vstack([a, hb * scale_rows[bad[:, 1]]])
    s = float(scale_factor(influence, u, lim, probe_angles=ang))
    return s * u, s
