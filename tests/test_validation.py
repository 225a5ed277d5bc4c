"""Bad input raises ValueError naming the field (and, for cross-references, the component).

Every case is checked with ``pytest.raises(ValueError, match=...)`` on the part of the message
that names the offending field or object.
"""

import jax.numpy as jnp
import numpy as np
import pytest

import jaxrotor as jr


def shaft(name="a", n=2, **kw):
    args = dict(lengths=[0.1] * n, outer_diameters=[0.05] * n)
    args.update(kw)
    return jr.Shaft(name, **args)


def mesh(driving="a", driving_node=1, driven="b", driven_node=1, **kw):
    args = dict(driving_base_radius=0.1, driven_base_radius=0.05, stiffness=1e8)
    args.update(kw)
    return jr.GearMesh(driving, driving_node, driven, driven_node, **args)


def disk(shaft_name="a", node=0, **kw):
    args = dict(mass=1.0, Ip=0.1, It=0.05)
    args.update(kw)
    return jr.Disk(shaft_name, node, **args)


# ------------------------------------------------------------------ sizes
@pytest.mark.parametrize("value", [0.0, -0.1])
def test_nonpositive_length(value):
    with pytest.raises(ValueError, match=r"Shaft 'a': field 'lengths' must be > 0"):
        shaft(lengths=[0.1, value])


@pytest.mark.parametrize("value", [0.0, -0.05])
def test_nonpositive_outer_diameter(value):
    with pytest.raises(ValueError, match=r"Shaft 'a': field 'outer_diameters' must be > 0"):
        shaft(outer_diameters=[value, 0.05])


def test_negative_inner_diameter():
    with pytest.raises(ValueError, match=r"field 'inner_diameters' must be >= 0"):
        shaft(inner_diameters=[-0.01, 0.0])


@pytest.mark.parametrize("inner", [0.05, 0.06])
def test_inner_not_smaller_than_outer(inner):
    with pytest.raises(ValueError, match=r"elements \[1\] have inner_diameters >= outer_diameters"):
        shaft(inner_diameters=[0.01, inner])


def test_diameter_shape_mismatch():
    with pytest.raises(ValueError, match=r"field 'outer_diameters' has shape \(3,\)"):
        shaft(outer_diameters=[0.05] * 3)


@pytest.mark.parametrize("value", [0.0, -1.0])
def test_nonpositive_disk_mass(value):
    with pytest.raises(ValueError, match=r"Disk\(shaft='a', node=0\): field 'mass' must be > 0"):
        disk(mass=value)


@pytest.mark.parametrize("field", ["Ip", "It"])
def test_negative_disk_inertia(field):
    with pytest.raises(ValueError, match=rf"field '{field}' must be >= 0"):
        disk(**{field: -0.1})


@pytest.mark.parametrize("field", ["rho", "E", "G"])
def test_nonpositive_material(field):
    args = dict(rho=7850.0, E=200e9, G=80e9)
    args[field] = 0.0
    with pytest.raises(ValueError, match=rf"Material: field '{field}' must be > 0"):
        jr.Material(**args)


@pytest.mark.parametrize("field", ["stiffness", "driving_base_radius", "driven_base_radius"])
def test_nonpositive_mesh_values(field):
    with pytest.raises(ValueError, match=rf"field '{field}' must be > 0"):
        mesh(**{field: 0.0})


def test_pressure_angle_in_degrees_is_rejected():
    with pytest.raises(ValueError, match=r"field 'pressure_angle' = 20.0 rad is outside"):
        mesh(pressure_angle=20.0)


def test_zero_speed_ratio():
    with pytest.raises(ValueError, match=r"field 'speed_ratio' must be non-zero"):
        shaft(speed_ratio=0.0)


# ------------------------------------------------------------------ nodes outside their shaft
@pytest.mark.parametrize("node", [3, -1])
def test_disk_node_outside_shaft(node):
    with pytest.raises(ValueError, match=rf"node={node} is outside shaft 'a' \(nodes 0..2\)"):
        jr.System(shafts=[shaft()], disks=[disk(node=node)])


def test_bearing_node_outside_shaft():
    with pytest.raises(ValueError, match=r"Bearing\(shaft='a', node=7\): node=7 is outside"):
        jr.System(shafts=[shaft()], bearings=[jr.Bearing("a", 7, kxx=1e7)])


def test_non_integer_node():
    with pytest.raises(ValueError, match=r"field 'node' must be an integer node number"):
        jr.System(shafts=[shaft()], disks=[disk(node=1.0)])


@pytest.mark.parametrize(
    ("kw", "field"),
    [(dict(driving_node=5), "driving_node=5"), (dict(driven_node=9), "driven_node=9")],
)
def test_gear_node_outside_shaft(kw, field):
    with pytest.raises(ValueError, match=rf"GearMesh\('a' -> 'b'\): {field} is outside"):
        jr.System(shafts=[shaft(), shaft("b")], gears=[mesh(**kw)])


@pytest.mark.parametrize(("nodes", "field"), [((4, 1), "node_a=4"), ((1, 3), "node_b=3")])
def test_inter_shaft_bearing_node_outside_shaft(nodes, field):
    with pytest.raises(ValueError, match=rf"{field} is outside shaft"):
        jr.System(
            shafts=[shaft(), shaft("b", speed_ratio=1.5)],
            inter_shaft_bearings=[jr.InterShaftBearing("a", nodes[0], "b", nodes[1], kxx=1e6)],
        )


# ------------------------------------------------------------------ same-shaft couplings
def test_gear_on_one_shaft():
    with pytest.raises(ValueError, match=r"driving and driven gears are on the same shaft 'a'"):
        mesh(driven="a", driven_node=2)


def test_inter_shaft_bearing_on_one_shaft():
    with pytest.raises(ValueError, match=r"both nodes are on shaft 'a'"):
        jr.InterShaftBearing("a", 0, "a", 2, kxx=1e6)


# ------------------------------------------------------------------ speed tables
@pytest.mark.parametrize("speeds", [[0.0, 200.0, 100.0], [0.0, 100.0, 100.0]])
def test_speed_table_must_increase(speeds):
    with pytest.raises(ValueError, match=r"field 'speeds' must be strictly increasing"):
        jr.Bearing("a", 0, kxx=[1e7, 2e7, 3e7], speeds=speeds)


def test_inter_shaft_speed_table_must_increase():
    with pytest.raises(ValueError, match=r"field 'speeds' must be strictly increasing"):
        jr.InterShaftBearing("a", 0, "b", 0, kxx=[1e6, 2e6], speeds=[10.0, 5.0])


def test_table_length_mismatch():
    with pytest.raises(ValueError, match=r"field 'kyy' has shape \(3,\); with a speed table of 2"):
        jr.Bearing("a", 0, kyy=[1e7, 2e7, 3e7], speeds=[0.0, 10.0])


def test_array_coefficient_without_table():
    with pytest.raises(ValueError, match=r"field 'cxx' has shape \(2,\) but no 'speeds' table"):
        jr.Bearing("a", 0, cxx=[1.0, 2.0])


def test_negative_table_speed():
    with pytest.raises(ValueError, match=r"field 'speeds' must be >= 0"):
        jr.Bearing("a", 0, kxx=[1e7, 2e7], speeds=[-10.0, 10.0])


# ------------------------------------------------------------------ non-finite values
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_lengths(bad):
    with pytest.raises(ValueError, match=r"field 'lengths' contains non-finite values"):
        shaft(lengths=[0.1, bad])


@pytest.mark.parametrize("field", ["kxx", "kxy", "kyx", "kyy", "cxx", "cxy", "cyx", "cyy"])
def test_non_finite_bearing_coefficient(field):
    with pytest.raises(
        ValueError, match=rf"Bearing\(shaft='a', node=0\): field '{field}' " rf"contains non-finite"
    ):
        jr.Bearing("a", 0, **{field: np.nan})


def test_non_finite_table_entry():
    with pytest.raises(ValueError, match=r"field 'kxx' contains non-finite"):
        jr.Bearing("a", 0, kxx=[1e7, np.inf], speeds=[0.0, 10.0])


@pytest.mark.parametrize("field", ["stiffness", "damping", "center_angle"])
def test_non_finite_mesh_values(field):
    with pytest.raises(ValueError, match=rf"field '{field}' contains non-finite"):
        mesh(**{field: np.nan})


def test_non_finite_disk_and_isb():
    with pytest.raises(ValueError, match=r"field 'It' contains non-finite"):
        disk(It=np.inf)
    with pytest.raises(ValueError, match=r"field 'kxy' contains non-finite"):
        jr.InterShaftBearing("a", 0, "b", 0, kxy=np.nan)


# ------------------------------------------------------------------ float32
F32 = {
    "numpy": lambda x: np.asarray(x, dtype=np.float32),
    "jax": lambda x: jnp.asarray(x, dtype=jnp.float32),
}


@pytest.mark.parametrize("kind", list(F32))
def test_float32_shaft_arrays(kind):
    with pytest.raises(ValueError, match=r"field 'lengths' is float32"):
        shaft(lengths=F32[kind]([0.1, 0.1]))
    with pytest.raises(ValueError, match=r"field 'outer_diameters' is float32"):
        shaft(outer_diameters=F32[kind]([0.05, 0.05]))


@pytest.mark.parametrize("kind", list(F32))
def test_float32_scalars(kind):
    with pytest.raises(ValueError, match=r"Disk\(shaft='a', node=0\): field 'mass' is float32"):
        disk(mass=F32[kind](1.0))
    with pytest.raises(ValueError, match=r"Material: field 'E' is float32"):
        jr.Material(rho=7850.0, E=F32[kind](200e9), G=80e9)
    with pytest.raises(ValueError, match=r"field 'kxx' is float32"):
        jr.Bearing("a", 0, kxx=F32[kind](1e7))
    with pytest.raises(ValueError, match=r"field 'stiffness' is float32"):
        mesh(stiffness=F32[kind](1e8))


def test_float16_rejected():
    with pytest.raises(ValueError, match=r"field 'lengths' is float16"):
        shaft(lengths=np.asarray([0.1, 0.1], dtype=np.float16))


def test_list_of_float32_scalars_rejected():
    """A list of numpy float32 scalars is float32 input too (the values carry float32 rounding:
    np.float32(0.1) = 0.10000000149...). Currently accepted silently: see the report."""
    with pytest.raises(ValueError, match=r"field 'lengths' is float32"):
        shaft(lengths=[np.float32(0.1), np.float32(0.1)])


# ------------------------------------------------------------------ names and speeds
def test_unknown_shaft_names():
    with pytest.raises(ValueError, match=r"Disk\(shaft='zz', node=0\): shaft='zz' is not a shaft"):
        jr.System(shafts=[shaft()], disks=[disk("zz")])
    with pytest.raises(ValueError, match=r"Bearing\(shaft='zz', node=0\): shaft='zz' is not"):
        jr.System(shafts=[shaft()], bearings=[jr.Bearing("zz", 0, kxx=1.0)])
    with pytest.raises(
        ValueError,
        match=r"driven_shaft='zz' is not a shaft of this system; " r"the shafts are \['a', 'b'\]",
    ):
        jr.System(shafts=[shaft(), shaft("b")], gears=[mesh(driven="zz")])
    with pytest.raises(ValueError, match=r"driving_shaft='zz' is not a shaft"):
        jr.System(shafts=[shaft(), shaft("b")], gears=[mesh(driving="zz")])
    two = [shaft(), shaft("b", speed_ratio=1.5)]
    with pytest.raises(ValueError, match=r"shaft_b='zz' is not a shaft"):
        jr.System(shafts=two, inter_shaft_bearings=[jr.InterShaftBearing("a", 0, "zz", 0)])
    with pytest.raises(ValueError, match=r"shaft_a='zz' is not a shaft"):
        jr.System(shafts=two, inter_shaft_bearings=[jr.InterShaftBearing("zz", 0, "b", 0)])
    with pytest.raises(ValueError, match=r"speed_shaft='zz' is not a shaft"):
        jr.System(
            shafts=two,
            inter_shaft_bearings=[jr.InterShaftBearing("a", 0, "b", 0, speed_shaft="zz")],
        )


def test_duplicate_shaft_names():
    with pytest.raises(ValueError, match=r"shaft names must be unique; repeated: \['a'\]"):
        jr.System(shafts=[shaft(), shaft()])


def test_shaft_without_speed():
    with pytest.raises(
        ValueError, match=r"Shafts \['b'\] have no speed: give each a signed " r"'speed_ratio'"
    ):
        jr.System(shafts=[shaft(), shaft("b")])
    # An inter-shaft bearing alone does not give a speed either.
    with pytest.raises(ValueError, match=r"Shafts \['b'\] have no speed"):
        jr.System(
            shafts=[shaft(), shaft("b")],
            inter_shaft_bearings=[jr.InterShaftBearing("a", 0, "b", 0, kxx=1.0)],
        )


def test_explicit_speed_ratio_on_geared_shaft():
    with pytest.raises(
        ValueError,
        match=r"Shaft 'b': it has an explicit 'speed_ratio' and is "
        r"also driven through gear mesh 0",
    ):
        jr.System(shafts=[shaft(), shaft("b", speed_ratio=-2.0)], gears=[mesh()])


def test_gear_loop_rejected():
    with pytest.raises(ValueError, match=r"closes a loop of gears"):
        jr.System(
            shafts=[shaft(), shaft("b"), shaft("c")],
            gears=[mesh(), mesh("b", 2, "c", 1), mesh("c", 2, "a", 2)],
        )


@pytest.fixture(scope="module")
def small_system():
    return jr.System(shafts=[shaft()], bearings=[jr.Bearing("a", 0, kxx=1e7, kyy=1e7)])


@pytest.mark.parametrize("speed", [-1.0, -1e-9, np.array([10.0, -5.0])])
def test_negative_speed(small_system, speed):
    with pytest.raises(ValueError, match=r"speed: driving speeds must be >= 0 rad/s"):
        jr.assemble(small_system, speed)
    with pytest.raises(ValueError, match=r"speed: driving speeds must be >= 0 rad/s"):
        jr.dynamic_stiffness(small_system, speed, 10.0)


@pytest.mark.parametrize("speed", [np.nan, np.inf])
def test_non_finite_speed(small_system, speed):
    with pytest.raises(ValueError, match=r"speed: the driving speeds must be finite"):
        jr.assemble(small_system, speed)


def test_dof_lookup_errors(small_system):
    with pytest.raises(ValueError, match=r"System.dof: node=3 is outside shaft 'a'"):
        small_system.dof("a", 3, "u")
    with pytest.raises(ValueError, match=r"dof 'w' is not one of"):
        small_system.dof("a", 0, "w")
    with pytest.raises(ValueError, match=r"shaft='b' is not a shaft"):
        small_system.dof("b", 0, "u")
