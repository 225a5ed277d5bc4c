"""A complete analysis case: the system, its unbalances, the probes to report, and a speed range.

This is what a model file holds and what the command line runs. ``Model`` is a plain frozen
dataclass (not a pytree): the differentiable parts are ``system`` and ``unbalances``.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

from .harmonic import Unbalance
from .system import System


class Probe(NamedTuple):
    """A named measurement location: a node of a shaft (lateral displacement)."""

    name: str
    shaft: str
    node: int


@dataclasses.dataclass(frozen=True)
class Model:
    """System + unbalances + probes + analysis settings.

    Attributes:
      name: short identifier (used for output folders).
      system: the rotor train.
      unbalances: the unbalance set to analyse.
      probes: locations to report.
      speed_range: (lo, hi) driving speed range (rad/s) for the response sweep.
      rated_speed: rated driving speed (rad/s) for orbits and single-speed results.
      description: free text.
      assumptions: list of modelling assumptions (data the source does not give).
    """

    name: str
    system: System
    unbalances: tuple[Unbalance, ...]
    probes: tuple[Probe, ...] = ()
    speed_range: tuple[float, float] | None = None
    rated_speed: float | None = None
    description: str = ""
    assumptions: tuple[str, ...] = ()

    def __post_init__(self):
        object.__setattr__(self, "unbalances", tuple(self.unbalances))
        object.__setattr__(self, "probes", tuple(Probe(*p) for p in self.probes))
        object.__setattr__(self, "assumptions", tuple(self.assumptions))
        for p in self.probes:
            self.system.dof(p.shaft, p.node, "u")  # raises ValueError naming the problem
        if self.speed_range is not None:
            lo, hi = (float(x) for x in self.speed_range)
            if not 0 <= lo < hi:
                raise ValueError(
                    f"Model {self.name!r}: speed_range must be (lo, hi) rad/s with "
                    f"0 <= lo < hi, got {self.speed_range}."
                )
            object.__setattr__(self, "speed_range", (lo, hi))
        if self.rated_speed is not None:
            object.__setattr__(self, "rated_speed", float(self.rated_speed))

    def probe(self, name: str) -> Probe:
        for p in self.probes:
            if p.name == name:
                return p
        raise ValueError(
            f"Model {self.name!r}: no probe named {name!r}; probes are "
            f"{[p.name for p in self.probes]}."
        )
