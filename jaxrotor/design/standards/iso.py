r"""ISO formulas: ISO 21940-11 (ex ISO 1940-1) balance quality grades and permissible residual
unbalance with its allocation to correction planes; ISO 20816-3 casing velocity zones and
ISO 7919-3 shaft displacement zones (sources: the package docstring,
``jaxrotor.design.standards``)."""

from __future__ import annotations

import math
from types import MappingProxyType

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from ... import units
from ._checks import check_positive

# ----------------------------------------------------------------------------- ISO 21940-11
#: ISO 21940-11 (ISO 1940-1) balance quality grades: name -> G = e_per Omega (m/s).
ISO_GRADES = MappingProxyType(
    {
        name: g * 1e-3
        for name, g in (
            ("G4000", 4000.0),
            ("G1600", 1600.0),
            ("G630", 630.0),
            ("G250", 250.0),
            ("G100", 100.0),
            ("G40", 40.0),
            ("G16", 16.0),
            ("G6.3", 6.3),
            ("G2.5", 2.5),
            ("G1", 1.0),
            ("G0.4", 0.4),
        )
    }
)
#: Typical machinery per grade (ISO 1940-1 Table 1, abridged, from memory **[std]**).
ISO_GRADE_EXAMPLES = MappingProxyType(
    {
        "G4000": "crankshaft drives of rigid slow marine diesel engines (uneven cylinders)",
        "G1600": "crankshaft drives of rigidly mounted large two-cycle engines",
        "G630": "crankshaft drives of rigidly mounted large four-cycle engines",
        "G250": "crankshaft drives of rigidly mounted fast four-cylinder diesel engines",
        "G100": "crankshaft drives of fast diesel engines with six or more cylinders",
        "G40": "car wheels, wheel rims, drive shafts",
        "G16": "drive shafts with special requirements; crushing and agricultural machinery",
        "G6.3": "pumps, fans, flywheels, general machinery, process plant parts, normal electrical "
        "armatures",
        "G2.5": "gas and steam turbines, turbo-compressors, turbo-generators, machine-tool drives, "
        "medium and large electric armatures with special requirements",
        "G1": "grinding-machine drives, small electrical armatures with special requirements",
        "G0.4": "spindles, discs and armatures of precision grinders, gyroscopes",
    }
)


def iso_grade(grade: str | float) -> float:
    """Balance quality ``G`` (m/s) of a grade name (``"G2.5"``) or a number already in m/s."""
    if isinstance(grade, str):
        key = grade.strip().upper()
        key = key if key.startswith("G") else "G" + key
        if key not in ISO_GRADES:
            raise ValueError(
                f"iso_grade: unknown grade {grade!r}; ISO 21940-11 grades are "
                f"{list(ISO_GRADES)} (or give G in m/s, e.g. 2.5e-3)."
            )
        return ISO_GRADES[key]
    check_positive(grade, "grade", "iso_grade")
    return grade


def iso_permissible_unbalance(grade: str | float, mass: ArrayLike, speed: ArrayLike) -> jax.Array:
    r"""ISO 21940-11 permissible residual unbalance ``U_per = G m / Omega`` (kg m) of a rigid rotor.

    ``G`` (m/s) is the balance quality (:func:`iso_grade`: ``"G2.5"`` -> 2.5e-3 m/s), ``m`` (kg)
    the rotor mass, ``Omega`` (rad/s) the maximum service speed. In the standard's units
    ``U_per [g mm] = 1000 G [mm/s] m [kg] / Omega [rad/s] = 9549 G m / n [rpm]``; the permissible
    specific unbalance is ``e_per = G / Omega`` (:func:`iso_permissible_eccentricity`). ``U_per`` is
    the total for the rotor: allocate it to the correction planes (:func:`allocate`,
    :func:`iso_bearing_allocation`). Source: ISO 21940-11:2016 (ex ISO 1940-1:2003).
    Chiller G2.5 (notes section 4): driver 308.35 kg at 3420 rpm -> 2152 g mm; driven 18.37 kg at
    11845 rpm -> 37.0 g mm.
    """
    g = iso_grade(grade)
    check_positive(mass, "mass", "iso_permissible_unbalance")
    check_positive(speed, "speed", "iso_permissible_unbalance")
    return g * jnp.asarray(mass, jnp.float64) / jnp.asarray(speed, jnp.float64)


def iso_permissible_eccentricity(grade: str | float, speed: ArrayLike) -> jax.Array:
    """ISO 21940-11 permissible specific unbalance ``e_per = G / Omega`` (m)."""
    check_positive(speed, "speed", "iso_permissible_eccentricity")
    return iso_grade(grade) / jnp.asarray(speed, jnp.float64)


def allocate(total: ArrayLike, shares: ArrayLike) -> jax.Array:
    """Split ``total`` over correction planes in proportion to ``shares`` (>= 0, not all 0)."""
    w = np.asarray(shares, dtype=np.float64)
    if w.ndim != 1 or w.size == 0 or np.any(w < 0) or not np.any(w > 0):
        raise ValueError(
            f"allocate: 'shares' must be a 1-D array of >= 0 numbers, not all 0; "
            f"got {shares!r}."
        )
    return jnp.asarray(total, jnp.float64) * jnp.asarray(w / w.sum())


def iso_bearing_allocation(
    total: ArrayLike,
    distance_a: float,
    distance_b: float,
    *,
    limits: tuple[float, float] | None = (0.3, 0.7),
) -> tuple[jax.Array, jax.Array]:
    r"""ISO 21940-11 allocation of ``U_per`` to two planes at (or near) bearings A and B.

    ``U_A = U_per L_B / L``, ``U_B = U_per L_A / L`` with ``L_A``, ``L_B`` the axial distances of
    the centre of mass from A and B and ``L = L_A + L_B`` (the static bearing-load shares of a rigid
    rotor between the bearings). ``limits``: each share is clipped to [0.3, 0.7] of ``U_per`` for
    rotors with the centre of mass far from mid-span **[std, uncertain: from memory of ISO
    1940-1:2003]**; ``None`` disables the clip. Planes outside the bearings (overhung)
    follow other rules of the standard, not implemented. Returns ``(U_A, U_B)``.
    """
    la, lb = float(distance_a), float(distance_b)
    if la < 0 or lb < 0 or la + lb <= 0:
        raise ValueError(
            "iso_bearing_allocation: distances of the centre of mass from the "
            f"bearings must be >= 0 with a positive sum (centre of mass between), "
            f"got {la}, {lb}."
        )
    share_a = lb / (la + lb)
    if limits is not None:
        share_a = min(max(share_a, limits[0]), limits[1])
    total = jnp.asarray(total, jnp.float64)
    return total * share_a, total * (1.0 - share_a)


# ----------------------------------------------------------------------------- ISO 20816 / 7919
#: ISO 20816-3 casing velocity zone boundaries A/B, B/C, C/D (m/s r.m.s., 10-1000 Hz) **[std]**,
#: by (machine group, support): group 1 = above 300 kW, group 2 = 15-300 kW.
ISO20816_3_VELOCITY_BOUNDARIES = MappingProxyType(
    {
        (1, "rigid"): (2.3e-3, 4.5e-3, 7.1e-3),
        (1, "flexible"): (3.5e-3, 7.1e-3, 11.0e-3),
        (2, "rigid"): (1.4e-3, 2.8e-3, 4.5e-3),
        (2, "flexible"): (2.3e-3, 4.5e-3, 7.1e-3),
    }
)
#: ISO 7919-3 shaft relative displacement boundaries ``S_p-p = c / sqrt(n [rpm])`` um, with
#: c = 4800 (A/B), 9000 (B/C), 13200 (C/D) **[std]**.
ISO7919_3_CONSTANTS_UM = (4800.0, 9000.0, 13200.0)


def _zone(value, boundaries) -> str:
    v = float(value)
    if not math.isfinite(v) or v < 0:
        raise ValueError(f"zone: the vibration value must be finite and >= 0, got {value!r}.")
    for name, b in zip("ABC", boundaries, strict=True):
        if v < b:
            return name
    return "D"


def iso20816_3_zone(velocity_rms: float, group: int = 1, support: str = "rigid") -> str:
    """ISO 20816-3 evaluation zone 'A'..'D' of a casing velocity (m/s r.m.s.) **[std]**.

    Zone A: newly commissioned; B: unrestricted long-term operation; C: restricted; D: damage.
    A value on a boundary belongs to the upper zone. The 600 kW chiller is group 1.
    """
    key = (group, support)
    if key not in ISO20816_3_VELOCITY_BOUNDARIES:
        raise ValueError(
            f"iso20816_3_zone: (group, support) must be one of "
            f"{list(ISO20816_3_VELOCITY_BOUNDARIES)}, got {key}."
        )
    return _zone(velocity_rms, ISO20816_3_VELOCITY_BOUNDARIES[key])


def iso7919_3_boundaries(speed: ArrayLike) -> tuple[jax.Array, jax.Array, jax.Array]:
    """ISO 7919-3 shaft displacement zone boundaries (A/B, B/C, C/D) in m p-p at ``speed`` (rad/s).

    ``S_p-p = (4800, 9000, 13200) / sqrt(n) um``, n in rpm **[std]**. Pinion at 11845 rpm:
    44 / 83 / 121 um (notes section 4).
    """
    check_positive(speed, "speed", "iso7919_3_boundaries")
    n = jnp.asarray(speed, jnp.float64) / units.RPM
    return tuple(c * units.UM / jnp.sqrt(n) for c in ISO7919_3_CONSTANTS_UM)


def iso7919_3_zone(displacement_pp: float, speed: ArrayLike) -> str:
    """ISO 7919-3 zone 'A'..'D' of a shaft relative displacement (m p-p) at ``speed`` (rad/s)."""
    return _zone(displacement_pp, [float(b) for b in iso7919_3_boundaries(speed)])
