"""The tabulated mode of the ``fluid_film_bearing`` element
(``jaxrotor.elements.fluid_film_bearing``, module docstring): each fluid-film bearing replaced by
a ``Bearing`` whose speed table is one compiled ``jaxrotor.bearings.coefficients`` call."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._validate import FieldError, is_traced
from ._film_models import model_of
from .bearing import Bearing


def tabulate_fluid_film(
    system: Any, speeds: Any, *, clamp: bool = False, interpolation: str = "linear"
) -> Any:
    """``system`` with every ``FluidFilmBearing`` replaced by a tabulated ``Bearing``: the
    tabulated mode (see the module docstring).

    ``speeds``: driving speeds (rad/s, > 0, strictly increasing); each bearing's table is at
    its own shaft's speeds ``|r_s| speeds`` (one compiled call of
    ``jaxrotor.bearings.coefficients`` per bearing, in the shaft's frame of rotation). With
    concrete inputs, a speed or load the film cannot carry raises ``ValueError`` naming it.
    Called inside a differentiated function, the tables are differentiable functions of the
    geometry. ``clamp``: the tables' ``clamp`` (hold the end values outside them);
    ``interpolation``: the tables' ``interpolation`` (``"linear"`` or ``"spline"``, see
    ``jaxrotor.Bearing``).
    """
    from .. import bearings
    from .fluid_film_bearing import FLUID_FILM_BEARING

    items = system.items(FLUID_FILM_BEARING)
    if not items:
        return system
    ratios = np.asarray(system.speed_ratios())
    spins = dict(zip(system.topology.shaft_names, system.topology.spin, strict=True))
    grid = np.asarray(speeds, dtype=np.float64) if not is_traced(speeds) else speeds
    out = []
    for b in items:
        owner = FLUID_FILM_BEARING.owner(b)
        if b.load is None:
            FLUID_FILM_BEARING.params(b)  # raises, naming 'load'
        own = abs(float(ratios[system.shaft_index(b.shaft)])) * grid
        spin = spins[b.shaft]
        model = model_of(b.geometry, owner)
        s = np.array([1.0, float(spin)])
        geometry = model.rotation_frame(b.geometry, float(spin))
        try:
            eq = bearings.coefficients(geometry, own, s * b.load)
        except FieldError as exc:
            raise FieldError(f"{owner}: {exc}", field=exc.field) from None
        mirror = np.outer(s, s)
        K, C = eq.K * mirror, eq.C * mirror
        coeffs = {
            f"{m}{i}{j}": X[:, a, c]
            for m, X in (("k", K), ("c", C))
            for a, i in enumerate("xy")
            for c, j in enumerate("xy")
        }
        out.append(
            Bearing(b.shaft, b.node, speeds=own, clamp=clamp, interpolation=interpolation, **coeffs)
        )
    return system.replace_components(
        {"fluid_film_bearing": (), "bearing": (*system.bearings, *out)}
    )
