"""The ROSS import hook of an element kind (``ElementKind.ross``).

``jaxrotor.io.ross`` imports a ROSS rotor generically: the shaft elements make the ``Shaft``;
every other ROSS element is claimed by the hook of one registered kind, read into a plain record
and built into jaxrotor components. A kind declares a tuple of ``RossHook``s (one per ROSS
element family it maps, in the order its components are listed); the disk kind claims
``DiskElement`` and ``PointMass``, the bearing kind every ``BearingElement``.

**Claims.** A ROSS object is claimed by the hook that names its class, or the nearest base
class along its MRO (``"BearingElement"`` claims ``SealElement``, ``LabyrinthSeal``, ...). A
file table ``["<Class>_<tag>"]`` carries only its class name, so a hook may also claim the
tables (and objects) of unclaimed classes that have all of its ``keys`` (the bearing hook:
``("kxx",)``, the seals and bearings ROSS saves under their own class names). A class named by
two hooks is an error; an element no hook claims is an error naming it.

**Order.** Each kind's components are those its own hooks build (hook by hook, each in ROSS
order), then those built for it elsewhere, in the order they were made: the lumped shaft layers
first, then other kinds' hooks in registry order (a bearing's mass, built as a ``Disk``).

This module imports nothing from jaxrotor, so element modules can use it without cycles.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

#: ``get(key, default=None)`` of one ROSS element: an attribute of a ROSS object or a key of a
#: table of ROSS's saved file, so that one ``record`` function reads both.
Getter = Callable[..., Any]


def node_number(value: Any, owner: str) -> int:
    """A ROSS node number ``n`` as an int; ``ValueError`` unless it is a whole number."""
    if isinstance(value, bool) or not float(value).is_integer():
        raise ValueError(f"{owner}: node n={value!r} must be an integer.")
    return int(value)


@dataclasses.dataclass
class RossContext:
    """What a hook's ``build`` knows of the import.

    Attributes:
      shaft: the name of the imported jaxrotor shaft.
      n_elements: its number of elements (nodes ``0..n_elements``; ROSS numbers them alike),
        ROSS's shaft-element slots, couplings included.
      clamp: ``from_ross(clamp=...)``, for components with speed tables.
      assumptions: the approximations made so far (``Model.assumptions``); add with ``assume``.
      interpolation: ``from_ross(interpolation=...)``: ``"ross"``, ``"linear"`` or
        ``"spline"``, for components with speed tables.
      extrapolate: ``from_ross(extrapolate=...)``, for components with speed tables.
      gears: the ROSS gear records on this shaft by node (``GearElement``s, the disk kind's
        hook adds them), from which the importer builds the gear meshes.
      segments: where the ROSS rotor is split into several jaxrotor shafts (at its couplings,
        ``RossHook.shaft_slot``): ``(shaft name, first ROSS node)`` of each, the first named
        ``shaft``; empty: one shaft. Components built on ``shaft`` with ROSS's node numbers are
        moved to the right shaft afterwards (``node_at``).
    """

    shaft: str
    n_elements: int
    clamp: bool
    assumptions: list[str] = dataclasses.field(default_factory=list)
    interpolation: str = "linear"
    extrapolate: bool = False
    gears: dict[int, dict] = dataclasses.field(default_factory=dict)
    segments: tuple[tuple[str, int], ...] = ()

    def node_at(self, n: int) -> tuple[str, int]:
        """The jaxrotor ``(shaft, node)`` of ROSS node ``n`` of this rotor (``segments``)."""
        shaft, first = self.shaft, 0
        for name, start in self.segments:
            if n >= start:
                shaft, first = name, start
        return shaft, n - first

    def on_shaft(self, record: dict) -> int:
        """The node ``record["n"]``, checked to be on the shaft (``ValueError`` naming
        ``record["owner"]`` otherwise)."""
        n = node_number(record["n"], record["owner"])
        if not 0 <= n <= self.n_elements:
            raise ValueError(
                f"{record['owner']}: node {n} is outside the shaft (nodes 0..{self.n_elements})."
            )
        return n

    def assume(self, text: str) -> None:
        """Record an approximation the hook made (listed in ``Model.assumptions``)."""
        self.assumptions.append(text)


@dataclasses.dataclass(frozen=True)
class RossHook:
    """How the ROSS importer maps one family of ROSS elements to jaxrotor components.

    Attributes:
      classes: the ROSS class names claimed (the class or a base class of a ROSS object; the
        ``<Class>`` of a saved table ``["<Class>_<tag>"]``).
      record: ``record(get, owner, cls) -> dict``: the element as plain Python values, from
        ``get`` (a ``Getter``); ``owner`` names the element in messages and ``cls`` is its
        class name. The record must keep ``owner`` (and ``n`` for ``RossContext.on_shaft``).
      build: ``build(record, ctx) -> components``: jaxrotor components of any registered kinds
        (empty: the element adds nothing); ``ValueError`` naming ``record["owner"]`` and the fix
        for what jaxrotor cannot represent.
      label: plural label in the imported model's description (``"disks"``).
      keys: also claim the unclaimed elements that have all of these keys (see the module).
      shaft_slot: the ROSS element is one of the rotor's shaft elements (in
        ``Rotor.shaft_elements``, numbered ``n`` among them, between nodes ``n`` and ``n + 1``:
        a ``CouplingElement``); the importer splits the jaxrotor shaft there, and ``build`` finds
        the jaxrotor shaft and node of a ROSS node with ``RossContext.node_at``.
      describe: what the hook imports, for the error on an unclaimed element (default: the
        class names).
    """

    classes: tuple[str, ...]
    record: Callable[[Getter, str, str], dict]
    build: Callable[[dict, RossContext], Sequence[Any]]
    label: str
    keys: tuple[str, ...] = ()
    describe: str = ""
    shaft_slot: bool = False

    def __post_init__(self) -> None:
        if isinstance(self.classes, str) or not self.classes and not self.keys:
            raise ValueError(
                f"RossHook({self.label!r}): classes must be a tuple of ROSS class names (or "
                f"give keys); got {self.classes!r}."
            )

    @property
    def description(self) -> str:
        return self.describe or " and ".join(self.classes)
