r"""Fitting model parameters (mesh stiffness, bearing coefficients, ...) to measured responses.

Data: complex amplitudes of the probes' lateral displacements, per shaft harmonic (order
tracking at 1x of each shaft), over a speed range: ``Z_obs[s, k, p, d]`` for speed s, harmonic k
(shaft k's 1x), probe p and direction d = u (X), v (Y), as ``jaxrotor.analysis.harmonic`` defines
them
(``q = Re(Z e^{i w_k t})``: amplitude and phase). Model: ``Z(theta)`` from the same solve
(``jaxrotor.design.objectives.amplitudes_at``). Weighted residuals, real and imaginary parts::

    r(theta) = [Re, Im] (Z(theta) - Z_obs) / sigma,        cost = |r|^2 / 2

with ``sigma`` the standard deviation of each real and imaginary part of the noise, so that
``cost`` is half the chi-square and, for Gaussian noise, its minimiser is the maximum
likelihood estimate.

Parameters are fitted in log space: a selected scalar ``p`` becomes ``p = p0 exp(theta)``
(``theta = 0`` is the starting model; the sign of ``p0`` is kept, ``p0 = 0`` cannot be fitted).
Steps in ``theta`` are relative changes, so stiffnesses of 1e8 N/m and dampings of 1e3 N s/m are
on one scale. Parameters are selected by name (glob patterns on the names of
``jaxrotor.design.sensitivity.parameters``, e.g. ``["gears[0].stiffness", "bearings[*].kxx"]``) or
by a
predicate on ``Parameter``.

Methods (each iteration is ONE jit-compiled step, shared by both methods):

* ``"lm"`` (default): Levenberg-Marquardt with Marquardt's scaling,
  ``(J^T J + lambda diag(J^T J)) delta = -J^T r``; ``J = dr/dtheta`` by forward mode
  (``jax.jacfwd``: one tangent per parameter; the tangent solves reuse the LU factors), a step
  is kept if it lowers the cost (then ``lambda /= 3``), else ``lambda *= 4``. Quadratic
  convergence near the optimum for the few parameters of a fit.
* ``"adam"``: ``optax.adam`` on the cost with the gradient ``J^T r`` (learning rate in
  ``theta``, i.e. a relative step).

Stages: a lightly damped resonance that the starting model puts at the wrong speed makes the
least-squares landscape non-convex (the misfit around the misplaced peak stays huge until the
parameters are within a few per cent). So ``fit`` first minimises a Cauchy loss
``sum c^2/2 ln(1 + r^2/c^2)`` (``robust=c``, default 3 sigma; iteratively reweighted
Gauss-Newton), which discounts those residuals and lets the rest of the data pull the parameters
into the basin, then finishes with plain least squares (maximum likelihood, covariance). Each
parameter is searched within ``[p0 / max_change, p0 max_change]``.

Uncertainty and identifiability, from the Gauss-Newton Hessian at the solution
(``J = U diag(s) V^T``): covariance of ``theta`` = ``(J^T J)^-1 = V diag(1/s^2) V^T``, so
``log_std = sqrt(diag)`` is the standard error of ``ln p`` (~ the relative standard error of
p), ``correlation`` its normalised form, ``condition_number = (s_max/s_min)^2``. A parameter is
*not identifiable* if it has a component above 0.1 in a direction with
``s < rcond s_max`` (the data do not constrain it at all: it has no effect on the measured
response, or only in a fixed combination with other parameters) or if ``log_std > max_log_std``
(the data constrain it too weakly: e.g. a bearing far from every probe, or a mesh stiffness
when the speed range never brings a harmonic near the coupled torsional mode), or if the fit ends
on the edge of its search box ``[p0 / max_change, p0 max_change]``. ``fit`` then raises
``IdentifiabilityError`` naming the parameters and what the data do fix (or returns a flagged
result with ``on_unidentifiable="flag"``). With the true ``sigma`` the covariance needs no
scaling (``chi2_reduced ~ 1``); ``scale_covariance=True`` multiplies it by ``chi2_reduced``
when the noise level is unknown.

Reference: Nocedal & Wright, *Numerical Optimization* (2nd ed., Springer 2006), sections 10.3
(Levenberg-Marquardt) and 10.1 (Gauss-Newton covariance); Bard, *Nonlinear Parameter
Estimation* (1974), ch. 7 (identifiability from the information matrix).
Submodules (one concept each; every public name is re-exported here):

* :mod:`.measurement`: ``Measurement``, :func:`predict`, :func:`synthetic_measurement`;
* :mod:`.selection`: :func:`select` (names or a predicate), :func:`~.selection.apply_theta`;
* :mod:`.solver`: the compiled step (:func:`~.solver.fit_step`, LM and Adam), the problem and
  the loop of one stage;
* :mod:`.identify`: ``Identifiability``, :func:`identifiability`, ``IdentifiabilityError``;
* :mod:`.driver`: :func:`fit` and ``FitResult``;
* :mod:`.bearing_geometry`: :func:`fit_geometry` and ``GeometryFit``: a fluid-film bearing's
  geometry (clearance, length, viscosity, ...) fitted to given stiffness and damping
  coefficients (exact Jacobians through the film's equilibrium).
"""

from __future__ import annotations

from .bearing_geometry import GeometryFit as GeometryFit
from .bearing_geometry import fit_geometry as fit_geometry
from .driver import FitResult as FitResult
from .driver import fit as fit
from .identify import Identifiability as Identifiability
from .identify import IdentifiabilityError as IdentifiabilityError
from .identify import identifiability as identifiability
from .measurement import Measurement as Measurement
from .measurement import predict as predict
from .measurement import predict_unjitted as predict_unjitted
from .measurement import synthetic_measurement as synthetic_measurement
from .selection import select as select
