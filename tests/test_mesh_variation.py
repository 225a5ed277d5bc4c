"""Mesh-stiffness variation (jaxrotor.analysis.mesh_variation): Hill's method against the Mathieu
equation's closed form and a monodromy matrix, and the harmonic-balance response of a geared
pair against time integration, converging in the order."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import EPS, POST_EPS, SCE_FACTOR, replace_leaf
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import jaxrotor as jr
from jaxrotor.analysis import mesh_variation as mv
from jaxrotor.model.excitations import MeshStiffnessVariation

W0 = 100.0  # rad/s: the Mathieu oscillator's natural frequency
EPS_M = 0.1  # relative stiffness variation: x'' + W0^2 (1 + EPS_M cos(W t)) x = 0


def _hill_unstable(w: float, order: int) -> bool:
    lam, central = mv.floquet_exponents(
        [[1.0]], [[0.0]], [[W0**2]], [[1.0]], [W0**2 * EPS_M / 2], w, order
    )
    lam = lam[central]
    return bool(lam.real.max() > 1e-9 * np.abs(lam).max())


def _monodromy_unstable(w: float) -> bool:
    """|Floquet multiplier| > 1 from the monodromy matrix (DOP853 over one period)."""
    period = 2 * np.pi / w

    def rhs(t, y):
        return [y[1], -(W0**2) * (1 + EPS_M * np.cos(w * t)) * y[0]]

    cols = [
        solve_ivp(rhs, (0, period), y0, "DOP853", rtol=1e-13, atol=1e-15).y[:, -1]
        for y0 in ([1.0, 0.0], [0.0, W0])
    ]
    phi = np.stack(cols, 1) @ np.diag([1.0, 1.0 / W0])
    return bool(np.abs(np.linalg.eigvals(phi)).max() > 1 + 1e-9)


def _boundary(unstable, lo: float, hi: float, n: int = 60) -> float:
    """Bisection between a stable ``lo`` side and an unstable ``hi`` side (or vice versa)."""
    s_lo = unstable(lo)
    assert unstable(hi) != s_lo
    for _ in range(n):
        mid = 0.5 * (lo + hi)
        if unstable(mid) == s_lo:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _series_boundaries() -> tuple[float, float]:
    """The first instability tongue of the Mathieu equation in closed form: with ``z = W t / 2``
    the equation is ``x'' + (a - 2 q cos 2z) x = 0``, ``a = 4 W0^2 / W^2``, ``q = -a EPS_M / 2``;
    its boundaries are the characteristic values ``a_1(q)``, ``b_1(q)`` (DLMF 28.6.1-2):
    ``1 +- q - q^2/8 -+ q^3/64 - q^4/1536 +- 11 q^5/36864 + O(q^6)``."""

    def a1(a, sign):
        q = a * EPS_M / 2
        return 1 + sign * q - q**2 / 8 - sign * q**3 / 64 - q**4 / 1536 + sign * 11 * q**5 / 36864

    out = []
    for sign in (1.0, -1.0):
        a = brentq(lambda a, s=sign: a - a1(a, s), 0.5, 1.5, xtol=1e-15)
        out.append(2 * W0 / np.sqrt(a))
    return min(out), max(out)


def test_mathieu_instability_boundary_matches_closed_form_and_monodromy():
    """Error model: the series omits O(q^6) (|q| = 0.05: ~1.6e-8; its q^6 coefficient is 8e-5,
    so the boundary is good to ~1e-12 relative). The monodromy's DOP853 tolerance 1e-13 over
    one period moves the multipliers by ~1e-12 and the bisection stops at 2^-40 of the bracket:
    it must agree to 1e-9. Hill's method of order 4 has converged in the order (the ladder's
    error falls by ~EPS_M / 8 per order); near a boundary the two Floquet exponents nearly
    coalesce, so the QZ rounding of their real parts is amplified to ~eps ||A|| / gap, with the
    gap ~ sqrt(distance to the boundary): it exceeds the 1e-9 threshold only within ~1e-13 of
    the boundary. So it must agree to 1e-9 too. The first-order closed form ``a = 1 +- q``
    (two-term harmonic balance) misses the boundary by ``q^2 / 8`` (asserted > 1e-6, so the
    comparison can fail)."""
    lo, hi = _series_boundaries()
    centre = 2 * W0
    for ref, start in ((lo, 0.9 * centre), (hi, 1.1 * centre)):
        hill = _boundary(lambda w: _hill_unstable(w, 4), start, centre)
        mono = _boundary(_monodromy_unstable, start, centre, n=40)
        assert abs(hill - ref) <= 1e-9 * ref, (hill, ref)
        assert abs(mono - ref) <= 1e-9 * ref, (mono, ref)
    q_hi = brentq(lambda a: a - (1 - a * EPS_M / 2), 0.5, 1.5)  # a = 1 - q: the upper W
    crude = 2 * W0 / np.sqrt(q_hi)
    assert abs(crude - hi) > 1e-6 * hi


# ------------------------------------------------------------------ the geared pair
#: k_1, k_2 (fractions of the mean mesh stiffness) and phases of the stiffness variation.
K_FRAC, K_PHASES = (0.2, 0.05), (0.0, 0.6)
P_REF = 6  # order of the independent numpy harmonic balance that starts the integration


def _variation(tg):
    return MeshStiffnessVariation(0, tg.Z1, [f * tg.KM for f in K_FRAC], list(K_PHASES))


def _numpy_ladder(tg, system, order):
    """Independent harmonic balance in numpy: ``[(nu_p, Z_p)]`` of both shafts' ladders (their
    forces from ``tg.numpy_harmonics``: F = D Z), dense solves of size (2 order + 1) n."""
    M, K, C, G = (np.asarray(x) for x in jr.assemble(system, tg.SPEED))
    _, hv, mesh, _ = tg._geometry(system)
    n = M.shape[0]
    h = np.zeros(n)
    h[mesh] = hv
    H = np.outer(h, h)
    kap = 0.5 * np.array(K_FRAC) * tg.KM * np.exp(1j * np.array(K_PHASES))
    w_m = tg.Z1 * tg.SPEED
    L = 2 * order + 1
    ps = np.arange(-order, order + 1)
    ref, _ = tg.numpy_harmonics(system)
    out = []
    for w, z, eps in ref[:2]:  # the shafts' harmonics (no TE here)
        f = (K - w**2 * M + 1j * w * (C + G)) @ z
        A = np.zeros((L * n, L * n), complex)
        rhs = np.zeros((L, n), complex)
        for i, p in enumerate(ps):
            nu = w + p * w_m
            A[i * n : (i + 1) * n, i * n : (i + 1) * n] = K - nu**2 * M + 1j * nu * (C + G)
            for d in (1, 2):
                for kk, j in ((kap[d - 1], i - d), (np.conj(kap[d - 1]), i + d)):
                    if 0 <= j < L:
                        A[i * n : (i + 1) * n, j * n : (j + 1) * n] += kk * H
            if p == 0:
                rhs[i] = f
            elif abs(p) <= 2:
                rhs[i] = -(kap[p - 1] if p > 0 else np.conj(kap[-p - 1])) * eps * h
        zz = np.linalg.solve(A, rhs.ravel()).reshape(L, n)
        out += [(w + p * w_m, zz[i]) for i, p in enumerate(ps)]
    return out


def _time_domain(tg, system, ladder, rtol):
    """DOP853 over one driver revolution with ``K(t) = K + dk(t) h h^T`` and the runout force
    ``-h (k_m(t) eps + c_m eps')`` (the forces of test_gear_excitation but the TE), started on
    the state of ``ladder``."""
    M, K, C, G = (np.asarray(x) for x in jr.assemble(system, tg.SPEED))
    n = M.shape[0]
    minv = np.linalg.inv(M)
    nvec, hv, mesh, omega = tg._geometry(system)
    h = np.zeros(n)
    h[mesh] = hv
    mh = minv @ h
    w_m = tg.Z1 * tg.SPEED
    amps, phs = np.array(K_FRAC) * tg.KM, np.array(K_PHASES)
    unb = [(system.dof(s, nd, "u"), omega[s], me, ph) for s, nd, me, ph in tg.UNBALANCES]
    run = [
        ((omega["driver"], 1.0) if g == "driving" else (omega["driven"], -1.0), e, a)
        for g, e, a in tg.RUNOUTS
    ]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ K, -minv @ (C + G)]])

    def rhs(t, y):
        dk = amps[0] * np.cos(w_m * t + phs[0]) + amps[1] * np.cos(2 * w_m * t + phs[1])
        eps = deps = 0.0
        for (om, sign), e, ang in run:
            a = ang + om * t
            eps += sign * e * (nvec[0] * np.cos(a) + nvec[1] * np.sin(a))
            deps += sign * e * om * (-nvec[0] * np.sin(a) + nvec[1] * np.cos(a))
        f = np.zeros(n)
        for iu, om, me, ph in unb:
            f[iu] += me * om**2 * np.cos(ph + om * t)
            f[iu + 1] += me * om**2 * np.sin(ph + om * t)
        acc = minv @ f - mh * (dk * (h @ y[:n]) + (tg.KM + dk) * eps + tg.CM * deps)
        return A @ y + np.r_[np.zeros(n), acc]

    y0 = sum(np.real(np.r_[z, 1j * nu * z]) for nu, z in ladder)
    scale = np.abs(y0[:n]).max()
    atol = np.r_[np.full(n, rtol * scale), np.full(n, rtol * scale * 4 * w_m)]
    t_end = 2 * np.pi / tg.SPEED
    sol = solve_ivp(rhs, (0, t_end), y0, "DOP853", rtol=rtol, atol=atol, dense_output=True)
    assert sol.success
    t = np.linspace(0, t_end, 801)
    return t, sol.sol(t)[:n].T


def _fit(t, x, freqs):
    basis = np.concatenate([np.cos(np.outer(t, freqs)), -np.sin(np.outer(t, freqs))], axis=1)
    coef, *_ = np.linalg.lstsq(basis, x, rcond=None)
    gain = np.sqrt(t.size) / np.linalg.svd(basis, compute_uv=False).min()
    return coef[: len(freqs)] + 1j * coef[len(freqs) :], gain


def _real_amplitudes(pairs, freqs):
    """Amplitude at each positive frequency of ``sum Re(Z e^{i nu t})``: Z at +f, conj at -f."""
    out = np.zeros((len(freqs), *np.shape(pairs[0][1])), complex)
    for nu, z in pairs:
        i = int(np.argmin(np.abs(freqs - abs(nu))))
        assert abs(freqs[i] - abs(nu)) < 1e-6
        out[i] += z if nu > 0 else np.conj(z)
    return out


@pytest.fixture(scope="module")
def pair():
    import test_gear_excitation as tg

    system = tg.geared_pair()
    ladder = _numpy_ladder(tg, system, P_REF)
    freqs = np.unique(np.round(np.abs([nu for nu, _ in ladder]), 9))
    t, q = _time_domain(tg, system, ladder, 1e-12)
    _, q_loose = _time_domain(tg, system, ladder, 1e-10)
    return dict(tg=tg, system=system, ladder=ladder, freqs=freqs, t=t, q=(q, q_loose))


def test_harmonic_balance_converges_in_the_order_to_time_integration(pair):
    """The time-domain fit (started on the order-6 numpy balance; error: the whole difference
    to the run at 100 x the tolerance, plus the neglected order-7 harmonics, which the edge
    harmonics of order 6 bound) agrees with the order-6 numpy balance; jaxrotor's balance of
    order P converges to it: the error falls with P, and at P = 3 it is within 10 x the
    truncation indicator (the edge harmonics' relative size, a geometric ladder's next term is
    smaller) plus the time-domain bound."""
    tg, system, freqs = pair["tg"], pair["system"], pair["freqs"]
    iu = system.dof("driven", 1, "u")
    rows = [iu, iu + 1]
    (q, q_loose), t = pair["q"], pair["t"]
    x, gain = _fit(t, q[:, rows], freqs)
    x_l, _ = _fit(t, q_loose[:, rows], freqs)
    scale = np.abs(x).max()
    ref = _real_amplitudes([(nu, z[rows]) for nu, z in pair["ladder"]], freqs)
    edge = max(np.abs(z[rows]).max() for nu, z in pair["ladder"][:: 2 * P_REF]) / scale
    td_bound = np.abs(x - x_l).max() / scale + gain * edge
    assert np.abs(x - ref).max() / scale <= td_bound + 16 * EPS
    ex = tg.excitations()
    errs, truncs = [], []
    for order in (1, 2, 3):
        resp = mv.parametric_response(
            system,
            [tg.SPEED],
            _variation(tg),
            unbalances=ex["unbalances"],
            runouts=ex["runouts"],
            # with the TE ladders at order 1: the same program as the TE test's (compiled once)
            transmission_errors=ex["transmission_errors"] if order == 1 else (),
            order=order,
            stability=False,  # (the next test covers it)
            throw=False,
        )
        nu = np.asarray(resp.frequencies())[0]
        z = np.asarray(resp.amplitudes)[0][..., rows]
        got = _real_amplitudes(
            [(nu[k, j], z[k, j]) for k in range(2) for j in range(nu.shape[1])], freqs
        )
        errs.append(np.abs(got - x).max() / scale)
        truncs.append(float(np.asarray(resp.truncation)[0]))
    assert errs[0] > errs[1] > errs[2], errs
    assert errs[2] <= 10 * truncs[2] + td_bound, (errs, truncs, td_bound)


def test_parametric_instability_is_raised_and_matches_the_monodromy(pair):
    """A lightly damped mesh (c_m = 300 N s/m) with k_1 = 0.5 k_bar at 1900 rad/s (7 x 1900 =
    13300 rad/s, about twice the mesh mode's 7150 rad/s): the principal parametric resonance.
    ``parametric_response`` raises; with ``throw=False`` it flags the speed and reports the
    growth rate, which the monodromy matrix of the free equations (DOP853 over one mesh period,
    rtol 1e-12: multipliers to ~1e-11, so the rate to ~1e-11 / T) confirms within what Hill's
    order 3 leaves out (bounded by its change from order 2); 300 rad/s is stable. Before the
    fundamental-strip selection of ``floquet_exponents``, an edge artefact (145.2 1/s at
    |Im| ~ 2.5 w_m) was reported here instead of the true 141.6 1/s."""
    tg = pair["tg"]
    system = replace_leaf(tg.geared_pair(), ".gears[0].damping", 300.0)
    var = MeshStiffnessVariation(0, tg.Z1, [0.5 * tg.KM, 0.0], [0.0, 0.0])
    ex = tg.excitations()
    kw = dict(unbalances=ex["unbalances"], runouts=ex["runouts"], order=3)  # compiled above
    with pytest.raises(mv.ParametricInstabilityError, match="1900"):
        mv.parametric_response(system, [1900.0], var, **kw)
    resp = mv.parametric_response(system, [300.0, 1900.0], var, throw=False, **kw)
    assert np.asarray(resp.unstable).tolist() == [False, True]
    sigma_hill = float(resp.max_real_exponent[1])
    sigma_2 = float(mv.stability_margin(system, var, np.array([1900.0]), 2)[0][0])
    # the monodromy matrix of M q'' + (C + G) q' + (K + dk(t) H) q = 0 over T = 2 pi / w_m
    M, K, C, G = (np.asarray(x) for x in jr.assemble(system, 1900.0))
    n = M.shape[0]
    minv = np.linalg.inv(M)
    _, hv, mesh, _ = tg._geometry(system)
    h = np.zeros(n)
    h[mesh] = hv
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ K, -minv @ (C + G)]])
    B = np.block([[np.zeros((n, n)), np.zeros((n, n))], [-minv @ np.outer(h, h), np.zeros((n, n))]])
    w_m = tg.Z1 * 1900.0
    period = 2 * np.pi / w_m

    def rhs(t, y):
        return (A + 0.5 * tg.KM * np.cos(w_m * t) * B) @ y

    cols = [
        solve_ivp(rhs, (0, period), e, "DOP853", rtol=1e-12, atol=1e-14).y[:, -1]
        for e in np.eye(2 * n)
    ]
    mu = np.abs(np.linalg.eigvals(np.stack(cols, 1))).max()
    sigma_mono = np.log(mu) / period
    assert sigma_hill > 0
    # the ladder converges geometrically (orders 2 -> 3 changed it by 1e-5 relative), so the
    # last change bounds what order 3 leaves out
    change = abs(sigma_hill - sigma_2)
    assert change <= 1e-4 * sigma_hill
    assert abs(sigma_hill - sigma_mono) <= change + 1e-11 / period, (
        sigma_hill,
        sigma_mono,
    )


def _numpy_te_ladder(tg, system, var, order, n):
    """The ladder of TE harmonic n (base w = n w_m) in numpy, with its rung p = -n at frequency
    exactly 0: ``(A, rhs, ps)``. A is singular there (the free twist)."""
    M, K, C, G = (np.asarray(x) for x in jr.assemble(system, tg.SPEED))
    _, hv, mesh, _ = tg._geometry(system)
    N = M.shape[0]
    h = np.zeros(N)
    h[mesh] = hv
    H = np.outer(h, h)
    kap = 0.5 * np.asarray(var.amplitudes) * np.exp(1j * np.asarray(var.phases))
    w_m = tg.Z1 * tg.SPEED
    w = n * w_m
    eps = -tg.TE_AMPS[n - 1] * np.exp(1j * tg.TE_PHASES[n - 1])
    L = 2 * order + 1
    ps = np.arange(-order, order + 1)
    A = np.zeros((L * N, L * N), complex)
    rhs = np.zeros((L, N), complex)
    for i, p in enumerate(ps):
        nu = 0.0 if p == -n else w + p * w_m
        A[i * N : (i + 1) * N, i * N : (i + 1) * N] = K - nu**2 * M + 1j * nu * (C + G)
        for d in range(1, len(kap) + 1):
            for kk, j in ((kap[d - 1], i - d), (np.conj(kap[d - 1]), i + d)):
                if 0 <= j < L:
                    A[i * N : (i + 1) * N, j * N : (j + 1) * N] += kk * H
        if p == 0:
            rhs[i] = -(tg.KM + 1j * w * tg.CM) * eps * h
        elif abs(p) <= len(kap):
            rhs[i] = -(kap[p - 1] if p > 0 else np.conj(kap[-p - 1])) * eps * h
    return A, rhs.ravel(), h


def test_transmission_error_under_a_varying_stiffness_matches_the_minimum_norm_solve():
    """TE harmonics n = 1, 2 of the geared pair under the stiffness variation, order 1: the
    ladder of n = 1 holds a rung at frequency 0 where K is singular (the pair's free twist;
    nothing holds it in torsion). Reference: numpy's SVD least squares of the ladder, whose
    minimum-norm solution is the zero-mean-rotation one (the null space is the twist at that
    rung alone); for n = 2 (no zero rung, A regular) it is the ordinary solution.

    Error model: the reference is backward stable on the singular system, its forward error in
    the complement of the null space ``<= 2 N cond_eff eps`` (``cond_eff = s_1 / s_{N-1}``, N the
    ladder size, 2: the SVD's and the product's roundings); jaxrotor's lateral DOFs agree to
    its error estimates plus that; every DOF (torsion included) to ``2 N cond_eff eps`` each
    (the shifted matrix has the singular values of A but the null one, which becomes
    ``||K||_2``, within them). The load's projection on the twist and K's residual on it are at
    rounding level (``twist_check``), and the mean rotation is zero to the forward error."""
    import test_gear_excitation as tg

    system = tg.geared_pair()
    var = _variation(tg)
    order = 1  # TE harmonic 1's ladder holds the zero rung (p = -1), harmonic 2's does not
    ex = tg.excitations()
    tes = ex["transmission_errors"]
    resp = mv.parametric_response(
        system,
        [tg.SPEED],
        var,
        unbalances=ex["unbalances"],
        runouts=ex["runouts"],
        transmission_errors=tes,
        order=order,
        stability=False,
        throw=False,
    )
    n_s = len(system.shafts)
    assert np.all(np.asarray(resp.status)[0, n_s:] == jr.solve.status.OK)
    z = np.asarray(resp.amplitudes)[0]  # (n_h, L, N)
    assert np.asarray(resp.ratios)[n_s:].tolist() == [tg.Z1, 2 * tg.Z1]
    _, phi, _ = mv.rigid_modes(system, tg.SPEED)
    assert phi.shape[1] == 1  # one free twist
    lat = np.flatnonzero(system.dof_mask("translational"))
    for k, n in enumerate((1, 2)):
        A, rhs, h = _numpy_te_ladder(tg, system, var, order, n)
        sv = np.linalg.svd(A, compute_uv=False)
        if n <= order:
            assert sv[-1] < 1e-12 * sv[0] < sv[-2]  # singular, by one
        ref = np.linalg.lstsq(A, rhs, rcond=None)[0].reshape(z.shape[1:])
        got = z[n_s + k]
        scale = np.abs(ref).max()
        cond_eff = sv[0] / (sv[-2] if n <= order else sv[-1])
        bound = 2 * A.shape[0] * cond_eff * EPS
        err = float(np.asarray(resp.error_estimate)[0, n_s + k])
        assert np.abs(got - ref)[:, lat].max() <= (SCE_FACTOR * err + bound + POST_EPS) * scale
        assert np.abs(got - ref).max() <= 2 * bound * scale
        check = float(np.asarray(resp.twist_check)[0, n_s + k])
        if n <= order:  # the zero rung: a static mesh deflection, no mean rotation
            zero = order - n
            assert np.abs(h @ ref[zero]) > 1e-3 * np.abs(h @ ref[order])
            assert np.abs(phi[:, 0] @ got[zero]) <= bound * scale
            assert 0 < check <= mv.TWIST_TOL
        else:
            assert sv[-1] > 1e-9 * sv[0] and check == 0.0
    # a TE of another tooth count than the variation's is refused
    other = MeshStiffnessVariation(0, tg.Z1 + 1, [1e6])
    with pytest.raises(ValueError, match="only the varying mesh's own transmission error"):
        mv.parametric_response(system, [tg.SPEED], other, transmission_errors=tes)
