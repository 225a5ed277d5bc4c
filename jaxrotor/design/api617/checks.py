r"""The API checks of each critical speed's unbalance response: the amplification factor on a
local grid across the half-power band, the separation margin, the vibration limit and the
close-clearance check (the rules: ``unbalance``'s module docstring).

Per (case, set) the local grid spans the half-power bands of the mode's probes (``N_LOCAL``
speeds); the largest responses come from the global grid and the zoomed local grids
(``local.zoom_maxima``). Every local grid of the analysis is evaluated in one batch
(``local.evaluate``, one compiled shape).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from .. import standards
from .local import Sweep, evaluate, largest_in, zoom_maxima, zoom_targets
from .placement import Placement

if TYPE_CHECKING:
    from ...model.case import Probe
    from ...model.system import System
    from .spec import Api617Spec
    from .tracking import Critical

#: Points of the local grid across the half-power band of each mode's peak (the amplification
#: factor's interpolation error is ``~ (h / band)^2 / 8`` with ``h ~ band / (N_LOCAL / 2)``:
#: about 1e-4 relative; ``sensitivity`` gives the exact continuous value).
N_LOCAL = 64
HALF_POWER = 1.0 / math.sqrt(2.0)


class ProbeCheck(NamedTuple):
    """The API checks of one probe for one mode (speeds on the probe's shaft, rad/s)."""

    probe: str
    shaft: str
    peak_speed: float | None  #: damped critical speed (response peak in the mode's window)
    peak: float | None  #: p-p there (m)
    af: float | None  #: amplification factor (None: no resonance peak to speak of)
    lower: float | None  #: half-power speeds
    upper: float | None
    margin: standards.SeparationMargin | None
    amax: float  #: largest p-p in [MAS, MCS] (m)
    amax_speed: float
    limit: float  #: A_vl (m)

    @property
    def within_limit(self) -> bool:
        return self.amax <= self.limit


class ClearanceCheck(NamedTuple):
    """The clearance check of one close clearance for one mode."""

    name: str
    peak: float  #: largest p-p from 0 to trip (m), unscaled
    speed: float  #: where (driver rad/s)
    scaled: float  #: peak x Scc (m)
    allowed: float  #: 75 % of the minimum diametral clearance (m)

    @property
    def passes(self) -> bool:
        return self.scaled < self.allowed


class ModeResult(NamedTuple):
    """The unbalance response analysis of one critical speed of one case."""

    case: str
    shaft: str
    mode: int
    critical_speed: float  #: undamped, driver rad/s
    shaft_critical_speed: float  #: on the shaft's own speed (rad/s)
    forward_share: float
    placement: Placement
    probes: tuple[ProbeCheck, ...]
    scale_factor: float | None
    clearances: tuple[ClearanceCheck, ...]
    set_index: int  #: the unbalance set's index in ``ResponseAnalysis.amplitudes``

    @property
    def passes(self) -> bool:
        sm = all(p.margin is None or p.margin.passes for p in self.probes)
        return (
            sm
            and all(p.within_limit for p in self.probes)
            and all(c.passes for c in self.clearances)
        )


def half_power_grids(
    per_case: Sequence[Sequence[Critical]],
    probes: Sequence[Probe],
    grid: np.ndarray,
    amp: np.ndarray,
) -> tuple[list[tuple[int, int, np.ndarray]], dict[tuple[int, int], tuple[float, float]]]:
    """``(groups, windows)``: the local grid ``(case, set, speeds (N_LOCAL,))`` of each
    (case, set) across the half-power bands of its shaft's probes on the global grid (none
    where no probe has a peak that falls to half power on both sides), and each mode's window
    ``(lo, hi)``, halfway to the neighbouring critical speeds of its shaft."""
    groups, windows = [], {}
    for k, mine in enumerate(per_case):
        for j, c in enumerate(mine):
            own = sorted(x.speed for x in mine if x.shaft == c.shaft)
            pos = own.index(c.speed)
            w_lo = 0.5 * (own[pos - 1] + c.speed) if pos > 0 else grid[0]
            w_hi = 0.5 * (c.speed + own[pos + 1]) if pos + 1 < len(own) else grid[-1]
            windows[(k, j)] = (w_lo, w_hi)
            win = np.flatnonzero((grid >= w_lo) & (grid <= w_hi))
            lo, hi = np.inf, -np.inf
            for p in range(len(probes)):
                if probes[p].shaft != c.shaft or win.size < 3:
                    continue
                curve = amp[k, j, :, p]
                i = int(win[np.argmax(curve[win])])
                if not (win[0] < i < win[-1]):
                    continue
                target = HALF_POWER * curve[i]
                left = np.flatnonzero(curve[: i + 1] <= target)
                right = np.flatnonzero(curve[i:] <= target)
                if left.size and right.size:
                    lo = min(lo, grid[int(left[-1])])
                    hi = max(hi, grid[min(i + int(right[0]), grid.size - 1)])
            if lo < hi:
                groups.append((k, j, np.linspace(lo, hi, N_LOCAL)))
    return groups, windows


def _probe_check(probe, spec, r, rp, amax, amax_speed, af) -> ProbeCheck:
    """The checks of one probe (``r``: the mode's shaft ratio, ``rp``: the probe's; ``af``:
    ``standards.HalfPower`` on driver speeds, or None without a resonance peak)."""
    limit = float(standards.api_vibration_limit(spec.max_speed * rp, cap=standards.API_A1_CAP))
    if af is None:
        return ProbeCheck(
            probe.name, probe.shaft, None, None, None, None, None, None, amax, amax_speed * r, limit
        )
    margin = standards.separation_margin(
        af.critical_speed * r, af.factor, spec.min_speed * r, spec.max_speed * r
    )
    return ProbeCheck(
        probe.name,
        probe.shaft,
        af.critical_speed * r,
        af.peak,
        af.factor,
        af.lower * r,
        af.upper * r,
        margin,
        amax,
        amax_speed * r,
        limit,
    )


def _curves(zooms, local, key, loc):
    """The local curves ``[(speeds, amplitudes)]`` of location ``loc`` of (case, set) ``key``:
    its zoom grids, then its half-power grid."""
    curves = [(x, y[:, loc]) for x, y in zooms.get(key, [])]
    if key in local:
        curves.append((local[key][0], local[key][1][:, loc]))
    return curves


def mode_checks(
    systems: Sequence[System],
    spec: Api617Spec,
    probes: Sequence[Probe],
    grid: np.ndarray,
    amp: np.ndarray,
    per_case: Sequence[Sequence[Critical]],
    placements: dict[tuple[int, int], Placement],
    sweep: Sweep,
) -> list[ModeResult]:
    """``[ModeResult]`` of every (case, set): the amplification factors on local grids and the
    API checks (``unbalance``'s module docstring); ``amp`` the global grid's amplitudes
    ``(n_cases, n_sets, n_speeds, n_loc)``."""
    system = systems[0]
    n_p = len(probes)
    ratios_all = np.abs(np.asarray(system.speed_ratios()))
    groups, windows = half_power_grids(per_case, probes, grid, amp)
    wanted = zoom_targets(spec, grid, amp, per_case, n_p)
    local = {}
    if groups:
        curves = evaluate(sweep, groups, N_LOCAL, "an amplification factor")
        for (k, j, x), a in zip(groups, curves, strict=True):
            local[(k, j)] = (x, a)
    zooms = zoom_maxima(sweep, wanted)
    out = []
    for k, mine in enumerate(per_case):
        for j, c in enumerate(mine):
            r = float(sweep.set_ratio[k, j])
            checks = []
            for p in range(n_p):
                pr = probes[p]
                if pr.shaft != c.shaft:
                    continue
                rp = float(ratios_all[system.shaft_index(pr.shaft)])
                amax_speed, amax = largest_in(
                    grid,
                    amp[k, j, :, p],
                    _curves(zooms, local, (k, j), p),
                    spec.min_speed,
                    spec.max_speed,
                )
                af = None
                if (k, j) in local:
                    x, a = local[(k, j)]
                    try:
                        af = standards.amplification_factor(
                            x, a[:, p], window=windows[(k, j)], level=HALF_POWER
                        )
                    except ValueError:  # no peak or no half-power fall inside the local grid
                        af = None
                checks.append(_probe_check(pr, spec, r, rp, amax, amax_speed, af))
            ratios = [x.limit / x.amax for x in checks if x.amax > 0]
            scc = None
            if ratios:
                worst = min(range(len(ratios)), key=lambda t: ratios[t])
                scc = standards.clearance_scale_factor(checks[worst].limit, checks[worst].amax)
            clears = []
            for q, cl in enumerate(spec.clearances):
                curves = _curves(zooms, local, (k, j), n_p + q)
                speed, peak = largest_in(grid, amp[k, j, :, n_p + q], curves, 0.0, spec.trip_speed)
                if scc is not None:
                    clears.append(
                        ClearanceCheck(
                            cl.name,
                            peak,
                            speed,
                            peak * scc,
                            standards.API_CLEARANCE_FRACTION * cl.diametral,
                        )
                    )
            out.append(
                ModeResult(
                    case=spec.case_names[k],
                    shaft=c.shaft,
                    mode=c.mode,
                    critical_speed=c.speed,
                    shaft_critical_speed=c.shaft_speed,
                    forward_share=c.forward_share,
                    placement=placements[(k, j)],
                    probes=tuple(checks),
                    scale_factor=scc,
                    clearances=tuple(clears),
                    set_index=j,
                )
            )
    return out
