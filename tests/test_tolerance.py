"""Tests for jaxrotor.design.tolerance: the closed-form worst case over unbalance angles (vs Monte
Carlo
and vs the rebuilt worst angles in a full solve), the proportional and LP allocations (vs
closed forms and scipy.optimize.linprog), gradients, no recompilation, the standards comparison.

One small geared rig (two planes on the driver, one on the driven shaft) and one 24-speed grid
are shared by all tests, so ``unbalance_response`` compiles once.

Tolerances (tests/helpers.py, "tolerances"): superposition of influence coefficients and the
closed-form worst case are sums of a few products of the same amplitudes: 1e-13 relative
(~450 EPS, for sums of up to ~50 terms of mixed signs); comparisons against a full
``unbalance_response`` solve carry the solves' forward error (error estimates ~1e-14 here):
1e-10 relative; LP / proportional allocations solve small linear programs whose optimum is a
vertex: both jaxrotor's solver and scipy's HiGHS simplex return a basic solution, exact up to
the rounding of the final basis solve (cond(B) EPS, B an O(1) random basis here), so they are
compared at 1e-10 of the objective; utilisations of 1 are ratios of two
computations of the same peak-to-peak (1e-12); finite-difference gradients state their step
(eps = 1e-8 relative: rounding EPS f / eps ~ 1e-8 of the largest component, truncation
negligible for the piecewise-linear worst case away from kinks). Grid-sampled references state
the grid's resolution.
"""

import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import EPS, assert_matches_central_difference, assert_no_recompile
from scipy.optimize import linprog

import jaxrotor as jr
from jaxrotor import units
from jaxrotor.analysis import orbits
from jaxrotor.design import standards
from jaxrotor.design import tolerance as tl
from jaxrotor.design.tolerance import simplex
from jaxrotor.model.case import Model, Probe

N_SPEEDS = 24
PLANES = (
    tl.Plane("motor", "driver", 3),
    tl.Plane("gear", "driver", 6),
    tl.Plane("impeller", "driven", 4),
)
PROBES = (
    Probe("motor", "driver", 3),
    Probe("driver brg", "driver", 5),
    Probe("driven brg", "driven", 2),
    Probe("impeller", "driven", 4),
)
LIMITS = np.array([40e-6, 40e-6, 20e-6, 20e-6])


@functools.cache
def rig() -> jr.System:
    """Driver (6 elements, bearings at nodes 1 and 5, motor disk at 3, overhung gear at 6)
    meshing with a driven shaft (4 elements, bearings at 0 and 2, overhung impeller at 4);
    anisotropic, cross-coupled, damped bearings and a damped mesh (ratio 3.4)."""
    steel = jr.Material(rho=7850.0, E=200e9, G=200e9 / 2.6)
    driver = jr.Shaft("driver", lengths=[0.1] * 6, outer_diameters=[0.05] * 6, material=steel)
    driven = jr.Shaft("driven", lengths=[0.06] * 4, outer_diameters=[0.03] * 4, material=steel)
    b1 = dict(kxx=1e7, kyy=1.5e7, kxy=1e6, kyx=-1e6, cxx=1.5e3, cyy=1.2e3)
    b2 = dict(kxx=5e6, kyy=4e6, kxy=2e5, kyx=-3e5, cxx=300.0, cyy=250.0)
    return jr.System(
        shafts=[driver, driven],
        disks=[
            jr.Disk("driver", 3, mass=8.0, Ip=0.04, It=0.022),
            jr.Disk("driver", 6, mass=2.0, Ip=0.01, It=0.005),
            jr.Disk("driven", 4, mass=0.8, Ip=1.5e-3, It=9e-4),
        ],
        bearings=[
            jr.Bearing("driver", 1, **b1),
            jr.Bearing("driver", 5, **b1),
            jr.Bearing("driven", 0, **b2),
            jr.Bearing("driven", 2, **b2),
        ],
        gears=[
            jr.GearMesh(
                "driver",
                6,
                "driven",
                1,
                driving_base_radius=0.1,
                driven_base_radius=0.1 / 3.4,
                stiffness=5e8,
                damping=2e3,
            )
        ],
    )


SPEEDS = np.linspace(50.0, 1500.0, N_SPEEDS)


@functools.cache
def influence() -> tl.Influence:
    return tl.influence_coefficients(rig(), PLANES, PROBES, SPEEDS)


def full_response(magnitudes, angles):
    ub = [
        jr.Unbalance(p.shaft, p.node, float(m), float(a))
        for p, m, a in zip(PLANES, magnitudes, angles, strict=True)
    ]
    return jr.unbalance_response(rig(), ub, SPEEDS, batch_size=N_SPEEDS)  # one batch


def superposed(infl, magnitudes, angles):
    """Per-harmonic orbit matrices (n_s, n_p, n_h, 2, 2) of the planes at given angles."""
    z = np.asarray(infl.complex_amplitudes())  # (n_s, n_p, P, 2)
    rot = np.asarray(magnitudes) * np.exp(1j * np.asarray(infl.spins) * np.asarray(angles))
    zk = np.zeros(z.shape[:2] + (2, 2), complex)
    for j, k in enumerate(infl.harmonics):
        zk[:, :, k] += rot[j] * z[:, :, j]
    return np.stack([zk.real, -zk.imag], axis=-1)


# ----------------------------------------------------------------------------- influence
def test_influence_matches_the_full_response():
    infl = influence()
    assert infl.coefficients.shape == (N_SPEEDS, len(PROBES), len(PLANES), 2, 2)
    assert infl.harmonics == (0, 0, 1) and infl.spins == (1, 1, -1)
    mags, angs = np.array([3e-4, 1e-4, 2e-5]), np.array([0.3, 2.0, -1.2])
    resp = full_response(mags, angs)
    ms = superposed(infl, mags, angs)
    np.testing.assert_allclose(
        np.asarray(tl.superpose(infl, mags, angs)), ms, rtol=1e-13, atol=1e-15 * np.abs(ms).max()
    )
    for p, probe in enumerate(PROBES):
        ref = np.asarray(resp.coefficients(probe.shaft, probe.node))
        np.testing.assert_allclose(ms[:, p], ref, rtol=1e-10, atol=1e-12 * np.abs(ref).max())


# ----------------------------------------------------------------------------- worst case
def test_worst_case_is_never_exceeded_and_is_approached_by_random_angles():
    infl = influence()
    mags = np.array([3e-4, 1e-4, 2e-5])
    worst = np.asarray(tl.worst_case_peak_to_peak(infl, mags))
    rng = np.random.default_rng(0)
    n_mc = 400
    angs = rng.uniform(0, 2 * np.pi, size=(n_mc, 3))
    ms = np.stack([superposed(infl, mags, a) for a in angs])  # (n_mc, n_s, n_p, 2, 2, 2)
    pp = 2.0 * np.asarray(orbits.max_radius_multi(ms))  # exact torus max for these angles
    ratio = pp / worst[None]
    assert ratio.max() <= 1.0 + 1e-12
    assert ratio.max(axis=0).min() > 0.99  # some sample within 1 % at every speed and probe
    # and the torus max of a full solve at random angles agrees with the superposition
    resp = full_response(mags, angs[0])
    for p, probe in enumerate(PROBES):
        np.testing.assert_allclose(
            np.asarray(resp.peak_to_peak(probe.shaft, probe.node)), pp[0, :, p], rtol=1e-10
        )


def test_worst_case_angles_attain_the_bound_in_a_full_solve():
    infl = influence()
    mags = np.array([3e-4, 1e-4, 2e-5])
    worst = np.asarray(tl.worst_case_peak_to_peak(infl, mags))
    for s, p in [(N_SPEEDS - 1, 0), (N_SPEEDS // 2, 3), (5, 2)]:
        wc = tl.worst_case_angles(infl, mags, s, p)
        np.testing.assert_allclose(wc.peak_to_peak, worst[s, p], rtol=1e-13)
        resp = full_response(mags, wc.angles)
        probe = PROBES[p]
        q0 = np.asarray(resp.time_history(probe.shaft, probe.node, [0.0], s))[0]
        # attained on the real trajectory at t = 0, pointing along phi*
        np.testing.assert_allclose(2 * np.linalg.norm(q0), worst[s, p], rtol=1e-10)
        np.testing.assert_allclose(
            q0 / np.linalg.norm(q0), [np.cos(wc.direction), np.sin(wc.direction)], atol=1e-6
        )
        np.testing.assert_allclose(
            float(resp.peak_to_peak(probe.shaft, probe.node)[s]), worst[s, p], rtol=1e-10
        )


def test_probe_direction_worst_case():
    infl = influence()
    mags = np.array([3e-4, 1e-4, 2e-5])
    angles = np.deg2rad([45.0, 135.0, 45.0, -45.0])
    worst = np.asarray(tl.worst_case_peak_to_peak(infl, mags, probe_angles=angles))
    anyd = np.asarray(tl.worst_case_peak_to_peak(infl, mags))
    assert np.all(worst <= anyd * (1 + 1e-12))
    rng = np.random.default_rng(1)
    best = np.zeros_like(worst)
    u = np.stack([np.cos(angles), np.sin(angles)], -1)  # (n_p, 2)
    for a in rng.uniform(0, 2 * np.pi, size=(300, 3)):
        ms = superposed(infl, mags, a)  # (n_s, n_p, n_h, 2, 2)
        # probe reading over independent harmonic phases: 2 sum_k |M_k^T u|
        pp = 2 * np.linalg.norm(np.einsum("spkij,pi->spkj", ms, u), axis=-1).sum(-1)
        assert np.all(pp <= worst * (1 + 1e-12))
        best = np.maximum(best, pp)
    assert (best / worst).min() > 0.99
    wc = tl.worst_case_angles(infl, mags, 7, 1, probe_angle=angles[1])
    np.testing.assert_allclose(wc.peak_to_peak, worst[7, 1], rtol=1e-13)
    resp = full_response(mags, wc.angles)
    q0 = np.asarray(resp.time_history("driver", 5, [0.0], 7))[0]
    np.testing.assert_allclose(2 * q0 @ u[1], worst[7, 1], rtol=1e-10)


def test_worst_case_gradient_and_no_recompile():
    infl = influence()
    mags = jnp.array([3e-4, 1e-4, 2e-5])
    f = lambda m: tl.worst_case_peak_to_peak(infl, m)[N_SPEEDS - 1, 0]  # noqa: E731
    g = np.asarray(jax.grad(f)(mags))
    # Central differences in relative steps (directions diag(mags)): the worst case is
    # homogeneous of degree 1 in the magnitudes and changes on their own scale (L = 1 in
    # relative units); a closed form of the influence coefficients, evaluated to ~100 EPS.
    m0 = np.asarray(mags)
    assert_matches_central_difference(
        g * m0, f, m0, np.diag(m0), scale=1.0, noise=100 * EPS, label="worst-case fd"
    )
    tl.worst_case_peak_to_peak(infl, mags)
    with assert_no_recompile("_worst_pp_any"):
        tl.worst_case_peak_to_peak(infl, 2.0 * mags)
        tl.scale_factor(infl, 3.0 * mags, LIMITS)


# ----------------------------------------------------------------------------- allocations
def test_proportional_allocation_touches_the_limit():
    infl = influence()
    res = tl.permissible_unbalance(infl, LIMITS)
    np.testing.assert_allclose(res.utilisation.max(), 1.0, rtol=1e-12)
    np.testing.assert_allclose(res.magnitudes, res.scale * res.single_plane, rtol=1e-14)
    assert 0 < res.scale <= 1.0
    # the single-plane allowances: each plane alone touches a limit
    for j in range(3):
        alone = np.zeros(3)
        alone[j] = res.single_plane[j]
        util = np.asarray(tl.worst_case_peak_to_peak(infl, alone)) / LIMITS
        np.testing.assert_allclose(util.max(), 1.0, rtol=1e-12)
    # user weights: U = s w with s the closed-form min ratio
    w = np.array([1e-4, 1e-4, 1e-5])
    res_w = tl.permissible_unbalance(infl, LIMITS, weights=w)
    pp = np.asarray(tl.worst_case_peak_to_peak(infl, w))
    np.testing.assert_allclose(res_w.scale, (LIMITS / pp).min(), rtol=1e-14)
    speed, probe = res_w.binding
    assert probe in [p.name for p in PROBES] and speed in SPEEDS
    assert "Permissible residual unbalance" in str(res_w)


def test_scale_factor_gradient():
    infl = influence()
    w = jnp.array([1e-4, 1e-4, 1e-5])
    f = lambda m: tl.scale_factor(infl, m, LIMITS)  # noqa: E731
    g = np.asarray(jax.grad(f)(w))
    # the scale factor is homogeneous of degree -1 in the weights: the model of the worst case
    w0 = np.asarray(w)
    assert_matches_central_difference(
        g * w0, f, w0, np.diag(w0), scale=1.0, noise=100 * EPS, label="scale factor fd"
    )


def _synthetic(amplitudes, harmonics=(0, 0), speeds=(1.0,)):
    """Influence of planes giving forward circular orbits of radius a (m/(kg m)) at one probe."""
    a = np.asarray(amplitudes, dtype=np.float64)  # (n_s, P)
    m = a[..., None, None] * np.eye(2)  # circle: [[a, 0], [0, a]]
    planes = tuple(tl.Plane(f"p{j}", "s", j) for j in range(a.shape[-1]))
    return tl.Influence(
        planes=planes,
        probes=(Probe("probe", "s", 0),),
        harmonics=harmonics,
        spins=(1,) * len(harmonics),
        speeds=jnp.asarray(speeds),
        coefficients=jnp.asarray(m[:, None]),
    )


def test_jeffcott_closed_form():
    # One plane on an isotropic Jeffcott rotor: forward circle of radius
    # |X| = U w^2 / |k - m w^2 + i c w| (notes 5.1), so U_per = (L/2) / max_w |X/U|.
    m, k, zeta = 10.0, 1e6, 0.02
    c = 2 * zeta * math.sqrt(k * m)
    w = np.linspace(200.0, 450.0, 251)
    gain = w**2 / np.abs(k - m * w**2 + 1j * c * w)
    infl = _synthetic(gain[:, None], harmonics=(0,), speeds=w)
    lim = 50e-6
    res = tl.permissible_unbalance(infl, [lim])
    np.testing.assert_allclose(res.magnitudes[0], lim / 2 / gain.max(), rtol=1e-12)
    # |X|/e = m gain peaks at 1/(2 zeta sqrt(1 - zeta^2)) = 25.005 (notes 5.1); the 1 rad/s grid
    # samples the peak 0.16 % low (the grid must resolve the resonances)
    np.testing.assert_allclose(m * gain.max(), 1 / (2 * zeta * math.sqrt(1 - zeta**2)), rtol=2e-3)
    lp = tl.permissible_unbalance(infl, [lim], method="lp")
    np.testing.assert_allclose(lp.magnitudes, res.magnitudes, rtol=1e-12)


def test_two_planes_on_one_shaft_add_in_phase_and_the_lp_picks_a_vertex():
    a = np.array([[2.0, 5.0]])  # two planes, same shaft, circles of radius 2 U1 and 5 U2
    infl = _synthetic(a)
    lim = [1.0]
    np.testing.assert_allclose(
        np.asarray(tl.worst_case_peak_to_peak(infl, [0.1, 0.1])), [[2 * (0.2 + 0.5)]], rtol=1e-14
    )
    w = np.array([1.0, 1.0])
    prop = tl.permissible_unbalance(infl, lim, weights=w)
    np.testing.assert_allclose(prop.magnitudes, [1 / 14, 1 / 14], rtol=1e-12)
    lp = tl.permissible_unbalance(infl, lim, weights=w, method="lp")  # max U1 + U2
    np.testing.assert_allclose(lp.magnitudes, [0.25, 0.0], atol=1e-13)
    lp = tl.permissible_unbalance(infl, lim, weights=w, method="lp", objective=[1.0, 3.0])
    np.testing.assert_allclose(lp.magnitudes, [0.0, 0.1], atol=1e-13)
    lp = tl.permissible_unbalance(infl, lim, weights=w, method="lp", minimum=[0.0, 0.05])
    np.testing.assert_allclose(lp.magnitudes, [0.125, 0.05], rtol=1e-12)
    with pytest.raises(ValueError, match="lower bounds alone exceed"):
        tl.permissible_unbalance(infl, lim, weights=w, method="lp", minimum=[0.0, 0.2])


def test_lp_on_the_rig_against_linprog():
    infl = influence()
    res = tl.permissible_unbalance(infl, LIMITS, method="lp")
    prop = tl.permissible_unbalance(infl, LIMITS)
    w = res.weights
    assert res.utilisation.max() <= 1.0 + 1e-12
    np.testing.assert_allclose(res.utilisation.max(), 1.0, rtol=1e-12)
    obj = lambda u: float(np.sum(u / w))  # noqa: E731
    assert obj(res.magnitudes) >= obj(prop.magnitudes) * (1 - 1e-12)
    # reference: scipy on a fine direction grid (an outer approximation: an upper bound)
    n_phi = 720
    phi = np.arange(n_phi) * np.pi / n_phi
    c = np.asarray(infl.coefficients)  # (n_s, n_p, P, 2, 2)
    v = (
        c[..., 0, :][:, :, None] * np.cos(phi)[None, None, :, None, None]
        + c[..., 1, :][:, :, None] * np.sin(phi)[None, None, :, None, None]
    )
    a = (2 * np.linalg.norm(v, axis=-1) / LIMITS[None, :, None, None]).reshape(-1, 3)
    ref = linprog(-1 / w, A_ub=a, b_ub=np.ones(a.shape[0]), bounds=[(0, None)] * 3, method="highs")
    assert ref.status == 0
    upper = -ref.fun
    assert obj(res.magnitudes) <= upper * (1 + 1e-9)
    assert obj(res.magnitudes) >= upper * math.cos(math.pi / 128) * (1 - 1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_lp_solver_matches_linprog(seed):
    rng = np.random.default_rng(seed)
    m, n = rng.integers(5, 60), rng.integers(2, 6)
    a = rng.uniform(0, 1, size=(m, n)) * (rng.uniform(size=(m, n)) < 0.7)
    a[0] = rng.uniform(0.1, 1, n)  # bounded
    b = rng.uniform(0.5, 1.5, m)
    c = rng.uniform(0.1, 2, n)
    y = simplex.lp_max(c, a, b)
    ref = linprog(-c, A_ub=a, b_ub=b, bounds=[(0, None)] * n, method="highs")
    np.testing.assert_allclose(c @ y, -ref.fun, rtol=1e-10)
    assert np.all(a @ y <= b * (1 + 1e-12)) and np.all(y >= 0)
    # degenerate: duplicated rows and rows through the same vertex
    a2 = np.vstack([a, a[:3], 0.5 * a[:2]])
    b2 = np.concatenate([b, b[:3], 0.5 * b[:2]])
    np.testing.assert_allclose(c @ simplex.lp_max(c, a2, b2), -ref.fun, rtol=1e-10)


# ----------------------------------------------------------------------------- standards
def test_journal_and_plane_loads():
    system = rig()
    loads = tl.journal_loads(system, "driver")
    total = tl.shaft_mass(system, "driver")
    np.testing.assert_allclose(total, 7850 * math.pi / 4 * 0.05**2 * 0.6 + 10.0, rtol=1e-14)
    np.testing.assert_allclose(sum(loads.values()), total, rtol=1e-14)
    # moments about bearing 1 (x = 0.1): shaft 2.31 kg at 0.3, disks 8 kg at 0.3, 2 kg at 0.6
    shaft_kg = 7850 * math.pi / 4 * 0.05**2 * 0.6
    rb = (shaft_kg * 0.2 + 8.0 * 0.2 + 2.0 * 0.5) / 0.4
    np.testing.assert_allclose(loads[5], rb, rtol=1e-14)
    planes = [tl.Plane("a", "driver", 2), tl.Plane("b", "driver", 6), PLANES[2]]
    w = tl.plane_loads(system, planes)
    np.testing.assert_allclose(w[:2], [total - rb, rb], rtol=1e-14)  # nearest journals
    np.testing.assert_allclose(w[2], tl.shaft_mass(system, "driven"), rtol=1e-14)
    # two planes nearest the same journal share it; the other journal goes to the nearer plane
    w = tl.plane_loads(system, [tl.Plane("a", "driver", 0), tl.Plane("b", "driver", 2)])
    np.testing.assert_allclose(w, [0.5 * (total - rb), 0.5 * (total - rb) + rb], rtol=1e-14)
    with pytest.raises(ValueError, match="overhung"):
        tl.plane_loads(system, [tl.Plane("a", "driven", 1), tl.Plane("b", "driven", 4)])


def test_compare_with_standards():
    system = rig()
    res = tl.permissible_unbalance(influence(), LIMITS)
    mcs = 1200.0
    cmp = tl.compare_with_standards(res, system, mcs)
    w = tl.plane_loads(system, PLANES)
    n = np.array([mcs, mcs, 3.4 * mcs])
    np.testing.assert_allclose(
        [r.api for r in cmp.rows], 6350e-6 * w / units.rad_s_to_rpm(n), rtol=1e-12
    )
    iso_driver = standards.iso_permissible_unbalance("G2.5", tl.shaft_mass(system, "driver"), mcs)
    np.testing.assert_allclose(cmp.rows[0].iso + cmp.rows[1].iso, float(iso_driver), rtol=1e-12)
    np.testing.assert_allclose(cmp.utilisation["optimum"], 1.0, rtol=1e-12)
    # the utilisations are linear in the magnitudes
    pp = np.asarray(tl.worst_case_peak_to_peak(influence(), [r.api for r in cmp.rows]))
    np.testing.assert_allclose(cmp.utilisation["API"], (pp / LIMITS).max(), rtol=1e-12)
    text = str(cmp)
    assert "API 4W/N" in text and "ISO G2.5" in text


def test_model_tolerance_and_api_limits():
    system = rig()
    model = Model(
        name="rig",
        system=system,
        unbalances=[jr.Unbalance(p.shaft, p.node, 1e-4) for p in PLANES],
        probes=PROBES,
        speed_range=(50.0, 1500.0),
        rated_speed=1200.0,
    )
    lim = tl.api_probe_limits(system, PROBES, 1200.0)
    np.testing.assert_allclose(lim[0], float(standards.api_vibration_limit(1200.0)), rtol=1e-14)
    np.testing.assert_allclose(
        lim[2], float(standards.api_vibration_limit(3.4 * 1200.0)), rtol=1e-12
    )
    res = tl.model_tolerance(model, n_speeds=N_SPEEDS)
    assert [p.name for p in res.influence.planes] == [
        "driver node 3",
        "driver node 6",
        "driven node 4",
    ]
    np.testing.assert_allclose(res.limits, lim, rtol=1e-14)
    np.testing.assert_allclose(res.utilisation.max(), 1.0, rtol=1e-12)


def test_validation_errors():
    infl = influence()
    with pytest.raises(ValueError, match="one value"):
        tl.worst_case_peak_to_peak(infl, [1.0, 2.0])
    with pytest.raises(ValueError, match=">= 0"):
        tl.worst_case_peak_to_peak(infl, [1.0, -2.0, 0.0])
    with pytest.raises(ValueError, match="limits"):
        tl.permissible_unbalance(infl, [1.0, 2.0])
    with pytest.raises(ValueError, match="probe_angles"):
        tl.worst_case_peak_to_peak(infl, [1.0, 1.0, 1.0], probe_angles=[0.0])
    with pytest.raises(ValueError, match="method"):
        tl.permissible_unbalance(infl, LIMITS, method="simplex")
    with pytest.raises(ValueError, match="merge them"):
        tl.influence_coefficients(rig(), [PLANES[0], tl.Plane("x", "driver", 3)], PROBES, SPEEDS)
    with pytest.raises(ValueError, match="outside shaft"):
        tl.influence_coefficients(rig(), [tl.Plane("x", "driver", 40)], PROBES, SPEEDS)
