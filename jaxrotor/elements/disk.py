"""Rigid disk (or lumped mass) at a shaft node: the ``disk`` element kind.

On the node's DOFs ``[u, v, theta_x, theta_y, theta_z]`` (``jaxrotor.dofs``)::

    M = diag(m, m, I_t, I_t, I_p),    G = I_p [[0, 1], [-1, 0]] on [theta_x, theta_y]

with ``G`` per rad/s of the disk's own (signed) shaft speed, so the assembled gyroscopic matrix
is ``Omega_s G``.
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
from .protocol import ElementKind, Field, register
from .ross_hook import Getter, RossContext, RossHook, node_number

_GYRO = np.zeros((dofs.PER_NODE, dofs.PER_NODE))
_GYRO[dofs.ROTATION[0], dofs.ROTATION[1]], _GYRO[dofs.ROTATION[1], dofs.ROTATION[0]] = 1.0, -1.0


def disk_element(mass: Any, polar_inertia: Any, transverse_inertia: Any) -> tuple[jax.Array, ...]:
    """``(M, G)`` (5 x 5 each) of ONE rigid disk; ``G`` per rad/s of signed spin."""
    m = jnp.diag(jnp.stack([mass, mass, transverse_inertia, transverse_inertia, polar_inertia]))
    g = polar_inertia * jnp.asarray(_GYRO)
    return m, g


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
                raise FieldError(f"{owner}: field '{f}' must be a scalar.", field=f)


# ------------------------------------------------------------------ ROSS import (io.ross)
def _ross_disk_record(get: Getter, owner: str, cls: str) -> dict[str, Any]:
    return {"owner": owner, "n": get("n"), **{k: float(get(k)) for k in ("m", "Id", "Ip")}}


def _ross_disk(rec: dict, ctx: RossContext) -> tuple[Disk, ...]:
    """``DiskElement(n, m, Id, Ip)`` -> ``Disk(mass=m, It=Id, Ip=Ip)``; an empty disk adds
    nothing."""
    n = ctx.on_shaft(rec)
    if rec["m"] == 0.0 and rec["Ip"] == 0.0 and rec["Id"] == 0.0:
        return ()
    if rec["m"] <= 0.0:
        raise ValueError(
            f"{rec['owner']}: mass {rec['m']} kg; jaxrotor's Disk needs a positive mass (a "
            f"massless disk with inertia has no jaxrotor equivalent)."
        )
    return (Disk(ctx.shaft, n, mass=rec["m"], Ip=rec["Ip"], It=rec["Id"]),)


#: What the importer reads of a ROSS ``GearElement`` besides its disk data (SI; angles in rad).
GEAR_KEYS = ("n_teeth", "pitch_diameter", "base_diameter", "pr_angle", "helix_angle")


def _ross_gear_record(get: Getter, owner: str, cls: str) -> dict[str, Any]:
    rec = {**_ross_disk_record(get, owner, cls), "class": cls}
    for k in GEAR_KEYS:
        v = get(k)
        rec[k] = None if v is None else float(v)
    return rec


def _ross_gear(rec: dict, ctx: RossContext) -> tuple[Disk, ...]:
    """``GearElement`` (a ROSS ``DiskElement``) -> its ``Disk``; its gear data (teeth, radii,
    pressure and helix angles) is kept in ``ctx.gears`` for the mesh (``jaxrotor.io.ross``)."""
    n = ctx.on_shaft(rec)
    if n in ctx.gears:
        raise ValueError(f"{rec['owner']}: a second ROSS GearElement on node {n}.")
    ctx.gears[n] = rec
    return _ross_disk(rec, ctx)


def _ross_point_mass_record(get: Getter, owner: str, cls: str) -> dict[str, Any]:
    m = get("m")  # ROSS: mx = my = m unless given
    mx, my = get("mx", m), get("my", m)
    return {"owner": owner, "n": get("n"), "mx": float(mx), "my": float(my)}


def _ross_point_mass(rec: dict, ctx: RossContext) -> tuple[Disk, ...]:
    """``PointMass`` on a shaft node with ``mx == my`` -> a ``Disk`` without inertia (``mz``
    is axial)."""
    n = node_number(rec["n"], rec["owner"])
    if not 0 <= n <= ctx.n_elements:
        raise ValueError(
            f"{rec['owner']}: node {n} is not on the shaft (nodes 0..{ctx.n_elements}); a ROSS "
            f"point mass beyond the shaft is a support (pedestal) mass reached through a "
            f"bearing's n_link, and jaxrotor has no support DOFs. Replace the bearing-mass-"
            f"bearing chain by one equivalent bearing."
        )
    if rec["mx"] != rec["my"]:
        raise ValueError(
            f"{rec['owner']}: mx={rec['mx']} and my={rec['my']} differ; a jaxrotor Disk has one "
            f"mass for both directions."
        )
    if rec["mx"] > 0:
        return (Disk(ctx.shaft, n, mass=rec["mx"], Ip=0.0, It=0.0),)
    return ()


class DiskKind(ElementKind):
    """The ``disk`` kind: one shaft node, mass and gyroscopics, kept in the uncoupled model."""

    name = "disk"
    component = Disk
    field = "disks"
    label = "disks"
    nodes = (("shaft", "node"),)
    schema = (
        Field("shaft", "shaft", required=True),
        Field("node", "node", required=True),
        Field("mass", "num", required=True, check="positive", doc="kg"),
        Field("Ip", "num", required=True, check="nonneg", doc="kg m^2"),
        Field("It", "num", required=True, check="nonneg", doc="kg m^2"),
    )
    ross = (
        RossHook(("DiskElement",), _ross_disk_record, _ross_disk, "disks"),
        RossHook(("GearElement",), _ross_gear_record, _ross_gear, "gears"),
        RossHook(("PointMass",), _ross_point_mass_record, _ross_point_mass, "point masses"),
    )

    def owner(self, item: Disk) -> str:
        return f"Disk(shaft={item.shaft!r}, node={item.node})"

    def params(self, item: Disk) -> Mapping[str, Any]:
        return {"mass": item.mass, "Ip": item.Ip, "It": item.It}

    def kernel(self, p: Mapping[str, Any], ratios: Any, speed: Any, group: Hashable) -> dict:
        m, g = disk_element(p["mass"], p["Ip"], p["It"])
        return {"M": m, "G": g * ratios[0]}

    def static_mass(self, item: Disk) -> float:
        return float(item.mass)


DISK = register(DiskKind())
