"""Element matrices: shaft (Timoshenko/Rayleigh/Euler-Bernoulli), disk, bearings, inter-shaft
bearings and the spur gear mesh (seed Eq. A.4), checked alone and where assembly puts them.

DOF order per node: [u, v, theta_x, theta_y, theta_z]; theta_y = du/dz, theta_x = -dv/dz.

Tolerances (tests/helpers.py, "tolerances"): element matrices are closed-form polynomials in
the section and length, so entries and their symmetric partners are a few (<= 4) roundings of
the same expressions: symmetry to 1e-15 (4.5 EPS) of the largest entry; rigid-motion products
``k @ r`` cancel terms of size |k| L, so 1e-12 |k| (n EPS x the length ratio); integrals of
rigid motions (``r^T M r``) are sums of ~20 products: 1e-13 relative. Assembled gear blocks
and bearing tables are sums of a handful of terms: 1e-12 of the largest. Exact equality only
for entries that are exact zeros by construction or copied inputs.
"""

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import (
    RIG_CM,
    RIG_KM,
    RIG_RATIO,
    RIG_RB1,
    RIG_RB2,
    THEORIES,
    cached_rig,
    cowper_solid,
    null_space,
    replace_leaf,
    rigid_body_vectors,
    section,
    ss_model,
    sub,
    subspace_residual,
)

import jaxrotor as jr
from jaxrotor.elements.disk import disk_element
from jaxrotor.elements.gear import gear_mesh_element
from jaxrotor.elements.shaft import section_properties, shaft_element, shear_coefficient

E, NU, RHO = 200e9, 0.3, 7850.0
G = E / (2 * (1 + NU))
LENGTH = 0.25
SECTIONS = {"solid": (0.1, 0.0), "hollow": (0.1, 0.06)}
RIGID = ("u", "v", "rot_x", "rot_y", "twist")


@functools.cache
def _element(theory, sec):
    d_o, d_i = SECTIONS[sec]
    fn = jax.jit(shaft_element, static_argnames=("shear", "rotary_inertia"))
    return tuple(np.asarray(x) for x in fn(LENGTH, d_o, d_i, RHO, E, G, **THEORIES[theory]))


def _rigid_matrix(z):
    vecs = rigid_body_vectors(np.asarray(z))
    return np.stack([vecs[k] for k in RIGID], axis=1)


CASES = [(t, s) for t in THEORIES for s in SECTIONS]


# ============================================================ shaft element
@pytest.mark.parametrize(("theory", "sec"), CASES)
def test_element_symmetry_definiteness_and_rigid_modes(theory, sec):
    m, k, g = _element(theory, sec)
    assert np.abs(m - m.T).max() <= 1e-15 * np.abs(m).max()
    assert np.abs(k - k.T).max() <= 1e-15 * np.abs(k).max()
    assert np.linalg.eigvalsh(m).min() > 1e-6 * np.abs(m).max()  # positive definite
    w = np.linalg.eigvalsh(k)
    assert w.min() > -1e-12 * w.max()  # positive semi-definite
    # Exactly five zero-energy modes, spanned by the rigid motions (theta_y = du/dz convention).
    basis = null_space(k)
    assert basis.shape[1] == 5
    rigid = _rigid_matrix([0.0, LENGTH])
    assert subspace_residual(basis, rigid) < 1e-10
    assert np.abs(k @ rigid).max() < 1e-12 * np.abs(k).max()
    # The wrong slope sign is NOT a rigid motion (so the check above can fail).
    wrong = rigid_body_vectors(np.array([0.0, LENGTH]))["rot_y"] * np.array([1, 1, 1, -1, 1] * 2)
    assert np.linalg.norm(k @ wrong) > 1e-3 * np.abs(k).max()


@pytest.mark.parametrize(("theory", "sec"), CASES)
def test_element_mass_integrates_rigid_motions_exactly(theory, sec):
    """Shape functions reproduce rigid motions, so M gives the exact rigid-body inertia."""
    m, _, g = _element(theory, sec)
    area, inertia, polar = section(*SECTIONS[sec])
    rot = 0.0 if theory == "euler_bernoulli" else RHO * inertia * LENGTH
    r = rigid_body_vectors(np.array([0.0, LENGTH]))
    mass = RHO * area * LENGTH
    expect = {
        ("u", "u"): mass,
        ("v", "v"): mass,
        ("u", "v"): 0.0,
        ("u", "rot_y"): mass * LENGTH / 2,
        ("v", "rot_x"): -mass * LENGTH / 2,
        ("rot_y", "rot_y"): mass * LENGTH**2 / 3 + rot,
        ("rot_x", "rot_x"): mass * LENGTH**2 / 3 + rot,
        ("rot_x", "rot_y"): 0.0,
        ("twist", "twist"): RHO * polar * LENGTH,
        ("u", "twist"): 0.0,
        ("rot_x", "twist"): 0.0,
    }
    for (a, b), want in expect.items():
        assert r[a] @ m @ r[b] == pytest.approx(want, rel=1e-13, abs=1e-13 * mass)
    # Gyroscopic: skew, no torsion, and the rigid rod has I_p = rho J L with the disk's sign.
    assert np.abs(g + g.T).max() == 0.0
    assert np.all(g[4] == 0) and np.all(g[9] == 0) and np.all(g[:, 4] == 0)
    ip = 0.0 if theory == "euler_bernoulli" else RHO * polar * LENGTH
    assert r["rot_x"] @ g @ r["rot_y"] == pytest.approx(ip, rel=1e-13, abs=1e-30)
    disk_g = np.asarray(disk_element(1.0, 1.0, 1.0)[1])
    assert disk_g[2, 3] == 1.0  # same sign convention: M_x = ... + I_p Omega theta_y'


@pytest.mark.parametrize(("theory", "sec"), CASES)
def test_element_cantilever_is_exact(theory, sec):
    """The IIE stiffness is the exact static Timoshenko solution. One cantilever element gives
    u = P L^3/(3EI) + P L/(kappa G A), theta_y = P L^2/(2EI); v, theta_x likewise; twist
    T L/(GJ)."""
    _, k, _ = _element(theory, sec)
    d_o, d_i = SECTIONS[sec]
    area, inertia, polar = section(d_o, d_i)
    m2 = (d_i / d_o) ** 2
    kappa = 6 * (1 + NU) * (1 + m2) ** 2 / ((7 + 6 * NU) * (1 + m2) ** 2 + (20 + 12 * NU) * m2)
    shear = 0.0 if theory != "timoshenko" else LENGTH / (kappa * G * area)
    kf = k[5:, 5:]  # node 0 clamped
    q = np.linalg.solve(kf, np.array([1.0, 2.0, 0.0, 0.0, 3.0]))  # Px, Py, -, -, torque
    bend = LENGTH**3 / (3 * E * inertia)
    np.testing.assert_allclose(
        q,
        [
            bend + shear,
            2 * (bend + shear),
            -2 * LENGTH**2 / (2 * E * inertia),
            LENGTH**2 / (2 * E * inertia),
            3 * LENGTH / (G * polar),
        ],
        rtol=1e-11,
    )


@pytest.mark.parametrize("theory", list(THEORIES))
def test_free_multi_element_shaft_has_five_rigid_modes(theory):
    system, mats = ss_model(theory, 10)
    K = np.asarray(mats.K)
    basis = null_space(K)
    assert basis.shape[1] == 5
    rigid = _rigid_matrix(system.shafts[0].node_positions())
    assert subspace_residual(basis, rigid) < 1e-9
    M = np.asarray(mats.M)
    assert np.linalg.eigvalsh(M).min() > 0
    assert np.abs(M - M.T).max() <= 1e-15 * np.abs(M).max()


def test_section_properties_and_cowper():
    for d_o, d_i in SECTIONS.values():
        a, i, j = (np.asarray(x) for x in section_properties(d_o, d_i))
        np.testing.assert_allclose([a, i, j], section(d_o, d_i), rtol=1e-15)
    a_s, i_s, _ = section(0.1)
    a_h, i_h, _ = section(0.1, 0.06)
    assert a_h == pytest.approx(a_s * (1 - 0.36)) and i_h == pytest.approx(i_s * (1 - 0.6**4))
    kappa = float(shear_coefficient(0.1, 0.0, E, G))
    assert kappa == pytest.approx(0.886363636363636, rel=1e-14)
    assert kappa == pytest.approx(cowper_solid(NU), rel=1e-15)
    # Hollow: Cowper's tube formula, and the thin-walled limit 2(1+nu)/(4+3nu).
    m2 = 0.6**2
    tube = 6 * (1 + NU) * (1 + m2) ** 2 / ((7 + 6 * NU) * (1 + m2) ** 2 + (20 + 12 * NU) * m2)
    assert float(shear_coefficient(0.1, 0.06, E, G)) == pytest.approx(tube, rel=1e-14)
    thin = float(shear_coefficient(0.1, 0.1 * (1 - 1e-9), E, G))
    assert thin == pytest.approx(2 * (1 + NU) / (4 + 3 * NU), rel=1e-8)


# ============================================================ disks (in assembly)
def test_disk_matrices_in_assembly():
    system = cached_rig()
    speed = 500.0
    full = jr.assemble(system, speed)
    bare = jr.assemble(
        jax.tree_util.tree_map_with_path(
            lambda p, x: x * 0.0 if jax.tree_util.keystr(p).startswith(".disks") else x, system
        ),
        speed,
    )
    dM = np.asarray(full.M - bare.M)
    dG = np.asarray(full.G - bare.G)
    ratios = np.asarray(system.speed_ratios())
    expected_M = np.zeros_like(dM)
    expected_G = np.zeros_like(dG)
    for d in system.disks:
        idx = system.node_dofs(d.shaft, d.node)
        m, g = (np.asarray(x) for x in disk_element(d.mass, d.Ip, d.It))
        np.testing.assert_array_equal(m, np.diag([d.mass, d.mass, d.It, d.It, d.Ip]))
        gyro = np.zeros((5, 5))
        gyro[2, 3], gyro[3, 2] = d.Ip, -d.Ip
        np.testing.assert_array_equal(g, gyro)
        expected_M[np.ix_(idx, idx)] += m
        spin = ratios[system.shaft_index(d.shaft)] * speed  # signed: -n Omega on the driven
        expected_G[np.ix_(idx, idx)] += spin * g
    np.testing.assert_allclose(dM, expected_M, rtol=0, atol=1e-12 * np.abs(expected_M).max())
    np.testing.assert_allclose(dG, expected_G, rtol=0, atol=1e-12 * np.abs(expected_G).max())
    u = system.dof("driven", 3, "theta_x")
    assert dG[u, u + 1] == pytest.approx(-RIG_RATIO * speed * 1.5e-3, rel=1e-12)


# ============================================================ bearings (in assembly)
BEARING = dict(
    kxx=1.1e7, kxy=2.2e6, kyx=-3.3e6, kyy=4.4e7, cxx=5.5e3, cxy=6.6e2, cyx=-7.7e2, cyy=8.8e3
)
ISB = dict(kxx=1.2e6, kxy=3.4e5, kyx=-5.6e5, kyy=7.8e6, cxx=11.0, cxy=12.0, cyx=-13.0, cyy=14.0)
ISB_TABLE = dict(
    speeds=[0.0, 100.0, 600.0],
    kxx=[1e6, 2e6, 5e6],
    kyy=[3e6, 3e6, 6e6],
    kxy=[0.0, 1e5, 2e5],
    kyx=[0.0, -1e5, 0.0],
    cxx=[1.0, 2.0, 3.0],
    cyy=[4.0, 5.0, 9.0],
    cxy=[0.0, 0.0, 1.0],
    cyx=[0.0, 0.0, -1.0],
)


@pytest.fixture(scope="module")
def two_spool():
    """Two co-axial shafts coupled only by bearings (b at 1.5 x the driving speed)."""
    a = jr.Shaft("a", lengths=[0.2] * 3, outer_diameters=[0.04] * 3)
    b = jr.Shaft(
        "b",
        lengths=[0.1] * 3,
        outer_diameters=[0.08] * 3,
        inner_diameters=[0.05] * 3,
        speed_ratio=1.5,
    )
    system = jr.System(
        shafts=[a, b],
        bearings=[jr.Bearing("a", 0, **BEARING), jr.Bearing("b", 3, kxx=1e7, kyy=1e7)],
        inter_shaft_bearings=[
            jr.InterShaftBearing("a", 2, "b", 0, **ISB),
            jr.InterShaftBearing("a", 1, "b", 1, **ISB_TABLE),  # relative speed |1 - 1.5|
            jr.InterShaftBearing("a", 3, "b", 2, speed_shaft="b", **ISB_TABLE),
        ],
    )
    speed = 300.0
    zeroed = jax.tree_util.tree_map_with_path(
        lambda p, x: x
        if jax.tree_util.keystr(p).endswith("speeds")
        or not (jax.tree_util.keystr(p).startswith((".bearings", ".inter_shaft_bearings")))
        else 0 * x,
        system,
    )
    full, bare = jr.assemble(system, speed), jr.assemble(zeroed, speed)
    return system, speed, np.asarray(full.K - bare.K), np.asarray(full.C - bare.C)


def _coefficient_matrices(values):
    k = np.array([[values["kxx"], values["kxy"]], [values["kyx"], values["kyy"]]])
    c = np.array([[values["cxx"], values["cxy"]], [values["cyx"], values["cyy"]]])
    return k, c


def test_bearing_coefficients_land_on_u_v(two_spool):
    """f = -K [u, v]: K[u, v] = kxy (x-force from a y-displacement), K[v, u] = kyx."""
    system, _, dK, dC = two_spool
    u, v = system.dof("a", 0, "u"), system.dof("a", 0, "v")
    k, c = _coefficient_matrices(BEARING)
    assert dK[u, v] == BEARING["kxy"] and dK[v, u] == BEARING["kyx"]
    np.testing.assert_array_equal(dK[np.ix_([u, v], [u, v])], k)
    np.testing.assert_array_equal(dC[np.ix_([u, v], [u, v])], c)
    # Nothing on the node's tilts/twist from this bearing.
    node = system.node_dofs("a", 0)
    assert np.all(dK[np.ix_(node[2:], node)] == 0) and np.all(dK[np.ix_(node, node[2:])] == 0)


def test_inter_shaft_bearing_acts_on_relative_motion(two_spool):
    system, speed, dK, dC = two_spool
    idx = [
        system.dof("a", 2, "u"),
        system.dof("a", 2, "v"),
        system.dof("b", 0, "u"),
        system.dof("b", 0, "v"),
    ]
    k, c = _coefficient_matrices(ISB)
    np.testing.assert_array_equal(dK[np.ix_(idx, idx)], np.block([[k, -k], [-k, k]]))
    np.testing.assert_array_equal(dC[np.ix_(idx, idx)], np.block([[c, -c], [-c, c]]))
    # Rigid common translation of both nodes gives no force.
    assert np.all(dK[np.ix_(idx, idx)] @ np.array([1.0, 0, 1.0, 0]) == 0)


@pytest.mark.parametrize(("nodes", "own_speed"), [((1, 1), 0.5 * 300.0), ((3, 2), 1.5 * 300.0)])
def test_inter_shaft_bearing_speed_tables(two_spool, nodes, own_speed):
    """Relative speed |Omega_a - Omega_b| by default; speed_shaft='b' uses |Omega_b|."""
    system, _, dK, dC = two_spool
    idx = [
        system.dof("a", nodes[0], "u"),
        system.dof("a", nodes[0], "v"),
        system.dof("b", nodes[1], "u"),
        system.dof("b", nodes[1], "v"),
    ]
    at = {
        f: np.interp(own_speed, ISB_TABLE["speeds"], ISB_TABLE[f])
        for f in ISB_TABLE
        if f != "speeds"
    }
    k, c = _coefficient_matrices(at)
    got_k, got_c = dK[np.ix_(idx, idx)], dC[np.ix_(idx, idx)]
    np.testing.assert_allclose(got_k, np.block([[k, -k], [-k, k]]), rtol=1e-12, atol=1e-6)
    np.testing.assert_allclose(got_c, np.block([[c, -c], [-c, c]]), rtol=1e-12, atol=1e-12)


# ============================================================ gear mesh (seed Eq. A.4)
def _a4(r1, r2):
    """Seed Eq. (A.4) / k_m on [u1 v1 thX1 thY1 u2 v2 thX2 thY2 thZ1 thZ2]."""
    h = np.array([0, 1, 0, 0, 0, -1, 0, 0, r1, r2], dtype=float)
    a4 = np.zeros((10, 10))
    a4[1, [1, 5, 8, 9]] = [1, -1, r1, r2]
    a4[5, [1, 5, 8, 9]] = [-1, 1, -r1, -r2]
    a4[8, [1, 5, 8, 9]] = [r1, -r1, r1**2, r1 * r2]
    a4[9, [1, 5, 8, 9]] = [r2, -r2, r1 * r2, r2**2]
    np.testing.assert_array_equal(a4, np.outer(h, h))  # the printed matrix is rank one
    return a4


def _mesh_dofs(system):
    a = system.node_dofs("driver", 3)
    b = system.node_dofs("driven", 1)
    return [a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3], a[4], b[4]]


def _rotation(beta):
    """T on the 10 mesh DOFs: (u', v') = R(-beta)(u, v) at both gears, tilts/twists unchanged."""
    c, s = np.cos(beta), np.sin(beta)
    r = np.array([[c, s], [-s, c]])
    t = np.eye(10)
    t[0:2, 0:2] = r
    t[4:6, 4:6] = r
    return t


def _mesh_part(system, field, matrix):
    """Mesh contribution to K (field 'stiffness') or C ('damping'): linear in the coefficient,
    so it is assembled(2 x coefficient) - assembled(coefficient)."""
    path = f".gears[0].{field}"
    doubled = replace_leaf(system, path, lambda x: 2 * x)
    return np.asarray(
        getattr(jr.assemble(doubled, 0.0), matrix) - getattr(jr.assemble(system, 0.0), matrix)
    )


def _with_angles(system, alpha, gamma):
    system = replace_leaf(system, ".gears[0].pressure_angle", alpha)
    return replace_leaf(system, ".gears[0].center_angle", gamma)


def test_mesh_kernel_is_A4_in_pressure_line_frame():
    alpha = np.deg2rad(20.0)
    k, c = (
        np.asarray(x)
        for x in gear_mesh_element(RIG_RB1, RIG_RB2, alpha, alpha, RIG_KM, RIG_CM, 1.0)
    )
    order = [0, 1, 4, 5, 8, 9]  # kernel DOFs [u1 v1 u2 v2 thZ1 thZ2] inside the A.4 order
    a4 = _a4(RIG_RB1, RIG_RB2)[np.ix_(order, order)]
    np.testing.assert_allclose(k, RIG_KM * a4, rtol=0, atol=1e-12 * RIG_KM)
    np.testing.assert_allclose(c, RIG_CM * a4, rtol=0, atol=1e-12 * RIG_CM)


def test_assembled_mesh_equals_A4_when_psi_is_90_deg():
    alpha = np.deg2rad(20.0)
    system = _with_angles(cached_rig(), alpha, alpha)  # psi = gamma + (90 - alpha) = 90 deg
    dK = _mesh_part(system, "stiffness", "K")
    idx = _mesh_dofs(system)
    np.testing.assert_allclose(
        sub(dK, idx), RIG_KM * _a4(RIG_RB1, RIG_RB2), rtol=0, atol=1e-12 * RIG_KM
    )
    rest = dK.copy()
    rest[np.ix_(idx, idx)] = 0.0
    assert np.abs(rest).max() <= 1e-12 * RIG_KM  # nothing outside the 10 x 10 block


@pytest.mark.parametrize("alpha_deg", [20.0, 25.0])
@pytest.mark.parametrize("gamma_deg", [0.0, 37.0, 90.0, 200.0])
def test_assembled_mesh_is_rotated_A4(alpha_deg, gamma_deg):
    alpha, gamma = np.deg2rad(alpha_deg), np.deg2rad(gamma_deg)
    system = _with_angles(cached_rig(), alpha, gamma)
    psi = gamma + (np.pi / 2 - alpha)  # +Z driver: s = +1
    t = _rotation(psi - np.pi / 2)
    want = t.T @ (RIG_KM * _a4(RIG_RB1, RIG_RB2)) @ t
    got = sub(_mesh_part(system, "stiffness", "K"), _mesh_dofs(system))
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * RIG_KM)
    # Mesh damping enters C with the same h h^T.
    got_c = sub(_mesh_part(system, "damping", "C"), _mesh_dofs(system))
    np.testing.assert_allclose(got_c, RIG_CM / RIG_KM * want, rtol=0, atol=1e-12 * RIG_CM)


@pytest.mark.parametrize("gamma_deg", [90.0, 160.0, 270.0])
def test_flank_flips_with_a_minus_z_driver(gamma_deg):
    alpha, gamma = np.deg2rad(20.0), np.deg2rad(gamma_deg)
    reversed_rig = cached_rig(-1.0)
    np.testing.assert_allclose(
        np.asarray(reversed_rig.speed_ratios()), [-1.0, RIG_RATIO], rtol=1e-14
    )
    system = _with_angles(reversed_rig, alpha, gamma)
    psi = gamma - (np.pi / 2 - alpha)  # s = -1
    c, s_ = np.cos(psi), np.sin(psi)
    h = np.array([c, s_, 0, 0, -c, -s_, 0, 0, -RIG_RB1, -RIG_RB2])
    got = sub(_mesh_part(system, "stiffness", "K"), _mesh_dofs(system))
    np.testing.assert_allclose(got, RIG_KM * np.outer(h, h), rtol=0, atol=1e-12 * RIG_KM)
    got_c = sub(_mesh_part(system, "damping", "C"), _mesh_dofs(system))
    np.testing.assert_allclose(got_c, RIG_CM * np.outer(h, h), rtol=0, atol=1e-12 * RIG_CM)
    # The +Z driver at the same angles loads the other flank: a different line of action.
    plus = sub(
        _mesh_part(_with_angles(cached_rig(), alpha, gamma), "stiffness", "K"), _mesh_dofs(system)
    )
    assert np.abs(plus - got).max() > 0.1 * RIG_KM


def test_minus_z_driver_at_psi_90_flips_lateral_torsional_coupling():
    alpha = np.deg2rad(20.0)
    system = _with_angles(cached_rig(-1.0), alpha, np.pi - alpha)  # psi = 90 deg with s = -1
    got = sub(_mesh_part(system, "stiffness", "K"), _mesh_dofs(system))
    flip = np.diag([1.0] * 8 + [-1.0, -1.0])
    np.testing.assert_allclose(
        got, RIG_KM * flip @ _a4(RIG_RB1, RIG_RB2) @ flip, rtol=0, atol=1e-12 * RIG_KM
    )


def test_rigid_mesh_kinematics_is_counter_rotation():
    """h . q = 0 for equal and opposite base-circle arcs: r_b1 theta_z1 = -r_b2 theta_z2."""
    k, _ = (
        np.asarray(x)
        for x in gear_mesh_element(RIG_RB1, RIG_RB2, 0.35, 1.0, RIG_KM, 0.0, jnp.float64(1.0))
    )
    q = np.array([0, 0, 0, 0, 1.0, -RIG_RB1 / RIG_RB2])
    assert np.abs(k @ q).max() < 1e-12 * RIG_KM
    assert np.abs(k @ np.array([0, 0, 0, 0, 1.0, 1.0])).max() > 0.01 * RIG_KM
