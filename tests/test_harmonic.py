"""Tests for jaxrotor.analysis.harmonic: the multi-frequency unbalance response over a speed grid.

References are independent of ``jaxrotor.analysis.harmonic``: closed forms (Jeffcott rotors,
physics notes
5.1-5.2), dense numpy solves with forces projected from the physical time-domain force, and
separate single-shaft systems. The time-domain check is in ``test_time_domain.py``.

Compile budget: every distinct system structure (or grid length) compiles the sweep once, so the
tests share a few module-level responses: the Jeffcott rotor (3 speeds; the isotropic, anisotropic
and undamped cases differ only in values), the geared rig of ``helpers.rig`` (24 speeds), its
uncoupled variant and two single-shaft systems (4 speeds), a three-shaft train and the
dual-spool example.
"""

from __future__ import annotations

import dataclasses
import re

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import (
    EPS,
    POST_EPS,
    RIG_KM,
    RIG_RB1,
    RIG_RB2,
    assert_close_by_estimate,
    assert_matches_central_difference,
    assert_no_recompile,
    cached_rig,
    componentwise_error_bound,
    estimate_bound,
    lateral_index,
    replace_leaf,
    within,
)

import jaxrotor as jr
from jaxrotor.analysis import harmonic, orbits
from jaxrotor.examples import dual_spool, jeffcott

UM = 1e-6
RATIOS = (0.5, 1.0, 2.0)

# ----------------------------------------------------------------------------- references


def jeffcott_closed_form(w, m=10.0, kx=1e6, ky=1e6, zeta=0.02, e=100e-6):
    """Notes 5.2 (5.1 for kx = ky): X = m e w^2/(kx - m w^2 + i c w), Y = -i m e w^2/(...)."""
    c = 2.0 * zeta * np.sqrt(kx * m)
    f = m * e * w**2
    return f / (kx - m * w**2 + 1j * c * w), -1j * f / (ky - m * w**2 + 1j * c * w)


def physical_forces(system, unbalances, speed, signed_speeds, n_samples=8):
    """Complex amplitudes F (n_shafts, n_dof), ``f(t) = sum_k Re(F_k e^{i w_k t})``, projected
    from the time-domain force of each unbalance: ``m e Omega_s^2 (cos, sin)(phi + Omega_s t)``
    with the signed shaft speed ``Omega_s = signed_speeds[s] * speed``, ``w_s = |Omega_s|``.
    ``F = (2/N) sum_j f(t_j) e^{-i w t_j}`` over one period is exact for N >= 3."""
    names = [s.name for s in system.shafts]
    out = np.zeros((len(names), system.n_dof), dtype=complex)
    for u in unbalances:
        k = names.index(u.shaft)
        om = signed_speeds[k] * speed
        w = abs(om)
        t = np.arange(n_samples) / n_samples * 2 * np.pi / w
        me, phi = float(u.magnitude), float(u.angle)
        fx = me * om**2 * np.cos(phi + om * t)
        fy = me * om**2 * np.sin(phi + om * t)
        proj = 2.0 / n_samples * np.exp(-1j * w * t)
        iu = system.dof(u.shaft, u.node, "u")
        out[k, iu] += proj @ fx
        out[k, iu + 1] += proj @ fy
    return out


def dense_reference(system, unbalances, speeds, signed_speeds):
    """Z (n_speeds, n_shafts, n_dof): np.linalg.solve of K - w^2 M + i w (C + G) per speed and
    harmonic, matrices from jr.assemble at each driving speed; and the first-order componentwise
    forward-error bound of each solve (``helpers.componentwise_error_bound``, same shape)."""
    out, bounds = [], []
    for speed in speeds:
        M, K, C, G = (np.asarray(x) for x in jr.assemble(system, speed))
        F = physical_forces(system, unbalances, speed, signed_speeds)
        row, brow = [], []
        for k, r in enumerate(signed_speeds):
            w = abs(r) * speed
            d = K - w**2 * M + 1j * w * (C + G)
            row.append(np.linalg.solve(d, F[k]))
            d_abs = np.abs(K) + w**2 * np.abs(M) + w * np.abs(C + G)
            brow.append(componentwise_error_bound(d, d_abs, row[-1], F[k]))
        out.append(row)
        bounds.append(brow)
    return np.asarray(out), np.asarray(bounds)


def rel_err(a, b):
    """Normwise relative difference max|a - b| / max|b| over the last axis."""
    a, b = np.asarray(a), np.asarray(b)
    return np.abs(a - b).max(axis=-1) / np.abs(b).max(axis=-1)


# ----------------------------------------------------------------------------- shared cases
RIG_SPEEDS = np.linspace(10.0, 1700.0, 24)  # the driven bearing table ends at 6000 rad/s
RIG_SIGNED = (1.0, -RIG_RB1 / RIG_RB2)  # from the gear geometry: the driven shaft counter-rotates
RIG_UNBALANCES = (
    jr.Unbalance("driver", 2, 1e-4, 0.3),
    jr.Unbalance("driver", 4, 4e-5, 2.0),
    jr.Unbalance("driven", 3, 2e-5, 1.0),
)


@pytest.fixture(scope="module")
def jeff():
    model = jeffcott.build()
    wn = jeffcott.natural_frequency()
    speeds = np.array(RATIOS) * wn
    return model, speeds, jr.unbalance_response(model.system, model.unbalances, speeds)


@pytest.fixture(scope="module")
def rig_resp():
    return jr.unbalance_response(cached_rig(), RIG_UNBALANCES, RIG_SPEEDS)


# ----------------------------------------------------------------------------- Jeffcott
def test_isotropic_jeffcott_amplitude_phase_and_forward_circle(jeff):
    model, speeds, resp = jeff
    z = np.asarray(resp.complex_amplitudes("rotor", 0))[:, 0]  # (3, [U, V])
    r, zeta, e = np.array(RATIOS), 0.02, 100e-6
    amp = e * r**2 / np.sqrt((1 - r**2) ** 2 + (2 * zeta * r) ** 2)
    lag = np.degrees(np.arctan2(2 * zeta * r, 1 - r**2))
    # Error model: the model equals the closed form up to the stub shaft (mass 1e-16 of the
    # disk, examples/jeffcott.py), so the difference is the solve's forward error, bounded by
    # its error estimate (x SCE_FACTOR), plus the rounding of the closed form (a dozen
    # operations: POST_EPS). A phase error in radians is at most the relative error of z.
    err = np.asarray(resp.error_estimate)[:, 0]
    assert np.all(err < 1e-12)  # damped, cond ~ 1/(2 zeta) = 25: the estimate is ~1e-15
    rel = estimate_bound(err, 0.0, 1.0)
    within(np.abs(np.abs(z[:, 0]) - amp), rel * amp, "jeffcott |U|")
    within(np.abs(np.radians(-np.angle(z[:, 0], deg=True) - lag)), rel, "jeffcott phase")
    # the notes print 3 decimals: half a unit of the last printed digit
    np.testing.assert_allclose(amp / UM, [33.321, 2500.0, 133.286], atol=5e-4)  # notes 5.1
    np.testing.assert_allclose(lag, [1.528, 90.0, 178.472], atol=5e-4)
    # Forward circle: V = -i U, i.e. v lags u by 90 deg; ellipse axes equal, whirl +1. U and V
    # come from one solve: they differ from the exact circle by its forward error.
    within(np.abs(z[:, 1] + 1j * z[:, 0]), rel * np.abs(z[:, 0]), "jeffcott circle")
    ax = orbits.ellipse_axes(np.asarray(resp.coefficients("rotor", 0))[:, 0])
    # minor = |det A| / major has no cancellation: it deviates from major by the deviation of
    # V from -i U (above), relative
    within(np.abs(ax.minor - ax.major), 2 * rel * ax.major, "jeffcott minor = major")
    np.testing.assert_array_equal(ax.whirl, [1, 1, 1])  # an integer
    within(np.abs(resp.max_radius("rotor", 0) - amp), 2 * rel * amp, "jeffcott max_radius")


def test_anisotropic_jeffcott_semi_axes_and_backward_whirl_between_criticals(jeff):
    # Notes 5.2 print w = 300.42 and 347.85 rad/s: they are 0.95 w_n and 1.1 w_n rounded (the
    # printed axes follow from the unrounded speeds; at 300.42 exactly the major axis is 863.885).
    speeds = np.array([0.95, 1.1, 1.3]) * jeffcott.natural_frequency()  # 3 speeds: no recompile
    # printed to 2 decimals: half a unit of the last printed digit
    np.testing.assert_allclose(speeds[:2], [300.42, 347.85], atol=5e-3)
    model = jeffcott.build(ky=jeffcott.STIFFNESS_Y_ANISOTROPIC)
    resp = jr.unbalance_response(model.system, model.unbalances, speeds)
    ax = orbits.ellipse_axes(np.asarray(resp.coefficients("rotor", 0))[:, 0])
    X, Y = jeffcott_closed_form(speeds, ky=1.5e6)
    # q_x + i q_y = R+ e^{i(wt + .)} + R- e^{-i(wt + .)}: forward R+ = |X + iY|/2, backward
    # R- = |X - iY|/2 (the notes' "R-+ = |X -+ iY|/2" pair); semi-axes R+ + R-, |R+ - R-|.
    r_fwd, r_bwd = np.abs(X + 1j * Y) / 2, np.abs(X - 1j * Y) / 2
    # Error model: the solve's forward error (estimate x SCE_FACTOR, relative to max(|U|, |V|))
    # carried into R+ and R- (each a norm of a combination of U and V, so its absolute error is
    # at most the absolute error of (U, V)); minor = |R+ - R-| keeps that absolute error.
    err = np.asarray(resp.error_estimate)[:, 0]
    zmax = np.maximum(np.abs(X), np.abs(Y))
    tol = 2 * estimate_bound(err, 0.0, zmax)
    within(np.abs(ax.major - (r_fwd + r_bwd)), tol, "anisotropic major")
    within(np.abs(ax.minor - np.abs(r_fwd - r_bwd)), tol, "anisotropic minor")
    np.testing.assert_allclose(ax.major[:2] / UM, [863.698, 594.986], atol=5e-4)  # notes 5.2
    np.testing.assert_allclose(ax.minor[:2] / UM, [143.435, 366.330], atol=5e-4)
    # integers (the closed form's R+ - R- is far from 0 at these speeds)
    assert ax.whirl[0] == 1 and ax.whirl[1] == -1  # backward between the two criticals
    assert r_fwd[0] > r_bwd[0] and r_fwd[1] < r_bwd[1]


# ----------------------------------------------------------------------------- dense reference
def test_compiled_sweep_equals_numpy_per_speed_dense_solve(rig_resp):
    """Geared rig, unbalances on both shafts, speed-table bearings (one clamped), damped mesh."""
    system = cached_rig()
    ref, bound = dense_reference(system, RIG_UNBALANCES, RIG_SPEEDS, RIG_SIGNED)
    z = np.asarray(rig_resp.amplitudes)
    assert z.shape == (len(RIG_SPEEDS), 2, system.n_dof)
    # Error model: numpy's LU has a forward error of the same size as the sweep's, which the
    # sweep's error estimate bounds (x SCE_FACTOR) for both (same matrix and conditioning); the
    # reference's force projection (8-point DFT) adds ~8 EPS, in POST_EPS.
    err = np.asarray(rig_resp.error_estimate)
    assert_close_by_estimate(z, ref, err, err, "rig vs numpy (u, v)")
    # every DOF (rotations and twists too): the componentwise bound of the reference solve,
    # for each of the two solves of the same equations (+ POST_EPS for the force projection)
    within(np.abs(z - ref), 2 * bound + POST_EPS * np.abs(ref), "rig vs numpy (all DOFs)")
    # the ratio r_2 = -rb1/rb2 is one division: <= EPS relative (as is each frequency)
    np.testing.assert_allclose(rig_resp.ratios, RIG_SIGNED, rtol=EPS)
    np.testing.assert_allclose(
        rig_resp.frequencies,
        np.abs(np.array(RIG_SIGNED))[None, :] * RIG_SPEEDS[:, None],
        rtol=2 * EPS,
    )
    assert err.max() < 1e-10  # damped rig away from singularity: far below singular_tol
    # LU with partial pivoting (refined block solve) is backward stable: a backward error of a
    # few units of roundoff, and the block solver accepts <= BLOCK_BACKWARD_TOL (45 u)
    assert np.asarray(rig_resp.residual).max() <= harmonic.BLOCK_BACKWARD_TOL


def test_paper_coefficients_reproduce_the_time_history(rig_resp):
    i = 7
    w1, w2 = np.asarray(rig_resp.frequencies)[i]
    t = np.linspace(0.0, 6 * np.pi / RIG_SPEEDS[i], 257)
    for shaft, node in (("driver", 3), ("driven", 1)):
        c = {k: float(v[i]) for k, v in rig_resp.paper_coefficients(shaft, node).items()}
        q1 = (
            c["a1"] * np.cos(w1 * t)
            + c["b1"] * np.sin(w1 * t)
            + c["c1"] * np.cos(w2 * t)
            + c["d1"] * np.sin(w2 * t)
        )
        q2 = (
            c["a2"] * np.cos(w1 * t)
            + c["b2"] * np.sin(w1 * t)
            + c["c2"] * np.cos(w2 * t)
            + c["d2"] * np.sin(w2 * t)
        )
        q = np.asarray(rig_resp.time_history(shaft, node, t, i))
        # Error model: two evaluations of the same 4-term sum from the same coefficients; each
        # cos/sin of an argument w t errs by ~(|w t| + 1) EPS (the argument's own rounding), so
        # the sums differ by <= 4 terms x (max|w t| + 4) EPS x sum of |coefficients|.
        size = [sum(abs(v) for k, v in c.items() if k.endswith(j)) for j in "12"]
        tol = 4 * (max(w1, w2) * t[-1] + 4) * EPS * np.array(size)
        within(np.abs(q - np.stack([q1, q2], axis=1)), tol, "time history vs Eq. 7")
        # and Eq. (9)-(10) with the orbit coefficients of orbits: q = A p(w1 t) + B p(w2 t)
        cm = np.asarray(rig_resp.coefficients(shaft, node))[i]
        q_orb = np.asarray(orbits.orbit_displacement(cm[0], cm[1], w1 * t, w2 * t))
        within(np.abs(q - q_orb), tol, "time history vs Eq. 9-10")


# ----------------------------------------------------------------------------- uncoupled
def test_uncoupled_equals_each_shaft_solved_as_its_own_system():
    rig = cached_rig()
    speeds = np.array([0.0, 200.0, 900.0, 1500.0])
    resp = jr.unbalance_response(rig, RIG_UNBALANCES, speeds, coupled=False)
    assert resp.system.gears == ()
    ratio = float(np.asarray(rig.speed_ratios())[1])
    alone, errs = {}, {}
    for i, shaft in enumerate(rig.shafts):
        own = shaft if i == 0 else dataclasses.replace(shaft, speed_ratio=ratio)
        sub = jr.System(
            shafts=[own],
            disks=[d for d in rig.disks if d.shaft == shaft.name],
            bearings=[b for b in rig.bearings if b.shaft == shaft.name],
        )
        ub = [u for u in RIG_UNBALANCES if u.shaft == shaft.name]
        alone_resp = jr.unbalance_response(sub, ub, speeds)
        alone[shaft.name] = np.asarray(alone_resp.amplitudes)[:, 0]
        errs[shaft.name] = np.asarray(alone_resp.error_estimate)[:, 0]
    z, err = np.asarray(resp.amplitudes), np.asarray(resp.error_estimate)
    n1 = rig.topology.offsets[1]
    np.testing.assert_array_equal(z[0], 0.0)  # speed 0: no force, no response (exact zeros)
    # Error model: both sides solve the same equations (the uncoupled matrix is block diagonal
    # with the single-shaft matrices as blocks) in a different order of operations (block vs
    # dense solver, other batch), so they agree to the sum of their forward errors.
    # u, v: the solves' own error estimates (which cover the lateral DOFs only).
    for k, (name, part) in enumerate((("driver", slice(0, n1)), ("driven", slice(n1, None)))):
        a, b = z[1:, k, part], alone[name][1:]
        assert_close_by_estimate(a, b, err[1:, k], errs[name][1:], f"uncoupled {name}")
        # theta_x, theta_y: the first-order componentwise forward-error bound of each solve
        # (helpers.componentwise_error_bound, from the uncoupled matrices at each speed, which
        # are also the blocks of the single-shaft systems), for both sides.
        tilt = np.flatnonzero(np.tile([False, False, True, True, False], b.shape[-1] // 5))
        w = np.abs(np.asarray(resp.system.speed_ratios())[k]) * speeds[1:]
        for i, wk in enumerate(w):
            M, K, C, G = (np.asarray(x) for x in jr.assemble(resp.system, speeds[1 + i]))
            d = K - wk**2 * M + 1j * wk * (C + G)
            d_abs = np.abs(K) + wk**2 * np.abs(M) + wk * np.abs(C + G)
            zk = z[1 + i, k]
            bound = componentwise_error_bound(d, d_abs, zk, d @ zk)[part]
            within(np.abs(a[i] - b[i])[tilt], 2.0 * bound[tilt], f"uncoupled {name} tilts")
        # theta_z: without the mesh the twist is coupled to nothing (shaft torsion, disks and
        # bearings do not touch bending) and unforced, so both solves give exact zeros.
        np.testing.assert_array_equal(a[:, 4::5], 0.0)
        np.testing.assert_array_equal(b[:, 4::5], 0.0)
    np.testing.assert_array_equal(z[:, 0, n1:], 0.0)  # no coupling left: exact zeros
    np.testing.assert_array_equal(z[:, 1, :n1], 0.0)


# ----------------------------------------------------------------------------- singular
def test_undamped_resonance_on_the_grid_raises_and_check_false_returns_raw_values(jeff):
    model = jeffcott.build(zeta=0.0)
    wn = jeffcott.natural_frequency()
    speeds = np.array(RATIOS) * wn  # the middle point is exactly sqrt(k/m)
    with pytest.raises(jr.SingularResponseError, match=r"316\.227766\d* rad/s") as info:
        jr.unbalance_response(model.system, model.unbalances, speeds)
    assert "harmonic of shaft 'rotor'" in str(info.value) and "check=False" in str(info.value)
    resp = jr.unbalance_response(model.system, model.unbalances, speeds, check=False)
    z = np.asarray(resp.dof_amplitudes("rotor", 0, "u"))[:, 0]
    err = np.asarray(resp.error_estimate)[:, 0]
    assert not np.isfinite(z[1]) or (err[1] > 1e-3 and abs(z[1]) > 1e4 * 100e-6)
    r = np.array(RATIOS)[[0, 2]]
    exact = 100e-6 * r**2 / (1 - r**2)  # raw values away from the resonance are right
    assert np.all(err[[0, 2]] < 1e-12)
    within(np.abs(z[[0, 2]] - exact), estimate_bound(err[[0, 2]], 0.0, np.abs(exact)), "raw")
    # A grid point 1e-9 off the resonance: 1 - r^2 = 2e-9, so cond ~ 5e8 and the error is
    # ~ u cond = 5.5e-8; the estimate is within SCE's factor ~10 of it (hence 1e-9..1e-6), and
    # below singular_tol: no error.
    near = jr.unbalance_response(model.system, model.unbalances, speeds * [1, 1 + 1e-9, 1])
    assert 1e-9 < float(near.error_estimate[1, 0]) < 1e-6


# ----------------------------------------------------------------------------- gradients
def test_gradients_wrt_bearing_and_mesh_stiffness_match_central_differences(rig_resp):
    """d/dp of (a) max_radius at the driven gear node and (b) |U| of the driver gear node due to
    the driven unbalance (it reaches the driver only through the mesh), at one speed; p = the
    kxx of a constant bearing and the mesh stiffness. Reverse mode (jax.jacrev: jax.grad of both
    outputs in one compile) vs central differences (helpers.central_difference)."""
    rig, i = cached_rig(), 12
    p0 = np.array([RIG_KM, 2e6])

    def outputs(p):
        system = replace_leaf(rig, ".gears[0].stiffness", p[0])
        system = replace_leaf(system, ".bearings[3].kxx", p[1])
        resp = jr.unbalance_response(system, RIG_UNBALANCES, RIG_SPEEDS)
        return jnp.stack(
            [resp.max_radius("driven", 1)[i], jnp.abs(resp.dof_amplitudes("driver", 3, "u")[i, 1])]
        )

    grad = np.asarray(jax.jit(jax.jacrev(outputs))(jnp.asarray(p0)))  # (2 outputs, 2 params)
    # Central differences in relative steps (directions diag(p0)): the response changes on the
    # scale L = p/10 of each parameter near the mode (|f3| <= |f| / L^3), and carries the
    # solves' relative rounding, ~1e-13 (cond ~ 1e3 near the mode): eta = 1e3 EPS.
    # The bound is in units of |f| / L (helpers.assert_matches_central_difference).
    assert_matches_central_difference(
        (grad * p0[None, :]).T, outputs, p0, np.diag(p0), scale=0.1, noise=1e3 * EPS, label="fd"
    )
    # the sensitivities are not negligible (so the comparison means something)
    rel = np.abs(grad) * p0[None, :] / np.asarray(outputs(p0))[:, None]
    assert rel.min() > 1e-2


# ----------------------------------------------------------------------------- three shafts
def test_three_shaft_train_gives_three_harmonics():
    """A bull gear driving two pinions (as in an integrally geared compressor)."""
    steel = jr.Material(rho=7850.0, E=200e9, G=200e9 / 2.6)
    rb, rb_a, rb_b = 0.12, 0.04, 0.03

    def bearing(shaft, node, k):
        return jr.Bearing(
            shaft, node, kxx=k, kyy=1.3 * k, kxy=0.1 * k, cxx=2e-4 * k, cyy=2.5e-4 * k
        )

    system = jr.System(
        shafts=[
            jr.Shaft("bull", [0.12] * 3, [0.06] * 3, material=steel),
            jr.Shaft("pinion_a", [0.07] * 2, [0.03] * 2, material=steel),
            jr.Shaft("pinion_b", [0.06] * 2, [0.025] * 2, material=steel),
        ],
        disks=[
            jr.Disk("bull", 2, 8.0, 0.06, 0.03),
            jr.Disk("pinion_a", 1, 0.5, 4e-4, 2e-4),
            jr.Disk("pinion_b", 1, 0.3, 1.5e-4, 8e-5),
            jr.Disk("pinion_a", 2, 1.2, 2e-3, 1e-3),
        ],
        bearings=[
            bearing("bull", 0, 5e7),
            bearing("bull", 3, 5e7),
            bearing("pinion_a", 0, 1e7),
            bearing("pinion_a", 2, 1e7),
            bearing("pinion_b", 0, 8e6),
            bearing("pinion_b", 2, 8e6),
        ],
        gears=[
            jr.GearMesh(
                "bull",
                2,
                "pinion_a",
                1,
                driving_base_radius=rb,
                driven_base_radius=rb_a,
                stiffness=4e8,
                damping=1e3,
            ),
            jr.GearMesh(
                "bull",
                2,
                "pinion_b",
                1,
                driving_base_radius=rb,
                driven_base_radius=rb_b,
                stiffness=3e8,
                damping=1e3,
                center_angle=np.deg2rad(-30.0),
            ),
        ],
    )
    unb = (
        jr.Unbalance("bull", 2, 2e-4),
        jr.Unbalance("pinion_a", 2, 1e-5, 1.0),
        jr.Unbalance("pinion_b", 1, 5e-6, 2.0),
    )
    speeds = np.array([0.0, 150.0, 400.0])
    resp = jr.unbalance_response(system, unb, speeds)
    signed = (1.0, -rb / rb_a, -rb / rb_b)
    assert resp.amplitudes.shape == (3, 3, system.n_dof)
    # a ratio is one division (<= EPS/2 relative) and a frequency one product more
    np.testing.assert_allclose(resp.ratios, signed, rtol=EPS)
    np.testing.assert_allclose(resp.frequencies[2], np.abs(signed) * 400.0, rtol=2 * EPS)
    ref, bound = dense_reference(system, unb, speeds[1:], signed)
    z, err = np.asarray(resp.amplitudes)[1:], np.asarray(resp.error_estimate)[1:]
    assert_close_by_estimate(z, ref, err, err, "three shafts vs numpy (u, v)")  # as for the rig
    within(np.abs(z - ref), 2 * bound + POST_EPS * np.abs(ref), "three shafts vs numpy (all)")
    # Every harmonic reaches every shaft through the meshes.
    for shaft, node in (("bull", 2), ("pinion_a", 1), ("pinion_b", 1)):
        s1 = np.linalg.svd(np.asarray(resp.coefficients(shaft, node))[2], compute_uv=False)[:, 0]
        assert np.all(s1 > 0)
        r_max = float(resp.max_radius(shaft, node)[2])
        # s1(A_k) <= r_max <= sum_k s1(A_k); both sides are a few roundings of the same
        # coefficients (SVD backward stable, r_max refined by rtsafe to 1e-15 rad, where the
        # radius is stationary): 64 EPS relative covers both
        assert s1.max() * (1 - 64 * EPS) <= r_max <= s1.sum() * (1 + 64 * EPS)
    with pytest.raises(ValueError, match="paper_coefficients"):
        resp.paper_coefficients("bull", 2)


# ----------------------------------------------------------------------------- dual spool
def test_dual_spool_inter_shaft_bearing_couples_the_spools():
    model = dual_spool.build()
    speeds = np.linspace(*model.speed_range, 16)
    resp = jr.unbalance_response(model.system, model.unbalances, speeds)
    np.testing.assert_allclose(resp.ratios, [1.0, dual_spool.HP_RATIO])
    for p in model.probes:
        c = np.asarray(resp.coefficients(p.shaft, p.node))
        r_max = np.asarray(resp.max_radius(p.shaft, p.node))
        cf = orbits.closed_form_radii(c[:, 0], c[:, 1])
        # axisymmetric spools, isotropic bearings, co-rotation: both harmonics whirl forward in
        # circles, so Eq. (26) is exact (notes 3) and r_max = R_LP + R_HP
        ax = orbits.ellipse_axes(c)
        np.testing.assert_array_equal(ax.whirl, 1)  # integers
        # Error model: the exact circles are broken only by each harmonic's solve error, at most
        # SCE_FACTOR x estimate x the harmonic's largest lateral amplitude (absolute: the
        # estimate is normwise over the nodes, a small probe amplitude gets the same absolute
        # error); minor, major, r_max and the closed form each move by <= 2 of them.
        z_uv = np.abs(np.asarray(resp.amplitudes)[..., lateral_index(model.system.n_dof)])
        dz = estimate_bound(np.asarray(resp.error_estimate), 0.0, z_uv.max(-1))  # (n_s, n_h)
        within(np.abs(ax.minor - ax.major), 2 * dz, f"dual spool {p.name} circles")
        within(np.abs(r_max - ax.major.sum(axis=1)), 2 * dz.sum(1), f"dual spool {p.name} r")
        within(np.abs(cf.r_max - r_max), 2 * dz.sum(1), f"dual spool {p.name} closed form")
        assert np.all(r_max > 0)
    # Each spool's unbalances reach the other spool only through the inter-shaft bearing.
    lp, hp = ("LP", 7), ("HP", 4)

    def cross(scale):
        m = dual_spool.build(
            isb_stiffness=scale * dual_spool.ISB_STIFFNESS,
            isb_damping=scale * dual_spool.ISB_DAMPING,
        )
        r = jr.unbalance_response(m.system, m.unbalances, speeds)
        lp_from_hp = np.abs(np.asarray(r.complex_amplitudes(*lp))[:, 1]).max()
        hp_from_lp = np.abs(np.asarray(r.complex_amplitudes(*hp))[:, 0]).max()
        return lp_from_hp, hp_from_lp

    base, weak, zero = cross(1.0), cross(1e-6), cross(0.0)
    assert min(base) > 1e-8  # the coupling matters at full stiffness (~0.1-1 um)
    # the cross response is linear in the coupling for weak coupling: 1e-6 of it, with x100
    # room for the change of the coupled modes
    assert weak[0] < 1e-4 * base[0] and weak[1] < 1e-4 * base[1]
    assert zero == (0.0, 0.0)  # exact zeros by construction: no coupling path at all


# ----------------------------------------------------------------------------- compilation
def test_second_call_with_new_values_does_not_recompile(jeff):
    model, speeds, _ = jeff
    other = jeffcott.build(mass=12.0, kx=2e6, zeta=0.05, eccentricity=50e-6)
    with assert_no_recompile("_sweep"):
        jr.unbalance_response(other.system, other.unbalances, speeds * 1.1)


def test_sweep_is_one_batched_map_without_inverse_and_memory_independent_of_grid_length(jeff):
    model, _, _ = jeff
    unb = tuple(model.unbalances)
    text = str(jax.make_jaxpr(lambda s: harmonic._sweep(model.system, unb, s, 8))(jnp.zeros(64)))
    # one scan over the batches; inside it one LU factorisation (vmapped over the 8 speeds of a
    # batch and the harmonics), not 64 unrolled solves and no matrix inverse
    assert len(re.findall(r"\bscan\[", text)) == 1
    assert len(re.findall(r"= lu\b", text)) == 1
    assert "inv" not in re.findall(r"= (\w+)", text)
    # a grid that is not a whole number of batches is padded: still one scan and one LU (no
    # remainder branch that could run concurrently with the scan), and the same numbers
    text = str(jax.make_jaxpr(lambda s: harmonic._sweep(model.system, unb, s, 4))(jnp.ones(10)))
    assert len(re.findall(r"\bscan\[", text)) == 1
    assert len(re.findall(r"= lu\b", text)) == 1
    _, speeds, resp = jeff
    padded = jr.unbalance_response(model.system, model.unbalances, speeds, batch_size=2)
    # padding changes the batch composition only: the same equations, rounded in another
    # vectorised order, so agreement to the two solves' error estimates
    err = np.asarray(resp.error_estimate)
    assert_close_by_estimate(padded.amplitudes, resp.amplitudes, err, err, "padded batch")
    sizes = {}
    for n in (64, 4096):
        compiled = harmonic._sweep_jit.lower(
            model.system, unb, jnp.linspace(1.0, 900.0, n), batch_size=8
        ).compile()
        mem = compiled.memory_analysis()
        sizes[n] = (mem.temp_size_in_bytes, mem.output_size_in_bytes)
    n_dof = model.system.n_dof
    # output grows with speeds x harmonics x DOFs; the working memory does not
    assert sizes[4096][1] >= 4096 * n_dof * 16
    assert sizes[4096][0] - sizes[64][0] < 0.1 * (sizes[4096][1] - sizes[64][1])
    assert sizes[4096][0] < 0.05 * 4096 * n_dof**2 * 16  # far below a full-grid vmap
