"""Write ross_bearings.json: ROSS 2.3.0's ``PlainJournal`` and ``TiltingPad`` on the geometries
of tests/test_bearings_ross.py, the reference numbers of its two tests.

Run from the repository root with ROSS installed (about 1.5 min, nearly all of it ROSS)::

    python tests/data/make_ross_bearings.py

The inputs are repeated here (not imported from the test module) so that the file records
exactly what ROSS was given; the tests check that their own inputs still agree. ROSS's
``TiltingPad`` (``match_eccentricity``) is given jaxrotor's journal position, so that position
is computed here with jaxrotor and stored too: the test checks that jaxrotor still finds it.
"""

from __future__ import annotations

import json
import math
import pathlib
import warnings

import numpy as np
import ross as rs
from ross.bearings.lubricants import lubricants_dict
from ross.bearings.plain_journal import PlainJournal as RossPlainJournal
from ross.bearings.tilting_pad import TiltingPad as RossTiltingPad
from ross.units import Q_

PLAIN = dict(W=112814.91, rpm=900.0, D=0.4, L=0.263144, c=1.95e-4, meshes=[[30, 6], [60, 12]])
TILTING = dict(
    D=101.6e-3, L=50.8e-3, c=74.9e-6, m=0.5, arc=60.0, t=12.7e-3, rpm=3000.0,
    W=[884.05, -2670.4], pivot=18.0, n_pads=5, meshes=[15, 30],
)  # fmt: skip
OUT = pathlib.Path(__file__).with_name("ross_bearings.json")


def lubricant() -> dict:
    """ISOVG32 with its two viscosity points made equal (isoviscous: ROSS's thermal loop keeps
    the reference viscosity)."""
    lub = dict(lubricants_dict["ISOVG32"])
    lub["liquid_viscosity2"] = lub["liquid_viscosity1"]
    return lub


def ross_plain(ne: int, na: int) -> list[float]:
    """[eccentricity x, kxx, kxy, kyx, kyy, cxx, cxy, cyx, cyy] from ROSS's PlainJournal."""
    p, lub = PLAIN, lubricant()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        b = RossPlainJournal(
            n=0, axial_length=p["L"], journal_radius=p["D"] / 2, radial_clearance=p["c"],
            elements_circumferential=ne, elements_axial=na, n_pad=1, pad_arc_length=360,
            preload=0, geometry="circular", reference_temperature=50,
            frequency=Q_([p["rpm"]], "RPM"), fxs_load=0, fys_load=-p["W"], groove_factor=[0.52],
            lubricant=lub, sommerfeld_type=2, initial_guess=[0.1, -0.1],
            method="perturbation", operating_type="flooded", oil_supply_pressure=0,
            oil_flow_v=Q_(37.86, "l/min"),
        )  # fmt: skip
    assert abs(b.reference_viscosity / lub["liquid_viscosity1"] - 1) < 1e-6
    k = [float(np.ravel(getattr(b, n))[0]) for n in ("kxx", "kxy", "kyx", "kyy")]
    c = [float(np.ravel(getattr(b, n))[0]) for n in ("cxx", "cxy", "cyx", "cyy")]
    return [float(b.equilibrium_pos[0]), *k, *c]


def jaxrotor_tilting_position() -> tuple[float, float]:
    """jaxrotor's journal equilibrium (eccentricity ratio, attitude angle in degrees) on the
    60 x 16 mesh of the test, in ROSS's pad-surface geometry (see the test's docstring)."""
    from jaxrotor.bearings import TiltingPad, coefficients

    p = TILTING
    R = p["D"] / 2
    Rp = R + p["c"] / (1 - p["m"])
    b = TiltingPad(
        diameter=2 * Rp, length=p["L"], clearance=p["c"],
        viscosity=lubricant()["liquid_viscosity1"], n_pads=p["n_pads"],
        pad_arc=math.radians(p["arc"]), pivot_angle=math.radians(p["pivot"]), preload=p["m"],
        pad_thickness=p["t"] - (Rp - R), n_theta=60, n_z=16, cavitation="gumbel",
    )  # fmt: skip
    r = coefficients(b, p["rpm"] * math.pi / 30 * R / Rp, np.asarray(p["W"]))
    ecc = float(r.eccentricity[0])
    att = math.degrees(math.atan2(float(r.y[0]), float(r.x[0]))) % 360
    return ecc, att


def ross_tilting(n: int, ecc: float, att: float) -> dict:
    """ROSS's TiltingPad at the given journal position: the condensed K, C (kxy, kyx as ROSS
    reports them, doubled), the pad tilts and the film force."""
    p = TILTING
    pivots = [p["pivot"] + 360.0 / p["n_pads"] * k for k in range(p["n_pads"])]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        b = RossTiltingPad(
            n=1, frequency=Q_([p["rpm"]], "RPM"), equilibrium_type="match_eccentricity",
            thermal_type="adiabatic", journal_diameter=p["D"], radial_clearance=p["c"],
            pad_thickness=p["t"], pivot_angle=Q_(pivots, "deg"),
            pad_arc=Q_([p["arc"]] * p["n_pads"], "deg"),
            pad_axial_length=Q_([p["L"]] * p["n_pads"], "m"), pre_load=[p["m"]] * p["n_pads"],
            offset=[0.5] * p["n_pads"], lubricant=lubricant(),
            oil_supply_temperature=Q_(40, "degC"), nx=n, nz=n, eccentricity=ecc,
            attitude_angle=Q_(att, "deg"), load=list(p["W"]),
            solver_options={"xtol": 1e-10, "ftol": 1e-10, "maxiter": 1000},
        )  # fmt: skip
    k = [float(np.ravel(getattr(b, n))[0]) for n in ("kxx", "kxy", "kyx", "kyy")]
    c = [float(np.ravel(getattr(b, n))[0]) for n in ("cxx", "cxy", "cyx", "cyy")]
    return dict(
        k=k, c=c, tilt=[float(a) for a in np.ravel(b.psi_pad)],
        force=[float(np.sum(b.force_x_dim)), float(np.sum(b.force_y_dim))],
    )  # fmt: skip


def main() -> None:
    ecc, att = jaxrotor_tilting_position()
    data = dict(
        ross_version=rs.__version__,
        viscosity=lubricant()["liquid_viscosity1"],
        plain=dict(inputs=PLAIN, ross={f"{a}x{b}": ross_plain(a, b) for a, b in PLAIN["meshes"]}),
        tilting=dict(
            inputs=TILTING, eccentricity=ecc, attitude_deg=att,
            ross={str(n): ross_tilting(n, ecc, att) for n in TILTING["meshes"]},
        ),
    )  # fmt: skip
    tmp = OUT.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(data, indent=1) + "\n")
    tmp.replace(OUT)  # atomic
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
