"""Shaft coupling between the end of one shaft and the start of the next: the ``coupling`` kind.

A flexible coupling (gear, disc, diaphragm or elastomer coupling) joins two shafts that turn as
one. Between node a on one shaft and node b on the other it adds, on each node's DOFs
``[u, v, theta_x, theta_y, theta_z]`` (``jaxrotor.dofs``):

* stiffness and damping on the relative motion, one value per DOF (no cross terms)::

      K = [[k, -k], [-k, k]],   k = diag(kt_x, kt_y, kr_x, kr_y, kr_z)

  and ``C`` alike (``ct_x, ct_y, cr_x, cr_y, cr_z``): ``kt`` translational (N/m), ``kr``
  rotational (N m/rad; ``kr_z`` torsional);
* the mass and inertia of each half, as a rigid disk at its node (``jaxrotor.elements.disk``):
  ``M = diag(m, m, I_t, I_t, I_p)`` on each side and the gyroscopic ``I_p [[0, 1], [-1, 0]]``
  on ``[theta_x, theta_y]``, per rad/s of its own shaft's signed speed.

This is the element of ROSS's ``CouplingElement`` (ROSS 2.3.0) without its axial DOF
(``kt_z``, ``ct_z``): the importer (``jaxrotor.io.ross``) maps one to the other, docs/ross.md.

The two shafts turn at the same speed (``ElementKind.same_speed``): a shaft without a speed of
its own takes the speed of the shaft it is coupled to, so a motor coupled to a compressor needs
no ``speed_ratio``; where both have one (``jaxrotor.uncoupled`` gives every shaft its ratio),
they must agree to ``RATIO_RTOL`` at every analysis (``check_speeds``). Each shaft keeps its
own harmonic in ``jaxrotor.unbalance_response`` (``Response.amplitudes``: harmonic k is shaft
k's), so the unbalances of two coupled shafts give two harmonics at the same frequency, whose
sum is the response.
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from .. import dofs
from .._pytree import pytree_dataclass
from .._validate import FieldError, positive
from .disk import disk_element
from .protocol import ElementKind, Field, register
from .ross_hook import Getter, RossContext, RossHook, node_number

#: The stiffnesses (N/m, N m/rad) on ``[u, v, theta_x, theta_y, theta_z]``, in that order.
STIFFNESSES = ("kt_x", "kt_y", "kr_x", "kr_y", "kr_z")
#: The dampings (N s/m, N m s/rad), in the same order.
DAMPINGS = ("ct_x", "ct_y", "cr_x", "cr_y", "cr_z")
#: Mass (kg) and polar and transverse inertia (kg m^2) of each half (``_a``: node a's).
MASSES = ("mass_a", "Ip_a", "It_a", "mass_b", "Ip_b", "It_b")
#: Coupled shafts with speed ratios of their own must agree to this relative tolerance. Equal
#: ratios are copies of one number (``jaxrotor.uncoupled``) or the same ratio computed along two
#: paths of a few operations each (a few ulp); 1e-12 leaves room for that and for a ratio
#: written with 13 significant digits, while a real speed difference (slip) is far larger.
RATIO_RTOL = 1e-12

if tuple(dofs.NAMES) != ("u", "v", "theta_x", "theta_y", "theta_z"):  # STIFFNESSES' order
    raise ImportError("jaxrotor.elements.coupling: STIFFNESSES follow jaxrotor.dofs.NAMES.")

_UNITS = {"kt": "N/m", "kr": "N m/rad", "ct": "N s/m", "cr": "N m s/rad"}


def coupling_element(p: Mapping[str, Any], ratios: Any) -> dict[str, jax.Array]:
    """``{"M", "K", "C", "G"}`` (10 x 10 each, on ``[node a's DOFs, node b's DOFs]``) of ONE
    coupling from its parameters ``p`` (the component's fields) and the signed speed ratios
    ``(r_a, r_b)`` of its two shafts; ``G`` per unit driving speed."""

    def relative(names: tuple[str, ...]) -> jax.Array:
        k = jnp.diag(jnp.stack([jnp.asarray(p[n], dtype=jnp.float64) for n in names]))
        return jnp.block([[k, -k], [-k, k]])

    m_a, g_a = disk_element(p["mass_a"], p["Ip_a"], p["It_a"])
    m_b, g_b = disk_element(p["mass_b"], p["Ip_b"], p["It_b"])
    zero = jnp.zeros((dofs.PER_NODE, dofs.PER_NODE))
    return {
        "M": jnp.block([[m_a, zero], [zero, m_b]]),
        "K": relative(STIFFNESSES),
        "C": relative(DAMPINGS),
        "G": jnp.block([[g_a * ratios[0], zero], [zero, g_b * ratios[1]]]),
    }


@pytree_dataclass(meta=("shaft_a", "node_a", "shaft_b", "node_b"))
class Coupling:
    """Shaft coupling between node ``node_a`` of ``shaft_a`` and node ``node_b`` of ``shaft_b``
    (two different shafts that turn as one; module docstring).

    Attributes:
      shaft_a, node_a, shaft_b, node_b: the two nodes (usually the end of one shaft and the
        start of the next).
      kt_x, kt_y: translational stiffness on ``u_a - u_b``, ``v_a - v_b`` (N/m), >= 0.
      kr_x, kr_y: rotational (angular misalignment) stiffness on ``theta_x``, ``theta_y``
        (N m/rad), >= 0.
      kr_z: torsional stiffness on ``theta_z_a - theta_z_b`` (N m/rad), >= 0.
      ct_x, ct_y, cr_x, cr_y, cr_z: the dampings on the same motions (N s/m, N m s/rad), >= 0.
      mass_a, Ip_a, It_a: mass (kg), polar and transverse inertia (kg m^2) of the half at node a,
        >= 0; ``mass_b``, ``Ip_b``, ``It_b`` the half at node b. Default 0 (give the hubs as
        ``Disk``s instead, if you prefer).

    Example:
      >>> import jaxrotor as jr
      >>> motor = jr.Shaft("motor", lengths=[0.3] * 2, outer_diameters=[0.08] * 2)
      >>> pump = jr.Shaft("pump", lengths=[0.2] * 3, outer_diameters=[0.06] * 3)
      >>> c = jr.Coupling("motor", 2, "pump", 0, kt_x=1e7, kt_y=1e7, kr_z=5e4, mass_a=3.0)
      >>> system = jr.System(shafts=[motor, pump], elements=[c])
      >>> [float(r) for r in system.speed_ratios()]  # the pump turns with the motor
      [1.0, 1.0]
    """

    shaft_a: str
    node_a: int
    shaft_b: str
    node_b: int
    kt_x: Any = 0.0
    kt_y: Any = 0.0
    kr_x: Any = 0.0
    kr_y: Any = 0.0
    kr_z: Any = 0.0
    ct_x: Any = 0.0
    ct_y: Any = 0.0
    cr_x: Any = 0.0
    cr_y: Any = 0.0
    cr_z: Any = 0.0
    mass_a: Any = 0.0
    Ip_a: Any = 0.0
    It_a: Any = 0.0
    mass_b: Any = 0.0
    Ip_b: Any = 0.0
    It_b: Any = 0.0

    def __post_init__(self):
        owner = (
            f"Coupling({self.shaft_a!r} node {self.node_a}, {self.shaft_b!r} node {self.node_b})"
        )
        if self.shaft_a == self.shaft_b:
            raise ValueError(
                f"{owner}: both nodes are on shaft '{self.shaft_a}'; a coupling joins two "
                f"different shafts (split the shaft in two where the coupling sits)."
            )
        for f in (*STIFFNESSES, *DAMPINGS, *MASSES):
            unit = _UNITS.get(f[:2], "kg" if f.startswith("mass") else "kg m^2")
            v = positive(getattr(self, f), f, owner, allow_zero=True, unit=unit)
            if np.shape(v) != ():
                raise FieldError(f"{owner}: field '{f}' must be a scalar.", field=f)
            object.__setattr__(self, f, v)


# ------------------------------------------------------------------ ROSS import (io.ross)
def _ross_coupling_record(get: Getter, owner: str, cls: str) -> dict[str, Any]:
    """A ROSS ``CouplingElement``: ``Id`` not given (0) is ``Ip / 2``, as ROSS sets it."""
    rec: dict[str, Any] = {"owner": owner, "n": get("n")}
    for k in ("m_l", "m_r", "Ip_l", "Ip_r", *STIFFNESSES, *DAMPINGS, "kt_z", "ct_z"):
        rec[k] = float(get(k, 0.0) or 0.0)
    for side in ("l", "r"):
        rec[f"Id_{side}"] = float(get(f"Id_{side}", 0.0) or rec[f"Ip_{side}"] / 2)
    return rec


def _ross_coupling(rec: dict, ctx: RossContext) -> tuple[Coupling, ...]:
    """``CouplingElement(n, ...)`` (ROSS nodes n and n + 1) -> a ``Coupling`` between the
    jaxrotor shafts the importer split the ROSS rotor into there (``RossContext.node_at``); the
    axial ``kt_z``, ``ct_z`` are dropped (ROSS's axial DOF couples to nothing else)."""
    n = node_number(rec["n"], rec["owner"])
    (sa, na), (sb, nb) = ctx.node_at(n), ctx.node_at(n + 1)
    if rec["kt_z"] or rec["ct_z"]:
        ctx.assume(
            f"{rec['owner']}: axial kt_z={rec['kt_z']} N/m, ct_z={rec['ct_z']} N s/m dropped "
            f"(no axial DOF; ROSS's axial motion couples to nothing else)."
        )
    return (
        Coupling(
            sa,
            na,
            sb,
            nb,
            **{k: rec[k] for k in (*STIFFNESSES, *DAMPINGS)},
            mass_a=rec["m_l"],
            Ip_a=rec["Ip_l"],
            It_a=rec["Id_l"],
            mass_b=rec["m_r"],
            Ip_b=rec["Ip_r"],
            It_b=rec["Id_r"],
        ),
    )


class CouplingKind(ElementKind):
    """The ``coupling`` kind: two nodes on two shafts turning as one, all five DOFs of each;
    kept in the uncoupled model (it is not a gear mesh)."""

    name = "coupling"
    component = Coupling
    label = "couplings"
    nodes = (("shaft_a", "node_a"), ("shaft_b", "node_b"))
    same_speed = True
    join = " = "
    schema = (
        Field("shaft_a", "shaft", required=True),
        Field("node_a", "node", required=True),
        Field("shaft_b", "shaft", required=True),
        Field("node_b", "node", required=True),
        *(
            Field(f, "num", default=0.0, check="nonneg", doc=_UNITS[f[:2]])
            for f in (*STIFFNESSES, *DAMPINGS)
        ),
        *(
            Field(f, "num", default=0.0, check="nonneg", doc="kg" if "mass" in f else "kg m^2")
            for f in MASSES
        ),
    )
    ross = (
        RossHook(
            ("CouplingElement",),
            _ross_coupling_record,
            _ross_coupling,
            "couplings",
            shaft_slot=True,
        ),
    )

    def owner(self, item: Coupling) -> str:
        return f"Coupling({item.shaft_a!r} node {item.node_a}, {item.shaft_b!r} node {item.node_b})"

    def params(self, item: Coupling) -> Mapping[str, Any]:
        return {f: getattr(item, f) for f in (*STIFFNESSES, *DAMPINGS, *MASSES)}

    def kernel(self, p: Mapping[str, Any], ratios: Any, speed: Any, group: Hashable) -> dict:
        return coupling_element(p, ratios)

    def check_speeds(self, item: Coupling, speeds: np.ndarray, ratios: np.ndarray) -> None:
        """The two shafts' speed ratios agree to ``RATIO_RTOL`` (they turn as one)."""
        r_a, r_b = (float(r) for r in ratios)
        if abs(r_a - r_b) > RATIO_RTOL * abs(r_a):
            raise FieldError(
                f"{self.owner(item)}: shaft {item.shaft_a!r} turns at {r_a!r} and shaft "
                f"{item.shaft_b!r} at {r_b!r} times the driving speed; coupled shafts turn as "
                f"one (to RATIO_RTOL = {RATIO_RTOL:g}). Remove the explicit speed_ratio of "
                f"{item.shaft_b!r} (it then takes {item.shaft_a!r}'s) or make them equal.",
                field="shaft_b",
            )


COUPLING = register(CouplingKind())
