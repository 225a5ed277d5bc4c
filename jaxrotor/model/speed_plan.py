"""The speed plan of a ``System``: in which order, and from what, each shaft's speed ratio is
found (its ``speed_ratio``, a gear mesh from a shaft whose speed is known, or a coupling to
one), and the static spin direction of each shaft. Used by ``jaxrotor.model.system``."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from .._validate import is_traced


class SpeedPlanError(ValueError):
    """The shaft speeds of a ``System`` cannot be set from its shafts' ``speed_ratio``, its
    gear meshes and its couplings. ``shaft``: the name of the shaft at fault (a traced or
    conflicting ``speed_ratio``, or the first shaft left without a speed), or None; ``gear``: the
    index of the gear mesh at fault (in ``System.gears``), or None."""

    def __init__(self, message: str, *, shaft: str | None = None, gear: int | None = None) -> None:
        super().__init__(message)
        self.shaft, self.gear = shaft, gear


def speed_plan(
    shafts: Sequence[Any], gears: Sequence[Any], topo: Any, links: Sequence[tuple] = ()
) -> tuple[tuple[tuple, ...], tuple[int, ...]]:
    """Order in which shaft speed ratios are found (``Topology.plan``), and the static spin
    direction of each; ``topo``: a ``Topology`` with the shaft names (for ``shaft_index``).
    ``links``: ``(shaft_a, shaft_b, owner)`` of each shaft coupling (``ElementKind.same_speed``):
    a shaft without a speed takes the speed of the shaft it is coupled to."""
    n = len(shafts)
    spin: list[int | None] = [None] * n
    plan: list[tuple] = []
    for s in shafts:
        if is_traced(s.speed_ratio):
            raise SpeedPlanError(
                f"Shaft '{s.name}': field 'speed_ratio' is traced (the System is being built "
                f"inside jit/grad/vmap); its sign sets the static spin direction, so it must be "
                f"concrete when the System is built. Build the System outside the transformation "
                f"and pass it in: its speed_ratio is then a differentiable leaf.",
                shaft=s.name,
            )
    r0 = shafts[0].speed_ratio
    spin[0] = 1 if r0 is None or float(r0) > 0 else -1
    plan.append(("driver", 0))
    edges = []
    for k, g in enumerate(gears):
        a = topo.shaft_index(g.driving_shaft)
        b = topo.shaft_index(g.driven_shaft)
        edges.append((a, b, k))
    for i in range(1, n):
        if shafts[i].speed_ratio is not None:
            geared = [k for a, b, k in edges if i in (a, b)]
            if geared:
                raise SpeedPlanError(
                    f"Shaft '{shafts[i].name}': it has an explicit 'speed_ratio' and is also "
                    f"driven through gear mesh {geared[0]}; remove 'speed_ratio' (the gear "
                    f"geometry sets it) or remove the mesh.",
                    shaft=shafts[i].name,
                )
            spin[i] = 1 if float(shafts[i].speed_ratio) > 0 else -1
            plan.append(("explicit", i))
    # Breadth-first through the gears and couplings from every shaft whose speed is known.
    frontier = [i for i in range(n) if spin[i] is not None]
    used: set[int] = set()
    while frontier:
        j = frontier.pop(0)
        for a, b, k in edges:
            if k in used or j not in (a, b):
                continue
            other = b if j == a else a
            used.add(k)
            if spin[other] is not None:
                raise SpeedPlanError(
                    f"GearMesh {k} ({shafts[a].name!r} -> {shafts[b].name!r}) closes a loop of "
                    f"gears (or joins two shafts whose speeds are already set); gear loops are "
                    f"not supported. Remove the mesh or the explicit speed_ratio.",
                    gear=k,
                )
            spin[other] = -spin[j]
            plan.append(("gear", other, j, k))
            frontier.append(other)
        for a, b, owner in links:
            if j not in (topo.shaft_index(a), topo.shaft_index(b)):
                continue
            other = topo.shaft_index(b if topo.shaft_index(a) == j else a)
            if spin[other] is None:
                spin[other] = spin[j]
                plan.append(("same", other, j))
                frontier.append(other)
            elif spin[other] != spin[j]:
                raise SpeedPlanError(
                    f"{owner}: it couples shaft {shafts[j].name!r} to {shafts[other].name!r}, "
                    f"which turn in opposite directions; coupled shafts turn as one. Remove the "
                    f"coupling or the explicit speed_ratio.",
                    shaft=shafts[other].name,
                )
            # both speeds set: the coupling checks that they are equal (check_speeds)
    missing = [shafts[i].name for i in range(n) if spin[i] is None]
    if missing:
        raise SpeedPlanError(
            f"Shafts {missing} have no speed: give each a signed 'speed_ratio' (relative to the "
            f"driving shaft '{shafts[0].name}') or connect it to the train with a GearMesh "
            f"or a Coupling.",
            shaft=missing[0],
        )
    return tuple(plan), tuple(int(s) for s in spin)
