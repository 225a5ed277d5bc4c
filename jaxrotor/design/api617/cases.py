"""Bearing cases: one ``System`` per case, and all of them as one pytree with a leading case
axis, so that an analysis runs over the cases with ``jax.vmap`` (one compiled computation)
instead of a Python loop.

A case replaces some of the model's bearings (``spec.BearingCase.replace``); the stacked
system has the nominal system's structure (topology, element groups) and every physical leaf
gains a leading axis of length ``n_cases``. That needs each replacement to have the shapes of
the bearing it replaces (the same table length), which ``case_systems`` checks.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from ...model.system import System
from .spec import Api617Spec


def replacement_key(key: int | tuple[str, int]) -> tuple[str, int]:
    """``(element kind name, index)`` of a ``BearingCase.replace`` key: an int is an index into
    ``System.bearings``; a ``(kind name, index)`` pair indexes that kind's components
    (``System.items(kind)``), e.g. a fluid-film bearing kind built from geometry."""
    if isinstance(key, tuple):
        kind, i = key
        return str(kind), int(i)
    return "bearing", int(key)


def case_systems(system: System, spec: Api617Spec) -> list[System]:
    """The nominal system and one system per bearing case, in ``spec.case_names`` order.

    ValueError naming the case and the component when a replacement's leaves do not have the
    shapes of the nominal one's (the cases could not be stacked).
    """
    spec.check(system)
    out = [system]
    for case in spec.cases:
        by_kind: dict[str, list] = {}
        for key, new in case.replace.items():
            kind, i = replacement_key(key)
            items = by_kind.setdefault(kind, list(system.items(kind)))
            old = items[i]
            a, b = jax.tree_util.tree_structure(old), jax.tree_util.tree_structure(new)
            shapes_old = [np.shape(x) for x in jax.tree_util.tree_leaves(old)]
            shapes_new = [np.shape(x) for x in jax.tree_util.tree_leaves(new)]
            if a != b or shapes_old != shapes_new:
                raise ValueError(
                    f"api617 bearing case {case.name!r}: {kind} {i} has leaf shapes "
                    f"{shapes_new}, the nominal one {shapes_old}. The cases are evaluated "
                    f"together, so give every case's table of a bearing the same speeds rows "
                    f"(and the same clamp) as the nominal table."
                )
            items[i] = new
        out.append(system.with_items({k: tuple(v) for k, v in by_kind.items()}))
    return out


def stack_cases(systems: list[System]) -> System:
    """The systems (same structure) as one pytree whose leaves have a leading case axis."""
    # stacked on the host, one transfer per leaf (a jnp.stack per leaf dispatches a computation)
    return jax.tree_util.tree_map(
        lambda *xs: jnp.asarray(np.stack([np.asarray(x) for x in xs])), *systems
    )


def unstack(tree: Any, index: int) -> Any:
    """Case ``index`` of a stacked pytree."""
    return jax.tree_util.tree_map(lambda x: x[index], tree)
