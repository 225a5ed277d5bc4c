"""The turbo-chiller example (seed paper section 4, Tables 1-2; physics notes section 1).

Model facts against the notes' derived numbers (masses, node positions, speed ratio, API test
unbalances), the placement of every component, and the first torsional natural frequency against
the reported 9621 cpm. The two torsional solves dominate the runtime (~20 s of compilation).

Tolerances: model facts are compared with the notes' printed numbers by rounding to the printed
digits (exact), or at half a unit of the last printed digit; derived geometry (base radii, the
speed ratio 142/41) is a few correctly rounded operations (1e-14); the first torsional
frequencies are regression values of ``build()`` (rel 1e-6: they guard the model definition; the
eigen-solve's rounding, ~n EPS sigma / w^2 for the shift-invert solve, is many orders below).
"""

import math

import numpy as np
import pytest

import jaxrotor as jr
from jaxrotor import units
from jaxrotor.examples import turbo_chiller as tc

TARGET_HZ = units.rad_s_to_hz(units.rpm_to_rad_s(tc.FIRST_TORSIONAL_CPM))  # 160.35 Hz
#: Regression values (Hz) of the default build(), see the module docstring.
FIXED_HZ = 163.72125471085363
COUPLED_HZ = 157.30607027012178
#: Band around the paper's value: the unknowns (k_m 2e8-2e9 N/m, alpha 20-25 deg, gamma, and the
#: bull gear's axial position between nodes 18 and 19, which alone spans -7.5 % .. +2.1 %) move
#: the frequency by several per cent, and API 684 accepts 5 % between model and test.
BAND = 0.05


@pytest.fixture(scope="module")
def model():
    return tc.build()


def _mass_kg(shaft) -> float:
    d_o, d_i = np.asarray(shaft.outer_diameters), np.asarray(shaft.inner_diameters)
    area = math.pi / 4 * (d_o**2 - d_i**2)
    return float(np.sum(np.asarray(shaft.material.rho) * area * np.asarray(shaft.lengths)))


# ----------------------------------------------------------------------------- geometry
def test_table1_data_and_shafts(model):
    assert len(tc.DRIVER_LENGTHS_MM) == len(tc.DRIVER_DIAMETERS_MM) == 19
    assert len(tc.DRIVEN_LENGTHS_MM) == len(tc.DRIVEN_DIAMETERS_MM) == 15
    driver, driven = model.system.shafts
    assert (driver.name, driver.n_elements, driven.name, driven.n_elements) == (
        "driver",
        19,
        "driven",
        15,
    )
    assert (float(tc.MATERIAL.rho), float(tc.MATERIAL.E), float(tc.MATERIAL.G)) == (
        7833.0,
        200e9,
        79.3e9,
    )
    for sh, lengths, diam in (
        (driver, tc.DRIVER_LENGTHS_MM, tc.DRIVER_DIAMETERS_MM),
        (driven, tc.DRIVEN_LENGTHS_MM, tc.DRIVEN_DIAMETERS_MM),
    ):
        np.testing.assert_array_equal(sh.lengths, units.mm_to_m(list(lengths)))
        np.testing.assert_array_equal(sh.outer_diameters, units.mm_to_m(list(diam)))
        np.testing.assert_array_equal(sh.inner_diameters, 0.0)  # solid sections
        assert sh.shear and sh.rotary_inertia


def test_node_positions_match_notes(model):
    # physics notes 1.2 (1-based nodes there; the same list, 0-based here)
    driver_mm = [
        0,
        50,
        85,
        195,
        305,
        415,
        459,
        504,
        548,
        561,
        586,
        641,
        691,
        746,
        796,
        834,
        873,
        904.6,
        937.6,
        962.6,
    ]
    driven_mm = [
        0,
        34.3,
        74.3,
        99.3,
        124.3,
        161.3,
        198.9,
        235.9,
        259.3,
        284.5,
        305.8,
        325.9,
        346.0,
        359.9,
        388.3,
        415.5,
    ]
    driver, driven = model.system.shafts
    np.testing.assert_allclose(units.m_to_mm(driver.node_positions()), driver_mm, atol=1e-9)
    np.testing.assert_allclose(units.m_to_mm(driven.node_positions()), driven_mm, atol=1e-9)


def test_masses_match_notes(model):
    driver, driven = model.system.shafts
    assert round(_mass_kg(driver), 2) == 62.73
    assert round(_mass_kg(driven), 2) == 11.56
    lumps = {"driver": 0.0, "driven": 0.0}
    for d in model.system.disks:
        lumps[d.shaft] += float(d.mass)
    assert round(_mass_kg(driver) + lumps["driver"], 2) == 308.35
    assert round(_mass_kg(driven) + lumps["driven"], 2) == 18.37


def test_api_test_unbalances_reproduce_paper(model):
    """Notes section 0: U = 2 x 6350 W/N (g mm, W kg, N rpm) gives the paper's U_I and
    U_M1 - U_M2 from the total rotor weights (shaft + lumps)."""
    driver, driven = model.system.shafts
    w = {
        s.name: _mass_kg(s) + sum(float(d.mass) for d in model.system.disks if d.shaft == s.name)
        for s in (driver, driven)
    }
    u_driven = 2 * 6350 * w["driven"] / tc.DRIVEN_RATED_SPEED_RPM
    u_driver = 2 * 6350 * w["driver"] / tc.RATED_SPEED_RPM
    u = tc.TEST_UNBALANCES_G_MM
    assert u_driven == pytest.approx(u["U_I"], abs=0.01)  # 19.70 vs 19.7
    assert u_driver == pytest.approx(u["U_M1"] - u["U_M2"], abs=0.6)  # 1145.0 vs 1145.5
    # ... and the model carries them where the assumptions say
    ub = {(x.shaft, x.node): x for x in model.unbalances}
    m1 = ub[("driver", tc.MOTOR_UNBALANCE_NODE)]
    m2 = ub[("driver", tc.BULL_GEAR_NODE)]
    ui = ub[("driven", tc.IMPELLER_NODE)]
    assert float(units.kgm_to_gmm(m1.magnitude)) == pytest.approx(2018.5, rel=1e-15)
    assert float(units.kgm_to_gmm(m2.magnitude)) == pytest.approx(873.0, rel=1e-15)
    assert float(units.kgm_to_gmm(ui.magnitude)) == pytest.approx(19.7, rel=1e-15)
    assert float(m1.angle) == 0.0 and float(ui.angle) == 0.0  # U_I in phase with U_M1
    assert float(m2.angle) == pytest.approx(math.pi, rel=1e-15)  # U_M2 180 deg from U_M1


# ----------------------------------------------------------------------------- components
def test_lumps_bearings_and_probes(model):
    s = model.system
    disks = {(d.shaft, d.node): d for d in s.disks}
    assert len(s.disks) == 9
    for name, lump in {**tc.DRIVER_LUMPS, **tc.DRIVEN_LUMPS}.items():
        shaft = "driver" if name in tc.DRIVER_LUMPS else "driven"
        node = (tc.DRIVER_LUMP_NODES if shaft == "driver" else tc.DRIVEN_LUMP_NODES)[name]
        d = disks[(shaft, node)]
        assert (float(d.mass), float(d.Ip), float(d.It)) == tuple(lump)
    g1 = disks[("driver", tc.BULL_GEAR_NODE)]
    assert (float(g1.mass), float(g1.Ip), float(g1.It)) == tuple(tc.BULL_GEAR)
    # motor core over the three 110 mm elements, 1/6 1/3 1/3 1/6
    core = [tc.DRIVER_LUMPS[k].mass for k in ("D1", "D2", "D3", "D4")]
    np.testing.assert_allclose(np.array(core) / sum(core), [1 / 6, 1 / 3, 1 / 3, 1 / 6], atol=2e-4)
    assert [tc.DRIVER_LENGTHS_MM[i] for i in (2, 3, 4)] == [110.0] * 3
    assert len(s.bearings) == 4
    for b, (name, coeffs) in zip(s.bearings, tc.TABLE2_BEARINGS.items(), strict=True):
        assert (b.shaft, b.node) == tc.BEARING_NODES[name]
        assert b.speeds is None  # constant coefficients (speed tables not given)
        assert tuple(float(getattr(b, k)) for k in coeffs._fields) == tuple(coeffs)
    assert tc.TABLE2_BEARINGS["B1"].kyx == -0.198e9  # the printed sign is kept
    probes = {p.name: (p.shaft, p.node) for p in model.probes}
    assert probes == {
        "motor rotor": ("driver", 4),
        "motor side bearing": ("driver", 1),
        "bull gear side bearing": ("driver", 15),
        "bull gear": ("driver", 18),
        "pinion side bearing": ("driven", 1),
        "impeller side bearing": ("driven", 5),
        "impeller": ("driven", 13),
    }


def test_gear_and_speeds(model):
    s = model.system
    (g,) = s.gears
    assert (g.driving_shaft, g.driving_node, g.driven_shaft, g.driven_node) == (
        "driver",
        18,
        "driven",
        3,
    )
    alpha = units.deg_to_rad(20.0)
    assert float(g.pressure_angle) == alpha
    assert float(g.center_angle) == units.deg_to_rad(90.0)
    assert (float(g.stiffness), float(g.damping)) == (8e8, 0.0)
    r_b2 = float(units.m_to_mm(g.driven_base_radius))
    r_b1 = float(units.m_to_mm(g.driving_base_radius))
    assert r_b2 == pytest.approx(55.45 * math.cos(alpha), rel=1e-14)  # 52.106 mm
    assert r_b1 == pytest.approx(142 / 41 * 55.45 * math.cos(alpha), rel=1e-14)  # 180.465 mm
    ratios = np.asarray(s.speed_ratios())
    assert ratios[0] == 1.0
    assert ratios[1] == pytest.approx(-142 / 41, rel=1e-14)  # counter-rotation
    assert s.topology.spin == (1, -1)
    assert model.rated_speed == units.rpm_to_rad_s(3420.0)
    driven_rpm = float(units.rad_s_to_rpm(model.rated_speed * abs(ratios[1])))
    assert driven_rpm == pytest.approx(3420.0 * 142 / 41, rel=1e-14)  # 11844.88 rpm
    assert driven_rpm == pytest.approx(11845.0, abs=0.13)  # the paper's 11845 rpm
    assert model.speed_range == (units.rpm_to_rad_s(300.0), units.rpm_to_rad_s(4000.0))


def test_build_options_and_assumptions(model):
    assert model.assumptions == tc.ASSUMPTIONS
    text = " ".join(model.assumptions)
    for phrase in (
        "0-based",
        "constant over speed",
        "as printed",
        "142/41",
        "alpha = 20",
        "k_m = 8e+08",
        "gamma = 90",
        "U_M1",
        "in phase",
        "300-4000 rpm",
    ):
        assert phrase in text, phrase
    m19 = tc.build(bull_gear_node=19, mesh_damping=100.0, center_angle=0.0)
    assert {(d.shaft, d.node) for d in m19.system.disks} >= {("driver", 19)}
    assert ("driver", 18) not in {(d.shaft, d.node) for d in m19.system.disks}
    assert m19.probe("bull gear").node == 19
    assert {u.node for u in m19.unbalances if u.shaft == "driver"} == {4, 19}
    assert float(m19.system.gears[0].damping) == 100.0
    m_b = tc.build(bearings={"B1": {"kxx": 1e8}})
    assert float(m_b.system.bearings[0].kxx) == 1e8
    assert float(m_b.system.bearings[0].kyy) == tc.TABLE2_BEARINGS["B1"].kyy
    with pytest.raises(ValueError, match="bull_gear_node=20"):
        tc.build(bull_gear_node=20)
    with pytest.raises(ValueError, match="B5"):
        tc.build(bearings={"B5": {}})


# ----------------------------------------------------------------------------- torsion
def test_first_torsional_frequency(model):
    fixed = units.rad_s_to_hz(jr.torsional_frequencies(model.system, lateral="fixed"))
    coupled = units.rad_s_to_hz(jr.torsional_frequencies(model.system, lateral="coupled"))
    assert TARGET_HZ == pytest.approx(160.35, rel=1e-12)
    # regression (the values quoted in the module docstring)
    assert fixed[0] == pytest.approx(FIXED_HZ, rel=1e-6)
    assert coupled[0] == pytest.approx(COUPLED_HZ, rel=1e-6)
    # within the justified band of the reported 9621 cpm
    assert abs(fixed[0] / TARGET_HZ - 1) < BAND
    assert abs(coupled[0] / TARGET_HZ - 1) < BAND
    # the target lies between the fixed-centre and the coupled (free-centre) model
    assert coupled[0] < TARGET_HZ < fixed[0]
    # the second torsional mode (impeller against pinion) is far above the first
    assert fixed[1] > 2.5 * fixed[0] and coupled[1] > 2.5 * coupled[0]
