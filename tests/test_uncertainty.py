"""Monte Carlo over parameters (``jaxrotor.analysis.sweeps.monte_carlo``): statistics against
the Jeffcott closed form per sample, the dense redo of failed block solves, failures, inputs."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import estimate_bound, uniform_shaft, within

import jaxrotor as jr
from jaxrotor.analysis import harmonic
from jaxrotor.analysis.sweeps import monte_carlo, scale_leaves
from jaxrotor.examples import jeffcott

N_SAMPLES = 11  # not a multiple of the chunk: the last chunk is padded
SPEEDS = np.array([0.5, 0.9, 1.0, 1.1, 2.0]) * jeffcott.natural_frequency()
MODEL = jeffcott.build()


def _build(s):
    system = scale_leaves(MODEL.system, {".bearings[0]": s["k"], ".disks[0]": s["m"]})
    return system, scale_leaves(MODEL.unbalances, {"[0].magnitude": s["u"]})


def _samples(n=N_SAMPLES, seed=0):
    rng = np.random.default_rng(seed)
    return {
        "k": rng.uniform(0.9, 1.1, n),  # bearing stiffness and damping +-10 %
        "m": rng.uniform(0.95, 1.05, n),  # disk mass and inertia +-5 %
        "u": rng.uniform(0.5, 1.5, n),  # unbalance magnitude
    }


@pytest.fixture(scope="module")
def stats():
    calls = []
    out = monte_carlo(
        _build,
        _samples(),
        SPEEDS,
        [("rotor", 0)],
        limit=1e-3,
        percentiles=(10.0, 50.0, 90.0),
        sample_chunk=4,
        keep_samples=True,
        progress=lambda done, total: calls.append((done, total)),
    )
    return out, calls


def test_radii_equal_the_closed_form_of_each_sample_and_statistics(stats):
    out, calls = stats
    assert calls == [(4, N_SAMPLES), (8, N_SAMPLES), (11, N_SAMPLES)]
    s = _samples()
    # closed form of sample j: the isotropic Jeffcott's circle of radius |X| = m e w^2 /
    # |k - m w^2 + i c w| (examples/jeffcott.py) with k, c, m and m e scaled as the sample's
    k = jeffcott.STIFFNESS * s["k"][:, None]
    c = jeffcott.damping() * s["k"][:, None]
    mass = jeffcott.MASS * s["m"][:, None]
    me = jeffcott.MASS * jeffcott.ECCENTRICITY * s["u"][:, None]
    w = SPEEDS[None, :]
    ref = np.abs(me * w**2 / (k - mass * w**2 + 1j * c * w))
    assert out.samples.shape == (N_SAMPLES, SPEEDS.size, 1) and out.n_used == N_SAMPLES
    # error model: as tests/test_harmonic.py's Jeffcott check (the stub shaft is 1e-16 of the
    # disk): the solve's forward error (its estimate, SCE_FACTOR) and the radius's rounding
    # (max_radius of a circle: 2 x, as there)
    assert out.error_estimate < 1e-12
    within(
        np.abs(out.samples[..., 0] - ref),
        2 * estimate_bound(out.error_estimate, 0.0, ref),
        "monte carlo radius vs closed form",
    )
    # the statistics are those of the returned radii (exact functions of them)
    r = out.samples
    np.testing.assert_array_equal(out.mean, r.mean(0))
    np.testing.assert_array_equal(out.std, r.std(0, ddof=1))
    np.testing.assert_array_equal(out.quantiles, np.percentile(r, [10, 50, 90], axis=0))
    np.testing.assert_array_equal(out.percentile(90), out.quantiles[2])
    np.testing.assert_array_equal(out.exceedance, np.mean(r > 1e-3, axis=0))
    np.testing.assert_array_equal(out.peak, r.max(1))
    np.testing.assert_array_equal(out.peak_exceedance, np.mean(r.max(1) > 1e-3, axis=0))
    # the limit is crossed near resonance by some samples, never at 0.5 w_n: a real spread
    assert out.exceedance[0, 0] == 0 and 0 < out.peak_exceedance[0] <= 1
    with pytest.raises(ValueError, match="percentile 75"):
        out.percentile(75)


def test_failed_block_checks_are_redone_dense(monkeypatch):
    """A shaft where the block solver is chosen; with a backward-error tolerance of 0 every
    block solve fails the host's check, so every sample is redone with the dense LU and equals
    the dense sweep of that sample."""
    shaft = uniform_shaft(10, name="rotor", diameter=0.06)
    brg = dict(kxx=1e7, kyy=2e7, cxx=1e3, cyy=1.5e3)
    system = jr.System(
        shafts=[shaft],
        bearings=[jr.Bearing("rotor", 0, **brg), jr.Bearing("rotor", 10, **brg)],
        disks=[jr.Disk("rotor", 5, mass=8.0, Ip=0.05, It=0.03)],
    )
    unb = [jr.Unbalance("rotor", 5, 1e-4)]
    assert harmonic.choose_solver(system) == "block"
    speeds = np.array([200.0, 600.0, 1200.0])

    def build(s):
        return scale_leaves(system, {".bearings": s}), unb

    s = np.array([0.9, 1.0, 1.1])
    monkeypatch.setattr(harmonic, "BLOCK_BACKWARD_TOL", 0.0)
    out = monte_carlo(build, s, speeds, [("rotor", 5)], sample_chunk=2, keep_samples=True)
    assert out.redone == 3
    for j in range(3):
        ref = jr.unbalance_response(*build(s[j]), speeds, solver="dense")
        r = np.asarray(ref.max_radius("rotor", 5))
        # the same dense solves (same program shapes aside): to their estimates
        bound = 2 * estimate_bound(ref.error_estimate.max(), out.error_estimate, r)
        within(np.abs(out.samples[j, :, 0] - r), bound, "redone sample vs dense")


def test_singular_samples_raise_or_are_left_out():
    model = jeffcott.build(zeta=0.0)
    wn = jeffcott.natural_frequency()

    def build(k):
        return scale_leaves(model.system, {".bearings[0].k": k}), model.unbalances

    k = np.array([1.0, 1.2])  # sample 0 is exactly at its undamped resonance at w_n
    with pytest.raises(jr.SingularResponseError, match="sample 0"):
        monte_carlo(build, k, [wn], [("rotor", 0)])
    out = monte_carlo(build, k, [wn], [("rotor", 0)], throw=False)
    np.testing.assert_array_equal(out.failed, [0])
    assert out.n_used == 1 and out.peak.shape == (1, 1)
    assert np.all(np.isfinite(out.mean))


def test_bad_input_raises():
    s = _samples(3)
    with pytest.raises(ValueError, match="same leading axis"):
        monte_carlo(_build, {**s, "k": s["k"][:2]}, SPEEDS, [("rotor", 0)])
    with pytest.raises(ValueError, match="finite"):
        monte_carlo(_build, {**s, "k": np.array([1.0, np.nan, 1.0])}, SPEEDS, [("rotor", 0)])
    with pytest.raises(ValueError, match="percentiles"):
        monte_carlo(_build, s, SPEEDS, [("rotor", 0)], percentiles=(50, 150))
    with pytest.raises(ValueError, match="limit"):
        monte_carlo(_build, s, SPEEDS, [("rotor", 0)], limit=-1.0)
    with pytest.raises(ValueError, match="sample_chunk"):
        monte_carlo(_build, s, SPEEDS, [("rotor", 0)], sample_chunk=0)
    with pytest.raises(ValueError, match="build"):
        monte_carlo(None, s, SPEEDS, [("rotor", 0)])
    with pytest.raises(ValueError, match="no leaf"):
        scale_leaves(MODEL.system, {".gears[0]": 2.0})
