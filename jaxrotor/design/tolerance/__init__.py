r"""Unbalance tolerance: the largest residual unbalance per correction plane such that, for ANY
unbalance angles, every probe stays within its vibration limit over the whole speed range.

**Worst case over the angles, in closed form.** Plane j (on shaft s_j, spin sign sigma_j) carries
an unbalance of magnitude U_j >= 0 at an unknown angle alpha_j. The response is linear in the
unbalances and a plane only excites the harmonic of its own shaft, w_j = |r_{s_j}| Omega
(:mod:`jaxrotor.analysis.harmonic`). With ``Z_j`` (complex 2-vector, m per kg m) the response of a
probe
node to plane j at unit magnitude and angle 0, an angle alpha_j multiplies it by
``e^{i sigma_j alpha_j}``, so the node moves as::

    q(t) = sum_j U_j Re(e^{i (sigma_j alpha_j + w_j t)} Z_j).

For a unit vector ``u = (cos phi, sin phi)`` each term of ``u.q(t)`` is at most its modulus::

    u.q(t) = sum_j U_j Re(e^{i(...)} u^T Z_j) <= sum_j U_j |u^T Z_j| = sum_j U_j h_j(phi),

with ``h_j(phi) = |u^T Z_j| = |M_j^T u|`` the support function of plane j's unit orbit ellipse
(``M_j = [Re Z_j, -Im Z_j]``, notes 3.1). Equality holds at t = 0 for the angles
``alpha_j = -sigma_j arg(u^T Z_j)``: every plane has its own angle, so all the phases can be
aligned at once — planes on the same shaft (same harmonic) add in phase, planes on different
shafts are aligned at t = 0 whatever the speed ratio (rational or not; no torus argument is
needed). Since ``|q| = max_u u.q``, swapping the suprema gives the worst-case maximum radius::

    R*(U) = sup_{alpha, t} |q(t)| = max_{phi in [0, pi)} sum_j U_j h_j(phi)

(pi-periodic because ``h_j(phi + pi) = h_j(phi)``). It is
:func:`jaxrotor.analysis.orbits.max_radius_multi`
of the stacked matrices ``U_j M_j`` (exact, 1-D). A radial probe at a fixed angle phi_p reads at
most ``sum_j U_j h_j(phi_p)`` and at least its negative, so its worst-case peak-to-peak is
``2 sum_j U_j h_j(phi_p)``: exact when the planes share one frequency, and the supremum over
time when the shaft frequencies are incommensurate (otherwise an upper bound, notes 3.2).
With no probe angle the limit is applied to ``2 R*`` (every probe orientation; the convention of
``Response.peak_to_peak``). The tests check that random angles never exceed the bound (Monte
Carlo) and that the angles of :func:`worst_case_angles` attain it in a full response solve.

**The optimisation.** For every phi the worst case is linear in U, so the admissible set
``{U >= 0 : 2 sum_j U_j h_pj(Omega, phi) <= L_p for all speeds, probes, phi}`` is convex and
down-closed (an intersection of half-spaces with non-negative coefficients). Two answers:

* ``method="proportional"`` (default): ``U = s w`` for given weights w (default: each plane's own
  single-plane allowance, so every plane gets the same fraction of it). The largest s is the closed
  form ``s* = min_{Omega, p} L_p / worst_pp(w)`` (:func:`scale_factor`, exact, differentiable).
  This is also the max-min fair answer ``max min_j U_j / w_j`` (the set is down-closed).
* ``method="lp"``: maximise ``c.U`` (default ``c_j = 1/w_j``) subject to ``minimum <= U`` and
  the constraints, by a small exact simplex (Bland's rule; no scipy at run time). Probe angles,
  if given, give the rows exactly. For any direction the semi-infinite family is handled by a
  grid of ``n_phi`` directions plus cutting planes: the support function of the centrally
  symmetric attainable set obeys ``F(phi) >= F(phi*) cos(phi - phi*)`` (``F(phi) >= u(phi).x*``
  with ``x*`` the farthest point), so the grid solution exceeds the exact limit by at most the
  factor ``1/cos(pi/(2 n_phi))`` (3.0e-4 for n_phi = 64); rows at the exact worst directions of
  the violated (speed, probe) pairs are then added until the exact worst case is within 1e-10
  of the limits, and the result is scaled by the exact :func:`scale_factor` (feasible exactly).

The speed range is sampled: resolve the resonance peaks with the grid (the worst case between
grid speeds is not checked).

References: physics notes sections 3.1 and 4; API 617 / 684 (A1 limit, 4W/N) and ISO 21940-11
through :mod:`jaxrotor.design.standards`.
Submodules (one concept each; every public name is re-exported here):

* :mod:`.influence`: ``Plane``, ``Influence``, :func:`influence_coefficients` (the unit
  responses);
* :mod:`.worst_case`: :func:`superpose`, :func:`worst_case_peak_to_peak`, :func:`scale_factor`,
  :func:`worst_case_angles` (the closed form above);
* :mod:`.allocation`: :func:`single_plane_limits`, :func:`permissible_unbalance`, ``Tolerance``
  (proportional and LP; the simplex is :mod:`.simplex`, input checks :mod:`.checks`);
* :mod:`.from_model`: :func:`model_tolerance` with a model's defaults, :func:`api_probe_limits`,
  :func:`model_planes`;
* :mod:`.loads`: :func:`shaft_mass`, :func:`journal_loads`, :func:`plane_loads` (API ``W``);
* :mod:`.comparison`: :func:`compare_with_standards` (API 4W/N and ISO 21940-11).
"""

from __future__ import annotations

from .allocation import Tolerance as Tolerance
from .allocation import permissible_unbalance as permissible_unbalance
from .allocation import single_plane_limits as single_plane_limits
from .comparison import ComparisonRow as ComparisonRow
from .comparison import StandardsComparison as StandardsComparison
from .comparison import compare_with_standards as compare_with_standards
from .from_model import api_probe_limits as api_probe_limits
from .from_model import model_planes as model_planes
from .from_model import model_tolerance as model_tolerance
from .influence import Influence as Influence
from .influence import Plane as Plane
from .influence import influence_coefficients as influence_coefficients
from .loads import journal_loads as journal_loads
from .loads import plane_loads as plane_loads
from .loads import shaft_mass as shaft_mass
from .worst_case import WorstCase as WorstCase
from .worst_case import scale_factor as scale_factor
from .worst_case import superpose as superpose
from .worst_case import worst_case_angles as worst_case_angles
from .worst_case import worst_case_peak_to_peak as worst_case_peak_to_peak
