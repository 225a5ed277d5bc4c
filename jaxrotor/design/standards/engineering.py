"""The standards' formulas in the engineering units they print (g mm, um, rpm), converted
through :mod:`jaxrotor.units`."""

from __future__ import annotations

import jax
from jax.typing import ArrayLike

from ... import units
from .api import api_unbalance, api_vibration_limit
from .iso import iso7919_3_boundaries, iso_grade, iso_permissible_unbalance


def api_unbalance_gmm(
    mass_kg: ArrayLike,
    speed_rpm: ArrayLike,
    *,
    multiplier: float = 1.0,
    speed_cap_rpm: ArrayLike | None = None,
) -> jax.Array:
    """:func:`api_unbalance` in g mm from kg and rpm: ``multiplier x 6350 W / N``."""
    cap = None if speed_cap_rpm is None else units.rpm_to_rad_s(speed_cap_rpm)
    u = api_unbalance(mass_kg, units.rpm_to_rad_s(speed_rpm), multiplier=multiplier, speed_cap=cap)
    return units.kgm_to_gmm(u)


def api_vibration_limit_um(speed_rpm: ArrayLike, *, cap_um: ArrayLike | None = None) -> jax.Array:
    """:func:`api_vibration_limit` in um p-p from rpm: ``25.4 sqrt(12000 / N)``."""
    cap = None if cap_um is None else units.um_to_m(cap_um)
    return units.m_to_um(api_vibration_limit(units.rpm_to_rad_s(speed_rpm), cap=cap))


def iso_permissible_unbalance_gmm(
    grade: str | float, mass_kg: ArrayLike, speed_rpm: ArrayLike
) -> jax.Array:
    """:func:`iso_permissible_unbalance` in g mm; ``grade`` a name ("G2.5") or G in mm/s (2.5)."""
    g = iso_grade(grade) if isinstance(grade, str) else float(grade) * units.MM
    return units.kgm_to_gmm(iso_permissible_unbalance(g, mass_kg, units.rpm_to_rad_s(speed_rpm)))


def iso7919_3_boundaries_um(speed_rpm: ArrayLike) -> tuple[jax.Array, jax.Array, jax.Array]:
    """:func:`iso7919_3_boundaries` in um p-p from rpm."""
    return tuple(units.m_to_um(b) for b in iso7919_3_boundaries(units.rpm_to_rad_s(speed_rpm)))
