"""ROSS data as plain Python values (``RossData``), the same whether read from a ``ross.Rotor``
object (``from_object``, by attribute) or from the TOML file ``ross.Rotor.save`` writes
(``from_toml``): one record (a dict) per shaft element, and one per other ROSS element, read by
the ROSS hook of the element kind that claims it (``jaxrotor.elements.ross_hook``)."""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

from ...elements import kinds
from ...elements.ross_hook import Getter, RossHook

#: The ``ross.Rotor`` attributes listing its elements other than the shaft elements.
COLLECTIONS = ("disk_elements", "bearing_elements", "point_mass_elements")


class RossData(NamedTuple):
    """ROSS data as plain Python values, the same from an object and from a file."""

    source: str  # for messages: "ross.Rotor" or the file path
    version: str
    shafts: list[dict]
    elements: list[tuple[RossHook, dict]]  # (the hook that claimed it, its record), ROSS order
    parameters: dict

    def records(self, hook: RossHook) -> list[dict]:
        """The records of the elements ``hook`` claimed, in ROSS order."""
        return [rec for h, rec in self.elements if h is hook]

    def slots(self) -> list[dict]:
        """The records of the elements in shaft-element slots (``RossHook.shaft_slot``)."""
        return [rec for h, rec in self.elements if h.shaft_slot]


def hooks() -> tuple[RossHook, ...]:
    """The ROSS hooks of the registered kinds, in registry order."""
    return tuple(h for k in kinds() for h in k.ross)


def claim(classes: Sequence[str], has: Callable[[str], bool]) -> RossHook | None:
    """The hook claiming an element of class (MRO) names ``classes``, most derived first; then
    one whose ``keys`` the element has (``has(key)``); None if no hook claims it."""
    by_class: dict[str, RossHook] = {}
    for k in kinds():
        for h in k.ross:
            for c in h.classes:
                if c in by_class and by_class[c] is not h:
                    raise ValueError(
                        f"ROSS import: the ROSS class {c!r} is claimed by two ROSS hooks "
                        f"({by_class[c].label!r} and {h.label!r}, kind {k.name!r}); each ROSS "
                        f"class is mapped by one kind."
                    )
                by_class[c] = h
    for c in classes:
        if c in by_class:
            return by_class[c]
    for h in hooks():
        if h.keys and all(has(key) for key in h.keys):
            return h
    return None


def unclaimed(owner: str, cls: str) -> ValueError:
    what = [h.description for h in hooks()]
    listed = ", ".join(["ShaftElement", *what[:-1]]) + (f" and {what[-1]}" if what else "")
    return ValueError(f"{owner}: jaxrotor has no equivalent of a ROSS {cls}; it imports {listed}.")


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

    shafts, elements = [], []
    for el in rotor.shaft_elements:
        cls = type(el).__name__
        if cls == "ShaftElement":
            shafts.append(shaft_record(getter(el), owner(el), cls))
            continue
        # a ShaftElement subclass in the shaft's slots (a CouplingElement): a slot hook's
        hook = claim(class_names(el), lambda k, el=el: hasattr(el, k))
        if hook is None or not hook.shaft_slot:
            slots = [h.description for h in hooks() if h.shaft_slot]
            raise ValueError(
                f"{owner(el)}: jaxrotor has no equivalent of a ROSS {cls}; of the shaft "
                f"elements it imports plain ShaftElements and {', '.join(slots) or 'nothing else'}."
            )
        elements.append((hook, hook.record(getter(el), owner(el), cls)))
    for collection in COLLECTIONS:
        for el in getattr(rotor, collection, None) or []:
            cls = type(el).__name__
            hook = claim(class_names(el), lambda k, el=el: hasattr(el, k))
            if hook is None:
                raise unclaimed(owner(el), cls)
            elements.append((hook, hook.record(getter(el), owner(el), cls)))
    params = {k: getattr(rotor, k, None) for k in ("min_w", "max_w", "rated_w")}
    ross = sys.modules.get("ross")  # imported by whoever built the rotor; never imported here
    version = str(getattr(ross, "__version__", "unknown"))
    return RossData("ross.Rotor", version, shafts, elements, params)


def from_toml(data: dict[str, Any], source: str) -> RossData:
    shafts, elements = [], []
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
            continue
        hook = claim([cls], table.__contains__)
        if hook is None:
            raise unclaimed(owner, cls)
        elements.append((hook, hook.record(get, owner, cls)))
    if not shafts:
        raise ValueError(f"{source}: no ShaftElement tables; is this a file from ross.Rotor.save?")
    params = data.get("parameters", {}) or {}
    return RossData(
        source,
        str(data.get("ross_version", "unknown")),
        shafts,
        elements,
        {k: params.get(k) for k in ("min_w", "max_w", "rated_w")},
    )
