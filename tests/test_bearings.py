"""Plain journal bearings from geometry (``jaxrotor.bearings``): the Reynolds solver, the
equilibrium and the coefficients, against closed forms, a published table, ROSS and central
differences.

Every reference here is independent of the solver: the short- and long-bearing limits are
evaluated by adaptive quadrature (scipy) of their own equations, the finite-length table is
Raimondi & Boyd's, and ROSS solves its own finite-volume model.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import EPS, assert_matches_central_difference, assert_no_recompile, within
from scipy import integrate, optimize

from jaxrotor import _xla
from jaxrotor.bearings import PlainJournal, _lines, coefficients, film_force, journal, reynolds


def _arc_force(q, kappa, theta_0, extent, n_theta, n_z, cavitation):
    """Dimensionless force Fbar(q) of one arc, q = (X, Y, Xdot, Ydot), and the solve status."""
    s = reynolds.solve_pad(
        jnp.stack([1.0, -q[0], -q[1]]),
        jnp.stack([0.0, -q[2], -q[3]]),
        theta_0,
        extent,
        kappa,
        n_theta=n_theta,
        n_z=n_z,
        cavitation=cavitation,
    )
    return -0.5 * s.loads[1:], s.converged


# Reynolds solves on meshes up to 480 x 48: run-time bound, compiled as hot (jaxrotor._xla)
@_xla.jit_hot(static_argnames=("n_theta", "n_z", "cavitation"))
def _force_jac(q, kappa, theta_0, extent, *, n_theta, n_z, cavitation="reynolds"):
    """Dimensionless force Fbar(q) of one arc and its Jacobian."""

    def force(v):
        return _arc_force(v, kappa, theta_0, extent, n_theta, n_z, cavitation)

    J, (F, ok) = jax.jacfwd(lambda v: (force(v)[0], force(v)), has_aux=True)(q)
    return F, J, ok


@_xla.jit_hot(static_argnames=("n_theta", "n_z", "cavitation"))
def _force(q, kappa, theta_0, extent, *, n_theta, n_z, cavitation="reynolds"):
    """``_force_jac`` without the Jacobian (a smaller program, for the tests that use only F)."""
    return _arc_force(q, kappa, theta_0, extent, n_theta, n_z, cavitation)


def _dense(A: _lines.Lines) -> np.ndarray:
    n, m = A.l.shape
    out = np.zeros((n * m, n * m))
    for k in range(n):
        out[k * m : (k + 1) * m, k * m : (k + 1) * m] = A.D[k]
        if k:
            out[k * m : (k + 1) * m, (k - 1) * m : k * m] = np.diag(A.l[k])
        if k < n - 1:
            out[k * m : (k + 1) * m, (k + 1) * m : (k + 2) * m] = np.diag(A.u[k])
    return out


# ------------------------------------------------------------------------ the solver itself
def test_line_solve_and_complementarity_against_dense():
    a, adot = jnp.array([1.0, -0.55, 0.2]), jnp.array([0.0, 0.05, -0.1])
    # compiled, as the library runs them (called eagerly, every operation would compile alone)
    A, b = jax.jit(reynolds._operator, static_argnums=(5, 6))(a, adot, 0.3, 2 * np.pi, 2.0, 24, 5)
    Ad, bd = _dense(A), np.asarray(b).ravel()
    # the operator is a symmetric M-matrix (finite-volume form)
    assert np.array_equal(Ad, Ad.T)
    assert np.all(Ad - np.diag(np.diag(Ad)) <= 0) and np.all(np.diag(Ad) > 0)
    x = np.asarray(jax.jit(_lines.solve)(A, b)).ravel()
    cond = np.linalg.cond(Ad)
    # backward-stable solve of a diagonally dominant system: forward error <= ~n cond eps
    within(np.abs(x - np.linalg.solve(Ad, bd)).max(), 10 * cond * EPS * np.abs(x).max(), "solve")
    # the complementarity solution: P >= 0, w = A P - b >= 0, P w = 0 to the solve's rounding
    pad = jax.jit(reynolds.solve_pad, static_argnames=("n_theta", "n_z", "cavitation"))
    s = pad(a, adot, 0.3, 2 * np.pi, 2.0, n_theta=24, n_z=5)
    assert bool(s.converged)
    P = np.asarray(s.pressure)[1:-1, :-1].ravel()
    w = Ad @ P - bd
    tol = 10 * cond * EPS * np.abs(bd).max()
    assert P.min() >= 0.0
    within(np.maximum(-w, 0.0).max(), tol, "w >= 0")
    within(np.abs(P * w).max(), tol * P.max(), "P w = 0")
    assert (P == 0).sum() > 0 and (P > 0).sum() > 0  # a cavitated and a film region


# ------------------------------------------------------------------------ mesh convergence
def test_mesh_convergence_order_and_richardson():
    """Observed order of the load (L/D = 1, eccentricity 0.6, groove at the widest gap) on
    meshes refined by 2: the scheme is second order (module docstring); the free boundary adds
    a small oscillating part, so the order is checked to 2 +- 0.3. The Richardson estimate
    ``|F_h - F_2h| / (2^p - 1)`` of the error of F_h is then checked against the finest mesh."""
    meshes = [(60, 6), (120, 12), (240, 24), (480, 48)]
    q = jnp.array([0.6, 0.0, 0.0, 0.0])
    F = [np.asarray(_force(q, 1.0, np.pi, 2 * np.pi, n_theta=n, n_z=m)[0]) for n, m in meshes]
    mag = [np.hypot(*f) for f in F]
    d = np.abs(np.diff(mag))
    orders = np.log2(d[:-1] / d[1:])
    assert np.all(np.abs(orders - 2.0) < 0.3), orders
    # error of the (240, 24) mesh against the (480, 48) one: the estimate d/3 of the error of
    # mesh k+1 is accurate to the next order, so |mag_3 - mag_2| <= estimate of mesh 2 (d[1]/3)
    # plus that of mesh 3 (d[2] / 3)
    within(abs(mag[3] - mag[2]), (d[1] + d[2]) / 3.0, "Richardson estimate of the error")
    # the default mesh (120 x 10 per 360 degrees) is accurate to ~0.2 %: its Richardson estimate
    rel_default = d[0] / 3.0 / mag[1]
    assert rel_default < 3e-3, rel_default


# ------------------------------------------------------------------------ Raimondi & Boyd
# Raimondi, A. A. & Boyd, J. (1958) "A solution for the finite journal bearing and its
# application to analysis and design", ASLE Trans. 1, 159-209 (Parts I-III): full 360-degree
# bearing, film starting at the widest gap (P = 0 there), Swift-Stieber (Reynolds) condition
# at rupture. Values of the Sommerfeld number S = (R/c)^2 mu N / P and attitude angle phi
# (deg) as tabulated from that paper in Shigley's Mechanical Engineering Design (Table 12-4 in
# the 8th-10th editions). Checked against the sources that could be retrieved here (secondary
# transcriptions; the 1958 paper itself and Shigley's table could not be):
# * L/D = 1, S: all five values as listed for Raimondi & Boyd's L/D = 1 bearing, S = [0.0188,
#   0.0446, 0.121, 0.264, 0.631, 1.33] at h0/c = 1 - e = [0.1, 0.2, 0.4, 0.6, 0.8, 0.9], in
#   "design of journal bearing", MATLAB Answers 707318 (ww2.mathworks.cn/matlabcentral/answers/
#   707318-design-of-journal-bearing); S = 0.0446 at h0/c = 0.2, l = d also in the worked
#   example 17-2 of U. C. Jindal, Machine Design (Python Textbook Companion, Ch17_2.ipynb).
# * L/D = 1, attitude angles, and every L/D = 0.5 entry: NOT verified (no source found); they
#   are kept as written from memory, and every entry agrees with the solver to within 1.4 %.
RAIMONDI_BOYD = {
    1.0: [(0.2, 0.631, 74.02), (0.4, 0.264, 63.10), (0.6, 0.121, 50.58), (0.8, 0.0446, 36.24),
          (0.9, 0.0188, 26.45)],
    0.5: [(0.2, 2.03, 74.94), (0.4, 0.779, 61.45), (0.6, 0.319, 48.14), (0.8, 0.0923, 33.31),
          (0.9, 0.0313, 23.66)],
}  # fmt: skip


@pytest.mark.parametrize("l_over_d", [1.0, 0.5])
def test_raimondi_boyd_table(l_over_d):
    """Within 2 % (the brief's bound: the table's 3-4 digits and the 1950s solution's own
    discretisation) at the (240, 24) mesh, whose own error is below 0.1 % (Richardson, see
    test_mesh_convergence_order_and_richardson)."""
    for e, S, phi in RAIMONDI_BOYD[l_over_d]:
        q = jnp.array([e, 0.0, 0.0, 0.0])  # journal along +x: widest gap at theta = pi
        F, ok = _force(q, 1 / l_over_d**2, np.pi, 2 * np.pi, n_theta=240, n_z=24)
        assert bool(ok)
        F = np.asarray(F)
        S_ours = 1.0 / (math.pi * np.hypot(*F))
        phi_ours = math.degrees(math.atan2(F[1], -F[0]))
        assert abs(S_ours / S - 1) < 0.02, (l_over_d, e, S_ours, S)
        assert abs(phi_ours / phi - 1) < 0.02, (l_over_d, e, phi_ours, phi)


# ------------------------------------------------------------------------ short bearing
def _short_bearing(q):
    """Short-bearing (Ocvirk) force and Jacobian, both divided by (L/D)^2: the pi-film
    ``P = (L/D)^2 (1 - Z^2) max(g, 0) / H^3`` with ``g = -3 dH/dtheta - 6 dH/dtau`` (DuBois &
    Ocvirk 1953; Childs 1993, Turbomachinery Rotordynamics, sec. 3.4), integrated over Z
    (4/3) and over theta by adaptive quadrature; the Jacobian by differentiating under the
    integral (the film's ends, where g = 0, contribute nothing). At the static equilibrium this
    gives the classical closed forms |Fbar| = (L/D)^2 e (16 e^2 + pi^2 (1 - e^2))^(1/2) /
    (1 - e^2)^2, tan(phi) = pi (1 - e^2)^(1/2) / (4 e) (checked below)."""
    X, Y, Xd, Yd = q
    gc, gs = 3 * Y + 6 * Xd, 6 * Yd - 3 * X
    alpha = math.atan2(gs, gc)

    def H(t):
        return 1 - X * math.cos(t) - Y * math.sin(t)

    def g(t):
        return gc * math.cos(t) + gs * math.sin(t)

    dg = [lambda t: -3 * math.sin(t), lambda t: 3 * math.cos(t),
          lambda t: 6 * math.cos(t), lambda t: 6 * math.sin(t)]  # fmt: skip
    dH = [lambda t: -math.cos(t), lambda t: -math.sin(t), lambda t: 0.0, lambda t: 0.0]
    trig = [math.cos, math.sin]
    kw = dict(a=alpha - math.pi / 2, b=alpha + math.pi / 2, epsabs=0, epsrel=1e-13, limit=200)

    def force(f):
        return -2 / 3 * integrate.quad(lambda t: g(t) / H(t) ** 3 * f(t), **kw)[0]

    def jac(f, j):
        def integrand(t):
            return (dg[j](t) / H(t) ** 3 - 3 * g(t) * dH[j](t) / H(t) ** 4) * f(t)

        return -2 / 3 * integrate.quad(integrand, **kw)[0]

    F = np.array([force(f) for f in trig])
    J = np.array([[jac(f, j) for j in range(4)] for f in trig])
    return F, J


def test_short_bearing_reference_matches_closed_form():
    for e in (0.3, 0.7):
        F, _ = _short_bearing((e, 0.0, 0.0, 0.0))
        mag = e * math.sqrt(16 * e * e + math.pi**2 * (1 - e * e)) / (1 - e * e) ** 2
        phi = math.atan2(math.pi * math.sqrt(1 - e * e), 4 * e)
        # quadrature to 1e-13 relative
        assert abs(np.hypot(*F) / mag - 1) < 1e-11
        assert abs(math.atan2(F[1], -F[0]) - phi) < 1e-11


def test_converges_to_short_bearing_as_l_over_d_to_zero():
    """Force and all 8 coefficients (dimensionless) tend to Ocvirk's as L/D -> 0. Error model:
    f(L/D) = f0 + a (L/D)^2 + O((L/D)^4) (the circumferential flow is (L/D)^2 weaker than the
    axial), so the Richardson value R = (4 f(1/16) - f(1/8)) / 3 differs from f0 by O((L/D)^4):
    checked to be below the (L/D)^2 term it removed, |f(1/16) - f(1/8)| / 3, plus the mesh
    error of R: (4 + 1) / 3 times the Richardson estimate |f_h - f_2h| / 3 of the fine mesh's
    error (second order in both directions; the axial trapezoid alone is ~0.2 % at n_z = 16)."""
    q = jnp.array([0.5, 0.2, 0.0, 0.0])  # e = 0.54 at psi = 21.8 deg
    psi = math.atan2(0.2, 0.5)
    F0, J0 = _short_bearing(np.asarray(q))
    ref = np.concatenate([F0, J0.ravel()])
    kw = dict(theta_0=psi + math.pi / 2, extent=2 * math.pi)  # groove mid-cavitation

    def f(ld, n, m):
        F, J, ok = _force_jac(q, 1 / ld**2, n_theta=n, n_z=m, **kw)
        assert bool(ok)
        return np.concatenate([np.asarray(F), np.asarray(J).ravel()]) / ld**2

    f8, f16, f16c = f(1 / 8, 480, 16), f(1 / 16, 480, 16), f(1 / 16, 240, 8)
    R = (4 * f16 - f8) / 3
    scale = np.abs(ref).max()
    mesh = np.abs(f16 - f16c) / 3
    bound = np.abs(f16 - f8) / 3 + 5 / 3 * mesh + 1e-9 * scale
    within(np.abs(R - ref), bound, "short-bearing limit")
    # and the approach itself: at L/D = 1/16 everything is within 1.5 % of Ocvirk
    within(np.abs(f16 - ref), 0.015 * scale, "L/D = 1/16 near Ocvirk")


# ------------------------------------------------------------------------ long bearing
def _long_bearing(q, theta_0):
    """Long bearing (L/D -> infinity) with the Swift-Stieber condition: ``H^3 P' = 6 H + 12 G
    + C`` from P(theta_0) = 0 at the groove to the rupture theta_2 where P = P' = 0 (a scalar
    root), G the integral of dH/dtau; the force by integrating P (scipy ODE, rtol 1e-12)."""
    X, Y, Xd, Yd = q

    def H(t):
        return 1 - X * np.cos(t) - Y * np.sin(t)

    def G(t):
        return -(Xd * (np.sin(t) - np.sin(theta_0)) - Yd * (np.cos(t) - np.cos(theta_0)))

    def run(t2):
        C = -(6 * H(t2) + 12 * G(t2))

        def rhs(t, s):
            dP = (6 * H(t) + 12 * G(t) + C) / H(t) ** 3
            return [dP, s[0] * np.cos(t), s[0] * np.sin(t)]

        sol = integrate.solve_ivp(rhs, (theta_0, t2), [0, 0, 0], rtol=1e-12, atol=1e-14,
                                  method="DOP853")  # fmt: skip
        return sol.y[:, -1]

    t2 = optimize.brentq(lambda t: run(t)[0], theta_0 + math.pi, theta_0 + 1.99 * math.pi,
                         xtol=1e-14)  # fmt: skip
    return -run(t2)[1:]


def test_converges_to_long_bearing_as_l_over_d_to_infinity():
    """The force (dimensionless) and the stiffness tend to the long bearing's as L/D grows.
    Error model: end leakage changes the load by O(D/L) (the axial boundary layers are O(D) wide),
    so R = 2 f(8) - f(4) is O((D/L)^2) from the limit: checked to be below the removed first-order
    term |f(8) - f(4)| plus the mesh error (Richardson estimate from a mesh half as fine).
    The stiffness reference is a central difference of the ODE reference (step 1e-4, error
    ~1e-8 relative)."""
    e, theta_0 = 0.5, math.pi  # journal along +x, groove at the widest gap
    q = np.array([e, 0.0, 0.0, 0.0])
    F0 = _long_bearing(q, theta_0)
    h = 1e-4
    K0 = np.stack([(_long_bearing(q + h * d, theta_0) - _long_bearing(q - h * d, theta_0))
                   / (2 * h) for d in np.eye(4)[:2]], axis=1)  # fmt: skip
    ref = np.concatenate([F0, K0.ravel()])

    def f(ld, n_z, n_theta=240):
        F, J, ok = _force_jac(jnp.asarray(q), 1 / ld**2, theta_0, 2 * np.pi,
                              n_theta=n_theta, n_z=n_z)  # fmt: skip
        assert bool(ok)
        return np.concatenate([np.asarray(F), np.asarray(J)[:, :2].ravel()])

    f4, f8, f8c = f(4.0, 32), f(8.0, 64), f(8.0, 32, 120)
    R = 2 * f8 - f4
    scale = np.abs(ref).max()
    bound = np.abs(f8 - f4) + 2 * np.abs(f8 - f8c) / 3 + 1e-7 * scale
    within(np.abs(R - ref), bound, "long-bearing limit")
    within(np.abs(f8 - ref), 0.15 * scale, "L/D = 8 near the long bearing")


# ------------------------------------------------------------------------ equilibrium, API
BEARING = dict(diameter=0.1, length=0.05, clearance=75e-6, viscosity=0.02)


def test_equilibrium_balances_the_load_and_coefficients_are_jacobians():
    b = PlainJournal(**BEARING)
    load = np.array([300.0, -5000.0])
    r = coefficients(b, [300.0, 900.0], load)
    for k, speed in enumerate((300.0, 900.0)):
        F = np.asarray(film_force(b, speed, r.x[k], r.y[k]))
        # Newton's stopping rule: last step <= 1e-9 c, quadratic convergence -> residual at the
        # rounding of the force (cond(K) eps relative, cond ~ 1e2 here)
        within(np.abs(F + load).max(), 1e-10 * np.abs(load).max(), "equilibrium residual")
    # attitude and Sommerfeld number from their definitions
    wdir = math.atan2(load[1], load[0])
    att = np.mod(np.arctan2(r.y, r.x) - wdir + np.pi, 2 * np.pi) - np.pi
    np.testing.assert_allclose(r.attitude, att, rtol=0, atol=1e-14)
    assert np.all(r.attitude > 0)  # the journal moves ahead of the load, in the rotation
    S = 0.02 * np.array([300.0, 900.0]) / (2 * np.pi) * 0.05 * 0.1 * (0.05 / 75e-6) ** 2
    np.testing.assert_allclose(r.sommerfeld, S / np.hypot(*load), rtol=1e-14)
    # eccentricity falls with speed
    assert r.eccentricity[1] < r.eccentricity[0]


def test_coefficients_match_central_differences_of_the_force():
    """K, C from jax.jacfwd against central differences of film_force at the equilibrium. The
    force changes on the scale of the clearance (position) and of c speed (velocity) and is
    evaluated with relative noise ~1e-13 (solves of cond ~1e3); a step that moves a node
    across the free boundary would add a kink, which is why the step is the small optimal one
    and the check is on all 8 entries."""
    b = PlainJournal(**BEARING)
    speed, load = 500.0, np.array([0.0, -5000.0])
    r = coefficients(b, speed, load)
    s0 = np.array([float(r.x[0]), float(r.y[0]), 0.0, 0.0])
    f = jax.jit(lambda s: film_force(b, speed, s[0], s[1], s[2], s[3]))
    for j, scale in enumerate([75e-6, 75e-6, 75e-6 * speed, 75e-6 * speed]):
        d = np.zeros((1, 4))
        d[0, j] = 1.0
        jac = np.concatenate([-r.K[0], -r.C[0]], axis=1)[:, j]
        assert_matches_central_difference(
            jac, f, s0, d, scale=scale, noise=1e-12, label=f"dF/ds[{j}]",
            derivative_rtol=1e-6,  # the kink of a node switching inside +-h, see docstring
        )  # fmt: skip


def _coefficient_vector(params, speed=500.0, load=(0.0, -5000.0)):
    c, L, D, mu = params[0], params[1], params[2], params[3]
    b = PlainJournal(diameter=D, length=L, clearance=c, viscosity=mu)
    r = journal.operating_point(b, speed, jnp.asarray(load))
    return jnp.concatenate([r.K.ravel() / 1e8, r.C.ravel() / 1e6, jnp.stack([r.eccentricity])])


def test_gradients_wrt_clearance_length_diameter_viscosity():
    """d(K, C, eccentricity)/d(c, L, D, mu) through the implicit equilibrium against central
    differences with relative steps (each output changes on the scale of each parameter
    itself: power laws in c, L, D, mu). Noise of one evaluation ~1e-11 relative (Newton's
    stopping rule at 1e-9 c gives ~1e-18; the solves ~cond eps ~1e-13; the equilibrium
    amplifies by cond(K) ~1e2)."""
    p0 = np.array([75e-6, 0.05, 0.1, 0.02])

    def f(p):  # through ``coefficients``: the compiled program of the other tests
        b = PlainJournal(diameter=p[2], length=p[1], clearance=p[0], viscosity=p[3])
        r = coefficients(b, 500.0, [0.0, -5000.0])
        return np.concatenate([r.K[0].ravel() / 1e8, r.C[0].ravel() / 1e6, r.eccentricity])

    jac = np.asarray(jax.jit(jax.jacfwd(_coefficient_vector))(jnp.asarray(p0)))  # (17, 4)
    assert np.all(np.isfinite(jac))
    for j, name in enumerate(["clearance", "length", "diameter", "viscosity"]):
        d = np.zeros((1, 4))
        d[0, j] = p0[j]  # relative step
        assert_matches_central_difference(
            jac[:, j] * p0[j], f, p0, d, scale=1.0, noise=1e-11, label=name,
            derivative_rtol=1e-6,  # a node of the free boundary switching inside +-h
        )  # fmt: skip


def test_viscosity_scaling_is_exact():
    """mu enters the isoviscous film only through the force scale: at fixed Sommerfeld
    number (load scaled with mu) K scales with mu and the eccentricity is unchanged."""
    b1 = PlainJournal(**BEARING)
    b2 = PlainJournal(**{**BEARING, "viscosity": 0.04})
    r1 = coefficients(b1, 400.0, [0.0, -4000.0])
    r2 = coefficients(b2, 400.0, [0.0, -8000.0])
    np.testing.assert_allclose(r2.eccentricity, r1.eccentricity, rtol=1e-9)
    np.testing.assert_allclose(r2.K, 2 * r1.K, rtol=1e-8, atol=1e-8 * np.abs(r1.K).max())


def test_partial_arc_carries_load_on_the_arc_only():
    # a 150-degree arc under the load (centred on -y): carries it, with a stiffer film than
    # the 360-degree bearing at the same load (less film -> higher eccentricity)
    arc = PlainJournal(**BEARING, arcs=[(math.radians(-90 - 75), math.radians(150))])
    full = PlainJournal(**BEARING)
    ra = coefficients(arc, 500.0, [0.0, -3000.0])
    rf = coefficients(full, 500.0, [0.0, -3000.0])
    assert bool(ra.converged[0]) and ra.eccentricity[0] > rf.eccentricity[0]
    # a load pointing away from the arc cannot be carried
    with pytest.raises(ValueError, match="load"):
        coefficients(arc, 500.0, [0.0, 3000.0])


def test_two_arc_bearing_is_the_sum_of_its_arcs():
    two = PlainJournal(**BEARING, arcs=[(0.2, 2.6), (0.2 + math.pi, 2.6)])
    one_a = PlainJournal(**BEARING, arcs=[(0.2, 2.6)])
    one_b = PlainJournal(**BEARING, arcs=[(0.2 + math.pi, 2.6)])
    F = [np.asarray(film_force(b, 400.0, 20e-6, -30e-6, 0.01, 0.0)) for b in (two, one_a, one_b)]
    np.testing.assert_allclose(F[0], F[1] + F[2], rtol=1e-12, atol=1e-12 * np.abs(F[0]).max())


def test_gumbel_reference_differs_and_both_tend_to_ocvirk():
    q = jnp.array([0.5, 0.0, 0.0, 0.0])
    kw = dict(theta_0=math.pi / 2, extent=2 * math.pi, n_theta=240, n_z=6)
    Fr = np.asarray(_force(q, 64.0**2, cavitation="reynolds", **kw)[0])
    Fg = np.asarray(_force(q, 64.0**2, cavitation="gumbel", **kw)[0])
    ref = _short_bearing(np.asarray(q))[0] / 64.0**2
    # at L/D = 1/64 both are within (L/D)^2-order of the pi film (< 1 %)
    assert np.abs(Fr - ref).max() < 0.01 * np.abs(ref).max()
    assert np.abs(Fg - ref).max() < 0.01 * np.abs(ref).max()
    # at L/D = 1 the two cavitation models give different loads (Guembel's is not a solution)
    Fr1 = np.asarray(_force(q, 1.0, cavitation="reynolds", **kw)[0])
    Fg1 = np.asarray(_force(q, 1.0, cavitation="gumbel", **kw)[0])
    assert np.abs(Fr1 - Fg1).max() > 0.05 * np.abs(Fr1).max()


def test_second_call_does_not_recompile():
    b = PlainJournal(**BEARING)
    coefficients(b, [300.0, 600.0], [0.0, -5000.0])
    b2 = PlainJournal(**{**BEARING, "clearance": 80e-6})
    with assert_no_recompile("_batch"):
        coefficients(b2, [350.0, 650.0], [100.0, -6000.0])


# ------------------------------------------------------------------------ bad input
@pytest.mark.parametrize(
    ("kw", "field"),
    [
        ({"clearance": 0.0}, "clearance"),
        ({"clearance": -1e-6}, "clearance"),
        ({"clearance": 0.01}, "clearance"),  # c/R = 0.2: not a thin film
        ({"viscosity": float("nan")}, "viscosity"),
        ({"viscosity": float("inf")}, "viscosity"),
        ({"length": 0.0}, "length"),
        ({"diameter": -0.1}, "diameter"),
        ({"arcs": [(0.0, 4.0), (3.0, 2.0)]}, "arcs"),
        ({"arcs": [(0.0, 7.0)]}, "arcs"),
        ({"n_theta": 4}, "n_theta"),
        ({"cavitation": "jfo"}, "cavitation"),
    ],
)
def test_bad_geometry_names_the_field(kw, field):
    with pytest.raises(ValueError, match=field) as info:
        PlainJournal(**{**BEARING, **kw})
    assert info.value.field == field


def test_impossible_operating_points_name_the_field():
    b = PlainJournal(**BEARING)
    with pytest.raises(ValueError, match="cannot carry") as info:
        coefficients(b, 30.0, [0.0, -2e5])  # Sommerfeld number ~1e-4
    assert info.value.field == "load"
    with pytest.raises(ValueError, match="speeds"):
        coefficients(b, 0.0, [0.0, -5000.0])
    with pytest.raises(ValueError, match="speeds"):
        coefficients(b, -100.0, [0.0, -5000.0])
    with pytest.raises(ValueError, match="load"):
        coefficients(b, 100.0, [0.0, 0.0])
    with pytest.raises(ValueError, match="eccentricity"):
        film_force(b, 100.0, 80e-6, 0.0)


def test_walther_viscosity_passes_through_its_points_and_is_monotone():
    from jaxrotor.bearings import walther_viscosity

    args = (32e-6, 313.15, 5.4e-6, 373.15, 870.0)
    # the two data points are reproduced to the rounding of log10 / 10** (a few eps, x ~10
    # through the double exponential)
    np.testing.assert_allclose(float(walther_viscosity(313.15, *args)), 870 * 32e-6, rtol=1e-13)
    np.testing.assert_allclose(float(walther_viscosity(373.15, *args)), 870 * 5.4e-6, rtol=1e-13)
    T = np.linspace(300.0, 380.0, 9)
    mu = np.asarray(walther_viscosity(T, *args))
    assert np.all(np.diff(mu) < 0)
    # differentiable in temperature (an effective temperature can be fitted)
    g = float(jax.grad(lambda t: walther_viscosity(t, *args))(330.0))
    assert g < 0
