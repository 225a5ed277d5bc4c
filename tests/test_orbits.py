"""Tests for jaxrotor.analysis.orbits: exact radii vs a torus-grid + optimiser oracle, Eq. (26),
sampling,
ellipse axes (anisotropic Jeffcott, physics notes 5.2), gradients vs finite differences, jit/vmap.

Random cases are batched, and most tests use batches of NB = 24 cases, so that each compiled
kernel is reused across tests (compilation dominates the run time).

Tolerances (error model for the whole module; see also tests/helpers.py, "tolerances"). The
coefficients are O(1) (scale ``s1(A) + s1(B)``), and every radius is a stationary extremum over
the phase angles of a quadratic form evaluated in a few dozen operations, so its rounding is
<= ~50 EPS = 1e-14 of the scale; the searches stop at 1e-15 rad (rtsafe), where the value is
stationary, so the stopping error is quadratic (~1e-30); the scipy oracle stops at gtol 1e-14
(value error ~gtol^2). Hence ``rtol = 1e-13`` (450 EPS, a factor ~10 over the 50-EPS model)
for max radii, semi-axes and identities of a few products, ``1e-15``/``1e-14`` where the
result is one or two correctly rounded operations on exact inputs (a sqrt, a product of
small integers), and ``1e-12`` where a minimum passes through ``sqrt`` of a difference of
squares (absolute error EPS scale^2 / r: 1e-12 of the scale for r >= 1e-2 scale). Exact
equality only for exact zeros by construction (A = B = 0, a kink where the gradient vanishes)
and integers. Grid-based references state their grid's resolution (torus grid of step h: a
max is missed by ~h^2/8 relative). Finite differences (``_grad_and_fd``,
``helpers.assert_matches_central_difference``): O(1) data whose radii change on the scale
L = 0.01 (the smallest family's eps, the closest singular values: curvature near kinks), each
radius converged to rounding (eta = 100 EPS for the search and the few operations after it).
"""

import logging

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from helpers import EPS, assert_matches_central_difference, assert_no_recompile  # noqa: E402
from scipy.ndimage import maximum_filter, minimum_filter  # noqa: E402
from scipy.optimize import minimize  # noqa: E402

from jaxrotor.analysis import orbits  # noqa: E402

EPS_FAMILIES = (1.0, 0.3, 0.1, 0.01)
N_PER_FAMILY = 50
NB = 24  # batch size shared by most tests, so that the phase search compiles only a few times


# ----------------------------------------------------------------------------- helpers
def _random_sets(seed=0, n=N_PER_FAMILY):
    """A ~ N(0,1), B ~ eps N(0,1) for the four families: arrays (4n, 2, 2)."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(len(EPS_FAMILIES) * n, 2, 2))
    eps = np.repeat(EPS_FAMILIES, n)[:, None, None]
    return A, eps * rng.normal(size=A.shape)


def _special_sets():
    """Degenerate and hard cases: rank-1, near rank-1, B = 0, segments, nested, circles."""
    rng = np.random.default_rng(7)
    u, v = rng.normal(size=2), rng.normal(size=2)
    rank1 = np.outer(u, v)
    near = rank1 + 1e-3 * np.array([[0.3, -0.2], [0.1, 0.4]])
    cases = [
        (rank1, np.zeros((2, 2))),
        (rank1, 0.3 * rng.normal(size=(2, 2))),
        (rank1, 0.01 * rng.normal(size=(2, 2))),
        (near, 1e-4 * rng.normal(size=(2, 2))),
        (rank1, 0.5 * np.outer(rng.normal(size=2), rng.normal(size=2))),
        (rank1, 0.4 * rank1),  # parallel segments
        (np.diag([1.0, 0.5]), np.diag([0.5, 1.0])),  # worked example (crossing)
        (np.diag([2.0, 1.5]), np.diag([0.5, 0.2])),  # nested
        (np.diag([0.3, 0.2]), np.diag([2.0, 1.5])),  # nested, B outside
        (np.eye(2), 0.7 * np.eye(2)),  # circles
        (_circle(1.0, 0.3), _circle(0.4, 1.1, forward=False)),  # forward + backward circle
        (near, np.zeros((2, 2))),
        (np.zeros((2, 2)), rng.normal(size=(2, 2))),
        (1e-3 * rng.normal(size=(2, 2)), rng.normal(size=(2, 2))),  # A dominated
        (near, 0.5 * near),  # similar, nested ellipses
        (rank1, np.diag([1e-6, 2e-6])),
    ]
    return np.array([c[0] for c in cases]), np.array([c[1] for c in cases])


def _q_and_jac(A, B, th):
    c1, s1, c2, s2 = np.cos(th[0]), np.sin(th[0]), np.cos(th[1]), np.sin(th[1])
    q = A @ [c1, s1] + B @ [c2, s2]
    J = np.stack([A @ [-s1, c1], B @ [-s2, c2]], axis=1)
    return q, J, A @ [c1, s1], B @ [c2, s2]


def _torus_oracle(A, B, n=512, starts=3):
    """Max and min of |A p1 + B p2| by an n x n torus grid, polished by trust-region Newton on
    r^2 from the best grid local extrema (th1 < pi only: r(th1 + pi, th2 + pi) = r)."""
    th = np.arange(n) * 2 * np.pi / n
    P = np.stack([np.cos(th), np.sin(th)])
    a, b = A @ P, B @ P
    r2 = np.sum(a * a, 0)[:, None] + np.sum(b * b, 0)[None, :] + 2 * (a.T @ b)
    is_max = r2 == maximum_filter(r2, size=3, mode="wrap")
    is_min = r2 == minimum_filter(r2, size=3, mode="wrap")

    def best(mask, sign):
        flat = np.flatnonzero(mask[: n // 2])
        order = flat[np.argsort(sign * r2[: n // 2].ravel()[flat])][:starts]
        return [np.array([th[k // n], th[k % n]]) for k in order]

    def f(x, sign):
        qq, J, pa, pb = _q_and_jac(A, B, x)
        H = 2 * (J.T @ J - np.diag([qq @ pa, qq @ pb]))
        return sign * (qq @ qq), sign * 2 * qq @ J, sign * H

    def newton(x0, sign):
        return minimize(
            lambda x: f(x, sign)[0],
            x0,
            jac=lambda x: f(x, sign)[1],
            hess=lambda x: f(x, sign)[2],
            method="trust-exact",
            options={"gtol": 1e-14},
        ).fun

    rmax = max(np.sqrt(-newton(x0, -1.0)) for x0 in best(is_max, -1))
    rmin = min(np.sqrt(max(newton(x0, 1.0), 0.0)) for x0 in best(is_min, 1))
    return max(rmax, np.sqrt(r2.max())), min(rmin, np.sqrt(max(r2.min(), 0.0)))


def _chunked(fn, *args):
    """fn over a batch whose length is a multiple of NB, in NB-sized calls (shared compiles)."""
    outs = [fn(*(a[i : i + NB] for a in args)) for i in range(0, len(args[0]), NB)]
    return jax.tree.map(lambda *x: np.concatenate(x), *outs)


@pytest.fixture(scope="module")
def oracle():
    A, B = _random_sets()
    As, Bs = _special_sets()
    A, B = np.concatenate([A, As]), np.concatenate([B, Bs])
    assert len(A) % NB == 0
    ref = np.array([_torus_oracle(a, b) for a, b in zip(A, B, strict=True)])
    return A, B, ref[:, 0], ref[:, 1]


def _in_batch(fn, *args):
    """fn on one case (2, 2) or a few (n, 2, 2), evaluated inside an NB batch padded with zeros,
    so that the compiled NB-shaped kernels are reused."""
    single = np.ndim(args[0]) == 2
    cases = [np.asarray(a).reshape(-1, 2, 2) for a in args]
    n = len(cases[0])
    padded = [np.concatenate([c, np.zeros((NB - n, 2, 2))]) for c in cases]
    return jax.tree.map(lambda x: x[0] if single else x[:n], fn(*padded))


def _sv(M):
    return np.linalg.svd(M, compute_uv=False)


def _circle(R, phase, forward=True):
    """q = R (cos(th + phase), +-sin(th + phase)) as a coefficient matrix."""
    c, s = np.cos(phase), np.sin(phase)
    A = R * np.array([[c, -s], [s, c]])
    return A if forward else A * np.array([[1.0], [-1.0]])


# ----------------------------------------------------------------------------- exact radii
def test_max_radius_matches_torus_oracle(oracle):
    A, B, rmax, _ = oracle
    r = _chunked(orbits.max_radius, A, B)
    np.testing.assert_allclose(r, rmax, rtol=1e-12, atol=0)


def test_min_radius_matches_torus_oracle(oracle):
    A, B, _, rmin = oracle
    r = _chunked(orbits.min_radius, A, B)
    scale = _sv(A)[:, 0] + _sv(B)[:, 0]
    assert np.all(r >= 0)
    assert np.all(np.abs(r - rmin) <= 1e-12 * scale)
    assert np.all(r <= rmin + 1e-13 * scale)  # a torus point attains r_min, never below it
    nested = rmin > 1e-6 * scale
    assert 20 < nested.sum() < len(r)  # both regimes are exercised
    np.testing.assert_allclose(r[nested], rmin[nested], rtol=1e-10)


def test_single_harmonic_and_kinks():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(18, 2, 2))
    U, s, Vt = np.linalg.svd(A[0])
    s2 = np.array([1e-3, 1e-6, 1e-9, 0.0])
    Ak = np.array([U @ np.diag([1.5, x]) @ Vt for x in s2])
    wn = np.sqrt(1e6 / 10.0)  # anisotropic Jeffcott orbits (notes 5.2: section 3 with B = 0)
    Aj = np.array([_jeffcott_A(0.95 * wn)[0], _jeffcott_A(1.1 * wn)[0]])
    A = np.concatenate([A, Ak, Aj])  # 24 cases: one compiled shape shared with other tests
    Z = np.zeros_like(A)
    sv = _sv(A)
    np.testing.assert_allclose(orbits.max_radius(A, Z), sv[:, 0], rtol=1e-13)
    np.testing.assert_allclose(orbits.max_radius(Z, A), sv[:, 0], rtol=1e-13)
    np.testing.assert_allclose(orbits.min_radius(A, Z), sv[:, 1], rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(orbits.min_radius(Z, A), sv[:, 1], rtol=1e-12, atol=1e-13)


def test_max_radius_phases_attain_the_max():
    A, B = _random_sets(seed=5, n=6)  # 24 cases: the same compiled shape as other tests
    ext = orbits.max_radius_phases(A, B)
    q = np.asarray(orbits.orbit_displacement(A, B, ext.theta1, ext.theta2))
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), ext.radius, rtol=1e-13)
    u = np.stack([np.cos(ext.phi), np.sin(ext.phi)], -1)
    np.testing.assert_allclose(q, ext.radius[:, None] * u, atol=1e-12)
    np.testing.assert_allclose(ext.radius, orbits.max_radius(A, B), rtol=1e-15)


def test_worked_example_and_peak_to_peak():
    A, B = np.diag([1.0, 0.5]), np.diag([0.5, 1.0])
    np.testing.assert_allclose(_in_batch(orbits.max_radius, A, B), 2 * np.sqrt(5 / 8), rtol=1e-14)
    assert float(_in_batch(orbits.min_radius, A, B)) == 0.0
    pp = _in_batch(orbits.peak_to_peak, A, B)
    np.testing.assert_allclose(pp, 4 * np.sqrt(5 / 8), rtol=1e-14)
    # probe p-p = 2 [h_A + h_B]; its max over the probe angle is peak_to_peak
    ang = np.linspace(0, np.pi, 721)
    pp = np.asarray(orbits.probe_peak_to_peak(A, B, ang))
    np.testing.assert_allclose(pp[0], 2 * (1.0 + 0.5), rtol=1e-15)
    assert pp.max() <= 4 * np.sqrt(5 / 8) * (1 + 1e-15)
    np.testing.assert_allclose(pp.max(), 4 * np.sqrt(5 / 8), rtol=1e-12)  # 45 deg is on the grid


def test_max_radius_multi():
    rng = np.random.default_rng(11)
    Ms = rng.normal(size=(4, 3, 2, 2)) * np.array([1.0, 0.5, 0.3])[:, None, None]
    r = np.asarray(orbits.max_radius_multi(Ms))
    n = 96
    th = np.arange(n) * 2 * np.pi / n
    P = np.stack([np.cos(th), np.sin(th)])
    for M, rk in zip(Ms, r, strict=True):
        q = [(Mk @ P) for Mk in M]
        grid = q[0][:, :, None, None] + q[1][:, None, :, None] + q[2][:, None, None, :]
        k = np.unravel_index(np.argmax(np.sum(grid**2, 0)), grid.shape[1:])

        def neg_r2(x, M=M):
            return -np.sum(
                sum(Mk @ [np.cos(t), np.sin(t)] for Mk, t in zip(M, x, strict=True)) ** 2
            )

        res = minimize(neg_r2, th[list(k)], method="BFGS", options={"gtol": 1e-12})
        np.testing.assert_allclose(rk, np.sqrt(-res.fun), rtol=1e-9)
        assert rk >= np.sqrt(-res.fun) * (1 - 1e-14)
    # K = 2 with a zero third harmonic is max_radius (same kernel, K padded with zeros)
    Ms[:, 2] = 0.0
    np.testing.assert_allclose(
        orbits.max_radius_multi(Ms), _in_batch(orbits.max_radius, Ms[:, 0], Ms[:, 1]), rtol=1e-14
    )


# ----------------------------------------------------------------------------- Eq. (26)
def test_eq26_identities_and_upper_bound(oracle):
    A, B, rmax, _ = oracle
    cf = _chunked(orbits.closed_form_radii, A, B)
    sA, sB, sAB = _sv(A), _sv(B), _sv(np.swapaxes(A, -1, -2) @ B)
    np.testing.assert_allclose(
        cf.r_max**2, sA[:, 0] ** 2 + sB[:, 0] ** 2 + 2 * sAB[:, 0], rtol=1e-12
    )
    lower = sA[:, 1] ** 2 + sB[:, 1] ** 2 - 2 * sAB[:, 0]
    real = np.asarray(cf.r_min_real)
    S = np.sum(A**2 + B**2, axis=(-1, -2))
    np.testing.assert_array_equal(real, lower >= -1e-12 * S)
    np.testing.assert_array_equal(np.isnan(cf.r_min), ~real)
    np.testing.assert_allclose(cf.r_min[real] ** 2, np.maximum(lower[real], 0), atol=1e-12)
    assert np.all(cf.r_max >= rmax * (1 - 1e-12))  # rigorous upper bound on the torus max
    rand = slice(0, len(EPS_FAMILIES) * N_PER_FAMILY)
    assert np.median(cf.r_max[rand] / rmax[rand] - 1) > 1e-4  # and usually not exact
    assert (~real[rand]).mean() > 0.5  # the lower sign is usually imaginary


def test_eq26_exact_cases_and_worked_example():
    rng = np.random.default_rng(2)
    R, ph = rng.uniform(0.1, 2, size=(22, 2)), rng.uniform(-np.pi, np.pi, size=(22, 2))
    fwd = [(_circle(R[i, 0], ph[i, 0]), _circle(R[i, 1], ph[i, 1])) for i in range(8)]
    mix = [(_circle(R[i, 0], ph[i, 0]), _circle(R[i, 1], ph[i, 1], False)) for i in range(8, 16)]
    bwd = [
        (_circle(R[i, 0], ph[i, 0], False), _circle(R[i, 1], ph[i, 1], False))
        for i in range(16, 22)
    ]
    exact00 = [(np.eye(2), 2 * np.eye(2)), (np.eye(2), np.diag([2.0, -2.0]))]  # literal 0/0
    A = np.array([c[0] for c in fwd + mix + bwd + exact00])
    B = np.array([c[1] for c in fwd + mix + bwd + exact00])
    # which ratios of Eq. (26) are 0/0: A^T B is a scaled rotation (same sense: al = be = 0)
    # or a scaled reflection (opposite senses: ga = de = 0)
    N = np.swapaxes(A, -1, -2) @ B
    al, be = N[:, 0, 0] - N[:, 1, 1], N[:, 0, 1] + N[:, 1, 0]
    ga, de = N[:, 0, 0] + N[:, 1, 1], N[:, 1, 0] - N[:, 0, 1]
    same = np.r_[0:8, 16:22, 22]
    assert np.all(np.hypot(al[same], be[same]) < 1e-14)
    assert np.all(np.hypot(ga[8:16], de[8:16]) < 1e-14) and ga[23] == de[23] == 0
    assert al[22] == be[22] == 0
    cf = orbits.closed_form_radii(A, B)
    Rs = np.r_[R[:, 0], 1.0, 1.0], np.r_[R[:, 1], 2.0, 2.0]
    np.testing.assert_allclose(cf.r_max, Rs[0] + Rs[1], rtol=1e-13)
    np.testing.assert_allclose(cf.r_max, orbits.max_radius(A, B), rtol=1e-13)
    assert np.all(cf.r_min_real)
    np.testing.assert_allclose(cf.r_min, np.abs(Rs[0] - Rs[1]), atol=1e-7)  # sqrt of rounding
    np.testing.assert_allclose(orbits.min_radius(A, B), np.abs(Rs[0] - Rs[1]), atol=1e-13)
    # single harmonic (al = be = ga = de = 0): s1 and s2 of A
    A1 = rng.normal(size=(NB, 2, 2))
    cf1 = orbits.closed_form_radii(A1, np.zeros_like(A1))
    np.testing.assert_allclose(cf1.r_max, _sv(A1)[:, 0], rtol=1e-13)
    np.testing.assert_allclose(cf1.r_min, _sv(A1)[:, 1], rtol=1e-7)
    cfz = orbits.closed_form_radii(np.zeros((2, 2)), np.zeros((2, 2)))
    assert float(cfz.r_max) == 0.0 and float(cfz.r_min) == 0.0 and bool(cfz.r_min_real)
    # worked example (notes 3): Eq. (26) sqrt(3), true 2 sqrt(5/8), Eq. (26) min imaginary
    cfw = orbits.closed_form_radii(np.diag([1.0, 0.5]), np.diag([0.5, 1.0]))
    np.testing.assert_allclose(cfw.r_max, np.sqrt(3.0), rtol=1e-15)
    assert not bool(cfw.r_min_real) and np.isnan(float(cfw.r_min))


# ----------------------------------------------------------------------------- time sampling
def test_sampled_max_converges_to_torus_max():
    A, B = _random_sets(seed=4, n=24)
    A, B = A[24:48], B[24:48]  # eps = 0.3 family
    rt = np.asarray(orbits.max_radius(A, B))
    deficits = []
    for revs in (1, 41, 684):
        rs = np.asarray(orbits.sampled_max_radius(A, B, 3.46345, 1000, revs))
        assert np.all(rs <= rt * (1 + 1e-13))  # sampled points lie on the torus
        deficits.append(1 - rs / rt)
    mean = [d.mean() for d in deficits]
    assert mean[0] > 1e-3 and mean[1] < 1e-4 and mean[2] < 1e-5
    assert np.all(deficits[2] <= deficits[1] + 1e-15)  # more samples: more of the line
    rmin = np.asarray(orbits.sampled_min_radius(A, B, 3.46345, 1000, 41))
    assert np.all(rmin >= np.asarray(orbits.min_radius(A, B)) - 1e-13)


def test_sampled_integer_ratio_depends_on_phase():
    A, B = np.array([[1.0, 0.2], [-0.1, 0.6]]), np.array([[0.3, -0.25], [0.2, 0.5]])
    phases = np.linspace(0, 2 * np.pi, NB, endpoint=False)
    rs = np.asarray(orbits.sampled_max_radius(A, B, 3.0, 1000, 1, phase=phases))
    rt = float(_in_batch(orbits.max_radius, A, B))
    assert np.all(rs <= rt * (1 + 1e-13))
    assert rs.max() > rt * (1 - 1e-3)  # the worst assembly phase reaches the torus max
    assert rs.min() < rt * 0.95  # a closed Lissajous curve: strongly phase dependent
    rs41 = orbits.sampled_max_radius(A, B, 3.0, 1000, 41, phase=phases)  # period: 1 revolution
    np.testing.assert_allclose(rs41, rs, rtol=1e-13)
    # dense numpy reference of the trajectory max at one phase
    th = np.linspace(0, 2 * np.pi, 200001)
    q = A @ [np.cos(th), np.sin(th)] + B @ [np.cos(3 * th + phases[5]), np.sin(3 * th + phases[5])]
    np.testing.assert_allclose(rs[5], np.linalg.norm(q, axis=0).max(), rtol=1e-5)


# ----------------------------------------------------------------------------- ellipse axes
def test_ellipse_axes_random_and_conventions():
    rng = np.random.default_rng(9)
    A = rng.normal(size=(NB, 2, 2))
    ax = orbits.ellipse_axes(A)
    U, s, _ = np.linalg.svd(A)
    np.testing.assert_allclose(ax.major, s[:, 0], rtol=1e-13)
    np.testing.assert_allclose(ax.minor, s[:, 1], rtol=1e-12)
    ref = np.arctan2(U[:, 1, 0], U[:, 0, 0])
    dang = np.mod(np.asarray(ax.angle) - ref + np.pi / 2, np.pi) - np.pi / 2
    np.testing.assert_allclose(dang, 0, atol=1e-12)
    assert np.all((ax.angle > -np.pi / 2) & (ax.angle <= np.pi / 2))
    # forward = counter-clockwise = q x dq/dth > 0 = det A > 0
    th = np.linspace(0, 2 * np.pi, 7)
    q = A @ np.stack([np.cos(th), np.sin(th)])
    dq = A @ np.stack([-np.sin(th), np.cos(th)])
    cross = q[:, 0] * dq[:, 1] - q[:, 1] * dq[:, 0]
    np.testing.assert_array_equal(np.sign(cross).min(1), np.sign(cross).max(1))
    np.testing.assert_array_equal(ax.whirl, np.sign(cross[:, 0]))
    np.testing.assert_array_equal(ax.whirl, np.sign(np.linalg.det(A)))
    special = np.array(
        [
            [[1.0, 0.0], [0.0, 1.0]],  # (cos, sin): forward circle
            [[1.0, 0.0], [0.0, -1.0]],  # (cos, -sin): backward circle
            [[1.0, 2.0], [0.5, 1.0]],  # straight line
            [[0.0, 0.0], [0.0, 0.0]],
        ]
    )
    sp = orbits.ellipse_axes(special)
    np.testing.assert_array_equal(sp.whirl, [1, -1, 0, 0])
    np.testing.assert_allclose(sp.major, [1, 1, np.sqrt(6.25), 0], rtol=1e-15)
    np.testing.assert_allclose(sp.minor, [1, 1, 0, 0], atol=1e-16)
    np.testing.assert_allclose(sp.angle[2], np.arctan2(0.5, 1.0), rtol=1e-14)


def _jeffcott_A(w):
    """Physics notes 5.2: X = m e w^2/(kx - m w^2 + i c w), Y = -i m e w^2/(ky - m w^2 + i c w)
    in q = Re(z e^{iwt}), so a = Re z, b = -Im z."""
    m, kx, ky, e = 10.0, 1e6, 1.5e6, 100e-6
    c = 2 * 0.02 * np.sqrt(1e6 * m)
    X = m * e * w**2 / (kx - m * w**2 + 1j * c * w)
    Y = -1j * m * e * w**2 / (ky - m * w**2 + 1j * c * w)
    return np.array([[X.real, -X.imag], [Y.real, -Y.imag]]), X, Y


def test_anisotropic_jeffcott_orbit():
    wn = np.sqrt(1e6 / 10.0)
    # the notes' numbers are at 0.95 wn = 300.4164 and 1.1 wn = 347.8505 rad/s (printed rounded)
    A = np.array([_jeffcott_A(0.95 * wn)[0], _jeffcott_A(1.1 * wn)[0]])
    ax = orbits.ellipse_axes(A)
    np.testing.assert_array_equal(np.round(np.asarray(ax.major) * 1e6, 3), [863.698, 594.986])
    np.testing.assert_array_equal(np.round(np.asarray(ax.minor) * 1e6, 3), [143.435, 366.330])
    np.testing.assert_array_equal(ax.whirl, [1, -1])
    for w, axis in ((0.95 * wn, 0), (1.1 * wn, 1)):
        _, X, Y = _jeffcott_A(w)
        r_fwd, r_bwd = abs(X + 1j * Y) / 2, abs(X - 1j * Y) / 2
        np.testing.assert_allclose(
            [r_fwd + r_bwd, abs(r_fwd - r_bwd)], [ax.major[axis], ax.minor[axis]], rtol=1e-13
        )
        assert np.sign(r_fwd - r_bwd) == ax.whirl[axis]
    # at the literally printed speeds the 4th significant digit differs
    lit = orbits.ellipse_axes(np.array([_jeffcott_A(300.42)[0], _jeffcott_A(347.85)[0]]))
    np.testing.assert_allclose(np.asarray(lit.major) * 1e6, [863.885, 594.992], atol=1e-3)


# ----------------------------------------------------------------------------- gradients
def _grad_and_fd(fn, A, B, fd_points=(0, 1, 2, 3, 4, 5)):
    """jax.grad of sum(fn) over a batch of NB points, checked against central differences at
    fd_points (helpers.assert_matches_central_difference; the 8 perturbations of 3 points at a
    time are one batch of 8 x 3 = NB points)."""
    gA, gB = jax.grad(lambda a, b: fn(a, b).sum(), argnums=(0, 1))(A, B)
    g = np.concatenate([gA, gB], axis=-1)
    X = np.concatenate([A, B], axis=-1)  # (NB, 2, 4)
    E = np.broadcast_to(np.eye(8).reshape(8, 1, 2, 4), (8, 3, 2, 4))  # entry j of each point

    def f(stack):  # (8, 3, 2, 4) -> (8, 3)
        x = stack.reshape(NB, 2, 4)
        return np.asarray(fn(x[..., :2], x[..., 2:])).reshape(8, 3)

    for chunk in np.reshape(fd_points, (-1, 3)):
        derivative = g[chunk].reshape(3, 8).T  # (8 entries, 3 points)
        assert_matches_central_difference(
            derivative,
            f,
            X[chunk],
            E,
            scale=0.01,
            noise=100 * EPS,
            label="orbit fd",
            vectorized=True,
        )
    return np.asarray(gA), np.asarray(gB)


def test_gradients_vs_finite_differences():
    A, B = _random_sets(seed=21, n=6)
    perm = np.argsort(np.arange(NB) % 6, kind="stable")  # families interleaved: 1, .3, .1, .01
    A, B = A[perm], B[perm]
    B[-1] = 0.0  # single harmonic: d s1/dA = u1 v1^T
    gA, _ = _grad_and_fd(orbits.max_radius, A, B)
    U, _, Vt = np.linalg.svd(A[-1])
    np.testing.assert_allclose(gA[-1], np.outer(U[:, 0], Vt[0]), atol=1e-12)
    # min radius: nested cases (B well inside A), both orders, and a crossing case (gradient 0)
    rng = np.random.default_rng(22)
    An = np.diag([2.0, 1.5]) + 0.1 * rng.normal(size=(NB, 2, 2))
    Bn = 0.3 * rng.normal(size=(NB, 2, 2))
    An[-1], Bn[-1] = np.diag([1.0, 0.5]), np.diag([0.5, 1.0])
    r = np.asarray(orbits.min_radius(An, Bn))
    assert np.all(r[:6] > 0.1) and r[-1] == 0.0
    gA, gB = _grad_and_fd(orbits.min_radius, An, Bn)
    assert np.all(gA[-1] == 0) and np.all(gB[-1] == 0)
    _grad_and_fd(orbits.min_radius, Bn, An)


def test_gradients_finite_at_degenerate_points():
    rng = np.random.default_rng(5)
    rank1 = np.outer(rng.normal(size=2), rng.normal(size=2))
    Z = np.zeros((2, 2))
    R = rng.normal(size=(2, 2))
    pts = [(Z, Z), (R, Z), (Z, R), (rank1, Z), (rank1, R), (rank1, 0.3 * rank1), (np.eye(2), Z)]
    A, B = rng.normal(size=(NB, 2, 2)), rng.normal(size=(NB, 2, 2))
    A[: len(pts)], B[: len(pts)] = [p[0] for p in pts], [p[1] for p in pts]
    for fn in (orbits.max_radius, orbits.min_radius):
        gA, gB = jax.grad(lambda a, b, fn=fn: fn(a, b).sum(), argnums=(0, 1))(A, B)
        assert np.all(np.isfinite(gA)) and np.all(np.isfinite(gB)), fn
        assert np.all(gA[0] == 0) and np.all(gB[0] == 0)  # A = B = 0
    major = jax.jit(jax.grad(lambda a: orbits.ellipse_axes(a).major.sum()))(A)
    assert np.all(np.isfinite(major))
    cf = jax.jit(jax.grad(lambda a, b: orbits.closed_form_radii(a, b).r_max.sum(), (0, 1)))(A, B)
    assert all(np.all(np.isfinite(x)) for x in cf)


# ----------------------------------------------------------------------------- jit / vmap
def test_broadcasting_vmap_and_no_recompile(caplog):
    rng = np.random.default_rng(8)
    A, B = rng.normal(size=(3, 4, 2, 2)), 0.3 * rng.normal(size=(4, 2, 2))
    Bb = np.broadcast_to(B, A.shape)
    # the phase search compiles once per shape; new values and grad reuse it
    with jax.log_compiles(True), caplog.at_level(logging.WARNING):
        caplog.clear()
        r = orbits.max_radius(A, B)
        orbits.max_radius(A + 1.0, 0.5 * B)
        jax.grad(lambda a: orbits.max_radius(a, B).sum())(A)
    msgs = [r.getMessage() for r in caplog.records]
    assert sum("compilation of jit(_search)" in m for m in msgs) == 1, msgs
    assert r.shape == (3, 4)
    f = jax.jit(jax.vmap(orbits.max_radius))  # the user's jit around vmap over axis 0
    np.testing.assert_allclose(f(A, Bb), r, rtol=1e-15)
    with assert_no_recompile("max_radius"):
        f(A - 1.0, Bb)
    assert orbits.closed_form_radii(A, B).r_max.shape == (3, 4)
    assert orbits.ellipse_axes(A).major.shape == (3, 4)
    ratio = np.array([[3.46345], [2.0], [1.5]])
    assert orbits.sampled_max_radius(A, B, ratio, 16, 2).shape == (3, 4)


def test_validation_errors():
    with pytest.raises(ValueError, match="A: expected shape"):
        orbits.max_radius(np.zeros((3, 2)), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="real"):
        orbits.min_radius(np.zeros((2, 2), complex), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="samples_per_rev"):
        orbits.sampled_max_radius(np.eye(2), np.eye(2), 2.0, 0, 1)
    with pytest.raises(ValueError, match="Ms"):
        orbits.max_radius_multi(np.zeros((2, 2)))
