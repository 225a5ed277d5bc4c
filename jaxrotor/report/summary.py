"""The reported numbers of a ``Results`` as a JSON-ready summary (``summary_dict``), and the
check that every one of them is finite (``NonFiniteResultError``)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import units
from .gear_results import gear_summary
from .results import Results


class NonFiniteResultError(ValueError):
    """A result of the analysis is NaN or infinite (an input far outside a physical range, or
    an overflow): no report is written, the message names the quantity."""


def non_finite(tree: Any, where: str) -> list[str]:
    """Paths of the non-finite numbers in a JSON-like tree."""
    if isinstance(tree, dict):
        return [b for k, v in tree.items() for b in non_finite(v, f"{where}.{k}")]
    if isinstance(tree, list | tuple):
        return [b for j, v in enumerate(tree) for b in non_finite(v, f"{where}[{j}]")]
    if isinstance(tree, float) and not math.isfinite(tree):
        return [f"{where} = {tree}"]
    return []


def _raise_non_finite(res: Results, bad: list[str]) -> None:
    raise NonFiniteResultError(
        f"report of model {res.model.name!r}: {len(bad)} result(s) are not finite numbers: "
        + "; ".join(bad[:4])
        + ("; ..." if len(bad) > 4 else "")
        + ". The analysis overflowed or divided by zero: an input is far outside a physical "
        "range; check the magnitudes and units of the model. No report was written."
    )


def check_finite_arrays(res: Results) -> None:
    """Raise ``NonFiniteResultError`` naming the probes whose response curves hold a NaN or an
    infinity (the curves are not in the summary, only in the CSV and the figures)."""
    bad = []
    for label, d in (("p-p coupled", res.pp), ("p-p uncoupled", res.pp_uncoupled)):
        for name, v in d.items():
            if not np.all(np.isfinite(v)):
                bad.append(f"{label} at probe {name!r}")
    for name, v in res.pp_harmonic.items():
        if not np.all(np.isfinite(v)):
            bad.append(f"p-p of each harmonic at probe {name!r}")
    g = res.gears
    if g is not None:
        for label, d in (
            ("dynamic mesh force of mesh", g.mesh_force_harmonics),
            ("contact margin of mesh", g.contact_margin),
            ("bearing force of", g.bearing_force),
            ("p-p with the gear excitations at probe", g.pp),
        ):
            bad += [f"{label} {k!r}" for k, v in d.items() if not np.all(np.isfinite(v))]
    if bad:
        _raise_non_finite(res, bad)


def summary_dict(res: Results) -> dict[str, Any]:
    """The reported numbers of ``res`` as a JSON-ready dict (``summary.json``: micrometres and
    rpm); raises ``NonFiniteResultError`` naming every number that is NaN or infinite."""
    um, rpm = units.m_to_um, units.rad_s_to_rpm
    m = res.model
    probes = {}
    for p in m.probes:
        i = int(np.argmax(res.pp[p.name]))
        rv = {
            k: (float(um(v)) if isinstance(v, float) else v) for k, v in res.rated[p.name].items()
        }
        for k in list(rv):
            if k.startswith("sampled_max_radius"):
                rv[k + "_um"] = {n: float(um(x)) for n, x in rv.pop(k).items()}
            elif k.endswith("radius"):
                rv[k + "_um"] = rv.pop(k)
        probes[p.name] = {
            "shaft": p.shaft,
            "node": p.node,
            "max_peak_to_peak_um": float(um(res.pp[p.name][i])),
            "at_driver_rpm": float(rpm(res.speeds[i])),
            "max_peak_to_peak_uncoupled_um": float(um(res.pp_uncoupled[p.name].max())),
            "rated": rv,
        }
    out = {
        "model": m.name,
        "description": m.description,
        "speed_range_rpm": [float(rpm(res.speeds[0])), float(rpm(res.speeds[-1]))],
        "n_speeds": int(res.speeds.size),
        "solver": res.solver,
        "rated_driver_rpm": float(
            rpm(m.rated_speed if m.rated_speed is not None else res.speeds[-1])
        ),
        "speed_ratios": res.ratios.tolist(),
        "torsional_natural_frequencies_cpm": {
            k: [units.hz_to_cpm(f) for f in v] for k, v in res.torsional_hz.items()
        },
        "critical_speeds": [
            {
                "driver_rpm": float(rpm(c.speed)),
                "shaft": c.shaft,
                "whirl": c.whirl,
                "torsional_share": c.torsional_share,
            }
            for c in res.criticals
        ],
        "probes": probes,
        "assumptions": list(m.assumptions),
    }
    if res.gears is not None:
        out["gear_excitations"] = gear_summary(res.gears)
    bad = non_finite(out, "summary")
    if bad:
        _raise_non_finite(res, bad)
    return out
