"""Tests for jaxrotor.analysis.modal against closed forms (physics notes 5.1, 5.4-5.6) and
independent
dense scipy eigen-solves of the assembled matrices.

Cost control: each system is built once (module fixtures) and each compiled function is traced
once per system structure; parameter variants (damping, mesh stiffness, bearing stiffness) keep
the structure, so they reuse the compiled code (``test_no_recompile_on_new_values`` checks it).

Tolerances (tests/helpers.py, "tolerances"; jaxrotor.analysis.modal docstring): the shift-invert
eigen-solve errs by ~n EPS s in lambda (s the model's reference frequency, n the pencil size),
so comparisons of two solves of the same pencil use that absolute bound; scipy references of
closed-form systems use 1e-10..1e-9 relative (their condition numbers are O(1) in the scaled
problem, and the references' own dense solves add cond x EPS); closed forms with
discretisation (FE meshes, Jeffcott stubs) state their model error where used; energy shares
and whirl fractions are ratios of quadratic forms of the eigenvectors (eigenvector error ~
n EPS s / gap: 1e-8 absolute).
"""

import importlib
import warnings

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import scipy.linalg as sla  # noqa: E402
from helpers import EPS, assert_no_recompile, shift_invert_eig_error, within  # noqa: E402
from scipy.interpolate import CubicSpline  # noqa: E402

import jaxrotor as jr  # noqa: E402

modal_eigen = importlib.import_module("jaxrotor.analysis.modal.eigen")
modal_one_speed = importlib.import_module("jaxrotor.analysis.modal.one_speed")
modal_modes = importlib.import_module("jaxrotor.analysis.modal.modes")
modal_campbell = importlib.import_module("jaxrotor.analysis.modal.campbell_diagram")
modal_critical = importlib.import_module("jaxrotor.analysis.modal.critical")
HZ = 2 * np.pi


# ----------------------------------------------------------------------------- helpers
def _dense_modes(system, speed, damped=True):
    """Independent reference: scipy eig of the first-order state matrix of the assembled M, K,
    C, G; one root per pair (Im > 1e-6 |lambda|max), sorted by Im; shapes phi (n, m)."""
    mats = jr.assemble(system, speed)
    M, K, C, G = (np.asarray(x) for x in mats)
    D = G + (C if damped else 0.0)
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    lam, vec = sla.eig(A)
    keep = np.flatnonzero(lam.imag > 1e-6 * np.abs(lam).max())
    keep = keep[np.argsort(lam.imag[keep])]
    return lam[keep], vec[:n, keep], M


def _shares(system, M, phi):
    """Torsional share and own-spin forward share, written out node by node (numpy)."""
    e = np.real(np.conj(phi) * (M @ phi))
    tz = np.arange(system.n_dof) % 5 == 4
    tors = e[tz].sum(0) / e.sum(0)
    fwd = np.zeros_like(phi)
    for node in range(system.n_dof // 5):
        u, v, tx, ty = phi[5 * node : 5 * node + 4]
        uf, af = (u + 1j * v) / 2, (ty - 1j * tx) / 2
        fwd[5 * node : 5 * node + 4] = [uf, -1j * uf, 1j * af, af]
    lat = np.where(tz[:, None], 0.0, phi)
    e_f = np.real(np.conj(fwd) * (M @ fwd))
    e_b = np.real(np.conj(lat - fwd) * (M @ (lat - fwd)))
    spin = np.repeat(system.topology.spin, np.array(system.topology.n_nodes) * 5)[:, None]
    own_f = np.where(spin > 0, e_f, e_b).sum(0)
    own_b = np.where(spin > 0, e_b, e_f).sum(0)
    return tors, own_f / (own_f + own_b)


def _vary(system, paths, value):
    """The system with the leaves at ``paths`` (key strings, e.g. '.gears[0].stiffness') set to
    ``value``; the tree structure is kept, so the compiled code is reused."""

    def put(path, leaf):
        return np.float64(value) if jax.tree_util.keystr(path) in paths else leaf

    out = jax.tree_util.tree_map_with_path(put, system)
    changed = sum(
        jax.tree_util.keystr(p) in paths for p, _ in jax.tree_util.tree_flatten_with_path(system)[0]
    )
    assert changed == len(paths), paths
    return out


def _shaft_of_modes(system, shapes):
    """Index of the shaft holding most of each mode's |phi|^2."""
    off = list(system.topology.offsets) + [system.n_dof]
    amp = np.abs(shapes) ** 2
    return np.argmax([amp[off[i] : off[i + 1]].sum(0) for i in range(len(off) - 1)], axis=0)


# ----------------------------------------------------------------------------- 5.4 / 5.5 shafts
E_ST, RHO_ST, D_ST = 200e9, 7850.0, 0.1
G_ST = E_ST / 2.6  # nu = 0.3
A_ST, I_ST = np.pi * D_ST**2 / 4, np.pi * D_ST**4 / 64
K_PIN = 1e18  # "pinned": compliance shifts the frequencies by < 1e-9 relative
N_P, N_Q = 32, 50


def _rayleigh(n, omega, length):
    """Closed form, SS spinning Rayleigh shaft: (rA + rI k^2) w^2 -+ 2 rI k^2 W w - EI k^4 = 0."""
    k = n * np.pi / length
    a = RHO_ST * A_ST + RHO_ST * I_ST * k**2
    b = 2 * RHO_ST * I_ST * k**2 * omega
    disc = np.sqrt(b**2 + 4 * a * E_ST * I_ST * k**4)
    return (b + disc) / (2 * a), (-b + disc) / (2 * a)  # forward, backward (rad/s)


@pytest.fixture(scope="module")
def shafts_system():
    """Two uncoupled pinned Rayleigh shafts: 'p' (1 m, spin +Z), 'q' (0.5 m, spin -Z). q's first
    pair is the 1 m shaft's n = 2 pair (same k = 2 pi / m) on a mesh fine enough for 7 digits."""
    steel = jr.Material(rho=RHO_ST, E=E_ST, G=G_ST)
    p = jr.Shaft(
        "p", lengths=[1.0 / N_P] * N_P, outer_diameters=[D_ST] * N_P, material=steel, shear=False
    )
    q = jr.Shaft(
        "q",
        lengths=[0.5 / N_Q] * N_Q,
        outer_diameters=[D_ST] * N_Q,
        material=steel,
        shear=False,
        speed_ratio=-1.0,
    )
    pins = [
        jr.Bearing(s, n, kxx=K_PIN, kyy=K_PIN)
        for s, n in (("p", 0), ("p", N_P), ("q", 0), ("q", N_Q))
    ]
    system = jr.System(shafts=[p, q], bearings=pins)
    return system, jr.modal(system, 1000.0, damped=False)


def test_rayleigh_closed_form_reproduces_printed_digits():
    f1, b1 = _rayleigh(1, 1000.0, 1.0)
    f2, b2 = _rayleigh(2, 1000.0, 1.0)
    assert [f"{x / HZ:.4f}" for x in (f1, b1, f2, b2)] == [
        "198.5862",
        "196.6348",
        "787.1040",
        "779.4392",
    ]


def test_spinning_rayleigh_shaft_split_and_own_spin_whirl(shafts_system):
    system, m = shafts_system
    owner = _shaft_of_modes(system, m.shapes)
    lateral = m.torsional_share < 1e-9
    cases = [  # (shaft, closed-form n, length, its mode pair in that shaft, kh)
        (0, 1, 1.0, 0, np.pi / N_P),
        (0, 2, 1.0, 1, 2 * np.pi / N_P),
        (1, 1, 0.5, 0, np.pi / N_Q),
    ]
    for shaft, n, length, pair, kh in cases:
        idx = np.flatnonzero(lateral & (owner == shaft))[2 * pair : 2 * pair + 2]
        bwd, fwd = m.frequencies[idx]
        f_ref, b_ref = _rayleigh(n, 1000.0, length)
        # Hermite-cubic consistent-mass error of a pinned span: w_h / w - 1 = (kh)^4 / 1440
        # (to leading order), so the FE frequencies sit just above the closed form.
        predicted = kh**4 / 1440
        for got, ref in ((fwd, f_ref), (bwd, b_ref)):
            assert 0.8 * predicted < got / ref - 1 < 1.2 * predicted
        # own-shaft sense: the higher of each pair whirls forward, also on the -Z shaft 'q'
        assert m.whirl[idx].tolist() == [-1, 1]
        np.testing.assert_allclose(m.forward_share[idx], [0.0, 1.0], atol=1e-9)
        u, v = m.shapes[0::5], m.shapes[1::5]
        k = idx[1]
        glob_fwd = np.sum(np.abs(u[:, k] + 1j * v[:, k]) ** 2)
        glob_bwd = np.sum(np.abs(u[:, k] - 1j * v[:, k]) ** 2)
        # in global axes the -Z shaft's forward mode turns from +Y to +X
        assert (glob_fwd > glob_bwd) == (shaft == 0)
    # 7 significant digits (the printed ones) for n = 1 and, on 'q', n = 2
    hz = m.frequencies / HZ
    got = {f"{x:.4f}" for x in hz[lateral]}
    assert {"198.5862", "196.6348", "787.1040", "779.4392"} <= got
    # the two rigid-body twists (one per shaft) are reported as exact zero roots
    np.testing.assert_array_equal(m.real_roots, np.zeros(4))


def _free_free_torsion(n_el, length, count):
    """Exact eigenvalues of the linear-element, consistent-mass free-free torsion model:
    w^2 = 6 G / (rho h^2) (1 - cos t) / (2 + cos t), t = j pi / n_el."""
    h, t = length / n_el, np.arange(1, count + 1) * np.pi / n_el
    return np.sqrt(6 * G_ST / (RHO_ST * h**2) * (1 - np.cos(t)) / (2 + np.cos(t)))


def test_free_free_torsion_fixed_coupled_and_labels(shafts_system):
    system, m = shafts_system
    ref = np.sort(np.r_[_free_free_torsion(N_P, 1.0, 3), _free_free_torsion(N_Q, 0.5, 3)])
    # notes 5.5: (1/2L) sqrt(G/rho) = 1565.2 Hz; the 32-element model is (pi/32)^2/24 stiff
    cont_hz = np.sqrt(G_ST / RHO_ST) / 2
    assert f"{cont_hz:.1f}" == "1565.2"
    assert 0 < ref[0] / (HZ * cont_hz) - 1 < 1.1 * (np.pi / N_P) ** 2 / 24
    fixed = jr.torsional_frequencies(system, 1000.0, lateral="fixed", n_modes=4)
    np.testing.assert_allclose(fixed, ref[:4], rtol=1e-10)
    coupled = jr.torsional_frequencies(system, 1000.0, lateral="coupled", n_modes=4)
    np.testing.assert_allclose(coupled, ref[:4], rtol=1e-10)
    tors = m.torsional_share > 0.5
    np.testing.assert_allclose(m.natural_frequencies[tors][:4], ref[:4], rtol=1e-10)
    assert np.all(m.torsional_share[tors] > 1 - 1e-9)
    assert np.all(m.torsional_share[~tors] < 1e-9)
    assert np.all(m.whirl[tors] == 0) and np.all(m.whirl[~tors] != 0)
    assert m.kinds.count("torsional") == int(tors.sum())


# ----------------------------------------------------------------------------- 5.1 Jeffcott
JEFF_M, JEFF_K, JEFF_L, JEFF_D, JEFF_RHO = 10.0, 1e6, 0.2, 0.05, 1e-6


def _jeffcott(zeta):
    """A near-massless rigid-ish shaft with m/2 and (k/2, c/2) at each end: its translation and
    its tilt both obey m x'' + c x' + k x = 0 (the tilt with m -> m + rho A L / 3)."""
    c = 2 * zeta * np.sqrt(JEFF_K * JEFF_M)
    light = jr.Material(rho=JEFF_RHO, E=200e9, G=79.3e9)
    shaft = jr.Shaft(
        "j", lengths=[JEFF_L], outer_diameters=[JEFF_D], material=light, rotary_inertia=False
    )
    return jr.System(
        shafts=[shaft],
        disks=[jr.Disk("j", n, mass=JEFF_M / 2, Ip=0.0, It=0.0) for n in (0, 1)],
        bearings=[
            jr.Bearing("j", n, kxx=JEFF_K / 2, kyy=JEFF_K / 2, cxx=c / 2, cyy=c / 2) for n in (0, 1)
        ],
    )


def _jeffcott_closed_form(zeta):
    m = JEFF_M + JEFF_RHO * np.pi * JEFF_D**2 / 4 * JEFF_L  # the shaft's (tiny) mass too
    wn = np.sqrt(JEFF_K / m)
    z = 2 * zeta * np.sqrt(JEFF_K * JEFF_M) / (2 * np.sqrt(JEFF_K * m))
    return wn, z


@pytest.fixture(scope="module")
def jeffcott():
    return _jeffcott(0.02)


def test_jeffcott_damped_eigenvalues_closed_form(jeffcott):
    m = jr.modal(jeffcott, 300.0)
    wn, z = _jeffcott_closed_form(0.02)
    lam = -z * wn + 1j * wn * np.sqrt(1 - z**2)
    # translation x, y and tilt x, y (the tilt differs by 3e-11 relative through rho A L / 3)
    np.testing.assert_allclose(m.eigenvalues[:4], np.full(4, lam), rtol=1e-9)
    np.testing.assert_allclose(m.damping_ratios[:4], z, rtol=1e-9)
    np.testing.assert_allclose(m.natural_frequencies[:4], wn, rtol=1e-9)
    np.testing.assert_allclose(m.log_decrements[:4], 2 * np.pi * z / np.sqrt(1 - z**2), rtol=1e-9)
    assert m.frequencies[4] > 1e6  # the rest: near-massless bending/torsion of the shaft
    np.testing.assert_array_equal(m.real_roots, [0.0, 0.0])  # rigid twist


def test_jeffcott_overdamped_roots_and_no_recompile(jeffcott):
    jr.modal(jeffcott, 0.0)
    # the host eigen-solves' only compiled step is the assembly
    with assert_no_recompile("assemble_unjitted"):
        m = jr.modal(_jeffcott(1.5), 300.0)  # rebuilt with new values: same structure
    wn, z = _jeffcott_closed_form(1.5)
    roots = -z * wn + np.array([-1.0, 1.0]) * wn * np.sqrt(z**2 - 1)
    expected = np.sort(np.concatenate([np.repeat(roots, 4), [0.0, 0.0]]))
    np.testing.assert_allclose(m.real_roots, expected, rtol=1e-9, atol=1e-12)
    assert np.all(m.frequencies > 1e6)  # the four rigid-shaft modes no longer oscillate


# ----------------------------------------------------------------------------- 5.6 geared torsion
J1, J2, N_RATIO, K1, K2, RB1 = 3.36, 0.0356, 3.46345, 1.5e6, 3e5, 0.1805


def _two_inertia(k_mesh):
    """J1 -k1- massless gear | massless gear -k2- J2; shafts with GJ/L = k1, k2, rho ~ 0."""
    light = jr.Material(rho=1e-8, E=200e9, G=79.3e9)

    def shaft(name, k):
        d = (32 * k * 1.0 / (79.3e9 * np.pi)) ** 0.25  # G J / L = k with L = 1 m
        return jr.Shaft(name, lengths=[1.0], outer_diameters=[d], material=light)

    return jr.System(
        shafts=[shaft("motor", K1), shaft("load", K2)],
        disks=[
            jr.Disk("motor", 0, mass=1.0, Ip=J1, It=0.0),
            jr.Disk("load", 1, mass=1.0, Ip=J2, It=0.0),
        ],
        gears=[
            jr.GearMesh(
                "motor",
                1,
                "load",
                0,
                driving_base_radius=RB1,
                driven_base_radius=RB1 / N_RATIO,
                stiffness=k_mesh,
            )
        ],
    )


def test_geared_two_inertia_torsion():
    """Rigid mesh = k_m r_b1^2 = 3e13 N m/rad (1e-8 from rigid): a stiffer penalty only adds
    rounding (eps k_m r_b1^2 / k_e ~ 3e-9 here; 2e-6 at k_m = 1e18, with scipy's eigh too)."""
    base = _two_inertia(1e15)
    j2, k2 = N_RATIO**2 * J2, N_RATIO**2 * K2
    # notes 5.6 print 1671.607 and 1638.657 (the latter truncated: the closed form is 1638.65751)
    for k_mesh, printed in ((1e15, 1671.607), (8e8, 1638.657)):
        w = jr.torsional_frequencies(
            _vary(base, [".gears[0].stiffness"], k_mesh), lateral="fixed", n_modes=4
        )
        k_e = 1 / (1 / K1 + 1 / (k_mesh * RB1**2) + 1 / k2)
        ref = np.sqrt(k_e * (J1 + j2) / (J1 * j2))
        assert abs(ref - printed) < 1e-3 and abs(w[0] - printed) < 1e-3
        np.testing.assert_allclose(w[0], ref, rtol=1e-8)
        assert w.size == 1 or w[1] > 1e3 * ref  # the other modes: near-massless gear nodes


# ----------------------------------------------------------------------------- symmetric rotor
@pytest.fixture(scope="module")
def rotor():
    """6 x 0.2 m, 50 mm shaft, central disk with Ip = 2 It (strong gyroscopics), isotropic
    bearings. Speed-independent K, so G = Omega G_1."""
    shaft = jr.Shaft("rotor", lengths=[0.2] * 6, outer_diameters=[0.05] * 6)
    return jr.System(
        shafts=[shaft],
        disks=[jr.Disk("rotor", 3, mass=20.0, Ip=0.4, It=0.2)],
        bearings=[jr.Bearing("rotor", n, kxx=5e7, kyy=5e7) for n in (0, 6)],
    )


def test_critical_speeds_symmetric_rotor(rotor):
    lo, hi = 1.0, 3000.0
    crit = jr.critical_speeds(rotor, (lo, hi), n_modes=12)
    speeds = np.array([c.speed for c in crit])
    # (1) synchronous whirl is exact here: K phi = w^2 (M - i G_1) phi with Omega = w
    M = np.asarray(jr.assemble(rotor, 0.0).M)
    K = np.asarray(jr.assemble(rotor, 0.0).K)
    G1 = np.asarray(jr.assemble(rotor, 1.0).G)
    w2 = sla.eigvals(K, M - 1j * G1)
    w2 = w2[np.isfinite(w2)]
    w = np.sqrt(np.sort(w2.real[(np.abs(w2.imag) < 1e-6 * np.abs(w2)) & (w2.real > 1.0)]))
    exact = w[(w > lo) & (w < hi)]
    assert exact.size == speeds.size >= 6
    np.testing.assert_allclose(speeds, exact, rtol=1e-10)
    # (2) the Campbell intersection from dense scipy eigen-solves on a grid + cubic splines
    grid = np.linspace(lo, hi, 151)
    n = M.shape[0]
    branches = []
    for om in grid:
        A = np.block(
            [[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, om * G1)]]
        )
        im = np.sort(sla.eigvals(A).imag)
        branches.append(im[im > 1.0][:12])
    branches = np.array(branches)
    ref = []
    for j in range(12):
        spline = CubicSpline(grid, branches[:, j] - grid)
        ref.extend(r for r in spline.roots(extrapolate=False) if lo < r < hi)
    np.testing.assert_allclose(speeds, np.sort(ref), rtol=2e-7)
    # labels: shaft speed = natural frequency; forward/backward alternate as in the Campbell plot
    for c in crit:
        assert c.shaft == "rotor" and c.shaft_speed == pytest.approx(c.speed, rel=1e-15)
        assert c.torsional_share < 1e-9
    assert [c.whirl for c in crit[:2]] == [-1, 1]


def test_campbell_arrays_padding_and_tracking(rotor):
    speeds = np.linspace(0.0, 3600.0, 37)
    plain = jr.campbell(rotor, speeds, n_modes=40, damped=False)
    with assert_no_recompile("assemble_unjitted"):
        tracked = jr.campbell(rotor, speeds, n_modes=40, damped=False, track=True)
        jr.campbell(rotor, speeds[:5], n_modes=4)  # another grid length and n_modes
        jr.modal(rotor, 100.0)  # modal shares the one compiled assembly
    n_osc = rotor.n_dof - 1  # one rigid twist; 35 DOFs < 40 columns
    for camp in (plain, tracked):
        assert camp.frequencies.shape == camp.whirl.shape == camp.forward_share.shape == (37, 40)
        np.testing.assert_array_equal(camp.speeds, speeds)
        np.testing.assert_array_equal(camp.speed_ratios, [1.0])
        assert np.all(np.isfinite(camp.frequencies[:, :n_osc]))
        assert np.all(np.isnan(camp.frequencies[:, n_osc:]))
        assert np.all(np.isnan(camp.torsional_share[:, n_osc:]))
        assert np.all(camp.whirl[:, n_osc:] == 0)
        np.testing.assert_allclose(camp.damping_ratios[:, :n_osc], 0.0, atol=1e-9)
    assert plain.mac is None and tracked.mac.shape == (37, 40)

    # the same modes, only reordered; and the frequency order matches modal() at one speed
    # Error model (helpers.shift_invert_eig_error, jaxrotor.analysis.modal docstring): the
    # eigen-solve
    # shift-inverted about the reference frequency s errs by ~n EPS (w^2 + s^2) / s in lambda
    # (n = 2 n_dof, the pencil's size), so two programs (tracked / plain Campbell, modal at one
    # speed) may differ by twice that.
    def s_ref(speed):
        mats = jr.assemble(rotor, speed)
        kd, md = np.abs(np.diag(np.asarray(mats.K))), np.diag(np.asarray(mats.M))
        return np.sqrt(np.min((kd / md)[kd > 0]))

    w_plain = plain.frequencies[:, :n_osc]
    lam_atol = np.array(
        [
            2 * shift_invert_eig_error(w, s_ref(v), 2 * rotor.n_dof)
            for w, v in zip(w_plain, speeds, strict=True)
        ]
    )
    tracked_sorted = np.sort(tracked.frequencies[:, :n_osc], axis=1)
    within(np.abs(tracked_sorted - w_plain), lam_atol, "campbell tracked vs plain")
    one = jr.modal(rotor, speeds[20], damped=False, n_modes=40)
    within(np.abs(w_plain[20] - one.frequencies), lam_atol[20], "campbell vs modal")
    np.testing.assert_array_equal(plain.whirl[20, :n_osc], one.whirl)
    # the falling backward branch of the 4th pair crosses the 3rd forward one near 2950 rad/s:
    # frequency order swaps labels in a column, MAC tracking keeps each branch's label
    low = slice(1, None), slice(0, 8)  # speed 0 is degenerate (no whirl direction)
    w_plain, w_tracked = plain.whirl[low], tracked.whirl[low]
    assert np.any(w_plain != w_plain[0])
    np.testing.assert_array_equal(w_tracked, np.broadcast_to(w_tracked[0], w_tracked.shape))
    assert np.nanmin(tracked.mac[2:, :8]) > 0.9
    f = tracked.frequencies[:, :8]
    assert np.all(np.abs(np.diff(f, axis=0)) < 120.0)  # continuous branches (grid step 100)


# ----------------------------------------------------------------------------- geared, coupled
def _geared(k_mesh=5e8, k_centre=0.0):
    """Bull gear between stiff bearings driving a 3:1 pinion on anisotropic bearings. The
    'centre' bearings at the gear nodes are 0 nominally and pin the gear centres when stiff."""
    bull = jr.Shaft("bull", lengths=[0.15] * 2, outer_diameters=[0.06] * 2)
    pinion = jr.Shaft("pinion", lengths=[0.1] * 2, outer_diameters=[0.04] * 2)
    return jr.System(
        shafts=[bull, pinion],
        disks=[
            jr.Disk("bull", 1, mass=10.0, Ip=0.15, It=0.08),
            jr.Disk("pinion", 1, mass=1.0, Ip=0.002, It=0.001),
        ],
        bearings=[
            jr.Bearing("bull", 0, kxx=1e8, kyy=1e8),
            jr.Bearing("bull", 2, kxx=1e8, kyy=1e8),
            jr.Bearing("bull", 1, kxx=k_centre, kyy=k_centre),
            jr.Bearing("pinion", 0, kxx=5e7, kyy=4e7),
            jr.Bearing("pinion", 2, kxx=5e7, kyy=4e7),
            jr.Bearing("pinion", 1, kxx=k_centre, kyy=k_centre),
        ],
        gears=[
            jr.GearMesh(
                "bull",
                1,
                "pinion",
                1,
                driving_base_radius=0.15,
                driven_base_radius=0.05,
                stiffness=k_mesh,
            )
        ],
    )


@pytest.fixture(scope="module")
def geared():
    return _geared()


CENTRES = [f".bearings[{i}].{f}" for i in (2, 5) for f in ("kxx", "kyy")]


def test_lateral_torsional_energy_shares(geared):
    system = geared
    m = jr.modal(system, 500.0, damped=False)
    lam, phi, M = _dense_modes(system, 500.0, damped=False)
    k = 20
    np.testing.assert_allclose(m.eigenvalues[:k], lam[:k], rtol=1e-9)
    tors, fshare = _shares(system, M, phi[:, :k])
    np.testing.assert_allclose(m.torsional_share[:k], tors, atol=1e-8)
    whirls = m.whirl[:k] != 0  # (a pure torsional mode has no whirl: 0/0 there)
    assert whirls.sum() >= 16
    np.testing.assert_allclose(m.forward_share[:k][whirls], fshare[whirls], atol=1e-8)
    assert np.all(m.whirl[:k][~whirls] == 0) and np.all(m.torsional_share[:k][~whirls] > 0.99)
    assert np.any((m.torsional_share > 0.05) & (m.torsional_share < 0.95))  # the mesh couples
    # no mesh: every mode is purely lateral or purely torsional
    loose = _vary(system, [".gears[0].stiffness"], 1e-3)
    m_loose = jr.modal(loose, 500.0, damped=False)
    assert np.all((m_loose.torsional_share < 1e-9) | (m_loose.torsional_share > 1 - 1e-9))
    # (the first: the two rigid shafts turning against the 1e-3 N/m mesh, 0.035 rad/s).
    # Error model (helpers.shift_invert_eig_error, jaxrotor.analysis.modal docstrings): both solves
    # are
    # shift-inverted, the torsion-only one about s_t = sqrt(sigma_t) (n_t torsional DOFs), the
    # state-space one about s (pencil size n = 2 n_dof); the 0.035 rad/s pair is set through
    # w^2, so its w errs by ~n EPS s^2 / (2 w) ~ 1e-6 rad/s. rtol 1e-9: the physical
    # difference, lateral flexibility seen through a 1e-3 N/m mesh (1e-3 / 1e7 N/m bearings).
    mats = jr.assemble(loose, 500.0)
    kd, md = np.abs(np.diag(np.asarray(mats.K))), np.diag(np.asarray(mats.M))
    tz = np.arange(loose.n_dof) % 5 == 4
    sigma_t = np.min((kd / md)[tz & (kd > 0)])
    s_full = np.sqrt(np.min((kd / md)[kd > 0]))
    w_fixed = np.asarray(jr.torsional_frequencies(loose, 500.0, lateral="fixed"))
    n_t, n = int(tz.sum()), 2 * loose.n_dof
    atol = shift_invert_eig_error(w_fixed, np.sqrt(sigma_t), n_t)
    atol = atol + shift_invert_eig_error(w_fixed, s_full, n)
    w_coupled = np.asarray(jr.torsional_frequencies(loose, 500.0, lateral="coupled"))
    within(np.abs(w_coupled - w_fixed), atol + 1e-9 * w_fixed, "loose mesh torsion")
    # gear centres pinned: the coupled torsional modes become the torsion-only ones
    pinned = _vary(system, CENTRES, 1e16)
    np.testing.assert_allclose(
        jr.torsional_frequencies(pinned, 500.0, lateral="coupled"),
        jr.torsional_frequencies(pinned, 500.0, lateral="fixed"),
        rtol=1e-6,
    )
    # free gear centres: the torsion-only mesh mode is not a mode of the coupled train (it is
    # spread over the mixed lateral-torsional modes)
    w_mesh = jr.torsional_frequencies(system, 500.0, lateral="fixed")[0]
    assert np.min(np.abs(m.natural_frequencies / w_mesh - 1)) > 0.01


def test_critical_speeds_geared_driven_1x(geared):
    system = geared
    ratio = abs(float(system.speed_ratios()[1]))
    assert ratio == pytest.approx(3.0)
    crit = jr.critical_speeds(system, (1.0, 3000.0), n_grid=120, n_modes=10, shafts=("pinion",))
    assert len(crit) >= 5
    for c in crit:
        assert c.shaft == "pinion" and c.shaft_speed == pytest.approx(ratio * c.speed, rel=1e-14)
        lam, phi, M = _dense_modes(system, c.speed, damped=False)
        assert np.min(np.abs(lam.imag / c.shaft_speed - 1)) < 1e-9  # a natural frequency
    # every 1x crossing of a dense scipy Campbell on the same grid is found
    grid = np.linspace(1.0, 3000.0, 120)
    g = np.array([_dense_modes(system, s, damped=False)[0].imag[:10] for s in grid])
    g = g - ratio * grid[:, None]
    assert len(crit) == int(np.sum(np.diff(np.sign(g), axis=0) != 0))
    assert any(0.05 < c.torsional_share < 0.95 for c in crit)


# ----------------------------------------------------------------------------- no-compile units
def test_host_solve_agrees_with_the_traced_kernel(geared):
    """The analyses solve on the host (LAPACK); ``_modes_jit``, the traced form for use inside
    jit, takes the same steps in XLA. Error model: each solve is backward stable in the
    shift-inverted matrix B (n = 2 n_dof): roots err by ``shift_invert_eig_error`` each, so the
    two differ by at most twice that; an eigenvector errs by ~n EPS max|nu| / gap_j (first-order
    perturbation, gap_j the distance of nu_j = 1/(mu_j - 1) to the nearest other eigenvalue of
    B), and an energy share, a ratio of quadratic forms, by twice that per solve. Shares are
    compared where that bound is below 1e-6 (a degenerate pair has no unique shape: at speed 0
    the bull gear's isotropic bearings make its x/y pairs double) and forward shares only where
    the mode has lateral motion (a pure torsional mode's forward share is 0/0, ``whirl`` 0)."""
    n = 2 * geared.n_dof
    host = modal_one_speed.Host(geared)
    for speed, damped in ((0.0, True), (500.0, False), (1500.0, True)):
        h = modal_one_speed.solve_host(host, speed, -1.0, damped, None)
        t = modal_one_speed._modes_jit(geared, speed, -1.0, float(damped))
        t = {k: np.asarray(v) for k, v in t.items()}
        mh = modal_modes.modes_from(h, None, "test", speed)
        mt = modal_modes.modes_from(t, None, "test", speed)
        assert mh.eigenvalues.size == mt.eigenvalues.size >= 20
        err = shift_invert_eig_error(np.abs(mh.eigenvalues), h["s"], n)
        within(np.abs(mh.eigenvalues - mt.eigenvalues), 2 * err, "host vs traced roots")
        np.testing.assert_array_equal(mh.real_roots, mt.real_roots)  # rigid twist: exact zeros
        nu_all = 1.0 / (h["lam_all"] / h["s"] - 1.0)
        nu = 1.0 / (mh.eigenvalues / h["s"] - 1.0)
        gap = np.array([np.sort(np.abs(nu_all - x))[1] for x in nu])
        share_err = 4 * n * EPS * np.abs(nu_all).max() / gap
        ok = share_err < 1e-6
        assert ok.sum() >= 20
        d_tors = np.abs(mh.torsional_share - mt.torsional_share)
        within(d_tors[ok], share_err[ok], "host vs traced torsional share")
        lat = ok & (t["lat"][: ok.size] > 1e-9)
        d_fwd = np.abs(mh.forward_share - mt.forward_share)
        within(d_fwd[lat], share_err[lat], "host vs traced forward share")
        # whirl = sign(forward share - 1/2): decided where the share is off 1/2 by more than its
        # error (at speed 0 a mode on anisotropic bearings is linearly polarised: share 1/2)
        sure = lat & (np.abs(mt.forward_share - 0.5) > share_err)
        assert sure.sum() >= (10 if speed > 0 else 0)  # no whirl direction at rest
        np.testing.assert_array_equal(mh.whirl[sure], mt.whirl[sure])


def test_geev_is_scipy_eig_without_the_gil():
    """``_geev.geev`` calls the LAPACK routine ``scipy.linalg.eig`` calls, on the same input
    with the same workspace: bitwise the same results."""
    from jaxrotor._geev import geev

    rng = np.random.default_rng(3)
    for n in (1, 7, 120):
        a = rng.standard_normal((n, n))
        w, v = geev(a, True)
        ws, vs = sla.eig(a)
        np.testing.assert_array_equal(w, ws)
        np.testing.assert_array_equal(v, vs)
        np.testing.assert_array_equal(geev(a, False)[0], sla.eigvals(a))
    with pytest.raises(np.linalg.LinAlgError, match="NaN"):
        geev(np.array([[1.0, np.nan], [0.0, 1.0]]), False)


def test_illinois_converges_and_warns_when_capped():
    roots = np.array([0.3, 1.7, 2.5])

    def g(x, live):
        return np.tanh(5 * (x - roots[live])) + 0.1 * (x - roots[live]) ** 3

    a, b = np.array([0.0, 1.0, 2.4]), np.array([1.0, 3.0, 2.6])
    x, conv = modal_critical._illinois(
        g, a.copy(), b.copy(), g(a, np.arange(3)), g(b, np.arange(3)), 1e-13, 60
    )
    assert np.all(conv)
    np.testing.assert_allclose(x, roots, rtol=1e-12)
    _, conv = modal_critical._illinois(
        g, a.copy(), b.copy(), g(a, np.arange(3)), g(b, np.arange(3)), 1e-13, 2
    )
    assert not np.all(conv)


def test_rigid_shift_only_for_null_vectors():
    # two twist DOFs joined by a spring: r = [1, 1] is a null vector and gets moved to -value;
    # with a spring to ground as well it is not, and K must stay as it is
    M = np.diag([2.0, 3.0])
    r = np.array([[1.0], [1.0]])
    free = np.array([[5.0, -5.0], [-5.0, 5.0]])
    k2, ok = modal_eigen.shift_rigid(M, free, np.zeros((2, 2)), r, -7.0)
    assert bool(ok[0])
    w2 = sla.eigvals(np.asarray(k2), M).real
    np.testing.assert_allclose(np.sort(w2), np.sort([-7.0, 5.0 / 2 + 5.0 / 3]), rtol=1e-12)
    grounded = free + np.diag([1.0, 0.0])
    k3, ok = modal_eigen.shift_rigid(M, grounded, np.zeros((2, 2)), r, -7.0)
    assert not bool(ok[0])
    np.testing.assert_array_equal(np.asarray(k3), grounded)


def test_track_greedy_assignment():
    # speed 1 swaps modes 0 and 1; mode 2 vanishes at speed 2 (invalid)
    mac = -np.ones((3, 3, 3))
    mac[1] = [[0.1, 0.95, 0.0], [0.9, 0.05, 0.0], [0.0, 0.0, 1.0]]
    mac[2] = [[0.98, 0.02, -1], [0.01, 0.97, -1], [-1, -1, -1]]
    valid = np.array([[1, 1, 1], [1, 1, 1], [1, 1, 0]], bool)
    order, score = modal_campbell._track(mac, valid)
    np.testing.assert_array_equal(order, [[0, 1, 2], [1, 0, 2], [1, 0, 2]])
    assert np.isnan(score[0]).all() and score[1, 0] == 0.95 and np.isnan(score[2, 2])


def test_input_validation(rotor):
    with pytest.raises(ValueError, match="lateral must be"):
        jr.torsional_frequencies(rotor, lateral="free")
    with pytest.raises(ValueError, match="speed_range"):
        jr.critical_speeds(rotor, (10.0, 5.0))
    with pytest.raises(ValueError, match="not a shaft"):
        jr.critical_speeds(rotor, (1.0, 5.0), shafts=("nope",))
    with pytest.raises(ValueError, match="n_modes"):
        jr.campbell(rotor, [0.0, 1.0], n_modes=0)
    with pytest.raises(ValueError, match="min_frequency"):
        jr.modal(rotor, 0.0, min_frequency=-1.0)
    with pytest.raises(ValueError, match=">= 0"):
        jr.modal(rotor, -1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert jr.critical_speeds(rotor, (1.0, 5.0), n_grid=2) == []
