"""Optimised tolerances against API 617 / 684 (4W/N) and ISO 21940-11 for the same rotors, with
the worst-case utilisation of each allocation."""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numpy as np
from jax.typing import ArrayLike

from ... import units
from ...model.system import System
from .. import standards
from .allocation import Tolerance
from .loads import plane_loads, shaft_mass
from .worst_case import worst_case_peak_to_peak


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
    mcs: float,
    *,
    grade: str | float = "G2.5",
    api_multiplier: float = 1.0,
    loads: ArrayLike | None = None,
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
