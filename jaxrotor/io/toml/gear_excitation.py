"""The gear-excitation tables of a model file: runouts and transmission errors beside the model.

``load_gear_excitations(path)`` / ``loads_gear_excitations(text)`` -> ``(Model,
GearExcitations)``; ``dumps_gear_excitations(ex)`` writes the tables (append them to
``dumps(model)``; ``loads_gear_excitations(dumps(model) + dumps_gear_excitations(ex))`` gives
both back exactly). The model reader (``load``) accepts the tables and checks their keys, so a
file with them is still an ordinary model file. Tables::

    [gear_excitation]              # one table, optional
    torque = 1675.0                # N m on each mesh's driving gear: W_s = T / r_b1 (K_v)

    [[gear_runout]]                # geometric eccentricity of one gear (jaxrotor.GearRunout)
    mesh = 0                       # [[gear]] index (0-based, file order)
    gear = "driving"               # or "driven"
    eccentricity_um = 5.0          # e (radial runout, total indicated, is 2 e)
    angle_deg = 0.0                # its direction at t = 0 (as an unbalance's angle)

    [[transmission_error]]         # static TE of one mesh (jaxrotor.TransmissionError)
    mesh = 0
    teeth = 142                    # z_1, the driving gear's tooth count
    amplitudes_um = [0.5, 0.15]    # zero to peak, harmonics n = 1..N of z_1 |Omega_1|
    phases_deg = [0.0, 30.0]       # optional (default 0)
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from ... import units
from ...model.case import Model
from ...model.excitations import GearRunout, TransmissionError
from .fields import TableReader
from .locate import Locator, ModelFileError
from .read import decode_toml, loads
from .sections import register_tables
from .write import Writer, toml_float, toml_quote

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
    "transmission_error": (
        True,
        {
            "mesh": ("int", True),
            "teeth": ("int", True),
            "amplitudes_um": ("nums", True),
            "phases_deg": ("nums", False),
        },
    ),
}
register_tables(TABLES)


class GearExcitations(NamedTuple):
    """The gear excitations of a model file (SI): inputs of ``jaxrotor.gear_response``."""

    runouts: tuple[GearRunout, ...] = ()
    transmission_errors: tuple[TransmissionError, ...] = ()
    torque: float | None = None  #: N m on the driving gears (``GearResponse.dynamic_factor``)


def load_gear_excitations(path: str | Path) -> tuple[Model, GearExcitations]:
    """``(Model, GearExcitations)`` of a model file (``ModelFileError`` naming the file, line,
    table and key on a mistake)."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise ModelFileError(f"cannot read the file: {exc.strerror or exc}.", path=str(p)) from None
    return loads_gear_excitations(decode_toml(data, str(p)), path=str(p))


def loads_gear_excitations(text: str, *, path: str = "<string>") -> tuple[Model, GearExcitations]:
    """``(Model, GearExcitations)`` from the text of a model file."""
    model = loads(text, path=path)
    doc = tomllib.loads(text.removeprefix("\ufeff"))
    return model, _Reader(doc, Locator(text, path), model).read()


class _Reader(TableReader):
    def __init__(self, doc: dict[str, Any], ctx: Locator, model: Model) -> None:
        super().__init__(doc, ctx)
        self.n_mesh = len(model.system.gears)

    def mesh(self, table: str, i: int, e: dict) -> int:
        j = self.get(table, i, e, "mesh")
        if not 0 <= j < self.n_mesh:
            self.fail(
                table,
                i,
                "mesh",
                f"{j} is not a [[gear]] index 0..{self.n_mesh - 1} (file order, from 0).",
            )
        return j

    def read(self) -> GearExcitations:
        torque = None
        for e in self.entries("gear_excitation"):
            torque = self.get("gear_excitation", None, e, "torque")
            if torque is not None:
                self.positive("gear_excitation", None, "torque", torque, unit="N m")
        runouts = []
        for i, e in enumerate(self.entries("gear_runout")):
            j = self.mesh("gear_runout", i, e)
            ecc = self.get("gear_runout", i, e, "eccentricity_um")
            self.positive("gear_runout", i, "eccentricity_um", ecc, allow_zero=True, unit="um")
            ang = self.get("gear_runout", i, e, "angle_deg", 0.0)
            with self.wrapping("gear_runout", i):
                runouts.append(
                    GearRunout(
                        j,
                        self.get("gear_runout", i, e, "gear"),
                        float(units.um_to_m(ecc)),
                        float(units.deg_to_rad(ang)),
                    )
                )
        tes = []
        for i, e in enumerate(self.entries("transmission_error")):
            j = self.mesh("transmission_error", i, e)
            amps = self.get("transmission_error", i, e, "amplitudes_um")
            self.positive("transmission_error", i, "amplitudes_um", amps, allow_zero=True)
            ph = self.get("transmission_error", i, e, "phases_deg")
            if ph is not None and len(ph) != len(amps):
                self.fail(
                    "transmission_error",
                    i,
                    "phases_deg",
                    f"has {len(ph)} entries; give one phase per amplitude ({len(amps)}).",
                )
            with self.wrapping("transmission_error", i):
                tes.append(
                    TransmissionError(
                        j,
                        self.get("transmission_error", i, e, "teeth"),
                        units.um_to_m(np.asarray(amps, dtype=np.float64)),
                        None if ph is None else units.deg_to_rad(np.asarray(ph, np.float64)),
                    )
                )
        return GearExcitations(tuple(runouts), tuple(tes), torque)


def dumps_gear_excitations(ex: GearExcitations) -> str:
    """The tables of ``ex`` (append to ``dumps(model)``); floats written so that they read back
    bit for bit (as ``dumps``)."""
    w = Writer(strict=False)
    um = (units.m_to_um, units.um_to_m)
    deg = (units.rad_to_deg, units.deg_to_rad)

    def num(x, conv, where):
        return toml_float(w.eng(x, conv[0], conv[1], where))

    lines = []
    if ex.torque is not None:
        lines += ["", "[gear_excitation]", f"torque = {toml_float(float(ex.torque))}"]
    for r in ex.runouts:
        lines += [
            "",
            "[[gear_runout]]",
            f"mesh = {r.mesh}",
            f"gear = {toml_quote(r.gear)}",
            f"eccentricity_um = {num(r.magnitude, um, 'eccentricity_um')}",
            f"angle_deg = {num(r.angle, deg, 'angle_deg')}",
        ]
    for t in ex.transmission_errors:
        amps = ", ".join(num(a, um, "amplitudes_um") for a in np.asarray(t.amplitudes))
        phs = ", ".join(num(p, deg, "phases_deg") for p in np.asarray(t.phases))
        lines += [
            "",
            "[[transmission_error]]",
            f"mesh = {t.mesh}",
            f"teeth = {t.teeth}",
            f"amplitudes_um = [{amps}]",
            f"phases_deg = [{phs}]",
        ]
    return "\n".join(lines) + "\n"
