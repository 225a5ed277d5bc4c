"""The ``[api617]`` tables of a model file: the inputs of the API 617 lateral analysis
(``jaxrotor.design.api617.Api617Spec``) beside the rotor model, in the file's units.

``load_api617(path)`` / ``loads_api617(text)`` -> ``(Model, Api617Spec)``;
``dumps_api617(spec, model)`` writes the tables (append them to ``dumps(model)``; the round trip
``loads_api617(dumps(model) + dumps_api617(spec, model))`` gives both back exactly). The model
reader (``load``) accepts the tables and checks their keys, so a file with them is still an
ordinary model file. Tables (docs/model-format.md, "API 617 analysis")::

    [api617]                       # driver speeds; one table
    min_speed_rpm = 6000           # minimum operating (allowable) speed
    max_speed_rpm = 10000          # maximum continuous speed (MCS)
    trip_speed_rpm = 10500
    machine = "compressor"         # or "turbine" (Level I constants and criteria)
    mean_gas_density = 30.0        # kg/m^3, the CSR chart (optional)
    placement = "stages"           # Level I cross-coupling: "stages" or "midspan"
    supports = [0, 13]             # [[bearing]] indices (0-based, file order) of the supports
    ucs_stiffness = [1e5, 1e10]    # N/m, the UCS map's range
    response_span = 1.25           # response analysed up to span x trip
    unbalance_multiplier = 2.0     # test unbalance = multiplier x 6350 W/N
    n_modes = 4                    # critical speeds per shaft
    nominal_case = "nominal"       # the name of the [[bearing]] set itself

    [[api617_stage]]               # an impeller stage (Level I)
    name = "stage 1"
    shaft = "rotor"
    node = 20
    power = 1.5e6                  # W
    diameter_mm = 330
    width_mm = 12                  # restrictive width
    suction_density = 25.0         # kg/m^3
    discharge_density = 31.0

    [[api617_clearance]]           # a close clearance (seal, eye, balance piston)
    name = "balance piston"
    shaft = "rotor"
    node = 36
    diametral_clearance_mm = 0.45  # the minimum diametral running clearance

    [[api617_bearing]]             # one bearing of a bearing case
    case = "min clearance"
    bearing = 0                    # [[bearing]] index replaced in this case
    kxx = [...]                    # the [[bearing]] keys: kxx..cyy, speeds_rpm, clamp
    speeds_rpm = [...]

Every case named by an ``[[api617_bearing]]`` replaces those bearings and keeps the others;
the cases come in the order they are first named.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ... import units
from ...elements.bearing import COEFFICIENTS, Bearing, coefficient_fields
from ...model.case import Model
from .fields import TableReader
from .locate import Locator, ModelFileError
from .read import decode_toml, loads
from .sections import register_tables
from .write import Writer, toml_float, toml_quote

if TYPE_CHECKING:
    from ...design.api617.spec import Api617Spec

_BEARING_KEYS = {f.file_key: (f.type, False) for f in coefficient_fields()}

TABLES: dict[str, tuple[bool, dict[str, tuple[str, bool]]]] = {
    "api617": (
        False,
        {
            "min_speed_rpm": ("num", True),
            "max_speed_rpm": ("num", True),
            "trip_speed_rpm": ("num", True),
            "machine": ("str", False),
            "mean_gas_density": ("num", False),
            "placement": ("str", False),
            "supports": ("nums", False),
            "ucs_stiffness": ("nums", False),
            "response_span": ("num", False),
            "unbalance_multiplier": ("num", False),
            "n_modes": ("int", False),
            "nominal_case": ("str", False),
        },
    ),
    "api617_stage": (
        True,
        {
            "name": ("str", True),
            "shaft": ("str", True),
            "node": ("int", True),
            "power": ("num", True),
            "diameter_mm": ("num", True),
            "width_mm": ("num", True),
            "suction_density": ("num", False),
            "discharge_density": ("num", False),
        },
    ),
    "api617_clearance": (
        True,
        {
            "name": ("str", True),
            "shaft": ("str", True),
            "node": ("int", True),
            "diametral_clearance_mm": ("num", True),
        },
    ),
    "api617_bearing": (
        True,
        {"case": ("str", True), "bearing": ("int", True), **_BEARING_KEYS},
    ),
}
register_tables(TABLES)


def load_api617(path: str | Path) -> tuple[Model, Api617Spec]:
    """``(Model, Api617Spec)`` of a model file with an ``[api617]`` table (``ModelFileError``
    naming the file, line, table and key on a mistake)."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise ModelFileError(f"cannot read the file: {exc.strerror or exc}.", path=str(p)) from None
    return loads_api617(decode_toml(data, str(p)), path=str(p))


def loads_api617(text: str, *, path: str = "<string>") -> tuple[Model, Api617Spec]:
    """``(Model, Api617Spec)`` from the text of a model file (see ``load_api617``)."""
    model = loads(text, path=path)
    doc = tomllib.loads(text.removeprefix("\ufeff"))
    return model, _Api617Reader(doc, Locator(text, path), model).spec()


class _Api617Reader(TableReader):
    def __init__(self, doc: dict[str, Any], ctx: Locator, model: Model) -> None:
        super().__init__(doc, ctx)
        self.model = model
        self.shafts = {s.name: s for s in model.system.shafts}

    def spec(self):
        from ...design.api617.spec import Api617Spec, BearingCase, Clearance, Stage

        if "api617" not in self.doc:
            self.fail(None, None, None, "missing the [api617] table (min_speed_rpm = ...).")
        e = self.entries("api617")[0]

        def g(k: str, d: Any = None) -> Any:
            return self.get("api617", None, e, k, d)

        speeds = {}
        for key in ("min_speed_rpm", "max_speed_rpm", "trip_speed_rpm"):
            self.positive("api617", None, key, g(key), unit="rpm")
            speeds[key] = float(units.rpm_to_rad_s(g(key)))
        n_b = len(self.model.system.bearings)
        supports = g("supports")
        if supports is not None:
            for j, x in enumerate(supports):
                if x != int(x) or not 0 <= int(x) < n_b:
                    self.fail(
                        "api617",
                        None,
                        "supports",
                        f"entry {j} ({x!r}) is not a [[bearing]] index 0..{n_b - 1} (the "
                        f"bearings in file order, from 0).",
                    )
            supports = tuple(int(x) for x in supports)
        kw: dict[str, Any] = {}
        for key in (
            "machine",
            "mean_gas_density",
            "placement",
            "response_span",
            "unbalance_multiplier",
            "n_modes",
        ):
            if g(key) is not None:
                kw[key] = g(key)
        if g("ucs_stiffness") is not None:
            if len(g("ucs_stiffness")) != 2:
                self.fail("api617", None, "ucs_stiffness", "must be [lo, hi] N/m.")
            kw["ucs_stiffness"] = tuple(g("ucs_stiffness"))
        nominal = g("nominal_case", "nominal")
        stages = []
        for i, s in enumerate(self.entries("api617_stage")):
            shaft, node = self.node_ref("api617_stage", i, "shaft", "node", s)

            def gs(k: str, d: Any = None, s=s, i=i) -> Any:
                return self.get("api617_stage", i, s, k, d)

            for key, unit in (
                ("power", "W"),
                ("diameter_mm", "mm"),
                ("width_mm", "mm"),
                ("suction_density", "kg/m^3"),
                ("discharge_density", "kg/m^3"),
            ):
                if gs(key) is not None:
                    self.positive("api617_stage", i, key, gs(key), unit=unit)
            with self.wrapping("api617_stage", i):
                stages.append(
                    Stage(
                        gs("name"),
                        shaft,
                        node,
                        gs("power"),
                        float(units.mm_to_m(gs("diameter_mm"))),
                        float(units.mm_to_m(gs("width_mm"))),
                        gs("suction_density", 1.0),
                        gs("discharge_density", 1.0),
                    )
                )
        clearances = []
        for i, c in enumerate(self.entries("api617_clearance")):
            shaft, node = self.node_ref("api617_clearance", i, "shaft", "node", c)
            d = self.get("api617_clearance", i, c, "diametral_clearance_mm")
            self.positive("api617_clearance", i, "diametral_clearance_mm", d, unit="mm")
            with self.wrapping("api617_clearance", i):
                clearances.append(
                    Clearance(
                        self.get("api617_clearance", i, c, "name"),
                        shaft,
                        node,
                        float(units.mm_to_m(d)),
                    )
                )
        cases: dict[str, dict[int, Bearing]] = {}
        fields = {f.name: f for f in coefficient_fields()}
        for i, b in enumerate(self.entries("api617_bearing")):
            name = self.get("api617_bearing", i, b, "case")
            if name == nominal:
                self.fail(
                    "api617_bearing",
                    i,
                    "case",
                    f"'{name}' is the nominal case (the [[bearing]] tables themselves); "
                    f"name the other cases differently (or set [api617] nominal_case).",
                )
            idx = self.get("api617_bearing", i, b, "bearing")
            if not 0 <= idx < n_b:
                self.fail(
                    "api617_bearing",
                    i,
                    "bearing",
                    f"{idx} is not a [[bearing]] index 0..{n_b - 1} (file order, from 0).",
                )
            if idx in cases.get(name, {}):
                self.fail(
                    "api617_bearing",
                    i,
                    "bearing",
                    f"bearing {idx} is given twice for case '{name}'.",
                )
            raw = {k: self.get("api617_bearing", i, b, k) for k in _BEARING_KEYS if k in b}
            self.speed_table(
                "api617_bearing", i, fields["speeds"], [fields[c] for c in COEFFICIENTS], raw
            )
            old = self.model.system.bearings[idx]
            vals = {c: raw.get(c, 0.0) for c in COEFFICIENTS}
            sp = raw.get("speeds_rpm")
            with self.wrapping("api617_bearing", i):
                cases.setdefault(name, {})[idx] = Bearing(
                    old.shaft,
                    old.node,
                    **vals,
                    speeds=None if sp is None else units.rpm_to_rad_s(np.asarray(sp)),
                    clamp=raw.get("clamp", False),
                    interpolation=raw.get("interpolation", "linear"),
                    extrapolate=raw.get("extrapolate", False),
                )
        try:
            spec = Api617Spec(
                min_speed=speeds["min_speed_rpm"],
                max_speed=speeds["max_speed_rpm"],
                trip_speed=speeds["trip_speed_rpm"],
                stages=tuple(stages),
                clearances=tuple(clearances),
                cases=tuple(BearingCase(n, r) for n, r in cases.items()),
                nominal_name=nominal,
                supports=supports,
                **kw,
            )
            spec.check(self.model.system)
        except ValueError as exc:
            self.fail("api617", None, None, str(exc))
        return spec


def dumps_api617(spec: Api617Spec, model: Model) -> str:
    """The ``[api617]`` tables of ``spec`` (append to ``dumps(model)``); floats written so that
    they read back bit for bit (as ``dumps``)."""
    w = Writer(strict=False)
    rpm = (units.rad_s_to_rpm, units.rpm_to_rad_s)
    mm = (units.m_to_mm, units.mm_to_m)

    def num(x, conv=None, where=""):
        v = float(x) if conv is None else w.eng(x, conv[0], conv[1], where)
        return toml_float(v)

    lines = ["", "[api617]"]
    for key, attr in (
        ("min_speed_rpm", "min_speed"),
        ("max_speed_rpm", "max_speed"),
        ("trip_speed_rpm", "trip_speed"),
    ):
        lines.append(f"{key} = {num(getattr(spec, attr), rpm, key)}")
    lines.append(f"machine = {toml_quote(spec.machine)}")
    if spec.mean_gas_density is not None:
        lines.append(f"mean_gas_density = {num(spec.mean_gas_density)}")
    lines.append(f"placement = {toml_quote(spec.placement)}")
    if spec.supports is not None:
        lines.append(f"supports = [{', '.join(str(i) for i in spec.supports)}]")
    lines.append(f"ucs_stiffness = [{num(spec.ucs_stiffness[0])}, {num(spec.ucs_stiffness[1])}]")
    lines.append(f"response_span = {num(spec.response_span)}")
    lines.append(f"unbalance_multiplier = {num(spec.unbalance_multiplier)}")
    lines.append(f"n_modes = {int(spec.n_modes)}")
    lines.append(f"nominal_case = {toml_quote(spec.nominal_name)}")
    for s in spec.stages:
        lines += [
            "",
            "[[api617_stage]]",
            f"name = {toml_quote(s.name)}",
            f"shaft = {toml_quote(s.shaft)}",
            f"node = {s.node}",
            f"power = {num(s.power)}",
            f"diameter_mm = {num(s.diameter, mm, 'diameter_mm')}",
            f"width_mm = {num(s.width, mm, 'width_mm')}",
            f"suction_density = {num(s.suction_density)}",
            f"discharge_density = {num(s.discharge_density)}",
        ]
    for c in spec.clearances:
        lines += [
            "",
            "[[api617_clearance]]",
            f"name = {toml_quote(c.name)}",
            f"shaft = {toml_quote(c.shaft)}",
            f"node = {c.node}",
            f"diametral_clearance_mm = {num(c.diametral, mm, 'diametral_clearance_mm')}",
        ]
    for case in spec.cases:
        for idx, b in sorted(case.replace.items()):
            lines += [
                "",
                "[[api617_bearing]]",
                f"case = {toml_quote(case.name)}",
                f"bearing = {idx}",
            ]
            for c in COEFFICIENTS:
                v = np.asarray(getattr(b, c), dtype=np.float64)
                if v.ndim == 0:
                    lines.append(f"{c} = {num(v)}")
                else:
                    lines.append(f"{c} = [{', '.join(num(x) for x in v)}]")
            if b.speeds is not None:
                sp = ", ".join(num(x, rpm, "speeds_rpm") for x in np.asarray(b.speeds))
                lines.append(f"speeds_rpm = [{sp}]")
            lines.append(f"clamp = {'true' if b.clamp else 'false'}")
            if b.interpolation != "linear":
                lines.append(f"interpolation = {toml_quote(b.interpolation)}")
            if b.extrapolate:
                lines.append("extrapolate = true")
    return "\n".join(lines) + "\n"
