"""ROSS import (``jaxrotor.io.ross``) against ROSS 2.3.0 itself.

Two groups:

* Without ROSS: the committed fixture ``tests/data/ross_rotor_example.toml`` (written by
  ``ross.rotor_example().save(...)``, ROSS 2.3.0) against numbers ROSS 2.3.0 computed for that
  rotor, and every mapping rule and error on small edits of that file.
* With ROSS (``pytest.importorskip("ross")``): ``from_ross`` on ``rs.rotor_example()`` and
  ``rs.compressor_example()``: assembled matrices, eigenvalues (ROSS ``wn = |lambda|``,
  ``wd = Im lambda``) and unbalance responses, and the TOML path against the object path; on
  the geared ``ross.multi_rotor.two_shaft_rotor_example()``: the gear mapping, the matrices
  (after ROSS's twist sign), the files of tests/test_ross_gears.py against the object; and
  ``to_ross`` round trips (single shaft and geared).

ROSS eigenvalues come from ``Rotor._eigen(speed, sparse=False)``, which is exactly what
``Rotor.run_modal(speed, sparse=False)`` computes before wrapping them in ``ModalResults``
(``wn``, ``wd`` are ``abs``/``imag`` of its output); ``ModalResults`` also computes mode-shape
orbits with numba kernels that compile for 25-45 s on first use, which would dominate this
file's run time. The dense solver is used because ROSS's default ARPACK one (``sparse=True``)
is only accurate to ~1e-9 on the compressor.

Tolerances, from the formulation differences (measured values in brackets):

* Cylindrical elements: ROSS's closed-form Timoshenko matrices and jaxrotor's equal to rounding
  (5e-16 on ``rotor_example``), the same Cowper shear coefficient. So the differences are the
  rounding of two eigen-solvers (ROSS: ``scipy.linalg.eig`` of ``M^-1``-scaled state matrix;
  jaxrotor: Cholesky-scaled) -> rtol 1e-10 [rotor_example 2e-12, compressor 1.8e-12]; the
  responses solve the same complex systems -> 1e-10 [8e-15] and 1e-9 [1.7e-12].
* ROSS's bearing interpolation (a smoothing spline that misses the table rows by ~1 N/m) is
  imported with ``interpolation="ross"`` (the default): ROSS's values at the rows, and the
  not-a-knot spline through them, which is ROSS's spline (its knots are table speeds): the
  coefficients equal ROSS's curves inside the tables to the spline solve's rounding
  (``test_compressor_bearing_curves_are_ross``), so the exact checks use ROSS unpatched.
* ``compressor_example`` has 36 layered sections (1-psi mass-only sleeves), which need
  ``layers="lump"``: the lumped model is checked exactly against a ROSS twin with the same lumps,
  and its approximation error against the original: eigenvalues [4.2e-3] -> 1e-2; response
  amplitudes |x|, |y| [1.0e-3] -> 5e-3, complex response [2.9e-3 of the largest] -> 1e-2.
* ``shear_method_calc="hutchinson"``: with jaxrotor's ``shear_coefficient`` monkeypatched to
  ROSS's formula the matrices match ROSS's to 1e-14 [eigenvalues 6e-12]: the coefficient is the
  only difference. Cowper's instead (``shear_coefficient="cowper"``) moves them [1.5e-3].
* ``tapered="mean"``: the error is first order in the taper [7.5e-3 for 0.05 -> 0.06 m] -> 2e-2.
"""

from __future__ import annotations

import copy
import json
import tomllib
from collections import defaultdict
from pathlib import Path

import jax
import numpy as np
import pytest
from helpers import EPS, within

import jaxrotor as jr
import jaxrotor.elements.shaft as jshaft
from jaxrotor.io import to_ross
from jaxrotor.io.ross import RossMesh, from_ross, load_ross_toml

#: Assembled matrices of the two codes, entry by entry: each entry is a sum of <= 3 element
#: contributions of ~10 correctly rounded operations (closed-form element formulas), rounded
#: independently in jaxrotor and in ROSS: <= 2 x 3 x 10 EPS/2 = 30 EPS of the largest entry;
#: 64 EPS (1.4e-14) allows for the assembly's own sums.
MATRIX_EPS = 64 * EPS

FIXTURE = Path(__file__).parent / "data" / "ross_rotor_example.toml"
COEFFS = ("kxx", "kxy", "kyx", "kyy", "cxx", "cxy", "cyx", "cyy")

# ROSS 2.3.0, rs.rotor_example(): damped natural frequencies wd (rad/s) from the dense
# ``rotor._eigen(speed, sparse=False)`` (= ``run_modal(speed, sparse=False).wd``), first 6 modes.
ROSS_WD = {
    0.0: [
        91.79655317535598,
        96.28899976977574,
        274.56594512593296,
        296.5004853176348,
        722.8978749493833,
        765.0004291616399,
    ],
    500.0: [
        91.56035074097213,
        96.45663974840694,
        265.40599986985535,
        305.35345475935003,
        658.3465523040207,
        774.3496781551056,
    ],
}
# ROSS 2.3.0: rotor_example().run_unbalance_response(3, 2e-4, 0.5, frequency=[50, 150, 400])
# .forced_resp at node 2, x and y (m, complex).
ROSS_SPEEDS = [50.0, 150.0, 400.0]
ROSS_X2 = [
    8.555224466076933e-07 + 4.673740426990342e-07j,
    -3.9563867292633895e-06 - 2.1613839209815205e-06j,
    -2.37528524319341e-06 - 1.2976242424457732e-06j,
]
ROSS_Y2 = [
    5.278978417133207e-07 - 9.66310517574737e-07j,
    -2.0074094243179617e-06 + 3.6745383036638907e-06j,
    -1.2625504733648982e-06 + 2.31108313953669e-06j,
]


# ============================================================================= helpers
def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return repr(v)


def _dump(data: dict) -> str:
    """A minimal TOML writer for ROSS's layout (scalars, lists, element tables, material)."""
    out = [f"{k} = {_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for key, table in data.items():
        if not isinstance(table, dict):
            continue
        out.append(f"[{json.dumps(key)}]")
        out += [f"{k} = {_value(v)}" for k, v in table.items() if not isinstance(v, dict)]
        for sub, t in table.items():
            if isinstance(t, dict):
                out.append(f"[{json.dumps(key)}.{sub}]")
                out += [f"{k} = {_value(v)}" for k, v in t.items()]
    return "\n".join(out) + "\n"


def _fixture() -> dict:
    with FIXTURE.open("rb") as f:
        return tomllib.load(f)


def _load(tmp_path, data: dict, **kw):
    p = tmp_path / "edited.toml"
    p.write_text(_dump(data))
    return load_ross_toml(p, **kw)


def _same_model(a, b) -> None:
    """Equal Models (the description names the source, so it may differ): bit for bit."""
    la, ta = jax.tree_util.tree_flatten(a.system)
    lb, tb = jax.tree_util.tree_flatten(b.system)
    assert ta == tb
    for x, y in zip(la, lb, strict=True):
        x, y = np.asarray(x), np.asarray(y)
        assert x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes()
    for f in ("name", "unbalances", "probes", "speed_range", "rated_speed", "assumptions"):
        assert getattr(a, f) == getattr(b, f), f


def _nearest_rel(ref: np.ndarray, ours: np.ndarray) -> np.ndarray:
    """For each reference eigenvalue, the relative distance to the nearest of ours."""
    return np.array([np.min(np.abs(ours - e)) / abs(e) for e in ref])


# ============================================================================= without ROSS
def test_fixture_maps_rotor_example():
    model = load_ross_toml(FIXTURE)
    shaft = model.system.shafts[0]
    assert model.name == shaft.name == "rotor"
    np.testing.assert_array_equal(shaft.lengths, [0.25] * 6)
    np.testing.assert_array_equal(shaft.outer_diameters, [0.05] * 6)
    np.testing.assert_array_equal(shaft.inner_diameters, [0.0] * 6)
    assert (float(shaft.material.rho), float(shaft.material.E), float(shaft.material.G)) == (
        7810.0,
        211e9,
        81.2e9,
    )
    assert shaft.shear and shaft.rotary_inertia
    assert [(d.node, float(d.mass), float(d.It), float(d.Ip)) for d in model.system.disks] == [
        (2, 32.58972765304033, 0.17808928257067666, 0.32956362089137037),
        (4, 32.58972765304033, 0.17808928257067666, 0.32956362089137037),
    ]
    b = model.system.bearings
    assert [x.node for x in b] == [0, 6] and all(x.speeds is None and not x.clamp for x in b)
    assert (float(b[0].kxx), float(b[0].kyy), float(b[0].cxx)) == (1e6, 0.8e6, 0.0)
    assert model.unbalances == () and model.assumptions == () and model.speed_range is None
    assert "ROSS 2.3.0" in model.description


@pytest.mark.parametrize("speed", sorted(ROSS_WD))
def test_fixture_natural_frequencies_match_ross(speed):
    modes = jr.modal(load_ross_toml(FIXTURE).system, speed)
    np.testing.assert_allclose(modes.frequencies[:6], ROSS_WD[speed], rtol=1e-10)
    np.testing.assert_allclose(modes.natural_frequencies[:6], ROSS_WD[speed], rtol=1e-10)


def test_fixture_unbalance_response_matches_ross():
    system = load_ross_toml(FIXTURE).system
    resp = jr.unbalance_response(system, [jr.Unbalance("rotor", 3, 2e-4, 0.5)], ROSS_SPEEDS)
    z = np.asarray(resp.complex_amplitudes("rotor", 2))[:, 0]
    np.testing.assert_allclose(z[:, 0], ROSS_X2, rtol=1e-10)
    np.testing.assert_allclose(z[:, 1], ROSS_Y2, rtol=1e-10)


def test_options_are_checked():
    with pytest.raises(ValueError, match="tapered='linear'"):
        load_ross_toml(FIXTURE, tapered="linear")


def test_tapered_element_needs_option(tmp_path):
    data = _fixture()
    data["ShaftElement_Shaft Element 1"]["odr"] = 0.06
    with pytest.raises(ValueError, match=r"Shaft Element 1.*tapered.*tapered='mean'"):
        _load(tmp_path, data)
    model = _load(tmp_path, data, tapered="mean")
    assert float(model.system.shafts[0].outer_diameters[1]) == pytest.approx(0.055, rel=1e-15)
    assert "tapered" in model.assumptions[0]


def test_layered_section_needs_option_and_conserves_mass(tmp_path):
    data = _fixture()
    data["ShaftElement_Shaft Element 2"]["L"] = 0.05
    sleeve = dict(
        data["ShaftElement_Shaft Element 2"], idl=0.05, odl=0.08, idr=0.05, odr=0.08, tag="Sleeve"
    )
    sleeve["material"] = dict(sleeve["material"], name="mass_only", E=6894.75, G_s=6894.75)
    data["ShaftElement_Sleeve"] = sleeve
    with pytest.raises(ValueError, match=r"share n=2.*layers='lump'"):
        _load(tmp_path, data)
    model = _load(tmp_path, data, layers="lump")
    rho, length = 7810.0, 0.05
    m = rho * np.pi * (0.08**2 - 0.05**2) / 4 * length
    inertia = np.pi * (0.08**4 - 0.05**4) / 64
    lumps = model.system.disks[2:]
    assert [d.node for d in lumps] == [2, 3]
    for d in lumps:
        assert float(d.mass) == pytest.approx(m / 2, rel=1e-14)
        assert float(d.Ip) == pytest.approx(rho * inertia * length, rel=1e-14)
        assert float(d.It) == pytest.approx(
            rho * inertia * length / 2 - m * length**2 / 12, rel=1e-14
        )
    assert float(model.system.shafts[0].outer_diameters[2]) == 0.05  # the core stays
    stiff = copy.deepcopy(data)
    stiff["ShaftElement_Sleeve"]["material"].update(E=2e11, G_s=8e10)
    with pytest.raises(ValueError, match="carries .* of the stiffness"):
        _load(tmp_path, stiff, layers="lump")
    thin = copy.deepcopy(data)
    for key in ("ShaftElement_Sleeve", "ShaftElement_Shaft Element 2"):
        thin[key]["L"] = 0.25  # too long to lump
    with pytest.raises(ValueError, match="at most 0.05777 m"):
        _load(tmp_path, thin, layers="lump")


def test_bearing_tables_sorted_and_constant(tmp_path):
    data = _fixture()
    b0 = data["BearingElement_Bearing 0"]
    b0["frequency"] = [300.0, 100.0, 200.0]
    for k in ("kxx", "kyy", "cxx", "cyy"):
        b0[k] = [3.0e6, 1.0e6, 2.0e6] if k[0] == "k" else [30.0, 10.0, 20.0]
    data["BearingElement_Bearing 1"]["frequency"] = [150.0]  # one row: a constant in ROSS too
    model = _load(tmp_path, data)
    b = model.system.bearings
    np.testing.assert_array_equal(b[0].speeds, [100.0, 200.0, 300.0])
    np.testing.assert_array_equal(b[0].kxx, [1e6, 2e6, 3e6])
    np.testing.assert_array_equal(b[0].cyy, [10.0, 20.0, 30.0])
    np.testing.assert_array_equal(b[0].kxy, [0.0, 0.0, 0.0])
    assert b[1].speeds is None and float(b[1].kxx) == 1e6
    # ROSS extrapolates outside the table; jaxrotor refuses unless clamp=True.
    with pytest.raises(ValueError, match="speed table covers 100..300 rad/s"):
        jr.assemble(model.system, 0.0)
    clamped = _load(tmp_path, data, clamp=True)
    assert all(x.clamp for x in clamped.system.bearings)
    assert float(jr.assemble(clamped.system, 0.0).K[0, 0]) > 1e6  # shaft + kxx(100 rad/s)


def test_bearing_mass_and_point_mass(tmp_path):
    data = _fixture()
    data["BearingElement_Bearing 1"].update(mxx=[2.5], myy=[2.5])
    data["PointMass_Point Mass 0"] = {
        "n": 3,
        "m": 4.0,
        "mx": 4.0,
        "my": 4.0,
        "mz": 4.0,
        "tag": "Point Mass 0",
    }
    model = _load(tmp_path, data)
    extra = [(d.node, float(d.mass), float(d.Ip), float(d.It)) for d in model.system.disks[2:]]
    assert sorted(extra) == [(3, 4.0, 0.0, 0.0), (6, 2.5, 0.0, 0.0)]
    data["BearingElement_Bearing 1"].update(myy=[3.0])
    with pytest.raises(ValueError, match="Bearing 1.*bearing mass coefficients"):
        _load(tmp_path, data)


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda d: d["BearingElement_Bearing 0"].update(n_link=7), "n_link=7"),
        (
            lambda d: d.update({"PointMass_Support": {"n": 7, "m": 5.0, "mx": 5.0, "my": 5.0}}),
            "support",
        ),
        (lambda d: d["ShaftElement_Shaft Element 4"].update(axial_force=1e3), "axial_force"),
        (lambda d: d["ShaftElement_Shaft Element 4"].update(beta=1e-5), "beta"),
        (lambda d: d["ShaftElement_Shaft Element 4"].update(gyroscopic=False), "gyroscopic"),
        (
            lambda d: d["ShaftElement_Shaft Element 4"].update(shear_effects=False),
            "shear_effects=False differs",
        ),
        (
            lambda d: d["ShaftElement_Shaft Element 4"].update(shear_method_calc="hutchinson"),
            "shear_coefficient='cowper'",
        ),
        (lambda d: d.pop("ShaftElement_Shaft Element 3"), r"n = \[3\] are missing"),
        (
            lambda d: d.update({"CouplingElement_C0": {"n": 6, "L": 0.1}}),
            "coupling in shaft-element slot n=6 has no shaft element after it",
        ),
        (lambda d: d.update({"MagneticBearingElement_M": {"n": 2}}), "MagneticBearingElement"),
        (lambda d: d["DiskElement_Disk 0"].update(n=9), r"node 9 is outside the shaft"),
        (
            lambda d: d["BearingElement_Bearing 0"].update(
                frequency=[1.0, 2.0], kxx=[1.0, 2.0, 3.0]
            ),
            "kxx has 3 values but the frequency table has 2 rows",
        ),
    ],
)
def test_unrepresentable_input_raises(tmp_path, edit, match):
    data = _fixture()
    edit(data)
    with pytest.raises(ValueError, match=match):
        _load(tmp_path, data)


def test_material_poisson_and_parameters(tmp_path):
    data = _fixture()
    for key, table in data.items():
        if key.startswith("ShaftElement"):
            table["material"] = {"name": "Steel", "rho": 7810.0, "E": 211e9, "Poisson": 0.3}
    data["parameters"] = {"min_w": 10.0, "max_w": 900.0, "rated_w": 500.0}
    model = _load(tmp_path, data, name="ex")
    assert model.name == model.system.shafts[0].name == "ex"
    assert float(model.system.shafts[0].material.G) == 211e9 / 2.6
    assert model.speed_range == (10.0, 900.0) and model.rated_speed == 500.0


def test_hutchinson_option_records_assumption(tmp_path):
    data = _fixture()
    for key, table in data.items():
        if key.startswith("ShaftElement"):
            table["shear_method_calc"] = "hutchinson"
    model = _load(tmp_path, data, shear_coefficient="cowper")
    assert "Cowper" in model.assumptions[0]


# ============================================================================= with ROSS
@pytest.fixture(scope="module")
def rs():
    return pytest.importorskip("ross")


@pytest.fixture(scope="module")
def compressor(rs):
    rotor = rs.compressor_example()
    return rotor, from_ross(rotor, layers="lump")


def _ross_matrices(rotor, speed):
    keep = np.array([i for i in range(rotor.ndof) if i % 6 != 2])  # drop the axial z DOFs
    ix = np.ix_(keep, keep)
    return {
        "M": rotor.M(speed)[ix],
        "K": rotor.K(speed)[ix],
        "C": rotor.C(speed)[ix],
        "G": speed * rotor.G()[ix],
    }


def _ross_eigenvalues(rotor, speed, n):
    """ROSS's lowest n eigenvalues with Im > 0, without its axial (z) modes."""
    lam, vec = rotor._eigen(speed, sparse=False)
    pos = lam.imag > 0
    lam, x = lam[pos], vec[: rotor.ndof, pos]
    axial = (np.abs(x[2::6]) ** 2).sum(0) / (np.abs(x) ** 2).sum(0)
    return lam[axial < 0.5][:n]


def test_rotor_example_matrices_equal_ross(rs):
    rotor = rs.rotor_example()
    model = from_ross(rotor)
    for speed in (0.0, 300.0):
        ours = jr.assemble(model.system, speed)
        for name, ref in _ross_matrices(rotor, speed).items():
            err = np.abs(np.asarray(getattr(ours, name)) - ref).max()
            # each entry sums <= 3 element contributions of ~10 roundings each, in both codes
            within(err, MATRIX_EPS * max(np.abs(ref).max(), 1e-300), f"ross {name}")


@pytest.mark.parametrize("speed", [0.0, 500.0])
def test_rotor_example_modes_match_ross(rs, speed):
    rotor = rs.rotor_example()
    ref = _ross_eigenvalues(rotor, speed, 8)
    modes = jr.modal(from_ross(rotor).system, speed)
    np.testing.assert_allclose(modes.natural_frequencies[:8], np.abs(ref), rtol=1e-10)  # wn
    np.testing.assert_allclose(modes.frequencies[:8], ref.imag, rtol=1e-10)  # wd


def test_rotor_example_unbalance_response_matches_ross(rs):
    rotor = rs.rotor_example()
    speeds = np.array([50.0, 150.0, 400.0, 600.0])
    ref = rotor.run_unbalance_response(3, 2e-4, 0.5, frequency=speeds).forced_resp
    resp = jr.unbalance_response(
        from_ross(rotor).system, [jr.Unbalance("rotor", 3, 2e-4, 0.5)], speeds
    )
    for node in (2, 3, 5):
        z = np.asarray(resp.complex_amplitudes("rotor", node))[:, 0]
        np.testing.assert_allclose(z, ref[6 * node : 6 * node + 2].T, rtol=1e-10)


def test_toml_path_equals_object_path(rs, tmp_path):
    rotor = rs.rotor_example()
    rotor.save(tmp_path / "rotor.toml")
    _same_model(load_ross_toml(tmp_path / "rotor.toml"), from_ross(rotor))
    _same_model(load_ross_toml(FIXTURE), from_ross(rotor))  # the fixture is ROSS's save


def test_compressor_toml_equals_object(rs, compressor):
    # compressor_example() is ROSS's Rotor.load of this shipped file (saved by ROSS 2.0.0).
    path = Path(rs.__file__).parent / "tests" / "data" / "compressor_example.toml"
    _same_model(load_ross_toml(path, layers="lump"), compressor[1])


def test_compressor_needs_layers_option(compressor):
    with pytest.raises(ValueError, match=r"share n=8.*layers='lump'"):
        from_ross(compressor[0])


@pytest.fixture(scope="module")
def compressor_twin(rs, compressor):
    """ROSS model of exactly what layers='lump' builds: core elements + lumped sleeve disks,
    with ROSS's own bearings (and so its bearing curves)."""
    rotor = compressor[0]
    groups = defaultdict(list)
    for el in rotor.shaft_elements:
        groups[el.n].append(el)
    shafts, disks = [], list(rotor.disk_elements)
    for n in sorted(groups):
        core = max(groups[n], key=lambda e: e.material.E * e.Ie)
        shafts.append(core)
        for el in groups[n]:
            if el is core:
                continue
            m = el.material.rho * el.A * el.L
            it = el.material.rho * el.Ie * el.L / 2 - m * el.L**2 / 12
            ip = el.material.rho * el.Ie * el.L
            disks += [rs.DiskElement(n=k, m=m / 2, Id=it, Ip=ip) for k in (n, n + 1)]
    return rs.Rotor(shafts, disks, copy.deepcopy(rotor.bearing_elements))


SPEEDS_C = [628.3185307179587, 837.7580409572781]  # rows of every bearing table (6000, 8000 rpm)


def test_compressor_exact_against_ross_twin(compressor, compressor_twin):
    model, speed = compressor[1], SPEEDS_C[1]
    ours = jr.assemble(model.system, speed)
    for name, ref in _ross_matrices(compressor_twin, speed).items():
        err = np.abs(np.asarray(getattr(ours, name)) - ref).max()
        within(err, MATRIX_EPS * np.abs(ref).max(), f"ross twin {name}")
    ref = _ross_eigenvalues(compressor_twin, speed, 12)
    assert np.max(_nearest_rel(ref, jr.modal(model.system, speed).eigenvalues)) < 1e-10


@pytest.mark.parametrize("speed", SPEEDS_C)
def test_compressor_lumping_error_against_ross(compressor, speed):
    rotor, model = compressor
    ref = _ross_eigenvalues(rotor, speed, 12)
    rel = _nearest_rel(ref, jr.modal(model.system, speed).eigenvalues)
    assert np.max(rel) < 1e-2 and np.median(rel) < 2e-3


def test_compressor_unbalance_response(compressor, compressor_twin):
    rotor, model = compressor
    speeds = np.array([*SPEEDS_C, 1047.1975511965976])
    resp = jr.unbalance_response(model.system, [jr.Unbalance("rotor", 29, 1e-4, 0.0)], speeds)
    twin = compressor_twin.run_unbalance_response(29, 1e-4, 0.0, frequency=speeds).forced_resp
    orig = rotor.run_unbalance_response(29, 1e-4, 0.0, frequency=speeds).forced_resp
    for node in (7, 29, 48):
        z = np.asarray(resp.complex_amplitudes("rotor", node))[:, 0]
        zt, zo = twin[6 * node : 6 * node + 2].T, orig[6 * node : 6 * node + 2].T
        np.testing.assert_allclose(z, zt, rtol=1e-9)
        np.testing.assert_allclose(np.abs(z), np.abs(zo), rtol=5e-3)
        assert np.max(np.abs(z - zo)) < 1e-2 * np.max(np.abs(zo))


@jax.jit
def _spline_values(speeds, table, x):
    """The 8 coefficients (8, len(x)) of a spline table at x, extrapolating outside."""
    from jaxrotor.elements.bearing import interpolate_coefficients, spline_moments

    m = spline_moments(speeds, table)

    def one(w):
        k, c = interpolate_coefficients(speeds, table, w, False, m, extrapolate=True)
        return jax.numpy.concatenate([k.ravel(), c.ravel()])

    return jax.vmap(one)(x).T


def test_compressor_bearing_curves_are_ross(compressor):
    """ROSS's fitted curves (``kxx_interpolated`` ...) against the imported spline tables,
    inside each table and, extrapolated, at 0 rad/s. Error model: the spline's moments solve
    an n x n system (cond ~ 10 for these near-uniform tables) and the evaluation adds ~10
    roundings, each on terms of the size of the coefficient's largest row: 64 EPS of it
    (FITPACK's evaluation of ROSS's B-spline rounds alike); outside the table the weights grow
    as (1 + |t|)^3, t the distance in units of the end segment."""
    rotor, model = compressor
    assert any("ROSS's smoothing spline" in a for a in model.assumptions)
    assert not any("not ROSS's curve" in a for a in model.assumptions)
    for rb, b in zip(rotor.bearing_elements, model.system.bearings, strict=True):
        if b.speeds is None:
            continue
        assert b.interpolation == "spline"
        sp = np.asarray(b.speeds)
        table = np.stack([np.asarray(getattr(b, k)) for k in COEFFS])
        x = np.r_[np.linspace(sp[0], sp[-1], 23), 0.0]
        ours = np.asarray(_spline_values(sp, table, x))
        t = np.r_[np.zeros(23), sp[0] / (sp[1] - sp[0])]
        for i, k in enumerate(COEFFS):
            ref = np.asarray(getattr(rb, f"{k}_interpolated")(x))
            bound = 64 * EPS * np.abs(table[i]).max() * (1 + t) ** 3 + 1e-300
            within(np.abs(ours[i] - ref), bound, f"curve {k}")
    # the numbers: ROSS extrapolates kxx(0) = 1.66e7 N/m, clamping gives 1.14e8
    first = model.system.bearings[0]
    assert float(rotor.bearing_elements[0].kxx_interpolated(0.0)) == pytest.approx(1.66e7, 1e-2)
    assert float(np.asarray(first.kxx)[0]) == pytest.approx(1.14e8, rel=1e-2)


def test_compressor_speeds_outside_tables_raise(compressor):
    # ROSS extrapolates its bearing tables (418.9..1151.9 rad/s) silently at 0 rad/s.
    with pytest.raises(ValueError, match="speed table covers"):
        jr.modal(compressor[1].system, 0.0)


# ============================================================================= geared: MultiRotor
#: ROSS 2.3.0's two-shaft example (``ross.multi_rotor.two_shaft_rotor_example``); its numbers
#: without ROSS are checked in tests/test_ross_gears.py from the files ROSS's rotors were saved
#: to (tests/data/make_ross_two_shaft.py).
NAMES = ["generator", "turbine"]
TWO_SHAFT = [
    Path(__file__).parent / "data" / f"ross_two_shaft_{side}.toml" for side in ("driving", "driven")
]


@pytest.fixture(scope="module")
def two_shaft(rs):
    from ross.multi_rotor import two_shaft_rotor_example

    rotor = two_shaft_rotor_example()
    return rotor, from_ross(rotor, shaft_names=NAMES)


def _keep(rotor) -> np.ndarray:
    return np.array([i for i in range(rotor.ndof) if i % 6 != 2])  # drop the axial z DOFs


def _twist_sign(system: jr.System) -> np.ndarray:
    """ROSS's DOFs from jaxrotor's: theta_z times the shaft's spin (docs/ross.md)."""
    spin = np.asarray(system.topology.spin, dtype=float)[system.topology.dof_shafts()]
    return np.where(system.dof_mask("torsional"), spin, 1.0)


def _ross_train_matrices(rotor, system, speed):
    k = _keep(rotor)
    t = _twist_sign(system)
    flip = np.outer(t, t)
    ix = np.ix_(k, k)
    return {
        "M": rotor.M(speed)[ix] * flip,
        "K": rotor.K(speed)[ix] * flip,
        "C": rotor.C(speed)[ix] * flip,
        "G": speed * rotor.G()[ix] * flip,
    }


def test_multirotor_maps_the_gears(two_shaft):
    rotor, model = two_shaft
    g = model.system.gears[0]
    assert (g.driving_shaft, g.driving_node, g.driven_shaft, g.driven_node) == (
        "generator",
        4,
        "turbine",
        0,
    )
    assert (g.driving_teeth, g.driven_teeth) == (328, 23)
    assert float(g.center_angle) == 0.0 and float(g.stiffness) == 1e8
    assert float(g.pressure_angle) == rotor.mesh.pressure_angle
    assert np.asarray(model.system.speed_ratios())[1] == -rotor.mesh.gear_ratio
    # the gears' mass and inertia are Disks at the gear nodes
    gear_disks = [(d.shaft, d.node, float(d.mass)) for d in model.system.disks]
    assert ("generator", 4, 726.4) in gear_disks and ("turbine", 0, 5.0) in gear_disks
    assert any("twist" in a for a in model.assumptions)


@pytest.mark.parametrize("speed", [0.0, 400.0])
def test_multirotor_matrices_equal_ross(two_shaft, speed):
    rotor, model = two_shaft
    ours = jr.assemble(model.system, speed)
    for name, ref in _ross_train_matrices(rotor, model.system, speed).items():
        err = np.abs(np.asarray(getattr(ours, name)) - ref).max()
        within(err, MATRIX_EPS * max(np.abs(ref).max(), 1e-300), f"two-shaft {name}")


def test_multirotor_files_equal_the_object(two_shaft):
    """The committed files (ROSS's saves of the example's rotors) and the RossMesh it was built
    with give the object path's model, bit for bit."""
    rotor, model = two_shaft
    mesh = RossMesh(0, 1, (4, 0), rotor.mesh.stiffness, rotor.orientation_angle)
    _same_model_system(load_ross_toml(TWO_SHAFT, meshes=[mesh], shaft_names=NAMES), model)


def _same_model_system(a, b) -> None:
    la, ta = jax.tree_util.tree_flatten(a.system)
    lb, tb = jax.tree_util.tree_flatten(b.system)
    assert ta == tb
    for x, y in zip(la, lb, strict=True):
        assert np.asarray(x).tobytes() == np.asarray(y).tobytes()


def test_multirotor_round_trip_through_ross(two_shaft):
    _, model = two_shaft
    back = from_ross(to_ross(model), shaft_names=NAMES)
    # the gear's base radius travels as ROSS's base_diameter and comes back as ROSS's
    # pitch_diameter/2 cos(alpha): 3 roundings, 2 EPS relative
    g0, g1 = model.system.gears[0], back.system.gears[0]
    for f in ("driving_base_radius", "driven_base_radius"):
        within(abs(float(getattr(g1, f)) / float(getattr(g0, f)) - 1), 2 * EPS, f)
    for speed in (0.0, 400.0):
        a, b = jr.assemble(model.system, speed), jr.assemble(back.system, speed)
        for f in ("M", "K", "C", "G"):
            x, y = np.asarray(getattr(a, f)), np.asarray(getattr(b, f))
            within(np.abs(x - y).max(), 4 * EPS * max(np.abs(x).max(), 1e-300), f"trip {f}")
    np.testing.assert_array_equal(
        np.asarray(model.system.speed_ratios()), np.asarray(back.system.speed_ratios())
    )


def test_three_shaft_train_through_ross(two_shaft):
    """A chain generator -> turbine -> pump exported as ROSS's nested
    ``MultiRotor(generator, MultiRotor(turbine, pump))``: ROSS's own matrices of it equal ours
    (after the twist sign: the turbine counter-rotates, the pump co-rotates), which checks the
    line of action of a mesh driven by a shaft turning about -Z; and it imports back."""
    _, model = two_shaft
    s = model.system
    pump = jr.Shaft(
        "pump", lengths=[0.2] * 3, outer_diameters=[0.08] * 3, material=s.shafts[1].material
    )
    mesh = jr.GearMesh(
        driving_shaft="turbine",
        driving_node=2,
        driven_shaft="pump",
        driven_node=0,
        driving_base_radius=0.03567,
        driven_base_radius=0.07134,
        stiffness=5e7,
        pressure_angle=s.gears[0].pressure_angle,
        center_angle=0.3,
        driving_teeth=23,
        driven_teeth=46,
    )
    system = jr.System(
        shafts=[*s.shafts, pump],
        disks=[*s.disks, jr.Disk("pump", 0, mass=3.0, Ip=0.01, It=0.005)],
        bearings=[
            *s.bearings,
            *(jr.Bearing("pump", n, kxx=2e7, kyy=3e7, cxx=1e3, cyy=1e3) for n in (1, 3)),
        ],
        gears=[s.gears[0], mesh],
    )
    rotor = to_ross(system)
    assert type(rotor.rotors["driven"]).__name__ == "MultiRotor"
    back = from_ross(rotor, shaft_names=[*NAMES, "pump"])
    np.testing.assert_array_equal(
        np.asarray(system.speed_ratios()), np.asarray(back.system.speed_ratios())
    )
    for speed in (0.0, 300.0):
        ours, again = jr.assemble(system, speed), jr.assemble(back.system, speed)
        for name, ref in _ross_train_matrices(rotor, system, speed).items():
            x = np.asarray(getattr(ours, name))
            scale = max(np.abs(ref).max(), 1e-300)
            within(np.abs(x - ref).max(), MATRIX_EPS * scale, f"three-shaft {name}")
            y = np.asarray(getattr(again, name))
            within(np.abs(x - y).max(), 4 * EPS * scale, f"three-shaft trip {name}")


COUPLED = Path(__file__).parent / "data" / "ross_coupling.toml"


def test_coupling_object_equals_file_and_round_trips(rs):
    """ROSS's rotor with a ``CouplingElement`` (tests/data/make_ross_coupling.py), loaded by
    ROSS from its file: ``from_ross`` of the object is ``load_ross_toml`` of the file bit for
    bit; ``to_ross`` gives ROSS's rotor back (its matrices equal the file's, stored in
    tests/data/ross_coupling.json, to ``MATRIX_EPS``), and that imports back exactly."""
    rotor = rs.Rotor.load(COUPLED)
    model = load_ross_toml(COUPLED)
    _same_model_system(from_ross(rotor), model)
    again = to_ross(model)
    assert [type(e).__name__ for e in again.shaft_elements].count("CouplingElement") == 1
    ref = json.loads((Path(__file__).parent / "data" / "ross_coupling.json").read_text())
    for name, m in _ross_matrices(again, ref["speed"]).items():
        m0 = np.array(ref["matrices"][name])
        within(np.abs(m - m0).max(), MATRIX_EPS * max(np.abs(m0).max(), 1e-300), name)
    _same_model_system(from_ross(again), model)


def test_coupled_geared_train_through_ross(rs):
    """motor = coupling = bull gear shaft (``motor_1``) -> pinion: exported as
    ``MultiRotor(motor and bull gear shaft in one ROSS rotor, pinion)`` (the mesh's node
    numbered on past the coupling), ROSS's own matrices of it equal ours after the twist sign,
    and it imports back to rounding (the gear radii travel as ROSS's diameters: 4 EPS as in
    test_multirotor_round_trip_through_ross)."""
    steel = jr.Material(rho=7800.0, E=2.07e11, G=7.95e10)
    shafts = [
        jr.Shaft(n, lengths=[0.2] * 2, outer_diameters=[d] * 2, material=steel)
        # named as the import names them, so both systems share one compiled assembly
        for n, d in (("motor", 0.08), ("motor_1", 0.1), ("pinion", 0.05))
    ]
    mesh = jr.GearMesh(
        driving_shaft="motor_1",
        driving_node=1,
        driven_shaft="pinion",
        driven_node=1,
        driving_base_radius=0.3 * np.cos(np.radians(20.0)),
        driven_base_radius=0.05 * np.cos(np.radians(20.0)),
        stiffness=2e8,
        center_angle=0.4,
        driving_teeth=120,
        driven_teeth=20,
    )
    hub = dict(mass_a=5.0, Ip_a=0.03, It_a=0.02, mass_b=5.0, Ip_b=0.03, It_b=0.02)
    system = jr.System(
        shafts=shafts,
        disks=[jr.Disk("motor_1", 1, 40.0, 1.8, 0.9), jr.Disk("pinion", 1, 2.0, 3e-3, 2e-3)],
        bearings=[
            jr.Bearing(s, n, kxx=1e8, kyy=8e7, cxx=1e3, cyy=1e3)
            for s in ("motor", "motor_1", "pinion")
            for n in (0, 2)
        ],
        gears=[mesh],
        elements=[jr.Coupling("motor", 2, "motor_1", 0, kt_x=1e7, kt_y=1e7, kr_z=3e5, **hub)],
    )
    rotor = to_ross(system)
    assert type(rotor).__name__ == "MultiRotor"
    back = from_ross(rotor, shaft_names=["motor", "pinion"], interpolation="linear")
    assert [s.name for s in back.system.shafts] == ["motor", "motor_1", "pinion"]
    np.testing.assert_array_equal(
        np.asarray(system.speed_ratios()), np.asarray(back.system.speed_ratios())
    )
    for speed in (0.0, 300.0):
        ours, again = jr.assemble(system, speed), jr.assemble(back.system, speed)
        for name, ref in _ross_train_matrices(rotor, system, speed).items():
            x = np.asarray(getattr(ours, name))
            scale = max(np.abs(ref).max(), 1e-300)
            within(np.abs(x - ref).max(), MATRIX_EPS * scale, f"coupled train {name}")
            y = np.asarray(getattr(again, name))
            within(np.abs(x - y).max(), 4 * EPS * scale, f"coupled train trip {name}")


def test_single_shaft_round_trip_through_ross(rs):
    from jaxrotor import io

    model = from_ross(rs.rotor_example())
    assert io.differences(model, from_ross(to_ross(model))) == []


def test_export_refuses_what_ross_cannot_represent(rs, two_shaft):
    _, model = two_shaft
    g = model.system.gears[0]
    for change, match in (
        (dict(driving_teeth=None, driven_teeth=None), "no tooth counts"),
        (dict(damping=10.0), "damping"),
    ):
        fields = {f: getattr(g, f) for f in g.__dataclass_fields__}
        bad = jr.GearMesh(**{**fields, **change})
        system = jr.System(
            shafts=model.system.shafts,
            disks=model.system.disks,
            bearings=model.system.bearings,
            gears=[bad],
        )
        with pytest.raises(ValueError, match=match):
            to_ross(system)


def _variant(rs, **kw):
    base = rs.rotor_example()
    odr = kw.pop("odr", {})
    shafts = [
        rs.ShaftElement(
            L=e.L, idl=e.idl, odl=e.odl, odr=odr.get(i, e.odr), material=e.material, **kw
        )
        for i, e in enumerate(base.shaft_elements)
    ]
    return rs.Rotor(shafts, base.disk_elements, base.bearing_elements)


def test_tapered_mean_error_against_ross(rs):
    rotor = _variant(rs, odr={1: 0.06})
    with pytest.raises(ValueError, match="tapered='mean'"):
        from_ross(rotor)
    model = from_ross(rotor, tapered="mean")
    rel = _nearest_rel(_ross_eigenvalues(rotor, 0.0, 8), jr.modal(model.system, 0.0).eigenvalues)
    assert np.max(rel) < 2e-2


def _ross_hutchinson(d_outer, d_inner, young, shear_modulus):
    """ROSS 2.3.0's ``shear_method_calc='hutchinson'`` coefficient (shaft_element.py)."""
    nu = young / (2.0 * shear_modulus) - 1.0
    r2 = (d_inner / d_outer) ** 2
    r12 = (1.0 + r2) ** 2
    den = r12 * (7 + 12 * nu + 4 * nu**2) + 4 * r2 * (5 + 6 * nu + 2 * nu**2)
    return 6 * r12 * (1 + nu) / den


@pytest.fixture
def clean_jit_caches():
    yield
    jax.clear_caches()  # traces made with a monkeypatched element must not outlive the test


def test_hutchinson_is_only_the_shear_coefficient(rs, monkeypatch, clean_jit_caches):
    # Last in the file: it clears JAX's caches, so later tests would compile again.
    rotor = _variant(rs, shear_method_calc="hutchinson")
    with pytest.raises(ValueError, match="hutchinson"):
        from_ross(rotor)
    system = from_ross(rotor, shear_coefficient="cowper").system
    ref = _ross_eigenvalues(rotor, 500.0, 8)
    cowper = _nearest_rel(ref, jr.modal(system, 500.0).eigenvalues)
    assert 1e-4 < np.max(cowper) < 5e-3  # Cowper's 0.886 against ROSS's 0.712 [1.5e-3]
    monkeypatch.setattr(jshaft, "shear_coefficient", _ross_hutchinson)
    jax.clear_caches()  # the Cowper traces above would be reused otherwise
    ours = jr.assemble(system, 500.0)
    for name, ref_m in _ross_matrices(rotor, 500.0).items():
        err = np.abs(np.asarray(getattr(ours, name)) - ref_m).max()
        within(err, MATRIX_EPS * max(np.abs(ref_m).max(), 1e-300), f"ross hutchinson {name}")
