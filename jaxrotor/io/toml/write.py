"""Writing a model file: ``dumps(model)`` (text) and ``save(model, path)`` (atomic); floats as the
shortest engineering value that converts back to the model's SI value bit for bit."""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ... import _atomic, units
from ...model.case import Model
from ...model.components import STEEL, Material
from ...model.excitations import GearExcitations
from .sections import FORMAT_VERSION, MATERIAL_KEYS

#: A unit conversion (``jaxrotor.units``): a float to a float.
Convert = Callable[[float], float]


def _scalar(x) -> float:
    return float(np.asarray(x))


def _same(a: float, b: float) -> bool:
    return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)


class Writer:
    def __init__(self, strict: bool) -> None:
        self.strict = strict
        self.inexact: list[str] = []
        self.lines: list[str] = []

    def eng(self, si: float, to_eng: Convert, to_si: Convert, where: str) -> float:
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
            return min(exact, key=lambda v: (len(toml_float(v)), abs(v - v0)))
        self.inexact.append(f"{where} = {si!r}")
        return v0

    def values(
        self, x: Any, to_eng: Convert | None, to_si: Convert | None, where: str
    ) -> float | list[float]:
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


def toml_quote(s: str) -> str:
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


def toml_float(x: float) -> str:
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
        return toml_float(v)
    if isinstance(v, str):
        return toml_quote(v)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")  # pragma: no cover


def _material_key(m: Material) -> tuple:
    return tuple(
        (
            np.asarray(getattr(m, k), np.float64).shape,
            np.asarray(getattr(m, k), np.float64).tobytes(),
        )
        for k in MATERIAL_KEYS
    )


def dumps(model: Model, *, strict: bool = False) -> str:
    """The model-file text of ``model`` (see the module docstring for exactness)."""
    s = model.system
    w = Writer(strict)
    mm = lambda x, where: w.values(x, units.m_to_mm, units.mm_to_m, where)  # noqa: E731
    rpm = lambda x, where: w.values(x, units.rad_s_to_rpm, units.rpm_to_rad_s, where)  # noqa: E731
    si = lambda x, where: w.values(x, None, None, where)  # noqa: E731
    pos = {sh.name: units.m_to_mm(sh.node_positions()) for sh in s.shafts}

    def at(shaft: str, node: int) -> str:
        return f"{shaft} node {node}, x = {pos[shaft][node]:.6g} mm"

    w.lines += [
        f"# jaxrotor model file, format {FORMAT_VERSION} (docs/model-format.md).",
        "# Units: keys ending in _mm are mm, _rpm rpm, _deg degrees, _g_mm g mm, _um µm, _cSt cSt",
        "# (mm^2/s), _degC degrees Celsius; every other number is SI (kg, kg m^2, N/m, N s/m, Pa,",
        "# Pa s, kg/m^3). Nodes are numbered from 0 at each shaft's start.",
        "",
        "[model]",
    ]
    w.kv("format_version", FORMAT_VERSION)
    w.kv("name", model.name)
    if model.description:
        w.kv("description", model.description)
    if model.assumptions:
        w.lines.append("assumptions = [")
        w.lines += [f"    {toml_quote(a)}," for a in model.assumptions]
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
        for k in MATERIAL_KEYS:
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

    if model.gear_excitations is not None:
        w.lines += gear_table_lines(w, model.gear_excitations, s.gears)
    report_inexact(w, strict, "dumps", stacklevel=3)
    return "\n".join(w.lines) + "\n"


def report_inexact(w: Writer, strict: bool, who: str, stacklevel: int = 3) -> None:
    """Warn (or with ``strict`` raise ``ValueError``) about the values ``w`` wrote inexactly."""
    if not w.inexact:
        return
    msg = (
        f"{who}: {len(w.inexact)} SI value(s) have no engineering-unit value that converts "
        f"back to them exactly; they are written to the nearest double (relative change "
        f"< 2.3e-16): " + "; ".join(w.inexact[:8]) + ("; ..." if len(w.inexact) > 8 else "")
    )
    if strict:
        raise ValueError(
            msg + ". Give these values in engineering units (e.g. "
            "jaxrotor.units.mm_to_m(50.0)) or pass strict=False."
        )
    warnings.warn(msg, stacklevel=stacklevel)


def gear_table_lines(w: Writer, ex: GearExcitations, gears: Any = ()) -> list[str]:
    """The ``[gear_excitation]``, ``[[gear_runout]]``, ``[[transmission_error]]`` and
    ``[[mesh_stiffness_variation]]`` tables of ``ex`` (``jaxrotor.io.toml.gear_excitation``),
    each value in its file unit, exact as ``dumps``. A tooth count equal to its mesh's
    (``gears``: ``System.gears``) is left out: the reader takes the mesh's."""
    um = (units.m_to_um, units.um_to_m)
    deg = (units.rad_to_deg, units.deg_to_rad)

    def num(x: Any, conv: tuple[Convert, Convert] | None, where: str) -> str:
        return toml_float(float(x) if conv is None else w.eng(x, conv[0], conv[1], where))

    def nums(xs: Any, conv: tuple[Convert, Convert] | None, where: str) -> str:
        vals = np.asarray(xs, dtype=np.float64).reshape(-1)
        return "[" + ", ".join(num(x, conv, f"{where}[{j}]") for j, x in enumerate(vals)) + "]"

    lines = []
    if ex.torque is not None:
        lines += ["", "[gear_excitation]", f"torque = {toml_float(float(ex.torque))}"]
    for i, r in enumerate(ex.runouts):
        where = f"gear_excitations.runouts[{i}]"
        lines += [
            "",
            "[[gear_runout]]",
            f"mesh = {r.mesh}",
            f"gear = {toml_quote(r.gear)}",
            f"eccentricity_um = {num(r.magnitude, um, where + '.magnitude')}",
            f"angle_deg = {num(r.angle, deg, where + '.angle')}",
        ]
    series = (
        ("transmission_error", "amplitudes_um", um, ex.transmission_errors),
        ("mesh_stiffness_variation", "amplitudes", None, ex.variations),
    )
    for table, key, conv, items in series:
        for i, t in enumerate(items):
            where = f"gear_excitations.{table}[{i}]"
            lines += ["", f"[[{table}]]", f"mesh = {t.mesh}"]
            own = gears[t.mesh].driving_teeth if t.mesh < len(gears) else None
            if t.teeth is not None and t.teeth != own:
                lines.append(f"teeth = {t.teeth}")
            lines += [
                f"{key} = {nums(t.amplitudes, conv, where + '.amplitudes')}",
                f"phases_deg = {nums(t.phases, deg, where + '.phases')}",
            ]
    return lines


def save(model: Model, path: str | Path, *, strict: bool = False) -> None:
    """Write ``model`` to ``path`` (UTF-8), as ``dumps``, atomically: the text goes to a
    temporary file beside ``path`` that then replaces it, so an existing file is either kept
    whole or replaced whole, never left half written."""
    if not isinstance(model, Model):
        raise ValueError(f"save: expected a jaxrotor.model.case.Model, got {type(model).__name__}.")
    _atomic.write_text(path, dumps(model, strict=strict))
