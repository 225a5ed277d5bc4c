"""Tests for jaxrotor.design.objectives: peak-response objectives and their gradients.

Every parameter family (mesh stiffness and damping, gear geometry, constant and tabulated
bearing coefficients, the table speeds, disk masses and inertias, shaft diameters and lengths,
material constants, unbalance magnitudes and angles) is checked against central finite
differences for all four peak definitions. The amplitudes are checked against an independent
dense numpy solve and the radius against a brute-force torus grid.

Compilation dominates the run time, so the tests share ONE small geared model (built once,
``geared_model``; test_sensitivity and test_fit import it so that the compiled functions are
reused), one speed grid and one probe set, and the finite differences reuse the compiled
gradient function (it returns the values too).
"""

from __future__ import annotations

import contextlib
import functools
import re

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import EPS, central_difference, estimate_bound

import jaxrotor as jr
from jaxrotor.analysis import harmonic, orbits
from jaxrotor.design import objectives as ob
from jaxrotor.design.sensitivity import parameters

SPEEDS = np.linspace(220.0, 300.0, 41)  # rad/s: two driven-harmonic modes, one range end
PROBES = (("driver", 3), ("pinion", 4), ("pinion", 0))
TEMPERATURE = {"grid": 0.01, "refine": 0.01, "pnorm": 0.01, "lse": 1e-8}  # lse: metres
#: Parameter families: regular expressions matching the start of jaxrotor.design.sensitivity names.
FAMILIES = {
    "mesh_stiffness": r"gears\[0\]\.stiffness",
    "mesh_damping": r"gears\[0\]\.damping",
    "gear_geometry": r"gears\[0\]\.(driving_base_radius|driven_base_radius|pressure_angle|"
    r"center_angle)",
    "bearing_k_constant": r"bearings\[[013]\]\.k",
    "bearing_c_constant": r"bearings\[[013]\]\.c",
    "bearing_table_values": r"bearings\[2\]\.[kc]",
    "bearing_table_speeds": r"bearings\[2\]\.speeds",
    "disk_mass": r"disks\[\d\]\.mass",
    "disk_inertia": r"disks\[\d\]\.(Ip|It)",
    "shaft_diameters": r"shafts\[\d\]\.outer_diameters",
    "shaft_lengths": r"shafts\[\d\]\.lengths",
    "material": r"shafts\[\d\]\.material",
    "unbalance_magnitude": r"unbalances\[\d\]\.magnitude",
    "unbalance_angle": r"unbalances\[\d\]\.angle",
}


@functools.cache
def geared_model():
    """Two-shaft speed-increasing geared rotor (60 DOF), shared by the objective, sensitivity
    and fit tests: anisotropic bearings with cross-coupling, one tabulated bearing, mesh
    damping, three disks, two unbalances on the driver (so their relative angle matters) and
    one on the pinion. Modes near 274 and 312 rad/s driver speed (pinion harmonic)."""
    driver = jr.Shaft(
        "driver", lengths=[0.1] * 6, outer_diameters=[0.05, 0.06, 0.06, 0.06, 0.06, 0.05]
    )
    pinion = jr.Shaft("pinion", lengths=[0.06] * 4, outer_diameters=[0.03] * 4)
    table = np.array([0.0, 500.0, 1500.0])  # pinion speed (rad/s)
    bearings = (
        jr.Bearing("driver", 0, kxx=2e7, kxy=1e6, kyx=-1e6, kyy=3e7, cxx=2e3, cyy=3e3),
        jr.Bearing("driver", 6, kxx=2.5e7, kyy=3.5e7, cxx=2e3, cxy=100.0, cyx=100.0, cyy=2.5e3),
        jr.Bearing(
            "pinion",
            0,
            kxx=1e7 + 2e3 * table,
            kyy=1.5e7 + 1e3 * table,
            cxx=[800.0, 900.0, 1000.0],
            cyy=[900.0, 1000.0, 1100.0],
            speeds=table,
        ),
        jr.Bearing("pinion", 4, kxx=1.2e7, kyy=1.6e7, cxx=900.0, cyy=1100.0),
    )
    disks = (
        jr.Disk("driver", 3, mass=8.0, Ip=0.06, It=0.035),
        jr.Disk("driver", 5, mass=3.0, Ip=0.02, It=0.012),
        jr.Disk("pinion", 4, mass=1.5, Ip=0.004, It=0.0025),
    )
    gear = jr.GearMesh.from_pitch(
        driving_shaft="driver",
        driving_node=5,
        driven_shaft="pinion",
        driven_node=1,
        driving_pitch_radius=0.1,
        driven_pitch_radius=0.03,
        stiffness=3e8,
        damping=500.0,
    )
    system = jr.System(shafts=[driver, pinion], disks=disks, bearings=bearings, gears=[gear])
    unbalances = (
        jr.Unbalance("driver", 3, 2e-4, 0.3),
        jr.Unbalance("driver", 5, 5e-5, 2.0),
        jr.Unbalance("pinion", 4, 1e-5, 1.1),
    )
    return system, unbalances


@functools.cache
def radius_rel_error() -> float:
    """Relative error model of every radius of the geared model on SPEEDS: SCE_FACTOR x the
    largest error estimate of its solves (both harmonics) + POST_EPS (the radius is a stationary
    maximum over the orbit, so it carries the amplitudes' error, relative to the largest)."""
    system, unbalances = geared_model()
    err = np.asarray(jr.unbalance_response(system, unbalances, SPEEDS).error_estimate).max()
    return float(estimate_bound(err, 0.0, 1.0))


# ----------------------------------------------------------------------------- FD helpers
def family_direction(params, pattern: str, seed: int = 0) -> list[np.ndarray]:
    """Random direction over one family (entries +-U(0.5, 1.5)), scaled by each value (by 1 rad
    for angles, by a reference value for zero entries): a step h changes each parameter by ~h
    relative."""
    system, unbalances = params
    leaves = [np.zeros(np.shape(x)) for x in jax.tree_util.tree_leaves(params)]
    rng = np.random.default_rng(seed)
    hit = 0
    for p in parameters(system, unbalances):
        if re.match(pattern, p.name) and p.kind != "skipped":
            scale = abs(p.scale)
            leaves[p.leaf][p.index] = scale * rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 1.5)
            hit += 1
    assert hit, pattern
    return leaves


def perturbed(params, direction, h: float):
    leaves, treedef = jax.tree_util.tree_flatten(params)
    return jax.tree_util.tree_unflatten(
        treedef,
        [jnp.asarray(np.asarray(x) + h * d) for x, d in zip(leaves, direction, strict=True)],
    )


def directional(grad_tree, direction) -> np.ndarray:
    """sum over leaves of <grad (n_p, ...), direction (...)> -> (n_p,)."""
    out = 0.0
    for g, d in zip(jax.tree_util.tree_leaves(grad_tree), direction, strict=True):
        g = np.asarray(g)
        out = out + np.tensordot(g, d, axes=d.ndim)
    return out


@functools.cache
def gradient(method: str):
    system, unbalances = geared_model()
    return ob.peak_radius_grad(
        system, unbalances, SPEEDS, PROBES, method=method, temperature=TEMPERATURE[method]
    )


def value(params, method: str) -> np.ndarray:
    """The peaks, for finite differences: every value of one difference comes from one compiled
    program (one rounding model). The smooth maxima (pnorm, lse) by the public forward function
    (its program skips the reverse pass: a fifth of the CPU of the value and gradient program,
    paid by 4 values in each of 28 tests, for one compile); grid and refine by the value and
    gradient program (refine's search dominates either program, and test_sensitivity, which
    imports this helper, compiles no forward program of its own)."""
    if method in ("pnorm", "lse"):
        return np.asarray(
            ob.peak_radius(*params, SPEEDS, PROBES, method=method, temperature=TEMPERATURE[method])
        )
    return np.asarray(
        ob.peak_radius_grad(
            *params, SPEEDS, PROBES, method=method, temperature=TEMPERATURE[method]
        ).value
    )


# ----------------------------------------------------------------------------- gradients
@pytest.mark.parametrize("method", ob.METHODS)
@pytest.mark.parametrize("family", list(FAMILIES))
def test_gradient_matches_central_differences(method, family):
    """d peak / d p along a random direction in each family vs central differences.

    Near a resonance a relative change of 1e-4 in a stiffness moves the peak noticeably, so plain
    central differences have truncation errors of ~1e-5 there; Richardson extrapolation of
    steps h and h/2 (h = 2e-4, relative) removes the h^2 term (error ~h^4, roundoff ~1e-9)."""
    params = geared_model()
    g = gradient(method)
    d = family_direction(params, FAMILIES[family], seed=len(family))
    analytic = directional((g.system, g.unbalances), d)

    def peaks(t):
        return value(perturbed(params, d, float(t)), method)

    # helpers.central_difference along d with steps h and h/2 (directions 1 and 1/2)
    h = 2e-4
    (d_h, d_half), _ = central_difference(peaks, 0.0, [1.0, 0.5], h)
    fd = (4 * d_half / 0.5 - d_h) / 3
    peak = np.asarray(g.value)
    # Error model (docstring): Richardson error ~h^4 f5 (h = 2e-4 relative: ~1e-14 x the
    # curvature scale, 1e-6 of the peak's width at most) + rounding rel_r |f| / h ~ 1e-10 |f|
    # (amplified x 4/3 x 2 by the combination): rtol 1e-5 of the slope, atol 1e-8 of the peak
    np.testing.assert_allclose(analytic, fd, rtol=1e-5, atol=1e-8 * peak.max())
    assert np.any(np.abs(fd) > 1e-6 * peak), "the family must move the peak for a real check"


def test_grid_envelope_and_refined_peak():
    """grid: value = max of the grid radii and its speed a grid point; refine: the continuous
    max (checked on a fine local grid through the same compiled function) with the same
    gradient structure; smooth maxima within their bounds."""
    system, unbalances = geared_model()
    grid, ref = gradient("grid"), gradient("refine")
    # Error model: a radius is accurate to rel_r = SCE_FACTOR x the solves' error estimate
    # (both harmonics, all grid speeds) + POST_EPS; two evaluations of the radius at nearby
    # (or equal) speeds may differ by twice that in the wrong direction.
    rel_r = radius_rel_error()
    assert np.all(np.isin(np.asarray(grid.speed), SPEEDS))  # grid points, returned by index
    assert np.all(np.asarray(ref.value) >= np.asarray(grid.value) * (1 - 2 * rel_r))
    j = np.searchsorted(SPEEDS, np.asarray(grid.speed))
    lo, hi = SPEEDS[np.maximum(j - 1, 0)], SPEEDS[np.minimum(j + 1, len(SPEEDS) - 1)]
    # the zoom points lo + (hi - lo) frac stay inside [lo, hi] (Sterbenz: hi - lo is exact)
    assert np.all((np.asarray(ref.speed) >= lo) & (np.asarray(ref.speed) <= hi))
    # an interior peak for two probes, the range end for the pinion's far end. The search
    # (objectives.peaks.search_peaks) zooms until every bracket is narrower than rtol Omega (rtol =
    # 1e-9); a converged bracket at the end keeps being zoomed while other brackets converge,
    # and there the radii differ by less than their rounding, so the returned speed is any
    # point of the last bracket: within 1e-9 x 300 rad/s of the end, never beyond it.
    s_end = float(ref.speed[1])
    assert SPEEDS[-1] - 1e-9 * SPEEDS[-1] <= s_end <= SPEEDS[-1]
    for i in (0, 2):
        s = float(ref.speed[i])
        local = s + np.linspace(-0.05, 0.05, len(SPEEDS))  # 2.5 mrad/s spacing
        fine = ob.peak_radius_grad(system, unbalances, local, PROBES, method="grid")
        # Discretisation model: near a peak resolved by the grid (half-width gamma >= the grid
        # step, 2 rad/s: the search's assumption) r(s) ~ r* (1 - (s - s*)^2 / (2 gamma^2)).
        # The refined speed is within 1e-9 s* = 3e-7 rad/s of s*: r off by <= 1e-14 r*, so no
        # fine-grid point may beat it by more than the rounding of the radii.
        assert float(fine.value[i]) <= float(ref.value[i]) * (1 + 1e-14 + 2 * rel_r)
        # a fine-grid point lies within delta = 1.25 mrad/s of s*: r off by <= delta^2 /
        # (2 gamma^2) = 2e-7 relative (gamma >= 2 rad/s)
        assert float(fine.value[i]) >= float(ref.value[i]) * (1 - 2e-7 - 2 * rel_r)
    n = len(SPEEDS)
    for method, kind in (("pnorm", "pnorm"), ("lse", "lse")):
        v = np.asarray(gradient(method).value)
        bound = ob.smooth_max_bound(n, TEMPERATURE[method], kind=kind)
        top = np.asarray(grid.value)
        # exact inequalities max <= smooth max <= bound, up to the rounding of the reduction
        # of n terms (n EPS) and of the radii entering it (same sweep: no solve error between
        # the max and the smooth max, both reduce the SAME radii)
        assert np.all(v >= top * (1 - n * EPS))
        upper = top * (1 + bound) if kind == "pnorm" else top + bound
        assert np.all(v <= upper * (1 + n * EPS))


@contextlib.contextmanager
def count_compiles():
    """Count XLA backend compilations inside the block (``jax.monitoring`` events)."""
    events: list[str] = []

    def listen(name, *_, **__):
        if name == "/jax/core/compile/backend_compile_duration":
            events.append(name)

    jax.monitoring.register_event_duration_secs_listener(listen)
    try:
        yield events
    finally:
        jax.monitoring.unregister_event_duration_listener(listen)


def test_public_forward_matches_gradient_values_and_does_not_recompile():
    system, unbalances = geared_model()
    for method in ("grid", "refine"):
        v, s = ob.peak_radius(system, unbalances, SPEEDS, PROBES, method=method, return_speed=True)
        # two compiled programs (value / value-and-gradient) round the same radii differently:
        # 2 rel_r. The speed is a grid point by index for "grid" (exact). For "refine" it is
        # where each program's rounded radii peak: near a resonance peak r(s) ~ r* (1 - (s -
        # s*)^2 / (2 gamma^2)) with half-width gamma = zeta s* < s* (zeta < 1: an overdamped
        # mode has no peak), so radii that differ by 2 rel_r r* may peak |s - s*| <= gamma
        # sqrt(4 rel_r) apart, plus the last zoom bracket (width <= 1e-9 Omega, the search's
        # rtol): rtol 1e-9 + sqrt(4 rel_r). A bracket tolerance alone (1e-9) is broken by the
        # rounding of another code generator (2.6e-9 seen with LLVM level 0).
        rel_r = radius_rel_error()
        np.testing.assert_allclose(v, gradient(method).value, rtol=2 * rel_r)
        s_rtol = 0.0 if method == "grid" else 1e-9 + np.sqrt(4 * rel_r)
        np.testing.assert_allclose(s, gradient(method).speed, rtol=s_rtol)
    d = family_direction((system, unbalances), FAMILIES["bearing_k_constant"])
    other = perturbed((system, unbalances), d, 0.05)
    faster = jnp.asarray(SPEEDS * 1.001)
    with count_compiles() as compiles:
        v2 = ob.peak_radius(*other, faster, PROBES, method="refine")
        g2 = ob.peak_radius_grad(*other, faster, PROBES, method="grid")
        g3 = ob.peak_radius_grad(*other, faster, PROBES, method="refine")
    assert not compiles, "new parameter values of the same shapes must reuse the compiled code"
    # a 5 % change of the bearing stiffnesses moves the peaks by far more than rtol 1e-5
    assert not np.allclose(v2, gradient("refine").value)
    # refine >= grid up to the radii's rounding (2 rel_r; the 5 % change keeps the conditioning)
    rel_r = radius_rel_error()
    assert np.all(np.asarray(g3.value) >= np.asarray(g2.value) * (1 - 2 * rel_r))


def test_single_probe_gradient_shapes():
    system, unbalances = geared_model()
    g = gradient("grid")
    assert np.shape(g.value) == (len(PROBES),)
    assert np.shape(g.system.gears[0].stiffness) == (len(PROBES),)
    assert np.shape(g.system.bearings[2].kxx) == (len(PROBES), 3)
    assert len(g.unbalances) == len(unbalances)


# ----------------------------------------------------------------------------- amplitudes
def _brute_force_radius(coeffs: np.ndarray, n: int = 1441) -> float:
    """max over a torus grid of |A p(t1) + B p(t2)| (independent of jaxrotor.analysis.orbits)."""
    t = np.linspace(0.0, 2 * np.pi, n)
    p = np.stack([np.cos(t), np.sin(t)])  # (2, n)
    a, b = coeffs[0] @ p, coeffs[1] @ p  # (2, n) each
    x = a[0][:, None] + b[0][None, :]
    y = a[1][:, None] + b[1][None, :]
    return float(np.sqrt(np.max(x * x + y * y)))


def dense_coefficients(system, unbalances, speed: float, shaft: str, node: int) -> np.ndarray:
    """Orbit coefficients (n_h, 2, 2) of a node from a dense numpy solve of the assembled
    matrices (independent of the solve in jaxrotor.design.objectives)."""
    forces = np.asarray(harmonic.force_vectors(system, unbalances))
    ratios = np.abs(np.asarray(system.speed_ratios()))
    M, K, C, G = (np.asarray(x) for x in jr.assemble(system, speed))
    iu = system.dof(shaft, node, "u")
    out = []
    for k, w in enumerate(ratios * speed):
        z = np.linalg.solve(K - w**2 * M + 1j * w * (C + G), w**2 * forces[k])[iu : iu + 2]
        out.append(np.stack([z.real, -z.imag], axis=-1))
    return np.array(out)


def test_peaks_match_dense_numpy_solve_and_brute_force_radius():
    system, unbalances = geared_model()
    for method in ("grid", "refine"):
        g = gradient(method)
        for i, (shaft, node) in enumerate(PROBES):
            coeffs = dense_coefficients(system, unbalances, float(g.speed[i]), shaft, node)
            exact = float(orbits.max_radius_multi(coeffs))
            # numpy's dense LU vs the objective's solve: each accurate to rel_r
            np.testing.assert_allclose(float(g.value[i]), exact, rtol=2 * radius_rel_error())
            if method == "grid":
                # torus grid of step 2 pi/1440: the max is <= half a step (2.2e-3 rad) from a
                # grid point in each angle, where r drops by ~(2.2e-3)^2 = 4.8e-6 relative (r
                # varies on an angle scale >= 1 rad for these coefficients)
                np.testing.assert_allclose(exact, _brute_force_radius(coeffs), rtol=1e-5)


# ----------------------------------------------------------------------------- smooth max
@functools.partial(jax.jit, static_argnames="kind")
def _smooth_value_and_grad(x, temperature, kind):
    return jax.value_and_grad(lambda y: ob.smooth_max(y, temperature, kind=kind))(x)


def test_smooth_max_bounds_and_gradient():
    rng = np.random.default_rng(3)
    x = jnp.asarray(rng.uniform(0.1, 1.0, size=50))
    top = float(np.max(np.asarray(x)))
    n = 50
    for tau in (0.3, 0.05, 0.01):
        v, g = (np.asarray(a) for a in _smooth_value_and_grad(x, tau, "pnorm"))
        assert top <= v <= top * 50**tau  # strict maths, far from equality for these x
        # n^tau - 1 loses log10(1/(n^tau - 1)) digits to cancellation: <= 32 EPS relative
        assert ob.smooth_max_bound(50, tau) == pytest.approx(50**tau - 1, rel=32 * EPS, abs=0)
        # the gradient is the softmax of ln x at temperature tau, times value / x. Error
        # model: x^(1/tau) = exp(ln x / tau) carries |ln x|/tau EPS relative, the sums n EPS;
        # both sides (and v) have it: 4 (max|ln x|/tau + n) EPS
        rtol = 4 * (np.abs(np.log(np.asarray(x))).max() / tau + n) * EPS
        w = np.asarray(x) ** (1 / tau)
        np.testing.assert_allclose(g, v * w / w.sum() / np.asarray(x), rtol=rtol)
        np.testing.assert_allclose(np.dot(g, np.asarray(x)), v, rtol=rtol)  # homogeneous
    for t in (0.02, 0.5):
        v, g = (np.asarray(a) for a in _smooth_value_and_grad(x, t, "lse"))
        assert top <= v <= top + ob.smooth_max_bound(50, t, kind="lse")
        np.testing.assert_allclose(g.sum(), 1.0, rtol=2 * n * EPS)  # n softmax weights
    v, g = _smooth_value_and_grad(jnp.zeros(50), 0.1, "pnorm")
    assert float(v) == 0.0 and np.all(np.isfinite(np.asarray(g)))  # exact zero by construction
    with pytest.raises(ValueError, match="kind"):
        ob.smooth_max(x, 0.1, kind="softmax")


# ----------------------------------------------------------------------------- validation
def test_validation_errors():
    system, unbalances = geared_model()
    with pytest.raises(ValueError, match="method"):
        ob.peak_radius(system, unbalances, SPEEDS, PROBES, method="max")
    with pytest.raises(ValueError, match="temperature"):
        ob.peak_radius(system, unbalances, SPEEDS, PROBES, method="pnorm", temperature=0.0)
    with pytest.raises(ValueError, match="outside shaft"):
        ob.peak_radius(system, unbalances, SPEEDS, [("pinion", 9)])
    with pytest.raises(ValueError, match="not a shaft"):
        ob.peak_radius(system, unbalances, SPEEDS, [("rotor", 1)])
    with pytest.raises(ValueError, match="strictly increasing"):
        ob.peak_radius(system, unbalances, SPEEDS[::-1], PROBES)
    with pytest.raises(ValueError, match="speed table"):
        ob.peak_radius(system, unbalances, np.array([300.0, 600.0]), PROBES)
    with pytest.raises(ValueError, match="n_candidates"):
        ob.peak_radius_grad(system, unbalances, SPEEDS, PROBES, method="refine", n_candidates=0)
    with pytest.raises(ValueError, match="Probe"):
        ob.peak_radius(system, unbalances, SPEEDS, [3])
    keys, single = ob.probe_keys(system, jr.model.Probe("x", "pinion", 0))
    assert keys == (("pinion", 0),) and single
    keys, single = ob.probe_keys(system, [("pinion", 0), jr.model.Probe("y", "driver", 2)])
    assert keys == (("pinion", 0), ("driver", 2)) and not single
