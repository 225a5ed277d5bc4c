"""Modal analysis: damped eigenvalues and mode shapes, Campbell data, critical speeds, torsion.

Equation of motion at driving speed Omega (see ``jaxrotor.assembly``)::

    M q'' + D q' + K q = 0,        D = C + G(Omega)   (D = G(Omega) when ``damped=False``)

Eigen-solve (one speed). The first-order pencil on ``z = [q, q']`` is ``A z = lambda E z`` with
``A = [[0, I], [-K, -D]]``, ``E = [[I, 0], [0, M]]``. It is solved in shift-invert form about a
real shift ``s > 0``: with ``P = K + s D + s^2 M`` (LU-factorised once),
``B = (A - s E)^-1 E`` has eigenvalues ``nu = 1 / (lambda - s)``, so ``lambda = s + 1/nu`` and the
eigenvectors are ``z = [phi, lambda phi]``. The shift is the model's reference frequency
``s = sqrt(min_i K_ii / M_ii)`` (an element-level frequency, far above the rotor modes but
below the stiff-bearing and tiny-inertia frequencies that a Cholesky state matrix
``[[0, I], [-M^-1/2 K M^-1/2, ...]]`` is scaled by): eigenvalue errors scale with s, not with
the largest eigenvalue of the model (1e-11 relative on a Jeffcott rotor whose near-massless
shaft has modes at 1e9 rad/s, where a Cholesky state matrix and the old ``1e-7 |lambda|_max``
threshold lost the rotor modes altogether). ``P`` is non-singular for a passive system
(``Re(x^H P x) >= s^2 x^H M x > 0``). The double zero root of the rigid-body twist of each
gear-connected group of shafts is moved to ``+-2 s`` beforehand (``eigen.shift_rigid``, exact).

Selection. Roots come in conjugate pairs; a mode is reported once, with ``Im(lambda) > tol``
(the ``w_d > 0`` member). Roots with ``|Im(lambda)| <= tol`` do not oscillate: rigid-body zero
roots and the two real roots of each overdamped mode. They are not modes, but ``Modes.real_roots``
lists them so that a real positive root (divergence) is not hidden. ``tol`` is ``min_frequency``
if given, else ``1e-6 s`` (a free lateral rigid-body mode, not moved, scatters by about
``sqrt(eps) s``). The free motion of a mode is
``q(t) = Re(phi e^{lambda t})``; shapes are scaled so that the largest entry is 1 (real).

Labels, per mode (kinetic-energy shares; ``M`` is block-diagonal per shaft and has no
lateral-torsional coupling, so the shares below add up exactly):

* ``torsional_share``: share of ``Re(phi^H M phi)`` in the twist DOFs ``theta_z``; a mode is
  "torsional" when it exceeds 0.5.
* ``forward_share``: the lateral part of ``phi`` splits node by node into a forward part, whose
  translation ``(U, V)`` and slope ``(theta_y, -theta_x)`` turn from +X to +Y
  (``U_f = (U + iV)/2``, ``V_f = -i U_f``), and a backward part (the rest). For a rotor whose mass
  is axisymmetric (shaft and disk matrices are), the two parts are M-orthogonal, so
  ``E_lat = E_f + E_b`` exactly, whatever the bearings. Each shaft is judged against its OWN spin:
  on a shaft turning about -Z (a counter-rotating driven shaft, or ``speed_ratio < 0``) the
  global backward part is its forward whirl. ``forward_share = E_forward / E_lat``;
  ``whirl`` = +1 if it exceeds 0.5, -1 if not, and 0 for a mode with no lateral motion
  (lateral share below 1e-9: a pure torsional mode has no whirl direction). ROSS judges whirl
  against the global frame instead: ``forward_share_global`` (every shaft's forward part taken
  about +Z) and ``whirl_global`` give that view (docs/ross.md), in ``Modes`` and ``Campbell``
  alike (``jaxrotor.plot.campbell_diagram(whirl_frame="global")`` draws it).

Campbell tracking (``campbell(..., track=True)``): consecutive speeds are matched by the
mass-weighted modal assurance criterion ``MAC_jk = |phi_j^H M psi_k|^2 / (phi_j^H M phi_j
psi_k^H M psi_k)`` (greedy assignment of the largest MAC first); forward and backward modes of
an axisymmetric rotor are M-orthogonal, so a forward branch keeps its column through a crossing.

Frequency-dependent elements (``ElementKind.frequency_dependent``: seals, squeeze-film dampers,
condensed tilting pads, measured foundations) make the eigenproblem nonlinear: their matrices
depend on the mode's own frequency. ``modal`` and ``campbell`` take ``frequency=``:
``"synchronous"`` (default; each element at its own shaft's running frequency, one linear solve
per speed), ``"mode"`` (each mode iterated to ``w = Im(lambda)``, ``per_mode``) or a fixed
frequency (rad/s); ``frequency_rule`` and ``element_frequencies`` of the result say what was
done. ``critical_speeds`` evaluates them on each shaft's 1x line at that line's frequency (exact
at a crossing). The torsional analyses and the traced ``_modes_jit`` use the synchronous rule.
Without such elements nothing changes (``frequency_rule`` is None).

Reference: Friswell, Penny, Garvey & Lees, "Dynamics of Rotating Machines", CUP 2010, ch. 3 and
6 (state space, whirl, Campbell diagrams); Tisseur & Meerbergen, "The quadratic eigenvalue
problem", SIAM Review 43 (2001) 235-286 (linearisation, shift-invert).

Layout (one concept per submodule; the public names are re-exported here):

* ``eigen``: the shift-invert eigen-solve of one pencil, traced and on the host; the reference
  frequency and the rigid-body twist shift;
* ``labels``: energy labels of mode shapes (torsional, forward and lateral shares, whirl);
* ``one_speed``: every mode at one speed, selected and labelled (traced ``_modes_jit``, host
  ``Host``/``solve_host``);
* ``checks``: input checks and the non-finite error shared by the analyses;
* ``modes``: ``Modes``, ``modal``;
* ``campbell_diagram``: ``Campbell``, ``campbell`` (MAC tracking);
* ``critical``: ``CriticalSpeed``, ``critical_speeds``;
* ``per_mode``: the frequency rules and the per-mode iteration of frequency-dependent elements;
* ``torsion``: ``torsional_frequencies``, ``torsional_pair``.
"""

from __future__ import annotations

from .campbell_diagram import Campbell as Campbell
from .campbell_diagram import campbell as campbell
from .critical import CriticalSpeed as CriticalSpeed
from .critical import critical_speeds as critical_speeds
from .modes import Modes as Modes
from .modes import modal as modal
from .torsion import torsional_frequencies as torsional_frequencies
from .torsion import torsional_pair as torsional_pair
