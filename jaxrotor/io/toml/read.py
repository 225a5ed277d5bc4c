"""Reading a model file: ``load(path)`` and ``loads(text)`` -> ``Model`` (decoding, TOML syntax,
nesting limit), and ``ModelReader``, which reads the model-level sections (model, materials,
shafts, unbalances, probes) and the element tables and builds the ``Model``."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from ... import units
from ..._validate import FieldError
from ...elements import kinds
from ...model.case import Model, Probe
from ...model.components import Material, Shaft, Unbalance
from ...model.excitations import GearExcitations
from ...model.system import SpeedPlanError, System
from .fields import TableReader, describe, is_number
from .gear_excitation import read_gear_tables
from .locate import Locator, ModelFileError, nesting_line
from .sections import FORMAT_VERSION, MATERIAL_KEYS, suggest, table_header, tables


def load(path: str | Path) -> Model:
    """Read a model file (UTF-8 TOML, with or without a byte-order mark).

    Every failure to read it — a folder or a missing file, bytes that are not UTF-8, TOML
    errors, invalid values — raises ``ModelFileError`` naming the file (and the line where
    there is one).
    """
    p = Path(path)
    try:
        data = p.read_bytes()
    except IsADirectoryError:
        raise ModelFileError(
            "is a directory, not a model file; give the path of a .toml model file.", path=str(p)
        ) from None
    except OSError as exc:
        raise ModelFileError(f"cannot read the file: {exc.strerror or exc}.", path=str(p)) from None
    return loads(decode_toml(data, str(p)), path=str(p))


_BOMS = {
    b"\x00\x00\xfe\xff": "UTF-32",
    b"\xff\xfe\x00\x00": "UTF-32",
    b"\xfe\xff": "UTF-16",
    b"\xff\xfe": "UTF-16",
}


def decode_toml(data: bytes, path: str) -> str:
    """UTF-8 text of a model file (a UTF-8 byte-order mark is dropped), or ModelFileError."""
    for bom, name in _BOMS.items():
        if data.startswith(bom):
            raise ModelFileError(
                f"the file is {name} encoded (it starts with a {name} byte-order mark); model "
                f"files are UTF-8. Re-save it as UTF-8.",
                path=path,
                line=1,
            )
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        column = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        raise ModelFileError(
            f"byte 0x{data[exc.start]:02X} at column {column} is not valid UTF-8; model files "
            f"are UTF-8 (a Latin-1 'µ' is the byte 0xB5). Re-save the file as UTF-8.",
            path=path,
            line=line,
        ) from None


def _decode_error_line(exc: tomllib.TOMLDecodeError) -> int | None:
    """The line of a TOML syntax error: ``exc.lineno`` (Python >= 3.14); before 3.14 tomllib
    gives the position only in its message, ``... (at line 3, column 5)``."""
    line = getattr(exc, "lineno", None)
    if line is not None:
        return int(line)
    m = re.search(r"\(at line (\d+), column \d+\)$", str(exc))
    return int(m.group(1)) if m else None


#: Deepest bracket nesting a model file may have (the format needs 2; tomllib recurses).
MAX_NESTING = 32


def loads(text: str, *, path: str = "<string>") -> Model:
    """Build a ``Model`` from the text of a model file; ``path`` is used in error messages."""
    if not isinstance(text, str):
        raise ModelFileError(
            f"loads needs the text of a model file (str), got {type(text).__name__}; "
            f"use load(path) for a file.",
            path=path,
        )
    text = text.removeprefix("\ufeff")
    deep = nesting_line(text, MAX_NESTING)
    if deep is not None:
        raise ModelFileError(
            f"arrays or inline tables nested more than {MAX_NESTING} deep; a model file "
            f"needs at most 2 levels.",
            path=path,
            line=deep,
        )
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ModelFileError(
            f"TOML syntax error: {exc}", path=path, line=_decode_error_line(exc)
        ) from None
    except ValueError as exc:  # e.g. an integer literal beyond Python's digit limit
        m = re.search(r"[0-9][0-9_]{200,}", text)
        line = text.count("\n", 0, m.start()) + 1 if m else None
        raise ModelFileError(
            f"a value cannot be read: {exc}. Write large numbers in exponent form (1.0e300).",
            path=path,
            line=line,
        ) from None
    except RecursionError:  # pragma: no cover - nesting_line stops this before tomllib
        raise ModelFileError("the file is nested too deeply to read.", path=path) from None
    return ModelReader(doc, Locator(text, path)).model()


class ModelReader(TableReader):
    """Reads a parsed model file into a ``Model``; every mistake raises ``ModelFileError``."""

    # ------------------------------------------------------------------ the model
    def model(self) -> Model:
        for key, v in self.doc.items():
            if key not in tables():
                if isinstance(v, dict | list):
                    reason = (
                        f"unknown table '{key}'{suggest(key, tables())} Tables: "
                        f"{', '.join(map(table_header, tables()))}."
                    )
                else:
                    reason = (
                        f"key '{key}' is outside any table; keys go under a table header "
                        f"such as [model] or [[shaft]]."
                    )
                line = self.ctx.line(None, None, key)
                err = ModelFileError(reason, path=self.ctx.path, line=line)
                err.key = key
                raise err
        if "model" not in self.doc:
            self.fail(None, None, None, "missing the [model] table (name = ...).")
        if not self.entries("shaft"):
            self.fail(None, None, None, "no [[shaft]] table: a model needs at least one shaft.")
        for table in tables():
            many = tables()[table][0]
            for i, e in enumerate(self.entries(table)):
                self.check_keys(table, i if many else None, e)
        self.read_materials()
        self.read_shafts()
        system = self.read_system()
        unbalances = self.read_unbalances()
        probes = self.read_probes()
        gears = read_gear_tables(self, system)
        return self.read_settings(system, unbalances, probes, gears)

    def read_materials(self) -> None:
        self.materials: dict[str, Material] = {}
        for i, e in enumerate(self.entries("material")):
            name = self.get("material", i, e, "name")
            if name in self.materials:
                self.fail("material", i, "name", f"material '{name}' is defined twice.")
            vals = {k: self.get("material", i, e, k) for k in MATERIAL_KEYS}
            for k, v in vals.items():
                self.positive("material", i, k, v, unit="(SI)")
            with self.wrapping("material", i):
                self.materials[name] = Material(**vals)

    def inline_material(self, i: int, spec: dict) -> Material:
        vals = {}
        for k, v in spec.items():
            if k not in MATERIAL_KEYS:
                self.fail(
                    "shaft",
                    i,
                    "material",
                    f"unknown key '{k}' in the inline material"
                    f"{suggest(k, MATERIAL_KEYS)} Give rho, E "
                    f"and G.",
                )
            ok = is_number(v) or (isinstance(v, list) and v and all(is_number(x) for x in v))
            if not ok:
                self.fail(
                    "shaft",
                    i,
                    "material",
                    f"inline material '{k}' must be a number or "
                    f"an array of numbers, got {describe(v)}.",
                )
            vals[k] = [float(x) for x in v] if isinstance(v, list) else float(v)
            self.positive("shaft", i, "material", vals[k], unit=f"(inline '{k}', SI)")
        missing = [k for k in MATERIAL_KEYS if k not in vals]
        if missing:
            self.fail("shaft", i, "material", f"the inline material lacks {missing}.")
        with self.wrapping("shaft", i):
            return Material(**vals)

    def read_shafts(self) -> None:
        self.shafts: dict[str, Shaft] = {}
        for i, e in enumerate(self.entries("shaft")):

            def g(k: str, d: Any = None, e: dict[str, Any] = e, i: int = i) -> Any:
                return self.get("shaft", i, e, k, d)

            name = g("name")
            if not name:
                self.fail("shaft", i, "name", "must be a non-empty string.")
            if name in self.shafts:
                self.fail(
                    "shaft",
                    i,
                    "name",
                    f"shaft '{name}' is defined twice; shaft names " f"must be unique.",
                )
            lengths, d_o, d_i = g("lengths_mm"), g("outer_diameters_mm"), g("inner_diameters_mm")
            n = len(lengths)
            self.positive("shaft", i, "lengths_mm", lengths, unit="mm")
            for key, arr in (("outer_diameters_mm", d_o), ("inner_diameters_mm", d_i)):
                if arr is not None and len(arr) != n:
                    self.fail(
                        "shaft",
                        i,
                        key,
                        f"has {len(arr)} entries but lengths_mm has {n}; " f"give one per element.",
                    )
            self.positive("shaft", i, "outer_diameters_mm", d_o, unit="mm")
            if d_i is not None:
                self.positive("shaft", i, "inner_diameters_mm", d_i, allow_zero=True, unit="mm")
                for j in range(n):
                    if d_i[j] >= d_o[j]:
                        self.fail(
                            "shaft",
                            i,
                            "inner_diameters_mm",
                            f"entry {j} ({d_i[j]!r} mm) is not smaller than the outer "
                            f"diameter ({d_o[j]!r} mm).",
                        )
            mat = g("material")
            if isinstance(mat, str):
                if mat not in self.materials:
                    self.fail(
                        "shaft",
                        i,
                        "material",
                        f"'{mat}' is not a [[material]] of this "
                        f"file{suggest(mat, self.materials)} "
                        f"Materials: {list(self.materials)}.",
                    )
                mat = self.materials[mat]
            else:
                mat = self.inline_material(i, mat)
            for k in MATERIAL_KEYS:
                shape = np.shape(getattr(mat, k))
                if shape not in ((), (n,)):
                    self.fail(
                        "shaft",
                        i,
                        "material",
                        f"material '{k}' has {shape[0]} values; "
                        f"give one number or one per element "
                        f"({n}).",
                    )
            ratio = g("speed_ratio")
            if ratio == 0.0:
                self.fail(
                    "shaft",
                    i,
                    "speed_ratio",
                    "must be non-zero (signed: negative for a " "shaft spinning about -Z).",
                )
            shear, rotary = g("shear", True), g("rotary_inertia", True)
            with self.wrapping("shaft", i):
                self.shafts[name] = Shaft(
                    name,
                    lengths=units.mm_to_m(lengths),
                    outer_diameters=units.mm_to_m(d_o),
                    inner_diameters=None if d_i is None else units.mm_to_m(d_i),
                    material=mat,
                    speed_ratio=ratio,
                    shear=shear,
                    rotary_inertia=rotary,
                )

    def read_system(self) -> System:
        fields: dict[str, list] = {"elements": []}
        for kind in kinds():
            items = [self.read_element(kind, i, e) for i, e in enumerate(self.entries(kind.name))]
            if kind.field:
                fields[kind.field] = items
            else:
                fields["elements"] += items
        try:
            return System(shafts=list(self.shafts.values()), **fields)
        except SpeedPlanError as exc:
            names = list(self.shafts)
            if exc.gear is not None:
                self.fail("gear", exc.gear, None, str(exc))
            if exc.shaft in names:
                self.fail("shaft", names.index(exc.shaft), "speed_ratio", str(exc))
            self.fail(None, None, None, str(exc))
        except ValueError as exc:
            self.fail(None, None, None, str(exc))

    def read_unbalances(self) -> list[Unbalance]:
        out = []
        for i, e in enumerate(self.entries("unbalance")):
            shaft, node = self.node_ref("unbalance", i, "shaft", "node", e)
            mag = self.get("unbalance", i, e, "magnitude_g_mm")
            self.positive("unbalance", i, "magnitude_g_mm", mag, allow_zero=True, unit="g mm")
            ang = self.get("unbalance", i, e, "angle_deg", 0.0)
            with self.wrapping("unbalance", i):
                out.append(Unbalance(shaft, node, units.gmm_to_kgm(mag), units.deg_to_rad(ang)))
        return out

    def read_probes(self) -> list[Probe]:
        out, seen = [], set()
        for i, e in enumerate(self.entries("probe")):
            name = self.get("probe", i, e, "name")
            if name in seen:
                self.fail(
                    "probe",
                    i,
                    "name",
                    f"probe '{name}' is defined twice; probe names " f"must be unique.",
                )
            seen.add(name)
            shaft, node = self.node_ref("probe", i, "shaft", "node", e)
            out.append(Probe(name, shaft, node))
        return out

    def read_settings(
        self,
        system: System,
        unbalances: list[Unbalance],
        probes: list[Probe],
        gear_excitations: GearExcitations | None = None,
    ) -> Model:
        e = self.entries("model")[0]

        def g(k: str, d: Any = None) -> Any:
            return self.get("model", None, e, k, d)

        version = g("format_version", FORMAT_VERSION)
        if version != FORMAT_VERSION:
            self.fail(
                "model",
                None,
                "format_version",
                f"this jaxrotor reads format version "
                f"{FORMAT_VERSION}, the file has "
                f"{version}.",
            )
        sr = g("speed_range_rpm")
        if sr is not None:
            if len(sr) != 2 or not 0 <= sr[0] < sr[1]:
                self.fail(
                    "model",
                    None,
                    "speed_range_rpm",
                    f"must be [lo, hi] rpm with " f"0 <= lo < hi, got {sr}.",
                )
            sr = (units.rpm_to_rad_s(sr[0]), units.rpm_to_rad_s(sr[1]))
        rated = g("rated_speed_rpm")
        if rated is not None:
            self.positive("model", None, "rated_speed_rpm", rated, unit="rpm")
            rated = units.rpm_to_rad_s(rated)
        name, description = g("name"), g("description", "")
        assumptions = tuple(g("assumptions", []))
        try:
            return Model(
                name=name,
                system=system,
                unbalances=tuple(unbalances),
                probes=tuple(probes),
                speed_range=sr,
                rated_speed=rated,
                description=description,
                assumptions=assumptions,
                gear_excitations=gear_excitations,
            )
        except ValueError as exc:  # Model's own checks, for what the reader did not catch
            msg = str(exc)
            field = exc.field if isinstance(exc, FieldError) else None
            if field == "probes":
                self.fail("probe", None, None, msg)
            key = {"speed_range": "speed_range_rpm", "rated_speed": "rated_speed_rpm"}.get(
                field, field
            )
            self.fail("model", None, key if key in tables()["model"][1] else None, msg)
