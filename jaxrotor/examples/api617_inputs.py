"""Shipped inputs of the API 617 lateral analysis (``jaxrotor api617 NAME``): model files with
``[api617]`` tables (``jaxrotor.io.toml.api617``), and how they were made.

* ``"compressor"``: ROSS's ``compressor_example`` (a six-stage centrifugal compressor on two
  tilting-pad bearings with twelve seals; ROSS 2.3.0's ``tests/data/compressor_example.toml``,
  imported with ``layers="lump"``), with API data that the ROSS model does not have, all
  assumed and listed in the file's assumptions: the operating range, the six stages' power,
  diameters, widths and gas densities, the seal clearances, and two more bearing cases made by
  scaling the nominal tables (stiffness and damping of a minimum and a maximum clearance).
  The bearing tables cover 4000-11000 rpm and the API response runs to 125 % of trip, so the
  bearings hold their end values outside the tables (``clamp = true``).
* ``"turbo-chiller"``: the seed paper's 600 kW chiller (``turbo_chiller.build()``): a
  constant-speed motor drive, so the operating range is the rated speed alone and the trip
  speed (105 %) only bounds the analysis; the one impeller stage sits on the pinion, the bull
  gear shaft has none, so Level I follows the pinion's first forward mode; the impeller data,
  refrigerant densities and seal clearances are assumed. The gear mesh couples the shafts;
  each shaft's critical speeds, limits and margins are on its own speed.

``python -m jaxrotor.examples.api617_inputs`` rewrites both files (the compressor needs ROSS
installed, for its model file).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import units
from ..design.api617.spec import Api617Spec, BearingCase, Clearance, Stage
from ..model.case import Model, Probe
from ..model.components import Bearing

HERE = Path(__file__).parent
#: Shipped inputs: name -> model file with [api617] tables.
API617_EXAMPLES = {
    "compressor": HERE / "compressor_api617.toml",
    "turbo-chiller": HERE / "turbo_chiller_api617.toml",
}

RPM = units.rpm_to_rad_s
MM = units.mm_to_m


def load(name: str) -> tuple[Model, Api617Spec]:
    """``(Model, Api617Spec)`` of a shipped input."""
    from ..io.toml.api617 import load_api617

    if name not in API617_EXAMPLES:
        raise ValueError(f"unknown API 617 input {name!r}; they are {sorted(API617_EXAMPLES)}.")
    return load_api617(API617_EXAMPLES[name])


def _scaled(b: Bearing, k: float, c: float) -> Bearing:
    vals = {
        f: np.asarray(getattr(b, f)) * (k if f[0] == "k" else c)
        for f in ("kxx", "kxy", "kyx", "kyy", "cxx", "cxy", "cyx", "cyy")
    }
    return Bearing(b.shaft, b.node, **vals, speeds=b.speeds, clamp=b.clamp)


def compressor(ross_toml: str | Path) -> tuple[Model, Api617Spec]:
    """The compressor input from ROSS's ``compressor_example.toml`` (module docstring)."""
    from ..io.ross import load_ross_toml

    base = load_ross_toml(
        ross_toml, name="rotor", layers="lump", clamp=True, interpolation="linear"
    )
    system = base.system
    bearings = system.bearings
    supports = (0, len(bearings) - 1)  # the journal bearings at nodes 7 and 48
    impellers = [20, 23, 26, 29, 32, 35]
    rho = 20.0 * 1.15 ** np.arange(7)
    stages = tuple(
        Stage(
            f"stage {i + 1}",
            "rotor",
            n,
            power=400e3,
            diameter=0.33,
            width=0.012,
            suction_density=float(rho[i]),
            discharge_density=float(rho[i + 1]),
        )
        for i, n in enumerate(impellers)
    )
    clearances = [Clearance("balance piston", "rotor", 18, MM(0.5))] + [
        Clearance(f"seal node {b.node}", "rotor", b.node, MM(0.4))
        for b in bearings[1:-1]
        if b.node != 18
    ]
    cases = (
        BearingCase("min clearance", {i: _scaled(bearings[i], 1.3, 1.15) for i in supports}),
        BearingCase("max clearance", {i: _scaled(bearings[i], 0.75, 0.85) for i in supports}),
    )
    spec = Api617Spec(
        min_speed=RPM(7000.0),
        max_speed=RPM(10000.0),
        trip_speed=RPM(10500.0),
        stages=stages,
        clearances=tuple(clearances),
        cases=cases,
        nominal_name="nominal",
        machine="compressor",
        mean_gas_density=float(rho.mean()),
        supports=supports,
    )
    probes = (
        Probe("DE bearing", "rotor", 7),
        Probe("NDE bearing", "rotor", 48),
        Probe("coupling", "rotor", 3),
    )
    assumptions = (
        *base.assumptions,
        "Bearings hold their table end values outside 4000-11000 rpm (clamp = true): the API "
        "response runs from 0 to 125 % of trip.",
        "API data assumed (not in the ROSS model): MAS 7000 rpm, MCS 10000 rpm, trip "
        "10500 rpm; six stages at the impeller disks (nodes 20..35) of 400 kW each, D = 330 mm, "
        "restrictive width 12 mm, suction density 20 kg/m^3 rising 15 % per stage; seal "
        "diametral clearances 0.4 mm, balance piston (node 18) 0.5 mm.",
        "Bearing cases: the nominal tables, and a minimum and a maximum clearance case made by "
        "scaling the journal bearings' stiffness by 1.3 / 0.75 and damping by 1.15 / 0.85 "
        "(illustrative; use the bearing vendor's tables).",
    )
    model = Model(
        name="compressor",
        system=system,
        unbalances=(),
        probes=probes,
        speed_range=(RPM(500.0), RPM(13125.0)),
        rated_speed=RPM(10000.0),
        description="ROSS compressor_example (six-stage centrifugal compressor) with API 617 "
        "data added (assumed; see the assumptions).",
        assumptions=assumptions,
    )
    return model, spec


def turbo_chiller() -> tuple[Model, Api617Spec]:
    """The turbo-chiller input (module docstring)."""
    from . import turbo_chiller as tc

    model = tc.build()
    stage = Stage(
        "impeller",
        "driven",
        tc.IMPELLER_NODE,
        power=tc.POWER_W,
        diameter=0.30,
        width=0.015,
        suction_density=14.0,
        discharge_density=42.0,
    )
    clearances = (
        Clearance("impeller eye seal", "driven", tc.IMPELLER_NODE, MM(0.35)),
        Clearance("pinion shaft seal", "driven", tc.BEARING_NODES["B4"][1] + 1, MM(0.30)),
    )
    rated = RPM(tc.RATED_SPEED_RPM)
    spec = Api617Spec(
        min_speed=rated,
        max_speed=rated,
        trip_speed=1.05 * rated,
        stages=(stage,),
        clearances=clearances,
        machine="compressor",
        mean_gas_density=28.0,
    )
    assumptions = (
        *model.assumptions,
        "API 617 applied to a constant-speed motor drive: the operating range is the rated "
        "3420 rpm alone; there is no trip speed (105 % is used to bound the analysis).",
        "Level I: the one impeller stage (600 kW, D = 300 mm, restrictive width 15 mm, "
        "refrigerant suction 14 kg/m^3, discharge 42 kg/m^3) on the pinion; the bull gear "
        "shaft has no stage. Close clearances: impeller eye seal 0.35 mm, pinion seal 0.30 mm "
        "(diametral). All assumed (the seed paper gives none of them).",
        "The model's own unbalances (the seed's test set) are not used: the API analysis "
        "places its own test unbalance per mode.",
    )
    return Model(
        model.name + "_api617",
        model.system,
        model.unbalances,
        model.probes,
        model.speed_range,
        model.rated_speed,
        model.description,
        assumptions,
    ), spec


def write(name: str, model: Model, spec: Api617Spec) -> Path:
    """Write a shipped input file."""
    from .. import _atomic
    from ..io.toml import dumps
    from ..io.toml.api617 import dumps_api617

    path = API617_EXAMPLES[name]
    _atomic.write_text(path, dumps(model) + dumps_api617(spec, model))
    return path


if __name__ == "__main__":  # pragma: no cover
    import ross

    print(write("turbo-chiller", *turbo_chiller()))
    src = Path(ross.__file__).parent / "tests" / "data" / "compressor_example.toml"
    print(write("compressor", *compressor(src)))
