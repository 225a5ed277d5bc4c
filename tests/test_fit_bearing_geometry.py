"""jaxrotor.design.fit.bearing_geometry: a plain journal's clearance, length and viscosity
recovered from its own 8 coefficients (synthetic targets; the turbo-chiller's Table 2 fit is in
the issue's report, not here: its residuals are a finding, not a test)."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import within

from jaxrotor.bearings import PlainJournal
from jaxrotor.design.fit.bearing_geometry import COEFFICIENTS, fit_geometry

#: a coarse mesh (the fit's algebra does not depend on the mesh; one compiled program)
TRUTH = PlainJournal(
    diameter=0.084, length=0.042, clearance=80e-6, viscosity=0.018, n_theta=16, n_z=3
)
LOAD = np.array([2000.0, -4000.0])
SPEED = 358.0


@pytest.fixture(scope="module")
def fitted():
    # the targets from the fit's own compiled program (no iteration: the model at TRUTH)
    at = fit_geometry(TRUTH, speeds=SPEED, load=LOAD, K=np.eye(2), C=np.eye(2), max_iter=0)
    K, C = at.K[0], at.C[0]
    start = PlainJournal(
        diameter=0.084, length=0.034, clearance=95e-6, viscosity=0.024, n_theta=16, n_z=3
    )
    return fit_geometry(start, speeds=SPEED, load=LOAD, K=K, C=C), K, C


def test_recovers_the_geometry_that_made_the_coefficients(fitted):
    """Targets from the same model: the fit ends at the truth. Error model (Gauss-Newton,
    first order): the parameters' error in ln p is at most |r| / s_min(J) at the end (the
    final residual r mapped back through the smallest singular value of the Jacobian), r itself
    at the film solve's rounding; the LM steps stop at 1e-10 in ln p."""
    fit, K, C = fitted
    truth = np.array([TRUTH.clearance, TRUTH.length, TRUTH.viscosity], dtype=float)
    s_min = float(fit.identifiability.singular_values[-1])
    bound = np.sqrt(2.0 * fit.cost) / s_min + 1e-10
    within(np.abs(np.log(fit.values / truth)), bound, "geometry fit: ln p")
    assert fit.converged and bool(np.all(fit.identifiability.identifiable))
    assert fit.names == ("clearance", "length", "viscosity")
    within(np.abs(fit.relative_residual).max(), 1e-6, "geometry fit: residual")
    assert fit.relative_residual.shape == (1, len(COEFFICIENTS))


def test_bad_inputs_name_the_field():
    g = TRUTH
    with pytest.raises(ValueError, match="'fit'"):
        fit_geometry(g, speeds=SPEED, load=LOAD, K=np.eye(2), C=np.eye(2), fit=("arcs",))
    with pytest.raises(ValueError, match="'speeds'"):
        fit_geometry(g, speeds=0.0, load=LOAD, K=np.eye(2), C=np.eye(2))
    with pytest.raises(ValueError, match="'C'"):
        fit_geometry(g, speeds=SPEED, load=LOAD, K=np.eye(2), C=np.zeros((2, 2)))
