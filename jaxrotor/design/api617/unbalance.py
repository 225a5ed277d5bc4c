r"""The API 617 damped unbalance response analysis: per critical speed in range, the test
unbalance placed to excite it, the response at every probe and close clearance, the
amplification factor, the separation margin, the vibration limit and the clearance check,
for every bearing case.

**Modes in range.** Per shaft, the undamped critical speeds of its forward (and planar) lateral
modes from 0 to ``response_span x trip`` (``tracking``), the ``n_modes`` lowest, per case.

**Placement of the test unbalance**: module ``placement`` (at the antinodes of the undamped
mode shape, ``2 x 6350 W / N`` each, phased to excite the mode).

**Response and checks** (every case and mode in one compiled sweep, ``response``): the
peak-to-peak orbit size (twice the semi-major axis) at each probe and clearance over the grid
from the lowest speed the bearing tables allow to ``span x trip``, with MAS, MCS and trip on
the grid; then on local grids (``response.amplitudes_at``, all of them in one batch):

* per probe on the mode's shaft: the response peak nearest the mode's critical speed (inside
  the window halfway to the neighbouring critical speeds), on a local grid of ``N_LOCAL``
  speeds across the half-power band, and ``AF = N_c / (N_2 - N_1)`` by the half-power method
  on the interpolated peak (``standards.amplification_factor``: the parabola through the three
  largest samples, linear crossings of ``peak / sqrt(2)``; error ~``(h / band)^2``, about 1e-4
  relative; ``sensitivity.af_points`` gives the continuous value); the required and actual
  separation margin of ``N_c`` from [MAS, MCS] on the shaft's own speed; no peak in the
  window, or no fall to the half-power level on a side: no resonance to speak of (AF reported
  as None, no margin required);
* the vibration limit ``A_vl = 25.4 um sqrt(12000/N)``, at most 25.4 um (API 617 9th ed.
  6.8.2.10) against the largest response ``A_max`` at the shaft's probes in [MAS, MCS];
* the clearance check: ``Scc = A_vl / A_max`` (clipped to [0.5, 6],
  ``standards.clearance_scale_factor``; the smallest over the shaft's probes), and at each
  close clearance the largest response from 0 to trip times ``Scc`` against 75 % of its
  minimum diametral running clearance.

The largest responses (``A_max``, the clearances) are grid maxima zoomed twice
(``local.zoom_maxima``: ``N_ZOOM`` speeds across the two grid intervals of the maximum, then
across two of those) and refined by the parabola's vertex, so that a sharp peak between grid
points is not underestimated.

Modules: this one runs the analysis (the modes, the placements, the global sweep);
``checks`` holds the checks of each mode and their records (``ModeResult``, ``ProbeCheck``,
``ClearanceCheck``, re-exported here); ``local`` the local grids and the maxima.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ... import solve, units
from ...analysis.harmonic import force_vectors
from ...model.case import Probe
from ...model.system import System
from ...solve import status as st
from . import response, tracking
from .checks import HALF_POWER as HALF_POWER
from .checks import N_LOCAL as N_LOCAL
from .checks import ClearanceCheck as ClearanceCheck
from .checks import ModeResult as ModeResult
from .checks import ProbeCheck as ProbeCheck
from .checks import mode_checks
from .local import N_ZOOM as N_ZOOM
from .local import Sweep
from .placement import place_unbalance, supports_of
from .spec import Api617Spec

#: Speeds of the tracking grid (per shaft, from the top of the range down).
N_TRACK = 32


class ResponseAnalysis(NamedTuple):
    """Every case's unbalance response analysis."""

    speeds: np.ndarray  #: driver speeds of the grid (rad/s)
    locations: tuple[str, ...]  #: probe names, then clearance names
    amplitudes: np.ndarray  #: (n_cases, n_sets, n_speeds, n_loc) p-p (m)
    modes: tuple[ModeResult, ...]
    tracks: dict  #: shaft -> tracking.Track (forward modes over the speed range)
    probes: tuple[Probe, ...]
    notes: tuple[str, ...]
    batch: int = 0  #: the batch size of the tracking's ``pairs.refine_pairs`` (Level I's too)


def speed_limits(system: System, hi: float) -> tuple[float, float]:
    """``(lo, hi)`` driver speeds the bearing tables allow: ``lo`` the highest table start
    (0 without tables or with ``clamp``); ValueError if a table ends below ``hi``."""
    ratios = np.abs(np.asarray(system.speed_ratios()))
    lo = 0.0
    for kind, items in system.components():
        for it in items:
            speeds, clamp = kind.speed_table(it) if kind.speed_dependent else (None, True)
            if speeds is None or clamp:
                continue
            r = float(np.max([ratios[system.shaft_index(s)] for s, _ in kind.node_refs(it)]))
            t0, t1 = float(np.asarray(speeds)[0]), float(np.asarray(speeds)[-1])
            if t1 / r < hi * (1 - 1e-12):
                raise ValueError(
                    f"api617: the speed table of {kind.owner(it)} ends at "
                    f"{units.rad_s_to_rpm(t1):.6g} rpm (its shaft) but the response is analysed "
                    f"up to {units.rad_s_to_rpm(hi * r):.6g} rpm (response_span x trip speed); "
                    f"extend the table or hold its end values (clamp = true)."
                )
            lo = max(lo, t0 / r)
    return lo, hi


def _grid(lo: float, spec: Api617Spec, n_speeds: int) -> np.ndarray:
    """The response grid: ``n_speeds`` from ``lo`` to ``span x trip``, with MAS, MCS and trip
    (those the bearing tables cover: at or above ``lo``)."""
    hi = spec.response_span * spec.trip_speed
    base = np.linspace(lo, hi, n_speeds)
    marks = [x for x in (spec.min_speed, spec.max_speed, spec.trip_speed) if x >= lo]
    return np.unique(np.concatenate([base, marks]))


def _grid_amplitudes(stacked, sets, grid, forces, set_ratio, dofs, solver):
    """Amplitudes ``(n_cases, n_sets, n_speeds, n_loc)`` and status ``(n_cases, n_sets,
    n_speeds)`` of the unbalance sets ``sets = [(case, set)]`` on the grid (0 for the others:
    a case with fewer critical speeds)."""
    n_c, n_sets = set_ratio.shape
    k = np.repeat([x[0] for x in sets], grid.size)
    j = np.repeat([x[1] for x in sets], grid.size)
    a, c = response.amplitudes_at(
        stacked, k, j, np.tile(grid, len(sets)), forces, set_ratio, dofs, solver
    )
    amp = np.zeros((n_c, n_sets, grid.size, len(dofs)))
    code = np.zeros((n_c, n_sets, grid.size), c.dtype)
    amp[k, j, np.tile(np.arange(grid.size), len(sets))] = a
    code[k, j, np.tile(np.arange(grid.size), len(sets))] = c
    return amp, code


def analyse_response(
    systems: list[System],
    stacked: System,
    spec: Api617Spec,
    probes: tuple[Probe, ...],
    n_speeds: int = 400,
    size: int = 0,
    n_cc: int = 0,
) -> ResponseAnalysis:
    """The damped unbalance response analysis of every case (module docstring); ``size``: the
    batch size of the mode tracking's ``pairs.refine_pairs``; ``n_cc``: the last ``n_cc`` bearings
    are Level I's cross-coupling placeholders (``stability.prepare``). The tracking refines its
    pairs in batches of the most pairs followed at once (at least ``size``;
    ``ResponseAnalysis.batch``)."""
    system = systems[0]
    notes: list[str] = []
    lo, hi = speed_limits(system, spec.response_span * spec.trip_speed)
    if lo >= spec.max_speed:
        raise ValueError(
            f"api617: the bearing tables start at {units.rad_s_to_rpm(lo):.6g} rpm (driver), "
            f"above the maximum continuous speed; extend them down, or hold their end values "
            f"(clamp = true)."
        )
    if lo > 0:
        notes.append(
            f"the response starts at {units.rad_s_to_rpm(lo):.6g} rpm (driver): the bearing "
            f"tables start there"
            + (
                " (above the minimum operating speed: the limits are checked from there)"
                if lo > spec.min_speed
                else ""
            )
        )
    grid = _grid(lo, spec, n_speeds)
    ratios_all = np.abs(np.asarray(system.speed_ratios()))
    shafts = [s.name for s in system.shafts if any(b.shaft == s.name for b in system.bearings)]
    tracks, crits = {}, []
    track_grid = np.linspace(max(lo, hi / N_TRACK), hi, N_TRACK)
    picks = {
        shaft: [
            tracking.top_modes(s, shaft, hi, tracking.FOLLOW_FACTOR * spec.n_modes) for s in systems
        ]
        for shaft in shafts
    }
    # one batch for every eigenpair refinement (every shaft's, and Level I's: one compile): the
    # most pairs followed at once, at least ``size``
    batch = max([size, len(systems), *(sum(len(p) for p in ps) for ps in picks.values())])
    for shaft in shafts:
        tr, cs = tracking.follow_modes(
            systems, stacked, shaft, track_grid, spec.n_modes, batch, n_cc, picked=picks[shaft]
        )
        tracks[shaft] = tr
        crits += cs
        notes += list(tr.notes)
    n_c = len(systems)
    per_case = [[c for c in crits if c.case == k] for k in range(n_c)]
    n_sets = max((len(p) for p in per_case), default=0)
    locations = [(p.shaft, p.node) for p in probes] + [(c.shaft, c.node) for c in spec.clearances]
    names = tuple(p.name for p in probes) + tuple(c.name for c in spec.clearances)
    if n_sets == 0:
        empty = np.zeros((n_c, 0, grid.size, len(locations)))
        notes.append("no critical speed in the analysed range: no unbalance response analysis")
        return ResponseAnalysis(grid, names, empty, (), tracks, tuple(probes), tuple(notes), batch)
    forces = np.zeros((n_c, n_sets, system.n_dof), complex)
    set_ratio = np.ones((n_c, n_sets))
    placements = {}
    for k, mine in enumerate(per_case):
        for j, c in enumerate(mine):
            sup = supports_of(systems[k], spec, c.shaft)
            pl = place_unbalance(systems[k], spec, c, sup)
            placements[(k, j)] = pl
            h = systems[k].shaft_index(c.shaft)
            forces[k, j] = np.asarray(force_vectors(systems[k], pl.unbalances()))[h]
            set_ratio[k, j] = ratios_all[h]
    dofs = response.location_dofs(system, locations)
    solver = response.solver_name(system)
    sets = [(k, j) for k, mine in enumerate(per_case) for j in range(len(mine))]
    amp, code = _grid_amplitudes(stacked, sets, grid, forces, set_ratio, dofs, solver)
    if solver == "block" and np.any((code & st.BLOCK_UNCHECKED) != 0):
        solver = "dense"  # a block solve failed its check: the whole grid densely (rare)
        amp, code = _grid_amplitudes(stacked, sets, grid, forces, set_ratio, dofs, solver)
    failed = st.failed(code)
    if np.any(failed):
        k, j, i = np.argwhere(failed)[0]
        solve.status.raise_if_failed(
            f"api617 unbalance response (case {spec.case_names[k]!r}, set {j})",
            code[k, j][:, None],
            grid,
        )
    sweep = Sweep(stacked, forces, set_ratio, dofs, solver)
    modes = mode_checks(systems, spec, probes, grid, amp, per_case, placements, sweep)
    return ResponseAnalysis(
        grid, names, amp, tuple(modes), tracks, tuple(probes), tuple(notes), batch
    )
