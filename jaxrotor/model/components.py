"""Model components: material, shafts, disks, bearings, inter-shaft bearings, gear meshes, and the
unbalances that load them.

``Material`` and ``Shaft`` live here; the other components are defined, one per module, by their
element kinds in ``jaxrotor.elements`` (the element protocol) and re-exported here.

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

from .._pytree import pytree_dataclass
from .._validate import FieldError, float_array, is_traced, positive
from ..elements.bearing import Bearing as Bearing
from ..elements.disk import Disk as Disk
from ..elements.gear import GearMesh as GearMesh
from ..elements.inter_shaft_bearing import InterShaftBearing as InterShaftBearing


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
                raise FieldError(
                    f"Material: field '{f}' has shape {np.shape(v)}; give a number, or a 1-D "
                    f"array with one value per shaft element.",
                    field=f,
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
            raise FieldError(
                f"Shaft: field 'name' must be a non-empty string, got {self.name!r}.", field="name"
            )
        lengths = positive(self.lengths, "lengths", owner, unit="m")
        if np.ndim(lengths) != 1 or np.shape(lengths)[0] < 1:
            raise FieldError(
                f"{owner}: field 'lengths' must be a 1-D array of element lengths.", field="lengths"
            )
        n = np.shape(lengths)[0]
        d_o = positive(self.outer_diameters, "outer_diameters", owner, unit="m")
        if np.shape(d_o) != (n,):
            raise FieldError(
                f"{owner}: field 'outer_diameters' has shape {np.shape(d_o)}; it needs one "
                f"diameter per element, shape ({n},) like 'lengths'.",
                field="outer_diameters",
            )
        d_i = np.zeros(n) if self.inner_diameters is None else self.inner_diameters
        d_i = positive(d_i, "inner_diameters", owner, allow_zero=True, unit="m")
        if np.shape(d_i) != (n,):
            raise FieldError(
                f"{owner}: field 'inner_diameters' has shape {np.shape(d_i)}; give shape ({n},).",
                field="inner_diameters",
            )
        if not (is_traced(d_i) or is_traced(d_o)) and np.any(np.asarray(d_i) >= np.asarray(d_o)):
            bad = np.flatnonzero(np.asarray(d_i) >= np.asarray(d_o)).tolist()
            raise ValueError(
                f"{owner}: elements {bad} have inner_diameters >= outer_diameters; a bore must "
                f"be smaller than the outer diameter."
            )
        if not isinstance(self.material, Material):
            raise FieldError(
                f"{owner}: field 'material' must be a jaxrotor.Material.", field="material"
            )
        for f in ("rho", "E", "G"):
            shape = np.shape(getattr(self.material, f))
            if shape not in ((), (n,)):
                raise FieldError(
                    f"{owner}: field 'material' has {f} of shape {shape}; give one value for the "
                    f"whole shaft or one per element, shape ({n},) like 'lengths'.",
                    field="material",
                )
        ratio = self.speed_ratio
        if ratio is not None:
            ratio = float_array(ratio, "speed_ratio", owner, shape=())
            if not is_traced(ratio) and float(ratio) == 0.0:
                raise FieldError(
                    f"{owner}: field 'speed_ratio' must be non-zero.", field="speed_ratio"
                )
        for f in ("shear", "rotary_inertia"):
            if not isinstance(getattr(self, f), bool):
                raise FieldError(f"{owner}: field '{f}' must be True or False.", field=f)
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

    def node_positions(self) -> np.ndarray:
        """Axial node positions (m) from the shaft's start, shape (n_nodes,)."""
        return np.concatenate([[0.0], np.cumsum(np.asarray(self.lengths))])


@pytree_dataclass(meta=("shaft", "node"))
class Unbalance:
    """Unbalance ``magnitude`` (kg m; 1 g mm = 1e-6 kg m) at ``angle`` (rad) on a shaft node.

    The angle is the unbalance's position in global axes at t = 0, measured from +X towards +Y;
    unbalances on different shafts with the same angle are "in phase" (as in the seed paper).
    """

    shaft: str
    node: int
    magnitude: Any
    angle: Any = 0.0

    def __post_init__(self):
        owner = f"Unbalance(shaft={self.shaft!r}, node={self.node})"
        m = positive(self.magnitude, "magnitude", owner, allow_zero=True, unit="kg m")
        a = float_array(self.angle, "angle", owner)
        for f, v in (("magnitude", m), ("angle", a)):
            if np.shape(v) != ():
                raise FieldError(f"{owner}: field '{f}' must be a scalar.", field=f)
        object.__setattr__(self, "magnitude", m)
        object.__setattr__(self, "angle", a)


def fields_of(obj: Any) -> tuple[str, ...]:
    """The dataclass field names of a component."""
    return tuple(f.name for f in dataclasses.fields(obj))
