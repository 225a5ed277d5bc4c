r"""API 617 / API 684 formulas of the unbalance response analysis: the residual and test
unbalance, the vibration limit, the half-power amplification factor and the separation margin
(sources: the package docstring, ``jaxrotor.design.standards``)."""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from ... import units
from ._checks import check_positive

#: API residual-unbalance constant (g mm rpm / kg): ``Ub [g mm] = 6350 W [kg] / N [rpm]``
#: (US customary: ``4 W [lb] / N [rpm]`` oz in) **[std]**.
API_UNBALANCE_GMM_RPM_PER_KG = 6350.0
#: The same constant in SI: ``Ub [kg m] = API_UNBALANCE_VELOCITY W [kg] / Omega [rad/s]``; it is a
#: velocity ``e Omega`` = 6.650e-4 m/s (= 0.665 mm/s, ISO grade G0.67 when W is the rotor mass).
API_UNBALANCE_VELOCITY = API_UNBALANCE_GMM_RPM_PER_KG * units.G_MM * units.RPM
#: Multiplier of the unbalance applied in the API 617 (7th ed.) unbalance response analysis:
#: ``2 x Ub`` **[std, uncertain]**; editions and related standards differ (4x multiples appear).
API_TEST_MULTIPLIER = 2.0
#: Speed (rad/s) at which ROSS floors ``6350 W/N`` (``max(6350 W/N, 0.254 W)`` g mm, i.e. N
#: capped at 25 000 rpm) **[std, uncertain]**; pass it as ``speed_cap`` to reproduce that reading.
API_UNBALANCE_SPEED_CAP = 25000.0 * units.RPM
#: Reference speed (rad/s) of the API vibration limit ``A1 = 25.4 um sqrt(12000 / N)``.
API_A1_REFERENCE_SPEED = 12000.0 * units.RPM
#: The 25.4 um (1 mil) p-p cap on A1 in the mechanical-run-test clause **[std]**, in m.
API_A1_CAP = 25.4 * units.UM


def api_unbalance(
    mass: ArrayLike,
    speed: ArrayLike,
    *,
    multiplier: float = 1.0,
    speed_cap: ArrayLike | None = None,
) -> jax.Array:
    r"""API residual / test unbalance ``U = multiplier x 6350 W/N`` g mm, in SI (kg m).

    ``U = multiplier x API_UNBALANCE_VELOCITY x W / Omega`` with ``W`` (kg) the journal static
    load (or, for an overhung mode, the overhung mass; for "mode 1" one weight based on the summed
    journal loads, i.e. the rotor mass) and ``Omega`` (rad/s) the maximum continuous speed.

    * ``multiplier = 1``: the API 617 / 684 residual-unbalance balancing limit ``Umax = 4W/N``
      per correction plane **[std]**.
    * ``multiplier = API_TEST_MULTIPLIER = 2``: the unbalance API 617 (7th ed.) applies in the
      response analysis **[std, uncertain]**; check your edition (4x multiples also appear).
    * ``speed_cap``: ``Omega`` is replaced by ``min(Omega, speed_cap)``; ``API_UNBALANCE_SPEED_CAP``
      (25 000 rpm) reproduces ROSS's floor ``max(6350 W/N, 0.254 W)`` **[std, uncertain]**.

    Sources: API 617 (7th ed.) and API 684, unbalance-response and balancing clauses (numbering
    differs between editions); API 617 9th ed. 6.8.2.7 (``2 x Ur`` at the mode's antinodes, as
    summarised in petrobras/ross PR #1377; ``jaxrotor.design.api617.unbalance`` places it);
    ROSS ``api_report.py`` ``unbalance_forces``; physics notes section 4. Check (notes section
    0): the seed's test unbalances are ``2 x 6350 W/N``: driver 308.35 kg at 3420 rpm ->
    1145.0 g mm, driven 18.37 kg at 11845 rpm -> 19.70 g mm::

        >>> from jaxrotor import standards, units
        >>> u = standards.api_unbalance(308.35, units.rpm_to_rad_s(3420.0), multiplier=2.0)
        >>> round(float(units.kgm_to_gmm(u)), 1)
        1145.0
    """
    owner = "api_unbalance"
    check_positive(mass, "mass", owner)
    check_positive(speed, "speed", owner)
    check_positive(multiplier, "multiplier", owner)
    omega = jnp.asarray(speed, dtype=jnp.float64)
    if speed_cap is not None:
        check_positive(speed_cap, "speed_cap", owner)
        omega = jnp.minimum(omega, speed_cap)
    return multiplier * API_UNBALANCE_VELOCITY * jnp.asarray(mass, dtype=jnp.float64) / omega


def api_vibration_limit(speed: ArrayLike, *, cap: ArrayLike | None = None) -> jax.Array:
    r"""API 617 / 684 unfiltered vibration limit ``A1 = 25.4 um sqrt(12000 / N)`` p-p, in m.

    ``N`` is the maximum continuous speed of the shaft the probe is on (here ``speed`` in rad/s:
    ``A1 = 25.4e-6 sqrt(API_A1_REFERENCE_SPEED / Omega)`` m). ``cap``: optional upper limit (m),
    e.g. ``API_A1_CAP`` = 25.4 um of the mechanical-run-test clause **[std]**; default no cap.
    Sources: API 684 SP6.8.2.11 and API 617 4.8.2.11, as cited in ROSS ``api_report.py`` (note:
    ROSS 2.3.0 ``run_clearance_analysis`` omits the square root, a bug); API 617 9th ed. 6.8.2.10
    caps it: ``A_vl = min(25.4, 25.4 sqrt(12000/N))`` um (PR #1377), i.e. ``cap=API_A1_CAP``,
    as the API 617 analysis (``jaxrotor.design.api617``) uses it. Chiller (notes
    section 4): 47.6 um at 3420 rpm, 25.6 um at 11845 rpm before the cap::

        >>> from jaxrotor import standards, units
        >>> a1 = standards.api_vibration_limit(units.rpm_to_rad_s(3420.0))
        >>> round(float(units.m_to_um(a1)), 1)
        47.6
    """
    owner = "api_vibration_limit"
    check_positive(speed, "speed", owner)
    a1 = 25.4 * units.UM * jnp.sqrt(API_A1_REFERENCE_SPEED / jnp.asarray(speed, jnp.float64))
    if cap is not None:
        check_positive(cap, "cap", owner)
        a1 = jnp.minimum(a1, cap)
    return a1


class HalfPower(NamedTuple):
    """Half-power amplification factor of one resonance peak of a sampled response curve."""

    factor: float  #: AF = N_c / (N2 - N1)
    critical_speed: float  #: N_c, speed of the (interpolated) peak, units of ``speeds``
    peak: float  #: peak amplitude (interpolated), units of ``amplitudes``
    lower: float  #: N1, speed below the peak where the curve crosses ``level x peak``
    upper: float  #: N2, speed above the peak where it crosses ``level x peak``


def amplification_factor(
    speeds: ArrayLike,
    amplitudes: ArrayLike,
    *,
    window: tuple[float, float] | None = None,
    level: float = 1.0 / math.sqrt(2.0),
) -> HalfPower:
    r"""Half-power amplification factor ``AF = N_c / (N2 - N1)`` of a sampled response curve.

    API 684 SP6.8.2.1 (as cited in ROSS ``api_report.py``; API 617 7th ed. 2.6.2.x defines AF
    the same way): ``N_c`` is the critical (peak) speed and ``N1``, ``N2``
    the speeds where the amplitude is 0.707 x peak (half power) below and above it. On samples: the
    peak is the largest sample (within ``window = (lo, hi)`` if given), refined by the vertex of
    the parabola through it and its two neighbours; ``N1`` and ``N2`` are the nearest crossings
    of ``level x peak`` on either side, by linear interpolation between the bracketing samples.
    The curve must be fine enough to resolve the peak (about 10 samples across the half-power
    band give ~1e-3 relative accuracy). ``speeds`` in any unit (AF is a ratio), strictly
    increasing; ``amplitudes`` >= 0 (e.g. peak-to-peak or major axis).

    Reference (notes section 5.1): the Jeffcott rotor with zeta = 0.02 has AF = 24.96 (about
    1/(2 zeta)). ``ValueError`` if the peak is at an end of the curve or the curve does not fall
    below ``level x peak`` on both sides (extend the speed range).
    """
    s = np.asarray(speeds, dtype=np.float64)
    a = np.asarray(amplitudes, dtype=np.float64)
    owner = "amplification_factor"
    if s.ndim != 1 or a.shape != s.shape or s.size < 3:
        raise ValueError(
            f"{owner}: 'speeds' and 'amplitudes' must be 1-D of the same length >= 3,"
            f" got shapes {s.shape} and {a.shape}."
        )
    if not (np.all(np.isfinite(s)) and np.all(np.isfinite(a))) or np.any(a < 0):
        raise ValueError(f"{owner}: 'speeds' and 'amplitudes' must be finite, amplitudes >= 0.")
    if np.any(np.diff(s) <= 0):
        raise ValueError(f"{owner}: 'speeds' must be strictly increasing.")
    if not 0.0 < level < 1.0:
        raise ValueError(f"{owner}: 'level' must be in (0, 1) (API: 0.707), got {level}.")
    candidates = np.arange(s.size)
    if window is not None:
        lo, hi = window
        candidates = np.flatnonzero((s >= lo) & (s <= hi))
        if candidates.size == 0:
            raise ValueError(f"{owner}: no samples in window {window}.")
    i = int(candidates[np.argmax(a[candidates])])
    if i == 0 or i == s.size - 1:
        raise ValueError(
            f"{owner}: the peak is at the end of the curve (speed {s[i]:g}); extend "
            f"the speed range so the resonance is inside it."
        )
    n_c, peak = parabola_vertex(s, a, i)
    target = level * peak
    below = np.flatnonzero(a[: i + 1] <= target)
    above = np.flatnonzero(a[i:] <= target)
    if below.size == 0 or above.size == 0:
        side = "below" if below.size == 0 else "above"
        raise ValueError(
            f"{owner}: the response does not fall to {level:.3f} x peak {side} the "
            f"peak at {n_c:g}; extend the speed range (or the window)."
        )
    j = int(below[-1])  # a[j] <= target < a[j + 1]
    n1 = s[j] + (target - a[j]) * (s[j + 1] - s[j]) / (a[j + 1] - a[j])
    k = i + int(above[0])  # a[k - 1] > target >= a[k]
    n2 = s[k - 1] + (a[k - 1] - target) * (s[k] - s[k - 1]) / (a[k - 1] - a[k])
    return HalfPower(float(n_c / (n2 - n1)), float(n_c), float(peak), float(n1), float(n2))


def parabola_vertex(x: np.ndarray, y: np.ndarray, k: int) -> tuple[float, float]:
    """Peak of the parabola through the samples ``k - 1, k, k + 1`` of ``y(x)`` (divided
    differences; non-uniform spacing allowed), or ``(x_k, y_k)`` where that parabola has no
    maximum inside them at or above ``y_k``: a grid maximum refined to third order in the
    spacing."""
    x0, x1, x2 = x[k - 1 : k + 2]
    y0, y1, y2 = y[k - 1 : k + 2]
    d01, d12 = (y1 - y0) / (x1 - x0), (y2 - y1) / (x2 - x1)
    c2 = (d12 - d01) / (x2 - x0)
    if c2 < 0:
        xv = 0.5 * (x0 + x1) - d01 / (2.0 * c2)
        if x0 <= xv <= x2:
            yv = y1 + d01 * (xv - x1) + c2 * (xv - x0) * (xv - x1)
            if yv >= y1:
                return float(xv), float(yv)
    return float(x1), float(y1)


def required_separation_margin(af: float, side: str) -> float:
    r"""API 617 / 684 required separation margin (a fraction, 0.16 = 16 %) for a critical speed.

    AF < 2.5: critically damped, no margin required (0). Otherwise **[std]**:

    * ``side="below"`` (critical below the minimum operating speed):
      ``SM = min(16, 17 (1 - 1/(AF - 1.5)))`` %;
    * ``side="above"`` (critical above the maximum continuous speed):
      ``SM = min(26, 10 + 17 (1 - 1/(AF - 1.5)))`` %.

    Sources: API 684 SP6.8.2.10 as cited in ROSS ``api_report.py``; notes
    section 4 (the constants and the 2.5 threshold differ between editions [std, uncertain]).
    """
    af = float(af)
    if not math.isfinite(af) or af < 0:
        raise ValueError(f"required_separation_margin: 'af' must be finite and >= 0, got {af}.")
    if side not in ("below", "above"):
        raise ValueError(
            f"required_separation_margin: side must be 'below' or 'above', got " f"{side!r}."
        )
    if af < 2.5:
        return 0.0
    shape = 0.17 * (1.0 - 1.0 / (af - 1.5))
    return min(0.16, shape) if side == "below" else min(0.26, 0.10 + shape)


class SeparationMargin(NamedTuple):
    """Separation-margin check of one critical speed against an operating speed range."""

    side: str  #: "below" the minimum operating speed, "above" the MCS, or "inside" the range
    actual: float  #: (MOS - Nc)/Nc below, (Nc - MCS)/MCS above, 0 inside (fraction)
    required: float  #: :func:`required_separation_margin` for the side (inside: that of the
    #: nearer end)
    passes: bool  #: actual >= required


def separation_margin(
    critical_speed: float, af: float, min_speed: float, max_speed: float
) -> SeparationMargin:
    r"""Check a critical speed ``N_c`` with amplification factor ``af`` against [MOS, MCS].

    Actual margins as in ROSS ``api_report.py`` (API 684 SP6.8.2.10): ``(MOS - Nc)/Nc`` for a
    critical below the minimum operating speed, ``(Nc - MCS)/MCS`` above the maximum continuous
    speed **[std, uncertain: the denominators differ between editions]**. A critical inside the
    range passes only if it needs no margin (AF < 2.5). Any consistent speed unit.
    """
    nc, lo, hi = float(critical_speed), float(min_speed), float(max_speed)
    if not (0 < lo <= hi and nc > 0):
        raise ValueError(
            "separation_margin: need 0 < min_speed <= max_speed and a critical speed "
            f"> 0, got {nc}, ({lo}, {hi})."
        )
    if nc < lo:
        side, actual = "below", (lo - nc) / nc
    elif nc > hi:
        side, actual = "above", (nc - hi) / hi
    else:
        side, actual = "inside", 0.0
    near = side if side != "inside" else ("below" if nc - lo < hi - nc else "above")
    required = required_separation_margin(af, near)
    passes = actual >= required if side != "inside" else required == 0.0
    return SeparationMargin(side, actual, required, bool(passes))
