"""Shipped example models. Each module has ``build(**options) -> jaxrotor.model.case.Model``.

``load_example(name)`` builds one by name (``"turbo-chiller"``, ``"turbo-chiller-gears"``,
``"turbo-chiller-fluid-film"``, ``"jeffcott"``, ``"dual-spool"``);
modules are imported only when asked for.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..model.case import Model

EXAMPLES = {
    "turbo-chiller": "jaxrotor.examples.turbo_chiller",
    "turbo-chiller-gears": "jaxrotor.examples.turbo_chiller_gears",
    "turbo-chiller-fluid-film": "jaxrotor.examples.turbo_chiller_fluid_film",
    "jeffcott": "jaxrotor.examples.jeffcott",
    "dual-spool": "jaxrotor.examples.dual_spool",
}


def load_example(name: str, **options: Any) -> Model:
    """Build the shipped example ``name`` (see ``EXAMPLES``)."""
    if name not in EXAMPLES:
        raise ValueError(f"unknown example {name!r}; the examples are {sorted(EXAMPLES)}.")
    return importlib.import_module(EXAMPLES[name]).build(**options)
