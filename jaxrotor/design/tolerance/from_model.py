"""Tolerance of a :class:`~jaxrotor.model.case.Model` with its defaults: one plane per unbalance
location, the model's probes and speed range, API A1 limits at each probe's shaft speed."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from jax.typing import ArrayLike

from ...model.case import Model, Probe
from ...model.system import System
from .. import standards
from .allocation import Tolerance, permissible_unbalance
from .influence import Plane, influence_coefficients


def api_probe_limits(
    system: System, probes: Sequence[Probe], mcs: float, *, cap: float | None = None
) -> np.ndarray:
    """API A1 limit (m p-p) at each probe, at the maximum continuous speed of the probe's shaft:
    ``A1 = 25.4 um sqrt(12000 / N_s)`` with ``N_s = |r_s| mcs`` (``mcs``: driving speed, rad/s)."""
    ratios = np.abs(np.asarray(system.speed_ratios()))
    speeds = [ratios[system.shaft_index(Probe(*p).shaft)] * float(mcs) for p in probes]
    return np.asarray(standards.api_vibration_limit(np.asarray(speeds), cap=cap))


def model_planes(model: Model) -> tuple[Plane, ...]:
    """One plane per unbalance location of a model, named ``"<shaft> node <n>"``."""
    out: dict[tuple[str, int], Plane] = {}
    for u in model.unbalances:
        out.setdefault((u.shaft, u.node), Plane(f"{u.shaft} node {u.node}", u.shaft, u.node))
    return tuple(out.values())


def model_tolerance(
    model: Model,
    *,
    planes: Sequence[Plane] | None = None,
    mcs: float | None = None,
    speeds: ArrayLike | None = None,
    n_speeds: int = 200,
    limits: ArrayLike | None = None,
    cap: float | None = None,
    **kwargs: Any,
) -> Tolerance:
    """:func:`permissible_unbalance` for a :class:`~jaxrotor.model.case.Model`, with its defaults.

    Planes: the model's unbalance locations (:func:`model_planes`); probes: the model's probes;
    speeds: ``n_speeds`` evenly over ``model.speed_range``; ``mcs``: maximum continuous driving
    speed (rad/s), default ``model.rated_speed``; limits: API A1 at each probe's shaft MCS
    (:func:`api_probe_limits`, optional ``cap``). Other keywords go to
    :func:`permissible_unbalance`.
    """
    planes = model_planes(model) if planes is None else planes
    if speeds is None:
        if model.speed_range is None:
            raise ValueError(f"Model {model.name!r} has no speed_range; pass speeds (rad/s).")
        speeds = np.linspace(*model.speed_range, n_speeds)
    if limits is None:
        mcs = model.rated_speed if mcs is None else mcs
        if mcs is None:
            raise ValueError(f"Model {model.name!r} has no rated_speed; pass mcs (rad/s).")
        limits = api_probe_limits(model.system, model.probes, mcs, cap=cap)
    infl = influence_coefficients(model.system, planes, model.probes, speeds)
    return permissible_unbalance(infl, limits, **kwargs)
