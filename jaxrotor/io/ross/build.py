"""``from_ross`` and ``load_ross_toml``: a ``Model`` from ROSS records (``.records``): each
shaft, the components the kinds' ROSS hooks build (``jaxrotor.elements.ross_hook``), the gear
meshes of a geared train (``.multi``), the speed range and the assumptions made."""

from __future__ import annotations

import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal, NamedTuple

import numpy as np

from ..._pytree import replace
from ...elements import kind_of, kinds
from ...elements.ross_hook import RossContext, node_number
from ...model.case import Model
from ...model.components import Disk, Material, Shaft
from ...model.system import System
from .multi import RossMesh, gear_mesh, is_multi, rotor_tree
from .records import RossData, from_object, from_toml, hooks
from .shaft import segments, shaft_elements

_TAPERED = ("error", "mean")
_LAYERS = ("error", "lump")
_SHEAR = ("error", "cowper")
_INTERPOLATION = ("ross", "linear", "spline")


class Options(NamedTuple):
    """The import options of ``from_ross`` / ``load_ross_toml`` (their docstrings)."""

    tapered: str = "error"
    layers: str = "error"
    shear_coefficient: str = "error"
    clamp: bool = False
    interpolation: str = "ross"
    extrapolate: bool = False

    def check(self) -> None:
        _choice(self.tapered, _TAPERED, "tapered")
        _choice(self.layers, _LAYERS, "layers")
        _choice(self.shear_coefficient, _SHEAR, "shear_coefficient")
        _choice(self.interpolation, _INTERPOLATION, "interpolation")
        for f in ("clamp", "extrapolate"):
            if not isinstance(getattr(self, f), bool):
                raise ValueError(f"{f}={getattr(self, f)!r}: must be True or False.")
        if self.clamp and self.extrapolate:
            raise ValueError(
                "clamp=True and extrapolate=True: hold the table end values (clamp) or continue "
                "the end pieces as ROSS does (extrapolate); choose one."
            )


# ============================================================================= public API
def from_ross(
    rotor: Any,
    *,
    name: str = "rotor",
    shaft_names: Sequence[str] | None = None,
    tapered: Literal["error", "mean"] = "error",
    layers: Literal["error", "lump"] = "error",
    shear_coefficient: Literal["error", "cowper"] = "error",
    clamp: bool = False,
    interpolation: Literal["ross", "linear", "spline"] = "ross",
    extrapolate: bool = False,
) -> Model:
    """A ``Model`` from a ROSS 2.x ``ross.Rotor`` or geared ``ross.MultiRotor``, mapped as the
    package docstring says (docs/ross.md: the conventions table).

    Args:
      rotor: a ``ross.Rotor`` (one shaft) or ``ross.MultiRotor`` (shafts coupled by gear meshes,
        nested for more than two), read by attribute; ROSS itself is not imported.
      name: name of the model (and of the shaft of a single-shaft rotor).
      shaft_names: names of the shafts of a ``MultiRotor`` in ROSS's order (the driving rotor's
        first); default ``"<name>_0"``, ``"<name>_1"``, ...
      tapered: ``"error"`` (default) or ``"mean"``: replace each tapered element by the cylinder
        of its mean diameters (an approximation).
      layers: ``"error"`` (default) or ``"lump"``: lump mass-only layers at the element's end nodes
        (an approximation).
      shear_coefficient: ``"error"`` (default) or ``"cowper"``: accept elements that ROSS builds
        with another shear coefficient, using Cowper's (an approximation).
      clamp: ``clamp`` of every imported ``Bearing``. Default ``False``: a speed outside a bearing
        table is an error, where ROSS extrapolates.
      interpolation: bearing tables: ``"ross"`` (default: ROSS's curve; tables of 4 or more rows
        take ROSS's smoothing-spline values at the rows and ``Bearing(interpolation="spline")``
        through them, 2 and 3 rows the spline through the table, as ROSS's ``interp1d``),
        ``"spline"`` (the spline through the table as given) or ``"linear"``.
      extrapolate: ``extrapolate`` of every imported ``Bearing`` (continue the end pieces
        outside the table, as ROSS does); not with ``clamp``.

    Returns:
      ``Model``; each approximation that was applied is listed in ``Model.assumptions``.

    Raises:
      ValueError: an element jaxrotor cannot represent (or may only approximate and the option
        was not given), naming the element and the fix.
    """
    opts = Options(tapered, layers, shear_coefficient, clamp, interpolation, extrapolate)
    if is_multi(rotor):
        leaves, meshes = rotor_tree(rotor)
        names = _shaft_names(shaft_names, len(leaves), name)
        datas = [from_object(r) for r in leaves]
        params = {k: getattr(rotor, k, None) for k in ("min_w", "max_w", "rated_w")}
        return build_train(datas, names, meshes, opts, name, "ross.MultiRotor", params)
    if shaft_names is not None:
        raise ValueError("shaft_names: only for a ross.MultiRotor; name the one shaft by name.")
    return build(from_object(rotor), name, opts)


def load_ross_toml(
    path: str | Path | Sequence[str | Path],
    *,
    name: str = "rotor",
    meshes: Sequence[RossMesh] = (),
    shaft_names: Sequence[str] | None = None,
    tapered: Literal["error", "mean"] = "error",
    layers: Literal["error", "lump"] = "error",
    shear_coefficient: Literal["error", "cowper"] = "error",
    clamp: bool = False,
    interpolation: Literal["ross", "linear", "spline"] = "ross",
    extrapolate: bool = False,
) -> Model:
    """A ``Model`` from the TOML file written by ``ross.Rotor.save(path)``; no ROSS needed.

    The options are those of ``from_ross``; ``load_ross_toml(p)`` equals ``from_ross(rotor)`` for
    the rotor that wrote ``p``. ROSS writes one table per element, ``["<Class>_<tag>"]``, plus
    ``ross_version`` and ``[parameters]`` (``min_w``, ``max_w``, ``rated_w``); shaft elements
    carry their material as a sub-table (``name``, ``rho`` and two of ``E``, ``G_s``,
    ``Poisson``).

    A geared train: ``path`` a list of files, one per shaft (each shaft's ``ross.Rotor``, with
    its ``GearElement`` tables), and ``meshes`` the ``RossMesh``es joining them (what
    ``ross.MultiRotor`` is given: the shaft indices, ``coupled_nodes``, ``gear_mesh_stiffness``,
    ``orientation_angle``), the first file the driving shaft. ``interpolation="ross"`` refits
    ROSS's smoothing spline with scipy (as ROSS does on loading the file).
    """
    paths = [Path(path)] if isinstance(path, str | Path) else [Path(p) for p in path]
    datas = []
    for p in paths:
        with p.open("rb") as f:
            try:
                data = tomllib.load(f)
            except tomllib.TOMLDecodeError as e:
                raise ValueError(f"{p}: not a valid TOML file ({e}).") from None
        datas.append(from_toml(data, str(p)))
    opts = Options(tapered, layers, shear_coefficient, clamp, interpolation, extrapolate)
    if isinstance(path, str | Path):
        if meshes or shaft_names is not None:
            raise ValueError(
                "meshes, shaft_names: a geared train is read from one file per shaft; pass the "
                "list of files."
            )
        return build(datas[0], name, opts)
    names = _shaft_names(shaft_names, len(datas), name)
    meshes = [RossMesh(*m) if not isinstance(m, RossMesh) else m for m in meshes]
    source = ", ".join(str(p) for p in paths)
    return build_train(datas, names, meshes, opts, name, source, datas[0].parameters)


def _choice(value: str, allowed: tuple[str, ...], field: str) -> None:
    if value not in allowed:
        raise ValueError(f"{field}={value!r}: choose one of {list(allowed)}.")


def _shaft_names(names: Sequence[str] | None, n: int, name: str) -> list[str]:
    if names is None:
        return [f"{name}_{i}" for i in range(n)]
    names = [str(x) for x in names]
    if len(names) != n:
        raise ValueError(f"shaft_names: {len(names)} names for {n} shafts.")
    return names


def build(ross: RossData, name: str, opts: Options) -> Model:
    """The ``Model`` of one ROSS shaft (named ``name``)."""
    opts.check()
    shafts, comps, ctx = build_shaft(ross, name, opts)
    items = on_segments([it for k in kinds() for it in comps[k.name]], [ctx])
    system = System(shafts=shafts, elements=items)
    return _model(name, system, [ross], ctx.assumptions, ross.parameters, ross.source, ross)


def build_train(
    datas: list[RossData],
    names: list[str],
    meshes: Sequence[RossMesh],
    opts: Options,
    name: str,
    source: str,
    params: dict,
) -> Model:
    """The ``Model`` of several ROSS shafts (``names``, the first the driver) and the gear
    meshes joining them (``.multi``)."""
    opts.check()
    if len(set(names)) != len(names):
        raise ValueError(f"shaft_names: repeated names in {names}.")
    shafts, comps, ctxs, assumptions = [], {k.name: [] for k in kinds()}, [], []
    for ross, shaft_name in zip(datas, names, strict=True):
        parts, c, ctx = build_shaft(ross, shaft_name, opts)
        shafts += parts
        ctxs.append(ctx)
        assumptions += [f"shaft {shaft_name!r}: {a}" for a in ctx.assumptions]
        for k in kinds():
            comps[k.name] += c[k.name]
    spins: list[int | None] = [1] + [None] * (len(shafts) - 1)
    gears = []
    for m in meshes:
        for f in ("driving", "driven"):
            i = getattr(m, f)
            if not (isinstance(i, int) and 0 <= i < len(shafts)):
                raise ValueError(f"RossMesh {f}={i!r}: a shaft index 0..{len(shafts) - 1}.")
        if spins[m.driving] is None:
            raise ValueError(
                f"RossMesh {m.driving} -> {m.driven}: the driving shaft {names[m.driving]!r} "
                f"has no speed yet; list the meshes from the driver (shaft 0) outwards."
            )
        spins[m.driven] = -spins[m.driving]
        gears.append(gear_mesh(m, names, [c.gears for c in ctxs], spins))
    comps["gear"] += gears
    split = [s.name for s in shafts]
    if len(set(split)) != len(split):
        raise ValueError(
            f"shaft_names: the shafts split at couplings (<name>_1, <name>_2, ...) repeat "
            f"names: {split}; choose other shaft_names."
        )
    items = on_segments([it for k in kinds() for it in comps[k.name]], ctxs)
    system = System(shafts=shafts, elements=items)
    if any(s == -1 for s in spins):
        assumptions.append(
            "ROSS's twist theta of a counter-rotating shaft is -theta_z here (docs/ross.md); "
            "lateral results are the same."
        )
    return _model(name, system, datas, assumptions, params, source, None)


def build_shaft(ross: RossData, name: str, opts: Options) -> tuple[list[Shaft], dict, RossContext]:
    """The ``Shaft`` of ``ross``'s shaft elements (several, named as ``.shaft.segments`` says,
    where couplings split the rotor), and the components of each kind that the kinds' ROSS hooks
    build, in registry order, on ROSS's node numbers of shaft ``name`` (``on_segments`` moves
    them); the context keeps the assumptions, gears and segments."""
    if not ross.shafts:
        raise ValueError(f"{ross.source}: the rotor has no shaft elements.")
    assumptions: list[str] = []
    elements, lumps = shaft_elements(
        ross, opts.tapered, opts.layers, opts.shear_coefficient, assumptions
    )
    n_el = len(elements) + len(ross.slots())
    segs = segments(ross, name, n_el)
    first = elements[0]
    for el in elements:
        for flag in ("shear_effects", "rotary_inertia"):
            if el[flag] != first[flag]:
                raise ValueError(
                    f"{el['owner']}: {flag}={el[flag]} differs from {first['owner']} "
                    f"({flag}={first[flag]}); jaxrotor sets {flag} for the whole shaft. Give "
                    f"every ROSS element the same flags."
                )
    shafts = []
    ends = [start - 1 for _, start in segs[1:]] + [n_el]  # the coupling slots, then the end
    for (part, start), end in zip(segs, ends, strict=True):
        els = [el for el in elements if start <= node_number(el["n"], el["owner"]) < end]
        mats = {k: np.array([el["material"][k] for el in els]) for k in ("rho", "E", "G")}
        mats = {k: (float(v[0]) if np.all(v == v[0]) else v) for k, v in mats.items()}
        shafts.append(
            Shaft(
                part,
                lengths=np.array([el["L"] for el in els]),
                outer_diameters=np.array([el["d_o"] for el in els]),
                inner_diameters=np.array([el["d_i"] for el in els]),
                material=Material(**mats),
                shear=first["shear_effects"],
                rotary_inertia=first["rotary_inertia"],
            )
        )
    if len(segs) > 1:
        assumptions.append(
            f"split at its coupling{'s' if len(segs) > 2 else ''} into the shafts "
            f"{', '.join(repr(p) for p, _ in segs)} (first ROSS nodes "
            f"{', '.join(str(n) for _, n in segs)}), which turn as one."
        )

    ctx = RossContext(
        name,
        n_el,
        opts.clamp,
        assumptions,
        interpolation=opts.interpolation,
        extrapolate=opts.extrapolate,
        segments=segs if len(segs) > 1 else (),
    )
    # each kind's components: those its own hooks build, then those built for it elsewhere
    # (the lumped layers, other kinds' hooks), in the order they were made
    own: dict[str, list] = {k.name: [] for k in kinds()}
    extra: dict[str, list] = {k.name: [] for k in kinds()}
    for n, (m, ip, it) in sorted(lumps.items()):
        lumped = Disk(name, n, mass=m, Ip=ip, It=it)
        extra[kind_of(lumped).name].append(lumped)
    for kind in kinds():
        for hook in kind.ross:
            for rec in ross.records(hook):
                for item in hook.build(rec, ctx):
                    k = kind_of(item)
                    if k is None:
                        raise ValueError(
                            f"{rec['owner']}: the ROSS hook {hook.label!r} of kind {kind.name!r} "
                            f"built a {type(item).__name__}, which is not the component of a "
                            f"registered element kind."
                        )
                    (own if k is kind else extra)[k.name].append(item)
    return shafts, {k.name: own[k.name] + extra[k.name] for k in kinds()}, ctx


def on_segments(items: list, ctxs: Sequence[RossContext]) -> list:
    """``items`` with each node reference ``(shaft, ROSS node)`` to a rotor split at its
    couplings moved to the jaxrotor shaft and node (``RossContext.node_at``). The first shaft
    of a rotor keeps the rotor's name and ROSS's node numbers, so references already made to
    the split shafts (the couplings') are left as they are."""
    split = {c.shaft: c for c in ctxs if c.segments}
    if not split:
        return list(items)
    out = []
    for it in items:
        kind, changes = kind_of(it), {}
        for sfield, nfield in kind.nodes:
            ctx = split.get(getattr(it, sfield))
            if ctx is not None:
                changes[sfield], changes[nfield] = ctx.node_at(int(getattr(it, nfield)))
        out.append(replace(it, **changes) if changes else it)
    return out


def _model(name, system, datas, assumptions, p, source, single) -> Model:
    speed_range = None
    if p.get("min_w") is not None and p.get("max_w") is not None:
        speed_range = (float(p["min_w"]), float(p["max_w"]))
    rated = None if p.get("rated_w") is None else float(p["rated_w"])
    counts = ", ".join(f"{sum(len(d.records(h)) for d in datas)} {h.label}" for h in hooks())
    n_el = sum(len(d.shafts) for d in datas)
    shafts = "" if single is not None else f"{len(datas)} shafts, "
    description = (
        f"Imported from ROSS {datas[0].version} ({source}): {shafts}{n_el} shaft elements, "
        f"{counts}."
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
