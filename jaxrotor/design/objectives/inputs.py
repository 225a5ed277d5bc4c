"""Checks of the inputs shared by the objectives' entry points: speeds, method, search settings,
batch size, and the normalised arguments of a call (``prepare``)."""

from __future__ import annotations

from collections.abc import Sequence

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from ... import solve
from ..._validate import is_traced
from ...analysis.harmonic import check_unbalances
from ...model.case import Probe
from ...model.components import Unbalance
from ...model.system import System
from ...solve.grid import ProbeKey, probe_keys

#: The peak definitions (``method=``); the index of each is a run-time argument of the compiled
#: objective.
METHODS = ("grid", "refine", "pnorm", "lse")

#: One probe: a ``Probe`` or a ``(shaft, node)`` pair.
ProbeSpec = Probe | tuple[str, int]


def check_speeds(system: System, speeds: ArrayLike) -> jax.Array:
    """A strictly increasing, non-empty speed grid (rad/s) as a float64 array; traced grids are
    taken as they are (``jaxrotor.solve.check_grid``)."""
    return jnp.asarray(solve.check_grid(system, speeds, "objectives", increasing=True))


def check_method(method: str, temperature: ArrayLike) -> None:
    """Raise ``ValueError`` for an unknown ``method`` or a concrete smooth-max temperature that
    is not a positive scalar."""
    if method not in METHODS:
        raise ValueError(f"method: must be one of {METHODS}, got {method!r}.")
    if method in ("pnorm", "lse") and not is_traced(temperature):
        if not (np.ndim(temperature) == 0 and float(temperature) > 0):
            raise ValueError(
                f"temperature: the smooth maximum needs a temperature > 0 (relative for 'pnorm', "
                f"e.g. 0.01; metres for 'lse'), got {temperature!r}."
            )


def check_search(n_candidates: int, n_zoom: int) -> None:
    """Raise ``ValueError`` unless ``n_candidates >= 1`` and ``n_zoom >= 0`` are ints."""
    if not (isinstance(n_candidates, int) and n_candidates >= 1):
        raise ValueError(f"n_candidates: must be an int >= 1, got {n_candidates!r}.")
    if not (isinstance(n_zoom, int) and n_zoom >= 0):
        raise ValueError(f"n_zoom: must be an int >= 0, got {n_zoom!r}.")


def batch_size_for(
    system: System, n_speeds: int, batch_size: int | None, solver: str = "auto"
) -> int:
    """Speeds per vmapped batch: ``batch_size`` checked, or the default of the solver's storage
    (``jaxrotor.solve.default_batch_size``), at most ``n_speeds``."""
    if batch_size is None:
        solver = solve.choose_solver(system, solver)
        batch_size = solve.solver_batch_size(system, solver, len(system.shafts))
    if not (isinstance(batch_size, int) and batch_size >= 1):
        raise ValueError(f"batch_size: must be an int >= 1, got {batch_size!r}.")
    return int(min(batch_size, n_speeds))


def prepare(
    system: System,
    unbalances: Sequence[Unbalance],
    speeds: ArrayLike,
    probes: ProbeSpec | Sequence[ProbeSpec],
    batch_size: int | None,
    solver: str,
) -> tuple[tuple[ProbeKey, ...], bool, tuple[Unbalance, ...], jax.Array, int, str]:
    """The checked arguments of an entry point: ``(probe keys, single probe given, unbalances,
    speeds, batch size, solver chosen)``."""
    keys, single = probe_keys(system, probes)
    unbalances = check_unbalances(system, unbalances)
    speeds = check_speeds(system, speeds)
    solver = solve.choose_solver(system, solver)
    batch = batch_size_for(system, speeds.shape[0], batch_size, solver)
    return keys, single, unbalances, speeds, batch, solver
