"""TOML model files: read and write a ``jaxrotor.model.case.Model`` (format: docs/model-format.md).

A model file holds engineering units (mm, rpm, deg, g mm; every key without a unit suffix is SI:
kg, kg m^2, N/m, N s/m, Pa, kg/m^3) and 0-based node numbers, exactly as the Python API numbers
them. Values are converted to SI only through ``jaxrotor.units``.

* ``load(path)`` / ``loads(text)`` -> ``Model``: reads with the standard-library ``tomllib`` and
  validates everything before building the model. A mistake raises ``ModelFileError`` (a
  ``ValueError``) naming the file, the line, the table and the key, e.g.
  ``chiller.toml:57: 2nd [[bearing]], key 'speeds_rpm': must be strictly increasing ...``.
  Unknown tables and keys are errors, with a did-you-mean suggestion.
* ``dumps(model)`` / ``save(model, path)``: a small writer of our own. Floats are written with
  ``repr`` of the engineering value whose conversion gives back the model's SI value bit for bit
  (the shortest such value among the neighbours of ``value / unit``), so ``loads(dumps(m))``
  equals ``m`` exactly (``differences`` is empty). Every SI value that came from engineering
  units (a file, or ``units.mm_to_m`` & co. in Python) has such a value. A few SI values have
  none (multiplying by 1e-3 skips ~2 % of the doubles, by 2 pi/60 ~40 %); those are written to
  the nearest double (a relative change below 2.3e-16) with a warning, or ``strict=True``
  raises instead.
* ``differences(a, b)``: every field where two models differ (floats compared bit for bit).
"""

from __future__ import annotations

import contextlib
import dataclasses
import difflib
import math
import re
import tomllib
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from .. import _atomic, units
from ..elements import ElementKind, Field, kinds
from ..model.case import Model, Probe
from ..model.components import STEEL, Material, Shaft, Unbalance
from ..model.system import System

#: Version of the file format written by ``dumps`` (``[model] format_version``).
FORMAT_VERSION = 1


class ModelFileError(ValueError):
    """A mistake in a model file: ``path:line: table, key: reason``.

    Attributes: ``path``, ``line`` (1-based, or None), ``table`` (e.g. 'bearing'), ``index``
    (0-based position among the tables of that name, or None), ``key`` (or None), ``reason``.
    """

    def __init__(
        self,
        reason: str,
        *,
        path: str = "<string>",
        line: int | None = None,
        table: str | None = None,
        index: int | None = None,
        key: str | None = None,
    ):
        self.path, self.line, self.table, self.index, self.key = path, line, table, index, key
        self.reason = reason
        where = f"{path}:{line}" if line is not None else path
        what = ""
        if table is not None:
            what = f"[{table}]" if index is None else f"{_ordinal(index + 1)} [[{table}]]"
        if key is not None:
            what = f"{what}, key '{key}'" if what else f"key '{key}'"
        super().__init__(f"{where}: {what + ': ' if what else ''}{reason}")


def _ordinal(n: int) -> str:
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


# ============================================================================= schema
# kind codes: str, strs (array of strings), int, bool, num, nums (array of numbers),
# num_or_nums, material (a [[material]] name or an inline table)
_HEAD_TABLES: dict[str, tuple[bool, dict[str, tuple[str, bool]]]] = {
    "model": (
        False,
        {
            "format_version": ("int", False),
            "name": ("str", True),
            "description": ("str", False),
            "assumptions": ("strs", False),
            "speed_range_rpm": ("nums", False),
            "rated_speed_rpm": ("num", False),
        },
    ),
    "material": (
        True,
        {
            "name": ("str", True),
            "rho": ("num_or_nums", True),
            "E": ("num_or_nums", True),
            "G": ("num_or_nums", True),
        },
    ),
    "shaft": (
        True,
        {
            "name": ("str", True),
            "material": ("material", True),
            "lengths_mm": ("nums", True),
            "outer_diameters_mm": ("nums", True),
            "inner_diameters_mm": ("nums", False),
            "speed_ratio": ("num", False),
            "shear": ("bool", False),
            "rotary_inertia": ("bool", False),
        },
    ),
}
_TAIL_TABLES: dict[str, tuple[bool, dict[str, tuple[str, bool]]]] = {
    "unbalance": (
        True,
        {
            "shaft": ("str", True),
            "node": ("int", True),
            "magnitude_g_mm": ("num", True),
            "angle_deg": ("num", False),
        },
    ),
    "probe": (True, {"name": ("str", True), "shaft": ("str", True), "node": ("int", True)}),
}
#: File value kind of an element field type (``jaxrotor.elements.Field.type``).
_FIELD_KINDS = {"shaft": "str", "node": "int"}


def _element_spec(kind: ElementKind) -> dict[str, tuple[str, bool]]:
    return {f.file_key: (_FIELD_KINDS.get(f.type, f.type), f.required) for f in kind.schema}


def _tables() -> dict[str, tuple[bool, dict[str, tuple[str, bool]]]]:
    """Every table of the format: model, material, shaft, one per registered element kind (from
    its schema, in registry order), unbalance, probe."""
    out = dict(_HEAD_TABLES)
    for kind in kinds():
        out[kind.name] = (True, _element_spec(kind))
    out.update(_TAIL_TABLES)
    return out


def _kind(table: str) -> ElementKind | None:
    return next((k for k in kinds() if k.name == table), None)


_MATERIAL_KEYS = ("rho", "E", "G")
#: Python field -> file key, to point constructor errors at the right key.
_FIELD_KEYS = {
    "lengths": "lengths_mm",
    "outer_diameters": "outer_diameters_mm",
    "inner_diameters": "inner_diameters_mm",
    "magnitude": "magnitude_g_mm",
    "angle": "angle_deg",
}


def _field_key(table: str, field: str) -> str:
    """The file key of a component field of ``table`` (element kinds: from the schema)."""
    kind = _kind(table)
    if kind is not None:
        for f in kind.schema:
            if f.name == field:
                return f.file_key
    return _FIELD_KEYS.get(field, field)


def _suggest(word: str, options) -> str:
    """'; did you mean 'x'?' for the closest option, else '.'."""
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else "."


def _header(table: str) -> str:
    return f"[[{table}]]" if _tables()[table][0] else f"[{table}]"


# ============================================================================= line locator
_HEADER = re.compile(r"\s*(\[\[?)\s*([^\[\]]+?)\s*\]\]?\s*(#.*)?$")
_KEY = re.compile(r"""\s*("[^"]*"|'[^']*'|[A-Za-z0-9_\-]+)\s*[.=]""")


class _Block:
    def __init__(self, kind: str | None, name: str | None, line: int):
        self.kind, self.name, self.line = kind, name, line
        self.keys: dict[str, int] = {}


class _TooDeep(Exception):
    def __init__(self, line: int):
        self.line = line


def _nesting_line(text: str, limit: int) -> int | None:
    """The first line where brackets nest deeper than ``limit`` (outside strings), or None."""
    try:
        _scan(text, depth_limit=limit)
    except _TooDeep as exc:
        return exc.line
    return None


def _scan(text: str, depth_limit: int | None = None) -> list[_Block]:
    """Table headers and the line of each key, for a text that ``tomllib`` has accepted.

    Lines are split at LF only, as TOML counts them (``str.splitlines`` would also split at
    U+2028, U+2029, U+0085, form feeds, ... which TOML allows inside comments and strings).
    """
    blocks = [_Block(None, None, 1)]
    depth, ml = 0, None  # bracket depth inside values; open multi-line string delimiter
    for lineno, line in enumerate(text.split("\n"), 1):
        if ml is None and depth == 0:
            h = _HEADER.match(line)
            if h:
                kind = "array" if h.group(1) == "[[" else "table"
                name = ".".join(p.strip().strip("\"'") for p in h.group(2).split("."))
                blocks.append(_Block(kind, name, lineno))
                continue
            k = _KEY.match(line)
            if k:
                blocks[-1].keys.setdefault(k.group(1).strip("\"'"), lineno)
        i, n = 0, len(line)
        while i < n:
            if ml is not None:
                j = line.find(ml, i)
                while ml == '"""' and j > 0 and _escaped(line, j):
                    j = line.find(ml, j + 1)
                if j < 0:
                    break
                ml, i = None, j + 3
                continue
            c = line[i]
            if c == "#":
                break
            if line.startswith('"""', i) or line.startswith("'''", i):
                ml, i = line[i : i + 3], i + 3
                continue
            if c in "\"'":
                j = i + 1
                while j < n and (line[j] != c or (c == '"' and _escaped(line, j))):
                    j += 1
                i = j + 1
                continue
            if c in "[{":
                depth += 1
                if depth_limit is not None and depth > depth_limit:
                    raise _TooDeep(lineno)
            elif c in "]}":
                depth -= 1
            i += 1
    return blocks


def _escaped(line: str, j: int) -> bool:
    """Is line[j] preceded by an odd number of backslashes?"""
    k = j - 1
    while k >= 0 and line[k] == "\\":
        k -= 1
    return (j - 1 - k) % 2 == 1


class _Ctx:
    """Where a mistake is: turns (table, index, key) into a line of the text."""

    def __init__(self, text: str, path: str):
        self.path = path
        self.blocks = _scan(text)

    def block(self, table: str | None, index: int | None) -> _Block | None:
        if table is None:
            return self.blocks[0]
        kind = "table" if index is None else "array"
        found = [b for b in self.blocks if b.kind == kind and b.name == table]
        k = 0 if index is None else index
        return found[k] if k < len(found) else None

    def line(self, table: str | None, index: int | None, key: str | None) -> int | None:
        if table is None and key is not None and key not in self.blocks[0].keys:
            for nb in self.blocks[1:]:  # an unknown table: its first header
                if nb.name == key or (nb.name or "").startswith(f"{key}."):
                    return nb.line
        b = self.block(table, index)
        if b is None:  # e.g. an inline array of tables: point at the top-level key
            return self.blocks[0].keys.get(table) if table else None
        if key is not None and key in b.keys:
            return b.keys[key]
        if key is not None and index is None:  # a sub-table header such as [model.extra]
            for nb in self.blocks:
                if nb.name == f"{table}.{key}" or (nb.name or "").startswith(f"{table}.{key}."):
                    return nb.line
        return b.line

    def fail(self, table: str | None, index: int | None, key: str | None, reason: str):
        raise ModelFileError(
            reason,
            path=self.path,
            line=self.line(table, index, key),
            table=table,
            index=index,
            key=key,
        )


# ============================================================================= reading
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
    return loads(_decode(data, str(p)), path=str(p))


_BOMS = {
    b"\x00\x00\xfe\xff": "UTF-32",
    b"\xff\xfe\x00\x00": "UTF-32",
    b"\xfe\xff": "UTF-16",
    b"\xff\xfe": "UTF-16",
}


def _decode(data: bytes, path: str) -> str:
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
    deep = _nesting_line(text, MAX_NESTING)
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
        m = re.search(r"line (\d+)", str(exc))
        raise ModelFileError(
            f"TOML syntax error: {exc}", path=path, line=int(m.group(1)) if m else None
        ) from None
    except ValueError as exc:  # e.g. an integer literal beyond Python's digit limit
        m = re.search(r"[0-9][0-9_]{200,}", text)
        line = text.count("\n", 0, m.start()) + 1 if m else None
        raise ModelFileError(
            f"a value cannot be read: {exc}. Write large numbers in exponent form (1.0e300).",
            path=path,
            line=line,
        ) from None
    except RecursionError:  # pragma: no cover - _nesting_line stops this before tomllib
        raise ModelFileError("the file is nested too deeply to read.", path=path) from None
    return _Reader(doc, _Ctx(text, path)).model()


def _short(v: Any, limit: int = 60) -> str:
    """``repr(v)``, shortened when long (an integer of thousands of digits, a long string)."""
    text = repr(v)
    if len(text) <= limit:
        return text
    if isinstance(v, int):
        return f"{text[:12]}... (an integer of {len(text.lstrip('-'))} digits)"
    return f"{text[: limit - 4]} ..."


def _describe(v: Any) -> str:
    if isinstance(v, bool):
        return f"the boolean {str(v).lower()}"
    if isinstance(v, int | float):
        return f"the number {_short(v)}"
    if isinstance(v, str):
        return f"the string {_short(v)}"
    if isinstance(v, list):
        return "an array"
    if isinstance(v, dict):
        return "a table"
    return f"a {type(v).__name__}"


def _is_num(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


class _Reader:
    def __init__(self, doc: dict, ctx: _Ctx):
        self.doc, self.ctx = doc, ctx
        self.fail = ctx.fail

    # ------------------------------------------------------------------ structure and types
    def entries(self, table: str) -> list[dict]:
        many, _ = _tables()[table]
        v = self.doc.get(table)
        if v is None:
            return []
        if many and not (isinstance(v, list) and all(isinstance(e, dict) for e in v)):
            self.fail(
                table,
                None,
                None,
                f"'{table}' must be an array of tables: write each one "
                f"under a [[{table}]] header.",
            )
        if not many and not isinstance(v, dict):
            self.fail(
                table,
                0,
                None,
                f"'{table}' must be a single table: write [{table}], " f"not [[{table}]].",
            )
        return v if many else [v]

    def check_keys(self, table: str, index: int | None, entry: dict) -> None:
        spec = _tables()[table][1]
        for key in entry:
            if key not in spec:
                self.fail(
                    table,
                    index,
                    key,
                    f"unknown key '{key}' in {_header(table)}"
                    f"{_suggest(key, spec)} Allowed keys: "
                    f"{', '.join(spec)}.",
                )
        for key, (_, required) in spec.items():
            if required and key not in entry:
                self.fail(table, index, None, f"missing required key '{key}'.")

    def get(self, table: str, index: int | None, entry: dict, key: str, default: Any = None):
        """The value of ``key`` checked against its kind (numbers as float), or ``default``."""
        if key not in entry:
            return default
        kind = _tables()[table][1][key][0]
        v = entry[key]

        def bad(expected: str):
            self.fail(table, index, key, f"must be {expected}, got {_describe(v)}.")

        def num(x, what="a number"):
            if not _is_num(x):
                bad(what)
            if not (isinstance(x, float) or abs(x) < 2**1023) or not math.isfinite(x):
                self.fail(table, index, key, f"must be a finite number, got {_short(x)}.")
            return float(x)

        if kind == "str":
            if not isinstance(v, str):
                bad("a string")
            return v
        if kind == "strs":
            if not (isinstance(v, list) and all(isinstance(s, str) for s in v)):
                bad("an array of strings")
            return list(v)
        if kind == "int":
            if not isinstance(v, int) or isinstance(v, bool):
                bad("an integer (nodes are numbered 0, 1, 2, ... from the shaft's start)")
            return v
        if kind == "bool":
            if not isinstance(v, bool):
                bad("true or false")
            return v
        if kind == "num":
            return num(v)
        if kind in ("nums", "num_or_nums"):
            if isinstance(v, list):
                if not v:
                    bad("a non-empty array of numbers")
                if not all(_is_num(x) for x in v):
                    bad("an array of numbers")
                return [num(x) for x in v]
            if kind == "nums":
                bad("an array of numbers")
            return num(v, "a number or an array of numbers")
        if kind == "material":
            if not isinstance(v, str | dict):
                bad("the name of a [[material]] or an inline table {rho = ..., E = ..., G = ...}")
            return v
        raise AssertionError(kind)  # pragma: no cover

    @contextlib.contextmanager
    def wrapping(self, table: str, index: int | None):
        """A constructor's ValueError becomes a ModelFileError at the field's key."""
        try:
            yield
        except ValueError as exc:
            m = re.search(r"field '(\w+)'", str(exc))
            key = _field_key(table, m.group(1)) if m else None
            if key is not None and key not in _tables()[table][1]:
                key = None
            self.fail(table, index, key, str(exc))
        except TypeError as exc:  # pragma: no cover - the schema should prevent these
            self.fail(table, index, None, str(exc))

    # ------------------------------------------------------------------ helpers
    def positive(self, table, index, key, values, *, allow_zero=False, unit=""):
        vals = values if isinstance(values, list) else [values]
        for j, x in enumerate(vals):
            if x < 0 or (x == 0 and not allow_zero):
                which = f"entry {j} is {x!r}" if isinstance(values, list) else f"got {x!r}"
                rel = ">= 0" if allow_zero else "> 0"
                self.fail(
                    table, index, key, f"must be {rel}{' ' + unit if unit else ''}; " f"{which}."
                )

    def shaft_ref(self, table, index, key, name) -> Shaft:
        if name not in self.shafts:
            self.fail(
                table,
                index,
                key,
                f"'{name}' is not a shaft of this file"
                f"{_suggest(name, self.shafts)} Shafts: "
                f"{list(self.shafts)}.",
            )
        return self.shafts[name]

    def node_ref(self, table, index, shaft_key, node_key, entry) -> tuple[str, int]:
        name = self.get(table, index, entry, shaft_key)
        sh = self.shaft_ref(table, index, shaft_key, name)
        node = self.get(table, index, entry, node_key)
        if not 0 <= node < sh.n_nodes:
            self.fail(
                table,
                index,
                node_key,
                f"node {node} is outside shaft '{name}' (nodes 0..{sh.n_nodes - 1}; nodes "
                f"are numbered from 0 at the shaft's start, one more than its elements).",
            )
        return name, node

    def speed_table(self, table, index, axis: Field, columns: list[Field], raw: dict) -> None:
        """Check a speed table: the axis (``axis``, at least two rows, >= 0, strictly
        increasing) and its columns (a number, or one value per row)."""
        speeds, key = raw.get(axis.file_key), axis.file_key
        if speeds is None:
            for f in columns:
                v = raw.get(f.file_key)
                if isinstance(v, list):
                    self.fail(
                        table,
                        index,
                        f.file_key,
                        f"is an array of {len(v)} values but there is no "
                        f"'{key}' table; give a number, or add "
                        f"{key} with {len(v)} speeds.",
                    )
            return
        if len(speeds) < 2:
            self.fail(
                table,
                index,
                key,
                f"needs at least two speeds; for constant coefficients leave {key} out.",
            )
        unit = units.SUFFIXES[axis.unit].label if axis.unit else ""
        self.positive(table, index, key, speeds, allow_zero=True, unit=unit)
        for j in range(1, len(speeds)):
            if not speeds[j] > speeds[j - 1]:
                self.fail(
                    table,
                    index,
                    key,
                    f"must be strictly increasing; entry {j} ({speeds[j]!r} {unit}) is not "
                    f"above entry {j - 1} ({speeds[j - 1]!r} {unit}). Sort the rows by speed "
                    f"and remove repeats.",
                )
        for f in columns:
            v = raw.get(f.file_key)
            if isinstance(v, list) and len(v) != len(speeds):
                self.fail(
                    table,
                    index,
                    f.file_key,
                    f"has {len(v)} values but {key} has "
                    f"{len(speeds)}; give one value per speed (or a "
                    f"single number).",
                )

    def read_element(self, kind: ElementKind, i: int, e: dict) -> Any:
        """One component of ``kind`` from its table, driven by the kind's schema."""
        t = kind.name
        by_name = {f.name: f for f in kind.schema}
        raw: dict[str, Any] = {}
        for sfield, nfield in kind.nodes:
            sk, nk = by_name[sfield].file_key, by_name[nfield].file_key
            raw[sk], raw[nk] = self.node_ref(t, i, sk, nk, e)
        for f in kind.schema:
            key = f.file_key
            if key in raw:
                continue
            v = self.get(t, i, e, key, f.default)
            if v is None:
                continue
            if f.type == "shaft":
                self.shaft_ref(t, i, key, v)
            if f.check is not None and f.type in ("num", "nums", "num_or_nums"):
                unit = units.SUFFIXES[f.unit].label if f.unit else f.doc
                self.positive(t, i, key, v, allow_zero=f.check == "nonneg", unit=unit)
            raw[key] = v
        for axis in {f.table for f in kind.schema if f.table}:
            columns = [f for f in kind.schema if f.table == axis]
            self.speed_table(t, i, by_name[axis], columns, raw)
        values = {}
        for f in kind.schema:
            if f.file_key in raw:
                v = raw[f.file_key]
                values[f.name] = units.SUFFIXES[f.unit].to_si(v) if f.unit else v
        with self.wrapping(t, i):
            return kind.from_file(values, raw, lambda key, reason: self.fail(t, i, key, reason))

    # ------------------------------------------------------------------ the model
    def model(self) -> Model:
        for key, v in self.doc.items():
            if key not in _tables():
                if isinstance(v, dict | list):
                    reason = (
                        f"unknown table '{key}'{_suggest(key, _tables())} Tables: "
                        f"{', '.join(map(_header, _tables()))}."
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
        for table in _tables():
            many = _tables()[table][0]
            for i, e in enumerate(self.entries(table)):
                self.check_keys(table, i if many else None, e)
        self.read_materials()
        self.read_shafts()
        system = self.read_system()
        unbalances = self.read_unbalances()
        probes = self.read_probes()
        return self.read_settings(system, unbalances, probes)

    def read_materials(self) -> None:
        self.materials: dict[str, Material] = {}
        for i, e in enumerate(self.entries("material")):
            name = self.get("material", i, e, "name")
            if name in self.materials:
                self.fail("material", i, "name", f"material '{name}' is defined twice.")
            vals = {k: self.get("material", i, e, k) for k in _MATERIAL_KEYS}
            for k, v in vals.items():
                self.positive("material", i, k, v, unit="(SI)")
            with self.wrapping("material", i):
                self.materials[name] = Material(**vals)

    def inline_material(self, i: int, spec: dict) -> Material:
        vals = {}
        for k, v in spec.items():
            if k not in _MATERIAL_KEYS:
                self.fail(
                    "shaft",
                    i,
                    "material",
                    f"unknown key '{k}' in the inline material"
                    f"{_suggest(k, _MATERIAL_KEYS)} Give rho, E "
                    f"and G.",
                )
            ok = _is_num(v) or (isinstance(v, list) and v and all(_is_num(x) for x in v))
            if not ok:
                self.fail(
                    "shaft",
                    i,
                    "material",
                    f"inline material '{k}' must be a number or "
                    f"an array of numbers, got {_describe(v)}.",
                )
            vals[k] = [float(x) for x in v] if isinstance(v, list) else float(v)
            self.positive("shaft", i, "material", vals[k], unit=f"(inline '{k}', SI)")
        missing = [k for k in _MATERIAL_KEYS if k not in vals]
        if missing:
            self.fail("shaft", i, "material", f"the inline material lacks {missing}.")
        with self.wrapping("shaft", i):
            return Material(**vals)

    def read_shafts(self) -> None:
        self.shafts: dict[str, Shaft] = {}
        for i, e in enumerate(self.entries("shaft")):

            def g(k, d=None, e=e, i=i):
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
                        f"file{_suggest(mat, self.materials)} "
                        f"Materials: {list(self.materials)}.",
                    )
                mat = self.materials[mat]
            else:
                mat = self.inline_material(i, mat)
            for k in _MATERIAL_KEYS:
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
        except ValueError as exc:
            msg = str(exc)
            m = re.match(r"GearMesh (\d+)", msg)
            if m:
                self.fail("gear", int(m.group(1)), None, msg)
            m = re.match(r"Shafts? \[?'([^']+)'", msg)
            names = list(self.shafts)
            if m and m.group(1) in names:
                self.fail("shaft", names.index(m.group(1)), "speed_ratio", msg)
            self.fail(None, None, None, msg)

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

    def read_settings(self, system, unbalances, probes) -> Model:
        e = self.entries("model")[0]

        def g(k, d=None):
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
            )
        except ValueError as exc:  # Model's own checks, for what the reader did not catch
            msg = str(exc)
            m = re.search(r"field '(\w+)'", msg)
            field = m.group(1) if m else None
            if field == "probes":
                self.fail("probe", None, None, msg)
            key = {"speed_range": "speed_range_rpm", "rated_speed": "rated_speed_rpm"}.get(
                field, field
            )
            self.fail("model", None, key if key in _tables()["model"][1] else None, msg)


# ============================================================================= writing
def _scalar(x) -> float:
    return float(np.asarray(x))


def _same(a: float, b: float) -> bool:
    return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)


class _Writer:
    def __init__(self, strict: bool):
        self.strict = strict
        self.inexact: list[str] = []
        self.lines: list[str] = []

    def eng(self, si: float, to_eng, to_si, where: str) -> float:
        """The engineering value whose conversion gives back ``si`` exactly (shortest repr)."""
        si = float(si)
        v0 = float(to_eng(si))
        cands = [v0]
        up = down = v0
        for _ in range(4):
            up, down = math.nextafter(up, math.inf), math.nextafter(down, -math.inf)
            cands += [up, down]
        exact = [v for v in cands if _same(float(to_si(v)), si)]
        if exact:
            return min(exact, key=lambda v: (len(_float(v)), abs(v - v0)))
        self.inexact.append(f"{where} = {si!r}")
        return v0

    def values(self, x, to_eng, to_si, where: str):
        """Scalar or list in engineering units (``to_eng=None``: SI as is)."""
        arr = np.asarray(x, dtype=np.float64)
        conv = (
            (lambda v, w: float(v))
            if to_eng is None
            else (lambda v, w: self.eng(v, to_eng, to_si, w))
        )
        if arr.ndim == 0:
            return conv(arr, where)
        return [conv(v, f"{where}[{j}]") for j, v in enumerate(arr.reshape(-1))]

    def header(self, name: str, comment: str = "") -> None:
        self.lines.append("")
        self.lines.append(f"[[{name}]]" + (f"  # {comment}" if comment else ""))

    def kv(self, key: str, value: Any) -> None:
        text = _toml_value(value)
        if isinstance(value, list) and len(key) + 3 + len(text) > 100:
            items = [_toml_value(v) for v in value]
            self.lines.append(f"{key} = [")
            row = "   "
            for it in items:
                if len(row) + len(it) + 2 > 100 and row.strip():
                    self.lines.append(row)
                    row = "   "
                row += f" {it},"
            self.lines.append(row)
            self.lines.append("]")
        else:
            self.lines.append(f"{key} = {text}")


def _quote(s: str) -> str:
    out = ['"']
    esc = {
        '"': '\\"',
        "\\": "\\\\",
        "\n": "\\n",
        "\t": "\\t",
        "\r": "\\r",
        "\b": "\\b",
        "\f": "\\f",
    }
    for ch in s:
        if ch in esc:
            out.append(esc[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    out.append('"')
    return "".join(out)


def _float(x: float) -> str:
    """``repr(x)``, or a shorter exponent form that reads back to the same double (2.0e11)."""
    s = repr(x)
    m = re.fullmatch(r"(-?)(\d{7,})\.0", s)
    if m:
        digits = m.group(2).rstrip("0")
        alt = f"{m.group(1)}{digits[0]}.{digits[1:] or '0'}e{len(m.group(2)) - 1}"
        if float(alt) == x:
            return alt
    return s


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return _float(v)
    if isinstance(v, str):
        return _quote(v)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")  # pragma: no cover


def _material_key(m: Material) -> tuple:
    return tuple(
        (
            np.asarray(getattr(m, k), np.float64).shape,
            np.asarray(getattr(m, k), np.float64).tobytes(),
        )
        for k in _MATERIAL_KEYS
    )


def dumps(model: Model, *, strict: bool = False) -> str:
    """The model-file text of ``model`` (see the module docstring for exactness)."""
    s = model.system
    w = _Writer(strict)
    mm = lambda x, where: w.values(x, units.m_to_mm, units.mm_to_m, where)  # noqa: E731
    rpm = lambda x, where: w.values(x, units.rad_s_to_rpm, units.rpm_to_rad_s, where)  # noqa: E731
    si = lambda x, where: w.values(x, None, None, where)  # noqa: E731
    pos = {sh.name: units.m_to_mm(sh.node_positions()) for sh in s.shafts}

    def at(shaft: str, node: int) -> str:
        return f"{shaft} node {node}, x = {pos[shaft][node]:.6g} mm"

    w.lines += [
        f"# jaxrotor model file, format {FORMAT_VERSION} (docs/model-format.md).",
        "# Units: keys ending in _mm are mm, _rpm rpm, _deg degrees, _g_mm g mm; every other "
        "number is SI",
        "# (kg, kg m^2, N/m, N s/m, Pa, kg/m^3). Nodes are numbered from 0 at each shaft's "
        "start.",
        "",
        "[model]",
    ]
    w.kv("format_version", FORMAT_VERSION)
    w.kv("name", model.name)
    if model.description:
        w.kv("description", model.description)
    if model.assumptions:
        w.lines.append("assumptions = [")
        w.lines += [f"    {_quote(a)}," for a in model.assumptions]
        w.lines.append("]")
    if model.speed_range is not None:
        w.kv("speed_range_rpm", rpm(list(model.speed_range), "model.speed_range"))
    if model.rated_speed is not None:
        w.kv("rated_speed_rpm", rpm(model.rated_speed, "model.rated_speed"))

    materials: dict[tuple, str] = {}
    steel = _material_key(STEEL)
    for sh in s.shafts:
        key = _material_key(sh.material)
        if key in materials:
            continue
        name = (
            "steel"
            if key == steel and "steel" not in materials.values()
            else (f"material_{len(materials) + 1}")
        )
        materials[key] = name
        w.header("material")
        w.kv("name", name)
        for k in _MATERIAL_KEYS:
            w.kv(k, si(getattr(sh.material, k), f"material.{k}"))

    for sh in s.shafts:
        w.header("shaft", f"{sh.n_elements} elements, nodes 0..{sh.n_elements}")
        where = f"shaft '{sh.name}'"
        w.kv("name", sh.name)
        w.kv("material", materials[_material_key(sh.material)])
        w.kv("lengths_mm", mm(sh.lengths, f"{where}.lengths"))
        w.kv("outer_diameters_mm", mm(sh.outer_diameters, f"{where}.outer_diameters"))
        d_i = np.asarray(sh.inner_diameters, np.float64)
        if d_i.tobytes() != np.zeros(d_i.shape).tobytes():
            w.kv("inner_diameters_mm", mm(d_i, f"{where}.inner_diameters"))
        if sh.speed_ratio is not None:
            w.kv("speed_ratio", _scalar(sh.speed_ratio))
        w.kv("shear", sh.shear)
        w.kv("rotary_inertia", sh.rotary_inertia)

    for kind, items in s.components():
        for i, item in enumerate(items):
            w.header(kind.name, kind.file_comment(item, at))
            where = f"{kind.field or kind.name}[{i}]"
            for f in kind.schema:
                v = getattr(item, f.name) if f.write else None
                if v is None:
                    continue
                if f.type in ("node", "int"):
                    w.kv(f.file_key, int(v))
                elif f.type in ("num", "nums", "num_or_nums"):
                    u = units.SUFFIXES.get(f.unit)
                    if u is None:
                        w.kv(f.file_key, w.values(v, None, None, f"{where}.{f.name}"))
                    else:
                        w.kv(f.file_key, w.values(v, u.from_si, u.to_si, f"{where}.{f.name}"))
                else:
                    w.kv(f.file_key, v)

    for i, u in enumerate(model.unbalances):
        w.header("unbalance", at(u.shaft, u.node))
        w.kv("shaft", u.shaft)
        w.kv("node", int(u.node))
        w.kv(
            "magnitude_g_mm",
            w.values(u.magnitude, units.kgm_to_gmm, units.gmm_to_kgm, f"unbalances[{i}].magnitude"),
        )
        w.kv(
            "angle_deg",
            w.values(u.angle, units.rad_to_deg, units.deg_to_rad, f"unbalances[{i}].angle"),
        )

    for p in model.probes:
        w.header("probe", at(p.shaft, p.node))
        w.kv("name", p.name)
        w.kv("shaft", p.shaft)
        w.kv("node", int(p.node))

    if w.inexact:
        msg = (
            f"dumps: {len(w.inexact)} SI value(s) have no engineering-unit value that converts "
            f"back to them exactly; they are written to the nearest double (relative change "
            f"< 2.3e-16): " + "; ".join(w.inexact[:8]) + ("; ..." if len(w.inexact) > 8 else "")
        )
        if strict:
            raise ValueError(
                msg + ". Give these values in engineering units (e.g. "
                "jaxrotor.units.mm_to_m(50.0)) or pass strict=False."
            )
        warnings.warn(msg, stacklevel=2)
    return "\n".join(w.lines) + "\n"


def save(model: Model, path: str | Path, *, strict: bool = False) -> None:
    """Write ``model`` to ``path`` (UTF-8), as ``dumps``, atomically: the text goes to a
    temporary file beside ``path`` that then replaces it, so an existing file is either kept
    whole or replaced whole, never left half written."""
    if not isinstance(model, Model):
        raise ValueError(f"save: expected a jaxrotor.model.case.Model, got {type(model).__name__}.")
    _atomic.write_text(path, dumps(model, strict=strict))


# ============================================================================= comparison
def differences(a: Any, b: Any, path: str = "model") -> list[str]:
    """Every field where ``a`` and ``b`` differ: floats and arrays bit for bit (dtype, shape and
    bits), strings, ints, flags and node numbers by value. Empty if the models are identical.

    Works on ``Model``s and on any of their parts (``System``, components, tuples of them).
    """
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        if type(a) is not type(b):
            return [f"{path}: {type(a).__name__} != {type(b).__name__}"]
        out = []
        for f in dataclasses.fields(a):
            out += differences(getattr(a, f.name), getattr(b, f.name), f"{path}.{f.name}")
        return out
    if isinstance(a, tuple | list):
        if not isinstance(b, tuple | list) or len(a) != len(b):
            return [f"{path}: {a!r} != {b!r}"]
        out = []
        fields = getattr(a, "_fields", None)
        for j, (x, y) in enumerate(zip(a, b, strict=True)):
            out += differences(x, y, f"{path}.{fields[j]}" if fields else f"{path}[{j}]")
        return out
    if a is None or b is None or isinstance(a, str | bool) or isinstance(b, str | bool):
        same = type(a) is type(b) and a == b
        return [] if same else [f"{path}: {a!r} != {b!r}"]
    if isinstance(a, int | np.integer) and isinstance(b, int | np.integer):
        return [] if int(a) == int(b) else [f"{path}: {a!r} != {b!r}"]
    x, y = np.asarray(a), np.asarray(b)
    if x.dtype != y.dtype or x.shape != y.shape or x.tobytes() != y.tobytes():
        return [f"{path}: {x!r} != {y!r}"]
    return []
