"""Tilting-pad journal bearings (``jaxrotor.bearings.TiltingPad``): symmetry, the pinned pad
against the fixed-arc plain journal, mesh convergence, the full matrices against central
differences of the film forces, gradients, and bad input. ROSS's ``TiltingPad`` is compared in
``test_bearings_ross.py`` (the test extra).

One bearing geometry (4 pads, 16 x 4 intervals per pad) is shared by most tests, so its
compiled equilibrium and force (``jaxrotor.bearings.tilting._coefficients``: ``_batch``,
``_film_force_jit``) are reused.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import EPS, assert_matches_central_difference, assert_no_recompile, within

from jaxrotor.bearings import (
    PlainJournal,
    TiltingPad,
    coefficients,
    frequency_coefficients,
    tilting,
)
from jaxrotor.bearings import journal as journal_mod

#: 4 centrally pivoted 80-degree pads, pivots at 45 + 90 k degrees: load between pads for a
#: load along -y, on pad for a load along -x rotated by 45 degrees.
GEOMETRY = dict(
    diameter=0.1, length=0.05, clearance=75e-6, viscosity=0.02, n_pads=4,
    pad_arc=math.radians(80), pivot_angle=math.radians(45), preload=0.3, n_theta=16, n_z=4,
)  # fmt: skip
#: Speed (rad/s) and load (N) where every pad is loaded (eccentricity ~0.2), and an oblique
#: load of the same size order.
SPEED, LOAD = 600.0, 2000.0
OBLIQUE = [800.0, -LOAD]


def _bearing(**kw) -> TiltingPad:
    return TiltingPad(**{**GEOMETRY, **kw})


@pytest.fixture(scope="module")
def lbp():
    """Load between pads, two speeds: all pads loaded at 600 rad/s, the top two unloaded at
    300 rad/s and 5000 N (``loaded`` False: they swing open)."""
    b = _bearing()
    loads = np.array([[0.0, -LOAD], [0.0, -5000.0]])
    return b, coefficients(b, [SPEED, 300.0], loads)


@pytest.fixture(scope="module")
def oblique(lbp):
    """An oblique load (every pad loaded): no coefficient vanishes by symmetry."""
    b, _ = lbp
    r = coefficients(b, [SPEED, 300.0], np.array([OBLIQUE, [0.0, -5000.0]]))
    assert r.loaded[0].all()
    return b, r


def _rounding_bound(K, C, w):
    """Bound on the rounding of a condensed 2 x 2 entry: the condensation subtracts terms of
    size |Z_jk Z_kj / Z_kk| from Z_jj (4 pads, each term a few products), so its rounding is
    16 EPS times their sum, plus the rounding of forming K_full and C_full from the pads' 2 x 2
    Jacobians (sums of 2 x 2 x 2 products: 16 EPS |K|)."""
    Z = K + 1j * w * C
    Zkk = np.diagonal(Z)[2:]
    safe = np.where(Zkk == 0, 1.0, Zkk)
    terms = np.abs(Z[:2, 2:])[:, None, :] * np.abs(Z[2:, :2]).T[None, :, :] / np.abs(safe)
    return 16 * EPS * (np.abs(Z[:2, :2]).max() + terms.sum(-1).max())


# ------------------------------------------------------------------------ symmetry
def test_load_between_pads_is_symmetric(lbp):
    """4 identical pads at 45 + 90 k degrees, load along -y (between pads): the journal sits on
    the load line and K = sum_k k_k e_phi e_phi^T (each pad's force passes through its pivot)
    with k equal for the mirror pads, so kxx = kyy, cxx = cyy and kxy = kyx = cxy = cyx = 0:
    e_45 e_45^T + e_135 e_135^T = I, and so for the lower pair.

    Error model: the Newton iterate is within the stopping rule dx = NEWTON_STEP_TOL c of the
    symmetric equilibrium (x = 0) and the coefficients change on the scale of the thinnest film
    h_min c (K ~ 1/h^3), so the symmetry holds to |K| dx / (h_min c), plus the pad solves'
    rounding (cond ~1e3, 1e3 EPS |K|)."""
    b, r = lbp
    assert b.load_arrangement([0.0, -1.0]) == "load between pads"
    assert r.loaded[0].all() and r.loaded[1].tolist() == [False, False, True, True]
    for i in range(2):
        K, C = r.K[i], r.C[i]
        h = float(np.min(r.min_film[i]))
        rel = tilting.NEWTON_STEP_TOL / h + 1e3 * EPS
        within(abs(r.x[i]), tilting.NEWTON_STEP_TOL * b.clearance, "journal on the load line")
        within(np.abs([K[0, 1], K[1, 0], K[0, 0] - K[1, 1]]), rel * abs(K[0, 0]), "K symmetry")
        within(np.abs([C[0, 1], C[1, 0], C[0, 0] - C[1, 1]]), rel * abs(C[0, 0]), "C symmetry")
        within(abs(r.attitude[i]), rel, "attitude angle zero")
    # the unloaded pads carry nothing: their rows and columns of the full matrices are zero
    assert np.all(r.K_full[1, 2:4, :] == 0) and np.all(r.C_full[1, :, 2:4] == 0)


def test_no_skew_symmetric_cross_coupling(oblique):
    """Without pad inertia each pad's force passes through its pivot at every instant, so its
    condensed dynamic stiffness is z_k(w) e_phi e_phi^T (module docstring): K(w) and C(w) are
    symmetric for ANY load direction and frequency. Checked on an oblique load (kxy itself is
    not zero there) at the synchronous and two other frequencies; the skew part
    (kxy - kyx) / 2, which drives forward whirl, is zero to the condensation's rounding
    (``_rounding_bound``). With pad inertia the pads lag and a skew part appears."""
    b, r = oblique
    assert b.load_arrangement(OBLIQUE) == "oblique load"
    ws = np.array([0.5, 1.0, 2.0]) * SPEED
    Kw, Cw = frequency_coefficients(b, r, ws)
    assert abs(r.K[0, 0, 1]) > 1e-3 * abs(r.K[0, 0, 0])  # cross-coupled, but symmetric
    for j, w in enumerate(ws):
        bound = _rounding_bound(r.K_full[0], r.C_full[0], w)
        within(abs(Kw[0, j, 0, 1] - Kw[0, j, 1, 0]), bound, "K(w) symmetric")
        within(abs(Cw[0, j, 0, 1] - Cw[0, j, 1, 0]) * w, bound, "C(w) symmetric")
    # w = speed: the synchronous ones, to the condensation's rounding (two compiled programs
    # round it differently: bit equality failed by 1 ulp at LLVM level 0)
    bound = _rounding_bound(r.K_full[0], r.C_full[0], SPEED)
    within(np.abs(Kw[0, 1] - r.K[0]), bound, "K(speed) = synchronous K")
    # pad inertia: Z_kk - w^2 I_p; a massive pad (its inertia moment 100x the film's tilt
    # stiffness at w) cannot follow and K(w) tends to the pinned-pad Z_jj with its skew part
    heavy = _bearing(pad_inertia=100 * float(r.K_full[0, 2, 2]) / SPEED**2)
    Kh, _ = frequency_coefficients(heavy, r, [SPEED])
    skew = abs(Kh[0, 0, 0, 1] - Kh[0, 0, 1, 0])
    assert skew > 1e3 * _rounding_bound(r.K_full[0], r.C_full[0], SPEED)


def test_pad_thickness_only_scales_the_tilt(lbp):
    """Without pad inertia the pivot's radius r_p enters only as the tilt coordinate's scale
    (the film depends on r_p alpha): the same equilibrium and K, C for any pad thickness, tilts
    scaled by 1/r_p. Equal to the inner tilt solves' tolerance (1e-13 c) and rounding."""
    b, r = lbp
    thick = _bearing(pad_thickness=0.02)
    r2 = coefficients(thick, [SPEED, 300.0], np.array([[0.0, -LOAD], [0.0, -5000.0]]))
    rel = 1e3 * EPS + 1e-11
    np.testing.assert_allclose(r2.K, r.K, rtol=0, atol=rel * np.abs(r.K).max())
    np.testing.assert_allclose(r2.C, r.C, rtol=0, atol=rel * np.abs(r.C).max())
    scaled = r.tilt * float(b.lever())
    np.testing.assert_allclose(
        r2.tilt * float(thick.lever()), scaled, rtol=0, atol=rel * np.abs(scaled).max()
    )


# ------------------------------------------------------------------------ pinned = fixed arc
def test_pinned_pad_equals_the_fixed_arc_of_the_plain_journal():
    """A single pad that cannot tilt, with zero preload, is a partial arc of a plain journal:
    the same film H = 1 - X cos - Y sin on the same arc and grid, so the same discrete
    equations. Both equilibria satisfy Newton's stopping rule (last step <= 1e-9 c, quadratic
    convergence: within ~1e-9 c of the discrete root, from different starts), and the
    coefficients change on the film scale h_min c, so they agree to 1e-9 / h_min relative plus
    the solves' rounding (1e3 EPS)."""
    arc, lead = math.radians(150), math.radians(-90 - 75)
    pad = TiltingPad(**{**GEOMETRY, "n_pads": 1, "pad_arc": arc, "preload": 0.0,
                        "pivot_angle": math.radians(-90), "pinned": True})  # fmt: skip
    plain = PlainJournal(diameter=0.1, length=0.05, clearance=75e-6, viscosity=0.02,
                         arcs=[(lead, arc)], n_theta=16, n_z=4)  # fmt: skip
    load = [300.0, -3000.0]
    a, p = coefficients(pad, [400.0], load), coefficients(plain, [400.0], load)
    assert isinstance(p, journal_mod.Equilibrium)
    h = 1.0 - float(p.eccentricity[0])
    rel = 2 * journal_mod.NEWTON_STEP_TOL / h + 1e3 * EPS
    within(abs(a.x - p.x), rel * 75e-6, "x")
    within(abs(a.y - p.y), rel * 75e-6, "y")
    within(np.abs(a.K - p.K), rel * np.abs(p.K).max(), "K")
    within(np.abs(a.C - p.C), rel * np.abs(p.C).max(), "C")
    np.testing.assert_array_equal(a.tilt, 0.0)


# ------------------------------------------------------------------------ mesh convergence
def test_mesh_convergence_order_and_richardson(lbp):
    """The generalized film forces (F_x, F_y and the pad moments) at a fixed state on meshes
    refined by 2 in both directions: second order (``reynolds``' scheme; the free boundary adds
    a small oscillating part, so the observed order is checked to 2 +- 0.3), and the Richardson
    estimate |f_h - f_2h| / (2^p - 1) of the (32, 8) mesh's error bounds its distance to the
    (64, 16) one together with the finer mesh's own estimate (both accurate to the next
    order). The forces at the (16, 4) mesh of the other tests are within ~1 %."""
    b, r = lbp
    q = np.concatenate([[float(r.x[0]), float(r.y[0])], r.tilt[0]])
    f = [np.asarray(tilting.film_force(_bearing(n_theta=n, n_z=m), SPEED, q))
         for n, m in [(16, 4), (32, 8), (64, 16)]]  # fmt: skip
    f = np.array(f)
    d = np.abs(np.diff(f, axis=0))  # (2, 6): successive changes of each force
    orders = np.log2(d[0] / d[1])
    assert np.all(np.abs(orders - 2.0) < 0.3), orders
    within(np.abs(f[2] - f[1]), (d[0] + d[1]) / 3.0, "Richardson estimate of the error")
    # the test mesh (16 x 4) is accurate to ~1 % in the load: its estimate (4/3) d[0] / 3
    assert np.all(4 * d[0, :2] / 9 < 0.01 * np.abs(f[0, :2]).max())


# ------------------------------------------------------------------------ full matrices
def test_full_matrices_are_the_jacobians_of_the_film_forces(oblique):
    """K_full = -d(F, M)/dq and C_full = -d(F, M)/dqdot (q = x, y, alpha_1..alpha_4) at the
    equilibrium against central differences of ``film_force``: checks the tilt kinematics
    (lever r_p, the moment r_p F . e_perp) independently of the per-pad Jacobian assembly. The
    forces change on the clearance scale in x, y, on c / r_p in alpha, and c speed, c speed
    / r_p in the rates; evaluated with relative noise ~1e-13 (solves of cond ~1e3). An oblique
    load, so that no entry vanishes by symmetry (a zero's rounding has no scale to compare)."""
    b, r = oblique
    c, rp = 75e-6, float(b.lever())
    q = np.concatenate([[float(r.x[0]), float(r.y[0])], r.tilt[0]])
    jac = np.concatenate([-r.K_full[0], -r.C_full[0]], axis=1)  # (6, 12)
    z = np.concatenate([q, np.zeros(6)])

    def f(s):
        return tilting.film_force(b, SPEED, s[:6], s[6:])

    scales = [c, c] + [c / rp] * 4 + [c * SPEED, c * SPEED] + [c * SPEED / rp] * 4
    for j, scale in enumerate(scales):
        d = np.zeros((1, 12))
        d[0, j] = 1.0
        assert_matches_central_difference(
            jac[:, j], f, z, d, scale=scale, noise=1e-12, label=f"d(F, M)/ds[{j}]",
            derivative_rtol=1e-6,  # a node of the free boundary switching inside +-h
        )  # fmt: skip


# ------------------------------------------------------------------------ gradients
def _outputs(p):
    b = _bearing(clearance=p[0], preload=p[1], viscosity=p[2])
    r = tilting.operating_point(b, SPEED, jnp.array(OBLIQUE))
    return jnp.concatenate([r.K.ravel() / 1e8, r.C.ravel() / 1e6, jnp.stack([r.eccentricity])])


def test_gradients_wrt_clearance_preload_viscosity(oblique):
    """d(K, C, eccentricity)/d(c, preload, mu) through the implicit equilibrium (journal and
    pad tilts) against central differences with relative steps (each output changes on the
    scale of each parameter: power laws in c and mu, and in 1 - preload). Noise of one
    evaluation ~1e-11 relative (the inner tilt solves stop at 1e-13 c, Newton's rule at 1e-9 c
    gives ~1e-18, the solves ~cond EPS ~1e-13, amplified by the equilibrium's cond ~1e2). An
    oblique load, so that no output vanishes by symmetry."""
    p0 = np.array([75e-6, 0.3, 0.02])

    def f(p):  # through ``coefficients``: the fixture's compiled program (two speeds)
        b = _bearing(clearance=p[0], preload=p[1], viscosity=p[2])
        r = coefficients(b, [SPEED, 300.0], np.array([OBLIQUE, [0.0, -5000.0]]))
        return np.concatenate([r.K[0].ravel() / 1e8, r.C[0].ravel() / 1e6, r.eccentricity[:1]])

    jac = np.asarray(jax.jit(jax.jacfwd(_outputs))(jnp.asarray(p0)))  # (9, 3)
    assert np.all(np.isfinite(jac))
    for j, name in enumerate(["clearance", "preload", "viscosity"]):
        d = np.zeros((1, 3))
        d[0, j] = p0[j]  # relative step
        assert_matches_central_difference(
            jac[:, j] * p0[j], f, p0, d, scale=1.0, noise=1e-11, label=name,
            derivative_rtol=1e-6,  # a node of the free boundary switching inside +-h
        )  # fmt: skip


def test_second_call_does_not_recompile(lbp):
    b, _ = lbp
    b2 = _bearing(clearance=80e-6, preload=0.25)
    with assert_no_recompile("_batch"):
        coefficients(b2, [650.0, 320.0], np.array([[100.0, -2100.0], [0.0, -4000.0]]))


# ------------------------------------------------------------------------ bad input
@pytest.mark.parametrize(
    ("kw", "field"),
    [
        ({"preload": 1.0}, "preload"),
        ({"preload": -0.1}, "preload"),
        ({"offset": 0.0}, "offset"),
        ({"offset": 1.0}, "offset"),
        ({"pad_arc": math.radians(100)}, "pad_arc"),  # 4 x 100 deg > 360: overlapping pads
        ({"pad_arc": -0.5}, "pad_arc"),
        ({"n_pads": 2}, "n_pads"),  # two opposite tilting pads cannot hold the journal
        ({"n_pads": 2.0}, "n_pads"),
        ({"clearance": 0.0}, "clearance"),
        ({"clearance": 0.004}, "clearance"),  # c_p / R = 0.11: not a thin film
        ({"viscosity": float("nan")}, "viscosity"),
        ({"pad_inertia": -1.0}, "pad_inertia"),
        ({"pinned": 1}, "pinned"),
        ({"cavitation": "jfo"}, "cavitation"),
        ({"min_film": 0.0}, "min_film"),
    ],
)
def test_bad_geometry_names_the_field(kw, field):
    with pytest.raises(ValueError, match=field) as info:
        _bearing(**kw)
    assert info.value.field == field


def test_impossible_operating_points_name_the_field(lbp):
    b, r = lbp
    with pytest.raises(ValueError, match="cannot carry") as info:
        coefficients(b, [30.0, 30.0], [0.0, -2e5])  # Sommerfeld number ~1e-3
    assert info.value.field == "load"
    with pytest.raises(ValueError, match="speeds"):
        coefficients(b, 0.0, [0.0, -LOAD])
    with pytest.raises(ValueError, match="load"):
        coefficients(b, SPEED, [0.0, 0.0])
    with pytest.raises(ValueError, match="frequencies"):
        frequency_coefficients(b, r, [-1.0])
