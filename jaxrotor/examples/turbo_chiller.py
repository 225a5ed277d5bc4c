"""600 kW turbo-chiller with a bull-pinion speed-increasing gear (seed paper section 4).

Lee & Ha (J. Sound Vib., ~2005), Tables 1-2: a motor + bull-gear driver shaft (19 elements,
rated 3420 rpm) meshing with a pinion + impeller driven shaft (15 elements, 11845 rpm). Every
number the paper gives is kept as a module-level constant (``DRIVER_LENGTHS_MM``,
``TABLE2_BEARINGS``, ...); what it omits is an assumption, listed in ``ASSUMPTIONS`` and in
``Model.assumptions`` (physics notes section 1.3).

Node numbering (jaxrotor is 0-based: node 0 = start of the shaft; the physics notes number the
driver nodes 1..20 and the driven nodes 1..16, so ``jaxrotor node = notes node - 1``)::

    driver node  0    1    2    3    4    5  ...  15   ...  18     19
    x (mm)       0   50   85  195  305  415 ...  834  ... 937.6  962.6
                     B1   D1   D2   D3   D4       B2       G1 (default)
                                    U_M1                   U_M2
    driven node  0    1     2     3     4    5  ...  8  ... 11  ... 13  ... 15
    x (mm)       0  34.3  74.3  99.3 124.3 161.3   259.3   325.9   359.9   415.5
                    B3         pinion       B4     D5      D6      D7,U_I  D8

First torsional natural frequency, computed with ``jaxrotor.torsional_frequencies`` for the
default ``build()`` (k_m = 8e8 N/m, alpha 20 deg, gamma 90 deg, bull gear at driver node 18 =
notes node 19), against the reported 9621 cpm = 160.35 Hz:

* ``lateral="fixed"`` (theta_z DOFs only, gear centres held, flexible mesh): 163.72 Hz
  (9823 cpm), +2.10 %;
* ``lateral="coupled"`` (full lateral-torsional model at 0 rpm, the mesh coupling u, v and
  theta_z, gear centres moving on the bearings and shafts): 157.31 Hz (9438 cpm), -1.90 %
  (157.54 Hz at the rated 3420 rpm, gyroscopics included).

Why they differ, and from the paper: the fixed model with a rigid mesh gives 164.45 Hz (the
notes' torsion-only table: 164.9 Hz for the same node); the mesh spring (k_m r_b1^2 = 2.6e7 N m/rad
in series with the shafts) lowers it to 163.72 Hz. Letting the gear centres move laterally on
the bearings and the overhung 70 mm stub softens the mesh path, to 157.31 Hz undamped (158.08 Hz
even with a rigid mesh). The Table 2 bearing damping (~1e6 N s/m, i.e. c w ~ 1e9 N/m at 160 Hz)
holds the gear centres almost still again, so the *damped* coupled mode
(``jaxrotor.analysis.modal``,
torsional share > 0.5) is at 163.94 Hz at 0 rpm and 163.56 Hz (zeta 2.1 %) at 3420 rpm: +2.0 %.
That damped mode is what the unbalance response shows: the driven 1x line crosses it at a driver
speed of 163.56 Hz x 60 / (142/41) = 2834 rpm, where the bull-gear-side bearing response peaks
(paper: the bump at 2778 rpm, 2.0 % lower). The bull gear at driver node 19 (notes node 20, the
stub end) gives 154.34 Hz fixed / 148.39 Hz coupled (-3.7 % / -7.5 %), so node 18 is the better
fit; the real gear sits between the two nodes. Sensitivities of the coupled (undamped) value:
k_m 2e8 / 2e9 N/m -> 154.97 / 157.77 Hz; alpha 25 deg -> 156.24 Hz; gamma 0 or 180 deg ->
158.09 Hz. So the 2 % gaps are within what the unknowns (mesh stiffness, gear geometry, exact gear
position, the paper's speed-dependent bearings) move; tests/test_turbo_chiller.py checks the
fixed and coupled values to 1e-6 (regression) and that both lie within 5 % of 160.35 Hz.

Unbalance response with the full test set (not regression-tested here): at 3420 rpm the p-p
orbits are about 7.4 um at the motor rotor and 7.0 um at the impeller; over 300-4000 rpm the
motor rotor stays below 10 um (paper: < 60 um), but a lightly damped driven-shaft mode (~112 Hz
at rated speed, zeta ~1 %) gives about 48 um p-p at the impeller near a driver speed of 1950 rpm,
well above the paper's < 6 um. With constant Table 2 coefficients (the paper's speed-dependent
ones are not given) the response away from 3420 rpm is only qualitative.
"""

from __future__ import annotations

import math
from pathlib import Path
from types import MappingProxyType
from typing import NamedTuple

from .. import units
from ..model.case import Model, Probe
from ..model.components import STEEL, Bearing, Disk, GearMesh, Shaft, Unbalance
from ..model.system import System

# ----------------------------------------------------------------------------- seed Table 1
#: Driver shaft element lengths (mm), Table 1 (19 elements).
DRIVER_LENGTHS_MM = (
    50.0,
    35.0,
    110.0,
    110.0,
    110.0,
    44.0,
    45.0,
    44.0,
    13.0,
    25.0,
    55.0,
    50.0,
    55.0,
    50.0,
    38.0,
    39.0,
    31.6,
    33.0,
    25.0,
)
#: Driver shaft element outer diameters (mm), Table 1; solid sections.
DRIVER_DIAMETERS_MM = (
    84.0,
    110.0,
    110.0,
    110.0,
    110.0,
    120.0,
    120.0,
    120.0,
    142.8,
    98.0,
    98.0,
    96.0,
    96.0,
    96.0,
    84.0,
    84.0,
    84.0,
    70.0,
    70.0,
)
#: Driven shaft element lengths (mm), Table 1 (15 elements).
DRIVEN_LENGTHS_MM = (
    34.3,
    40.0,
    25.0,
    25.0,
    37.0,
    37.6,
    37.0,
    23.4,
    25.2,
    21.3,
    20.1,
    20.1,
    13.9,
    28.4,
    27.2,
)
#: Driven shaft element outer diameters (mm), Table 1; elements 2-3 (0-based) are the pinion.
DRIVEN_DIAMETERS_MM = (
    57.0,
    57.0,
    110.9,
    110.9,
    63.5,
    63.5,
    63.5,
    104.0,
    48.0,
    48.0,
    44.0,
    44.0,
    44.0,
    44.0,
    44.0,
)
#: Density (kg/m^3), Young's and shear moduli (Pa), Table 1.
RHO, E, G = 7833.0, 200e9, 79.3e9
#: The Table 1 material (``jaxrotor.STEEL`` has exactly these values).
MATERIAL = STEEL


# ----------------------------------------------------------------------------- seed Table 2
class Lump(NamedTuple):
    """A Table 2 lumped inertia: mass (kg), polar and transverse inertia (kg m^2)."""

    mass: float
    Ip: float
    It: float


class BearingCoefficients(NamedTuple):
    """A Table 2 bearing: stiffness (N/m) and damping (N s/m), jaxrotor's ``f = -K q - C q'``."""

    kxx: float
    kxy: float
    kyx: float
    kyy: float
    cxx: float
    cxy: float
    cyx: float
    cyy: float


#: Motor-core lumps D1-D4 (driver), Table 2.
DRIVER_LUMPS = MappingProxyType(
    {
        "D1": Lump(35.10, 0.56, 0.32),
        "D2": Lump(70.19, 1.12, 0.63),
        "D3": Lump(70.19, 1.12, 0.63),
        "D4": Lump(35.10, 0.56, 0.32),
    }
)
#: Bull gear G1 (driver), Table 2.
BULL_GEAR = Lump(35.04, 0.66, 0.34)
#: Driven-shaft lumps D5-D8, Table 2 (D7 is the impeller).
DRIVEN_LUMPS = MappingProxyType(
    {
        "D5": Lump(0.52, 4.31e-4, 3.04e-4),
        "D6": Lump(0.14, 1.08e-4, 6.04e-5),
        "D7": Lump(5.75, 3.56e-2, 2.39e-2),
        "D8": Lump(0.40, 2.21e-4, 2.06e-3),
    }
)
#: Bearing coefficients B1-B4, Table 2, exactly as printed (one speed; signs as given).
TABLE2_BEARINGS = MappingProxyType(
    {
        "B1": BearingCoefficients(
            0.187e9, 0.751e8, -0.198e9, 0.708e8, 0.877e6, -0.462e6, -0.462e6, 0.703e6
        ),
        "B2": BearingCoefficients(
            0.601e9, 0.510e9, -0.220e9, 0.175e9, 0.339e7, -0.230e5, -0.228e5, 0.934e6
        ),
        "B3": BearingCoefficients(
            0.860e8, 0.284e9, -0.105e9, 0.247e9, 0.337e6, 0.219e6, 0.219e6, 0.347e6
        ),
        "B4": BearingCoefficients(
            0.774e8, 0.220e9, -0.295e8, 0.131e9, 0.292e6, 0.142e6, 0.142e6, 0.134e6
        ),
    }
)

# ----------------------------------------------------------------------------- seed text
#: Rated speeds (rpm): driver (motor, bull gear) and driven (pinion, impeller).
RATED_SPEED_RPM = 3420.0
DRIVEN_RATED_SPEED_RPM = 11845.0
#: Rated power (W).
POWER_W = 600e3
#: Test unbalances (g mm): U_M1 motor rotor, U_M2 bull gear (180 deg from U_M1), U_I impeller
#: (in phase with U_M1).
TEST_UNBALANCES_G_MM = MappingProxyType({"U_M1": 2018.5, "U_M2": 873.0, "U_I": 19.7})
#: Reported first torsional natural frequency (cpm) and the driver speed of the response bump.
FIRST_TORSIONAL_CPM = 9621.0
BUMP_DRIVER_RPM = 2778.0

# ----------------------------------------------------------------------------- assumptions
#: Gear teeth (bull gear, pinion): 142/41 = 3.463415, the best small coprime approximation of
#: 11845/3420 = 3.463450 (hunting-tooth pair).
TEETH = (142, 41)
#: Pinion pitch radius (mm): half the 110.9 mm pinion element diameter.
PINION_PITCH_RADIUS_MM = 55.45
#: Mesh stiffness (N/m), nominal (ISO 6336-1 c_gamma ~ 20 N/(mm um) x 40 mm face).
MESH_STIFFNESS = 8e8
#: Speed range (rpm of the driver) for response sweeps.
SPEED_RANGE_RPM = (300.0, 4000.0)

#: Default node placement (0-based jaxrotor nodes; notes node = this + 1).
DRIVER_LUMP_NODES = MappingProxyType({"D1": 2, "D2": 3, "D3": 4, "D4": 5})
DRIVEN_LUMP_NODES = MappingProxyType({"D5": 8, "D6": 11, "D7": 13, "D8": 15})
BEARING_NODES = MappingProxyType(
    {"B1": ("driver", 1), "B2": ("driver", 15), "B3": ("driven", 1), "B4": ("driven", 5)}
)
BULL_GEAR_NODE = 18
PINION_NODE = 3
MOTOR_UNBALANCE_NODE = 4
IMPELLER_NODE = DRIVEN_LUMP_NODES["D7"]


def _positions(lengths_mm) -> list[float]:
    x = [0.0]
    for length in lengths_mm:
        x.append(x[-1] + length)
    return x


def _assumptions(
    *,
    bull_gear_node: int = BULL_GEAR_NODE,
    center_angle_deg: float = 90.0,
    pressure_angle_deg: float = 20.0,
    mesh_stiffness: float = MESH_STIFFNESS,
    mesh_damping: float = 0.0,
    teeth: tuple[int, int] = TEETH,
    pinion_pitch_radius_mm: float = PINION_PITCH_RADIUS_MM,
    speed_range_rpm: tuple[float, float] = SPEED_RANGE_RPM,
    replaced_bearings: tuple[str, ...] = (),
) -> tuple[str, ...]:
    """The assumption list of a ``build()`` with these arguments (engineering units)."""
    xd = _positions(DRIVER_LENGTHS_MM)
    xn = _positions(DRIVEN_LENGTHS_MM)
    gear_ratio = teeth[0] / teeth[1]
    r_p1 = gear_ratio * pinion_pitch_radius_mm
    lo, hi = speed_range_rpm
    replaced = (
        f" Bearings {list(replaced_bearings)} use coefficients given to build() instead."
        if replaced_bearings
        else ""
    )
    return (
        "Nodes are 0-based (node 0 = shaft start); the physics notes' 1-based driver nodes "
        "1..20 and driven nodes 1..16 are these numbers + 1.",
        "Shafts: Table 1 elements, solid sections (no bores), rho 7833 kg/m^3, E 200 GPa, "
        "G 79.3 GPa; Timoshenko elements with shear and rotary inertia. The Table 2 lumps are in "
        "addition to the shaft mass (API 2 x 6350 W/N then reproduces U_I and U_M1 - U_M2).",
        "Motor core D1-D4 at driver nodes 2, 3, 4, 5 (x = 85, 195, 305, 415 mm): the 1/6, 1/3, "
        "1/3, 1/6 split of a uniform core lumped over the three 110 mm elements.",
        f"Bull gear G1 (lumped, Table 2) at driver node {bull_gear_node} "
        f"(x = {xd[bull_gear_node]:g} mm). The default, node 18 on the 70 mm stub, was chosen "
        f"for the first torsional frequency, reported as 9621 cpm = 160.35 Hz (node 18: "
        f"163.7 Hz fixed-centre torsion, 157.3 Hz coupled; node 19: 154.3 / 148.4 Hz).",
        f"Pinion: not lumped; it is the two 110.9 mm x 25 mm driven elements 2-3, meshing at "
        f"driven node {PINION_NODE} (x = {xn[PINION_NODE]:g} mm, the pinion's mid-face).",
        "Bearings: B1 at driver node 1 (x = 50 mm, end of the 84 mm journal), B2 at driver node "
        "15 (x = 834 mm, the 84 mm journal node nearest its centre), B3 at driven node 1 "
        "(x = 34.3 mm, 57 mm journal), B4 at driven node 5 (x = 161.3 mm, 63.5 mm journal): B3 "
        "and B4 straddle the pinion symmetrically (65 and 62 mm from its mid-face).",
        "Bearing coefficients: Table 2 values, constant over speed. The paper used "
        "speed-dependent coefficients that it does not give, so responses away from the rated "
        f"speed are only qualitative.{replaced}",
        "Bearing cross-coupling signs (kxy > 0, kyx < 0; cxy = cyx) used exactly as printed in "
        "Table 2, in global axes and in jaxrotor's f = -K q - C q' convention, on both shafts, "
        "although the driven shaft counter-rotates (the paper's axes, Fig. 2, are not in the "
        "text).",
        "Driven lumps: D7 (impeller, 5.75 kg) at driven node 13 (x = 359.9 mm, overhung on the "
        "44 mm hub section); D5 at node 8 (x = 259.3 mm, after the 104 mm collar), D6 at node 11 "
        "(x = 325.9 mm, impeller-side seal), D8 at node 15 (x = 415.5 mm, shaft tip / impeller "
        "nut): numbered in order along the shaft; placement is not given.",
        f"Gear: spur, teeth {teeth[0]}/{teeth[1]} (speed ratio {gear_ratio:.6f} vs "
        f"11845/3420 = {DRIVEN_RATED_SPEED_RPM / RATED_SPEED_RPM:.6f}), pinion pitch radius "
        f"{pinion_pitch_radius_mm:g} mm (default: half the 110.9 mm pinion element), bull "
        f"gear pitch radius n r_p2 = {r_p1:.4f} mm, base radii r_b = r_p cos(alpha).",
        f"Pressure angle alpha = {pressure_angle_deg:g} deg (standard; not given).",
        f"Mesh stiffness k_m = {mesh_stiffness:g} N/m (ISO 6336-1 typical c_gamma ~ 20 N/(mm um) "
        f"x 40 mm face; not given), mesh damping c_m = {mesh_damping:g} N s/m (as in the paper).",
        f"Line of centres from bull gear to pinion at gamma = {center_angle_deg:g} deg from +X "
        f"(90 deg: pinion above the bull gear; not given; it matters because the bearings are "
        f"anisotropic). The driver spins about +Z, the driven shaft counter-rotates.",
        "Test unbalances: U_M1 = 2018.5 g mm at driver node 4 (x = 305 mm, the interior motor-core "
        "node nearest the bearing mid-span), angle 0; U_M2 = 873.0 g mm at the bull gear node, "
        "angle 180 deg; U_I = 19.7 g mm at the impeller (driven node 13), angle 0 (in phase with "
        "U_M1). Angles are positions in global axes at t = 0 (jaxrotor's convention).",
        "Probes (Table 3 locations): motor rotor = driver node 4, motor side bearing = B1, bull "
        "gear side bearing = B2, bull gear = the bull gear node, pinion side bearing = B3, "
        "impeller side bearing = B4, impeller = driven node 13.",
        f"Speed range {lo:g}-{hi:g} rpm (driver; driven {lo * gear_ratio:.0f}-"
        f"{hi * gear_ratio:.0f} rpm). Default 300-4000 rpm: from a quasi-static response up to "
        f"117 % of rated, past the API 617 maximum continuous speed (105 %), including the "
        f"2778 rpm torsional bump. The constant bearing coefficients are valid only near rated.",
        "Gear mesh: one spur mesh (no helix, no axial or tilt coupling), constant stiffness (no "
        "mesh-stiffness variation or transmission error), at the gear nodes; the bull gear's mass "
        "and inertia are G1 only, the pinion's are its shaft elements.",
        "Each test unbalance and each lump sits at a single node.",
    )


def build(
    *,
    mesh_stiffness: float = MESH_STIFFNESS,
    mesh_damping: float = 0.0,
    pressure_angle: float = units.deg_to_rad(20.0),
    center_angle: float = units.deg_to_rad(90.0),
    bull_gear_node: int = BULL_GEAR_NODE,
    teeth: tuple[int, int] = TEETH,
    pinion_pitch_radius: float = units.mm_to_m(PINION_PITCH_RADIUS_MM),
    bearings: dict | None = None,
    speed_range_rpm: tuple[float, float] = SPEED_RANGE_RPM,
) -> Model:
    """The turbo-chiller model (SI inside; see the module docstring and ``Model.assumptions``).

    Args:
      mesh_stiffness: k_m (N/m) along the line of action.
      mesh_damping: c_m (N s/m).
      pressure_angle: alpha (rad); base radii are r_b = r_p cos(alpha).
      center_angle: gamma (rad), line of centres from bull gear to pinion, from +X towards +Y.
      bull_gear_node: driver node (0-based) of the bull gear G1 and of U_M2; 18 or 19 are on the
        70 mm stub.
      teeth: (bull gear, pinion) tooth numbers; the bull gear pitch radius is
        ``teeth[0] / teeth[1] * pinion_pitch_radius``.
      pinion_pitch_radius: r_p2 (m).
      bearings: optional replacement coefficients ``{"B1": {"kxx": ..., ...}, ...}`` (SI, any
        subset of the bearings and coefficients; ``speeds`` and ``clamp`` are passed on).
      speed_range_rpm: driver speed range of the model (rpm).

    Shafts are named ``"driver"`` and ``"driven"``; probes are named as in Table 3.

    Example:
      >>> import jaxrotor as jr
      >>> from jaxrotor.examples import turbo_chiller
      >>> m = turbo_chiller.build()
      >>> [s.name for s in m.system.shafts], round(float(m.system.speed_ratios()[1]), 6)
      (['driver', 'driven'], -3.463415)
    """
    nd = len(DRIVER_LENGTHS_MM) + 1
    if (
        isinstance(bull_gear_node, bool)
        or not isinstance(bull_gear_node, int)
        or not (0 <= bull_gear_node < nd)
    ):
        raise ValueError(
            f"turbo_chiller.build: bull_gear_node={bull_gear_node!r} must be a "
            f"driver node 0..{nd - 1} (18 or 19 are on the 70 mm bull gear stub)."
        )
    z1, z2 = teeth
    ratio = z1 / z2
    driver = Shaft(
        "driver",
        lengths=units.mm_to_m(list(DRIVER_LENGTHS_MM)),
        outer_diameters=units.mm_to_m(list(DRIVER_DIAMETERS_MM)),
        material=MATERIAL,
    )
    driven = Shaft(
        "driven",
        lengths=units.mm_to_m(list(DRIVEN_LENGTHS_MM)),
        outer_diameters=units.mm_to_m(list(DRIVEN_DIAMETERS_MM)),
        material=MATERIAL,
    )
    disks = [Disk("driver", DRIVER_LUMP_NODES[k], *v) for k, v in DRIVER_LUMPS.items()]
    disks.append(Disk("driver", bull_gear_node, *BULL_GEAR))
    disks += [Disk("driven", DRIVEN_LUMP_NODES[k], *v) for k, v in DRIVEN_LUMPS.items()]
    overrides = dict(bearings or {})
    unknown = set(overrides) - set(TABLE2_BEARINGS)
    if unknown:
        raise ValueError(
            f"turbo_chiller.build: bearings {sorted(unknown)} are not Table 2 "
            f"bearings {list(TABLE2_BEARINGS)}."
        )
    brgs = []
    for name, coeffs in TABLE2_BEARINGS.items():
        shaft, node = BEARING_NODES[name]
        brgs.append(Bearing(shaft, node, **{**coeffs._asdict(), **overrides.get(name, {})}))
    # Base radii computed in mm and converted once, so that a model file in mm is exact.
    cos_a = math.cos(float(pressure_angle))
    r_p2_mm = float(units.m_to_mm(pinion_pitch_radius))
    mesh = GearMesh(
        driving_shaft="driver",
        driving_node=bull_gear_node,
        driven_shaft="driven",
        driven_node=PINION_NODE,
        driving_base_radius=units.mm_to_m(ratio * r_p2_mm * cos_a),
        driven_base_radius=units.mm_to_m(r_p2_mm * cos_a),
        stiffness=mesh_stiffness,
        damping=mesh_damping,
        pressure_angle=pressure_angle,
        center_angle=center_angle,
    )
    system = System(shafts=[driver, driven], disks=disks, bearings=brgs, gears=[mesh])
    u = TEST_UNBALANCES_G_MM
    unbalances = (
        Unbalance("driver", MOTOR_UNBALANCE_NODE, units.gmm_to_kgm(u["U_M1"]), 0.0),
        Unbalance("driver", bull_gear_node, units.gmm_to_kgm(u["U_M2"]), units.deg_to_rad(180.0)),
        Unbalance("driven", IMPELLER_NODE, units.gmm_to_kgm(u["U_I"]), 0.0),
    )
    probes = (
        Probe("motor rotor", "driver", MOTOR_UNBALANCE_NODE),
        Probe("motor side bearing", *BEARING_NODES["B1"]),
        Probe("bull gear side bearing", *BEARING_NODES["B2"]),
        Probe("bull gear", "driver", bull_gear_node),
        Probe("pinion side bearing", *BEARING_NODES["B3"]),
        Probe("impeller side bearing", *BEARING_NODES["B4"]),
        Probe("impeller", "driven", IMPELLER_NODE),
    )
    lo, hi = speed_range_rpm
    return Model(
        name="turbo_chiller",
        system=system,
        unbalances=unbalances,
        probes=probes,
        speed_range=(units.rpm_to_rad_s(lo), units.rpm_to_rad_s(hi)),
        rated_speed=units.rpm_to_rad_s(RATED_SPEED_RPM),
        description=(
            "600 kW turbo-chiller rotor-bearing system with a bull-pinion speed-increasing gear "
            "(Lee & Ha, J. Sound Vib., seed paper section 4, Tables 1-2): motor + bull gear "
            "driver at 3420 rpm, pinion + impeller driven shaft at 11845 rpm."
        ),
        assumptions=_assumptions(
            bull_gear_node=bull_gear_node,
            center_angle_deg=float(units.rad_to_deg(center_angle)),
            pressure_angle_deg=float(units.rad_to_deg(pressure_angle)),
            mesh_stiffness=float(mesh_stiffness),
            mesh_damping=float(mesh_damping),
            teeth=(z1, z2),
            pinion_pitch_radius_mm=r_p2_mm,
            speed_range_rpm=(lo, hi),
            replaced_bearings=tuple(sorted(overrides)),
        ),
    )


#: The assumptions of the default ``build()`` (same text as its ``Model.assumptions``).
ASSUMPTIONS = _assumptions()

#: The default ``build()`` as a model file (``jaxrotor.io.load(TOML_PATH)`` gives it exactly).
#: Regenerate with ``python -m jaxrotor.examples.turbo_chiller``.
TOML_PATH = Path(__file__).with_suffix(".toml")


# the gear excitations, defined beside (they use build and TEETH above)
from .turbo_chiller_gears import (  # noqa: E402, F401
    GEAR_RUNOUT_UM,
    RATED_POWER,
    TRANSMISSION_ERROR_PHASES_DEG,
    TRANSMISSION_ERROR_UM,
    gear_excitations,
)

if __name__ == "__main__":  # pragma: no cover
    from ..io import save

    save(build(), TOML_PATH, strict=True)
    print(f"wrote {TOML_PATH}")
