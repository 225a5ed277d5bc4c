"""Inter-shaft bearing: 8 coefficients on the relative lateral motion of nodes on two shafts.

The ``inter_shaft_bearing`` element kind. Between node a and node b it acts on
``[u_a - u_b, v_a - v_b]``, so its 4 x 4 matrices on ``[u_a, v_a, u_b, v_b]`` are
``[[k, -k], [-k, k]]`` (``jaxrotor.elements.bearing.relative``). Its speed table refers to the
relative speed ``|Omega_a - Omega_b|`` or to the speed of ``speed_shaft``.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Mapping
from typing import Any

import numpy as np

from .. import dofs
from .._pytree import pytree_dataclass
from .bearing import CoefficientKind, check_coefficient_table, coefficient_fields, relative
from .protocol import Field, register


@pytree_dataclass(
    meta=(
        "shaft_a",
        "node_a",
        "shaft_b",
        "node_b",
        "speed_shaft",
        "clamp",
        "interpolation",
        "extrapolate",
    )
)
class InterShaftBearing:
    """Bearing between a node on one shaft and a node on another (relative motion).

    ``speed_shaft``: the shaft whose speed magnitude the ``speeds`` table refers to; ``None``
    means the relative speed ``|Omega_a - Omega_b|`` (usual for inter-shaft rolling bearings).
    ``clamp``, ``interpolation``, ``extrapolate``: as for ``Bearing``.
    """

    shaft_a: str
    node_a: int
    shaft_b: str
    node_b: int
    kxx: Any = 0.0
    kxy: Any = 0.0
    kyx: Any = 0.0
    kyy: Any = 0.0
    cxx: Any = 0.0
    cxy: Any = 0.0
    cyx: Any = 0.0
    cyy: Any = 0.0
    speeds: Any = None
    speed_shaft: str | None = None
    clamp: bool = False
    interpolation: str = "linear"
    extrapolate: bool = False

    def __post_init__(self):
        owner = (
            f"InterShaftBearing({self.shaft_a!r} node {self.node_a}, "
            f"{self.shaft_b!r} node {self.node_b})"
        )
        if self.shaft_a == self.shaft_b:
            raise ValueError(
                f"{owner}: both nodes are on shaft '{self.shaft_a}'; an inter-shaft bearing "
                f"joins two different shafts (use a Bearing, or model a stiffness in the shaft)."
            )
        check_coefficient_table(self, owner)


class InterShaftBearingKind(CoefficientKind):
    """The ``inter_shaft_bearing`` kind: two nodes on two shafts, relative motion on ``[u, v]``."""

    name = "inter_shaft_bearing"
    component = InterShaftBearing
    field = "inter_shaft_bearings"
    label = "inter-shaft bearings"
    nodes = (("shaft_a", "node_a"), ("shaft_b", "node_b"))
    schema = (
        Field("shaft_a", "shaft", required=True),
        Field("node_a", "node", required=True),
        Field("shaft_b", "shaft", required=True),
        Field("node_b", "node", required=True),
        Field("speed_shaft", "shaft"),
        *coefficient_fields(),
    )

    def owner(self, item: InterShaftBearing) -> str:
        return (
            f"InterShaftBearing({item.shaft_a!r} node {item.node_a}, {item.shaft_b!r} node "
            f"{item.node_b})"
        )

    def validate(
        self, item: InterShaftBearing, shaft_index: Callable[[str, str, str], int]
    ) -> None:
        if item.speed_shaft is not None:
            owner = f"InterShaftBearing({item.shaft_a!r}, {item.shaft_b!r})"
            shaft_index(item.speed_shaft, owner, "speed_shaft")

    def element_dofs(self, first: tuple[int, ...]) -> np.ndarray:
        return np.concatenate([dofs.node_dofs(f)[dofs.TRANSLATION] for f in first])

    def speed_shafts(self, item: InterShaftBearing) -> tuple[str, ...]:
        if item.speed_shaft is not None:
            return (item.speed_shaft,)
        return (item.shaft_a, item.shaft_b)

    def kernel(self, p: Mapping[str, Any], ratios: Any, speed: Any, group: Hashable) -> dict:
        k, c = self.coefficients(p, ratios, speed, group)
        return {"K": relative(k), "C": relative(c)}


INTER_SHAFT_BEARING = register(InterShaftBearingKind())
