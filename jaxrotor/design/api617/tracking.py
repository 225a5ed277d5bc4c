r"""Forward lateral modes followed over the speed range, and their undamped critical speeds,
for every bearing case in one compiled computation.

The API response analysis needs, per shaft, the undamped critical speeds of its forward
lateral modes up to ``response_span x trip`` and their mode shapes (to place the test
unbalance). ``jaxrotor.critical_speeds`` finds them with one host eigen-solve of the ``2n``
state matrix per grid speed; here one host eigen-solve per case at the top speed picks the
modes, and each is then followed down the speed grid by Newton refinement of its eigenpair
(``eigenpair``: one factorisation of ``Q(lambda)`` per Newton step with the system's solver,
``O(n b^2)`` on a shaft line), all modes of all bearing cases in one compiled call per speed
(``pairs.refine_pairs``):

* the modes: at ``Omega_hi`` (the top of the range) the lateral modes with at least half of
  their lateral kinetic energy on the shaft and a natural frequency below the shaft's 1x line
  (``w_j(Omega_hi) < |r_s| Omega_hi``), lowest first: each of them crossed the 1x line below
  ``Omega_hi``. A crossing counts if the mode whirls forward there or is planar (forward share
  of the lateral kinetic energy at least ``FORWARD_MIN``): on anisotropic supports the
  horizontal and vertical modes both respond to unbalance, and the whirl of a branch changes
  along it, so it is judged at the crossing, not at ``Omega_hi``;
* undamped: ``M lambda^2 + G(Omega) lambda + K(Omega)`` (bearing damping dropped, gyroscopics
  and speed-dependent stiffness kept), as ``critical_speeds``;
* the crossing ``Im lambda_j(Omega) = |r_s| Omega`` is bracketed on the grid and refined by the
  Illinois method (every crossing at once, each iteration one batched refinement from the pair
  at the bracket's upper end), to ``XTOL = 1e-12`` relative.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ... import dofs, solve
from ...analysis.modal import modal
from ...analysis.modal.labels import energy_labels
from ...assembly import assemble
from ...model.system import System
from .eigenpair import BACKWARD_TOL
from .pairs import refine_pairs
from .roots import illinois

#: Relative step at which the crossing iteration stops.
XTOL = 1e-12
#: A crossing counts as a critical speed of the unbalance response when the mode's forward
#: share of lateral kinetic energy there is at least this: forward and planar modes (share
#: ~1/2: the horizontal and vertical modes of anisotropic supports, both excited by a rotating
#: unbalance) count, modes that whirl mostly backward do not.
FORWARD_MIN = 0.25
#: Modes followed per case: this many times the critical speeds asked for (backward modes are
#: followed too, and dropped at their crossings).
FOLLOW_FACTOR = 2


class Track(NamedTuple):
    """Forward lateral modes of one shaft followed over a driver-speed grid, per case."""

    shaft: str
    ratio: float  #: |speed ratio| of the shaft
    speeds: np.ndarray  #: (n_s,) driver speeds, ascending
    frequencies: np.ndarray  #: (n_cases, n_modes, n_s) Im(lambda) (rad/s); NaN: no mode
    valid: np.ndarray  #: (n_cases, n_modes) whether the case has that mode
    notes: tuple[str, ...] = ()  #: modes whose crossing lies below the grid


class Critical(NamedTuple):
    """An undamped critical speed of a forward lateral mode of one case."""

    case: int
    shaft: str
    mode: int  #: order among the shaft's critical speeds of the case (0 = lowest)
    speed: float  #: driver speed (rad/s)
    shaft_speed: float  #: = natural frequency (rad/s)
    shape: np.ndarray  #: complex (n_dof,) undamped mode shape there, largest entry 1
    backward_error: float
    forward_share: float = 1.0  #: of the lateral kinetic energy, at the crossing


def energy_share(system: System, M: np.ndarray, phi: np.ndarray, shaft: str) -> float:
    """Share of the lateral kinetic energy ``Re(conj(phi) M phi)`` on ``shaft``'s DOFs."""
    lo = system.topology.offsets[system.shaft_index(shaft)]
    hi = lo + dofs.PER_NODE * system.shaft_nodes(shaft)
    lateral = ~dofs.mask("torsional", system.n_dof)
    e = np.real(np.conj(phi) * (M @ phi))
    own = np.zeros(system.n_dof, bool)
    own[lo:hi] = True
    total = e[lateral].sum()
    return float(e[lateral & own].sum() / total) if total > 0 else 0.0


def top_modes(system: System, shaft: str, speed: float, n_modes: int):
    """``[(lambda, phi)]`` of the modes to follow (module docstring), lowest first, at most
    ``n_modes``: the lateral modes of ``shaft`` below its 1x line at ``speed``, whatever their
    whirl there (the whirl of a branch changes along it on anisotropic supports; it is judged
    at the crossing, ``FORWARD_MIN``)."""
    ratio = abs(float(np.asarray(system.speed_ratios())[system.shaft_index(shaft)]))
    modes = modal(system, speed, damped=False)
    M = np.asarray(assemble(system, speed).M)
    out = []
    for j in range(modes.eigenvalues.size):
        phi = modes.shapes[:, j]
        if (
            modes.torsional_share[j] < 0.5
            and modes.frequencies[j] < ratio * speed
            and energy_share(system, M, phi, shaft) >= 0.5
        ):
            out.append((complex(modes.eigenvalues[j]), phi))
        if len(out) == n_modes:
            break
    return out


def forward_share(system: System, speed: float, phi: np.ndarray) -> float:
    """Forward share (own-shaft sense) of the lateral kinetic energy of ``phi`` at ``speed``."""
    M = np.asarray(assemble(system, speed).M)
    _, fshare, _ = energy_labels(system, M, phi[:, None], xp=np)
    return float(fshare[0])


def follow_modes(
    systems: list[System],
    stacked: System,
    shaft: str,
    speeds: np.ndarray,
    n_modes: int,
    size: int = 0,
    n_cc: int = 0,
) -> tuple[Track, list[Critical]]:
    """Follow each case's lateral modes of ``shaft`` down the ascending driver-speed grid
    ``speeds`` (module docstring) and refine their undamped critical speeds.

    ``systems``: the case systems; ``stacked``: the same as one pytree (``cases.stack_cases``).
    ValueError if a followed pair loses accuracy before its crossing (backward error above
    ``BACKWARD_TOL``: it met another mode; a finer grid follows it). ``size``: the batch size
    of ``pairs.refine_pairs`` (shared with Level I: one compiled shape); ``n_cc``: the systems'
    last ``n_cc`` bearings are Level I's cross-coupling placeholders (scaled by 0 here, the
    same compiled function).
    """
    n_c = len(systems)
    top = float(speeds[-1])
    ratio = abs(float(np.asarray(systems[0].speed_ratios())[systems[0].shaft_index(shaft)]))
    picked = [top_modes(s, shaft, top, FOLLOW_FACTOR * n_modes) for s in systems]
    items = [(c, lam, phi) for c, p in enumerate(picked) for lam, phi in p]
    solver = solve.choose_solver(systems[0])
    n_s = speeds.size
    if not items:
        empty = np.full((n_c, 0, n_s), np.nan)
        return Track(shaft, ratio, speeds, empty, np.zeros((n_c, 0), bool)), []
    case = np.array([it[0] for it in items])
    lam = np.array([it[1] for it in items])
    phi = np.stack([it[2] for it in items])
    lams = np.full((len(items), n_s), np.nan + 0j)
    phis = np.zeros((len(items), n_s, systems[0].n_dof), complex)
    good = np.zeros((len(items), n_s), bool)
    alive = np.ones(len(items), bool)
    for i in range(n_s - 1, -1, -1):  # from the top down
        lam_i, phi_i, err = refine_pairs(
            stacked,
            case,
            np.full(case.size, speeds[i]),
            lam,
            phi,
            damped=False,
            solver=solver,
            size=max(size, case.size),
            n_cc=n_cc,
            scale=np.zeros(len(case)),
        )
        # a pair is followed while every step stays accurate: below its crossing it may meet
        # its backward twin (a double root at rest), which ends the track
        alive &= err <= BACKWARD_TOL
        good[:, i] = alive
        lams[:, i], phis[:, i] = lam_i, phi_i
        lam, phi = np.where(alive, lam_i, lam), np.where(alive[:, None], phi_i, phi)
    brackets, notes = [], []
    for k in range(len(items)):
        g = np.where(good[k], np.imag(lams[k]) - ratio * speeds, np.nan)
        idx = np.flatnonzero((g[:-1] > 0) & (g[1:] <= 0))
        if idx.size == 0:
            if not good[k, 0]:
                i = int(np.flatnonzero(~good[k])[-1])
                raise ValueError(
                    f"api617: following lateral mode {k} of shaft {shaft!r} (case {case[k]}) "
                    f"down from {top:.6g} rad/s failed at driver speed {speeds[i]:.6g} rad/s "
                    f"before it met the 1x line: it meets another mode there. Use a finer "
                    f"grid."
                )
            notes.append(
                f"case {case[k]}: a lateral mode of shaft {shaft!r} meets its 1x line below the "
                f"lowest analysed speed {speeds[0]:.6g} rad/s (driver)"
            )
            continue
        brackets.append((k, int(idx[-1])))
    crits = []
    if brackets:
        kk = np.array([b[0] for b in brackets])
        ii = np.array([b[1] for b in brackets])
        a, b = speeds[ii + 1], speeds[ii]  # from the upper end, where the guess comes from
        fa = np.imag(lams[kk, ii + 1]) - ratio * a
        fb = np.imag(lams[kk, ii]) - ratio * b
        guess_lam, guess_phi = lams[kk, ii + 1], phis[kk, ii + 1]

        def g(points, live):
            lz, _, err = refine_pairs(
                stacked,
                case[kk[live]],
                points,
                guess_lam[live],
                guess_phi[live],
                damped=False,
                solver=solver,
                size=max(size, case.size),
                n_cc=n_cc,
                scale=np.zeros(len(points)),
            )
            return np.imag(lz) - ratio * points, err

        roots, worst = illinois(g, a, b, fa, fb, XTOL)
        lz, pz, err = refine_pairs(
            stacked,
            case[kk],
            roots,
            guess_lam,
            guess_phi,
            damped=False,
            solver=solver,
            size=max(size, case.size),
            n_cc=n_cc,
            scale=np.zeros(len(kk)),
        )
        for t, k in enumerate(kk):
            c = int(case[k])
            phi_c = pz[t] / pz[t][np.argmax(np.abs(pz[t]))]
            fs = forward_share(systems[c], float(roots[t]), phi_c)
            if fs >= FORWARD_MIN:
                crits.append(
                    Critical(
                        c,
                        shaft,
                        0,
                        float(roots[t]),
                        ratio * float(roots[t]),
                        phi_c,
                        max(worst, float(err[t])),
                        fs,
                    )
                )
    freq = np.full((n_c, max(len(p) for p in picked), n_s), np.nan)
    valid = np.zeros(freq.shape[:2], bool)
    slot = np.zeros(n_c, int)
    for k in range(len(items)):
        c = int(case[k])
        freq[c, slot[c]] = np.where(good[k], np.imag(lams[k]), np.nan)
        valid[c, slot[c]] = True
        slot[c] += 1
    out = []
    for c in range(n_c):  # the n_modes lowest critical speeds of each case, numbered
        mine = sorted((x for x in crits if x.case == c), key=lambda x: x.speed)[:n_modes]
        out += [x._replace(mode=j) for j, x in enumerate(mine)]
    return Track(shaft, ratio, speeds, freq, valid, tuple(notes)), out
