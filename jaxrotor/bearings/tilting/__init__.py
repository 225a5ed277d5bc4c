r"""Tilting-pad journal bearings: pad tilt and journal equilibrium, the full journal + pad-tilt
stiffness and damping, and the coefficients condensed at any excitation frequency.

Frame and conventions as in ``jaxrotor.bearings.journal``: x, y fixed in the bearing, the
journal spins counter-clockwise (from x towards y) at ``speed`` > 0, angles from x in the
direction of rotation, ``K = -dF/dq``, ``C = -dF/dqdot``.

**Geometry.** ``n_pads`` identical pads, evenly spaced: pad k has its pivot at
``phi_k = pivot_angle + 2 pi k / n_pads`` and spans ``pad_arc`` from its leading edge
``phi_k - offset pad_arc`` (``offset``: the fraction of the arc ahead of the pivot, 0.5 for a
centrally pivoted pad). A pad's surface has the radius ``R + c_p`` with the pad clearance
``c_p = c / (1 - m)`` (``c`` the assembled, bearing clearance: the film at the pivot with the
journal centred and the pad untilted; ``m = 1 - c / c_p`` the preload, ``0 <= m < 1``), so the
pad's centre of curvature sits ``m c_p = (c_p - c)`` from the bearing centre, away from the pad.
Whether the load acts on a pad or between two follows from the pivots and the load direction
(``TiltingPad.load_arrangement``).

**Tilt kinematics.** A pad rotates by the angle ``alpha_k`` (rad, counter-clockwise) about its
pivot, which lies on the pad's back at the radius ``r_p = R + c_p + t`` from its centre of
curvature (``t = pad_thickness``). Rotating a circular arc about a point moves its centre of
curvature by ``r_p alpha`` along ``-e_perp = -(-sin phi, cos phi)`` (to first order; the second
order ``r_p alpha^2 / 2 ~ c (c / R)`` is of the order the thin-film model neglects), so the
film of pad k, with ``H = h / c`` and the journal centre ``(X, Y) = (x, y) / c``, is::

    H_k(theta) = 1 / (1 - m) - r_k . (cos theta, sin theta),
    r_k = (X, Y) + m / (1 - m) e_phi + delta_k e_perp,     delta_k = r_p alpha_k / c

the form ``a0 + a1 cos + a2 sin`` that ``jaxrotor.bearings.reynolds`` solves (ONE pad per
solve, ``vmap``-ed over the pads); the rates ``d r_k / d tau`` give its squeeze term. The film
force of pad k on the journal acts through the pad's centre of curvature (pressure is normal to
the arc; shear is O(c/R) smaller and neglected, as in the Reynolds equation), so its moment
about the pivot on the pad is ``M_k = r_p F_k . e_perp``: the pad is in equilibrium when its
force passes through the pivot.

**Equilibrium.** For a static ``load`` W on the journal the equilibrium is the root of the
2 + n_pads equations ``sum_k F_k + W = 0``, ``F_k . e_perp_k = 0`` in ``(X, Y, delta_1..delta_n)``
(all in units of c), differentiated implicitly by ``jax.lax.custom_root`` (the Jacobian is
exact: per pad ``jax.jacfwd`` with respect to ``r_k``; the tilt enters only through ``r_k``). It
is found by Newton's method on the journal position with every pad at its own tilt equilibrium
at each iterate (``pad_tilt``, ``newton_tilting``): a pad's equilibrium force passes through its
pivot and grows with the journal's approach, so the journal's equations are the gradient of a
convex potential, which a line search can follow from any start. A pad can be **unloaded**:
with no tilt equilibrium on its range (a centrally pivoted pad the journal has moved away from
has its centre of pressure behind the pivot for every tilt) it swings open and carries nothing;
it then contributes no force and no stiffness (``TiltingEquilibrium.loaded``). ``pinned=True``
holds every pad at zero tilt: a fixed-geometry (preloaded multi-lobe) bearing with the same
pads, solved by Newton's method on the journal position alone.

**Coefficients.** With the generalized coordinates ``q = (x, y, alpha_1..alpha_n)`` (m, rad)
and forces ``(F_x, F_y, M_1..M_n)`` (N, N m), the full stiffness and damping are the exact
Jacobians at the equilibrium::

    K_full = -d(F, M)/dq = -(S / c) sum_k J_k^T A_k J_k,   C_full = -(S / (c speed)) sum_k
    J_k^T B_k J_k,     J_k = [I_2, r_p e_perp_k e_k^T]   (2 x (2 + n); r_k = J_k q / c)

with ``S = mu speed R L (R/c)^2``, ``A_k``, ``B_k`` the Jacobians of pad k's dimensionless force
with respect to ``r_k`` and its rate (``jax.jacfwd``). For harmonic motion ``q e^{i w t}`` the
pads (pad inertia ``I_p`` about the pivot, default 0) obey ``I_p alphadd = M``, so the dynamic
stiffness is ``Z(w) = K_full + i w C_full - w^2 diag(0, 0, I_p, .., I_p)``; partitioned into the
journal DOFs j = (x, y) and the pad DOFs p, the pad rotations are condensed out::

    Z_red(w) = Z_jj - Z_jp Z_pp^-1 Z_pj = Z_jj - sum_k Z_jk Z_kj / Z_kk    (Z_pp is diagonal:
    K(w) = Re Z_red(w),   C(w) = Im Z_red(w) / w                           pads couple only
                                                                           through the journal)

the frequency-dependent 2 x 2 coefficients (``frequency_coefficients``); the synchronous ones
(w = speed) are ``coefficients``' K and C. With ``I_p = 0`` each pad's condensed ``Z`` is
``z_k(w) e_phi e_phi^T`` (its force passes through the pivot at every instant), so K(w) and C(w)
are symmetric: a tilting-pad bearing without pad inertia has no skew-symmetric (destabilising)
cross-coupling, checked in the tests.

ROSS's ``TiltingPad`` solves the same thin-film equations written on the pad surface (radius
``R + c_p``) with the journal's surface speed: this module's on a journal of radius ``R + c_p``
turning at ``speed R / (R + c_p)``, an O(c_p/R) difference (``tests/test_bearings_ross.py``).
"""

from __future__ import annotations

from ._coefficients import coefficients as coefficients
from ._coefficients import condense as condense
from ._coefficients import film_force as film_force
from ._coefficients import frequency_coefficients as frequency_coefficients
from ._coefficients import operating_point as operating_point
from ._equilibrium import NEWTON_MAX_STEPS as NEWTON_MAX_STEPS
from ._equilibrium import NEWTON_STEP_TOL as NEWTON_STEP_TOL
from ._geometry import TiltingEquilibrium as TiltingEquilibrium
from ._geometry import TiltingPad as TiltingPad
from ._static import equilibrium_start as equilibrium_start
from ._static import static_film_force as static_film_force
