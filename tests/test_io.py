"""TOML model files (jaxrotor.io.toml, docs/model-format.md): exact round trips, a hand-written
file, the shipped turbo-chiller file, and one test per kind of mistake (table, key and line).

Nothing here compiles JAX code: reading and writing only build the (numpy-validated) components.

Tolerances: round trips are exact (``repr`` of a float64 reads back the same double), so they
use exact equality; values derived once more from the file (a speed ratio ``-r1/r2``, one
division) are compared at ``rel = 1e-15`` (<= 4.5 EPS).
"""

import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

import jaxrotor as jr
from jaxrotor import io, units
from jaxrotor.examples import turbo_chiller as tc
from jaxrotor.io import ModelFileError
from jaxrotor.model.case import Model, Probe

mm, rpm, deg, gmm = units.mm_to_m, units.rpm_to_rad_s, units.deg_to_rad, units.gmm_to_kgm

# A small geared two-shaft rotor as an engineer would type it: integers, pitch radii, an inline
# material, defaults left out.
BASE = """\
# hand-written test model
[model]
name = "small"
description = "hand-written"
speed_range_rpm = [0, 6000]
rated_speed_rpm = 3000

[[material]]
name = "steel"
rho = 7850
E = 2.0e11
G = 8.0e10

[[shaft]]
name = "motor"
material = "steel"
lengths_mm = [100, 100, 100, 100]
outer_diameters_mm = [50, 50, 50, 50]

[[shaft]]  # the driven shaft
name = "pinion"
material = { rho = 7850, E = 2.0e11, G = 8.0e10 }
lengths_mm = [80, 80, 80]
outer_diameters_mm = [40, 40, 40]
inner_diameters_mm = [10, 10, 10]

[[disk]]
shaft = "motor"
node = 2
mass = 10
Ip = 0.05
It = 0.03

[[bearing]]
shaft = "motor"
node = 0
kxx = 1e8
kyy = 1e8
cxx = 1e3
cyy = 1e3

[[bearing]]
shaft = "motor"
node = 4
kxx = [1e8, 2e8]
kyy = 1e8
speeds_rpm = [0, 6000]

[[bearing]]
shaft = "pinion"
node = 0
kxx = 5e7
kyy = 5e7

[[bearing]]
shaft = "pinion"
node = 3
kxx = 5e7
kyy = 5e7

[[gear]]
driving_shaft = "motor"
driving_node = 4
driven_shaft = "pinion"
driven_node = 1
driving_pitch_radius_mm = 150
driven_pitch_radius_mm = 50
stiffness = 5e8

[[unbalance]]
shaft = "motor"
node = 2
magnitude_g_mm = 100
angle_deg = 45

[[probe]]
name = "disk"
shaft = "motor"
node = 2
"""


def _mutate(old: str, new: str, text: str = BASE, count: int = 1) -> str:
    """Replace the ``count``-th occurrence of ``old``."""
    parts = text.split(old)
    assert len(parts) > count, f"{old!r} occurs {len(parts) - 1} times"
    return old.join(parts[:count]) + new + old.join(parts[count:])


def _line(text: str, fragment: str, count: int = 1) -> int:
    """1-based line of the ``count``-th line containing ``fragment``."""
    hits = [i for i, line in enumerate(text.splitlines(), 1) if fragment in line]
    return hits[count - 1]


def _error(text: str) -> ModelFileError:
    with pytest.raises(ModelFileError) as info:
        io.loads(text, path="m.toml")
    return info.value


def _assert_same(a: Model, b: Model) -> None:
    assert io.differences(a, b) == []


# ----------------------------------------------------------------------------- models
def _full_model(bare: bool = False) -> Model:
    """Every component kind: three shafts (hollow, per-element material, explicit speed ratio,
    Timoshenko flags off), speed tables (clamped or not, scalar and array coefficients),
    inter-shaft bearings (relative speed and a named speed shaft), a damped gear at odd angles,
    unbalances on every shaft, probes, odd strings."""
    steel = jr.Material(rho=7800.0, E=205e9, G=80e9)
    graded = jr.Material(
        rho=np.array([7800.0, 7810.0, 7820.0]), E=205e9, G=np.array([80e9, 79e9, 78e9])
    )
    lp = jr.Shaft(
        "lp",
        mm([120.0, 130.5, 99.9]),
        mm([60.0, 62.5, 60.0]),
        mm([20.0, 0.0, 12.7]),
        material=graded,
    )
    hp = jr.Shaft(
        "hp",
        mm([50.0, 50.0]),
        mm([90.0, 90.0]),
        mm([70.0, 70.0]),
        material=steel,
        speed_ratio=1.7,
        shear=False,
        rotary_inertia=False,
    )
    out = jr.Shaft("out", mm([40.0, 45.0, 33.3]), mm([35.0, 55.0, 35.0]), material=steel)
    sp = rpm([0.0, 1500.0, 3000.0, 7250.5])
    bearings = [
        jr.Bearing("lp", 0, 1.1e8, 2e6, -3e6, 1.3e8, 1e3, 5.5, -5.5, 1.2e3),
        jr.Bearing(
            "lp",
            3,
            kxx=np.array([1e8, 1.1e8, 1.3e8, 1.7e8]),
            kyy=2e8,
            cxx=300.0,
            speeds=sp,
            clamp=True,
        ),
        jr.Bearing("out", 0, kxx=3e7, kyy=3e7),
        jr.Bearing("out", 3, kxx=3e7, kyy=3.5e7, cyx=-1.25, speeds=rpm([100.0, 200.0])),
    ]
    isb = [
        jr.InterShaftBearing("lp", 1, "hp", 0, kxx=5e7, kyy=5e7, cxx=10.0, cyy=10.0),
        jr.InterShaftBearing(
            "hp",
            2,
            "lp",
            2,
            kxx=np.array([4e7, 6e7]),
            kyy=np.array([4e7, 6e7]),
            speeds=rpm([0.0, 20000.0]),
            speed_shaft="hp",
        ),
    ]
    gear = jr.GearMesh(
        "lp",
        2,
        "out",
        1,
        driving_base_radius=mm(141.0),
        driven_base_radius=mm(47.25),
        stiffness=6.5e8,
        damping=12.5,
        pressure_angle=deg(22.5),
        center_angle=deg(-30.0),
    )
    disks = [
        jr.Disk("lp", 1, 12.5, 0.1, 0.06),
        jr.Disk("hp", 1, 3.0, 0.0, 0.0),
        jr.Disk("out", 2, 0.75, 1.5e-3, 9e-4),
    ]
    system = jr.System(
        shafts=[lp, hp, out], disks=disks, bearings=bearings, inter_shaft_bearings=isb, gears=[gear]
    )
    if bare:
        return Model(name="bare", system=system, unbalances=())
    unbalances = (
        jr.Unbalance("lp", 1, gmm(250.0), deg(-123.4)),
        jr.Unbalance("hp", 2, gmm(0.0), 0.0),
        jr.Unbalance("out", 3, gmm(12.34), deg(359.99)),
    )
    return Model(
        name="every-kind",
        system=system,
        unbalances=unbalances,
        probes=(Probe("lp mid", "lp", 1), Probe("out end", "out", 3)),
        speed_range=(rpm(150.0), rpm(9000.0)),
        rated_speed=rpm(7250.5),
        description='quotes " and \\ backslash,\nnew line, tab\t, µm ± 5 %, DEL \x7f, [[x]] # not',
        assumptions=("first", "", "multi\nline", "# not a comment"),
    )


def _round_trip(model: Model, tmp_path=None) -> Model:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an inexact value would warn
        text = io.dumps(model, strict=True)
    again = io.loads(text)
    _assert_same(again, model)
    assert io.dumps(again) == text
    if tmp_path is not None:
        path = tmp_path / "model.toml"
        io.save(model, path)
        _assert_same(io.load(path), model)
    return again


def test_round_trip_turbo_chiller(tmp_path):
    _round_trip(tc.build(), tmp_path)
    _round_trip(
        tc.build(
            bull_gear_node=19,
            mesh_damping=250.0,
            pressure_angle=deg(25.0),
            center_angle=deg(270.0),
            mesh_stiffness=1.234e9,
        )
    )


def test_round_trip_every_component_kind(tmp_path):
    m = _full_model()
    again = _round_trip(m, tmp_path)
    assert again.system.bearings[1].clamp and not again.system.bearings[3].clamp
    assert again.system.inter_shaft_bearings[1].speed_shaft == "hp"
    assert again.system.inter_shaft_bearings[0].speed_shaft is None
    assert not again.system.shafts[1].shear and again.system.shafts[0].shear
    np.testing.assert_array_equal(again.system.bearings[1].kyy, np.full(4, 2e8))
    _round_trip(_full_model(bare=True))


def test_shipped_turbo_chiller_file_is_build_exactly():
    model = io.load(tc.TOML_PATH)
    _assert_same(model, tc.build())
    # and it is up to date (regenerate: python -m jaxrotor.examples.turbo_chiller)
    assert tc.TOML_PATH.read_text(encoding="utf-8") == io.dumps(tc.build())


def test_differences_sees_one_bit():
    m = tc.build()
    b = m.system.bearings[2]
    kxx = np.nextafter(np.asarray(b.kxx), np.inf)
    bearings = list(m.system.bearings)
    bearings[2] = jr.Bearing(b.shaft, b.node, kxx, b.kxy, b.kyx, b.kyy, b.cxx, b.cxy, b.cyx, b.cyy)
    s = m.system
    other = jr.System(shafts=s.shafts, disks=s.disks, bearings=bearings, gears=s.gears)
    diff = io.differences(
        Model(
            m.name,
            other,
            m.unbalances,
            m.probes,
            m.speed_range,
            m.rated_speed,
            m.description,
            m.assumptions,
        ),
        m,
    )
    assert diff and all("bearings[2].kxx" in d for d in diff)


def test_value_without_exact_engineering_form_warns_or_raises():
    # find a length (m) that no double in mm maps to exactly: x * 1e-3 skips ~2 % of doubles
    y = 0.05
    while any(float(units.mm_to_m(v)) == y for v in _neighbours(float(units.m_to_mm(y)))):
        y = math.nextafter(y, 1.0)
    s = tc.build().system
    short = jr.Shaft("driver", [y, *s.shafts[0].lengths[1:]], s.shafts[0].outer_diameters)
    m = Model("inexact", jr.System(shafts=[short]), ())
    with pytest.raises(ValueError, match=r"shaft 'driver'.lengths\[0\]"):
        io.dumps(m, strict=True)
    with pytest.warns(UserWarning, match="nearest double"):
        text = io.dumps(m)
    again = io.loads(text)
    assert abs(float(again.system.shafts[0].lengths[0]) / y - 1) < 2.3e-16
    _round_trip(again)  # what was read from a file writes back exactly


def _neighbours(v: float, n: int = 8) -> list[float]:
    out, up, down = [v], v, v
    for _ in range(n):
        up, down = math.nextafter(up, math.inf), math.nextafter(down, -math.inf)
        out += [up, down]
    return out


# ----------------------------------------------------------------------------- reading
def test_hand_written_file():
    m = io.loads(BASE)
    s = m.system
    motor, pinion = s.shafts
    np.testing.assert_array_equal(motor.lengths, mm([100.0] * 4))
    np.testing.assert_array_equal(pinion.inner_diameters, mm([10.0] * 3))
    assert float(pinion.material.G) == 8e10
    g = s.gears[0]
    alpha = deg(20.0)  # default pressure angle
    assert float(g.pressure_angle) == alpha and float(g.center_angle) == deg(90.0)
    assert float(g.driving_base_radius) == mm(150.0 * math.cos(alpha))
    assert float(g.damping) == 0.0
    np.testing.assert_array_equal(s.bearings[1].speeds, rpm([0.0, 6000.0]))
    np.testing.assert_array_equal(s.bearings[1].kyy, [1e8, 1e8])
    assert float(s.bearings[0].kxy) == 0.0
    assert m.speed_range == (0.0, rpm(6000.0)) and m.rated_speed == rpm(3000.0)
    assert float(m.unbalances[0].magnitude) == gmm(100.0)
    assert float(m.unbalances[0].angle) == deg(45.0)
    assert m.probes == (Probe("disk", "motor", 2),)
    assert np.asarray(s.speed_ratios())[1] == pytest.approx(-3.0, rel=1e-15)
    _round_trip(m)


def test_syntax_error_has_line():
    text = _mutate('name = "small"', 'name = "small')
    e = _error(text)
    assert e.line == _line(text, 'name = "small')
    assert str(e).startswith(f"m.toml:{e.line}: TOML syntax error")


def test_unknown_table():
    text = _mutate("[[bearing]]", "[[bearings]]", count=2)
    e = _error(text)
    assert e.line == _line(text, "[[bearings]]")
    assert "unknown table 'bearings'; did you mean 'bearing'?" in str(e)


def test_unknown_key_with_suggestion():
    text = _mutate("inner_diameters_mm", "inner_diameter_mm")
    e = _error(text)
    assert (e.table, e.index, e.key) == ("shaft", 1, "inner_diameter_mm")
    assert e.line == _line(text, "inner_diameter_mm")
    assert "2nd [[shaft]], key 'inner_diameter_mm'" in str(e)
    assert "did you mean 'inner_diameters_mm'?" in str(e)
    e = _error(_mutate("[[disk]]\n", "[[disk]]\nmass_kg = 3\n"))
    assert "did you mean 'mass'?" in str(e)


def test_wrong_type():
    text = _mutate("node = 2", 'node = "2"')
    e = _error(text)
    assert (e.table, e.index, e.key, e.line) == ("disk", 0, "node", _line(text, 'node = "2"'))
    assert "must be an integer" in str(e) and "the string '2'" in str(e)
    e = _error(_mutate("lengths_mm = [80, 80, 80]", 'lengths_mm = "80"'))
    assert (e.key, "must be an array of numbers") == ("lengths_mm", e.reason.split(",")[0])
    e = _error(_mutate("node = 2", "node = 2.0"))
    assert "must be an integer" in str(e)
    e = _error(_mutate("mass = 10", "mass = true"))
    assert "must be a number" in str(e)
    e = _error(_mutate("mass = 10", "mass = inf"))
    assert "must be a finite number" in str(e)
    e = _error('[model]\nname = "x"\n\n[shaft]\nname = "a"\n')
    assert "array of tables: write each one under a [[shaft]] header" in str(e) and e.line == 4
    e = _error(_mutate("[model]", "[[model]]"))
    assert "must be a single table" in str(e) and e.line == 2


def test_missing_required_key():
    text = _mutate("mass = 10\n", "")
    e = _error(text)
    assert (e.table, e.index, e.key) == ("disk", 0, None)
    assert e.line == _line(text, "[[disk]]")
    assert "missing required key 'mass'" in str(e)
    e = _error(_mutate('name = "small"\n', ""))
    assert "missing required key 'name'" in str(e) and e.table == "model"


def test_negative_length_names_table_key_line():
    text = _mutate("lengths_mm = [100, 100, 100, 100]", "lengths_mm = [100, -100, 100, 100]")
    e = _error(text)
    assert (e.table, e.index, e.key) == ("shaft", 0, "lengths_mm")
    assert e.line == _line(text, "lengths_mm = [100, -100")
    assert str(e) == (
        f"m.toml:{e.line}: 1st [[shaft]], key 'lengths_mm': must be > 0 mm; " f"entry 1 is -100.0."
    )
    e = _error(_mutate("inner_diameters_mm = [10, 10, 10]", "inner_diameters_mm = [10, 40, 10]"))
    assert e.key == "inner_diameters_mm" and "entry 1 (40.0 mm) is not smaller" in str(e)


def test_node_outside_shaft():
    text = _mutate("node = 3", "node = 4")
    e = _error(text)
    assert (e.table, e.index, e.key) == ("bearing", 3, "node")
    assert e.line == _line(text, "node = 4", count=2)  # the first "node = 4" is bearing 2's
    assert "node 4 is outside shaft 'pinion' (nodes 0..3" in str(e)
    e = _error(_mutate("driven_node = 1", "driven_node = -1"))
    assert (e.table, e.key) == ("gear", "driven_node")


def test_non_increasing_speed_table():
    text = _mutate("speeds_rpm = [0, 6000]", "speeds_rpm = [6000, 6000]")
    e = _error(text)
    assert (e.table, e.index, e.key) == ("bearing", 1, "speeds_rpm")
    assert e.line == _line(text, "speeds_rpm")
    assert "must be strictly increasing" in str(e)
    e = _error(_mutate("kxx = [1e8, 2e8]", "kxx = [1e8, 2e8, 3e8]"))
    assert e.key == "kxx" and "speeds_rpm has 2" in str(e)
    e = _error(_mutate("speeds_rpm = [0, 6000]\n", ""))
    assert e.key == "kxx" and "no 'speeds_rpm' table" in str(e)


def test_references_and_constructor_errors():
    e = _error(_mutate('shaft = "pinion"', 'shaft = "pinon"'))
    assert e.key == "shaft" and "did you mean 'pinion'?" in str(e)
    e = _error(_mutate('material = "steel"', 'material = "stel"'))
    assert e.key == "material" and "did you mean 'steel'?" in str(e)
    e = _error(_mutate('name = "pinion"', 'name = "motor"'))
    assert e.key == "name" and "defined twice" in str(e)
    text = _mutate("G = 8.0e10", "G = 5.0e10")  # nu = E/(2G) - 1 = 1: Material's own check
    e = _error(text)
    assert (e.table, e.index, e.line) == ("material", 0, _line(text, "[[material]]"))
    assert "Poisson's ratio" in str(e)
    e = _error(_mutate("rho = 7850, E", "rh0 = 7850, E"))
    assert e.key == "material" and "did you mean 'rho'?" in str(e)
    e = _error(
        _mutate(
            "driving_pitch_radius_mm = 150",
            "driving_pitch_radius_mm = 150\n" "driving_base_radius_mm = 140",
        )
    )
    assert "give exactly one of" in str(e)
    e = _error(_mutate("[model]\n", "[model]\nformat_version = 2\n"))
    assert e.key == "format_version"
    e = _error("stray = 1\n" + BASE)
    assert e.line == 1 and "outside any table" in str(e)
    e = _error(_mutate("speed_range_rpm = [0, 6000]", "speed_range_rpm = [6000, 0]"))
    assert e.key == "speed_range_rpm"
    e = _error(BASE + '\n[[probe]]\nname = "disk"\nshaft = "motor"\nnode = 1\n')
    assert (e.table, e.index, e.key) == ("probe", 1, "name")


def test_errors_are_value_errors():
    assert issubclass(ModelFileError, ValueError)
    with pytest.raises(ValueError, match="no \\[\\[shaft\\]\\]"):
        io.loads('[model]\nname = "empty"\n')


def test_docs_example_and_claims():
    doc = (Path(__file__).parents[1] / "docs" / "model-format.md").read_text(encoding="utf-8")
    (example,) = re.findall(r"```toml\n(.*?)```", doc, flags=re.S)
    m = io.loads(example)
    assert [s.name for s in m.system.shafts] == ["motor", "pinion"]
    assert np.asarray(m.system.speed_ratios())[1] == pytest.approx(-3.0, rel=1e-15)
    # "units.mm_to_m(31.4) is written 31.4, although units.m_to_mm of it gives 31.399999999999995"
    assert repr(float(units.m_to_mm(mm(31.4)))) == "31.399999999999995"
    shaft = jr.Shaft("s", [mm(31.4)], [mm(10.0)])
    assert "lengths_mm = [31.4]" in io.dumps(Model("m", jr.System(shafts=[shaft]), ()))


def test_system_level_errors_point_at_the_table():
    e = _error(_mutate('name = "pinion"', 'name = "pinion"\nspeed_ratio = -3.0'))
    assert (e.table, e.index, e.key) == ("shaft", 1, "speed_ratio")
    assert "explicit 'speed_ratio'" in str(e)
    loop = BASE + (
        '\n[[gear]]\ndriving_shaft = "pinion"\ndriving_node = 2\ndriven_shaft = "motor"'
        "\ndriven_node = 1\ndriving_base_radius_mm = 40\ndriven_base_radius_mm = 120"
        "\nstiffness = 1e8\n"
    )
    e = _error(loop)
    assert (e.table, e.index) == ("gear", 1) and "loop" in str(e)
    assert e.line == _line(loop, "[[gear]]", count=2)
