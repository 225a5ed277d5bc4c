"""Tests for jaxrotor.design.sensitivity: names, classification of zero-valued parameters and
angles,
normalised sensitivities vs finite differences of ln(peak), ranking, the report and the plot.

Uses the model, grid and probes of test_objectives, so the compiled gradient is shared.

Tolerances: ``sens.peaks`` and ``sens.derivatives`` are the compiled gradient's own outputs,
reshaped and scaled (at most three roundings: 1e-14); the normalised sensitivities are checked
against central differences of the peaks in a relative step of the parameter
(helpers.assert_matches_central_difference): d ln peak / d ln p = (d peak / dt) / peak for
p (1 + t). Near a resonance the peak changes on the relative scale L = 0.02 of a parameter
(the resonance's half width, zeta ~ 0.02), and the refined peak is evaluated to a relative
1e-12 (its solves' error estimates, ~1e-13, and the refinement's stopping rule); the error
bound of the optimal step, in units of |peak| / L, divided by the peak, is the tolerance, plus
the refine gradient's own error: it is evaluated at the peak speed found to ~sqrt(eps) of the
peak width, not at the exact maximiser (jaxrotor.design.objectives), so it is allowed 1e-5 relative
(the step-independent difference is 4e-6 relative for disks[0].mass: more than the ~1e-7 the
objectives docstring states).
"""

from __future__ import annotations

import json

import jax
import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from helpers import assert_matches_central_difference  # noqa: E402
from test_objectives import (  # noqa: E402
    PROBES,
    SPEEDS,
    geared_model,
    gradient,
    perturbed,
    value,
)

from jaxrotor.design import sensitivity as se  # noqa: E402
from jaxrotor.model.case import Model, Probe  # noqa: E402

LABELS = ("driver disk", "pinion tip", "pinion bearing")


def _sens():
    system, unbalances = geared_model()
    return se.sensitivities(
        system,
        unbalances,
        SPEEDS,
        PROBES,
        labels=LABELS,
        reference_scales={"gears[*].damping": 2e3},
    )


def test_parameter_names_and_kinds():
    system, unbalances = geared_model()
    params = {p.name: p for p in se.parameters(system, unbalances)}
    n_leaves = sum(np.size(x) for x in jax.tree_util.tree_leaves((system, unbalances)))
    assert len(params) == n_leaves
    p = params["bearings[2].kxx[1]"]
    assert p.kind == "log" and p.value == 1e7 + 2e3 * 500 and p.where == "Bearing pinion node 0"
    assert params["shafts[0].outer_diameters[5]"].value == 0.05
    assert params["shafts[1].material.E"].where == "Shaft pinion"
    assert params["gears[0].stiffness"].where.startswith("Gear mesh driver node 5 -> pinion")
    # zero-valued: a reference from the same bearing's stiffnesses / the table's speeds
    kxy = params["bearings[1].kxy"]
    assert kxy.kind == "reference" and kxy.scale == 3.5e7
    assert params["bearings[2].speeds[0]"].kind == "reference"
    assert params["bearings[2].speeds[0]"].scale == 1500.0
    assert params["shafts[0].inner_diameters[2]"].kind == "skipped"
    # angles are per radian, whatever their value
    for name in ("unbalances[1].angle", "gears[0].pressure_angle", "gears[0].center_angle"):
        assert params[name].kind == "angle" and params[name].scale == 1.0
    # user reference scales for zero-valued entries, glob with literal brackets
    ref = {
        p.name: p
        for p in se.parameters(
            system, unbalances, reference_scales={"shafts[*].inner_diameters[*]": 0.01}
        )
    }
    assert ref["shafts[1].inner_diameters[3]"].kind == "reference"
    assert ref["shafts[1].inner_diameters[3]"].scale == 0.01


def test_normalised_sensitivities_match_finite_differences_of_log_peak():
    sens = _sens()
    system, unbalances = geared_model()
    g = gradient("refine")
    np.testing.assert_allclose(sens.peaks, g.value, rtol=1e-14)
    flat = se.flatten((g.system, g.unbalances), sens.parameters, batch_dims=1)
    np.testing.assert_allclose(sens.derivatives, flat, rtol=1e-14)
    scale = np.array([p.scale for p in sens.parameters])
    np.testing.assert_allclose(sens.normalised, flat * scale / sens.peaks[:, None], rtol=1e-14)
    names = [p.name for p in sens.parameters]
    leaves = jax.tree_util.tree_leaves((system, unbalances))
    for name in ("gears[0].stiffness", "disks[0].mass", "bearings[2].kyy[1]"):
        p = sens.parameters[names.index(name)]
        d = [np.zeros(np.shape(x)) for x in leaves]
        d[p.leaf][p.index] = p.value  # p (1 + t)

        def peaks(t, d=d):
            return value(perturbed((system, unbalances), d, float(t)), "refine")

        assert_matches_central_difference(
            sens.normalised[:, names.index(name)] * sens.peaks,
            peaks,
            0.0,
            [1.0],
            scale=0.02,
            noise=1e-12,
            label=name,
            derivative_rtol=1e-5,
        )


def test_ranking_table_filter_and_skipped():
    sens = _sens()
    rows = sens.ranked("pinion tip")
    s = [abs(r["sensitivity"]) for r in rows]
    assert s == sorted(s, reverse=True)
    assert all(r["kind"] != "skipped" for r in rows)
    assert "shafts[0].inner_diameters[0..5]" in sens.skipped()
    mesh = next(r for r in rows if r["parameter"] == "gears[0].damping")
    assert mesh["kind"] == "log"  # non-zero here: the reference only applies to zeros
    text = sens.table(1, top=5)
    assert "pinion tip" in text and rows[0]["parameter"] in text
    assert len(text.splitlines()) == 2 + 5
    system, unbalances = geared_model()
    only = se.sensitivities(
        system, unbalances, SPEEDS, PROBES, include=["bearings[*].k??", "bearings[*].k??[*]"]
    )
    assert {p.name.split(".")[0] for p in only.parameters} == {f"bearings[{i}]" for i in range(4)}
    assert len(only.parameters) == 3 * 4 + 4 * 3  # 3 constant bearings + a 3-row table
    with pytest.raises(ValueError, match="not one of"):
        sens.ranked("nowhere")


def test_report_is_plain_data_and_formats():
    system, unbalances = geared_model()
    model = Model(
        "geared",
        system,
        unbalances,
        probes=[Probe(n, s, k) for n, (s, k) in zip(LABELS, PROBES, strict=True)],
        speed_range=(float(SPEEDS[0]), float(SPEEDS[-1])),
    )
    report = se.sensitivity_report(model, n_speeds=len(SPEEDS), top=4)
    json.dumps(report)
    assert [p["probe"] for p in report["probes"]] == list(LABELS)
    first = report["probes"][0]
    np.testing.assert_allclose(
        first["peak_um_pp"], 2e6 * float(gradient("refine").value[0]), rtol=1e-12
    )
    assert len(first["top"]) == 4 and first["top"][0]["rank"] == 1
    text = se.format_report(report)
    assert "driver disk" in text and "Skipped" in text
    # a named subset (here all three, by name) keeps the compiled gradient of the probe set
    sub = se.sensitivity_report(model, probes=list(LABELS), n_speeds=len(SPEEDS), top=2)
    assert [len(p["top"]) for p in sub["probes"]] == [2, 2, 2]
    with pytest.raises(ValueError, match="no probe named"):
        se.sensitivity_report(model, probes=["nowhere"])
    with pytest.raises(ValueError, match="no probes"):
        se.sensitivity_report(Model("bare", system, unbalances, speed_range=(220.0, 300.0)))
    with pytest.raises(ValueError, match="n_speeds"):
        se.sensitivity_report(model, n_speeds=2)


def test_plot():
    import matplotlib.pyplot as plt

    ax = se.plot_sensitivities(_sens(), "pinion bearing", top=6)
    assert len(ax.patches) == 6
    plt.close(ax.figure)
