"""ROSS data as plain Python values (``RossData``), the same whether read from a ``ross.Rotor``
object (``from_object``, by attribute) or from the TOML file ``ross.Rotor.save`` writes
(``from_toml``): one record (a dict) per shaft element, disk, bearing and point mass."""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from ...elements.bearing import COEFFICIENTS

#: Bearing mass and axial coefficients of ROSS bearings (jaxrotor bearings have neither).
MASSES = ("mxx", "mxy", "myx", "myy")
AXIAL = ("kzz", "czz", "mzz")

#: ``get(key, default)`` of one ROSS element (an object's attributes or a file's table).
Getter = Callable[..., Any]


class RossData(NamedTuple):
    """ROSS data as plain Python values, the same from an object and from a file."""

    source: str  # for messages: "ross.Rotor" or the file path
    version: str
    shafts: list[dict]
    disks: list[dict]
    bearings: list[dict]
    point_masses: list[dict]
    parameters: dict


def class_names(obj: Any) -> list[str]:
    return [c.__name__ for c in type(obj).__mro__]


def material_record(mat: Any, owner: str) -> dict[str, Any]:
    """``{name, rho, E, G}`` from a ROSS Material (object or dict) given two of E, G_s, Poisson."""
    get = mat.get if isinstance(mat, dict) else (lambda k, d=None: getattr(mat, k, d))
    if isinstance(mat, str):
        raise ValueError(
            f"{owner}: material {mat!r} is given by name only; jaxrotor does not read ROSS's "
            f"material library. Give the material as a table with rho and two of E, G_s, Poisson."
        )
    rho, e, g, nu = get("rho"), get("E"), get("G_s"), get("Poisson")
    if e is None and g is not None and nu is not None:
        e = g * 2 * (1 + nu)
    elif g is None and e is not None and nu is not None:
        g = e / (2 * (1 + nu))
    if rho is None or e is None or g is None:
        raise ValueError(f"{owner}: material needs rho and two of E, G_s, Poisson; got {mat!r}.")
    return {"name": str(get("name", "")), "rho": float(rho), "E": float(e), "G": float(g)}


def shaft_record(get: Getter, owner: str, cls: str) -> dict[str, Any]:
    idl, odl = float(get("idl", 0.0)), float(get("odl"))
    idr = idl if get("idr") is None else float(get("idr"))
    odr = odl if get("odr") is None else float(get("odr"))
    return {
        "owner": owner,
        "class": cls,
        "n": get("n"),
        "L": float(get("L")),
        "idl": idl,
        "odl": odl,
        "idr": idr,
        "odr": odr,
        "material": material_record(get("material"), owner),
        "shear_effects": bool(get("shear_effects", True)),
        "rotary_inertia": bool(get("rotary_inertia", True)),
        "gyroscopic": bool(get("gyroscopic", True)),
        "shear_method_calc": str(get("shear_method_calc", "cowper")),
        **{k: float(get(k, 0.0)) for k in ("axial_force", "torque", "alpha", "beta")},
    }


def disk_record(get: Getter, owner: str) -> dict[str, Any]:
    return {"owner": owner, "n": get("n"), **{k: float(get(k)) for k in ("m", "Id", "Ip")}}


def point_mass_record(get: Getter, owner: str) -> dict[str, Any]:
    m = get("m")  # ROSS: mx = my = m unless given
    mx, my = get("mx", m), get("my", m)
    return {"owner": owner, "n": get("n"), "mx": float(mx), "my": float(my)}


def bearing_record(get: Getter, owner: str, cls: str) -> dict[str, Any]:
    rec = {"owner": owner, "class": cls, "n": get("n"), "n_link": get("n_link")}
    defaults = {"kyy": "kxx", "cyy": "cxx", "myy": "mxx"}  # ROSS's constructor defaults
    for k in (*COEFFICIENTS, *MASSES, *AXIAL):
        v = get(k)
        if v is None and k in defaults:
            v = get(defaults[k])
        rec[k] = np.atleast_1d(np.asarray(0.0 if v is None else v, dtype=np.float64))
    f = get("frequency")
    rec["frequency"] = None if f is None else np.atleast_1d(np.asarray(f, dtype=np.float64))
    return rec


def from_object(rotor: Any) -> RossData:
    names = class_names(rotor)
    if "MultiRotor" in names or "CoAxialRotor" in names:
        raise ValueError(
            f"from_ross: a ross.{type(rotor).__name__} has several shafts; from_ross imports a "
            f"single-shaft ross.Rotor. Import each shaft's Rotor and couple them in jaxrotor "
            f"(GearMesh, InterShaftBearing)."
        )
    if not hasattr(rotor, "shaft_elements"):
        raise ValueError(f"from_ross: expected a ross.Rotor, got {type(rotor).__name__}.")

    def getter(el: Any) -> Getter:
        return lambda k, d=None: getattr(el, k, d)

    def owner(el: Any) -> str:
        return f"ross {type(el).__name__} {getattr(el, 'tag', None)!r} (n={getattr(el, 'n', None)})"

    shafts, disks, bearings, masses = [], [], [], []
    for el in rotor.shaft_elements:
        if type(el).__name__ != "ShaftElement":
            raise ValueError(
                f"{owner(el)}: jaxrotor has no equivalent of a ROSS {type(el).__name__}; only "
                f"plain ShaftElements are imported."
            )
        shafts.append(shaft_record(getter(el), owner(el), "ShaftElement"))
    for el in getattr(rotor, "disk_elements", None) or []:
        disks.append(disk_record(getter(el), owner(el)))
    for el in getattr(rotor, "bearing_elements", None) or []:
        bearings.append(bearing_record(getter(el), owner(el), type(el).__name__))
    for el in getattr(rotor, "point_mass_elements", None) or []:
        masses.append(point_mass_record(getter(el), owner(el)))
    params = {k: getattr(rotor, k, None) for k in ("min_w", "max_w", "rated_w")}
    ross = sys.modules.get("ross")  # imported by whoever built the rotor; never imported here
    version = str(getattr(ross, "__version__", "unknown"))
    return RossData("ross.Rotor", version, shafts, disks, bearings, masses, params)


def from_toml(data: dict[str, Any], source: str) -> RossData:
    shafts, disks, bearings, masses = [], [], [], []
    for key, table in data.items():
        if key in ("ross_version", "parameters") or key.startswith("_"):
            continue
        cls = key.split("_")[0]
        owner = f"{source}: [{key}]"
        if not isinstance(table, dict):
            raise ValueError(f"{owner}: expected a table of element data, got {table!r}.")
        get = table.get
        if cls == "ShaftElement":
            shafts.append(shaft_record(get, owner, cls))
        elif cls == "DiskElement":
            disks.append(disk_record(get, owner))
        elif cls == "PointMass":
            masses.append(point_mass_record(get, owner))
        elif "kxx" in table:
            bearings.append(bearing_record(get, owner, cls))
        else:
            raise ValueError(
                f"{owner}: jaxrotor has no equivalent of a ROSS {cls}; it imports ShaftElement, "
                f"DiskElement, PointMass and bearing/seal elements with coefficient tables."
            )
    if not shafts:
        raise ValueError(f"{source}: no ShaftElement tables; is this a file from ross.Rotor.save?")
    params = data.get("parameters", {}) or {}
    return RossData(
        source,
        str(data.get("ross_version", "unknown")),
        shafts,
        disks,
        bearings,
        masses,
        {k: params.get(k) for k in ("min_w", "max_w", "rated_w")},
    )
