r"""API 617 Level I stability: the first forward mode's log decrement against the applied
cross-coupling, ``Q_A``, ``Q_0`` and the screening criteria, for every bearing case at once.

Procedure (API 617 7th ed. 2.6.5, API 684 SP6.8.5; constants in ``jaxrotor.standards``):

1. ``q_A`` of each impeller stage from its power, diameter, restrictive width and density
   ratio at the maximum continuous speed (``standards.api617_cross_coupling``, on the stage
   shaft's own speed); ``Q_A = sum q_A``.
2. Cross-coupling ``Q`` is applied as a stiffness ``K_Q = Q [[0, 1], [-1, 0]]`` on ``(u, v)``
   (``kxy = Q``, ``kyx = -Q``, the force ``f = -K_Q q`` pushes a forward-whirling orbit along its
   whirl: destabilising; the sign is flipped on a shaft spinning about -Z), either at every
   stage node with the stage's share ``Q q_i / Q_A`` (``placement="stages"``) or all at the node
   nearest the middle of the bearing span (``"midspan"``).
3. At the MCS, the first forward lateral mode of the stage shaft (the lowest mode with forward
   whirl, torsional share below 1/2 and at least half of its lateral kinetic energy on that
   shaft) is found by the host eigen-solve at ``Q = 0`` and followed as ``Q`` goes from 0 to
   ``API_LEVEL1_Q_SPAN Q_A`` (10 Q_A) on a grid: each step refines the pair of the previous
   step by Newton's method (``eigenpair``), so the SAME mode is followed through crossings of
   other modes (a frequency-ordered pick, as ROSS's ``run_level1``, can jump between modes).
   Every bearing case goes through the same compiled refinement (``pairs.refine_pairs``), one
   batched call per grid step.
4. ``Q_0`` (zero log decrement): the sign change of ``Re(lambda)`` on the grid (extended beyond
   10 Q_A, doubling, up to ``Q0_LIMIT`` Q_A, while any case is still stable there) is refined
   by the Illinois method on ``Re lambda(Q) = 0`` to ``1e-12`` relative in Q
   (``tracking.XTOL``).
5. The critical speed ratio ``CSR = MCS / N_1`` with ``N_1`` the first critical speed on rigid
   (pinned) supports (``ucs.pinned_frequencies``), and the screening
   (``standards.level1_screening``).
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp
import numpy as np

from ... import dofs, solve
from ...analysis.modal import modal
from ...assembly import assemble
from ...model.components import Bearing
from ...model.system import System
from .. import standards
from . import ucs
from .cases import stack_cases
from .eigenpair import BACKWARD_TOL, log_decrement
from .pairs import refine_pairs
from .roots import illinois
from .spec import Api617Spec
from .tracking import XTOL

#: Steps of the cross-coupling grid from 0 to 10 Q_A (so Q_A is a grid point: step Q_A / 2).
N_Q = 21
#: The grid is extended (doubling) until the log decrement changes sign or Q reaches this
#: multiple of Q_A; beyond it Q_0 is reported as "above".
Q0_LIMIT = 160.0


class LevelI(NamedTuple):
    """Level I result of one bearing case (SI; ``q`` and ``log_dec`` on the grid)."""

    case: str
    shaft: str
    speed: float  #: MCS of the stage shaft (rad/s)
    stage_q: np.ndarray  #: q_A of each stage (N/m)
    q_a: float  #: Q_A = sum (N/m)
    q: np.ndarray  #: applied cross-coupling grid (N/m)
    log_dec: np.ndarray  #: first forward mode's log decrement on the grid
    frequency: np.ndarray  #: its damped natural frequency on the grid (rad/s)
    log_dec_0: float  #: at Q = 0
    log_dec_a: float  #: at Q = Q_A
    q0: float  #: zero log decrement (N/m); inf if none below Q0_LIMIT Q_A
    csr: float  #: MCS / first critical speed on rigid supports
    first_critical_rigid: float  #: rad/s (stage shaft speed)
    screening: standards.LevelIScreening
    backward_error: float  #: largest backward error of the followed pairs
    pair_a: tuple = ()  #: (lambda, phi) of the followed mode at Q = Q_A (global DOFs)

    @property
    def ratio(self) -> float:
        """Q_0 / Q_A."""
        return self.q0 / self.q_a


def stage_shaft(system: System, spec: Api617Spec) -> str:
    """The shaft that carries the stages (one; ValueError if the stages are on several)."""
    shafts = sorted({s.shaft for s in spec.stages})
    if len(shafts) != 1:
        raise ValueError(
            f"api617 Level I: the stages are on shafts {shafts}; give the stages of one shaft "
            f"(the Level I analysis follows that shaft's first forward mode)."
        )
    system.shaft_index(shafts[0])
    return shafts[0]


def stage_cross_coupling(system: System, spec: Api617Spec) -> np.ndarray:
    """``q_A`` (N/m) of each stage at the MCS of its shaft."""
    ratios = np.abs(np.asarray(system.speed_ratios()))
    out = []
    for s in spec.stages:
        speed = spec.max_speed * ratios[system.shaft_index(s.shaft)]
        q = standards.api617_cross_coupling(
            s.power, speed, s.diameter, s.width, s.density_ratio, machine=spec.machine
        )
        out.append(float(q))
    return np.array(out)


def midspan_node(system: System, shaft: str) -> int:
    """The node nearest the middle of the shaft's support-bearing span."""
    x = system.shafts[system.shaft_index(shaft)].node_positions()
    nodes = [system.bearings[i].node for i in ucs.default_supports(system, shaft)]
    mid = 0.5 * (x[min(nodes)] + x[max(nodes)])
    return int(np.argmin(np.abs(x - mid)))


def cross_coupling_bearings(system: System, spec: Api617Spec, stage_q: np.ndarray) -> list:
    """The applied cross-coupling at ``Q = Q_A`` as bearings (module docstring, step 2):
    ``kxy = sigma q``, ``kyx = -sigma q`` at each stage node (or the total at mid-span)."""
    if spec.placement == "midspan":
        shaft = stage_shaft(system, spec)
        where = [(shaft, midspan_node(system, shaft), float(np.sum(stage_q)))]
    else:
        where = [(s.shaft, s.node, float(q)) for s, q in zip(spec.stages, stage_q, strict=True)]
    out = []
    for shaft, node, q in where:
        sigma = system.topology.spin[system.shaft_index(shaft)]
        out.append(Bearing(shaft, node, kxy=sigma * q, kyx=-sigma * q))
    return out


def first_forward_mode(system: System, speed: float, shaft: str) -> tuple[complex, np.ndarray]:
    """``(lambda, phi)`` of the lowest forward lateral mode of ``shaft`` at ``speed`` (module
    docstring, step 3), from the host eigen-solve; ValueError if there is none."""
    modes = modal(system, speed)
    lo = system.topology.offsets[system.shaft_index(shaft)]
    hi = lo + dofs.PER_NODE * system.shaft_nodes(shaft)
    M = np.asarray(assemble(system, speed).M)
    lateral = ~dofs.mask("torsional", system.n_dof)
    own = np.zeros(system.n_dof, bool)
    own[lo:hi] = True
    for j in range(modes.eigenvalues.size):
        phi = modes.shapes[:, j]
        e = np.real(np.conj(phi) * (M @ phi))
        lat = e[lateral].sum()
        share = e[lateral & own].sum() / lat if lat > 0 else 0.0
        if modes.whirl[j] == 1 and modes.torsional_share[j] < 0.5 and share >= 0.5:
            return complex(modes.eigenvalues[j]), phi
    raise ValueError(
        f"api617 Level I: no forward lateral mode of shaft {shaft!r} at {speed:.6g} rad/s."
    )


class Prepared(NamedTuple):
    """The case systems with the applied cross-coupling appended as bearings (the last
    ``n_cc``): ``zero`` with their coefficients 0 (the plain systems, with the structure of
    ``at_qa``), ``at_qa`` at ``Q = Q_A``. Every analysis of ``api617`` uses these structures,
    so that each compiled function compiles once."""

    zero: list
    at_qa: list
    n_cc: int
    stage_q: np.ndarray


def prepare(systems: list[System], spec: Api617Spec) -> Prepared:
    """``Prepared`` for the case systems (no stages: the systems themselves, ``n_cc = 0``)."""
    if not spec.stages:
        return Prepared(list(systems), list(systems), 0, np.zeros(0))
    stage_q = stage_cross_coupling(systems[0], spec)
    extra = cross_coupling_bearings(systems[0], spec, stage_q)
    zeros = [Bearing(b.shaft, b.node) for b in extra]
    zero = [s.replace_components({"bearing": (*s.bearings, *zeros)}) for s in systems]
    at_qa = [s.replace_components({"bearing": (*s.bearings, *extra)}) for s in systems]
    return Prepared(zero, at_qa, len(extra), stage_q)


def level1(
    systems: list[System], spec: Api617Spec, prepared: Prepared | None = None, size: int = 0
) -> list[LevelI]:
    """Level I results of every bearing case (``cases.case_systems``), ``spec.case_names``
    order (``prepared``: ``prepare(systems, spec)`` if already made; ``size``: the batch size
    of ``pairs.refine_pairs``, shared with the mode tracking). ValueError if ``spec`` has no
    stages."""
    if not spec.stages:
        raise ValueError("api617 Level I: no impeller stages given ([[api617_stage]]).")
    prepared = prepare(systems, spec) if prepared is None else prepared
    system = systems[0]
    shaft = stage_shaft(system, spec)
    ratio = abs(float(np.asarray(system.speed_ratios())[system.shaft_index(shaft)]))
    stage_q = prepared.stage_q
    q_a = float(np.sum(stage_q))
    stacked = stack_cases(prepared.at_qa)
    n_cc, n_c = prepared.n_cc, len(systems)
    solver = solve.choose_solver(prepared.at_qa[0])
    speed = spec.max_speed
    guesses = [first_forward_mode(s, speed, shaft) for s in prepared.zero]
    lam = np.array([g[0] for g in guesses])
    phi = np.stack([g[1] for g in guesses])
    case = np.arange(n_c)
    speeds = np.full(n_c, speed)

    def refine(cases, q, lam, phi):
        return refine_pairs(
            stacked,
            cases,
            speeds[cases],
            lam,
            phi,
            damped=True,
            solver=solver,
            scale=np.asarray(q) / q_a,
            n_cc=n_cc,
            size=max(size, n_c),
        )

    grid = list(np.linspace(0.0, standards.API_LEVEL1_Q_SPAN * q_a, N_Q))
    lams, phis, errs = [], [], []
    k = 0
    while True:  # the grid, then doubling beyond 10 Q_A while any case is still stable
        lam, phi, err = refine(case, np.full(n_c, grid[k]), lam, phi)
        lams.append(lam)
        phis.append(phi)
        errs.append(err)
        k += 1
        if k == len(grid):
            if np.all(np.real(lam) >= 0) or grid[-1] >= Q0_LIMIT * q_a:
                break
            grid += list(np.linspace(grid[-1], 2 * grid[-1], N_Q)[1:])
    qs = np.array(grid)
    lams, errs = np.array(lams).T, np.array(errs).T  # (n_c, n_q)
    # Q0: the first sign change of Re(lambda) on the grid, refined by Illinois
    q0 = np.full(n_c, np.inf)
    worst = errs.max(axis=1)
    brackets = []
    for c in range(n_c):
        re = np.real(lams[c])
        if re[0] >= 0:
            q0[c] = 0.0
            continue
        up = np.flatnonzero(re >= 0)
        if up.size:
            brackets.append((c, int(up[0])))
    if brackets:
        cc = np.array([b[0] for b in brackets])
        ii = np.array([b[1] for b in brackets])
        g_lam = lams[cc, ii - 1]
        g_phi = np.stack([phis[i - 1][c] for c, i in zip(cc, ii, strict=True)])

        def g(points, live):
            lz, _, err = refine(cc[live], points, g_lam[live], g_phi[live])
            return np.real(lz), err

        roots, w = illinois(
            g, qs[ii - 1], qs[ii], np.real(lams[cc, ii - 1]), np.real(lams[cc, ii]), XTOL
        )
        q0[cc] = roots
        worst[cc] = np.maximum(worst[cc], w)
    plane = ucs.plane_problem(system, shaft, ucs.default_supports(system, shaft))
    n1 = float(ucs.pinned_frequencies(plane, 1)[0])
    csr = ratio * speed / n1
    out = []
    for c, name in enumerate(spec.case_names):
        if not worst[c] <= BACKWARD_TOL:
            raise ValueError(
                f"api617 Level I, case {name!r}: following the first forward mode failed "
                f"(backward error {worst[c]:.3g} > {BACKWARD_TOL}); the mode may meet another "
                f"one (a double eigenvalue) as the cross-coupling grows."
            )
        delta = np.asarray(log_decrement(jnp.asarray(lams[c])))
        delta_a = float(delta[2])  # qs[2] = Q_A (step Q_A / 2)
        screening = standards.level1_screening(
            delta_a, float(q0[c]) / q_a, csr, spec.mean_gas_density, machine=spec.machine
        )
        out.append(
            LevelI(
                case=name,
                shaft=shaft,
                speed=ratio * speed,
                stage_q=stage_q,
                q_a=q_a,
                q=qs,
                log_dec=delta,
                frequency=np.imag(lams[c]),
                log_dec_0=float(delta[0]),
                log_dec_a=delta_a,
                q0=float(q0[c]),
                csr=csr,
                first_critical_rigid=n1,
                screening=screening,
                backward_error=float(worst[c]),
                pair_a=(complex(lams[c][2]), phis[2][c]),
            )
        )
    return out
