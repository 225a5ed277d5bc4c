"""ROSS shaft elements -> the elements of one jaxrotor ``Shaft``: checks of what jaxrotor's
element can represent, tapered elements (``tapered="mean"``), layered sections
(``layers="lump"``: mass-only layers lumped at the end nodes), and node numbers on the shaft."""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from ...elements.ross_hook import node_number
from .records import RossData

#: A layer lumped with ``layers="lump"`` may have at most this share of the core's E I and G J
#: (its stiffness is dropped; ROSS's 1-psi sleeves in ``compressor_example`` have up to 4.5e-6).
MASS_ONLY_TOL = 1e-4


def shaft_elements(
    ross: RossData, tapered: str, layers: str, shear_coefficient: str, assumptions: list[str]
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
        groups[node_number(el["n"], el["owner"])].append(el)
    ns = sorted(groups)
    slots = slot_numbers(ross)
    both = sorted(set(ns) & set(slots))
    if both:
        rec = next(r for r in ross.slots() if node_number(r["n"], r["owner"]) == both[0])
        raise ValueError(
            f"{rec['owner']}: a shaft element has the same n={both[0]}; a coupling takes the "
            f"place of a shaft element between nodes n and n + 1."
        )
    every = sorted([*ns, *slots])
    if every != list(range(len(every))):
        missing = sorted(set(range(max(every) + 1)) - set(every))
        raise ValueError(
            f"{ross.source}: shaft elements must be numbered n = 0, 1, 2, ... without gaps along "
            f"one shaft; n = {missing[:5]} are missing (got n = {every[0]}..{every[-1]})."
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


def slot_numbers(ross: RossData) -> list[int]:
    """The ``n`` of the elements in shaft-element slots (couplings), sorted; each once."""
    slots = sorted(node_number(r["n"], r["owner"]) for r in ross.slots())
    for a, b in zip(slots, slots[1:], strict=False):
        if a == b:
            raise ValueError(f"{ross.source}: two couplings share the shaft-element slot n={a}.")
    return slots


def segments(ross: RossData, name: str, n_slots: int) -> tuple[tuple[str, int], ...]:
    """Where the couplings split a ROSS rotor (``RossContext.segments``): ``(shaft name, first
    ROSS node)`` of each jaxrotor shaft, ``name`` then ``name_1``, ``name_2``, ... A coupling in
    slot ``c`` ends one shaft at node ``c`` and starts the next at node ``c + 1``; each shaft
    needs at least one shaft element."""
    out, start = [(name, 0)], 0
    for c in slot_numbers(ross):
        if c == start or c == n_slots - 1:
            side = "before" if c == start else "after"
            raise ValueError(
                f"{ross.source}: the coupling in shaft-element slot n={c} has no shaft element "
                f"{side} it (nodes {c} and {c + 1}); jaxrotor's shafts have at least one element, "
                f"so a coupling joins two shafts of one or more elements each. Model a hub with "
                f"no shaft beyond it as the coupling's mass on the other side, or add a short "
                f"shaft element in ROSS."
            )
        start = c + 1
        out.append((f"{name}_{len(out)}", start))
    return tuple(out)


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
