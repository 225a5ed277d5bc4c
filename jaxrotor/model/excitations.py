"""Gear excitations as inputs beside the unbalances: runout and static transmission error.

Like ``Unbalance``, they are inputs of a response, not parts of the system: they name a gear mesh
of the system by its index in ``System.gears`` and are turned into forces through the mesh
element (``jaxrotor.elements.gear.mesh_deflection_force``) by
``jaxrotor.analysis.gear_excitation``. Magnitudes are leaves (differentiable); the mesh index,
the gear and the tooth count are static.
"""

from __future__ import annotations

import dataclasses
from typing import Any, NamedTuple

import numpy as np

from .._pytree import pytree_dataclass
from .._validate import FieldError, float_array, positive

GEARS = ("driving", "driven")


def _mesh_index(mesh: Any, owner: str) -> int:
    if isinstance(mesh, bool) or not isinstance(mesh, int | np.integer) or mesh < 0:
        raise FieldError(
            f"{owner}: field 'mesh' must be the index (int >= 0) of a gear mesh in "
            f"System.gears, got {mesh!r}.",
            field="mesh",
        )
    return int(mesh)


@pytree_dataclass(meta=("mesh", "gear"))
class GearRunout:
    """Geometric eccentricity (runout) of one gear of a mesh.

    The gear's geometric centre (its base circle's centre) sits ``magnitude`` (m) from its shaft
    axis, in the direction ``angle`` (rad, global axes at t = 0, from +X towards +Y; the same
    convention as ``Unbalance``), and turns with its shaft. It excites the mesh at that shaft's
    running frequency (``jaxrotor.analysis.gear_excitation``).

    Attributes:
      mesh: index of the gear mesh in ``System.gears``.
      gear: ``"driving"`` or ``"driven"``.
      magnitude: eccentricity e (m) >= 0; a gear's radial runout (total indicated) is 2 e.
      angle: direction of the eccentricity at t = 0 (rad).
    """

    mesh: int = 0
    gear: str = "driving"
    magnitude: Any = 0.0
    angle: Any = 0.0

    def __post_init__(self):
        owner = f"GearRunout(mesh={self.mesh!r}, gear={self.gear!r})"
        object.__setattr__(self, "mesh", _mesh_index(self.mesh, owner))
        if self.gear not in GEARS:
            raise FieldError(
                f"{owner}: field 'gear' must be 'driving' or 'driven', got {self.gear!r}.",
                field="gear",
            )
        m = positive(self.magnitude, "magnitude", owner, allow_zero=True, unit="m")
        a = float_array(self.angle, "angle", owner)
        for f, v in (("magnitude", m), ("angle", a)):
            if np.shape(v) != ():
                raise FieldError(f"{owner}: field '{f}' must be a scalar.", field=f)
        object.__setattr__(self, "magnitude", m)
        object.__setattr__(self, "angle", a)


def _check_series(obj: Any, owner: str, unit: str) -> None:
    """Validate and convert the fields of a Fourier series at the tooth-mesh frequency: mesh,
    teeth (or None), amplitudes (non-empty 1-D, >= 0, ``unit``), phases (as many; default 0)."""
    object.__setattr__(obj, "mesh", _mesh_index(obj.mesh, owner))
    z = obj.teeth
    if z is not None:
        if isinstance(z, bool) or not isinstance(z, int | np.integer) or z < 1:
            raise FieldError(
                f"{owner}: field 'teeth' must be the driving gear's tooth count (int >= 1), or "
                f"None for the mesh's own (GearMesh.driving_teeth), got {z!r}.",
                field="teeth",
            )
        object.__setattr__(obj, "teeth", int(z))
    a = positive(obj.amplitudes, "amplitudes", owner, allow_zero=True, unit=unit)
    if np.ndim(a) != 1 or np.shape(a)[0] == 0:
        raise FieldError(
            f"{owner}: field 'amplitudes' must be a non-empty 1-D array (one amplitude per "
            f"mesh-frequency harmonic n = 1..N, {unit}), got shape {np.shape(a)}.",
            field="amplitudes",
        )
    n = np.shape(a)[0]
    p = np.zeros(n) if obj.phases is None else float_array(obj.phases, "phases", owner)
    if np.shape(p) != (n,):
        raise FieldError(
            f"{owner}: field 'phases' must have one phase per amplitude ({n}), got shape "
            f"{np.shape(p)}.",
            field="phases",
        )
    object.__setattr__(obj, "amplitudes", a)
    object.__setattr__(obj, "phases", p)


@pytree_dataclass(meta=("mesh", "teeth"))
class TransmissionError:
    """Static (unloaded, geometric) transmission error of a mesh as a Fourier series.

    ``e(t) = sum_n a_n cos(n z_1 theta_1(t) + phi_n)``, n = 1..N, with ``theta_1 = |Omega_1| t``
    the angle the driving gear has turned and ``z_1`` its tooth count: harmonic n has the
    frequency ``n z_1 |Omega_1|`` (the tooth-mesh frequency and its harmonics). ``e`` is measured
    along the line of action, positive where it removes tooth compression (tip relief, a profile
    deviation into the material): the mesh force is ``k_m (delta - e) + c_m (delta' - e')``.

    Attributes:
      mesh: index of the gear mesh in ``System.gears``.
      teeth: z_1, the number of teeth of the mesh's driving gear (int >= 1); None (the
        default): the mesh's own ``GearMesh.driving_teeth``, taken by ``with_mesh_teeth`` when
        the excitation meets its system (an error if the mesh has none, or a different count).
      amplitudes: (N,) a_n >= 0 (m), zero to peak.
      phases: (N,) phi_n (rad), default 0.
    """

    mesh: int = 0
    teeth: int | None = None
    amplitudes: Any = ()
    phases: Any = None

    def __post_init__(self):
        _check_series(self, f"TransmissionError(mesh={self.mesh!r})", "m")

    @property
    def n_harmonics(self) -> int:
        return int(np.shape(self.amplitudes)[0])


@pytree_dataclass(meta=("mesh", "teeth"))
class MeshStiffnessVariation:
    """Periodic mesh stiffness ``k_m(t) = k_bar + sum_n k_n cos(n z_1 theta_1(t) + phi_n)``.

    ``k_bar`` is the mesh's own ``GearMesh.stiffness``; ``theta_1 = |Omega_1| t`` as for
    ``TransmissionError``, so harmonic n varies at ``n z_1 |Omega_1|`` (the tooth-pair
    alternation of the contact ratio; ``jaxrotor.analysis.mesh_variation``).

    Attributes:
      mesh: index of the gear mesh in ``System.gears``.
      teeth: z_1, the driving gear's tooth count (int >= 1); None (the default): the mesh's
        own, as for ``TransmissionError``.
      amplitudes: (N,) k_n >= 0 (N/m).
      phases: (N,) phi_n (rad), default 0.
    """

    mesh: int = 0
    teeth: int | None = None
    amplitudes: Any = ()
    phases: Any = None

    def __post_init__(self):
        _check_series(self, f"MeshStiffnessVariation(mesh={self.mesh!r})", "N/m")

    @property
    def n_harmonics(self) -> int:
        return int(np.shape(self.amplitudes)[0])


def with_mesh_teeth(system: Any, item: Any, owner: str | None = None) -> Any:
    """``item`` (a ``TransmissionError`` or ``MeshStiffnessVariation``) with its tooth count
    settled against its mesh ``system.gears[item.mesh]``: ``teeth=None`` takes the mesh's
    ``driving_teeth``; a count given by both must agree. Raises ``ValueError`` (a
    ``FieldError`` on 'teeth') naming the mesh and the fix: a mesh index outside
    ``System.gears``, no count on either, or two different counts. ``owner`` names the item in
    the message (default: its class and mesh)."""
    name = type(item).__name__
    owner = owner or f"{name}(mesh={item.mesh})"
    gears = system.gears
    if item.mesh >= len(gears):
        raise FieldError(
            f"{owner}: the system has {len(gears)} gear mesh(es) (indices 0..{len(gears) - 1} "
            f"of System.gears).",
            field="mesh",
        )
    z_mesh = gears[item.mesh].driving_teeth
    if item.teeth is None:
        if z_mesh is None:
            raise FieldError(
                f"{owner}: no tooth count: give 'teeth' (z_1, the driving gear's) or the "
                f"GearMesh's driving_teeth and driven_teeth.",
                field="teeth",
            )
        return dataclasses.replace(item, teeth=z_mesh)
    if z_mesh is not None and item.teeth != z_mesh:
        raise FieldError(
            f"{owner}: 'teeth' = {item.teeth} but its GearMesh has driving_teeth = {z_mesh}; "
            f"the excitation's period is the driving gear's tooth pitch. Give the same count "
            f"or leave 'teeth' out (None: the mesh's).",
            field="teeth",
        )
    return item


class GearExcitations(NamedTuple):
    """The gear excitations of a model (SI): inputs of ``jaxrotor.gear_response`` and
    ``jaxrotor.analysis.mesh_variation.parametric_response``, held by ``Model.gear_excitations``
    and the model file's ``[[gear_runout]]``, ``[[transmission_error]]`` and
    ``[[mesh_stiffness_variation]]`` tables.

    Attributes:
      runouts: ``GearRunout`` s.
      transmission_errors: ``TransmissionError`` s.
      torque: N m on each mesh's driving gear (``GearResponse.dynamic_factor``), or None.
      variations: ``MeshStiffnessVariation`` s (at most one per mesh).
    """

    runouts: tuple[GearRunout, ...] = ()
    transmission_errors: tuple[TransmissionError, ...] = ()
    torque: float | None = None
    variations: tuple[MeshStiffnessVariation, ...] = ()

    @property
    def empty(self) -> bool:
        """Nothing given (no runout, transmission error, variation or torque)."""
        return not (self.runouts or self.transmission_errors or self.variations) and (
            self.torque is None
        )
