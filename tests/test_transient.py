"""Validation of jaxrotor.analysis.transient: schemes, run-up, start-up, reduction, gradients.

References are independent of the integrator: the schemes' amplification matrices and the
exact discrete steady state (numpy), the harmonic solution of ``unbalance_response``, the
state matrix's eigenvalues (modal damping), ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-10)
on the Jeffcott equations written out here, and the closed form of a geared two-inertia train
under a step torque (physics notes 5.6).

Compile budget: every plan (n_segments, samples, decimate) and model structure compiles the
scan once (about a second with the suite's XLA settings); the tests share few plans and small
models (the 10-DOF Jeffcott rotor, a 30-DOF geared rotor, a 15-DOF spinning shaft, a 4-node
torsional train).
"""

from __future__ import annotations

import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import (
    EPS,
    assert_matches_central_difference,
    assert_no_recompile,
    small_geared_rotor,
    within,
)
from scipy.integrate import solve_ivp

import jaxrotor as jr
from jaxrotor.analysis import transient as tr
from jaxrotor.analysis.harmonic import force_vectors
from jaxrotor.analysis.transient import schemes
from jaxrotor.examples import jeffcott

STEEL = jr.Material(rho=7850.0, E=200e9, G=200e9 / 2.6)


# ----------------------------------------------------------------------------- schemes
@pytest.mark.parametrize("scheme", [tr.Newmark(), tr.GeneralizedAlpha(0.8)], ids=["nm", "ga"])
def test_step_rule_meets_its_period_error(scheme):
    """step_size: the period error at max_frequency equals the tolerance. Error model: the
    bisection stops at 1e-12 relative in omega h (2e-12 relative in the error, ~(omega h)^2),
    and ``period_error_at`` reads the argument of an eigenvalue of a 3 x 3 matrix with O(1)
    entries, good to ~1e2 EPS absolute (Bauer-Fike), i.e. 1e2 EPS / (omega h) in the error.
    Second order: the Newmark value is sqrt(12 tol) (1 + O(tol)), from omega_bar h = 2
    atan(omega h / 2)."""
    for tol in (1e-3, 1e-5):
        h = tr.step_size(scheme, 1000.0, tol)
        x = 1000.0 * h
        noise = 1e2 * EPS / x + 2e-12 * tol
        assert abs(schemes.period_error_at(scheme, x) - tol) < noise
        if scheme.alpha_f == 0:
            x = 1000.0 * h
            assert abs(x / (2 * math.atan(x / 2)) - 1 - tol) < 1e-12
            assert abs(x / math.sqrt(12 * tol) - 1) < tol  # next term: +(3/10) tol x
    # the high-frequency spectral radius is rho_inf, and the dissipation is third order
    lam = np.abs(np.linalg.eigvals(schemes.amplification(scheme, 1e6)))
    rho = 1.0 if scheme.alpha_f == 0 else 0.8
    # at omega h -> infinity -rho_inf is a triple (defective) root for generalised-alpha: at
    # finite omega h it splits by ~ (1 / (omega h)^2)^(1/3) = 1e-4
    assert abs(lam.max() - rho) < 2e-4
    if scheme.alpha_f:
        z1, z2 = (schemes.damping_ratio_at(scheme, x) for x in (0.02, 0.01))
        assert abs(z1 / z2 / 8 - 1) < 0.01  # xi = c (omega h)^3 (1 + O(omega h))


def test_bad_inputs_raise_naming_the_field():
    with pytest.raises(ValueError, match="rho_inf"):
        tr.GeneralizedAlpha(1.5)
    with pytest.raises(ValueError, match="duration"):
        tr.Ramp(0.0, 100.0, 0.0)
    with pytest.raises(ValueError, match="times"):
        tr.Table([0.0, 1.0, 1.0], [0.0, 1.0, 2.0])
    with pytest.raises(ValueError, match="breakdown_ratio"):
        tr.InductionMotor.from_rating(
            rated_power=1e5, rated_speed=300.0, synchronous_speed=314.0, breakdown_ratio=0.9
        )
    m = jeffcott.build()
    with pytest.raises(ValueError, match="profile"):
        tr.run_up(m.system, m.unbalances, (0.0, 100.0), [("rotor", 0)])
    with pytest.raises(ValueError, match="node"):
        tr.run_up(m.system, m.unbalances, tr.Ramp(0.0, 100.0, 1.0), [("rotor", 7)])
    # a speed table that does not cover the run: caught before anything is compiled
    shaft = jr.Shaft("s", lengths=[0.2], outer_diameters=[0.05], material=STEEL)
    system = jr.System(
        shafts=[shaft],
        bearings=[jr.Bearing("s", 0, speeds=[0.0, 100.0], kxx=[1e7, 2e7], kyy=[1e7, 2e7])],
    )
    with pytest.raises(ValueError, match="speed table"):
        tr.run_up(
            system,
            [jr.Unbalance("s", 1, 1e-4, 0.0)],
            tr.Ramp(0.0, 200.0, 1.0),
            [("s", 1)],
            n_steps=10,
        )


def test_table_profile_integrates_the_angle_exactly():
    p = tr.Table([0.0, 1.0, 3.0], [10.0, 30.0, 10.0])
    t = jnp.array([0.0, 0.5, 1.0, 2.0, 3.0, 4.0])
    w, dw, th = (np.asarray(x) for x in jax.jit(lambda p, t: p(t))(p, t))
    np.testing.assert_allclose(w, [10, 20, 30, 20, 10, 10], rtol=1e-15)
    np.testing.assert_allclose(dw, [20, 20, -10, -10, 0, 0], rtol=1e-15)
    # trapezoids: 0, 0.5*15, 20, 20 + 25, 20 + 40, 60 + 10
    np.testing.assert_allclose(th, [0, 7.5, 20, 45, 60, 70], rtol=1e-15)


def test_waterfall_and_envelope_of_a_known_signal():
    """A sinusoid on a bin of the window reads its amplitude exactly (the periodic Hann's
    coherent gain 1/2 divided out; rounding of the FFT, ~n EPS); the envelope is the largest
    sample per window."""
    t = np.arange(4096) * 1e-3
    x = 2.5 * np.cos(2 * np.pi * 62.5 * t + 0.3)  # 62.5 Hz: bin 16 of a 256-sample window
    speeds = np.linspace(10.0, 20.0, t.size)
    s, f, amp = tr.signals.waterfall(t, speeds, x, window=256)
    k = int(np.argmin(np.abs(f - 62.5)))
    within(np.abs(amp[:, k] - 2.5), 256 * EPS * 2.5, "waterfall amplitude")
    np.testing.assert_allclose(s, [speeds[a : a + 256].mean() for a in range(0, 3841, 128)])
    es, ev = tr.signals.envelope(speeds, np.abs(x), 16)
    # 16 samples per period: some sample lies within pi/16 of each crest
    assert np.all(ev <= 2.5) and np.all(ev >= 2.5 * math.cos(math.pi / 16)) and es.shape == (16,)


# ----------------------------------------------------------------------------- models
# small_geared_rotor (helpers): two shafts (ratio 3.46, the driven one counter-rotating), damped
# anisotropic bearings with cross-coupling, a damped mesh, 30 DOFs (as in test_time_domain).
GEARED_UNBALANCES = (
    jr.Unbalance("driver", 1, 2.0e-4, 0.0),
    jr.Unbalance("driver", 2, 0.5e-4, 2.0),
    jr.Unbalance("driven", 1, 1.2e-5, 0.7),
)
GEARED_PROBES = (("driver", 1), ("driven", 2))
GEARED_SPEED = 300.0  # rad/s; the driven shaft at -1038 rad/s
#: One plan for every run of the geared rotor (one compile per scheme and basis): 3840 steps of
#: 0.12 s / 3840 = 3.1e-5 s (w h = 0.032 at the driven shaft's 1038 rad/s: period error 9e-5),
#: a sample every 8 steps, 10 segments.
GEARED_T = 0.12
GEARED_PLAN = dict(n_steps=3840, decimate=8, segment_samples=48)


def scheme_step_map(scheme, M, C, K, h):
    """(L, R) of the scheme on (d, v, a) for constant matrices: ``L y_{n+1} = R y_n + forces``
    (numpy; the equations of ``schemes``), and the step map ``T = L^-1 R``."""
    am, af, b, g = scheme.alpha_m, scheme.alpha_f, scheme.beta, scheme.gamma
    n = M.shape[0]
    eye, z = np.eye(n), np.zeros((n, n))
    lhs = np.block(
        [
            [(1 - af) * K, (1 - af) * C, (1 - am) * M],
            [eye, z, -b * h * h * eye],
            [z, eye, -g * h * eye],
        ]
    )
    rhs = np.block(
        [
            [-af * K, -af * C, -am * M],
            [eye, h * eye, h * h * (0.5 - b) * eye],
            [z, eye, h * (1 - g) * eye],
        ]
    )
    return lhs, rhs


# ----------------------------------------------------------------------------- constant speed
@pytest.fixture(scope="module")
def constant_speed():
    system = small_geared_rotor()
    resp = jr.unbalance_response(system, GEARED_UNBALANCES, [GEARED_SPEED])
    mats = tuple(np.asarray(x) for x in jr.assemble(system, GEARED_SPEED))
    return system, resp, mats


@pytest.mark.parametrize("scheme", [tr.Newmark(), tr.GeneralizedAlpha(0.8)], ids=["nm", "ga"])
def test_constant_speed_converges_to_unbalance_response(constant_speed, scheme):
    """From rest at constant speed the orbit tends to the two-harmonic steady state.

    Error model, each part computed independently of the integrator:
    * the scheme's steady state: the scheme applied to ``f = Re(F e^{iwt})`` (each shaft's
      harmonic) has the exact discrete steady state ``(z L - R) Y = (mu_f F, 0, 0)``, ``z =
      e^{iwh}``; it differs from the harmonic solution by the scheme's frequency warping
      (computed: ~(wh)^2 / 12 x the response's slope, at most 5e-5 here);
    * the start transient: the difference from that steady state is ``T^n e_0`` (``T`` the step
      map, e_0 the start mismatch), bounded by ``sum_k |V_jk c_k| |mu_k|^n`` over the step map's
      eigenpairs (the modal damping of the train mapped by the scheme), evaluated at each
      sample of the window;
    * rounding: n_steps steps each with a relative residual ~1e-16 (checked), propagated by a
      stable map whose amplification is at most 1 / (2 zeta_min) ~ 300: 1e-9 relative is a
      bound with a wide margin.
    The run must match the discrete steady state to transient bound + rounding, and the
    harmonic solution to 1e-4 (the issue's requirement; the error model gives < 6e-5).
    """
    system, resp, (M, K, C, G) = constant_speed
    t_end = GEARED_T
    run = tr.run_up(
        system,
        GEARED_UNBALANCES,
        tr.Ramp(GEARED_SPEED, GEARED_SPEED, t_end),
        GEARED_PROBES,
        scheme=scheme,
        **GEARED_PLAN,
    )
    h = float(run.step)
    t, q = np.asarray(run.times), np.asarray(run.displacements)
    assert float(np.max(run.residual)) < 1e-14
    c = C + G
    lhs, rhs = scheme_step_map(scheme, M, c, K, h)
    n = M.shape[0]
    ratios = np.abs(np.asarray(system.speed_ratios()))
    f = np.asarray(force_vectors(system, GEARED_UNBALANCES))
    discrete, continuous = [], []
    for k, r in enumerate(ratios):
        w = r * GEARED_SPEED
        z = np.exp(1j * w * h)
        mu_f = (1 - scheme.alpha_f) * z + scheme.alpha_f
        fk = f[k] * w * w
        discrete.append((w, np.linalg.solve(z * lhs - rhs, np.r_[mu_f * fk, np.zeros(2 * n)])))
        continuous.append((w, np.linalg.solve(K - w * w * M + 1j * w * c, fk)))
    step_map = np.linalg.solve(lhs, rhs)
    mu, vec = np.linalg.eig(step_map)
    a0 = np.linalg.solve(
        M, np.real(sum(f[k] * (r * GEARED_SPEED) ** 2 for k, r in enumerate(ratios)))
    )
    e0 = np.r_[np.zeros(2 * n), a0] - np.real(sum(y for _, y in discrete))
    coef = np.linalg.solve(vec, e0)
    window = t >= t_end - 4 * np.pi / GEARED_SPEED
    steps = np.rint(t[window] / h).astype(int)
    for i, (shaft, node) in enumerate(GEARED_PROBES):
        rows = [system.dof(shaft, node, "u"), system.dof(shaft, node, "v")]
        qd = np.real(sum(y[rows][None] * np.exp(1j * w * h * steps)[:, None] for w, y in discrete))
        qc = np.real(
            sum(y[rows][None] * np.exp(1j * w * t[window])[:, None] for w, y in continuous)
        )
        amps = np.asarray(resp.amplitudes)[0][:, rows]  # (n_h, 2): one complex amplitude each
        freqs = np.abs(np.asarray(resp.ratios)) * GEARED_SPEED
        qh = np.real(np.exp(1j * freqs[None, :] * t[window][:, None]) @ amps)
        scale = np.abs(qh).max()
        transient = (
            np.abs(vec[rows][None] * coef[None, None, :])
            * np.abs(mu)[None, None, :] ** steps[:, None, None]
        ).sum(-1)
        warping = np.abs(qd - qc).max()
        within(np.abs(qc - qh).max(), 1e-12 * scale, "transient: numpy vs unbalance_response")
        within(warping + transient.max(), 6e-5 * scale, "transient: error model")
        within(np.abs(q[window, i] - qd), transient + 1e-9 * scale, "transient: vs discrete")
        within(np.abs(q[window, i] - qh).max(), 1e-4 * scale, "transient: vs harmonic")


# ----------------------------------------------------------------------------- energy
def spinning_shaft() -> jr.System:
    shaft = jr.Shaft("s", lengths=[0.2, 0.2], outer_diameters=[0.05, 0.05], material=STEEL)
    return jr.System(
        shafts=[shaft],
        disks=[jr.Disk("s", 1, mass=8.0, Ip=0.08, It=0.045)],
        bearings=[jr.Bearing("s", n, kxx=5e7, kyy=5e7) for n in (0, 2)],
    )


@pytest.fixture(scope="module")
def free_vibration():
    """Undamped free vibration of the spinning shaft from a static deflection shape."""
    system = spinning_shaft()
    n = system.n_dof
    times = np.linspace(0.0, 0.02, 401)
    d0 = np.zeros(n)
    d0[system.dof("s", 1, "u")] = 1e-4
    d0[system.dof("s", 1, "theta_y")] = 2e-4
    return system, times, d0


def energy(system, speed, d, v):
    M, K, _, _ = (np.asarray(x) for x in jr.assemble(system, speed))
    return 0.5 * np.einsum("ti,ij,tj->t", v, M, v) + 0.5 * np.einsum("ti,ij,tj->t", d, K, d)


def test_newmark_conserves_the_energy_of_an_undamped_gyroscopic_rotor(free_vibration):
    """Newmark's rule is the trapezoidal rule on the first-order form, which conserves every
    quadratic invariant of a linear system exactly; ``v^T M v / 2 + d^T K d / 2`` is one for
    ``M q'' + Omega G q' + K q = 0`` with skew G (gyroscopic forces do no work). Rounding model:
    each of the 8000 steps perturbs the state by its relative residual (~1e-16, checked) times
    the conditioning of the step (the state's largest / smallest modal energy, the shape mixes
    modes from 1e2 to 1e5 rad/s: below 1e3), so the energy drifts by < 8000 x 1e3 EPS ~ 2e-9."""
    system, times, d0 = free_vibration
    speed = 2000.0
    run = tr.time_response(
        system,
        speed,
        np.zeros((len(times), system.n_dof)),
        times,
        d0=d0,
        substeps=20,
        scheme=tr.Newmark(),
    )
    e = energy(system, speed, np.asarray(run.displacements), np.asarray(run.velocities))
    assert float(np.max(run.residual)) < 1e-13
    within(np.abs(e / e[0] - 1.0).max(), 8000 * 1e3 * EPS, "energy: newmark")
    # gyroscopic coupling matters: the orbit leaves the initial plane
    v_orbit = np.asarray(run.displacements)[:, system.dof("s", 1, "v")]
    assert np.abs(v_orbit).max() > 1e-3 * 1e-4


def test_generalized_alpha_dissipates_as_its_amplification_matrix(free_vibration):
    """Generalised-alpha dissipates: started in one undamped mode of the non-rotating shaft,
    the modal coordinate follows the SDOF amplification matrix of ``schemes`` exactly (the
    undamped modes decouple the MDOF scheme), so the energy history is predicted to rounding
    from ``amplification(scheme, omega h)^n``; the loss is third order in h (checked on the
    scheme: ``damping_ratio_at``), i.e. the scheme's order of dissipation."""
    system, times, _ = free_vibration
    M, K, _, _ = (np.asarray(x) for x in jr.assemble(system, 0.0))
    lam, phi = np.linalg.eig(np.linalg.solve(M, K))
    order = np.argsort(lam.real)
    k = order[np.flatnonzero(lam.real[order] > 1.0)[0]]  # the lowest flexible mode
    w = math.sqrt(lam[k].real)
    shape = phi[:, k].real
    shape /= math.sqrt(shape @ M @ shape)
    d0 = 1e-4 * shape
    scheme = tr.GeneralizedAlpha(0.6)
    substeps = 20
    run = tr.time_response(
        system,
        0.0,
        np.zeros((len(times), system.n_dof)),
        times,
        d0=d0,
        substeps=substeps,
        scheme=scheme,
    )
    h = float(run.step)
    e = energy(system, 0.0, np.asarray(run.displacements), np.asarray(run.velocities))
    amp = schemes.amplification(scheme, w * h)
    x = np.array([1e-4, 0.0, -((w * h) ** 2) * 1e-4])  # (d, h v, h^2 a), a0 = -w^2 d0
    pred = [x]
    for _ in range(len(times) - 1):
        for _ in range(substeps):
            x = amp @ x
        pred.append(x)
    pred = np.array(pred)
    e_pred = 0.5 * (pred[:, 1] / h) ** 2 + 0.5 * w * w * pred[:, 0] ** 2
    # rounding: 8000 steps x ~1e2 EPS relative (the basis' orthogonality and the scheme's
    # rounding, the mode's own conditioning ~1)
    within(np.abs(e - e_pred).max(), 8000 * 1e2 * EPS * e[0], "energy: ga vs amplification")
    assert e[-1] < e[0] * (1 - 1e-9)  # it does dissipate


# ----------------------------------------------------------------------------- Jeffcott run-up
JEFF = jeffcott.build()
WN = jeffcott.natural_frequency()
W0, W1 = 0.6 * WN, 1.6 * WN
N_BASE = 4000  # steps of the coarser run


def jeffcott_reference(duration: float, t: np.ndarray) -> np.ndarray:
    """solve_ivp (DOP853, rtol 1e-10) on the Jeffcott equations at constant acceleration,
    written from the physics: m x'' + c x' + k x = m e (W^2 cos th + W' sin th), m y'' + c y' + k
    y = m e (W^2 sin th - W' cos th), th = W0 t + alpha t^2 / 2."""
    m, k, c, e = jeffcott.MASS, jeffcott.STIFFNESS, jeffcott.damping(), jeffcott.ECCENTRICITY
    alpha = (W1 - W0) / duration

    def rhs(time, y):
        th, om = W0 * time + 0.5 * alpha * time * time, W0 + alpha * time
        fx = m * e * (om * om * math.cos(th) + alpha * math.sin(th))
        fy = m * e * (om * om * math.sin(th) - alpha * math.cos(th))
        return [y[2], y[3], (fx - c * y[2] - k * y[0]) / m, (fy - c * y[3] - k * y[1]) / m]

    sol = solve_ivp(
        rhs, (0.0, duration), [0.0] * 4, method="DOP853", rtol=1e-10, atol=1e-18, t_eval=t
    )
    assert sol.success
    return sol.y[:2].T


def jeffcott_run(duration: float, refine: int, speeds=(W0, W1), system=None):
    """Newmark run with N_BASE * refine steps, 800 saved samples (one compile per refine)."""
    return tr.run_up(
        JEFF.system if system is None else system,
        JEFF.unbalances,
        tr.Ramp(speeds[0], speeds[1], duration),
        [("rotor", 0)],
        scheme=tr.Newmark(),
        n_steps=N_BASE * refine,
        decimate=5 * refine,
        segment_samples=50,
    )


def test_jeffcott_run_up_matches_solve_ivp_with_order_two():
    """Through the critical at the dimensionless acceleration alpha / w_n^2 = 0.01 (0.32 s).
    The error against solve_ivp at h and h/2 falls by 4 (observed order log2 of the ratio
    within 0.02 of 2: the asymptotic range, w_max h <= 0.04 where the next term is ~(w h)^2
    of the first), and Richardson's extrapolation (4 q_{h/2} - q_h) / 3 of the symmetric
    (even-power) Newmark error removes the h^2 term: its error, ~h^4 ~ (error of q_h)^2 x the
    response's scale, must be within 1e-5 of the reference, while q_{h/2} errs by ~3e-4 (the
    reference's own error is ~1e-9)."""
    duration = (W1 - W0) / (0.01 * WN * WN)
    runs = [jeffcott_run(duration, r) for r in (1, 2)]
    t = np.asarray(runs[0].times)
    ref = jeffcott_reference(duration, t)
    scale = np.abs(ref).max()
    q = [np.asarray(r.displacements)[:, 0] for r in runs]
    err = [np.abs(x - ref).max() / scale for x in q]
    orders = np.log2(np.array(err[:-1]) / np.array(err[1:]))
    assert np.all(np.abs(orders - 2.0) < 0.02), orders
    rich = (4 * q[1] - q[0]) / 3
    within(np.abs(rich - ref).max(), 1e-5 * scale, "jeffcott: richardson vs solve_ivp")


def test_peak_falls_and_shifts_above_the_critical_as_acceleration_grows():
    """Lewis (1932), "Vibration during acceleration through a critical speed", Trans. ASME 54
    (APM-54-24), 253-261; Baker (1939), J. Appl. Mech. 6, A145: run up at constant
    acceleration, the largest amplitude is below the steady-state resonant one (e / (2 zeta) =
    25 e here) and occurs above the critical; both effects grow with the acceleration; in a
    coast-down the peak occurs below the critical. Same plan for every run (one compile)."""
    peaks, speeds = [], []
    e = jeffcott.ECCENTRICITY
    for a in (0.001, 0.003, 0.01):
        run = jeffcott_run((W1 - W0) / (a * WN * WN), 2)
        p, s, _ = run.peak(0)
        peaks.append(float(p) / e)
        speeds.append(float(s) / WN)
    assert 25.0 > peaks[0] > peaks[1] > peaks[2] > 5.0, peaks
    assert 1.0 < speeds[0] < speeds[1] < speeds[2], speeds
    with assert_no_recompile("_run_up_core"):  # new values, the same plan: no compile
        down = jeffcott_run((W1 - W0) / (0.003 * WN * WN), 2, speeds=(W1, W0))
    assert float(down.peak(0)[1]) < WN
    # the envelope (run-up Bode) holds the peak
    s, env = run.envelope(0, 50)
    assert env.max() / e == peaks[2]


# ----------------------------------------------------------------------------- speed tables
TABLE_BEARING = dict(
    speeds=[0.0, 300.0, 800.0],
    kxx=[2e7, 3e7, 5e7],
    kyy=[3e7, 3.5e7, 6e7],
    kxy=[0.0, 2e6, 5e6],
    kyx=[0.0, -2e6, -4e6],
    cxx=[2e3, 3e3, 4e3],
    cyy=[2e3, 2.5e3, 5e3],
    cxy=[0.0, 100.0, 200.0],
    cyx=[0.0, -100.0, -300.0],
)


def test_speed_table_gyroscopic_run_up_matches_solve_ivp():
    """A shaft with a gyroscopic disk and a speed-table bearing run up fast (1e4 rad/s^2)
    across a table knot, against solve_ivp (DOP853, rtol 1e-10) on equations built here from
    ``jr.assemble`` at the knots (the bearing is linear in speed between them, so the
    interpolation is exact), the gyroscopic matrix at the instantaneous speed, the
    angular-acceleration term ``Omega' G q`` and the unbalance force with its tangential term.
    Error model as for the Jeffcott run: observed order within 0.05 of 2 (w h <= 0.0125),
    and Richardson's extrapolation removes at least 90 % of the error (the knot, at no step,
    leaves an O(h^2) term that is not smooth in h). The angular-acceleration term is resolved:
    the reference without it is at least 10 times farther from the extrapolated run."""
    shaft = jr.Shaft("s", lengths=[0.2, 0.2], outer_diameters=[0.05, 0.05], material=STEEL)
    system = jr.System(
        shafts=[shaft],
        disks=[jr.Disk("s", 1, mass=8.0, Ip=0.4, It=0.22)],
        bearings=[
            jr.Bearing("s", 0, **TABLE_BEARING),
            jr.Bearing("s", 2, kxx=4e7, kyy=4e7, cxx=3e3, cyy=3e3),
        ],
    )
    unbalance = jr.Unbalance("s", 1, 5e-4, 0.3)
    w0, w1, duration = 100.0, 500.0, 0.04
    runs = [
        tr.run_up(
            system,
            [unbalance],
            tr.Ramp(w0, w1, duration),
            [("s", 1)],
            scheme=tr.Newmark(),
            n_steps=n,
            decimate=n // 160,
            segment_samples=8,
            corrections=3,
        )
        for n in (1600, 3200)
    ]
    for r in runs:
        within(np.max(r.residual), 1e-11, "tables: residual")  # contraction rho^4
    knots = [w0, 300.0, w1]
    mats = [[np.asarray(x) for x in jr.assemble(system, w)] for w in knots]
    g1 = np.asarray(jr.assemble(system, 1.0).G)
    m_inv = np.linalg.inv(mats[0][0])
    n = system.n_dof
    alpha = (w1 - w0) / duration
    iu = system.dof("s", 1, "u")

    def rhs(t, y):
        """Both models in one state (with and without Omega' G), one solve_ivp call."""
        w, th = w0 + alpha * t, w0 * t + 0.5 * alpha * t * t
        j = 0 if w <= knots[1] else 1
        f = (w - knots[j]) / (knots[j + 1] - knots[j])
        k = (1 - f) * mats[j][1] + f * mats[j + 1][1]
        c = (1 - f) * mats[j][2] + f * mats[j + 1][2] + w * g1
        force = np.zeros((n, 1))
        phi = 0.3 + th
        force[iu] = 5e-4 * (w * w * math.cos(phi) + alpha * math.sin(phi))
        force[iu + 1] = 5e-4 * (w * w * math.sin(phi) - alpha * math.cos(phi))
        y = y.reshape(2 * n, 2)  # columns: with, without the term
        d, v = y[:n], y[n:]
        kd = k @ d + np.c_[alpha * (g1 @ d[:, 0]), np.zeros(n)]
        return np.r_[v, m_inv @ (force - c @ v - kd)].reshape(-1)

    t = np.minimum(np.asarray(runs[0].times), duration)
    sol = solve_ivp(
        rhs, (0.0, duration), np.zeros(4 * n), method="DOP853", rtol=1e-10, atol=1e-16, t_eval=t
    )
    assert sol.success
    y = sol.y.reshape(2 * n, 2, -1)
    refs = [y[[iu, iu + 1], j].T for j in (0, 1)]
    ref, no_accel = refs
    scale = np.abs(ref).max()
    q = [np.asarray(r.displacements)[:, 0] for r in runs]
    err = [np.abs(x - ref).max() for x in q]
    assert abs(np.log2(err[0] / err[1]) - 2.0) < 0.05
    rich = (4 * q[1] - q[0]) / 3
    within(np.abs(rich - ref).max(), 0.1 * err[1], "tables: richardson")
    assert np.abs(rich - no_accel).max() > 10 * np.abs(rich - ref).max()
    assert np.abs(no_accel - ref).max() > 1e-6 * scale  # the term is not negligible


# ----------------------------------------------------------------------------- start-up
J1, J2, RATIO, K1, K2, KM, RB1 = 3.36, 0.0356, 3.46345, 1.5e6, 3e5, 8e8, 0.1805
LIGHT = jr.Material(rho=1e-9, E=200e9, G=79.3e9)


def two_inertia(mesh_stiffness: float = KM, coupling: float = K1) -> jr.System:
    """J1 -k1- gear | gear -k2- J2 (physics notes 5.6) on near-massless shafts (1e-9 kg/m^3:
    the shafts' and gears' inertia is 1e-15 of J2) sized for k = G J_p / L. The motor-side
    shaft is the coupling: its stiffness ``coupling`` (N m/rad) scales its shear modulus (the
    length stays that of K1)."""

    def shaft(name, d, k, material=LIGHT):
        jp = math.pi * d**4 / 32
        return jr.Shaft(name, lengths=[LIGHT.G * jp / k], outer_diameters=[d], material=material)

    # np.float64 G (not a weakly typed Python float) whatever ``coupling`` is: one compiled
    # program for the default train and the gradient test's concrete runs
    coupling_material = jr.Material(
        rho=LIGHT.rho, E=LIGHT.E, G=np.float64(LIGHT.G) * (coupling / K1)
    )
    return jr.System(
        shafts=[shaft("a", 0.05, K1, coupling_material), shaft("b", 0.03, K2)],
        disks=[
            jr.Disk("a", 0, mass=1.0, Ip=J1, It=J1 / 2),
            jr.Disk("b", 1, mass=1.0, Ip=J2, It=J2 / 2),
        ],
        gears=[
            jr.GearMesh(
                "a",
                1,
                "b",
                0,
                driving_base_radius=RB1,
                driven_base_radius=RB1 / RATIO,
                stiffness=mesh_stiffness,
            )
        ],
    )


def test_geared_two_inertia_step_torque_matches_closed_form():
    """A step torque T on J1 from rest, no load: the twist oscillates about its static value,
    ``T_shaft1 = T J2' / (J1 + J2') (1 - cos w t)``, ``J2' = n^2 J2``, w from the series
    stiffness (notes 5.6, 1638.66 rad/s); the driven shaft carries T_shaft1 / n, the mesh
    T_shaft1 on the bull gear, and the motor turns at ``T t / (J1 + J2') + J2' / (J1 + J2')
    x'/k_e`` with the twist ``x = T_shaft1 / k_e``. Error model: Newmark reproduces the
    oscillation exactly but at its warped frequency ``(2/h) atan(w h / 2)`` (trapezoidal), so
    against that discrete closed form the error is rounding (<= 1e-9 of the amplitude: 6000
    steps); against the continuous one the phase error ``w t (w h)^2 / 12`` (1.8e-5 of the
    amplitude at the end)."""
    system = two_inertia()
    torque = 1000.0
    n_steps = 6000
    duration = 0.024
    run = tr.start_up(
        system,
        ("a", 0, tr.ConstantTorque(torque)),
        [("b", 1, tr.ConstantTorque(0.0))],
        duration,
        scheme=tr.Newmark(),
        n_steps=n_steps,
        decimate=20,
        rated_torque=torque,
    )
    j2r = RATIO**2 * J2
    ke = 1.0 / (1.0 / K1 + 1.0 / (KM * RB1**2) + 1.0 / (RATIO**2 * K2))
    w = math.sqrt(ke * (J1 + j2r) / (J1 * j2r))
    h = duration / n_steps
    wd = 2.0 / h * math.atan(w * h / 2.0)
    t = np.asarray(run.times)
    amp = torque * j2r / (J1 + j2r)
    el = np.asarray(run.element_torques)
    mesh = np.asarray(run.mesh_torques)[:, 0]
    within(np.abs(el[:, 0] - amp * (1 - np.cos(wd * t))).max(), 1e-9 * amp, "startup: discrete")
    phase = w * t[-1] * (w * h) ** 2 / 12
    for x in (el[:, 0], el[:, 1] * RATIO, mesh):
        within(np.abs(x - amp * (1 - np.cos(w * t))).max(), 1.05 * phase * amp, "startup: cont")
    # the trapezoidal rule keeps the continuous eigenvectors: v = i w x, at the warped phase
    speed = torque * t / (J1 + j2r) + j2r / (J1 + j2r) * amp * w * np.sin(wd * t) / ke
    within(np.abs(np.asarray(run.motor_speed) - speed).max(), 1e-9 * speed.max(), "speed")
    # peaks: twice the static share, the dynamic amplification of a step
    ratios, mesh_ratios = run.peak_ratios()
    within(abs(float(ratios[0]) - 2 * amp / torque), 2 * phase * amp / torque, "peak ratio")
    assert run.cycles_above(0, 1.5 * amp) == int(w * t[-1] / (2 * np.pi) + 0.5)


def test_synchronous_start_matches_solve_ivp():
    """A synchronous motor's asynchronous start (average + twice-slip pulsating torque, the
    pulsation's phase ``2 p (w_s t - theta)`` from the motor's own angle) against solve_ivp on
    the two-inertia train's closed-form equations (massless gears and shafts: ``J1 theta1'' =
    T_m - k_e x``, ``J2' phi2'' = k_e x - n T_l``, ``x = theta1 - phi2``), the torque tables
    written out in numpy. Error model: Newmark's O(h^2) (observed order within 0.05 of 2) and
    Richardson's extrapolation removing at least 90 % of it (the Newton iterations converge to
    rounding, the near-massless nodes perturb by 1e-15)."""
    ws, p, tr_ = 2 * math.pi * 50.0 / 2, 2.0, 2000.0
    speeds, avg, pulse = (
        [0.0, 0.9 * ws, ws],
        [1.5 * tr_, 2.0 * tr_, 0.0],
        [0.6 * tr_, 0.4 * tr_, 0.0],
    )
    motor = tr.SynchronousMotor(ws, speeds, avg, pulse, pole_pairs=p)
    load = tr.QuadraticLoad(0.5 * tr_ / RATIO, RATIO * ws)
    duration = 0.2
    runs = [
        tr.start_up(
            two_inertia(),
            ("a", 0, motor),
            ("b", 1, load),
            duration,
            scheme=tr.Newmark(),
            n_steps=n,
            decimate=n // 200,
            newton=4,
        )
        for n in (4000, 8000)
    ]
    j2r = RATIO**2 * J2
    ke = 1.0 / (1.0 / K1 + 1.0 / (KM * RB1**2) + 1.0 / (RATIO**2 * K2))

    def rhs(t, y):
        th1, ph2, w1, w2 = y
        tm = np.interp(w1, speeds, avg) + np.interp(w1, speeds, pulse) * math.sin(
            2 * p * (ws * t - th1)
        )
        tl = RATIO * 0.5 * tr_ / RATIO * (w2 / ws) * abs(w2 / ws)  # n T_l(n w2), referred
        x = th1 - ph2
        return [w1, w2, (tm - ke * x) / J1, (ke * x - tl) / j2r]

    t = np.minimum(np.asarray(runs[0].times), duration)
    sol = solve_ivp(
        rhs, (0.0, duration), [0.0] * 4, method="DOP853", rtol=1e-10, atol=1e-12, t_eval=t
    )
    assert sol.success
    ref = ke * (sol.y[0] - sol.y[1])
    q = [np.asarray(r.element_torques)[:, 0] for r in runs]
    err = [np.abs(x - ref).max() for x in q]
    assert abs(np.log2(err[0] / err[1]) - 2.0) < 0.05
    within(np.abs((4 * q[1] - q[0]) / 3 - ref).max(), 0.1 * err[1], "synchronous: richardson")
    speed_err = [np.abs(np.asarray(r.motor_speed) - sol.y[2]).max() for r in runs]
    assert speed_err[1] < speed_err[0] / 3  # the speed converges at second order too


@functools.cache
def induction_reference():
    """``(system, motor, load, run)``: a 1 MW Kloss motor (breakdown 2.5 x rated, rated slip
    3 %) against a quadratic load absorbing 0.8 x rated, shared by two tests."""
    system = two_inertia()
    ws = 2 * math.pi * 50.0
    motor = tr.InductionMotor.from_rating(
        rated_power=1e6, rated_speed=0.97 * ws, synchronous_speed=ws, breakdown_ratio=2.5
    )
    t_rated = 1e6 / (0.97 * ws)
    # the load's torque on the driven shaft (which turns n times faster)
    load = tr.QuadraticLoad(0.8 * t_rated / RATIO, RATIO * 0.97 * ws)
    return system, motor, load, induction_start(system, motor, load)


def induction_start(system, motor, load):
    """One plan for the induction start-ups: 0.6 s in 12000 steps (w h = 0.08 at the train's
    1639 rad/s), a sample every 40 steps."""
    return tr.start_up(
        system,
        ("a", 0, motor),
        ("b", 1, load),
        0.6,
        n_steps=12000,
        decimate=40,
        newton=4,
        rated_torque=motor.breakdown_torque / 2.5,
    )


def test_induction_start_accelerates_to_the_slip_of_its_load():
    """Kloss motor against a quadratic load on the two-inertia train: the speed settles where
    the motor torque equals the load torque (solved by bisection here), and the torques are
    those of the motor curve at the computed speeds."""
    system, motor, load, run = induction_reference()
    w_end = float(run.motor_speed[-1])

    def net(x):
        return float(motor(x, 0.0, 0.0)) - RATIO * float(load(RATIO * x, 0.0, 0.0))

    ws = float(motor.synchronous_speed)
    lo, hi = 0.5 * ws, ws
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if net(mid) > 0 else (lo, mid)
    # the reduced model (2 modes + the static correction of the 2 torques) spans the 4 torsional
    # DOFs: it is the full model in other coordinates, equal to rounding (1e-9 of the torque:
    # the twists' own noise is 1e-10, see the gradient test)
    reduced = tr.start_up(
        system,
        ("a", 0, motor),
        ("b", 1, load),
        0.6,
        n_steps=12000,
        decimate=40,
        newton=4,
        modes=2,
    )
    within(
        np.abs(np.asarray(reduced.element_torques) - np.asarray(run.element_torques)).max(),
        1e-9 * np.abs(np.asarray(run.element_torques)).max(),
        "start-up: reduced",
    )
    # near the end the train's time constant is J / (dT/dw - dT_l/dw) ~ 0.01 s: settled
    assert abs(w_end / lo - 1) < 1e-6
    np.testing.assert_allclose(
        np.asarray(run.motor_torque), np.asarray(motor(run.motor_speed, 0.0, 0.0)), rtol=1e-13
    )
    assert float(np.max(run.residual)) < 1e-12


def test_start_up_speed_drives_a_run_up():
    """The free speed (issue item 2): ``StartUp.driving_profile`` is the first shaft's speed
    per unit ratio at the saved samples (a Table: its angle is the exact integral of the
    piecewise-linear speed, test_table_profile_integrates_the_angle_exactly), over the run's
    duration; only a rounding-level reversal at standstill is clipped (numpy only)."""
    system, _, _, run = induction_reference()
    profile = run.driving_profile(system)
    w = np.asarray(run.shaft_speeds)[:, 0] / abs(float(np.asarray(system.speed_ratios())[0]))
    assert np.min(w) > -1e-9 * np.max(w)
    np.testing.assert_array_equal(np.asarray(profile.speeds), np.maximum(w, 0.0))
    np.testing.assert_array_equal(np.asarray(profile.times), np.asarray(run.times))
    assert profile.speed_bounds()[1] == float(np.max(w)) > 0.9 * float(run.motor_speed[-1])


# ----------------------------------------------------------------------------- reduction
def test_modal_reduction_exact_with_every_mode_and_reports_its_error():
    """With every mode the reduced run is the full one (a change of coordinates: rounding);
    the static correction makes the reduced model's static response exact (at the reference
    speed: numpy solves, ~cond EPS); the reported steady-response error falls with the static
    correction at every probe."""
    system = small_geared_rotor()
    profile = tr.Ramp(50.0, 400.0, GEARED_T)
    kw = dict(scheme=tr.GeneralizedAlpha(0.8), **GEARED_PLAN)
    full = tr.run_up(system, GEARED_UNBALANCES, profile, GEARED_PROBES, **kw)
    loads = tr.reduction.load_patterns(system, GEARED_UNBALANCES)
    every = tr.modal_basis(system, system.n_dof, speed=200.0)
    red = tr.run_up(
        system, GEARED_UNBALANCES, profile, GEARED_PROBES, modes=every, reduction_speeds=4, **kw
    )
    scale = np.abs(np.asarray(full.displacements)).max()
    # rounding: the basis is M-orthonormal to ~n EPS cond(M) (the shafts' mass spread: 1e3),
    # and the runs' own rounding is ~1e-13 (2000 steps)
    diff = np.abs(np.asarray(red.displacements) - np.asarray(full.displacements)).max()
    within(diff, 1e-9 * scale, "reduction: every mode")
    within(np.asarray(red.reduction_error), 1e-9, "reduction: every mode, steady")
    few = tr.modal_basis(system, 12, speed=200.0, loads=loads)
    assert few.n_static == loads.shape[1]
    M, K, _, _ = (np.asarray(x) for x in jr.assemble(system, 200.0))
    b = few.basis
    static = np.linalg.lstsq(K, loads, rcond=None)[0]  # K is singular along the free twist
    static_r = b @ np.linalg.solve(b.T @ K @ b, b.T @ loads)
    lateral = np.flatnonzero(np.tile([1, 1, 1, 1, 0], system.n_dof // 5))
    within(np.abs(static_r - static)[lateral].max(), 1e-9 * np.abs(static).max(), "static")
    speeds = np.linspace(50.0, 400.0, 12)
    err = tr.reduction_error(system, GEARED_UNBALANCES, few, speeds, GEARED_PROBES)
    bare = tr.reduction_error(
        system, GEARED_UNBALANCES, tr.modal_basis(system, 12, speed=200.0), speeds, GEARED_PROBES
    )
    assert np.all(err < bare) and np.all(err > 0), (err, bare)


# ----------------------------------------------------------------------------- gradients
def geared_peak(x):
    """The driven probe's peak radius of a fast run-up of the geared rotor (100 -> 600 rad/s)
    as a function of ``x = (duration (s), a driven bearing's damping cxx = cyy (N s/m), mesh
    stiffness (N/m))``: the acceleration rate is ``500 / duration``."""
    system = small_geared_rotor()
    duration, damping, stiffness = x[0], x[1], x[2]
    b = system.bearings[2]
    bearing = jr.Bearing(b.shaft, b.node, kxx=b.kxx, kyy=b.kyy, cxx=damping, cyy=damping)
    g = system.gears[0]
    mesh = jr.GearMesh(
        g.driving_shaft,
        g.driving_node,
        g.driven_shaft,
        g.driven_node,
        driving_base_radius=g.driving_base_radius,
        driven_base_radius=g.driven_base_radius,
        stiffness=stiffness,
        damping=g.damping,
    )
    bearings = (*system.bearings[:2], bearing, system.bearings[3])
    system = system.replace_components({"bearing": bearings, "gear": (mesh,)})
    run = tr.run_up(
        system,
        GEARED_UNBALANCES,
        tr.Ramp(100.0, 600.0, duration),
        GEARED_PROBES,
        scheme=tr.GeneralizedAlpha(0.8),
        **GEARED_PLAN,
    )
    return run.peak(1)[0]


def test_run_up_peak_gradient_matches_central_differences_with_bounded_memory():
    """d(peak orbit)/d(run-up duration, bearing damping, mesh stiffness) through the scan, in
    one reverse pass, against central differences. Error model
    (helpers.central_difference_error, relative steps): the peak sample's value depends on the
    duration T through the phase accumulated up to it, ~w T ~ 250 rad (w = 2076 rad/s, the
    driven 1x at the end), so it changes on the scale L = 1 / (w T) ~ 2e-3 of T; damping and
    stiffness change it on L ~ 0.3 (a resonance's width); the run's relative noise is its
    accumulated rounding, eta = 1e-12 (3840 steps x ~1e-16 residual, x 10 for the undamped
    torsional modes); the derivative is that of the scheme (corrections against the exact
    matrices: contraction rho^3 < 1e-15). Memory: the compiled gradient's temporaries must be
    below a quarter of what storing one state (d, v, a, f) per step would take: the
    checkpointed scans keep a state per segment and per sample, not per step."""
    x0 = np.array([GEARED_T, 2.5e3, 2e8])
    grad_fn = jax.jit(jax.grad(geared_peak))
    compiled = grad_fn.lower(jnp.asarray(x0)).compile()
    per_step = 4 * small_geared_rotor().n_dof * 8 * GEARED_PLAN["n_steps"]
    memory = compiled.memory_analysis()
    if memory is not None:  # CPU backends report it
        assert memory.temp_size_in_bytes < per_step / 4, (memory.temp_size_in_bytes, per_step)
    grad = np.asarray(compiled(jnp.asarray(x0))) * x0
    forward = geared_peak  # concrete inputs: the compiled run of GEARED_PLAN, no new program

    def f(x):
        return float(forward(x))  # numpy in, numpy out: no small programs compiled

    assert_matches_central_difference(
        grad[:1], f, x0, np.diag(x0)[:1], scale=2e-3, noise=1e-12, label="run-up d/dT"
    )
    assert_matches_central_difference(
        grad[1:], f, x0, np.diag(x0)[1:], scale=0.3, noise=1e-12, label="run-up d/d(c, k)"
    )
    assert np.all(np.abs(grad) > 1e-4 * f(x0))  # each parameter moves the peak


def induction_peak(x):
    """Peak torque of the first shaft in the induction start of the two-inertia train, as a
    function of ``x = (mesh stiffness (N/m), breakdown torque (N m), load torque (N m),
    coupling stiffness k1 (N m/rad))``."""
    ws = 2 * math.pi * 50.0
    motor = tr.InductionMotor(ws, x[1], INDUCTION.breakdown_slip)
    load = tr.QuadraticLoad(x[2], RATIO * 0.97 * ws)
    run = induction_start(two_inertia(x[0], x[3]), motor, load)
    return run.peak_torques()[0]


INDUCTION = tr.InductionMotor.from_rating(
    rated_power=1e6,
    rated_speed=0.97 * 2 * math.pi * 50.0,
    synchronous_speed=2 * math.pi * 50.0,
    breakdown_ratio=2.5,
)


def test_start_up_peak_torque_gradient_matches_central_differences():
    """d(peak shaft torque)/d(mesh stiffness, breakdown torque, load torque, coupling stiffness)
    through the Newton-implicit start-up. Error model (relative steps): the peak changes on the
    scale L = 0.05 (the motor curve moves the sample of the first torque peak); the run's noise
    is that of the elastic deflections, which are differences of absolute angles: the stiffness
    times the angles rounds to EPS |theta| / |deflection| of the torques, with |theta| the
    driven shaft's angle at the peak (n x the motor's angle, integrated from the run's speeds)
    and the mesh's deflection (peak torque / (k_m r_b1^2)) the smallest (computed below:
    ~1e-10); the Newton iterations converge quadratically (4 of them: to rounding)."""
    x0 = np.array(
        [KM, float(INDUCTION.breakdown_torque), 0.8 * 1e6 / (0.97 * 100 * math.pi) / RATIO, K1]
    )
    grad = np.asarray(jax.jit(jax.grad(induction_peak))(jnp.asarray(x0))) * x0
    forward = induction_peak  # concrete inputs: the induction test's compiled run
    peak = float(forward(x0))
    run = induction_reference()[3]  # the same drive as x0
    k = int(np.argmax(np.abs(run.element_torques[:, 0])))
    angle = RATIO * np.trapezoid(run.motor_speed[: k + 1], run.times[: k + 1])
    noise = EPS * angle / (peak / (KM * RB1**2))
    assert_matches_central_difference(
        grad[:3],
        lambda x: float(forward(x)),
        x0,
        np.diag(x0)[:3],
        scale=0.05,
        noise=noise,
        label="start-up gradient",
    )
    # the coupling dominates the series stiffness k_e (share k_e / k1 = 0.68): it moves the
    # train's frequency, d ln w / d ln k1 = k_e / (2 k1), so the phase at the peak (w t_peak
    # ~ 500 rad) changes on the scale L = 1 / (w t_peak k_e / (2 k1)) of ln k1; its twist
    # (peak / k1) is larger than the mesh's, so the noise above bounds it too
    ke = 1.0 / (1.0 / K1 + 1.0 / (KM * RB1**2) + 1.0 / (RATIO**2 * K2))
    j2r = RATIO**2 * J2
    w = math.sqrt(ke * (J1 + j2r) / (J1 * j2r))
    scale = 1.0 / (w * float(run.times[k]) * ke / (2.0 * K1))
    assert_matches_central_difference(
        grad[3:],
        lambda x: float(forward(x)),
        x0,
        np.diag(x0)[3:],
        scale=scale,
        noise=noise,
        label="start-up gradient: coupling",
    )
    assert np.all(np.abs(grad) > 1e-2 * peak)


# ----------------------------------------------------------------------------- command line
def test_cli_transient_writes_a_report(tmp_path, capsys):
    """``jaxrotor transient MODEL --run-up ...``: the report folder with its figures, and a
    summary whose numbers are those of the run (probe peaks)."""
    import json

    from jaxrotor import cli

    model = jr.Model(
        name="geared",
        system=small_geared_rotor(),
        unbalances=GEARED_UNBALANCES,
        probes=(jr.Probe("pinion", "driven", 2), jr.Probe("driver disk", "driver", 1)),
        rated_speed=300.0,
    )
    path = tmp_path / "geared.toml"
    jr.save(model, path)
    out = tmp_path / "out"
    argv = ["transient", str(path), "--run-up", "0", "3000", "--duration", "0.03"]
    assert cli.main([*argv, "--out", str(out)]) == 0
    folder = out / "geared-transient"
    names = {p.name for p in folder.iterdir()}
    assert {"summary.json", "runup.csv", "report.html", "report.md"} <= names
    assert {"runup_bode.png", "runup_waterfall.png", "runup_orbits.png"} <= names
    summary = json.loads((folder / "summary.json").read_text())
    run = tr.run_up(model.system, model.unbalances, tr.Ramp(0.0, 100 * math.pi, 0.03), model.probes)
    peak = summary["run_up"]["probes"]["pinion"]["max_peak_to_peak_um"]
    assert peak == float(jr.units.m_to_um(2 * run.peak("pinion")[0]))  # the same run
    assert "report written to" in capsys.readouterr().out
    # no analysis asked, or a start-up without the motor's power: one line and status 2
    assert cli.main(["transient", str(path), "--out", str(out)]) == 2
    assert "--run-up" in capsys.readouterr().err
    assert cli.main(["transient", str(path), "--startup", "--out", str(out)]) == 2
    assert "--power" in capsys.readouterr().err


def test_start_up_report_and_default_drive(tmp_path):
    """The start-up part of the report (``--startup``), from the induction run of the tests
    (nothing compiled): torque histories, peaks and ratios as the run has them; and the
    default drive of a model: a Kloss motor at the driver's largest inertia, the load at the
    last shaft's, the nearest 60 Hz synchronous speed above the rated one."""
    import json

    from jaxrotor.report import transient as rt

    system, motor, load, run = induction_reference()
    model = jr.Model(name="two inertias", system=system, unbalances=(), rated_speed=300.0)
    settings = rt.StartupSettings(("a", 0, motor), ("b", 1, load), 0.6, 1e6 / 304.7, "Kloss")
    res = rt.TransientResults(model, None, None, run, settings, np.array([1638.66]))
    folder = rt.write_transient_report(res, tmp_path / "report")
    assert {"startup.csv", "startup_torques.png", "report.html"} <= {
        p.name for p in folder.iterdir()
    }
    summary = json.loads((folder / "summary.json").read_text())["startup"]
    ratios, mesh = run.peak_ratios()
    assert summary["worst_element"]["ratio_to_rated"] == float(np.max(ratios))
    assert summary["gear_meshes"]["a -> b"]["ratio_to_rated"] == float(mesh[0])
    geared = jr.Model(name="g", system=small_geared_rotor(), unbalances=(), rated_speed=300.0)
    drive = rt.startup_settings(geared, power=5e4, duration=1.0)
    assert drive.motor[:2] == ("driver", 1) and drive.load[:2] == ("driven", 1)
    assert float(drive.motor[2].synchronous_speed) == pytest.approx(120 * math.pi, rel=1e-15)
    assert drive.rated_torque == pytest.approx(5e4 / 300.0, rel=1e-15)
