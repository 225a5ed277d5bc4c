"""Argument checks shared by the formula modules of ``jaxrotor.design.standards``."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..._validate import is_traced


def check_positive(x: Any, name: str, owner: str) -> None:
    """ValueError naming the argument when a concrete input is not finite and > 0."""
    if is_traced(x):
        return
    arr = np.asarray(x, dtype=np.float64)
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ValueError(f"{owner}: '{name}' must be finite and > 0 (SI units), got {x!r}.")
