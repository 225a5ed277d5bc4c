"""Tests for jaxrotor.design.fit: recovery of mesh and bearing stiffnesses from noisy synthetic
complex amplitudes (Levenberg-Marquardt and optax Adam, one compiled step), the Gauss-Newton
uncertainty, and clear failures when the data cannot determine a parameter.

Uses the small geared model of test_objectives (60 DOF, 40 speeds): each problem shape
compiles its step once.

Tolerances: the prediction is the dense solve at the probe (two solves of the same equations:
their forward error, error estimate ~1e-14, so 1e-9 relative per probe entry leaves room for a
probe amplitude 1e-5 of the largest); the noise scale sigma is a closed formula of the exact
amplitudes (a few operations: 1e-12); recovered parameters are compared at the fit's
statistical resolution (the Gauss-Newton standard deviation) or, for Adam vs
Levenberg-Marquardt, at Adam's stopping tolerance (2 %); statistical checks use 4 standard
errors of their sample size.
"""

from __future__ import annotations

import contextlib
import functools

import jax
import numpy as np
import pytest
from helpers import assert_no_recompile, compile_log
from test_objectives import dense_coefficients, geared_model

from jaxrotor.design import fit as F
from jaxrotor.design.fit.identify import analyse

PROBES = (("driver", 0), ("driver", 6), ("pinion", 0), ("pinion", 4))  # at the bearings
SPEEDS = np.linspace(60.0, 440.0, 40)
WHICH = [
    "gears[0].stiffness",
    "bearings[0].kxx",
    "bearings[0].kyy",
    "bearings[1].kxx",
    "bearings[1].kyy",
    "bearings[3].kxx",
    "bearings[3].kyy",
]
#: Starting model: mesh stiffness x2, bearing stiffnesses +-30 %.
START = np.array([2.0, 1.3, 0.7, 0.7, 1.3, 1.3, 0.7])


@functools.cache
def measurement(lo: float = 60.0):
    system, unbalances = geared_model()
    speeds = np.linspace(lo, 440.0, len(SPEEDS))
    return F.synthetic_measurement(system, unbalances, speeds, PROBES, noise=0.02, seed=7)


def scaled(which, factors):
    """The geared model with the selected parameters multiplied by ``factors``."""
    system, unbalances = geared_model()
    params = F.select(system, unbalances, which)
    leaves, treedef = jax.tree_util.tree_flatten((system, unbalances))
    leaves = [np.array(x, dtype=float) for x in leaves]
    for p, f in zip(params, factors, strict=True):
        leaves[p.leaf][p.index] *= f
    return jax.tree_util.tree_unflatten(treedef, leaves), np.array([p.value for p in params])


@functools.cache
def lm_result():
    (system, unbalances), truth = scaled(WHICH, START)
    return F.fit(system, unbalances, measurement(), WHICH), truth


def test_synthetic_measurement_layout_and_noise():
    meas = measurement()
    system, unbalances = geared_model()
    assert meas.values.shape == (len(SPEEDS), 2, len(PROBES), 2)
    exact = np.asarray(F.predict(system, unbalances, meas.speeds, PROBES))
    # the prediction is the dense solve at the probe's u, v
    c = dense_coefficients(system, unbalances, float(meas.speeds[5]), *PROBES[2])
    np.testing.assert_allclose(exact[5, :, 2], c[..., 0] - 1j * c[..., 1], rtol=1e-9)
    noise = ((meas.values - exact) / meas.sigma).ravel()
    pooled = np.concatenate([noise.real, noise.imag])  # N(0, 1) samples
    assert abs(np.std(pooled) - 1) < 4 / np.sqrt(2 * pooled.size)
    assert abs(np.mean(pooled)) < 4 / np.sqrt(pooled.size)
    floor = 0.02 * np.max(np.abs(exact), axis=0, keepdims=True)  # per probe/harmonic/direction
    np.testing.assert_allclose(
        meas.sigma, 0.02 * np.maximum(np.abs(exact), floor) / np.sqrt(2), rtol=1e-12
    )


def test_lm_recovers_mesh_and_bearing_stiffness():
    res, truth = lm_result()
    assert res.converged and res.identifiable.all() and res.message == ""
    err = np.log(res.values / truth)
    # within 4 standard errors of the truth, and the standard errors are meaningful
    assert np.all(np.abs(err) < 4 * res.log_std), res.summary(truth)
    assert np.all(res.log_std < 0.1)
    assert 0.8 < res.chi2_reduced < 1.2
    assert np.all(np.abs(err[1:]) < 0.01)  # bearings to 1 %
    assert abs(err[0]) < 0.2  # the mesh stiffness (weakly seen here) to 20 %
    np.testing.assert_allclose(np.diag(res.correlation), 1.0)
    assert res.condition_number > 1
    assert float(res.system.gears[0].stiffness) == pytest.approx(res.values[0])
    assert "gears[0].stiffness" in res.summary(truth)


def test_adam_shares_the_compiled_step_and_descends():
    res, truth = lm_result()
    (system, unbalances), _ = scaled(WHICH, np.exp(0.5 * np.log(START)))  # halfway start
    with (
        assert_no_recompile("fit_step"),
        pytest.warns(RuntimeWarning, match="did not converge"),  # 120 steps: on the way
    ):
        adam = F.fit(
            system,
            unbalances,
            measurement(),
            WHICH,
            method="adam",
            robust=None,
            max_iter=120,
            learning_rate=0.03,
            on_unidentifiable="flag",
        )
    assert adam.history[-1] < 0.05 * adam.history[0]
    np.testing.assert_allclose(adam.values[1:], res.values[1:], rtol=0.02)


def test_unidentifiable_parameters_fail_clearly():
    """Mesh damping with no torsional excitation to speak of (the mesh is stiff, the unbalances
    lateral) and a bearing-table entry the measured speeds never reach (pinion speeds start at
    3.33 x 160 = 533 rad/s, the table row at 0 rad/s is not used)."""
    system, unbalances = geared_model()
    which = ["gears[0].damping", "bearings[2].cxx[0]"]
    meas = measurement(160.0)
    compiles = contextlib.ExitStack()
    log = compiles.enter_context(compile_log())
    info = F.identifiability(system, unbalances, meas, which)
    assert not info.identifiable.any()
    assert np.isinf(info.log_std[1]) and 1.0 < info.log_std[0] < np.inf
    assert "bearings[2].cxx[0]" in info.message and "not determined at all" in info.message
    assert "gears[0].damping" in info.message and "poorly determined" in info.message
    assert info.null_directions.shape == (2, 1)
    with pytest.raises(F.IdentifiabilityError, match="cannot determine") as err:
        F.fit(system, unbalances, meas, which, max_iter=5)
    assert err.value.result is not None and not err.value.result.identifiable.any()
    with pytest.warns(RuntimeWarning, match="did not converge"):
        flagged = F.fit(system, unbalances, meas, which, max_iter=5, on_unidentifiable="flag")
    assert "bearings[2].cxx[0]" in flagged.message
    compiles.close()
    assert log.of("fit_step") == 1  # one compiled step per problem shape: both fits share it


def test_fit_validation():
    system, unbalances = geared_model()
    meas = measurement()
    with pytest.raises(ValueError, match="matches no parameter"):
        F.fit(system, unbalances, meas, ["bearing[0].kxx"])
    with pytest.raises(ValueError, match="log space"):
        F.fit(system, unbalances, meas, ["bearings[1].kxy"])
    with pytest.raises(ValueError, match="shape"):
        F.fit(system, unbalances, meas._replace(values=meas.values[:, :, :2]), WHICH)
    with pytest.raises(ValueError, match="sigma"):
        F.fit(system, unbalances, meas._replace(sigma=0.0), WHICH)
    with pytest.raises(ValueError, match="method"):
        F.fit(system, unbalances, meas, WHICH, method="bfgs")
    chosen = F.select(system, unbalances, lambda p: p.name.startswith("gears[0].stiff"))
    assert [p.name for p in chosen] == ["gears[0].stiffness"]


def test_analysis_of_a_jacobian():
    """The identifiability analysis on hand-made Jacobians: independent columns give the
    textbook covariance; a repeated column is a free combination; the box edge is flagged."""
    system, unbalances = geared_model()
    params = F.select(system, unbalances, ["bearings[0].kxx", "bearings[0].kyy"])
    names = [p.name for p in params]
    J = np.array([[2.0, 0.0], [0.0, 0.5], [0.0, 0.0]])
    ok = analyse(J, names, params, scale=1.0, max_log_std=0.5, rcond=1e-10)
    np.testing.assert_allclose(ok.log_std, [0.5, 2.0])
    np.testing.assert_allclose(ok.correlation, np.eye(2), atol=1e-15)
    assert ok.condition_number == pytest.approx(16.0)
    assert list(ok.identifiable) == [True, False] and "bearings[0].kyy" in ok.message
    same = analyse(
        np.array([[1.0, 1.0], [2.0, 2.0]]), names, params, scale=1.0, max_log_std=0.5, rcond=1e-10
    )
    assert not same.identifiable.any() and "combination" in same.message
    edge = analyse(
        4.0 * np.eye(2),
        names,
        params,
        scale=1.0,
        max_log_std=0.5,
        rcond=1e-10,
        theta=np.array([0.1, np.log(100.0)]),
        bound=np.log(100.0),
    )
    assert list(edge.identifiable) == [True, False] and "edge of its search range" in edge.message
