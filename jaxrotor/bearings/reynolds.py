r"""The Reynolds equation of one pad (arc) at one operating point, and its cavitation.

Isoviscous, incompressible, laminar film between a journal of radius R spinning at ``speed``
(counter-clockwise, from x towards y) and an arc of the bearing from ``theta_0`` to
``theta_0 + extent`` (angles from the x axis, in the direction of rotation). With the
dimensionless film ``H = h / c`` (c the radial clearance), pressure ``P = p c^2 / (mu speed
R^2)``, axial coordinate ``Z = 2 z / L`` (-1..1) and time ``tau = speed t``::

    d/dtheta (H^3 dP/dtheta) + (D/L)^2 d/dZ (H^3 dP/dZ) = 6 dH/dtheta + 12 dH/dtau

Every rigid circular pad has a film of the form ``H = a0 + a1 cos(theta) + a2 sin(theta)``
(the plain journal: ``a = (1, -x/c, -y/c)``; a preloaded or tilted pad adds terms of the same
form), with ``dH/dtau = adot0 + adot1 cos(theta) + adot2 sin(theta)``; this module takes the
coefficients ``a`` and ``adot`` of ONE pad and is batched with ``vmap`` over pads and operating
points. Boundary conditions: P = 0 at both ends of the arc (axial grooves at ambient pressure;
a full 360-degree bearing is one arc of extent 2 pi with its groove line at ``theta_0``) and at
the bearing edges Z = +-1. The journal is aligned, so P is even in Z and only the half
0 <= Z <= 1 is solved (dP/dZ = 0 at Z = 0).

**Cavitation: the Reynolds (Swift-Stieber) condition as a complementarity problem.** Where the
film diverges the liquid cannot sustain sub-ambient pressure; the pressure field is the
solution of the linear complementarity problem (Christopherson 1941; Cryer 1971)::

    P >= 0,   w = A P - b >= 0,   P w = 0        (elementwise)

with ``A P = b`` the discretised Reynolds equation. This is the minimiser of the film's energy
over P >= 0, so it exists and is unique (A is a symmetric M-matrix), and at the free boundary
P = 0 and grad P = 0: the classical Reynolds condition. It is solved EXACTLY (to the rounding
of the linear solves) by the primal-dual active-set method, a semismooth Newton method on
``min(P, w / diag(A)) = 0`` (Hintermueller, Ito & Kunisch 2002, SIAM J. Optim. 13:865), which
for an M-matrix terminates after finitely many steps at the discrete solution; every step is
one structured solve of the grid operator with the cavitated nodes' rows and columns replaced
by identity rows (``jaxrotor.bearings._lines``: block-tridiagonal, one block per theta
station, O(n_theta n_z^3)). Why this and not the mass-conserving Jakobsson-Floberg-Olsson
(Elrod) model: (i) it is the condition of the published finite-length tables (Raimondi & Boyd
1958, Lund & Thomsen 1978, Someya 1989) and of ROSS; (ii) it tends to the short-bearing
(Ocvirk) pi-film as L/D -> 0 and to the Swift-Stieber long bearing as L/D -> infinity, both
checked in the tests; (iii) for a flooded plain journal it differs from the mass-conserving
model only at film reformation, which sits at the feed groove, and the JFO model needs the
feed's fill fraction, a datum a drawing does not give. The switchable reference
``cavitation="gumbel"`` is the half-Sommerfeld (Guembel) condition: the full-film solution
with its negative part dropped (not a solution of the Reynolds equation where it is cut).

**Derivatives.** With the cavitated set held fixed the pressure is a smooth function of the
film (``_lines.solve``'s custom JVP reuses the factorisation), and the set is constant under
infinitesimal changes except where a node sits exactly on the free boundary; there P = 0 and
w = 0, so P and the loads stay continuous and their derivatives jump by an amount that vanishes
with the mesh (the continuous free boundary contributes nothing to first order because P and
grad P vanish on it). Forward and reverse mode and higher derivatives all work.

**Discretisation** (node-centred finite volumes, ``n_theta`` intervals along the arc,
``n_z`` along the half length, uniform): face coefficients ``H^3`` from the exact film at
the face, the wedge term as the flux difference ``6 (H_{i+1/2} - H_{i-1/2})``, the squeeze
term at the node, and the loads by the trapezoidal rule on the nodes. Each piece is
second-order accurate, O(dtheta^2 + dZ^2), for a smooth pressure; the free boundary (where the
second derivative of P jumps) keeps the order near 2 with an oscillating component; the tests
measure the observed order and use Richardson estimates of the error.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
from jax import lax

from . import _lines

#: Cavitation models (``cavitation=``).
CAVITATION = ("reynolds", "gumbel")

#: Most active-set iterations of the complementarity solve (a step moves the free boundary by
#: any number of nodes; 8-15 steps are typical, a limit reached is reported, never hidden).
MAX_ACTIVE_SET_STEPS = 60


class PadSolution(NamedTuple):
    """The pressure of one pad and how its solve went.

    Attributes:
      theta: (n_theta + 1,) node angles (rad), the arc's ends included.
      z: (n_z + 1,) axial nodes Z = 2 z / L from the mid-plane (0) to the edge (1).
      pressure: (n_theta + 1, n_z + 1) dimensionless pressure P on the half bearing.
      loads: (3,) ``[int P, int P cos(theta), int P sin(theta)]`` over the WHOLE bearing,
        ``dtheta dZ`` with Z from -1 to 1.
      converged: whether the complementarity solve converged (always True for "gumbel").
      steps: active-set steps taken.
    """

    theta: jax.Array
    z: jax.Array
    pressure: jax.Array
    loads: jax.Array
    converged: jax.Array
    steps: jax.Array


def _operator(a, adot, theta_0, extent, kappa, n_theta: int, n_z: int):
    """The discretised Reynolds operator ``A`` (``_lines.Lines``) and right-hand side ``b``
    (n_theta - 1, n_z) on the interior theta stations and the axial nodes 0..n_z-1."""
    dth = extent / n_theta
    dz = 1.0 / n_z
    i = jnp.arange(1, n_theta, dtype=jnp.float64)  # interior stations
    th = theta_0 + i * dth
    faces = theta_0 + (jnp.arange(n_theta, dtype=jnp.float64) + 0.5) * dth

    def film(t):
        return a[0] + a[1] * jnp.cos(t) + a[2] * jnp.sin(t)

    H = film(th)
    Hf = film(faces)  # one value per face, shared by its two stations (exact symmetry)
    Hm, Hp = Hf[:-1], Hf[1:]
    Hm3, Hp3 = Hm**3, Hp**3
    Hdot = adot[0] + adot[1] * jnp.cos(th) + adot[2] * jnp.sin(th)
    # half cell at the symmetry plane Z = 0 (finite volume), so the operator stays symmetric
    wz = jnp.ones(n_z).at[0].set(0.5)
    cth = dz / dth
    cz = kappa * dth / dz
    lz = cz * H**3  # axial coupling of station i (H does not depend on Z)
    # axial part: tridiagonal, node n_z (the edge, P = 0) eliminated
    main_z = jnp.full(n_z, 2.0).at[0].set(1.0)
    Dz = jnp.diag(main_z) - jnp.diag(jnp.ones(n_z - 1), 1) - jnp.diag(jnp.ones(n_z - 1), -1)
    D = lz[:, None, None] * Dz[None] + ((Hm3 + Hp3) * cth)[:, None, None] * jnp.diag(wz)[None]
    l = -(Hm3 * cth)[:, None] * wz[None, :]
    u = -(Hp3 * cth)[:, None] * wz[None, :]
    source = 6.0 * (Hp - Hm) + 12.0 * dth * Hdot
    b = -(dz * source)[:, None] * wz[None, :]
    return _lines.Lines(D, l, u), b


def _active_set(A: _lines.Lines, b: jax.Array, keep0: jax.Array | None = None):
    """Primal-dual active-set solution of the LCP ``P >= 0, A P - b >= 0, P (A P - b) = 0``:
    returns (keep, converged, steps), ``keep`` the (n, m) 0/1 mask of the film region. The
    iteration starts from the film region ``keep0`` (default: no node cavitated, the full-film
    solve); for an M-matrix it converges from any start to the LCP's unique solution
    (Hintermueller, Ito & Kunisch 2002, sec. 3), so a start near it only saves steps."""
    d = A.diagonal()

    def cond(state):
        _, changed, k = state
        return changed & (k < MAX_ACTIVE_SET_STEPS)

    def body(state):
        keep, _, k = state
        Ak = A.restrict(keep)
        P = _lines.backward(Ak, *_lines.factor_forward(Ak, keep * b))
        w = A.matvec(P) - b
        new = (P > w / d).astype(b.dtype)
        return new, jnp.any(new != keep), k + 1

    # from the full film (no node cavitated), the first step is the full-film solve
    keep0 = jnp.ones_like(b) if keep0 is None else keep0
    keep, changed, steps = lax.while_loop(cond, body, (keep0, jnp.array(True), jnp.array(0)))
    return lax.stop_gradient(keep), ~changed, steps


def solve_pad(
    a: jax.Array,
    adot: jax.Array,
    theta_0: jax.Array,
    extent: jax.Array,
    kappa: jax.Array,
    *,
    n_theta: int,
    n_z: int,
    cavitation: str = "reynolds",
    film: jax.Array | None = None,
) -> PadSolution:
    """Pressure and loads of ONE pad (see the module docstring for the equations).

    Args:
      a: (3,) film coefficients, ``H = a0 + a1 cos(theta) + a2 sin(theta)`` (> 0 on the arc).
      adot: (3,) their rates ``dH/dtau`` (per radian of journal rotation).
      theta_0: the arc's leading edge (rad from x, in the direction of rotation).
      extent: the arc's angle (rad), up to 2 pi.
      kappa: ``(D/L)^2``.
      n_theta, n_z: intervals along the arc and along the half length (static).
      cavitation: "reynolds" (complementarity) or "gumbel" (half-Sommerfeld reference).
      film: optional (n_theta - 1, n_z) 0/1 start of the active-set iteration on the interior
        nodes (1: film, 0: cavitated), e.g. ``pressure[1:-1, :-1] > 0`` of a nearby solution;
        the result does not depend on it (the LCP's solution is unique), only the steps do.

    Example:
      One compiled program (called eagerly, each of its operations would compile on its own):

      >>> import jax, jax.numpy as jnp
      >>> from jaxrotor.bearings.reynolds import solve_pad
      >>> pad = jax.jit(solve_pad, static_argnames=("n_theta", "n_z", "cavitation"))
      >>> s = pad(jnp.array([1.0, -0.5, 0.0]), jnp.zeros(3), jnp.pi, 2 * jnp.pi, 1.0,
      ...         n_theta=72, n_z=8)
      >>> s.pressure.shape, bool(s.converged), bool(s.pressure.min() >= 0)
      ((73, 9), True, True)
    """
    A, b = _operator(a, adot, theta_0, extent, kappa, n_theta, n_z)
    if cavitation == "reynolds":
        keep, converged, steps = _active_set(
            jax.tree_util.tree_map(lax.stop_gradient, A),
            lax.stop_gradient(b),
            None if film is None else lax.stop_gradient(film),
        )
        P = _lines.solve(A.restrict(keep), keep * b)
    elif cavitation == "gumbel":
        P = jnp.maximum(_lines.solve(A, b), 0.0)
        converged, steps = jnp.array(True), jnp.array(0)
    else:
        raise ValueError(f"solve_pad: cavitation must be one of {CAVITATION}, got {cavitation!r}.")
    dth = extent / n_theta
    theta = theta_0 + dth * jnp.arange(n_theta + 1, dtype=jnp.float64)
    z = jnp.linspace(0.0, 1.0, n_z + 1)
    full = jnp.zeros((n_theta + 1, n_z + 1)).at[1:-1, :-1].set(P)
    # trapezoid on the nodes (P = 0 on the arc ends and the edge; half weight at Z = 0), times 2
    # for the whole length
    wz = jnp.ones(n_z).at[0].set(0.5) * (1.0 / n_z)
    th_in = theta[1:-1]
    g = jnp.stack([jnp.ones_like(th_in), jnp.cos(th_in), jnp.sin(th_in)])  # (3, n-1)
    loads = 2.0 * dth * jnp.einsum("ki,ij,j->k", g, P, wz)
    return PadSolution(theta, z, full, loads, converged, steps)
