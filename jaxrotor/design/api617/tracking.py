r"""Forward lateral modes followed over the speed range, and their undamped critical speeds,
for every bearing case in one compiled computation.

The API response analysis needs, per shaft, the undamped critical speeds of its forward
lateral modes up to ``response_span x trip`` and their mode shapes (to place the test
unbalance). ``jaxrotor.critical_speeds`` finds them with one host eigen-solve of the ``2n``
state matrix per grid speed; here one host eigen-solve per case at the top speed picks the
modes, and each is then followed down the speed grid by Newton refinement of its eigenpair
(``eigenpair``: one factorisation of ``Q(lambda)`` per Newton step with the system's solver,
``O(n b^2)`` on a shaft line), all modes of all bearing cases in one compiled call per step
(``pairs.refine_pairs``):

* the modes: at ``Omega_hi`` (the top of the range) the lateral modes with at least half of
  their lateral kinetic energy on the shaft and a natural frequency below the shaft's 1x line
  (``w_j(Omega_hi) < |r_s| Omega_hi``), lowest first: each of them crossed the 1x line below
  ``Omega_hi``. A crossing counts if the mode whirls forward there or is planar (forward share
  of the lateral kinetic energy at least ``FORWARD_MIN``): on anisotropic supports the
  horizontal and vertical modes both respond to unbalance, and the whirl of a branch changes
  along it, so it is judged at the crossing, not at ``Omega_hi``;
* following (``follow_modes``): each step refines the pair of the last accepted speed (lambda
  from the secant through the last two, ``O(h^2)``) and is accepted when the pair is accurate
  (backward error at most ``BACKWARD_TOL``), keeps its shape (MAC with the last shape at least
  ``MAC_SAME``) and is no other followed pair of its case. The three decide by margins that
  rounding does not reach (a converged pair ~1e-15 against 1e-10; a MAC above 0.99 along a
  branch, near 0 for another mode, against 0.9); where a step fails them it is halved and
  retried, down to ``MIN_STEP`` of the grid step, so a long step near another mode (a veering
  or a crossing) is followed on finer steps, and a result does not hang on which side of a
  threshold a rounding fell. A mode that still cannot be told from another one before its
  crossing (a double eigenvalue) is a ValueError; below its crossing its track just ends;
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
#: A step keeps a followed mode when the MAC of its new shape with the last one is at least
#: this. Along a branch the MAC is ``1 - O(h^2)`` (h the step; above 0.99 on the grids here);
#: a pair that jumped to another mode has the other mode's shape (MAC near 0: the planar modes
#: of anisotropic supports, forward and backward whirl, other bending shapes are near
#: orthogonal); the steps in between are halved until the MAC is clear of this.
MAC_SAME = 0.9
#: Two followed pairs of a case at one speed are one mode when their eigenvalues agree to this
#: (relative; ``~ n eps`` for one eigenvalue found twice, the gap between two modes for two)
#: and their shapes to ``MAC_SAME``.
SAME_EIGENVALUE = 1e-8
#: Smallest step (fraction of the grid step) to which a failing step is halved: 12 halvings.
MIN_STEP = 2.0**-12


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


def top_modes(
    system: System, shaft: str, speed: float, n_modes: int
) -> list[tuple[complex, np.ndarray]]:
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


def mac(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Modal assurance criterion ``|a^H b|^2 / (|a|^2 |b|^2)`` of the rows of ``a`` and ``b``:
    1 for the same shape (any complex scale), 0 for orthogonal ones."""
    num = np.abs(np.sum(np.conj(a) * b, axis=-1)) ** 2
    den = np.sum(np.abs(a) ** 2, axis=-1) * np.sum(np.abs(b) ** 2, axis=-1)
    return num / np.maximum(den, np.finfo(np.float64).tiny)


def _same_mode(case, speed, lam, phi) -> np.ndarray:
    """Items that converged to the pair of another item of the same case at the same speed
    (eigenvalues within ``SAME_EIGENVALUE`` relative and shapes with MAC >= ``MAC_SAME``): one of
    them left its branch."""
    n = len(case)
    out = np.zeros(n, bool)
    for a in range(n):
        for b in range(a + 1, n):
            if case[a] != case[b] or speed[a] != speed[b]:
                continue
            close = abs(lam[a] - lam[b]) <= SAME_EIGENVALUE * max(abs(lam[a]), abs(lam[b]))
            if close and mac(phi[a], phi[b]) >= MAC_SAME:
                out[a] = out[b] = True
    return out


class _Front(NamedTuple):
    """The followed pairs where they stand (one row per item)."""

    speed: np.ndarray  #: (n_items,) driver speed of the last accepted step
    lam: np.ndarray
    phi: np.ndarray  #: (n_items, n_dof)
    prev_speed: np.ndarray  #: the accepted step before (NaN: none), for the predictor
    prev_lam: np.ndarray


def _predict(front: _Front, idx: np.ndarray, trial: np.ndarray) -> np.ndarray:
    """The secant predictor of lambda at ``trial`` from the last two accepted steps (the last
    one where there is no earlier step): error ``O(h^2)`` instead of ``O(h)`` for the step."""
    s1, l1 = front.speed[idx], front.lam[idx]
    s0, l0 = front.prev_speed[idx], front.prev_lam[idx]
    have = np.isfinite(s0) & (s0 != s1)
    slope = np.where(have, (l1 - l0) / np.where(have, s1 - s0, 1.0), 0.0)
    return l1 + slope * (trial - s1)


def follow_modes(
    systems: list[System],
    stacked: System,
    shaft: str,
    speeds: np.ndarray,
    n_modes: int,
    size: int = 0,
    n_cc: int = 0,
    picked: list | None = None,
) -> tuple[Track, list[Critical]]:
    """Follow each case's lateral modes of ``shaft`` down the ascending driver-speed grid
    ``speeds`` (module docstring) and refine their undamped critical speeds.

    A step to the next speed is accepted when the refined pair is accurate (backward error at
    most ``BACKWARD_TOL``), keeps its shape (MAC with the previous step's at least
    ``MAC_SAME``) and is not another followed pair of its case; otherwise the step is halved
    (down to ``MIN_STEP`` of the grid step) and retried from the last accepted pair, and the
    next one doubles again. A mode that cannot be followed with the smallest step before it
    meets its 1x line meets another mode there (a double eigenvalue): ValueError naming the
    mode, the case and the speed. Below its crossing the track only feeds the Campbell
    diagram: it ends there instead.

    ``systems``: the case systems; ``stacked``: the same as one pytree (``cases.stack_cases``).
    ``size``: the batch size of ``pairs.refine_pairs`` (shared with Level I: one compiled
    shape); ``n_cc``: the systems' last ``n_cc`` bearings are Level I's cross-coupling
    placeholders (scaled by 0 here, the same compiled function). ``picked``: per case, the
    ``[(lambda, phi)]`` to follow (default ``top_modes`` at the top speed).
    """
    n_c = len(systems)
    top = float(speeds[-1])
    ratio = abs(float(np.asarray(systems[0].speed_ratios())[systems[0].shaft_index(shaft)]))
    if picked is None:
        picked = [top_modes(s, shaft, top, FOLLOW_FACTOR * n_modes) for s in systems]
    items = [(c, lam, phi) for c, p in enumerate(picked) for lam, phi in p]
    solver = solve.choose_solver(systems[0])
    n_s = speeds.size
    if not items:
        empty = np.full((n_c, 0, n_s), np.nan)
        return Track(shaft, ratio, speeds, empty, np.zeros((n_c, 0), bool)), []
    case = np.array([it[0] for it in items])
    n_k = case.size
    batch = max(size, n_k)

    def refine(idx, at, lam0, phi0):
        return refine_pairs(
            stacked,
            case[idx],
            at,
            lam0,
            phi0,
            damped=False,
            solver=solver,
            size=batch,
            n_cc=n_cc,
            scale=np.zeros(len(idx)),
        )

    front = _Front(
        np.full(n_k, top),
        np.array([it[1] for it in items], dtype=complex),
        np.stack([it[2] for it in items]).astype(complex),
        np.full(n_k, np.nan),
        np.full(n_k, np.nan + 0j),
    )
    lams = np.full((n_k, n_s), np.nan + 0j)
    good = np.zeros((n_k, n_s), bool)
    alive = np.ones(n_k, bool)
    # the first step from the top down where Im(lambda) rises above the 1x line: (upper
    # speed, lower speed, lambda and phi at the upper end, lambda at the lower end)
    bracket: list = [None] * n_k
    steps = np.diff(speeds)
    for i in range(n_s - 1, -1, -1):
        target = speeds[i]
        h_grid = float(steps[i]) if i < n_s - 1 else float(steps[-1]) if n_s > 1 else top
        h_min = MIN_STEP * h_grid
        trial = np.full(n_k, target)
        todo = alive.copy()
        while np.any(todo):
            idx = np.flatnonzero(todo)
            at = trial[idx]
            lz, pz, err = refine(idx, at, _predict(front, idx, at), front.phi[idx])
            ok = (err <= BACKWARD_TOL) & (mac(pz, front.phi[idx]) >= MAC_SAME)
            ok &= ~_same_mode(case[idx], at, lz, pz)
            for t, k in enumerate(idx):
                h = front.speed[k] - at[t]
                if ok[t]:
                    g_hi = np.imag(front.lam[k]) - ratio * front.speed[k]
                    g_lo = np.imag(lz[t]) - ratio * at[t]
                    if bracket[k] is None and g_lo > 0 >= g_hi:
                        bracket[k] = (
                            front.speed[k],
                            at[t],
                            front.lam[k],
                            front.phi[k].copy(),
                            lz[t],
                        )
                    front.prev_speed[k], front.prev_lam[k] = front.speed[k], front.lam[k]
                    front.speed[k], front.lam[k], front.phi[k] = at[t], lz[t], pz[t]
                    if at[t] == target:
                        lams[k, i], good[k, i], todo[k] = lz[t], True, False
                    else:  # the step worked: try twice as far (at most to the grid point)
                        trial[k] = max(target, at[t] - 2.0 * h)
                elif h > 2.0 * h_min:
                    trial[k] = front.speed[k] - 0.5 * h
                elif bracket[k] is None and h_grid > 0:
                    raise ValueError(
                        f"api617: following lateral mode {k} of shaft {shaft!r} (case "
                        f"{case[k]}) down from {top:.6g} rad/s: at driver speed "
                        f"{front.speed[k]:.6g} rad/s it cannot be told from another mode (a step "
                        f"of {h:.3g} rad/s gives backward error {err[t]:.3g}, MAC "
                        f"{mac(pz[t], front.phi[k]):.3g} with the previous shape): two modes meet "
                        f"there (a double eigenvalue) above the speed where this one meets its 1x "
                        f"line. Separate them (e.g. bearings that differ between the planes)."
                    )
                else:  # below its crossing: the track ends (its critical speed is bracketed)
                    alive[k] = todo[k] = False
    notes, live = [], []
    for k in range(n_k):
        if bracket[k] is None:
            notes.append(
                f"case {case[k]}: a lateral mode of shaft {shaft!r} meets its 1x line below the "
                f"lowest analysed speed {speeds[0]:.6g} rad/s (driver)"
            )
        else:
            live.append(k)
    crits = []
    if live:
        kk = np.array(live)
        a = np.array([bracket[k][0] for k in kk])  # the upper end, where the guess comes from
        b = np.array([bracket[k][1] for k in kk])
        guess_lam = np.array([bracket[k][2] for k in kk])
        guess_phi = np.stack([bracket[k][3] for k in kk])
        fa = np.imag(guess_lam) - ratio * a
        fb = np.imag(np.array([bracket[k][4] for k in kk])) - ratio * b

        def accurate(lz, pz, err, live_):
            # a pair off its branch (shape unlike the guess) must not steer the iteration
            return np.where(mac(pz, guess_phi[live_]) >= MAC_SAME, err, np.inf)

        def g(points, live_):
            lz, pz, err = refine(kk[live_], points, guess_lam[live_], guess_phi[live_])
            return np.imag(lz) - ratio * points, accurate(lz, pz, err, live_)

        roots, worst = illinois(g, a, b, fa, fb, XTOL)
        lz, pz, err = refine(kk, roots, guess_lam, guess_phi)
        err = accurate(lz, pz, err, np.arange(kk.size))
        for t, k in enumerate(kk):
            c = int(case[k])
            bad = max(worst, float(err[t]))
            if not bad <= BACKWARD_TOL:
                raise ValueError(
                    f"api617: the critical speed of lateral mode {k} of shaft {shaft!r} (case "
                    f"{c}) near {roots[t]:.6g} rad/s left the mode's branch while it was refined "
                    f"(backward error or shape change {bad:.3g}): another mode meets it there."
                )
            phi_c = pz[t] / pz[t][np.argmax(np.abs(pz[t]))]
            fs = forward_share(systems[c], float(roots[t]), phi_c)
            if fs >= FORWARD_MIN:
                crits.append(
                    Critical(c, shaft, 0, float(roots[t]), ratio * float(roots[t]), phi_c, bad, fs)
                )
    freq = np.full((n_c, max(len(p) for p in picked), n_s), np.nan)
    valid = np.zeros(freq.shape[:2], bool)
    slot = np.zeros(n_c, int)
    for k in range(n_k):
        c = int(case[k])
        freq[c, slot[c]] = np.where(good[k], np.imag(lams[k]), np.nan)
        valid[c, slot[c]] = True
        slot[c] += 1
    out = []
    for c in range(n_c):  # the n_modes lowest critical speeds of each case, numbered
        mine = sorted((x for x in crits if x.case == c), key=lambda x: x.speed)[:n_modes]
        out += [x._replace(mode=j) for j, x in enumerate(mine)]
    return Track(shaft, ratio, speeds, freq, valid, tuple(notes)), out
