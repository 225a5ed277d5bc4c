"""ROSS bearings and seals -> ``Bearing``: coefficient tables sorted by speed, bearing masses
(a constant isotropic one becomes a point mass), and what has no jaxrotor equivalent."""

from __future__ import annotations

import numpy as np

from ...elements.bearing import COEFFICIENTS
from ...model.components import Bearing
from .records import AXIAL, MASSES
from .shaft import on_shaft


def bearing_of(
    b: dict, shaft: str, n_el: int, clamp: bool, assumptions: list[str]
) -> tuple[Bearing, float | None]:
    """The Bearing, and the point mass (kg) its isotropic constant bearing mass stands for."""
    owner = f"{b['owner']} ({b['class']})"
    n = on_shaft(b, n_el)
    if b["n_link"] is not None:
        raise ValueError(
            f"{owner}: n_link={b['n_link']} (a bearing between two nodes, e.g. to a support mass); "
            f"jaxrotor bearings act between a shaft node and ground. Replace the chain by one "
            f"equivalent bearing to ground."
        )
    freq = b["frequency"]
    rows = {k: b[k] for k in (*COEFFICIENTS, *MASSES, *AXIAL)}
    if freq is not None and freq.size > 1:
        for k, v in rows.items():
            if v.size == 1:
                rows[k] = np.full(freq.size, v[0])
            elif v.size != freq.size:
                raise ValueError(
                    f"{owner}: coefficient {k} has {v.size} values but the frequency "
                    f"table has {freq.size} rows."
                )
        order = np.argsort(freq, kind="stable")
        freq = freq[order]
        rows = {k: v[order] for k, v in rows.items()}
        if np.any(np.diff(freq) <= 0):
            raise ValueError(f"{owner}: the frequency table repeats a speed ({freq.tolist()}).")
        if freq[0] < 0:
            raise ValueError(f"{owner}: negative table speed {freq[0]} rad/s.")
    else:
        for k, v in rows.items():
            if v.size != 1:
                raise ValueError(
                    f"{owner}: coefficient {k} has {v.size} values but no frequency "
                    f"table (or a table of one row)."
                )
        freq = None
    m = {k: rows[k] for k in MASSES}
    mass = None
    if any(np.any(v != 0) for v in m.values()):
        if (
            np.any(m["mxy"] != 0)
            or np.any(m["myx"] != 0)
            or np.any(m["mxx"] != m["myy"])
            or np.any(m["mxx"] != m["mxx"][0])
            or m["mxx"][0] <= 0
        ):
            raise ValueError(
                f"{owner}: bearing mass coefficients (mxx, mxy, myx, myy); jaxrotor bearings have "
                f"none. Only a constant isotropic positive mass (mxx == myy, mxy == myx == 0) "
                f"is imported, as a point mass."
            )
        mass = float(m["mxx"][0])
        assumptions.append(f"{owner}: bearing mass mxx = myy = {mass} kg imported as a Disk.")
    coeffs = {k: (rows[k] if freq is not None else float(rows[k][0])) for k in COEFFICIENTS}
    return Bearing(shaft, n, speeds=freq, clamp=clamp, **coeffs), mass
