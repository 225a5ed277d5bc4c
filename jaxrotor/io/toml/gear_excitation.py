"""The gear-excitation tables of a model file: runouts, transmission errors and mesh-stiffness
variations beside the model (``Model.gear_excitations``).

The model reader (``load``) reads them into ``Model.gear_excitations`` and the writer (``dumps``,
``save``) writes them back, exactly (``loads(dumps(m))`` equals ``m``, gear tables included).
``load_gear_excitations(path)`` / ``loads_gear_excitations(text)`` -> ``(Model,
GearExcitations)`` give them apart (an empty ``GearExcitations`` where the file has none);
``dumps_gear_excitations(ex)`` writes the tables alone (append them to ``dumps(model)`` of a
model without gear excitations). Tables::

    [gear_excitation]              # one table, optional
    torque = 1675.0                # N m on each mesh's driving gear: W_s = T / r_b1 (K_v)

    [[gear_runout]]                # geometric eccentricity of one gear (jaxrotor.GearRunout)
    mesh = 0                       # [[gear]] index (0-based, file order)
    gear = "driving"               # or "driven"
    eccentricity_um = 5.0          # e (radial runout, total indicated, is 2 e)
    angle_deg = 0.0                # its direction at t = 0 (as an unbalance's angle)

    [[transmission_error]]         # static TE of one mesh (jaxrotor.TransmissionError)
    mesh = 0
    teeth = 142                    # optional: z_1, the driving gear's tooth count; default
                                   # the [[gear]]'s driving_teeth (both given: must agree)
    amplitudes_um = [0.5, 0.15]    # zero to peak, harmonics n = 1..N of z_1 |Omega_1|
    phases_deg = [0.0, 30.0]       # optional (default 0)

    [[mesh_stiffness_variation]]   # k_m(t) = k_m + sum k_n cos(n z_1 theta_1 + phi_n), one per
    mesh = 0                       # mesh (jaxrotor.analysis.mesh_variation)
    teeth = 142                    # optional, as above
    amplitudes = [8.0e7]           # k_n (N/m, SI)
    phases_deg = [0.0]             # optional (default 0)
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ... import units
from ...model.case import Model
from ...model.excitations import (
    GearExcitations,
    GearRunout,
    MeshStiffnessVariation,
    TransmissionError,
    with_mesh_teeth,
)
from .fields import TableReader
from .sections import register_tables
from .write import Writer, gear_table_lines, report_inexact

if TYPE_CHECKING:
    from ...model.system import System

_SERIES = {"mesh": ("int", True), "teeth": ("int", False), "phases_deg": ("nums", False)}
TABLES: dict[str, tuple[bool, dict[str, tuple[str, bool]]]] = {
    "gear_excitation": (False, {"torque": ("num", False)}),
    "gear_runout": (
        True,
        {
            "mesh": ("int", True),
            "gear": ("str", True),
            "eccentricity_um": ("num", True),
            "angle_deg": ("num", False),
        },
    ),
    "transmission_error": (True, {**_SERIES, "amplitudes_um": ("nums", True)}),
    "mesh_stiffness_variation": (True, {**_SERIES, "amplitudes": ("nums", True)}),
}
register_tables(TABLES)

#: The series tables: (table, amplitude key, its unit label, to SI, the class).
_SERIES_TABLES = (
    ("transmission_error", "amplitudes_um", "um", units.um_to_m, TransmissionError),
    ("mesh_stiffness_variation", "amplitudes", "N/m", float, MeshStiffnessVariation),
)


def load_gear_excitations(path: str | Path) -> tuple[Model, GearExcitations]:
    """``(Model, GearExcitations)`` of a model file (``ModelFileError`` naming the file, line,
    table and key on a mistake); the ``GearExcitations`` is empty where the file has none."""
    from .read import load  # here: read imports this module

    model = load(path)
    return model, model.gear_excitations or GearExcitations()


def loads_gear_excitations(text: str, *, path: str = "<string>") -> tuple[Model, GearExcitations]:
    """``(Model, GearExcitations)`` from the text of a model file."""
    from .read import loads  # here: read imports this module

    model = loads(text, path=path)
    return model, model.gear_excitations or GearExcitations()


def _mesh(reader: TableReader, table: str, i: int, e: dict, n_mesh: int) -> int:
    j = reader.get(table, i, e, "mesh")
    if not 0 <= j < n_mesh:
        reader.fail(
            table,
            i,
            "mesh",
            f"{j} is not a [[gear]] index 0..{n_mesh - 1} (file order, from 0)."
            if n_mesh
            else f"{j}: the model has no [[gear]] mesh; gear excitations need one.",
        )
    return j


def read_gear_tables(reader: TableReader, system: System) -> GearExcitations | None:
    """The gear-excitation tables of a parsed model file (keys already checked by the model
    reader), validated against ``system`` (mesh indices, tooth counts); None if there are none.
    Every mistake raises ``ModelFileError`` at its table and key."""
    n_mesh = len(system.gears)
    torque = None
    for e in reader.entries("gear_excitation"):
        torque = reader.get("gear_excitation", None, e, "torque")
        if torque is not None:
            reader.positive("gear_excitation", None, "torque", torque, unit="N m")
    runouts = []
    for i, e in enumerate(reader.entries("gear_runout")):
        j = _mesh(reader, "gear_runout", i, e, n_mesh)
        ecc = reader.get("gear_runout", i, e, "eccentricity_um")
        reader.positive("gear_runout", i, "eccentricity_um", ecc, allow_zero=True, unit="um")
        ang = reader.get("gear_runout", i, e, "angle_deg", 0.0)
        with reader.wrapping("gear_runout", i):
            runouts.append(
                GearRunout(
                    j,
                    reader.get("gear_runout", i, e, "gear"),
                    float(units.um_to_m(ecc)),
                    float(units.deg_to_rad(ang)),
                )
            )
    series: dict[str, list[Any]] = {}
    for table, amp_key, unit, to_si, cls in _SERIES_TABLES:
        out, seen = [], {}
        for i, e in enumerate(reader.entries(table)):
            j = _mesh(reader, table, i, e, n_mesh)
            if cls is MeshStiffnessVariation and j in seen:
                reader.fail(
                    table,
                    i,
                    "mesh",
                    f"mesh {j} already has a [[{table}]] (the {seen[j] + 1}. one); give one per "
                    f"mesh, with all its harmonics in it.",
                )
            seen[j] = i
            amps = reader.get(table, i, e, amp_key)
            reader.positive(table, i, amp_key, amps, allow_zero=True, unit=unit)
            ph = reader.get(table, i, e, "phases_deg")
            if ph is not None and len(ph) != len(amps):
                reader.fail(
                    table,
                    i,
                    "phases_deg",
                    f"has {len(ph)} entries; give one phase per amplitude ({len(amps)}).",
                )
            with reader.wrapping(table, i):
                item = cls(
                    j,
                    reader.get(table, i, e, "teeth"),
                    np.asarray([to_si(a) for a in amps], dtype=np.float64),
                    None if ph is None else units.deg_to_rad(np.asarray(ph, np.float64)),
                )
                out.append(with_mesh_teeth(system, item, f"[[{table}]] mesh {j}"))
        series[table] = out
    ex = GearExcitations(
        tuple(runouts),
        tuple(series["transmission_error"]),
        torque,
        tuple(series["mesh_stiffness_variation"]),
    )
    return None if ex.empty else ex


def dumps_gear_excitations(ex: GearExcitations, *, strict: bool = False) -> str:
    """The tables of ``ex`` alone (append to ``dumps(model)`` of a model without gear
    excitations; ``dumps`` of a model with them writes them itself); floats written so that
    they read back bit for bit (as ``dumps``, whose ``strict`` this takes)."""
    w = Writer(strict)
    lines = gear_table_lines(w, ex)
    report_inexact(w, strict, "dumps_gear_excitations")
    return "\n".join(lines) + "\n"
