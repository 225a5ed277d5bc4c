"""Shipped example models. Each module has ``build(**options) -> jaxrotor.model.case.Model``.

``load_example(name)`` builds one by name (``"turbo-chiller"``, ``"turbo-chiller-fluid-film"``,
``"jeffcott"``, ``"dual-spool"``);
modules are imported only when asked for.
"""

from __future__ import annotations

import importlib

EXAMPLES = {
    "turbo-chiller": "jaxrotor.examples.turbo_chiller",
    "turbo-chiller-fluid-film": "jaxrotor.examples.turbo_chiller_fluid_film",
    "jeffcott": "jaxrotor.examples.jeffcott",
    "dual-spool": "jaxrotor.examples.dual_spool",
}


def load_example(name: str, **options):
    """Build the shipped example ``name`` (see ``EXAMPLES``)."""
    if name not in EXAMPLES:
        raise ValueError(f"unknown example {name!r}; the examples are {sorted(EXAMPLES)}.")
    return importlib.import_module(EXAMPLES[name]).build(**options)
