"""Immutable pytree dataclasses.

`pytree_dataclass` turns a class into a frozen dataclass registered as a JAX pytree. Fields listed
in ``meta`` are static (topology: names, node numbers, flags) and are part of the tree structure;
every other field is a leaf (a physical parameter that can be differentiated).

Unflattening bypasses ``__init__``: the validation in ``__post_init__`` runs on what a user builds,
never on tracers or on the placeholders JAX passes around inside transformations (the same design
as Equinox modules).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, TypeVar

import jax

T = TypeVar("T")


def pytree_dataclass(
    *, meta: tuple[str, ...] = (), eq: bool = False
) -> Callable[[type[T]], type[T]]:
    """Class decorator: frozen dataclass + pytree with static ``meta`` fields.

    ``eq=True`` gives value equality and hashing: use it for classes that hold only static,
    hashable fields and serve as static data of other pytrees (so that two systems built from
    the same topology share compiled code). Classes with array leaves keep identity equality.
    """

    def wrap(cls: type[T]) -> type[T]:
        cls = dataclasses.dataclass(frozen=True, eq=eq, repr=True)(cls)
        names = [f.name for f in dataclasses.fields(cls)]
        unknown = set(meta) - set(names)
        if unknown:
            raise TypeError(f"{cls.__name__}: meta fields {sorted(unknown)} are not fields")
        data = tuple(n for n in names if n not in meta)
        keys = tuple(jax.tree_util.GetAttrKey(n) for n in data)

        def flatten_with_keys(obj: Any):
            return (
                [(k, getattr(obj, n)) for k, n in zip(keys, data, strict=True)],
                tuple(getattr(obj, n) for n in meta),
            )

        def flatten(obj: Any):
            return [getattr(obj, n) for n in data], tuple(getattr(obj, n) for n in meta)

        def unflatten(aux: tuple, children: Any) -> Any:
            obj = object.__new__(cls)
            for n, v in zip(data, children, strict=True):
                object.__setattr__(obj, n, v)
            for n, v in zip(meta, aux, strict=True):
                object.__setattr__(obj, n, v)
            return obj

        jax.tree_util.register_pytree_with_keys(cls, flatten_with_keys, unflatten, flatten)
        return cls

    return wrap


def replace(obj: T, **changes: Any) -> T:
    """Copy of a pytree dataclass with some fields replaced (validated like a new object)."""
    return dataclasses.replace(obj, **changes)  # type: ignore[type-var]
