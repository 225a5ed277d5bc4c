"""``differences(a, b)``: every field where two models (or parts of them) differ, floats bit for
bit."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np


def differences(a: Any, b: Any, path: str = "model") -> list[str]:
    """Every field where ``a`` and ``b`` differ: floats and arrays bit for bit (dtype, shape and
    bits), strings, ints, flags and node numbers by value. Empty if the models are identical.

    Works on ``Model``s and on any of their parts (``System``, components, tuples of them).
    """
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        if type(a) is not type(b):
            return [f"{path}: {type(a).__name__} != {type(b).__name__}"]
        out = []
        for f in dataclasses.fields(a):
            out += differences(getattr(a, f.name), getattr(b, f.name), f"{path}.{f.name}")
        return out
    if isinstance(a, tuple | list):
        if not isinstance(b, tuple | list) or len(a) != len(b):
            return [f"{path}: {a!r} != {b!r}"]
        out = []
        fields = getattr(a, "_fields", None)
        for j, (x, y) in enumerate(zip(a, b, strict=True)):
            out += differences(x, y, f"{path}.{fields[j]}" if fields else f"{path}[{j}]")
        return out
    if a is None or b is None or isinstance(a, str | bool) or isinstance(b, str | bool):
        same = type(a) is type(b) and a == b
        return [] if same else [f"{path}: {a!r} != {b!r}"]
    if isinstance(a, int | np.integer) and isinstance(b, int | np.integer):
        return [] if int(a) == int(b) else [f"{path}: {a!r} != {b!r}"]
    x, y = np.asarray(a), np.asarray(b)
    if x.dtype != y.dtype or x.shape != y.shape or x.tobytes() != y.tobytes():
        return [f"{path}: {x!r} != {y!r}"]
    return []
