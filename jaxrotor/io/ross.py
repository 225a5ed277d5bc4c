"""Import ROSS rotor models: a ``ross.Rotor`` object, or the TOML file ``ross.Rotor.save`` writes.

``from_ross(rotor)`` reads a ROSS 2.x ``Rotor`` object by duck typing (ROSS is never imported);
``load_ross_toml(path)`` parses ROSS's saved file with ``tomllib``, so it needs no ROSS install.
Both give a ``jaxrotor.model.case.Model`` with one shaft (named ``name``), its disks and bearings,
no
unbalances and no probes. ROSS = ross-rotordynamics (Timbó et al., JOSS 5 (2020) 2120), 2.3.0.

**DOFs and nodes.** ROSS 2.x has 6 DOFs per node ``[x, y, z, alpha, beta, theta]`` (alpha, beta:
rotations about X, Y; theta: twist). jaxrotor has 5, ``[u, v, theta_x, theta_y, theta_z]``: the
same quantities with the same signs, without the axial ``z``. In ROSS ``z`` couples to nothing
(axial bar terms, disk and point masses, bearing ``kzz, czz, mzz``), so dropping it changes no
lateral or torsional result. ROSS numbers element ``n`` from node ``n`` to ``n + 1``, from 0;
jaxrotor nodes keep those numbers (ROSS node 7 is jaxrotor node 7). For cylindrical elements the
assembled ``M``, ``K``, ``C``, ``G`` of ``rs.rotor_example()`` equal ROSS's (z rows removed) to
5e-16.

**Mapping** (anything else raises ``ValueError`` naming the element and the fix):

* ``ShaftElement`` -> one element of the ``Shaft``: ``L``, ``odl``, ``idl``; material ``rho``,
  ``E``, ``G_s`` (per element; ``Material`` leaves become arrays when they differ). Both codes use
  the exact two-node Timoshenko element (ROSS: the closed form of Genta & Gugliotta's 1988
  conical element, which for a cylinder is the usual one with ``phi = 12 E I/(kappa G A L^2)``;
  jaxrotor: the same interpolation, integrated), with the same Cowper (1966) hollow-tube shear
  coefficient and ``nu = E/(2G) - 1``. Flags: ``shear_effects`` -> ``Shaft.shear``;
  ``rotary_inertia`` and ``gyroscopic`` -> ``Shaft.rotary_inertia``, which switches both, so they
  must agree, and all elements must share the flags (jaxrotor's flags are per shaft).
* ``shear_method_calc="hutchinson"``: jaxrotor only has Cowper's coefficient. Error unless
  ``shear_coefficient="cowper"``. ROSS's branch computes
  ``6 (1+nu) r12 / (r12 (7+12nu+4nu^2) + 4 r^2 (5+6nu+2nu^2))``, one factor ``(1+nu)`` short of
  Hutchinson's (2001) ``6 (1+nu)^2 / (7+12nu+4nu^2)`` (solid): 0.712 there against Cowper's 0.886
  for nu = 0.3.
* Tapered (conical) elements (``idl != idr`` or ``odl != odr``, Genta & Gugliotta 1988 in ROSS):
  jaxrotor elements have constant diameters. Error unless ``tapered="mean"``: a cylinder of the
  mean outer and inner diameters (ROSS's own ``o_d``, ``i_d``). Its mass is low by
  ``(d_l - d_r)^2 / (4 (d_l^2 + d_l d_r + d_r^2))`` (solid), but the error in the modes is first
  order in the taper, as mass and stiffness shift towards the thick end: one 0.05 -> 0.06 m
  element in ``rotor_example`` moves its first 8 eigenvalues by up to 7.5e-3. Split tapers into
  short elements in ROSS where that matters.
* Layered elements (several ``ShaftElement``s with one ``n``, whose matrices ROSS adds; ROSS's
  ``compressor_example`` puts 1-psi "mass-only" sleeves over the shaft this way): one section per
  element in jaxrotor. Error unless ``layers="lump"``: the stiffest layer stays the element;
  every other layer must carry no stiffness to speak of (``E I`` and ``G J`` below
  ``MASS_ONLY_TOL`` = 1e-4 of that layer's; their stiffness is dropped) and its mass ``m`` goes
  half to each end node as a ``Disk`` with ``It = rho I L / 2 - m L^2 / 12`` and
  ``Ip = rho J L / 2``: the layer's total mass, its rigid-body rotary inertia about the
  element centre and its polar inertia are kept; its distribution along the element is not
  (on ``compressor_example`` at 4000-10000 rpm the eigenvalues of the first 12 modes move by up
  to 4.2e-3, the unbalance response amplitudes by up to 1e-3).
* ``axial_force``, ``torque`` (geometric stiffness) and ``alpha``, ``beta`` (proportional
  damping) must be 0; jaxrotor has neither.
* ``DiskElement(n, m, Id, Ip)`` -> ``Disk(mass=m, It=Id, Ip=Ip)``. ``PointMass`` on a shaft node
  with ``mx == my`` -> ``Disk`` with zero inertia (``mz`` is axial). A point mass on a node
  beyond the shaft (a support reached through a bearing's ``n_link``) has no equivalent.
* ``BearingElement`` and its subclasses (``SealElement``, ``BallBearingElement``,
  ``LabyrinthSeal``, ...) -> ``Bearing`` with ``kxx .. cyy`` (``f = -K q - C q'`` in both codes).
  ``frequency`` (rad/s) -> ``speeds``, rows sorted; no table or a one-row table -> constant
  coefficients. ``n_link`` (a bearing between two nodes) has no equivalent. ``kzz, czz, mzz`` are
  dropped (axial). A constant isotropic bearing mass (``mxx == myy``, ``mxy == myx == 0``) acts
  as a point mass and becomes a ``Disk``; any other bearing mass is an error.
* ``min_w``, ``max_w`` -> ``Model.speed_range``; ``rated_w`` -> ``Model.rated_speed``.

**Bearing tables: differences.** ROSS interpolates a table of 4 or more rows with
``scipy.interpolate.UnivariateSpline`` (a cubic *smoothing* spline with ``s = len(table)``,
i.e. a residual budget of about 1 N/m or 1 N s/m per row, absolute), 3 rows quadratically and 2
linearly, and extrapolates outside the table with a warning at most. jaxrotor interpolates
linearly and refuses speeds outside the table unless ``clamp=True``. So even at the table
speeds ROSS's coefficients differ from the table by O(1) N/m: on ``compressor_example`` up to
2 N/m on 1e8 N/m, and 1.9 N s/m on 1.7e5 N s/m (1e-5 of the damping, which moves its strongly
damped eigenvalues by up to 4e-5). Between rows the two curves differ by the curvature of the
table. Both codes evaluate a bearing at its shaft's speed in modal analysis and in the
synchronous unbalance response; ROSS's ``run_freq_response`` uses the excitation frequency.

Example (no ROSS needed; the numbers are checked in tests/test_ross.py)::

    import jaxrotor as jr
    from jaxrotor.io.ross import load_ross_toml

    model = load_ross_toml("tests/data/ross_rotor_example.toml")  # rs.rotor_example().save
    jr.modal(model.system, 0.0).frequencies[:2]  # 91.7966, 96.2890 rad/s, as ROSS's wd
"""

from __future__ import annotations

import sys
import tomllib
from collections import defaultdict
from pathlib import Path
from typing import Any, Literal, NamedTuple

import numpy as np

from ..elements.bearing import COEFFICIENTS
from ..model.case import Model
from ..model.components import Bearing, Disk, Material, Shaft
from ..model.system import System

_MASSES = ("mxx", "mxy", "myx", "myy")
_AXIAL = ("kzz", "czz", "mzz")
_TAPERED = ("error", "mean")
_LAYERS = ("error", "lump")
_SHEAR = ("error", "cowper")
#: A layer lumped with ``layers="lump"`` may have at most this share of the core's E I and G J
#: (its stiffness is dropped; ROSS's 1-psi sleeves in ``compressor_example`` have up to 4.5e-6).
MASS_ONLY_TOL = 1e-4


class _Ross(NamedTuple):
    """ROSS data as plain Python values, the same from an object and from a file."""

    source: str  # for messages: "ross.Rotor" or the file path
    version: str
    shafts: list[dict]
    disks: list[dict]
    bearings: list[dict]
    point_masses: list[dict]
    parameters: dict


# ============================================================================= public API
def from_ross(
    rotor: Any,
    *,
    name: str = "rotor",
    tapered: Literal["error", "mean"] = "error",
    layers: Literal["error", "lump"] = "error",
    shear_coefficient: Literal["error", "cowper"] = "error",
    clamp: bool = False,
) -> Model:
    """A ``Model`` from a ROSS 2.x single-shaft ``ross.Rotor``, mapped as the module says.

    Args:
      rotor: a ``ross.Rotor`` (read by attribute; ROSS itself is not imported).
      name: name of the model and of its one shaft.
      tapered: ``"error"`` (default) or ``"mean"``: replace each tapered element by the cylinder
        of its mean diameters (an approximation).
      layers: ``"error"`` (default) or ``"lump"``: lump mass-only layers at the element's end nodes
        (an approximation).
      shear_coefficient: ``"error"`` (default) or ``"cowper"``: accept elements that ROSS builds
        with another shear coefficient, using Cowper's (an approximation).
      clamp: ``clamp`` of every imported ``Bearing``. Default ``False``: a speed outside a bearing
        table is an error, where ROSS extrapolates.

    Returns:
      ``Model``; each approximation that was applied is listed in ``Model.assumptions``.

    Raises:
      ValueError: an element jaxrotor cannot represent (or may only approximate and the option
        was not given), naming the element and the fix.
    """
    return _build(
        _from_object(rotor),
        name=name,
        tapered=tapered,
        layers=layers,
        shear_coefficient=shear_coefficient,
        clamp=clamp,
    )


def load_ross_toml(
    path: str | Path,
    *,
    name: str = "rotor",
    tapered: Literal["error", "mean"] = "error",
    layers: Literal["error", "lump"] = "error",
    shear_coefficient: Literal["error", "cowper"] = "error",
    clamp: bool = False,
) -> Model:
    """A ``Model`` from the TOML file written by ``ross.Rotor.save(path)``; no ROSS needed.

    The options are those of ``from_ross``; ``load_ross_toml(p)`` equals ``from_ross(rotor)`` for
    the rotor that wrote ``p``. ROSS writes one table per element, ``["<Class>_<tag>"]``, plus
    ``ross_version`` and ``[parameters]`` (``min_w``, ``max_w``, ``rated_w``); shaft elements
    carry their material as a sub-table (``name``, ``rho`` and two of ``E``, ``G_s``,
    ``Poisson``).
    """
    path = Path(path)
    with path.open("rb") as f:
        try:
            data = tomllib.load(f)
        except tomllib.TOMLDecodeError as e:
            raise ValueError(f"{path}: not a valid TOML file ({e}).") from None
    return _build(
        _from_toml(data, str(path)),
        name=name,
        tapered=tapered,
        layers=layers,
        shear_coefficient=shear_coefficient,
        clamp=clamp,
    )


# ============================================================================= readers
def _class_names(obj: Any) -> list[str]:
    return [c.__name__ for c in type(obj).__mro__]


def _material(mat: Any, owner: str) -> dict:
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


def _shaft_record(get, owner: str, cls: str) -> dict:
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
        "material": _material(get("material"), owner),
        "shear_effects": bool(get("shear_effects", True)),
        "rotary_inertia": bool(get("rotary_inertia", True)),
        "gyroscopic": bool(get("gyroscopic", True)),
        "shear_method_calc": str(get("shear_method_calc", "cowper")),
        **{k: float(get(k, 0.0)) for k in ("axial_force", "torque", "alpha", "beta")},
    }


def _disk_record(get, owner: str) -> dict:
    return {"owner": owner, "n": get("n"), **{k: float(get(k)) for k in ("m", "Id", "Ip")}}


def _point_mass_record(get, owner: str) -> dict:
    m = get("m")  # ROSS: mx = my = m unless given
    mx, my = get("mx", m), get("my", m)
    return {"owner": owner, "n": get("n"), "mx": float(mx), "my": float(my)}


def _bearing_record(get, owner: str, cls: str) -> dict:
    rec = {"owner": owner, "class": cls, "n": get("n"), "n_link": get("n_link")}
    defaults = {"kyy": "kxx", "cyy": "cxx", "myy": "mxx"}  # ROSS's constructor defaults
    for k in (*COEFFICIENTS, *_MASSES, *_AXIAL):
        v = get(k)
        if v is None and k in defaults:
            v = get(defaults[k])
        rec[k] = np.atleast_1d(np.asarray(0.0 if v is None else v, dtype=np.float64))
    f = get("frequency")
    rec["frequency"] = None if f is None else np.atleast_1d(np.asarray(f, dtype=np.float64))
    return rec


def _from_object(rotor: Any) -> _Ross:
    names = _class_names(rotor)
    if "MultiRotor" in names or "CoAxialRotor" in names:
        raise ValueError(
            f"from_ross: a ross.{type(rotor).__name__} has several shafts; from_ross imports a "
            f"single-shaft ross.Rotor. Import each shaft's Rotor and couple them in jaxrotor "
            f"(GearMesh, InterShaftBearing)."
        )
    if not hasattr(rotor, "shaft_elements"):
        raise ValueError(f"from_ross: expected a ross.Rotor, got {type(rotor).__name__}.")

    def getter(el):
        return lambda k, d=None: getattr(el, k, d)

    def owner(el):
        return f"ross {type(el).__name__} {getattr(el, 'tag', None)!r} (n={getattr(el, 'n', None)})"

    shafts, disks, bearings, masses = [], [], [], []
    for el in rotor.shaft_elements:
        if type(el).__name__ != "ShaftElement":
            raise ValueError(
                f"{owner(el)}: jaxrotor has no equivalent of a ROSS {type(el).__name__}; only "
                f"plain ShaftElements are imported."
            )
        shafts.append(_shaft_record(getter(el), owner(el), "ShaftElement"))
    for el in getattr(rotor, "disk_elements", None) or []:
        disks.append(_disk_record(getter(el), owner(el)))
    for el in getattr(rotor, "bearing_elements", None) or []:
        bearings.append(_bearing_record(getter(el), owner(el), type(el).__name__))
    for el in getattr(rotor, "point_mass_elements", None) or []:
        masses.append(_point_mass_record(getter(el), owner(el)))
    params = {k: getattr(rotor, k, None) for k in ("min_w", "max_w", "rated_w")}
    ross = sys.modules.get("ross")  # imported by whoever built the rotor; never imported here
    version = str(getattr(ross, "__version__", "unknown"))
    return _Ross("ross.Rotor", version, shafts, disks, bearings, masses, params)


def _from_toml(data: dict, source: str) -> _Ross:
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
            shafts.append(_shaft_record(get, owner, cls))
        elif cls == "DiskElement":
            disks.append(_disk_record(get, owner))
        elif cls == "PointMass":
            masses.append(_point_mass_record(get, owner))
        elif "kxx" in table:
            bearings.append(_bearing_record(get, owner, cls))
        else:
            raise ValueError(
                f"{owner}: jaxrotor has no equivalent of a ROSS {cls}; it imports ShaftElement, "
                f"DiskElement, PointMass and bearing/seal elements with coefficient tables."
            )
    if not shafts:
        raise ValueError(f"{source}: no ShaftElement tables; is this a file from ross.Rotor.save?")
    params = data.get("parameters", {}) or {}
    return _Ross(
        source,
        str(data.get("ross_version", "unknown")),
        shafts,
        disks,
        bearings,
        masses,
        {k: params.get(k) for k in ("min_w", "max_w", "rated_w")},
    )


# ============================================================================= builder
def _choice(value: str, allowed: tuple[str, ...], field: str) -> None:
    if value not in allowed:
        raise ValueError(f"{field}={value!r}: choose one of {list(allowed)}.")


def _node(value: Any, owner: str) -> int:
    if isinstance(value, bool) or not float(value).is_integer():
        raise ValueError(f"{owner}: node n={value!r} must be an integer.")
    return int(value)


def _build(
    ross: _Ross, *, name: str, tapered: str, layers: str, shear_coefficient: str, clamp: bool
) -> Model:
    _choice(tapered, _TAPERED, "tapered")
    _choice(layers, _LAYERS, "layers")
    _choice(shear_coefficient, _SHEAR, "shear_coefficient")
    if not ross.shafts:
        raise ValueError(f"{ross.source}: the rotor has no shaft elements.")
    assumptions: list[str] = []
    elements, lumps = _shaft_elements(ross, tapered, layers, shear_coefficient, assumptions)
    n_el = len(elements)
    first = elements[0]
    for el in elements:
        for flag in ("shear_effects", "rotary_inertia"):
            if el[flag] != first[flag]:
                raise ValueError(
                    f"{el['owner']}: {flag}={el[flag]} differs from {first['owner']} "
                    f"({flag}={first[flag]}); jaxrotor sets {flag} for the whole shaft. Give "
                    f"every ROSS element the same flags."
                )
    mats = {k: np.array([el["material"][k] for el in elements]) for k in ("rho", "E", "G")}
    mats = {k: (float(v[0]) if np.all(v == v[0]) else v) for k, v in mats.items()}
    shaft = Shaft(
        name,
        lengths=np.array([el["L"] for el in elements]),
        outer_diameters=np.array([el["d_o"] for el in elements]),
        inner_diameters=np.array([el["d_i"] for el in elements]),
        material=Material(**mats),
        shear=first["shear_effects"],
        rotary_inertia=first["rotary_inertia"],
    )

    disks = []
    for d in ross.disks:
        n = _on_shaft(d, n_el)
        if d["m"] == 0.0 and d["Ip"] == 0.0 and d["Id"] == 0.0:
            continue  # an empty disk adds nothing
        if d["m"] <= 0.0:
            raise ValueError(
                f"{d['owner']}: mass {d['m']} kg; jaxrotor's Disk needs a positive mass (a "
                f"massless disk with inertia has no jaxrotor equivalent)."
            )
        disks.append(Disk(name, n, mass=d["m"], Ip=d["Ip"], It=d["Id"]))
    for p in ross.point_masses:
        n = _node(p["n"], p["owner"])
        if not 0 <= n <= n_el:
            raise ValueError(
                f"{p['owner']}: node {n} is not on the shaft (nodes 0..{n_el}); a ROSS point "
                f"mass beyond the shaft is a support (pedestal) mass reached through a bearing's "
                f"n_link, and jaxrotor has no support DOFs. Replace the bearing-mass-bearing chain "
                f"by one equivalent bearing."
            )
        if p["mx"] != p["my"]:
            raise ValueError(
                f"{p['owner']}: mx={p['mx']} and my={p['my']} differ; a jaxrotor Disk has one "
                f"mass for both directions."
            )
        if p["mx"] > 0:
            disks.append(Disk(name, n, mass=p["mx"], Ip=0.0, It=0.0))
    disks += [Disk(name, n, mass=m, Ip=ip, It=it) for n, (m, ip, it) in sorted(lumps.items())]

    bearings = []
    for b in ross.bearings:
        brg, mass = _bearing(b, name, n_el, clamp, assumptions)
        bearings.append(brg)
        if mass is not None:
            disks.append(Disk(name, brg.node, mass=mass, Ip=0.0, It=0.0))

    system = System(shafts=[shaft], disks=disks, bearings=bearings)
    p = ross.parameters
    speed_range = None
    if p.get("min_w") is not None and p.get("max_w") is not None:
        speed_range = (float(p["min_w"]), float(p["max_w"]))
    rated = None if p.get("rated_w") is None else float(p["rated_w"])
    description = (
        f"Imported from ROSS {ross.version} ({ross.source}): {len(ross.shafts)} shaft elements, "
        f"{len(ross.disks)} disks, {len(ross.point_masses)} point masses, "
        f"{len(ross.bearings)} bearings/seals."
    )
    return Model(
        name=name,
        system=system,
        unbalances=(),
        speed_range=speed_range,
        rated_speed=rated,
        description=description,
        assumptions=tuple(assumptions),
    )


def _on_shaft(rec: dict, n_el: int) -> int:
    n = _node(rec["n"], rec["owner"])
    if not 0 <= n <= n_el:
        raise ValueError(f"{rec['owner']}: node {n} is outside the shaft (nodes 0..{n_el}).")
    return n


def _shaft_elements(
    ross: _Ross, tapered: str, layers: str, shear_coefficient: str, assumptions: list[str]
) -> tuple[list[dict], dict]:
    """One record per jaxrotor element (with ``d_o``, ``d_i``), and lumped layer masses by node."""
    groups: dict[int, list[dict]] = defaultdict(list)
    n_tapered, n_hutch = [], []
    for el in ross.shafts:
        _check_shaft_element(el, shear_coefficient)
        if el["shear_method_calc"] != "cowper" and el["shear_effects"]:
            n_hutch.append(el["owner"])
        if el["idl"] != el["idr"] or el["odl"] != el["odr"]:
            if tapered == "error":
                raise ValueError(
                    f"{el['owner']}: a tapered element (diameters {el['odl']}/{el['idl']} m at the "
                    f"left, {el['odr']}/{el['idr']} m at the right); jaxrotor elements have "
                    f"constant diameters. Split it into cylindrical elements in ROSS, or pass "
                    f"tapered='mean' to use a cylinder of the mean diameters (an approximation)."
                )
            n_tapered.append(el["owner"])
        el = {**el, "d_o": 0.5 * (el["odl"] + el["odr"]), "d_i": 0.5 * (el["idl"] + el["idr"])}
        groups[_node(el["n"], el["owner"])].append(el)
    ns = sorted(groups)
    if ns != list(range(len(ns))):
        missing = sorted(set(range(max(ns) + 1)) - set(ns))
        raise ValueError(
            f"{ross.source}: shaft elements must be numbered n = 0, 1, 2, ... without gaps along "
            f"one shaft; n = {missing[:5]} are missing (got n = {ns[0]}..{ns[-1]})."
        )
    if n_tapered:
        assumptions.append(
            f"{len(n_tapered)} tapered ROSS shaft elements replaced by cylinders of their mean "
            f"diameters (tapered='mean'): {', '.join(n_tapered[:3])}"
            f"{' ...' if len(n_tapered) > 3 else ''}."
        )
    if n_hutch:
        assumptions.append(
            f"{len(n_hutch)} ROSS shaft elements built with shear_method_calc='hutchinson' use "
            f"Cowper's shear coefficient here (shear_coefficient='cowper')."
        )
    elements, lumps, n_layered = [], defaultdict(lambda: np.zeros(3)), 0
    for n in ns:
        group = groups[n]
        if len(group) == 1:
            elements.append(group[0])
            continue
        if layers == "error":
            raise ValueError(
                f"{'; '.join(el['owner'] for el in group)}: {len(group)} shaft elements share "
                f"n={n} (a layered section whose matrices ROSS adds, e.g. a mass-only sleeve). "
                f"A jaxrotor element has one section. Merge them into one element in ROSS, or "
                f"pass layers='lump' to lump the mass of layers that carry no stiffness at "
                f"nodes {n} and {n + 1} (an approximation)."
            )
        core, extra = _split_layers(group)
        elements.append(core)
        for el in extra:
            mass, ip, it = _lumped_layer(el)
            lumps[n] += (mass, ip, it)
            lumps[n + 1] += (mass, ip, it)
        n_layered += 1
    if n_layered:
        assumptions.append(
            f"{n_layered} layered ROSS sections: the stiffest layer kept as the element, the "
            f"mass-only layers lumped half at each end node as disks (layers='lump')."
        )
    return elements, {n: tuple(float(x) for x in v) for n, v in lumps.items()}


def _check_shaft_element(el: dict, shear_coefficient: str) -> None:
    owner = el["owner"]
    for key, what in (
        ("axial_force", "an axial force (geometric stiffness)"),
        ("torque", "a torque (geometric stiffness)"),
        ("alpha", "mass-proportional damping"),
        ("beta", "stiffness-proportional damping"),
    ):
        if el[key] != 0.0:
            raise ValueError(
                f"{owner}: {key}={el[key]}: jaxrotor's shaft element has no {what}. Set {key}=0 "
                f"in ROSS to import it."
            )
    if el["rotary_inertia"] != el["gyroscopic"]:
        raise ValueError(
            f"{owner}: rotary_inertia={el['rotary_inertia']} but gyroscopic={el['gyroscopic']}; "
            f"jaxrotor's Shaft(rotary_inertia=...) switches rotary inertia and gyroscopic "
            f"coupling together. Give both the same value in ROSS."
        )
    method = el["shear_method_calc"]
    if el["shear_effects"] and method != "cowper":
        if method != "hutchinson" or shear_coefficient == "error":
            raise ValueError(
                f"{owner}: shear_method_calc={method!r}; jaxrotor uses Cowper's (1966) shear "
                f"coefficient only (ROSS's default 'cowper' is the same formula). Build the ROSS "
                f"element with shear_method_calc='cowper', or pass shear_coefficient='cowper' to "
                f"accept Cowper's coefficient (an approximation: 0.886 against ROSS's 'hutchinson' "
                f"0.712 for a solid section at nu = 0.3)."
            )
    if el["L"] <= 0 or el["odl"] <= 0:
        raise ValueError(f"{owner}: L and odl must be > 0, got L={el['L']}, odl={el['odl']}.")


def _section(el: dict) -> tuple[float, float]:
    d_o, d_i = el["d_o"], el["d_i"]
    return np.pi * (d_o**2 - d_i**2) / 4.0, np.pi * (d_o**4 - d_i**4) / 64.0


def _split_layers(group: list[dict]) -> tuple[dict, list[dict]]:
    """The stiffest layer, and the others, which must carry no stiffness and have its length."""
    stiff = [el["material"]["E"] * _section(el)[1] for el in group]
    core = group[int(np.argmax(stiff))]
    e_core, g_core = max(stiff), core["material"]["G"] * _section(core)[1]
    extra = [el for el in group if el is not core]
    for el in extra:
        owner = el["owner"]
        if el["L"] != core["L"]:
            raise ValueError(
                f"{owner}: length {el['L']} m differs from the other layer's "
                f"{core['L']} m at the same n ({core['owner']})."
            )
        if any(el[f] != core[f] for f in ("shear_effects", "rotary_inertia")):
            raise ValueError(
                f"{owner}: its shear/rotary-inertia flags differ from the other "
                f"layer's ({core['owner']})."
            )
        i = _section(el)[1]
        e_share = el["material"]["E"] * i / e_core
        g_share = el["material"]["G"] * i / g_core
        if max(e_share, g_share) > MASS_ONLY_TOL:
            raise ValueError(
                f"{owner}: this layer carries {max(e_share, g_share):.3g} of the stiffness of "
                f"{core['owner']}; layers='lump' only lumps layers that carry no stiffness to "
                f"speak of (share below {MASS_ONLY_TOL:g}, e.g. ROSS's E = 1 psi mass-only "
                f"sleeves). Model a structural sleeve as one ROSS element per section."
            )
    return core, extra


def _lumped_layer(el: dict) -> tuple[float, float, float]:
    """(mass, Ip, It) lumped at EACH end node: half the layer's mass, its polar inertia, and the
    transverse inertia that keeps the layer's rigid-body rotary inertia about the element centre:
    ``2 It + 2 (m/2) (L/2)^2 = rho I L + m L^2 / 12``."""
    area, inertia = _section(el)
    rho, length = el["material"]["rho"], el["L"]
    mass = rho * area * length
    it = rho * inertia * length / 2.0 - mass * length**2 / 12.0
    if it < 0:
        longest = float(np.sqrt(6.0 * inertia / area))
        raise ValueError(
            f"{el['owner']}: this layer (L = {length} m) is too long to lump at two nodes with "
            f"its rigid-body rotary inertia (It = rho I L/2 - m L^2/12 < 0); split the element in "
            f"ROSS into elements of at most {longest:.4g} m."
        )
    return mass / 2.0, rho * 2.0 * inertia * length / 2.0, it


def _bearing(
    b: dict, shaft: str, n_el: int, clamp: bool, assumptions: list[str]
) -> tuple[Bearing, float | None]:
    """The Bearing, and the point mass (kg) its isotropic constant bearing mass stands for."""
    owner = f"{b['owner']} ({b['class']})"
    n = _on_shaft(b, n_el)
    if b["n_link"] is not None:
        raise ValueError(
            f"{owner}: n_link={b['n_link']} (a bearing between two nodes, e.g. to a support mass); "
            f"jaxrotor bearings act between a shaft node and ground. Replace the chain by one "
            f"equivalent bearing to ground."
        )
    freq = b["frequency"]
    rows = {k: b[k] for k in (*COEFFICIENTS, *_MASSES, *_AXIAL)}
    if freq is not None and freq.size > 1:
        for k, v in rows.items():
            if v.size == 1:
                rows[k] = np.full(freq.size, v[0])
            elif v.size != freq.size:
                raise ValueError(
                    f"{owner}: coefficient {k} has {v.size} values but the frequency "
                    f"table has {freq.size} rows."
                )
        order = np.argsort(freq, kind="stable")
        freq = freq[order]
        rows = {k: v[order] for k, v in rows.items()}
        if np.any(np.diff(freq) <= 0):
            raise ValueError(f"{owner}: the frequency table repeats a speed ({freq.tolist()}).")
        if freq[0] < 0:
            raise ValueError(f"{owner}: negative table speed {freq[0]} rad/s.")
    else:
        for k, v in rows.items():
            if v.size != 1:
                raise ValueError(
                    f"{owner}: coefficient {k} has {v.size} values but no frequency "
                    f"table (or a table of one row)."
                )
        freq = None
    m = {k: rows[k] for k in _MASSES}
    mass = None
    if any(np.any(v != 0) for v in m.values()):
        if (
            np.any(m["mxy"] != 0)
            or np.any(m["myx"] != 0)
            or np.any(m["mxx"] != m["myy"])
            or np.any(m["mxx"] != m["mxx"][0])
            or m["mxx"][0] <= 0
        ):
            raise ValueError(
                f"{owner}: bearing mass coefficients (mxx, mxy, myx, myy); jaxrotor bearings have "
                f"none. Only a constant isotropic positive mass (mxx == myy, mxy == myx == 0) "
                f"is imported, as a point mass."
            )
        mass = float(m["mxx"][0])
        assumptions.append(f"{owner}: bearing mass mxx = myy = {mass} kg imported as a Disk.")
    coeffs = {k: (rows[k] if freq is not None else float(rows[k][0])) for k in COEFFICIENTS}
    return Bearing(shaft, n, speeds=freq, clamp=clamp, **coeffs), mass
