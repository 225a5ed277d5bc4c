"""Parameter selection for a fit: glob patterns or a predicate on the names of
:func:`jaxrotor.design.sensitivity.parameters`, and the model at ``p = p0 exp(theta)``."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import jax
import jax.numpy as jnp

from ...model.components import Unbalance
from ...model.system import System
from ..sensitivity import Parameter, glob_pattern, parameters


def select(
    system: System,
    unbalances: Sequence[Unbalance],
    which: Sequence[str] | str | Callable[[Parameter], bool],
) -> tuple[Parameter, ...]:
    """The parameters chosen by ``which`` (glob patterns on names, or a predicate), validated."""
    params = parameters(system, tuple(unbalances))
    if callable(which):
        chosen = [p for p in params if which(p)]
    else:
        pats = [which] if isinstance(which, str) else list(which)
        chosen = []
        for pat in pats:
            hit = [p for p in params if glob_pattern(pat).match(p.name)]
            if not hit:
                raise ValueError(
                    f"fit: the selection {pat!r} matches no parameter; names look like "
                    f"'gears[0].stiffness', 'bearings[2].kxx', 'shafts[0].outer_diameters[3]' "
                    f"(jaxrotor.design.sensitivity.parameters lists them all)."
                )
            chosen += [p for p in hit if p not in chosen]
    if not chosen:
        raise ValueError("fit: the selection chose no parameter.")
    zero = [p.name for p in chosen if p.value == 0]
    if zero:
        raise ValueError(
            f"fit: {zero} are 0; parameters are fitted in log space (p = p0 exp(theta)), so a "
            f"starting value of 0 cannot move. Start them from a small non-zero guess."
        )
    return tuple(chosen)


def apply_theta(
    params: Sequence[Any],
    treedef: Any,
    sel: tuple[tuple[int, tuple[int, ...]], ...],
    theta: jax.Array,
) -> tuple[System, tuple[Unbalance, ...]]:
    """Model with ``p = p0 exp(theta)`` for the selected entries ``sel`` of the leaves."""
    leaves = list(params)
    for k, (li, idx) in enumerate(sel):
        leaf = jnp.asarray(leaves[li], dtype=jnp.float64)
        factor = jnp.exp(theta[k])
        leaves[li] = leaf * factor if not idx else leaf.at[idx].multiply(factor)
    return jax.tree_util.tree_unflatten(treedef, leaves)
