r"""API 617 lateral analysis constants and formulas: the response span, the close-clearance
scale factor, Level I (``q_A``, the screening criteria, the CSR chart).

Sources (the standards are paywalled and were not re-read here): API 617 7th ed. (2002),
Chapter 1, 2.6 (lateral analysis) as quoted by ROSS ``api_report.py`` (ROSS 0.x-1.x, removed in
2.0) through its API 684 2nd ed. (2005) "SP6.8.x" paragraph numbers, and API 617 9th ed. (2022)
6.8.2.7/6.8.2.10/6.8.2.11 as summarised in petrobras/ross PR #1377. Each constant says which;
all are **[std, uncertain]** until checked against the edition in force.
"""

from __future__ import annotations

import math
from types import MappingProxyType
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from ._checks import check_positive

#: The damped unbalance response is analysed over ``0 .. API_RESPONSE_SPAN x trip speed`` and
#: covers every critical speed in that range (API 617 7th ed. 2.6.2.5, "125 % of trip").
API_RESPONSE_SPAN = 1.25
#: Largest scale factor ``Scc`` of the close-clearance check (API 617 7th ed. 2.6.2.10 /
#: API 684 SP6.8.2.11 as cited in ROSS; API 617 9th ed. keeps 6, PR #1377 "a point of
#: discussion").
API_SCALE_FACTOR_CAP = 6.0
#: Smallest scale factor, as ROSS ``api_report`` applied it (``max(A1/Amax, 0.5)``); None
#: disables it. Keeping ``Scc >= 0.5`` keeps the scaled amplitudes larger, the conservative side.
API_SCALE_FACTOR_FLOOR = 0.5
#: The scaled response at a close clearance must stay below this fraction of the minimum
#: diametral running clearance (API 617 7th ed. 2.6.2.10; 9th ed. 6.8.2.11: 75 %).
API_CLEARANCE_FRACTION = 0.75
#: Level I: the anticipated cross-coupling is swept from 0 to this multiple of Q_A (API 684
#: SP6.8.5.8: "0 to 10 Q_A").
API_LEVEL1_Q_SPAN = 10.0
#: Level I screening limits (API 617 7th ed. 2.6.5.9 / API 684 SP6.8.5.10 as cited in ROSS): a
#: Level II analysis is required if ``Q0/QA < 2``, or ``delta_A < 0.1``, or
#: ``2 <= Q0/QA <= 10`` and the critical speed ratio lies in region B of the CSR chart.
API_LEVEL1_LOG_DEC = 0.1
API_LEVEL1_RATIO_LOW = 2.0
API_LEVEL1_RATIO_HIGH = 10.0
#: Level II acceptance: the final log decrement must be at least 0.1 (API 617 7th ed. 2.6.6.7).
API_LEVEL2_LOG_DEC = 0.1
#: Impeller-stage constants ``B`` of the anticipated cross-coupling (API 617 7th ed. 2.6.5.5):
#: 3 for centrifugal compressor stages (with the density ratio), 1.5 for turbine and axial
#: stages (without it).
API_CROSS_COUPLING_B = MappingProxyType({"compressor": 3.0, "turbine": 1.5})


def api617_cross_coupling(
    power: ArrayLike,
    speed: ArrayLike,
    diameter: ArrayLike,
    width: ArrayLike,
    density_ratio: ArrayLike = 1.0,
    *,
    machine: str = "compressor",
) -> jax.Array:
    r"""Anticipated cross-coupling ``q_A`` (N/m) of one impeller stage (API 617 Level I).

    ``q_A = B P / (Omega D H) (rho_d / rho_s)`` for compressor stages (``B = 3``) and
    ``q_A = B P / (Omega D H)`` for turbine stages (``B = 1.5``): the stage torque
    ``P / Omega`` over the impeller diameter ``D`` and the restrictive width ``H`` (the smaller
    of the diffuser and impeller discharge widths), in SI: ``power`` (W), ``speed`` (rad/s, the
    operating speed), ``diameter`` and ``width`` (m), ``density_ratio`` = discharge / suction
    gas density of the stage.

    The standard prints ``q_A = HP B_c C / (D_c H_c N) (rho_d/rho_s)`` with ``C = 9.55`` (SI:
    kW, rpm) or 63 (US: hp, in, rpm, result in klbf/in); ``C`` is ``60 / (2 pi)``, the rpm-to-rad/s
    factor of the torque ``P / Omega`` (US: ``63025 HP / N`` lbf in = ``63 HP/N`` klbf in), so the
    SI form above needs no constant. Sources: API 617 7th ed. 2.6.5.5 (Chapter 1), API 684
    SP6.8.5.6 as cited in ROSS ``api_report.py`` **[std, uncertain]**. Check: 1 MW at
    10 000 rpm on D = 0.3 m, H = 10 mm with rho_d/rho_s = 1 gives 3 x 954.9 N m / 0.003 m^2
    = 9.549e5 N/m::

        >>> from jaxrotor import standards, units
        >>> q = standards.api617_cross_coupling(1e6, units.rpm_to_rad_s(1e4), 0.3, 0.01)
        >>> round(float(q))
        954930
    """
    owner = "api617_cross_coupling"
    if machine not in API_CROSS_COUPLING_B:
        raise ValueError(
            f"{owner}: machine must be one of {list(API_CROSS_COUPLING_B)}, got {machine!r}."
        )
    for name, v in (("power", power), ("speed", speed), ("diameter", diameter), ("width", width)):
        check_positive(v, name, owner)
    check_positive(density_ratio, "density_ratio", owner)
    q = API_CROSS_COUPLING_B[machine] * jnp.asarray(power, jnp.float64)
    q = q / (jnp.asarray(speed, jnp.float64) * jnp.asarray(diameter) * jnp.asarray(width))
    return q * jnp.asarray(density_ratio, jnp.float64) if machine == "compressor" else q


def csr_boundary(mean_density: ArrayLike) -> np.ndarray:
    r"""The region A / region B boundary of the API 617 Level I CSR chart (critical speed ratio
    against the average gas density ``rho`` in kg/m^3): 2.5 up to 16.53 kg/m^3, then falling
    linearly (``2.69 - 0.0115 rho``) to 2.0 at 60 kg/m^3; beyond 60 kg/m^3 every CSR lies in
    region B (boundary 0). A CSR above the boundary is in region B. Source: API 617 7th ed.
    Figure 2.6-? / API 684 SP6.8.5.10, as digitised in ROSS ``api_report.py``; the reading
    beyond 60 kg/m^3 is ROSS's and the conservative one **[std, uncertain]**."""
    rho = np.asarray(mean_density, dtype=np.float64)
    if np.any(~np.isfinite(rho)) or np.any(rho < 0):
        raise ValueError(f"csr_boundary: 'mean_density' must be finite and >= 0, got {rho}.")
    return np.where(rho <= 16.53, 2.5, np.where(rho <= 60.0, 2.69 - 0.0115 * rho, 0.0))


class LevelIScreening(NamedTuple):
    """The API 617 Level I screening of one rotor (see :func:`level1_screening`)."""

    level2_required: bool  #: True if any criterion below applies
    reasons: tuple[str, ...]  #: the criteria that apply (empty: Level I suffices)


def level1_screening(
    log_dec_a: float,
    q0_over_qa: float,
    csr: float | None = None,
    mean_density: float | None = None,
    *,
    machine: str = "compressor",
) -> LevelIScreening:
    r"""API 617 Level I screening: is a Level II stability analysis required?

    Compressors (API 617 7th ed. 2.6.5.9 / API 684 SP6.8.5.10 as cited in ROSS): Level II is
    required if ``Q0/QA < 2.0`` (``API_LEVEL1_RATIO_LOW``), or the log decrement at ``QA`` is
    below 0.1 (``API_LEVEL1_LOG_DEC``), or ``2.0 <= Q0/QA <= 10.0`` and the critical speed
    ratio ``csr`` (MCS over the first undamped critical speed on rigid supports) lies in region
    B of the CSR chart at the average gas density ``mean_density`` (kg/m^3; :func:`csr_boundary`).
    ``csr``/``mean_density`` ``None``: the chart criterion cannot be judged and is reported as a
    reason ("CSR chart not evaluated") whenever the ratio criterion puts the rotor in its band.
    Turbines: only the log decrement criterion. **[std, uncertain]**
    """
    if machine not in API_CROSS_COUPLING_B:
        raise ValueError(
            f"level1_screening: machine must be one of {list(API_CROSS_COUPLING_B)}, got "
            f"{machine!r}."
        )
    reasons = []
    if not log_dec_a >= API_LEVEL1_LOG_DEC:
        reasons.append(f"log decrement at Q_A {log_dec_a:.4g} < {API_LEVEL1_LOG_DEC}")
    if machine == "compressor":
        if not q0_over_qa >= API_LEVEL1_RATIO_LOW:
            reasons.append(f"Q0/QA = {q0_over_qa:.4g} < {API_LEVEL1_RATIO_LOW}")
        elif q0_over_qa <= API_LEVEL1_RATIO_HIGH:
            if csr is None or mean_density is None:
                reasons.append(
                    f"{API_LEVEL1_RATIO_LOW} <= Q0/QA = {q0_over_qa:.4g} <= "
                    f"{API_LEVEL1_RATIO_HIGH} and the CSR chart not evaluated (give the mean "
                    f"gas density)"
                )
            else:
                bound = float(csr_boundary(mean_density))
                if csr > bound:
                    reasons.append(
                        f"{API_LEVEL1_RATIO_LOW} <= Q0/QA = {q0_over_qa:.4g} <= "
                        f"{API_LEVEL1_RATIO_HIGH} and CSR {csr:.4g} in region B (boundary "
                        f"{bound:.4g} at {mean_density:.4g} kg/m^3)"
                    )
    return LevelIScreening(bool(reasons), tuple(reasons))


def clearance_scale_factor(
    limit: float,
    amplitude: float,
    *,
    cap: float | None = API_SCALE_FACTOR_CAP,
    floor: float | None = API_SCALE_FACTOR_FLOOR,
) -> float:
    r"""API 617 close-clearance scale factor ``Scc = A_vl / A_max``, clipped to
    ``[floor, cap]`` (defaults 0.5 and 6; ``None`` disables a side).

    ``A_max`` is the largest peak-to-peak response at the vibration probes between the minimum
    operating and the maximum continuous speed, ``A_vl`` the vibration limit
    (:func:`api_vibration_limit`); the responses at the close clearances are multiplied by
    ``Scc`` before they are compared with ``API_CLEARANCE_FRACTION`` (75 %) of the minimum
    diametral running clearance. Sources: API 617 7th ed. 2.6.2.10, API 684 SP6.8.2.11 (as
    cited in ROSS), API 617 9th ed. 6.8.2.10 (PR #1377) **[std, uncertain]**.
    """
    if not (math.isfinite(limit) and limit > 0 and math.isfinite(amplitude) and amplitude > 0):
        raise ValueError(
            f"clearance_scale_factor: 'limit' and 'amplitude' must be finite and > 0, got "
            f"{limit!r}, {amplitude!r} (a zero response has no scale factor)."
        )
    scc = limit / amplitude
    if floor is not None:
        scc = max(scc, float(floor))
    if cap is not None:
        scc = min(scc, float(cap))
    return scc
