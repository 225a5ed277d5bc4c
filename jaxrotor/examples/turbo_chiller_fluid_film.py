r"""The turbo-chiller with fluid-film bearings: each Table 2 bearing's geometry fitted to its
coefficients at the rated speed, then evaluated at every speed (issue 13, item 6).

The seed paper "used the rotating speed-dependent dynamic coefficients of support journal
bearings" but prints them at the rated speed only (Table 2). This model replaces each constant
bearing of ``turbo_chiller.build()`` by a ``FluidFilmBearing`` (plain journal, Reynolds film,
``jaxrotor.bearings``) whose unknown clearance, length and effective viscosity were fitted
(``jaxrotor.design.fit.fit_geometry``, Levenberg-Marquardt on exact Jacobians) to that
bearing's 8 Table 2 coefficients at its shaft's rated speed (3420 rpm driver, 11845 rpm driven)
under its static journal load (``jaxrotor.analysis.statics``: gravity plus the mesh force of
the rated 600 kW, at 3420 rpm). Everything else is ``turbo_chiller.build()``.

**Why plain journals.** All four bearings have large cross-coupled stiffness of opposite signs
(``kxy > 0``, ``kyx < 0``, ``|k_xy| / k_xx`` from 0.4 to 3.3) and symmetric cross damping
(``cxy = cyx``): the signature of a fixed-geometry (plain) journal, whose film force follows the
rotation. A tilting-pad bearing has (nearly) zero cross-coupling, which no row of Table 2 shows.

**Axes.** The cross-coupling's sign shows the sense of rotation in the frame the coefficients
are written in: a journal spinning from X towards Y has ``kxy > 0 > kyx``. Table 2 shows that
on BOTH shafts, although the pinion counter-rotates; so each shaft's coefficients are read as
given in a frame in which that shaft spins from X towards Y (the frame of bearing programs),
with X along the global x: for the driven shaft (spinning about -Z) the global coefficients are
``S K S``, ``S = diag(1, -1)`` (``table2_target``). Read in global axes instead (as
``turbo_chiller.build()`` does), a counter-rotating plain journal cannot reproduce them
(normwise misfit of K about 100 %, against 11-17 % in the shaft's own frame).

**The fit** (``fit_bearings``, run offline by ``python -m
jaxrotor.examples.turbo_chiller_fluid_film``, which writes ``TOML_PATH`` and the fit record
``FIT_PATH`` atomically; loading the model never refits). Start: radial clearance 1.5 per
mille of the radius, L/D = 0.5, 0.02 Pa s, each free within a factor ``MAX_CHANGE`` = 3 of its
start (c/R 0.5-4.5 per mille, L/D 0.17-1.5, 0.0067-0.06 Pa s: the range of oils and
clearances of such bearings). Mesh ``N_THETA`` x ``N_Z`` = 60 x 8 (coefficients within about
1 % of a 240 x 16 mesh at the fitted geometries, 10-50 times below the misfits). The fitted
values are rounded (0.001 um, 0.001 mm, 5 digits of viscosity) and the record holds the
coefficients of the rounded geometry.

**What the fit shows.** The residuals are findings, not errors to hide: one clearance, one
length and one viscosity reproduce B2 to ~7 % (normwise K), B3 and B4 to 11-17 %, B1 only to
~50 % (its kxx, cxy are far off: no plain journal under the statics' load has its pattern).
The clearance is identified (standard error of ln c 0.05-0.9); length and viscosity are not
separately: in the short-bearing limit the coefficients depend on them only through the
modified Sommerfeld number ``mu L^3 / c^2`` (Ocvirk), so ``J`` has one small singular value and
the viscosity ends on its search bound on three bearings. That direction hardly changes the
coefficients at other speeds either (they depend on the same combination), so the
speed-dependent model does not hinge on it.

**Modes.** ``build()`` (the example ``turbo-chiller-fluid-film`` of ``jaxrotor run``) returns the
tabulated mode (``tabulate_fluid_film``: one compiled coefficient table per bearing over
``N_TABLE`` = 81 speeds of the model's range, linear interpolation between rows 46 rpm apart;
at the rated speed the exact radii differ from the in-sweep mode's by 0.1 % at most): a first
``jaxrotor run`` took 52 s against 35 s for the constant-coefficient ``turbo-chiller`` (cold
compilation cache, 600 speeds, 2 cores at load 7; the tables take the difference).
``build(tabulated=False)``, or ``jaxrotor run`` of the file ``TOML_PATH`` itself, keeps the
in-sweep mode: exact at every speed and differentiable with respect to the geometry, slower
(107 s for 40 speeds at load 6).
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from .. import _atomic, units
from ..analysis.statics import static_analysis
from ..bearings.journal import PlainJournal
from ..design.fit.bearing_geometry import COEFFICIENTS, GeometryFit, fit_geometry
from ..elements.fluid_film_bearing import FluidFilmBearing, tabulate_fluid_film
from ..model.case import Model
from . import turbo_chiller as tc

#: Journal diameters (mm) of B1-B4: the Table 1 elements on both sides of each bearing node.
JOURNAL_DIAMETERS_MM = {"B1": 84.0, "B2": 84.0, "B3": 57.0, "B4": 63.5}
#: The fit's start: radial clearance / journal radius, length / diameter, viscosity (Pa s).
START = {"clearance_ratio": 1.5e-3, "length_ratio": 0.5, "viscosity": 0.02}
#: Each fitted value stays within a factor MAX_CHANGE of its start.
MAX_CHANGE = 3.0
#: The film mesh (intervals along the arc and along the half length).
N_THETA, N_Z = 60, 8
#: Rows of each bearing's speed table in the tabulated mode (``build``).
N_TABLE = 81
#: The shipped model file and the fit record (written by ``write``).
TOML_PATH = Path(__file__).with_suffix(".toml")
FIT_PATH = Path(__file__).with_suffix(".json")
#: Name of the shipped model (and its report folder).
NAME = "turbo_chiller_fluid_film"


def table2_target(name: str, spin: float) -> tuple[np.ndarray, np.ndarray]:
    """Table 2's K, C (N/m, N s/m) of bearing ``name`` in global axes, for a shaft spinning
    about ``spin`` Z (+1 or -1): ``S K S`` with ``S = diag(1, spin)`` (module docstring)."""
    b = tc.TABLE2_BEARINGS[name]
    s = np.diag([1.0, float(spin)])
    K = np.array([[b.kxx, b.kxy], [b.kyx, b.kyy]], dtype=np.float64)
    C = np.array([[b.cxx, b.cxy], [b.cyx, b.cyy]], dtype=np.float64)
    return s @ K @ s, s @ C @ s


def _site(model: Model, name: str) -> tuple[str, int, float, float]:
    """Shaft, node, own rated speed (rad/s) and spin of bearing ``name``."""
    system = model.system
    shaft, node = tc.BEARING_NODES[name]
    ratio = float(np.asarray(system.speed_ratios())[system.shaft_index(shaft)])
    spins = dict(zip(system.topology.shaft_names, system.topology.spin, strict=True))
    return shaft, node, abs(ratio) * float(model.rated_speed), float(spins[shaft])


def journal_loads(model: Model | None = None) -> dict[str, np.ndarray]:
    """The static load (N, global x, y) on each journal B1-B4 at the rated speed: gravity and
    the mesh force of ``turbo_chiller.POWER_W`` (``static_analysis``; each shaft sits on two
    bearings, so the loads are the lever rule's, whatever the bearings' stiffness)."""
    model = model or tc.build()
    st = static_analysis(model.system, float(model.rated_speed), power=tc.POWER_W)
    out = {}
    for name, (shaft, node) in tc.BEARING_NODES.items():
        j = st.supports.index(f"Bearing(shaft={shaft!r}, node={node})")
        out[name] = np.asarray(st.journal_load[j], dtype=np.float64)
    return out


def start_geometry(name: str) -> PlainJournal:
    """The fit's starting plain journal for bearing ``name`` (``START``, mesh ``N_THETA`` x
    ``N_Z``)."""
    d = units.mm_to_m(JOURNAL_DIAMETERS_MM[name])
    return PlainJournal(
        diameter=d,
        length=START["length_ratio"] * d,
        clearance=START["clearance_ratio"] * d / 2,
        viscosity=START["viscosity"],
        n_theta=N_THETA,
        n_z=N_Z,
    )


def _rounded(g: PlainJournal) -> PlainJournal:
    """The fitted geometry rounded to what the model file states (0.001 um, 0.001 mm, 5
    significant digits of viscosity)."""
    mu = float(g.viscosity)
    digits = 4 - int(math.floor(math.log10(mu)))
    return dataclasses.replace(
        g,
        clearance=units.um_to_m(round(float(units.m_to_um(g.clearance)), 3)),
        length=units.mm_to_m(round(float(units.m_to_mm(g.length)), 3)),
        viscosity=round(mu, digits),
    )


def fit_bearings(
    model: Model | None = None, loads: dict[str, np.ndarray] | None = None
) -> dict[str, GeometryFit]:
    """Fit clearance, length and viscosity of B1-B4 to Table 2 (module docstring); returns
    each bearing's ``GeometryFit`` at its rounded geometry (``max_iter=0`` re-evaluation, so
    ``K``, ``C``, residuals and identifiability are those of the shipped geometry)."""
    model = model or tc.build()
    loads = loads or journal_loads(model)
    fits = {}
    for name in tc.BEARING_NODES:
        _, _, speed, spin = _site(model, name)
        K, C = table2_target(name, spin)
        first = fit_geometry(
            start_geometry(name),
            speeds=speed,
            load=loads[name],
            K=K,
            C=C,
            spin=spin,
            max_change=MAX_CHANGE,
        )
        # the shipped (rounded) geometry re-evaluated (K, C, residuals); the identifiability is
        # the fit's own (its search box, so a value on the box's edge is flagged)
        at = fit_geometry(
            _rounded(first.geometry),
            speeds=speed,
            load=loads[name],
            K=K,
            C=C,
            spin=spin,
            max_change=MAX_CHANGE,
            max_iter=0,
        )
        fits[name] = at._replace(
            iterations=first.iterations,
            converged=first.converged,
            identifiability=first.identifiability,
        )
    return fits


def fluid_film_model(geometries: dict[str, PlainJournal], loads: dict[str, Any]) -> Model:
    """``turbo_chiller.build()`` with its bearings B1-B4 replaced by fluid-film bearings of
    these geometries under these static loads (N)."""
    base = tc.build()
    films = []
    for name, (shaft, node) in tc.BEARING_NODES.items():
        films.append(FluidFilmBearing(shaft, node, geometry=geometries[name], load=loads[name]))
    system = base.system.replace_components({"bearing": (), "fluid_film_bearing": tuple(films)})
    keep = [a for a in base.assumptions if not a.startswith("Bearing coefficients: Table 2")]
    keep = [a for a in keep if not a.startswith("Bearing cross-coupling signs")]
    keep = [
        a.replace(" The constant bearing coefficients are valid only near rated.", "") for a in keep
    ]
    fitted = "; ".join(
        f"{n}: c = {float(units.m_to_um(g.clearance)):.3f} um, L = "
        f"{float(units.m_to_mm(g.length)):.3f} mm (L/D {float(g.length / g.diameter):.3f}), "
        f"mu = {float(g.viscosity):.5g} Pa s"
        for n, g in geometries.items()
    )
    new = (
        "Bearings B1-B4: plain 360-degree journals (groove at the top; Table 2's large "
        "cross-coupled stiffness of opposite signs and symmetric cross damping are a fixed-"
        "geometry journal's, not a tilting pad's), journal diameters 84, 84, 57, 63.5 mm "
        "(Table 1). Clearance, length and effective viscosity fitted to Table 2 at the rated "
        f"speeds (jaxrotor.examples.turbo_chiller_fluid_film, run offline): {fitted}.",
        "Table 2 read in each shaft's own frame (the shaft spinning from X towards Y: its "
        "cross-coupling signs say so on both shafts); for the counter-rotating driven shaft the "
        "global coefficients are S K S, S = diag(1, -1).",
        "Static journal loads from static_analysis at 3420 rpm with the rated 600 kW through the "
        "mesh (gravity + mesh force), constant over the speed range (the coefficients vary with "
        "speed through the film only).",
        f"Film mesh {N_THETA} x {N_Z} per bearing (coefficients within ~1 % of a 240 x 16 "
        "mesh), Swift-Stieber (Reynolds) cavitation, isoviscous film.",
    )
    return dataclasses.replace(
        base,
        name=NAME,
        system=system,
        description=base.description + " Bearings: plain journals fitted to Table 2.",
        assumptions=(*keep[:6], *new, *keep[6:]),
    )


def fit_record(fits: dict[str, GeometryFit], loads: dict[str, np.ndarray]) -> dict[str, Any]:
    """The fit's results as JSON-ready data (``FIT_PATH``): per bearing the geometry (SI),
    load, speed, target and fitted K, C, residuals and identifiability."""
    model = tc.build()
    out: dict[str, Any] = {
        "coefficients": list(COEFFICIENTS),
        "mesh": [N_THETA, N_Z],
        "start": START,
        "max_change": MAX_CHANGE,
        "power_W": tc.POWER_W,
        "bearings": {},
    }
    for name, f in fits.items():
        shaft, node, speed, spin = _site(model, name)
        K, C = table2_target(name, spin)
        ident = f.identifiability
        out["bearings"][name] = {
            "shaft": shaft,
            "node": node,
            "speed_rad_s": speed,
            "spin": spin,
            "load_N": loads[name].tolist(),
            "geometry": {n: float(getattr(f.geometry, n)) for n in ("diameter", *f.names)},
            "target_K": K.tolist(),
            "target_C": C.tolist(),
            "K": np.asarray(f.K[0]).tolist(),
            "C": np.asarray(f.C[0]).tolist(),
            "relative_residual": np.asarray(f.relative_residual[0]).tolist(),
            "normwise_residual": np.asarray(f.normwise_residual[0]).tolist(),
            "eccentricity": float(f.eccentricity[0]),
            "iterations": int(f.iterations),
            "converged": bool(f.converged),
            "singular_values": np.asarray(ident.singular_values).tolist(),
            "condition_number": float(ident.condition_number),
            "log_std": np.asarray(ident.log_std).tolist(),
            "identifiable": np.asarray(ident.identifiable).tolist(),
            "message": ident.message,
        }
    return out


def load_fit_record(path: Path = FIT_PATH) -> dict[str, Any]:
    """The shipped fit record (``fit_record``'s data)."""
    return json.loads(Path(path).read_text(encoding="utf-8"))


def write(toml_path: Path = TOML_PATH, fit_path: Path = FIT_PATH) -> dict[str, GeometryFit]:
    """Fit (``fit_bearings``) and write the model file and the fit record, each atomically."""
    from ..io import save

    model = tc.build()
    loads = journal_loads(model)
    fits = fit_bearings(model, loads)
    save(fluid_film_model({n: f.geometry for n, f in fits.items()}, loads), toml_path)
    text = json.dumps(fit_record(fits, loads), indent=1) + "\n"
    _atomic.write_text(fit_path, text)
    return fits


def build(*, tabulated: bool = True, n_table: int = N_TABLE) -> Model:
    """The shipped model (``TOML_PATH``, no refit). ``tabulated``: each fluid-film bearing
    replaced by its coefficient table over ``n_table`` speeds spanning the model's speed range
    (linear interpolation; ``tabulate_fluid_film``); ``False``: the in-sweep mode."""
    from ..io import load

    model = load(TOML_PATH)
    if not tabulated:
        return model
    if not (isinstance(n_table, int) and n_table >= 4):
        raise ValueError(
            f"turbo_chiller_fluid_film.build: n_table must be an integer >= 4 (rows of each "
            f"bearing's speed table), got {n_table!r}."
        )
    lo, hi = model.speed_range
    grid = np.linspace(lo, hi, n_table)
    system = tabulate_fluid_film(model.system, grid)
    return dataclasses.replace(model, system=system)


if __name__ == "__main__":  # pragma: no cover
    fitted = write()
    for label, result in fitted.items():
        print(result.table(label))
    print(f"wrote {TOML_PATH} and {FIT_PATH}")
