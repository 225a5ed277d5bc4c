"""Spur gear mesh coupling lateral and torsional motion (Lee, Ha & Choi 2003; seed Eq. A.4).

DOFs coupled (global axes, both twists positive about the same global +Z axis)::

    q = [u1, v1, u2, v2, theta_z1, theta_z2]

gear 1 = driving gear (on the driving shaft), gear 2 = driven gear. With the line-of-action unit
vector n = (cos psi, sin psi), the mesh compression is ``delta = h . q`` with::

    h = [cos psi, sin psi, -cos psi, -sin psi, s r_b1, s r_b2]

and ``K = k_m h h^T``, ``C = c_m h h^T`` (rank one). Geometry: with the line of centres from gear 1
to gear 2 at angle gamma from +X and pressure angle alpha, ``psi = gamma + s (pi/2 - alpha)``,
where ``s = +1`` if the driving gear spins about +Z and ``s = -1`` if it spins about -Z (the loaded
flank is mirrored). Derivation: the line of action is tangent to base circle 1 at T1 with
``(T1 x n)_z = s r_b1`` and to base circle 2 at T2 with ``((T2 - O2) x n)_z = -s r_b2``, so
``delta = n.(x1 - x2) + s (r_b1 theta_z1 + r_b2 theta_z2)``. For psi = 90 deg, s = +1 this is the
paper's pressure-line matrix (A.4) exactly. A rigid mesh (delta = 0, no lateral motion) gives
``r_b1 theta_z1 = -r_b2 theta_z2``: the shafts counter-rotate with speed ratio r_b1/r_b2.
The tilts theta_x, theta_y do not couple for spur gears.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Hashable, Mapping
from typing import Any, NoReturn

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from .. import dofs, units
from .._pytree import pytree_dataclass
from .._validate import FieldError, float_array, is_traced, positive
from .protocol import ElementKind, Field, register


def line_of_action_angle(
    pressure_angle: ArrayLike, center_angle: ArrayLike, flank_sign: ArrayLike
) -> ArrayLike:
    """psi = gamma + s (pi/2 - alpha) (rad)."""
    return center_angle + flank_sign * (jnp.pi / 2 - pressure_angle)


def mesh_vector(
    base_radius_1: ArrayLike,
    base_radius_2: ArrayLike,
    pressure_angle: ArrayLike,
    center_angle: ArrayLike,
    flank_sign: ArrayLike,
) -> jax.Array:
    """The mesh vector h (6,) on ``[u1, v1, u2, v2, theta_z1, theta_z2]``."""
    psi = line_of_action_angle(pressure_angle, center_angle, flank_sign)
    c, s_ = jnp.cos(psi), jnp.sin(psi)
    return jnp.stack([c, s_, -c, -s_, flank_sign * base_radius_1, flank_sign * base_radius_2])


def gear_mesh_element(
    base_radius_1: ArrayLike,
    base_radius_2: ArrayLike,
    pressure_angle: ArrayLike,
    center_angle: ArrayLike,
    stiffness: ArrayLike,
    damping: ArrayLike,
    flank_sign: ArrayLike,
) -> tuple[jax.Array, jax.Array]:
    """``(K, C)`` (6 x 6 each) of ONE spur mesh on ``[u1, v1, u2, v2, theta_z1, theta_z2]``."""
    h = mesh_vector(base_radius_1, base_radius_2, pressure_angle, center_angle, flank_sign)
    hh = jnp.outer(h, h)
    return stiffness * hh, damping * hh


def mesh_deflection_force(
    base_radius_1: ArrayLike,
    base_radius_2: ArrayLike,
    pressure_angle: ArrayLike,
    center_angle: ArrayLike,
    stiffness: ArrayLike,
    damping: ArrayLike,
    flank_sign: ArrayLike,
) -> tuple[jax.Array, jax.Array]:
    """``(f0, f1)`` (6,) complex: the force of a prescribed mesh deflection, per unit amplitude.

    A geometric deviation of the mesh adds a prescribed deflection ``epsilon(t)`` along the line
    of action to the elastic one, so that the tooth compression is ``delta = h . q + epsilon``
    (``h`` from ``mesh_vector``). The mesh force ``W = k_m delta + c_m delta'`` acts on the mesh
    DOFs as ``-W h`` (the generalised force of the mesh potential ``k_m delta^2 / 2``, minus its
    gradient in ``q``), of which ``-(k_m h h^T q + c_m h h^T q')`` is the element's ``K`` and
    ``C`` (seed Eq. A.4). What is left is the excitation ``-h (k_m epsilon + c_m epsilon')``;
    for ``epsilon = Re(E e^{i w t})`` its complex amplitude is ``(f0 + w f1) E`` with::

        f0 = -k_m h,        f1 = -i c_m h

    on ``[u1, v1, u2, v2, theta_z1, theta_z2]``. Two sources
    (``jaxrotor.analysis.gear_excitation``):

    * runout: a gear's geometric centre (its base circle's centre) at ``e_j(t)`` from its shaft
      axis, turning with the shaft, so the base-circle centre of gear j is at ``x_j + e_j`` and
      Eq. A.4's ``n . (x1 - x2)`` becomes ``n . (x1 + e_1 - x2 - e_2)``:
      ``epsilon = n . (e_1 - e_2)``. Neglected: the tangent point's slide along the line of
      action (no compression, first order) and the change of the torque arm ``r_b`` by the
      eccentricity's normal component, a torque ``W_s e`` that is ``W_s / (k_m r_b)`` (~1e-4
      for industrial meshes) of the force kept;
    * static transmission error ``e(t)`` (unloaded, geometric: profile and spacing deviations,
      tip relief), positive where it removes compression: ``W = k_m (delta - e) + c_m (delta'
      - e')`` (Ozguven & Houser, J. Sound Vib. 121 (1988) 383), so ``epsilon = -e``.
    """
    h = mesh_vector(base_radius_1, base_radius_2, pressure_angle, center_angle, flank_sign)
    return -stiffness * h + 0j, -1j * damping * h


#: How far (relative) the base-radius ratio r_b1/r_b2 may be from the tooth ratio z1/z2 when both
#: are given: radii stated to 4 significant digits are each within 5e-4 of the exact
#: ``m z cos(alpha)/2``, so their ratio is within 1e-3 (ROSS's two-shaft example: 1.7e-4).
TOOTH_RATIO_RTOL = 1e-3


@pytree_dataclass(
    meta=(
        "driving_shaft",
        "driving_node",
        "driven_shaft",
        "driven_node",
        "driving_teeth",
        "driven_teeth",
    )
)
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
      driving_teeth, driven_teeth: tooth counts z1, z2 (optional, both or neither; static
        ints). When given, the driven shaft turns at exactly -z1/z2 times the driving shaft
        (ROSS's ``gear_ratio``), and the base radii must agree with z1/z2 to
        ``TOOTH_RATIO_RTOL`` (they still set the mesh geometry).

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
    driving_teeth: int | None = None
    driven_teeth: int | None = None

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
            raise FieldError(
                f"{owner}: field 'pressure_angle' = {float(alpha)} rad is outside [0, pi/2); "
                f"angles are in radians (20 deg = {np.deg2rad(20):.6f} rad).",
                field="pressure_angle",
            )
        object.__setattr__(self, "pressure_angle", alpha)
        object.__setattr__(
            self, "center_angle", float_array(self.center_angle, "center_angle", owner, shape=())
        )
        for f in ("driving_base_radius", "driven_base_radius", "stiffness", "damping"):
            if np.shape(getattr(self, f)) != ():
                raise FieldError(f"{owner}: field '{f}' must be a scalar.", field=f)
        _check_teeth(self, owner)

    def ratio_terms(self, xp: Any = np) -> tuple[Any, Any]:
        """``(a, b)`` with driven speed = -(a/b) x driving speed: the tooth counts when given
        (exact), else the base radii (``xp``: ``np`` or ``jnp`` for traced radii)."""
        if self.driving_teeth is not None:
            return xp.float64(self.driving_teeth), xp.float64(self.driven_teeth)
        return xp.asarray(self.driving_base_radius), xp.asarray(self.driven_base_radius)

    @classmethod
    def from_pitch(
        cls,
        *,
        driving_pitch_radius: ArrayLike,
        driven_pitch_radius: ArrayLike,
        pressure_angle: ArrayLike | None = None,
        **kwargs: Any,
    ) -> GearMesh:
        """Build from pitch radii: r_b = r_p cos(alpha)."""
        alpha = float(np.deg2rad(20.0)) if pressure_angle is None else pressure_angle
        return cls(
            driving_base_radius=np.float64(driving_pitch_radius) * np.cos(alpha),
            driven_base_radius=np.float64(driven_pitch_radius) * np.cos(alpha),
            pressure_angle=alpha,
            **kwargs,
        )


def _check_teeth(mesh: GearMesh, owner: str) -> None:
    """Tooth counts: both or neither, positive ints, and the base radii agree with their ratio."""
    z1, z2 = mesh.driving_teeth, mesh.driven_teeth
    if z1 is None and z2 is None:
        return
    for f, z in (("driving_teeth", z1), ("driven_teeth", z2)):
        if z is None:
            raise FieldError(
                f"{owner}: give both 'driving_teeth' and 'driven_teeth' or neither.", field=f
            )
        if isinstance(z, bool) or not isinstance(z, int | np.integer) or z < 1:
            raise FieldError(
                f"{owner}: field '{f}' must be a positive integer, got {z!r}.", field=f
            )
    object.__setattr__(mesh, "driving_teeth", int(z1))
    object.__setattr__(mesh, "driven_teeth", int(z2))
    rb1, rb2 = mesh.driving_base_radius, mesh.driven_base_radius
    if is_traced(rb1) or is_traced(rb2):
        return
    radii, teeth = float(rb1) / float(rb2), z1 / z2
    if abs(radii / teeth - 1.0) > TOOTH_RATIO_RTOL:
        raise FieldError(
            f"{owner}: the base radii give the ratio r_b1/r_b2 = {radii:.7g} but the tooth counts "
            f"give z1/z2 = {z1}/{z2} = {teeth:.7g} ({abs(radii / teeth - 1.0):.2e} apart, more "
            f"than TOOTH_RATIO_RTOL = {TOOTH_RATIO_RTOL:g}); gears in mesh have base radii in "
            f"the ratio of their teeth. Check the radii and the tooth counts.",
            field="driving_teeth",
        )


class GearMeshKind(ElementKind):
    """The ``gear`` kind: two nodes on two shafts, lateral-torsional; it sets the driven shaft's
    speed ratio and is dropped in the uncoupled model."""

    name = "gear"
    component = GearMesh
    field = "gears"
    label = "gear meshes"
    nodes = (("driving_shaft", "driving_node"), ("driven_shaft", "driven_node"))
    uncoupled = "drop"
    sets_speed_ratio = True
    join = " -> "
    schema = (
        Field("driving_shaft", "shaft", required=True),
        Field("driving_node", "node", required=True),
        Field("driven_shaft", "shaft", required=True),
        Field("driven_node", "node", required=True),
        Field("driving_base_radius", "num", unit="mm", check="positive"),
        Field("driven_base_radius", "num", unit="mm", check="positive"),
        Field("driving_pitch_radius", "num", unit="mm", check="positive", write=False),
        Field("driven_pitch_radius", "num", unit="mm", check="positive", write=False),
        Field("stiffness", "num", required=True, check="positive", doc="N/m"),
        Field("damping", "num", default=0.0, check="nonneg", doc="N s/m"),
        Field("pressure_angle", "num", unit="deg", default=20.0),
        Field("center_angle", "num", unit="deg", default=90.0),
        Field("driving_teeth", "int", doc="tooth count z1 (optional; sets the speed ratio)"),
        Field("driven_teeth", "int", doc="tooth count z2 (optional, with driving_teeth)"),
    )

    def owner(self, item: GearMesh) -> str:
        return f"GearMesh({item.driving_shaft!r} -> {item.driven_shaft!r})"

    def element_dofs(self, first: tuple[int, ...]) -> np.ndarray:
        """``[u1, v1, u2, v2, theta_z1, theta_z2]`` (the kernel's order)."""
        a, b = (dofs.node_dofs(f) for f in first)
        t = dofs.TRANSLATION
        return np.r_[a[t], b[t], a[dofs.TORSION], b[dofs.TORSION]]

    def params(self, item: GearMesh) -> Mapping[str, Any]:
        return {
            f: getattr(item, f)
            for f in (
                "driving_base_radius",
                "driven_base_radius",
                "pressure_angle",
                "center_angle",
                "stiffness",
                "damping",
            )
        }

    def constants(self, item: GearMesh, spin: Mapping[str, int]) -> Mapping[str, float]:
        return {"flank": float(spin[item.driving_shaft])}

    def kernel(self, p: Mapping[str, Any], ratios: Any, speed: Any, group: Hashable) -> dict:
        k, c = gear_mesh_element(
            p["driving_base_radius"],
            p["driven_base_radius"],
            p["pressure_angle"],
            p["center_angle"],
            p["stiffness"],
            p["damping"],
            p["flank"],
        )
        return {"K": k, "C": c}

    def deflection_force(self, p: Mapping[str, Any]) -> tuple[jax.Array, jax.Array]:
        """``(f0, f1)`` of ``mesh_deflection_force`` for ONE element's ``params`` and
        ``constants``: the force ``(f0 + w f1) E`` on ``element_dofs`` of a prescribed mesh
        deflection ``Re(E e^{i w t})`` (runout, transmission error)."""
        return mesh_deflection_force(
            p["driving_base_radius"],
            p["driven_base_radius"],
            p["pressure_angle"],
            p["center_angle"],
            p["stiffness"],
            p["damping"],
            p["flank"],
        )

    def line_of_action(self, p: Mapping[str, Any]) -> jax.Array:
        """The unit vector ``n = (cos psi, sin psi)`` along which the deflection is measured."""
        psi = line_of_action_angle(p["pressure_angle"], p["center_angle"], p["flank"])
        return jnp.stack([jnp.cos(psi), jnp.sin(psi)])

    def uncouple(self, item: GearMesh) -> None:
        return None

    def zeroed(self, item: GearMesh) -> GearMesh:
        """Stiffness and damping 0; the radii stay (they set the speed ratios)."""
        out = copy.copy(item)
        object.__setattr__(out, "stiffness", item.stiffness * 0.0)
        object.__setattr__(out, "damping", item.damping * 0.0)
        return out

    def from_file(
        self,
        values: dict[str, Any],
        raw: dict[str, Any],
        fail: Callable[[str | None, str], NoReturn],
    ) -> GearMesh:
        """Base radii from ``*_base_radius_mm`` or ``*_pitch_radius_mm`` (exactly one per gear:
        ``r_b = r_p cos(alpha)``)."""
        alpha_deg = raw.get("pressure_angle_deg", 20.0)
        if not 0.0 <= alpha_deg < 90.0:
            fail("pressure_angle_deg", f"must be in [0, 90) deg, got {alpha_deg!r}.")
        alpha = values["pressure_angle"]
        for side in ("driving", "driven"):
            base, pitch = raw.get(f"{side}_base_radius_mm"), raw.get(f"{side}_pitch_radius_mm")
            if (base is None) == (pitch is None):
                fail(
                    f"{side}_base_radius_mm" if base is not None else None,
                    f"give exactly one of '{side}_base_radius_mm' and "
                    f"'{side}_pitch_radius_mm' (base = pitch x cos(pressure angle)).",
                )
            values.pop(f"{side}_pitch_radius", None)
            values[f"{side}_base_radius"] = units.mm_to_m(
                base if base is not None else pitch * math.cos(alpha)
            )
        return GearMesh(**values)


GEAR = register(GearMeshKind())
