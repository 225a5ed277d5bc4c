"""Gear runout and static transmission error (jaxrotor.analysis.gear_excitation), with unbalances.

Validation on a small geared pair (one element per shaft, four disks, damped anisotropic
bearings with cross-coupling, a damped mesh; the driven shaft counter-rotating at 3.5 x):

* an independent frequency-domain solution in numpy: the complex amplitudes of every force from
  its physical definition (an unbalance and a gear's eccentricity turn with their shaft at its
  SIGNED speed; the eccentricity is projected on the line of action ``n`` of angle ``psi = gamma
  + s (90 deg - alpha)``; the transmission error is a cosine series in ``z_1 |Omega_1| t``; the
  mesh force is ``k_m (h.q + eps) + c_m (h.q' + eps')``, ``eps = n.(e_1 - e_2) - e_TE``), one
  dense solve of ``(K - w^2 M + i w (C + G)) Z = F`` per frequency; jaxrotor must agree with it
  to the solves' error estimates;
* scipy's DOP853 integration of the same equations, forces written out from the same
  definitions in real time, started ON the numpy steady state (so no transient of the free
  modes needs to decay: their stiffness, up to 1.2e4 rad/s, would cost 1e5 steps), over one
  driver revolution; the harmonics fitted from it must agree with both.

Error model of the time-domain comparison (relative to the largest amplitude of the compared
signal; per harmonic, times that over the harmonic's own size):

* start: the numpy solve's error (backward stable: ``cond(D_k) eps`` relative per harmonic)
  starts a free response bounded by ``kappa(V)`` times it (``V`` the eigenvectors of the
  stable state matrix: ``|e^{At}| <= kappa(V)``);
* integration: DOP853 keeps each step's local error below ``rtol |y| + atol``; without any
  cancellation the global error is at most the number of steps times that;
* fit: least squares of the known frequencies, its gain (``sqrt(samples) / sigma_min`` of the
  basis) multiplies the sample errors;
* so the amplitudes agree to ``gain (n_steps rtol + kappa(V) max cond(D_k) eps)`` (asserted to
  be below the issue's 1e-6). If the steady state were wrong (a force with the wrong sign or
  sense), the start would launch a free response of its size at the natural frequencies, which
  the fit over a period of the forcing does not absorb: ``test_a_wrong_start_is_caught``.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import (
    EPS,
    SCE_FACTOR,
    assert_close_by_estimate,
    assert_matches_central_difference,
    componentwise_error_bound,
    replace_leaf,
)
from scipy.integrate import solve_ivp

import jaxrotor as jr
from jaxrotor.analysis import gear_excitation as gx
from jaxrotor.model.excitations import GearRunout, TransmissionError

STEEL = jr.Material(rho=7850.0, E=200e9, G=200e9 / 2.6)
RB1, RB2 = 0.07, 0.02  # base radii (m): ratio 3.5 = z1 / z2 = 7 / 2
RATIO = RB1 / RB2
Z1 = 7
SPEED = 100.0  # driver speed (rad/s): driven -350 rad/s, tooth mesh 700 rad/s
KM, CM = 3e7, 3e3
ALPHA, GAMMA = np.deg2rad(20.0), np.deg2rad(90.0)  # GearMesh defaults
UNBALANCES = (("driver", 1, 2.0e-3, 0.0), ("driven", 1, 2.0e-4, 0.7))
RUNOUTS = (("driving", 6e-6, 0.4), ("driven", 4e-6, -1.1))  # gear, e (m), angle (rad)
TE_AMPS, TE_PHASES = (1.5e-6, 0.5e-6), (0.3, -0.8)  # m, rad; harmonics 1, 2 of the mesh
NODES = [("driver", 1), ("driven", 1)]  # the gears: every harmonic > 1e-3 of the largest
WINDOW = 2 * np.pi / SPEED  # s: one driver revolution (the fit separates 100 ... 1400 rad/s)
RTOL = 1e-12  # DOP853 relative tolerance


def geared_pair() -> jr.System:
    driver = jr.Shaft("driver", lengths=[0.3], outer_diameters=[0.03], material=STEEL)
    driven = jr.Shaft("driven", lengths=[0.2], outer_diameters=[0.025], material=STEEL)
    return jr.System(
        shafts=[driver, driven],
        disks=[
            jr.Disk("driver", 0, mass=2.0, Ip=0.01, It=0.006),
            jr.Disk("driver", 1, mass=3.0, Ip=0.02, It=0.012),
            jr.Disk("driven", 0, mass=0.8, Ip=1e-3, It=6e-4),
            jr.Disk("driven", 1, mass=1.0, Ip=2e-3, It=1.2e-3),
        ],
        bearings=[
            jr.Bearing("driver", 0, kxx=1e7, kyy=1.2e7, kxy=5e5, kyx=-5e5, cxx=3e3, cyy=3.5e3),
            jr.Bearing("driver", 1, kxx=1.2e7, kyy=1e7, cxx=3e3, cyy=3e3),
            jr.Bearing("driven", 0, kxx=6e6, kyy=8e6, cxx=1.5e3, cyy=1.5e3),
            jr.Bearing("driven", 1, kxx=8e6, kyy=6e6, cxx=1.5e3, cyy=1.8e3),
        ],
        gears=[
            jr.GearMesh(
                "driver",
                1,
                "driven",
                1,
                driving_base_radius=RB1,
                driven_base_radius=RB2,
                stiffness=KM,
                damping=CM,
            )
        ],
    )


def excitations():
    return dict(
        unbalances=[jr.Unbalance(*u) for u in UNBALANCES],
        runouts=[GearRunout(0, g, e, a) for g, e, a in RUNOUTS],
        transmission_errors=[TransmissionError(0, Z1, list(TE_AMPS), list(TE_PHASES))],
    )


def _geometry(system):
    psi = GAMMA + 1.0 * (np.pi / 2 - ALPHA)  # the driver spins about +Z: flank sign +1
    nvec = np.array([np.cos(psi), np.sin(psi)])
    mesh = [
        system.dof("driver", 1, "u"),
        system.dof("driver", 1, "v"),
        system.dof("driven", 1, "u"),
        system.dof("driven", 1, "v"),
        system.dof("driver", 1, "theta_z"),
        system.dof("driven", 1, "theta_z"),
    ]
    omega = {"driver": SPEED, "driven": -SPEED * RB1 / RB2}  # the driven gear turns against
    return nvec, np.r_[nvec, -nvec, RB1, RB2], mesh, omega


def numpy_harmonics(system, driven_sense: float = -1.0):
    """``[(w, Z)]``: shaft 1x (driver, driven), then TE harmonics 1, 2, by dense numpy solves,
    the forces' complex amplitudes from their definitions (``q = sum Re(Z e^{i w t})``); the
    driven gear and its unbalance turn with ``driven_sense`` (-1 is right); also the
    condition numbers of the dynamic stiffnesses."""
    M, K, C, G = (np.asarray(x) for x in jr.assemble(system, SPEED))
    nvec, h, mesh, _ = _geometry(system)
    n = M.shape[0]
    sense = {"driver": 1.0, "driven": driven_sense}
    shaft_of = {"driving": "driver", "driven": "driven"}
    out, conds = [], []
    cases = [
        ("driver", SPEED),
        ("driven", SPEED * RATIO),
        ("te1", Z1 * SPEED),
        ("te2", 2 * Z1 * SPEED),
    ]
    for name, w in cases:
        f = np.zeros(n, dtype=complex)
        eps = 0j
        if name in sense:
            for s, nd, me, ph in UNBALANCES:
                if s == name:  # m e w^2 (cos, sin)(ph + sigma w t)
                    iu = system.dof(s, nd, "u")
                    f[iu] += me * w**2 * np.exp(1j * sense[s] * ph)
                    f[iu + 1] += -1j * sense[s] * me * w**2 * np.exp(1j * sense[s] * ph)
            for gear, e, ang in RUNOUTS:
                if shaft_of[gear] == name:
                    sg = sense[name]
                    ex = e * np.exp(1j * sg * ang)
                    proj = nvec[0] * ex + nvec[1] * (-1j * sg * ex)
                    eps += proj if gear == "driving" else -proj
        else:
            k = int(name[-1]) - 1
            eps = -TE_AMPS[k] * np.exp(1j * TE_PHASES[k])
        f[mesh] -= (KM + 1j * w * CM) * eps * h
        D = K - w**2 * M + 1j * w * (C + G)
        out.append((w, np.linalg.solve(D, f), eps))
        conds.append(np.linalg.cond(D))
    return out, np.array(conds)


def time_domain(system, harmonics, rtol: float = RTOL):
    """DOP853 of ``M q'' + (C + G) q' + K q = f(t)`` over one driver revolution, from the state of
    ``harmonics`` at t = 0; forces from their definitions. Samples of q and the mesh force."""
    M, K, C, G = (np.asarray(x) for x in jr.assemble(system, SPEED))
    n = M.shape[0]
    minv = np.linalg.inv(M)  # test-side reference only: a 20 x 20 SPD mass matrix
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ K, -minv @ (C + G)]])
    nvec, h, mesh, omega = _geometry(system)
    unb = [(system.dof(s, nd, "u"), omega[s], me, ph) for s, nd, me, ph in UNBALANCES]
    run = [
        ((omega["driver"], 1.0) if g == "driving" else (omega["driven"], -1.0), e, a)
        for g, e, a in RUNOUTS
    ]
    w_mesh = Z1 * SPEED
    mh = minv[:, mesh] @ h

    def deflection(t):
        """eps(t), eps'(t): runouts turning with their shafts, minus the transmission error."""
        eps = deps = 0.0
        for (om, sign), e, ang in run:
            a = ang + om * t
            eps = eps + sign * e * (nvec[0] * np.cos(a) + nvec[1] * np.sin(a))
            deps = deps + sign * e * om * (-nvec[0] * np.sin(a) + nvec[1] * np.cos(a))
        for k, (amp, ph) in enumerate(zip(TE_AMPS, TE_PHASES, strict=True), start=1):
            eps = eps - amp * np.cos(k * w_mesh * t + ph)
            deps = deps + amp * k * w_mesh * np.sin(k * w_mesh * t + ph)
        return eps, deps

    def rhs(t, y):
        f = np.zeros(n)
        for iu, om, me, ph in unb:
            f[iu] += me * om**2 * np.cos(ph + om * t)
            f[iu + 1] += me * om**2 * np.sin(ph + om * t)
        eps, deps = deflection(t)
        return A @ y + np.r_[np.zeros(n), minv @ f - mh * (KM * eps + CM * deps)]

    y0 = sum(np.real(np.r_[z, 1j * w * z]) for w, z, _ in harmonics)
    scale = np.abs(y0[:n]).max()
    atol = np.r_[np.full(n, rtol * scale), np.full(n, rtol * scale * 2 * Z1 * SPEED)]
    sol = solve_ivp(rhs, (0.0, WINDOW), y0, "DOP853", rtol=rtol, atol=atol, dense_output=True)
    assert sol.success, sol.message
    t = np.linspace(0.0, WINDOW, 801)
    y = sol.sol(t)
    q, dq = y[:n].T, y[n:].T
    eps, deps = deflection(t)
    w_t = KM * (q[:, mesh] @ h + eps) + CM * (dq[:, mesh] @ h + deps)
    return dict(A=A, y0=y0, t=t, q=q, mesh_force=w_t, n_steps=int(sol.t.size - 1))


def start_error(system, harmonics, A):
    """Componentwise bound (2n,) on the free response that the numpy solves' errors start:
    ``|dZ_k| <=`` the first-order componentwise bound of each solve (Higham, helpers), so
    ``|dy0| <= sum_k [|dZ_k|, w_k |dZ_k|]``; the moving modes (``V``, every eigenvalue but the
    free twist's lambda = 0, which has no lateral motion and no mesh deflection) propagate it
    with ``|e^{A t} dy0| <= |V| |V^+| |dy0|`` (``|e^{lambda t}| <= 1``)."""
    M, K, C, G = (np.asarray(x) for x in jr.assemble(system, SPEED))
    n = M.shape[0]
    dy = np.zeros(2 * n)
    for w, z, _ in harmonics:
        D = K - w**2 * M + 1j * w * (C + G)
        d_abs = np.abs(K) + w**2 * np.abs(M) + w * np.abs(C + G)
        dz = componentwise_error_bound(D, d_abs, z, D @ z)
        dy += np.r_[dz, w * dz]
    lam, vec = np.linalg.eig(A)
    v = vec[:, np.abs(lam) > 1e-6 * np.abs(lam).max()]
    return np.abs(v) @ (np.abs(np.linalg.pinv(v)) @ dy)


def fit(t: np.ndarray, x: np.ndarray, freqs: np.ndarray):
    """Least squares ``x(t) = sum_k Re(X_k e^{i w_k t})``: X (n_freq, ...), and the fit's gain
    (sqrt(samples) / the smallest singular value of the basis: sample errors -> amplitudes)."""
    basis = np.concatenate([np.cos(np.outer(t, freqs)), -np.sin(np.outer(t, freqs))], axis=1)
    coef, *_ = np.linalg.lstsq(basis, x, rcond=None)
    k = len(freqs)
    gain = np.sqrt(t.size) / np.linalg.svd(basis, compute_uv=False).min()
    return coef[:k] + 1j * coef[k:], gain


@pytest.fixture(scope="module")
def case():
    system = geared_pair()
    resp = gx.gear_response(system, [SPEED], **excitations())
    ref, _ = numpy_harmonics(system)
    tight, loose = (time_domain(system, ref, r) for r in (RTOL, 100 * RTOL))
    freqs = np.asarray(resp.frequencies)[0]
    start = start_error(system, ref, tight["A"])
    return dict(system=system, resp=resp, ref=ref, td=(tight, loose), freqs=freqs, start=start)


def _time_domain_bound(case, tight, loose, start):
    """Absolute error bound of the fitted amplitudes (n_freq, ...): the fit's gain times the
    start error, plus the whole difference to the run at 100 x the tolerance (DOP853's error is
    proportional to its tolerance, so the tight run's is about 1/100 of that difference)."""
    t = case["td"][0]["t"]
    x_t, gain = fit(t, tight, case["freqs"])
    x_l, _ = fit(t, loose, case["freqs"])
    return x_t, gain * start + np.abs(x_t - x_l)


def test_harmonics_are_the_shafts_and_the_mesh_frequencies(case):
    resp = case["resp"]
    assert resp.labels == ("1x driver", "1x driven", "1x mesh 0 (TE 0)", "2x mesh 0 (TE 0)")
    np.testing.assert_allclose(case["freqs"], [SPEED, SPEED * RATIO, Z1 * SPEED, 2 * Z1 * SPEED])
    assert int(np.asarray(resp.response.status)[0]) == 0


def test_jaxrotor_matches_the_numpy_solves(case):
    """The same linear systems: equal to the solves' error estimates (helpers)."""
    resp = case["resp"].response
    z = np.asarray(resp.amplitudes)[0]
    ref = np.stack([zr for _, zr, _ in case["ref"]])
    err = np.asarray(resp.error_estimate)[0]
    assert_close_by_estimate(z, ref, err, np.zeros_like(err), "gear harmonics vs numpy")
    defl = np.asarray(case["resp"].deflections)[:, 0]
    np.testing.assert_allclose(defl, [e for _, _, e in case["ref"]], rtol=8 * EPS)


@pytest.mark.parametrize("shaft, node", NODES)
def test_steady_state_matches_time_integration(case, shaft, node):
    """Each harmonic of both displacements at the node within the time-domain error bound,
    which is at most 1e-6 of that harmonic's amplitude (the issue's target)."""
    system, resp, (tight, loose) = case["system"], case["resp"], case["td"]
    rows = [system.dof(shaft, node, d) for d in ("u", "v")]
    x_td, bound = _time_domain_bound(
        case, tight["q"][:, rows], loose["q"][:, rows], case["start"][rows]
    )
    z = np.asarray(resp.response.complex_amplitudes(shaft, node))[0]  # (n_h, 2)
    size = np.abs(z).max(axis=1, keepdims=True)
    assert np.all(bound <= 1e-6 * size), bound / size
    assert np.all(np.abs(x_td - z) <= bound), (np.abs(x_td - z) / size, bound / size)
    # every source matters at this node: a test of the superposition, not of one harmonic
    assert size.min() > 1e-3 * size.max()


def test_mesh_force_matches_time_integration(case):
    """The dynamic mesh force ``k_m (h.q + eps) + c_m (h.q' + eps')`` likewise; its start error
    from the mesh DOFs' displacement and velocity bounds."""
    system, resp, (tight, loose) = case["system"], case["resp"], case["td"]
    _, h, mesh, _ = _geometry(system)
    n = system.n_dof
    start = np.abs(h) @ (KM * case["start"][mesh] + CM * case["start"][n + np.asarray(mesh)])
    w_td, bound = _time_domain_bound(case, tight["mesh_force"], loose["mesh_force"], start)
    w = np.asarray(resp.mesh_force(0))[0]
    assert np.all(bound <= 1e-6 * np.abs(w)), bound / np.abs(w)
    assert np.all(np.abs(w_td - w) <= bound), (np.abs(w_td - w) / np.abs(w), bound / np.abs(w))


def test_a_wrong_start_is_caught(case):
    """Started on a steady state with the driven gear and unbalance turning the wrong way, the
    integration does not stay on it: the fitted driven harmonic is far from it (so agreement
    above is not an artefact of starting on the answer)."""
    system = case["system"]
    wrong, _ = numpy_harmonics(system, driven_sense=1.0)
    td = time_domain(system, wrong, 1e-8)  # far below the 1e-2 asserted
    iu = system.dof("driven", 1, "u")
    x_td, _ = fit(td["t"], td["q"][:, iu : iu + 2], case["freqs"])
    z_wrong = wrong[1][1][iu : iu + 2]
    assert np.abs(x_td[1] - z_wrong).max() > 1e-2 * np.abs(z_wrong).max()


def test_bearing_forces_are_the_bearing_coefficients_times_the_motion(case):
    system, resp = case["system"], case["resp"]
    z = np.asarray(resp.response.complex_amplitudes("driven", 0))[0]
    b = system.bearings[2]
    k = np.array([[b.kxx, b.kxy], [b.kyx, b.kyy]], dtype=float)
    c = np.array([[b.cxx, b.cxy], [b.cyx, b.cyy]], dtype=float)
    ref = np.einsum("hij,hj->hi", k + 1j * case["freqs"][:, None, None] * c, z)
    got = np.asarray(resp.bearing_forces(2))[0]
    # a 2 x 2 product of the solved amplitudes: a few roundings per entry
    np.testing.assert_allclose(got, ref, rtol=16 * EPS, atol=16 * EPS * np.abs(ref).max())


def test_dynamic_factor_and_contact(case):
    resp = case["resp"]
    torque = 200.0  # N m on the driving gear: W_s = 2857 N
    ws = torque / RB1
    kv = np.asarray(resp.dynamic_factor(torque))
    peak = np.asarray(resp.peak_mesh_force(0))
    np.testing.assert_allclose(kv, 1.0 + peak / ws, rtol=4 * EPS)
    w = np.asarray(resp.mesh_force(0))[0]
    # independent groups: each shaft harmonic |W_k|, plus the TE group's max over its cycle
    th = np.linspace(0, 2 * np.pi, 200001)
    te = np.real(w[2] * np.exp(1j * th) + w[3] * np.exp(2j * th)).max()
    sampled = np.abs(w[:2]).sum() + te
    # the sampled max is below the true one by at most max|F''| dth^2 / 8
    curv = np.abs(w[2]) + 4 * np.abs(w[3])
    assert 0 <= peak[0] - sampled <= curv * (th[1] - th[0]) ** 2 / 8 + 8 * EPS * peak[0]
    with pytest.raises(ValueError, match="teeth separate"):
        resp.dynamic_factor(1e-3 * peak[0] * RB1)
    assert np.asarray(resp.contact_margin(torque))[0] > 0


def test_grouped_radius_is_the_exact_maximum():
    """max_radius_grouped against a dense grid over (direction, TE angle): the grid value is a
    lower bound within max|F''| (d/2)^2 / 2 per axis of it."""
    rng = np.random.default_rng(3)
    M = rng.normal(size=(4, 2, 2))
    groups, orders = (0, 1, 2, 2), (1, 1, 1, 2)
    r = float(gx.max_radius_grouped(M, groups, orders))
    phi = np.linspace(0, 2 * np.pi, 2048, endpoint=False)
    th = np.linspace(0, 2 * np.pi, 2048, endpoint=False)
    u = np.stack([np.cos(phi), np.sin(phi)], -1)
    ell = sum(np.linalg.norm(u @ M[k], axis=-1) for k in (0, 1))  # |M^T u|
    x = sum(np.stack([np.cos(o * th), np.sin(o * th)], -1) @ M[k].T for k, o in ((2, 1), (3, 2)))
    grid = (ell[:, None] + u @ x.T).max()
    size = np.abs(M).sum()
    curv = size * 4  # |F''| <= sum |M| m^2, m <= 2
    d = 2 * np.pi / 2048
    assert -8 * EPS * size <= r - grid <= curv * d**2 / 4 + 8 * EPS * size
    # no locked group: the exact ellipse maximum
    r_ind = float(gx.max_radius_grouped(M, (0, 1, 2, 3), (1, 1, 1, 1)))
    assert r_ind == float(jr.analysis.orbits.max_radius_multi(M))


def test_input_errors():
    system = geared_pair()
    with pytest.raises(ValueError, match="speeds must be > 0"):
        gx.gear_response(system, [0.0, SPEED], runouts=[GearRunout(0, "driving", 1e-6)])
    with pytest.raises(ValueError, match="1 gear mesh"):
        gx.gear_response(system, [SPEED], runouts=[GearRunout(1, "driving", 1e-6)])
    with pytest.raises(ValueError, match="'gear'"):
        GearRunout(0, "pinion", 1e-6)
    with pytest.raises(ValueError, match="'teeth'"):
        TransmissionError(0, 0, [1e-6])
    with pytest.raises(ValueError, match="'phases'"):
        TransmissionError(0, 7, [1e-6, 1e-7], [0.0])
    with pytest.raises(ValueError, match="at least one excitation"):
        gx.gear_response(system, [SPEED])


# ------------------------------------------------------------------ gradients of the peak K_v
#: Speeds around the torsional mode (1767 rad/s) the first TE harmonic 7 Omega excites (rad/s).
GRAD_SPEEDS = np.linspace(230.0, 280.0, 6)
TORQUE = 200.0  # N m
#: (leaf, value): mesh stiffness, mesh damping, TE amplitude a_1, one bearing coefficient.
GRAD_PARAMS = np.array([KM, CM, TE_AMPS[0], 6e6])


def _peak_factor(x):
    system = replace_leaf(geared_pair(), ".gears[0].stiffness", x[0])
    system = replace_leaf(system, ".gears[0].damping", x[1])
    system = replace_leaf(system, ".bearings[2].kxx", x[3])
    te = TransmissionError(0, Z1, jnp.stack([x[2], TE_AMPS[1]]), list(TE_PHASES))
    resp = gx.gear_response(system, GRAD_SPEEDS, transmission_errors=[te], throw=False)
    kv = resp.dynamic_factor(TORQUE, throw=False)
    return jnp.max(kv), jnp.max(resp.response.error_estimate)


_peak_and_grad = jax.jit(jax.value_and_grad(_peak_factor, has_aux=True))


def test_peak_dynamic_factor_gradient_matches_central_differences():
    """d max_speeds K_v / d (k_m, c_m, a_1, k_xx) against central differences.

    Error model (``helpers.central_difference``): K_v is evaluated with relative noise
    ``eta = SCE_FACTOR x`` the solves' largest error estimate plus a few roundings; it changes on
    the scale ``L = 0.05 p`` of a physical parameter p (a relative change 2 zeta = 0.05 or more
    moves the mesh resonance by a half-power bandwidth; zeta ~ 0.1 here) and ``L = a_1`` of the
    amplitude (K_v - 1 is a max of terms linear in it). The speeds' argmax does not change
    within the steps (each step is below 1e-4 of its parameter)."""
    (value, err), grad = _peak_and_grad(jnp.asarray(GRAD_PARAMS))
    noise = SCE_FACTOR * float(err) + 16 * EPS
    assert float(value) > 1.0
    for i, scale in enumerate([0.05 * KM, 0.05 * CM, TE_AMPS[0], 0.05 * GRAD_PARAMS[3]]):
        d = np.zeros(4)
        d[i] = 1.0
        assert_matches_central_difference(
            np.asarray(grad)[i : i + 1],
            lambda x: np.asarray(_peak_and_grad(jnp.asarray(x))[0][0]),
            GRAD_PARAMS,
            d[None, :],
            scale=scale,
            noise=noise,
            label=f"dKv/dp[{i}]",
        )


def test_model_file_round_trip_and_errors():
    from jaxrotor.io.toml import (
        GearExcitations,
        ModelFileError,
        dumps,
        dumps_gear_excitations,
        loads_gear_excitations,
    )

    ex = excitations()
    model = jr.Model(name="pair", system=geared_pair(), unbalances=ex["unbalances"])
    given = GearExcitations(tuple(ex["runouts"]), tuple(ex["transmission_errors"]), 200.0)
    text = dumps(model) + dumps_gear_excitations(given)
    back_model, back = loads_gear_excitations(text)
    # the model read back carries them (Model.gear_excitations), and equals the one written
    assert back_model.gear_excitations == back
    with_them = dataclasses.replace(model, gear_excitations=given)
    assert jr.io.toml.differences(with_them, back_model) == []
    assert jr.io.toml.dumps(with_them) == text
    assert back.torque == 200.0
    for a, b in zip(given.runouts, back.runouts, strict=True):
        assert (a.mesh, a.gear) == (b.mesh, b.gear)
        assert float(a.magnitude) == float(b.magnitude) and float(a.angle) == float(b.angle)
    (a,), (b,) = given.transmission_errors, back.transmission_errors
    assert a.teeth == b.teeth and a.mesh == b.mesh
    np.testing.assert_array_equal(np.asarray(a.amplitudes), np.asarray(b.amplitudes))
    np.testing.assert_array_equal(np.asarray(a.phases), np.asarray(b.phases))
    assert jr.load is not None and "[[transmission_error]]" in text
    jr.io.toml.loads(text)  # an ordinary model file too
    bad = text.replace("[[gear_runout]]\nmesh = 0", "[[gear_runout]]\nmesh = 3", 1)
    with pytest.raises(ModelFileError, match="key 'mesh'"):
        loads_gear_excitations(bad)
    bad = text.replace("phases_deg = [", "phases_deg = [1.0, ", 1)
    with pytest.raises(ModelFileError, match="phases_deg"):
        loads_gear_excitations(bad)
