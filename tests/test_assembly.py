"""Validation of jaxrotor.assembly against closed forms (physics notes, section 5), speed-dependent
bearings, gradients against finite differences, and the no-recompile contract.

Eigenproblems are solved with numpy/scipy on the assembled matrices (no dependence on a modal
module). Systems are built once (cached builders in ``helpers``) so each structure compiles once.

Tolerances (tests/helpers.py, "tolerances"): FE frequencies against closed forms use the
discretisation model of each element (h^4 cubic Hermite, h^2 Timoshenko: ``TOL_40``); exactly
representable element cases (linear torsion elements, Eq. A.4 blocks) use a few EPS of the
largest entry; speed ratios are one division (EPS); bearing tables are linear interpolations of
the given values (a few EPS of the largest coefficient, plus an absolute floor for zero
entries); finite-difference gradients state their step and the evaluation noise.
"""

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import (
    D_SS,
    EPS,
    L_SS,
    RIG_CLAMPED_TABLE,
    RIG_DRIVEN_TABLE,
    RIG_DRIVER_TABLE,
    RIG_RATIO,
    assert_matches_central_difference,
    assert_no_recompile,
    cached_rig,
    free_free_torsion_closed_form,
    frequencies_hz,
    geared_two_inertia_closed_form,
    plane_xz_dofs,
    plane_yz_dofs,
    replace_leaf,
    rig,
    scale_leaves,
    spinning_rayleigh_closed_form,
    ss_closed_form,
    ss_model,
    state_space_modes,
    sub,
    torsion_discrete_linear,
)

import jaxrotor as jr
from jaxrotor.elements.disk import disk_element
from jaxrotor.elements.shaft import shaft_element

MESHES = (10, 20, 40)
MODES = (1, 2, 3)

# ============================================================ 1. simply supported shaft (5.3)
PRINTED_SS = {
    "euler_bernoulli": (198.217, 792.866, 1783.950),
    "rayleigh": (197.608, 783.262, 1736.401),
    "timoshenko": (195.865, 757.547, 1621.170),
}
# Relative error allowed at 40 elements, per mode. Discretisation model: the cubic Hermite
# EB/Rayleigh element with consistent mass has the leading frequency error (k h)^4 / 1440
# (k = n pi / L, h = L / 40: 2.6e-8 n^4), with the rotary inertia a small perturbation of it;
# the bound is twice the leading term (the next term is O((k h)^6), < 1 % of it here). The
# interdependent-interpolation Timoshenko element degenerates towards a linear rotation field
# as Phi = 12EI/(kappa G A h^2) grows on fine meshes, and converges as h^2 with an error
# c (k h)^2 (k r)^2 (r^2 = I/A, the shear-dominated term; c = 0.12 fitted to the measured
# 40-element errors, 4.5e-6 n^4: an FE constant of the element, independent of the rounding;
# the n^4 scaling is the model and the rate test checks the h^2 order): twice that. Rounding
# (~1e-13) is far below every one of these.
_KH40 = np.array(MODES) * np.pi / 40
_KR = np.array(MODES) * np.pi / L_SS * D_SS / 4
TOL_40 = {
    "euler_bernoulli": tuple(2 * _KH40**4 / 1440),
    "rayleigh": tuple(2 * _KH40**4 / 1440),
    "timoshenko": tuple(2 * 0.12 * _KH40**2 * _KR**2),
}
ORDER = {"euler_bernoulli": 4, "rayleigh": 4, "timoshenko": 2}


def _ss_frequencies(theory, n_elements, plane="xz"):
    """First three bending frequencies (Hz) with u (or v) pinned at both ends."""
    system, mats = ss_model(theory, n_elements)
    pick = plane_xz_dofs if plane == "xz" else plane_yz_dofs
    idx = pick(system, "shaft", pinned_nodes=(0, n_elements))
    return frequencies_hz(sub(mats.K, idx), sub(mats.M, idx))[:3]


@pytest.mark.parametrize("theory", list(PRINTED_SS))
def test_ss_closed_forms_match_printed_values(theory):
    for n, printed in zip(MODES, PRINTED_SS[theory], strict=True):
        assert round(ss_closed_form(theory, n), 3) == pytest.approx(printed, abs=1e-9)


@pytest.mark.parametrize("theory", list(PRINTED_SS))
def test_simply_supported_shaft_converges_to_closed_form(theory):
    ref = np.array([ss_closed_form(theory, n) for n in MODES])
    err = np.array([_ss_frequencies(theory, ne) / ref - 1.0 for ne in MESHES])  # (mesh, mode)
    # Conforming consistent-mass FE: frequencies are upper bounds (Rayleigh-Ritz).
    assert np.all(err > 0), err
    # Error falls with each halving of h, at the element's convergence order.
    rate = err[:-1] / err[1:]
    p = ORDER[theory]
    assert np.all(rate > 0.9 * 2**p) and np.all(rate < 1.15 * 2**p), rate
    assert np.all(err[-1] < np.array(TOL_40[theory])), err[-1]
    if p == 2:  # Richardson extrapolation of the 20/40 meshes removes the h^2 term.
        f20, f40 = _ss_frequencies(theory, 20), _ss_frequencies(theory, 40)
        extrapolated = (4.0 * f40 - f20) / 3.0
        # measured -1.0e-7 / -1.4e-6 / -5.7e-6
        assert np.all(np.abs(extrapolated / ref - 1.0) < [3e-7, 3e-6, 1.5e-5])


@pytest.mark.parametrize("theory", list(PRINTED_SS))
def test_ss_bending_planes_are_identical(theory):
    """X-Z (u, theta_y) and Y-Z (v, theta_x) planes give the same frequencies (isotropy)."""
    np.testing.assert_allclose(
        _ss_frequencies(theory, 20, "yz"), _ss_frequencies(theory, 20), rtol=1e-11
    )


# ============================================================ 2. gyroscopic split (5.4)
SPIN = 1000.0  # rad/s
PRINTED_GYRO = {1: (198.5862, 196.6348), 2: (787.1040, 779.4392)}


def _whirl(system, lam, vec, n_elements, keep):
    """Per mode: frequency (Hz), forward fraction |U+iV| / (|U+iV| + |U-iV|) at an antinode
    (mid-span for n = 1, quarter-span for n = 2, whose mid-span is a node) and |Re lambda|."""
    out = []
    for j in range(len(lam)):
        mode = j // 2 + 1  # modes come in (backward, forward) pairs
        node = n_elements // 2 if mode == 1 else n_elements // 4
        U = vec[keep.index(system.dof("shaft", node, "u")), j]
        V = vec[keep.index(system.dof("shaft", node, "v")), j]
        fwd, bwd = abs(U + 1j * V), abs(U - 1j * V)
        out.append((lam[j].imag / (2 * np.pi), fwd / (fwd + bwd), abs(lam[j].real)))
    return out


@functools.cache
def _spinning_modes(speed_ratio):
    ne = 40
    system, _ = ss_model("rayleigh", ne, speed_ratio)
    mats = jr.assemble(system, SPIN)
    pinned = {system.dof("shaft", n, d) for n in (0, ne) for d in ("u", "v")}
    keep = [i for i in np.flatnonzero(system.dof_mask("lateral")) if i not in pinned]
    lam, vec = state_space_modes(sub(mats.M, keep), sub(mats.K, keep), sub(mats.C + mats.G, keep))
    return _whirl(system, lam[:4], vec[:, :4], ne, keep)


def test_gyroscopic_closed_form_matches_printed_values():
    for n, (fwd, bwd) in PRINTED_GYRO.items():
        f, b = spinning_rayleigh_closed_form(n, SPIN)
        assert round(f, 4) == pytest.approx(fwd, abs=1e-9)
        assert round(b, 4) == pytest.approx(bwd, abs=1e-9)


def test_gyroscopic_split_and_forward_whirl_is_higher():
    modes = _spinning_modes(None)
    for n in (1, 2):
        (f_lo, fwd_lo, re_lo), (f_hi, fwd_hi, re_hi) = modes[2 * n - 2], modes[2 * n - 1]
        ref_f, ref_b = spinning_rayleigh_closed_form(n, SPIN)
        tol = TOL_40["rayleigh"][n - 1]  # the h^4 model of the Rayleigh element, 40 elements
        assert f_hi == pytest.approx(ref_f, rel=tol)
        assert f_lo == pytest.approx(ref_b, rel=tol)
        # The split itself is far more accurate than the frequencies (measured 1e-11, 5e-10):
        # the pair's leading discretisation errors cancel (same mode shape); no derived model
        # of the residue, so this 1e-8 stays a documented resolution, not an error bound.
        assert f_hi - f_lo == pytest.approx(ref_f - ref_b, rel=1e-8)
        # Undamped: purely imaginary eigenvalues.
        assert re_lo < 1e-6 * 2 * np.pi * f_lo and re_hi < 1e-6 * 2 * np.pi * f_hi
        # Forward whirl (u + i v) is the higher frequency for spin about +Z: G's sign is right.
        assert fwd_hi > 1 - 1e-6, "higher-frequency mode is not forward whirl"
        assert fwd_lo < 1e-6, "lower-frequency mode is not backward whirl"


def test_reversed_spin_swaps_whirl_direction():
    plus, minus = _spinning_modes(None), _spinning_modes(-1.0)
    for (f_p, fwd_p, _), (f_m, fwd_m, _) in zip(plus, minus, strict=True):
        assert f_m == pytest.approx(f_p, rel=1e-10)
        assert fwd_m == pytest.approx(1.0 - fwd_p, abs=1e-6)
    assert minus[1][1] < 1e-6 and minus[0][1] > 1 - 1e-6  # higher = backward in global axes


# ============================================================ 3. free-free torsion (5.5)
def _torsion_frequencies(n_elements):
    system, mats = ss_model("timoshenko", n_elements)
    idx = np.flatnonzero(system.dof_mask("torsional"))
    return sub(mats.K, idx), frequencies_hz(sub(mats.K, idx), sub(mats.M, idx))


def test_free_free_torsion_printed_value():
    assert round(free_free_torsion_closed_form(1), 1) == pytest.approx(1565.2, abs=1e-9)


def test_free_free_torsion_converges():
    ref = np.array([free_free_torsion_closed_form(n) for n in MODES])
    errs = []
    for ne in MESHES:
        k, f = _torsion_frequencies(ne)
        # One rigid twist: K annihilates a uniform twist exactly, and the first frequency is ~0.
        assert np.abs(k @ np.ones(ne + 1)).max() < 1e-12 * np.abs(k).max()
        assert (f[0] / f[1]) ** 2 < 1e-10
        # Linear elements with consistent mass: the discrete dispersion relation is exact.
        exact = np.array([torsion_discrete_linear(n, ne) for n in MODES])
        np.testing.assert_allclose(f[1:4], exact, rtol=1e-11)
        errs.append(f[1:4] / ref - 1.0)
    errs = np.array(errs)
    assert np.all(errs > 0)
    rate = errs[:-1] / errs[1:]
    assert np.all((rate > 3.9) & (rate < 4.1)), rate  # h^2
    assert np.all(errs[-1] < [3e-4, 1.1e-3, 2.5e-3]), errs[-1]  # measured 2.6e-4/1.0e-3/2.3e-3


# ============================================================ 4. geared two-inertia torsion (5.6)
J1, J2, K1, K2 = 3.36, 0.0356, 1.5e6, 3e5
GEAR_N = 3.46345
RB1 = 0.1805
RB2 = RB1 / GEAR_N
LIGHT = jr.Material(rho=1e-6, E=200e9, G=200e9 / 2.6)  # shafts as massless torsion springs
SHAFT_L = 0.5


def _torsion_diameter(k, length):
    """Diameter with G J / L = k, J = pi d^4 / 32."""
    return (32.0 * k * length / (np.pi * LIGHT.G)) ** 0.25


@pytest.fixture(scope="module")
def two_inertia():
    """J1 on driver node 0, gear at driver node 1 -> driven node 0, J2 on driven node 1.

    The FE model equals the lumped one because (a) rho = 1e-6 makes the shaft torsional inertia
    rho J L / 3 ~ 2e-12 kg m^2 (5e-11 of J2); (b) the gear nodes carry no disks, and their twists
    are statically condensed (exact for massless gears); (c) only theta_z DOFs are kept, which is
    the torsion-only model with rigidly held gear centres; the mesh then contributes
    k_m [r1^2, r1 r2; r1 r2, r2^2] on (theta_z1, theta_z2).
    """
    driver = jr.Shaft("driver", [SHAFT_L], [_torsion_diameter(K1, SHAFT_L)], material=LIGHT)
    driven = jr.Shaft("driven", [SHAFT_L], [_torsion_diameter(K2, SHAFT_L)], material=LIGHT)
    system = jr.System(
        shafts=[driver, driven],
        disks=[
            jr.Disk("driver", 0, mass=1.0, Ip=J1, It=0.0),
            jr.Disk("driven", 1, mass=1.0, Ip=J2, It=0.0),
        ],
        gears=[
            jr.GearMesh(
                "driver",
                1,
                "driven",
                0,
                driving_base_radius=RB1,
                driven_base_radius=RB2,
                stiffness=8e8,
            )
        ],
    )
    return system


def _two_inertia_dofs(system):
    inertias = [system.dof("driver", 0, "theta_z"), system.dof("driven", 1, "theta_z")]
    gears = [system.dof("driver", 1, "theta_z"), system.dof("driven", 0, "theta_z")]
    return inertias, gears


def _condensed_frequency(system, mats):
    """Torsional frequency (rad/s) after condensing the massless gear twists."""
    inertias, gears = _two_inertia_dofs(system)
    idx = inertias + gears
    K, M = sub(mats.K, idx), sub(mats.M, idx)
    T = np.vstack([np.eye(2), -np.linalg.solve(K[2:, 2:], K[2:, :2])])
    w2 = frequencies_hz(T.T @ K @ T, T.T @ M @ T) * 2 * np.pi
    assert (w2[0] / w2[1]) ** 2 < 1e-10  # the free train's rigid rotation (w^2 ~ 0)
    return w2[1]


def test_geared_speed_ratio(two_inertia):
    ratios = np.asarray(two_inertia.speed_ratios())
    np.testing.assert_allclose(ratios, [1.0, -RB1 / RB2], rtol=1e-15)
    assert ratios[1] == pytest.approx(-GEAR_N, rel=1e-14)


def test_geared_torsion_flexible_mesh(two_inertia):
    ref = geared_two_inertia_closed_form(J1, J2, K1, K2, GEAR_N, 8e8, RB1)
    # The notes print 1638.657; the formula gives 1638.65751 (the print truncates, see report).
    assert abs(ref - 1638.657) < 1e-3
    w = _condensed_frequency(two_inertia, jr.assemble(two_inertia, 0.0))
    assert w == pytest.approx(ref, rel=1e-9)


def test_geared_torsion_rigid_mesh(two_inertia):
    ref = geared_two_inertia_closed_form(J1, J2, K1, K2, GEAR_N)
    assert round(ref, 3) == pytest.approx(1671.607, abs=1e-9)
    mats = jr.assemble(two_inertia, 0.0)
    # (i) Rigid mesh as a constraint theta_g2 = -(r1/r2) theta_g1 (mesh strain exactly zero).
    inertias, gears = _two_inertia_dofs(two_inertia)
    idx = inertias + gears
    K, M = sub(mats.K, idx), sub(mats.M, idx)
    T = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, -RB1 / RB2]], dtype=float)
    Kc, Mc = T.T @ K @ T, T.T @ M @ T
    Tg = np.vstack([np.eye(2), -Kc[2:, :2] / Kc[2, 2]])
    w = frequencies_hz(Tg.T @ Kc @ Tg, Tg.T @ Mc @ Tg)[1] * 2 * np.pi
    assert w == pytest.approx(ref, rel=1e-9)
    # (ii) Stiff penalty meshes converge to it as 1/k_m, and match the finite-k_m formula.
    errors = []
    for km in (1e10, 1e11, 1e12):
        system = replace_leaf(two_inertia, ".gears[0].stiffness", km)
        w_km = _condensed_frequency(system, jr.assemble(system, 0.0))
        exact_km = geared_two_inertia_closed_form(J1, J2, K1, K2, GEAR_N, km, RB1)
        assert w_km == pytest.approx(exact_km, rel=1e-9)
        errors.append(ref - w_km)
    errors = np.array(errors)
    assert np.all(errors > 0)
    np.testing.assert_allclose(errors[:-1] / errors[1:], 10.0, rtol=3e-3)  # 9.978, 9.998
    assert errors[-1] / ref < 2e-5  # 1.6e-5 at 1e12 N/m


# ============================================================ 7. speed-dependent bearings
def _zero_coefficients(system):
    """Same system, every bearing coefficient (not the speed tables) set to zero."""
    return jax.tree_util.tree_map_with_path(
        lambda p, x: x * 0.0
        if (
            jax.tree_util.keystr(p).startswith(".bearings")
            and not jax.tree_util.keystr(p).endswith("speeds")
        )
        else x,
        system,
    )


def _bearing_part(system, speed):
    """(K, C) of the bearings alone: assembled minus assembled with every coefficient zeroed."""
    full = jr.assemble(system, speed)
    bare = jr.assemble(_zero_coefficients(system), speed)
    return np.asarray(full.K - bare.K), np.asarray(full.C - bare.C)


def _table_at(table, speed):
    return {f: np.interp(speed, table["speeds"], table[f]) for f in table if f != "speeds"}


def _assert_bearing(system, k, c, shaft, node, expected):
    u, v = system.dof(shaft, node, "u"), system.dof(shaft, node, "v")
    got_k = k[np.ix_([u, v], [u, v])]
    got_c = c[np.ix_([u, v], [u, v])]
    want_k = [[expected["kxx"], expected["kxy"]], [expected["kyx"], expected["kyy"]]]
    want_c = [[expected["cxx"], expected["cxy"]], [expected["cyx"], expected["cyy"]]]
    np.testing.assert_allclose(got_k, want_k, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(got_c, want_c, rtol=1e-12, atol=1e-12)


@pytest.fixture(scope="module")
def bearing_parts():
    system = cached_rig()
    return system, {speed: _bearing_part(system, speed) for speed in (50.0, 150.0, 1000.0)}


def test_tabulated_bearing_interpolates_linearly(bearing_parts):
    system, parts = bearing_parts
    k, c = parts[1000.0]
    expected = _table_at(RIG_DRIVER_TABLE, 1000.0)
    assert expected["kxx"] == pytest.approx(1.5e7)  # halfway between 0 and 2000 rad/s
    _assert_bearing(system, k, c, "driver", 0, expected)


def test_driven_bearing_uses_driven_shaft_speed(bearing_parts):
    system, parts = bearing_parts
    for speed in (50.0, 150.0, 1000.0):
        k, c = parts[speed]
        own = RIG_RATIO * speed  # |r| Omega on the counter-rotating driven shaft
        _assert_bearing(system, k, c, "driven", 0, _table_at(RIG_DRIVEN_TABLE, own))
        # Not the table at the driving speed:
        u = system.dof("driven", 0, "u")
        assert (
            abs(k[u, u] - np.interp(speed, RIG_DRIVEN_TABLE["speeds"], RIG_DRIVEN_TABLE["kxx"]))
            > 1e4
        )


def test_clamped_bearing_holds_end_values(bearing_parts):
    system, parts = bearing_parts
    lo = {f: v[0] for f, v in RIG_CLAMPED_TABLE.items() if f != "speeds"}
    hi = {f: v[-1] for f, v in RIG_CLAMPED_TABLE.items() if f != "speeds"}
    mid = _table_at(RIG_CLAMPED_TABLE, 150.0)
    for speed, expected in ((50.0, lo), (150.0, mid), (1000.0, hi)):
        k, c = parts[speed]
        _assert_bearing(system, k, c, "driver", 4, expected)


def test_constant_bearing_unchanged_with_speed(bearing_parts):
    system, parts = bearing_parts
    expected = dict(kxx=2e6, kyy=3e6, kxy=1e4, kyx=-2e4, cxx=50.0, cyy=60.0, cxy=1.0, cyx=2.0)
    for speed in parts:
        _assert_bearing(system, *parts[speed], "driven", 3, expected)


def test_out_of_range_speed_names_the_bearing():
    system = cached_rig()
    # Driving speed 2000 rad/s is inside the driver table (0..6000) but puts the driven shaft at
    # 6927 rad/s, beyond its table (0..6000).
    with pytest.raises(ValueError, match=r"Bearing\(shaft='driven', node=0\)"):
        jr.assemble(system, 2000.0)
    with pytest.raises(ValueError, match=r"Bearing\(shaft='driven', node=0\)"):
        jr.dynamic_stiffness(system, 2000.0, 10.0)
    with pytest.raises(ValueError, match=r"Bearing\(shaft='driver', node=0\)"):
        jr.assemble(system, 6100.0)  # the driver table is checked too (listed first)


def test_gyroscopic_matrix_scales_with_signed_shaft_speed():
    system = cached_rig()
    speed = 700.0
    G = np.asarray(jr.assemble(system, speed).G)
    ratios = np.asarray(system.speed_ratios())
    np.testing.assert_allclose(ratios, [1.0, -RIG_RATIO], rtol=1e-14)
    element = jax.jit(shaft_element)
    for s, shaft in enumerate(system.shafts):
        mat = shaft.material
        expected = np.zeros((5 * shaft.n_nodes,) * 2)
        for e in range(shaft.n_elements):
            _, _, ge = element(
                shaft.lengths[e],
                shaft.outer_diameters[e],
                shaft.inner_diameters[e],
                mat.rho,
                mat.E,
                mat.G,
            )
            expected[5 * e : 5 * e + 10, 5 * e : 5 * e + 10] += np.asarray(ge)
        for d in system.disks:
            if d.shaft == shaft.name:
                expected[5 * d.node : 5 * d.node + 5, 5 * d.node : 5 * d.node + 5] += np.asarray(
                    disk_element(d.mass, d.Ip, d.It)[1]
                )
        idx = np.arange(5 * shaft.n_nodes) + system.dof(shaft.name, 0, 0)
        signed = ratios[s] * speed  # +Omega on the driver, -n Omega on the driven shaft
        np.testing.assert_allclose(
            sub(G, idx), signed * expected, rtol=1e-12, atol=1e-12 * np.abs(signed * expected).max()
        )
    # No gyroscopic coupling between the shafts.
    a = np.arange(system.shaft_nodes("driver") * 5)
    b = a.size + np.arange(system.shaft_nodes("driven") * 5)
    assert np.all(G[np.ix_(a, b)] == 0)


# ============================================================ 8. gradients vs finite differences
GRAD_SPEED, GRAD_FREQ = 1000.0, 700.0
GRAD_MESH_STIFFNESS = 1e7  # a soft mesh, so that the response depends on k_m (~0.1 relative)
PARAMS = {  # name -> (key path of the leaf, index into the leaf or None)
    "k_m": (".gears[0].stiffness", None),
    "d_outer": (".shafts[0].outer_diameters", 1),
    "bearing_table": (".bearings[2].kxx", 2),  # driven table row at 3000 rad/s (own 3463 rad/s)
    "disk_mass": (".disks[1].mass", None),
}
GRAD_OUTPUTS = (
    ("driven", 3, "theta_z"),
    ("driver", 2, "v"),
    ("driven", 0, "u"),
    ("driven", 3, "u"),
)


def _with_params(system, params):
    for name, value in params.items():
        path, index = PARAMS[name]
        if index is None:
            system = replace_leaf(system, path, value)
        else:
            system = replace_leaf(
                system, path, lambda old, v=value, i=index: jnp.asarray(old).at[i].set(v)
            )
    return system


def _nominal(system):
    leaves = {
        jax.tree_util.keystr(p): x for p, x in jax.tree_util.tree_flatten_with_path(system)[0]
    }
    out = {}
    for name, (path, index) in PARAMS.items():
        leaf = np.asarray(leaves[path])
        out[name] = float(leaf if index is None else leaf[index])
    return out


def _amplitudes(system):
    """|Z|^2 at GRAD_OUTPUTS for a unit force (u) and a unit torque on the driven disk, from
    jr.dynamic_stiffness and a dense complex solve."""
    D = jr.dynamic_stiffness(system, GRAD_SPEED, GRAD_FREQ)
    F = jnp.zeros(system.n_dof, dtype=D.dtype)
    F = F.at[system.dof("driven", 3, "u")].set(1.0).at[system.dof("driven", 3, "theta_z")].set(1.0)
    Z = jnp.linalg.solve(D, F)
    return jnp.stack([jnp.abs(Z[system.dof(*o)]) ** 2 for o in GRAD_OUTPUTS])


@pytest.fixture(scope="module")
def gradients():
    """(x0, f, grad f at x0) with f = sum of the squared amplitudes normalised at x0, so that
    every parameter matters; f and its gradient are each compiled once."""
    system = replace_leaf(cached_rig(), ".gears[0].stiffness", GRAD_MESH_STIFFNESS)
    x0 = _nominal(system)
    amplitudes = jax.jit(lambda p: _amplitudes(_with_params(system, p)))
    as_params = lambda x: {k: jnp.asarray(v, dtype=jnp.float64) for k, v in x.items()}  # noqa: E731
    scale = np.asarray(amplitudes(as_params(x0)))
    f = lambda x: float(np.sum(np.asarray(amplitudes(as_params(x))) / scale))  # noqa: E731
    grad = jax.jit(jax.grad(lambda p: jnp.sum(_amplitudes(_with_params(system, p)) / scale)))
    return x0, f, {k: float(v) for k, v in grad(as_params(x0)).items()}


@pytest.mark.parametrize("name", list(PARAMS))
def test_gradient_matches_central_differences(gradients, name):
    """jax.grad through dynamic_stiffness + solve vs central differences
    (helpers.assert_matches_central_difference, a relative step of the parameter): f changes on
    the scale L = 0.1 |x| of each parameter and is evaluated with a relative noise of ~1e-13
    (cond(D) ~ 5e6 x EPS on the solve's backward error; eta = 1e3 EPS)."""
    x0, f, grad = gradients

    def f1(v):
        return f({**x0, name: float(v)})

    x = abs(x0[name])
    fd = assert_matches_central_difference(
        grad[name] * x, f1, x0[name], [x], scale=0.1, noise=1e3 * EPS, label=name
    )[0]
    assert abs(fd) > 0.03 * abs(f(x0))  # a sensitivity worth testing (fd: per relative step)


# ============================================================ 9. no recompilation
def test_new_parameter_values_do_not_recompile():
    system = cached_rig()
    jr.assemble(system, 300.0)
    changed = scale_leaves(scale_leaves(system, ".gears", 1.3), ".shafts[0].outer_diameters", 1.1)
    with assert_no_recompile("assemble_unjitted"):
        m1 = jr.assemble(changed, 450.0)
    assert not np.allclose(np.asarray(m1.K), np.asarray(jr.assemble(system, 450.0).K))
    # dynamic_stiffness (on a cheaper system): new frequency, speed and parameters.
    shaft_system, _ = ss_model("timoshenko", 10)
    jr.dynamic_stiffness(shaft_system, 0.0, 50.0)
    with assert_no_recompile("dynamic_stiffness_unjitted"):
        jr.dynamic_stiffness(scale_leaves(shaft_system, ".shafts[0].material", 1.2), 10.0, 60.0)


def test_rebuilt_system_with_same_shapes_does_not_recompile():
    """A System built again from new values of the same shapes must reuse the compiled code.

    Fails while ``Topology`` (system.py) compares by identity: ``pytree_dataclass`` makes every
    class ``eq=False``, so each new System has a treedef unequal to the last and jit recompiles.
    """
    jr.assemble(cached_rig(), 300.0)  # built by rig() with its defaults
    with assert_no_recompile("assemble_unjitted"):  # jr.assemble must not recompile for new values
        jr.assemble(rig(stiffness=6e8, driver_diameter=0.055), 300.0)


def test_assert_no_recompile_fails_on_a_recompile_and_on_an_unknown_name():
    """The helper behind the no-recompile tests is not vacuous."""

    @jax.jit
    def _probe_fn(x):
        return 2.0 * x

    _probe_fn(jnp.ones(3))
    with assert_no_recompile("_probe_fn"):
        _probe_fn(jnp.asarray(np.full(3, 2.0)))  # new values, same shape: no compile
    with pytest.raises(AssertionError, match="recompiled"):
        with assert_no_recompile("_probe_fn"):
            _probe_fn(jnp.ones(4))  # a new shape compiles again
    with pytest.raises(AssertionError, match="never compiled"):
        with assert_no_recompile("no_such_function"):
            pass
