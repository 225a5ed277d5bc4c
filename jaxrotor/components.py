"""Model components: material, shafts, disks, bearings, inter-shaft bearings and gear meshes.

Each component is an immutable pytree (``jaxrotor._pytree.pytree_dataclass``): physical
parameters are array leaves (differentiable, float64, SI units); topology — which shaft, which
node, flags — is static. Constructors validate their input and raise ``ValueError`` naming the
field and the fix; cross-references (does the shaft exist, is the node on it) are checked when the
components are put together in a ``jaxrotor.System``.

Shafts are referred to by name; nodes are numbered from 0 at the start of the shaft (a shaft of
n elements has nodes 0..n).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ._pytree import pytree_dataclass
from ._validate import float_array, is_traced, positive
from .elements.bearing import COEFFICIENTS


@pytree_dataclass()
class Material:
    """Isotropic shaft material.

    Attributes:
      rho: density (kg/m^3).
      E: Young's modulus (Pa).
      G: shear modulus (Pa). Poisson's ratio nu = E/(2G) - 1 enters the shear coefficient.
    """

    rho: Any
    E: Any
    G: Any

    def __post_init__(self):
        for f in ("rho", "E", "G"):
            v = positive(getattr(self, f), f, "Material")
            if np.ndim(v) > 1 or np.size(v) == 0:
                raise ValueError(
                    f"Material: field '{f}' has shape {np.shape(v)}; give a number, or a 1-D "
                    f"array with one value per shaft element."
                )
            object.__setattr__(self, f, v)
        if not is_traced(self.E) and not is_traced(self.G):
            nu = np.asarray(self.E) / (2 * np.asarray(self.G)) - 1
            if np.any(nu <= -1) or np.any(nu >= 0.5):
                raise ValueError(
                    f"Material: E and G give Poisson's ratio nu = E/(2G) - 1 = {nu}, outside "
                    f"(-1, 0.5); check the units of 'E' and 'G' (both in Pa)."
                )


#: Structural steel used by the seed paper (Table 1): rho 7833 kg/m^3, E 200 GPa, G 79.3 GPa.
STEEL = Material(rho=7833.0, E=200e9, G=79.3e9)


@pytree_dataclass(meta=("name", "shear", "rotary_inertia"))
class Shaft:
    """A shaft built from elements, as in the paper's Table 1.

    Attributes:
      name: unique name, used by the other components to refer to it.
      lengths: (n,) element lengths (m), > 0.
      outer_diameters: (n,) element outer diameters (m), > 0.
      inner_diameters: (n,) bore diameters (m), 0 <= d_i < d_o; default solid.
      material: ``Material`` of the shaft (leaves may also be (n,) arrays, one per element).
      speed_ratio: signed speed of this shaft relative to the driving speed (the first shaft is
        the driver and defaults to +1: spin about +Z). Give it for shafts that are coupled only
        by bearings (dual-spool engines); leave it ``None`` for shafts driven through gears,
        whose ratio follows from the gear geometry.
      shear, rotary_inertia: Timoshenko switches (see ``jaxrotor.elements.shaft``).
    """

    name: str
    lengths: Any
    outer_diameters: Any
    inner_diameters: Any = None
    material: Material = STEEL
    speed_ratio: Any = None
    shear: bool = True
    rotary_inertia: bool = True

    def __post_init__(self):
        owner = f"Shaft '{self.name}'"
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"Shaft: field 'name' must be a non-empty string, got {self.name!r}.")
        lengths = positive(self.lengths, "lengths", owner, unit="m")
        if np.ndim(lengths) != 1 or np.shape(lengths)[0] < 1:
            raise ValueError(f"{owner}: field 'lengths' must be a 1-D array of element lengths.")
        n = np.shape(lengths)[0]
        d_o = positive(self.outer_diameters, "outer_diameters", owner, unit="m")
        if np.shape(d_o) != (n,):
            raise ValueError(
                f"{owner}: field 'outer_diameters' has shape {np.shape(d_o)}; it needs one "
                f"diameter per element, shape ({n},) like 'lengths'."
            )
        d_i = np.zeros(n) if self.inner_diameters is None else self.inner_diameters
        d_i = positive(d_i, "inner_diameters", owner, allow_zero=True, unit="m")
        if np.shape(d_i) != (n,):
            raise ValueError(
                f"{owner}: field 'inner_diameters' has shape {np.shape(d_i)}; give shape ({n},)."
            )
        if not (is_traced(d_i) or is_traced(d_o)) and np.any(np.asarray(d_i) >= np.asarray(d_o)):
            bad = np.flatnonzero(np.asarray(d_i) >= np.asarray(d_o)).tolist()
            raise ValueError(
                f"{owner}: elements {bad} have inner_diameters >= outer_diameters; a bore must "
                f"be smaller than the outer diameter."
            )
        if not isinstance(self.material, Material):
            raise ValueError(f"{owner}: field 'material' must be a jaxrotor.Material.")
        for f in ("rho", "E", "G"):
            shape = np.shape(getattr(self.material, f))
            if shape not in ((), (n,)):
                raise ValueError(
                    f"{owner}: field 'material' has {f} of shape {shape}; give one value for the "
                    f"whole shaft or one per element, shape ({n},) like 'lengths'."
                )
        ratio = self.speed_ratio
        if ratio is not None:
            ratio = float_array(ratio, "speed_ratio", owner, shape=())
            if not is_traced(ratio) and float(ratio) == 0.0:
                raise ValueError(f"{owner}: field 'speed_ratio' must be non-zero.")
        for f in ("shear", "rotary_inertia"):
            if not isinstance(getattr(self, f), bool):
                raise ValueError(f"{owner}: field '{f}' must be True or False.")
        object.__setattr__(self, "lengths", lengths)
        object.__setattr__(self, "outer_diameters", d_o)
        object.__setattr__(self, "inner_diameters", d_i)
        object.__setattr__(self, "speed_ratio", ratio)

    @property
    def n_elements(self) -> int:
        return int(np.shape(self.lengths)[0])

    @property
    def n_nodes(self) -> int:
        return self.n_elements + 1

    def node_positions(self):
        """Axial node positions (m) from the shaft's start, shape (n_nodes,)."""
        return np.concatenate([[0.0], np.cumsum(np.asarray(self.lengths))])


@pytree_dataclass(meta=("shaft", "node"))
class Disk:
    """Rigid disk (or lumped mass) at a node: mass (kg), polar and transverse inertia (kg m^2)."""

    shaft: str
    node: int
    mass: Any
    Ip: Any
    It: Any

    def __post_init__(self):
        owner = f"Disk(shaft='{self.shaft}', node={self.node})"
        object.__setattr__(self, "mass", positive(self.mass, "mass", owner, unit="kg"))
        for f in ("Ip", "It"):
            v = positive(getattr(self, f), f, owner, allow_zero=True, unit="kg m^2")
            object.__setattr__(self, f, v)
        for f in ("mass", "Ip", "It"):
            if np.shape(getattr(self, f)) != ():
                raise ValueError(f"{owner}: field '{f}' must be a scalar.")


def _coefficient_table(obj, owner: str):
    """Validate the 8 coefficients and the optional speed table of a bearing in place."""
    speeds = obj.speeds
    if speeds is None:
        n = None
    else:
        speeds = positive(speeds, "speeds", owner, allow_zero=True, unit="rad/s")
        if np.ndim(speeds) != 1 or np.shape(speeds)[0] < 2:
            raise ValueError(
                f"{owner}: field 'speeds' must be a 1-D table of at least two speeds (rad/s); "
                f"for constant coefficients leave it None."
            )
        if not is_traced(speeds) and np.any(np.diff(np.asarray(speeds)) <= 0):
            raise ValueError(
                f"{owner}: field 'speeds' must be strictly increasing, got "
                f"{np.asarray(speeds).tolist()}; sort the table rows by speed and remove repeats."
            )
        n = np.shape(speeds)[0]
    for f in COEFFICIENTS:
        v = float_array(getattr(obj, f), f, owner)
        if n is None and np.shape(v) != ():
            raise ValueError(
                f"{owner}: field '{f}' has shape {np.shape(v)} but no 'speeds' table was given; "
                f"give a scalar, or a 'speeds' table of the same length."
            )
        if n is not None and np.shape(v) not in ((), (n,)):
            raise ValueError(
                f"{owner}: field '{f}' has shape {np.shape(v)}; with a speed table of {n} rows "
                f"give a scalar or shape ({n},)."
            )
        if n is not None and np.shape(v) == ():
            v = np.full(n, float(v)) if not is_traced(v) else v
        object.__setattr__(obj, f, v)
    object.__setattr__(obj, "speeds", speeds)
    if not isinstance(obj.clamp, bool):
        raise ValueError(f"{owner}: field 'clamp' must be True or False.")


@pytree_dataclass(meta=("shaft", "node", "clamp"))
class Bearing:
    """Bearing (or seal) to ground with 8 coefficients on the lateral DOFs of a node.

    Stiffnesses in N/m, damping in N·s/m, acting as ``f = -K [u, v] - C [u', v']``. Give scalars
    for constant coefficients, or arrays over ``speeds`` (rad/s, strictly increasing, the speed
    magnitude of the bearing's own shaft). Outside the table: error, unless ``clamp=True``.
    """

    shaft: str
    node: int
    kxx: Any = 0.0
    kxy: Any = 0.0
    kyx: Any = 0.0
    kyy: Any = 0.0
    cxx: Any = 0.0
    cxy: Any = 0.0
    cyx: Any = 0.0
    cyy: Any = 0.0
    speeds: Any = None
    clamp: bool = False

    def __post_init__(self):
        _coefficient_table(self, f"Bearing(shaft='{self.shaft}', node={self.node})")


@pytree_dataclass(meta=("shaft_a", "node_a", "shaft_b", "node_b", "speed_shaft", "clamp"))
class InterShaftBearing:
    """Bearing between a node on one shaft and a node on another (relative motion).

    ``speed_shaft``: the shaft whose speed magnitude the ``speeds`` table refers to; ``None``
    means the relative speed ``|Omega_a - Omega_b|`` (usual for inter-shaft rolling bearings).
    """

    shaft_a: str
    node_a: int
    shaft_b: str
    node_b: int
    kxx: Any = 0.0
    kxy: Any = 0.0
    kyx: Any = 0.0
    kyy: Any = 0.0
    cxx: Any = 0.0
    cxy: Any = 0.0
    cyx: Any = 0.0
    cyy: Any = 0.0
    speeds: Any = None
    speed_shaft: str | None = None
    clamp: bool = False

    def __post_init__(self):
        owner = (
            f"InterShaftBearing({self.shaft_a!r} node {self.node_a}, "
            f"{self.shaft_b!r} node {self.node_b})"
        )
        if self.shaft_a == self.shaft_b:
            raise ValueError(
                f"{owner}: both nodes are on shaft '{self.shaft_a}'; an inter-shaft bearing "
                f"joins two different shafts (use a Bearing, or model a stiffness in the shaft)."
            )
        _coefficient_table(self, owner)


@pytree_dataclass(meta=("driving_shaft", "driving_node", "driven_shaft", "driven_node"))
class GearMesh:
    """External spur gear mesh between a driving gear and a driven gear (seed Eq. A.4).

    Attributes:
      driving_shaft, driving_node: where the driving gear (gear 1, power in) sits.
      driven_shaft, driven_node: where the driven gear (gear 2) sits.
      driving_base_radius, driven_base_radius: base-circle radii r_b1, r_b2 (m). The driven
        shaft turns at -r_b1/r_b2 times the driving shaft (counter-rotation).
      stiffness: mesh stiffness k_m along the line of action (N/m).
      damping: mesh damping c_m (N·s/m), default 0.
      pressure_angle: alpha (rad), default 20 deg.
      center_angle: angle gamma (rad) of the line of centres from gear 1 to gear 2, measured from
        global +X towards +Y; default 90 deg (driven gear above the driving gear).

    The gears' own mass and inertia are not part of the mesh: model them as ``Disk``s or shaft
    elements. Use ``GearMesh.from_pitch`` to give pitch radii instead of base radii.
    """

    driving_shaft: str
    driving_node: int
    driven_shaft: str
    driven_node: int
    driving_base_radius: Any
    driven_base_radius: Any
    stiffness: Any
    damping: Any = 0.0
    pressure_angle: Any = float(np.deg2rad(20.0))
    center_angle: Any = float(np.deg2rad(90.0))

    def __post_init__(self):
        owner = (
            f"GearMesh({self.driving_shaft!r} node {self.driving_node} -> "
            f"{self.driven_shaft!r} node {self.driven_node})"
        )
        if self.driving_shaft == self.driven_shaft:
            raise ValueError(
                f"{owner}: the driving and driven gears are on the same shaft "
                f"'{self.driving_shaft}'; a mesh couples two different shafts."
            )
        for f in ("driving_base_radius", "driven_base_radius", "stiffness"):
            unit = "N/m" if f == "stiffness" else "m"
            object.__setattr__(self, f, positive(getattr(self, f), f, owner, unit=unit))
        object.__setattr__(
            self, "damping", positive(self.damping, "damping", owner, allow_zero=True)
        )
        alpha = float_array(self.pressure_angle, "pressure_angle", owner, shape=())
        if not is_traced(alpha) and not 0.0 <= float(alpha) < np.pi / 2:
            raise ValueError(
                f"{owner}: field 'pressure_angle' = {float(alpha)} rad is outside [0, pi/2); "
                f"angles are in radians (20 deg = {np.deg2rad(20):.6f} rad)."
            )
        object.__setattr__(self, "pressure_angle", alpha)
        object.__setattr__(
            self, "center_angle", float_array(self.center_angle, "center_angle", owner, shape=())
        )
        for f in ("driving_base_radius", "driven_base_radius", "stiffness", "damping"):
            if np.shape(getattr(self, f)) != ():
                raise ValueError(f"{owner}: field '{f}' must be a scalar.")

    @classmethod
    def from_pitch(
        cls, *, driving_pitch_radius, driven_pitch_radius, pressure_angle=None, **kwargs
    ) -> GearMesh:
        """Build from pitch radii: r_b = r_p cos(alpha)."""
        alpha = float(np.deg2rad(20.0)) if pressure_angle is None else pressure_angle
        return cls(
            driving_base_radius=np.float64(driving_pitch_radius) * np.cos(alpha),
            driven_base_radius=np.float64(driven_pitch_radius) * np.cos(alpha),
            pressure_angle=alpha,
            **kwargs,
        )


def fields_of(obj) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(obj))
