"""The API 617 report of an ``Api617Results`` (``jaxrotor.design.api617.api617``): a folder with
``summary.json``, ``report.md``, ``report.html`` (figures embedded) and the PNG figures
(``api617_figures``), written atomically like ``jaxrotor run``'s report; and the one-screen
PASS/FAIL table per bearing case that ``jaxrotor api617`` prints (``verdict_table``)."""

from __future__ import annotations

import math
import pathlib
import re
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from .. import units
from .summary import NonFiniteResultError, non_finite
from .write import check_out_dir, write_report_folder

if TYPE_CHECKING:
    from ..design.api617.analysis import Api617Results

RPM = units.rad_s_to_rpm
UM = units.m_to_um


def _f(x: Any) -> Any:
    """A JSON number (None for None; inf as None with the text "inf" elsewhere)."""
    if x is None:
        return None
    x = float(x)
    return None if math.isinf(x) else x


def summary_dict(res: Api617Results) -> dict[str, Any]:
    """The reported numbers as a JSON-ready dict (rpm, um, N/m); raises
    ``NonFiniteResultError`` naming any number that is NaN."""
    spec, m = res.spec, res.model
    ratios = [abs(float(r)) for r in m.system.speed_ratios()]
    out: dict[str, Any] = {
        "model": m.name,
        "description": m.description,
        "operating_range_driver_rpm": [RPM(spec.min_speed), RPM(spec.max_speed)],
        "trip_speed_driver_rpm": RPM(spec.trip_speed),
        "response_up_to_driver_rpm": RPM(spec.response_span * spec.trip_speed),
        "speed_ratios": ratios,
        "machine": spec.machine,
        "bearing_cases": list(spec.case_names),
        "verdicts": {
            c: [{"check": v.check, "passes": v.passes, "detail": v.detail} for v in res.verdicts(c)]
            for c in spec.case_names
        },
        "ucs": {},
        "critical_speeds": [],
        "level1": [],
        "sensitivities": [],
        "notes": list(res.notes),
        "assumptions": list(m.assumptions),
    }
    for (shaft, case), mp in res.maps.items():
        out["ucs"].setdefault(shaft, {})[case] = {
            "pinned_rpm": [RPM(x) for x in mp.pinned],
            "intersections": [
                {
                    "mode": x.mode + 1,
                    "bearing": x.bearing,
                    "coefficient": x.coefficient,
                    "stiffness": x.stiffness,
                    "shaft_rpm": RPM(x.speed),
                }
                for x in mp.intersections
            ],
        }
    for md in res.response.modes:
        out["critical_speeds"].append(
            {
                "case": md.case,
                "shaft": md.shaft,
                "mode": md.mode + 1,
                "undamped_shaft_rpm": RPM(md.shaft_critical_speed),
                "undamped_driver_rpm": RPM(md.critical_speed),
                "forward_share": md.forward_share,
                "unbalance": {
                    "rule": md.placement.rule,
                    "nodes": list(md.placement.nodes),
                    "g_mm": [units.kgm_to_gmm(x) for x in md.placement.magnitudes],
                    "angle_deg": [units.rad_to_deg(x) for x in md.placement.angles],
                    "W_kg": list(md.placement.loads),
                },
                "scale_factor": md.scale_factor,
                "probes": [
                    {
                        "probe": p.probe,
                        "peak_shaft_rpm": None if p.peak_speed is None else RPM(p.peak_speed),
                        "peak_pp_um": None if p.peak is None else UM(p.peak),
                        "af": p.af,
                        "half_power_rpm": None if p.af is None else [RPM(p.lower), RPM(p.upper)],
                        "separation_margin": None
                        if p.margin is None
                        else {
                            "side": p.margin.side,
                            "actual": p.margin.actual,
                            "required": p.margin.required,
                            "passes": p.margin.passes,
                        },
                        "max_pp_operating_um": UM(p.amax),
                        "limit_um": UM(p.limit),
                        "within_limit": p.within_limit,
                    }
                    for p in md.probes
                ],
                "clearances": [
                    {
                        "name": c.name,
                        "peak_pp_um": UM(c.peak),
                        "scaled_um": UM(c.scaled),
                        "allowed_um": UM(c.allowed),
                        "passes": c.passes,
                    }
                    for c in md.clearances
                ],
            }
        )
    for lv in res.level1:
        out["level1"].append(
            {
                "case": lv.case,
                "shaft": lv.shaft,
                "stage_q_A_N_per_m": [float(x) for x in lv.stage_q],
                "Q_A_N_per_m": lv.q_a,
                "log_dec_at_0": lv.log_dec_0,
                "log_dec_at_Q_A": lv.log_dec_a,
                "Q_0_N_per_m": _f(lv.q0),
                "Q_0_over_Q_A": _f(lv.ratio),
                "Q_0_above_grid": bool(math.isinf(lv.q0)),
                "csr": lv.csr,
                "first_critical_rigid_rpm": RPM(lv.first_critical_rigid),
                "level2_required": lv.screening.level2_required,
                "reasons": list(lv.screening.reasons),
            }
        )
    for r in res.ranking:
        out["sensitivities"].append(
            {
                "quantity": r.quantity,
                "parameter": r.parameter,
                "where": r.where,
                "value": r.value,
                "derivative": r.derivative,
                "sensitivity": r.sensitivity,
            }
        )
    bad = non_finite(out, "summary")
    if bad:
        raise NonFiniteResultError(
            f"api617 report of model {m.name!r}: {len(bad)} result(s) are not finite: "
            + "; ".join(bad[:4])
            + ". No report was written."
        )
    return out


def _mark(v: bool | None) -> str:
    return "n/a" if v is None else ("PASS" if v else "FAIL")


def verdict_table(res: Api617Results) -> str:
    """The one-screen PASS/FAIL table: one row per check, one column per bearing case."""
    cases = res.spec.case_names
    rows = {}
    for c in cases:
        for v in res.verdicts(c):
            rows.setdefault(v.check, {})[c] = _mark(v.passes)
    width = max(len(k) for k in rows) if rows else 10
    cols = [max(len(c), 4) for c in cases]
    cells = "  ".join(c.rjust(w) for c, w in zip(cases, cols, strict=True))
    head = "check".ljust(width) + "  " + cells
    lines = [f"{res.model.name}: API 617 lateral analysis", head, "-" * len(head)]
    for check, marks in rows.items():
        lines.append(
            check.ljust(width)
            + "  "
            + "  ".join(marks[c].rjust(w) for c, w in zip(cases, cols, strict=True))
        )
    return "\n".join(lines)


def markdown(res: Api617Results, summary: dict[str, Any], figs: list[str]) -> str:
    """``report.md``."""
    spec, m = res.spec, res.model
    lines = [f"# API 617 lateral analysis: {m.name}", "", m.description, ""]
    lines += [
        "## Inputs",
        "",
        f"- operating range {RPM(spec.min_speed):.0f}-{RPM(spec.max_speed):.0f} rpm (driver), "
        f"trip {RPM(spec.trip_speed):.0f} rpm; response analysed up to "
        f"{spec.response_span:g} x trip; test unbalance {spec.unbalance_multiplier:g} x 6350 W/N",
        f"- bearing cases: {', '.join(spec.case_names)}; {len(spec.stages)} stage(s), "
        f"{len(spec.clearances)} close clearance(s); machine: {spec.machine}",
        f"- {len(m.system.shafts)} shaft(s), {m.system.n_dof} DOFs; components: "
        f"{m.system.component_summary()}",
    ]
    if m.assumptions:
        lines += ["", "### Assumptions", ""] + [f"- {a}" for a in m.assumptions]
    if res.notes:
        lines += ["", "### Notes", ""] + [f"- {n}" for n in res.notes]
    lines += ["", "## PASS / FAIL", ""]
    cases = spec.case_names
    lines += ["| check | " + " | ".join(cases) + " |", "|---" * (len(cases) + 1) + "|"]
    checks = [v.check for v in res.verdicts(cases[0])]
    for i, ch in enumerate(checks):
        lines.append(
            f"| {ch} | " + " | ".join(_mark(res.verdicts(c)[i].passes) for c in cases) + " |"
        )
    lines += [
        "",
        "## Critical speeds, amplification factors and separation margins",
        "",
        "| case | shaft | mode | undamped (shaft rpm) | probe | peak (rpm) | AF | SM actual "
        "| SM required | p-p max in range (um) | A_vl (um) |",
        "|---" * 11 + "|",
    ]
    for c in summary["critical_speeds"]:
        for p in c["probes"]:
            sm = p["separation_margin"]
            lines.append(
                f"| {c['case']} | {c['shaft']} | {c['mode']} | {c['undamped_shaft_rpm']:.0f} | "
                f"{p['probe']} | "
                + (f"{p['peak_shaft_rpm']:.0f}" if p["peak_shaft_rpm"] is not None else "-")
                + " | "
                + (f"{p['af']:.2f}" if p["af"] is not None else "-")
                + " | "
                + (f"{sm['actual']:.1%}" if sm else "-")
                + " | "
                + (f"{sm['required']:.1%}" if sm else "-")
                + f" | {p['max_pp_operating_um']:.3g} | {p['limit_um']:.3g} |"
            )
    if spec.clearances:
        lines += [
            "",
            "## Close clearances (scaled response against 75 % of the clearance)",
            "",
            "| case | mode | clearance | p-p peak (um) | Scc | scaled (um) | allowed (um) | |",
            "|---" * 8 + "|",
        ]
        for c in summary["critical_speeds"]:
            for q in c["clearances"]:
                lines.append(
                    f"| {c['case']} | {c['mode']} | {q['name']} | {q['peak_pp_um']:.3g} | "
                    f"{c['scale_factor']:.3g} | {q['scaled_um']:.3g} | {q['allowed_um']:.3g} | "
                    f"{_mark(q['passes'])} |"
                )
    if res.level1:
        lines += [
            "",
            "## Level I stability",
            "",
            "| case | Q_A (kN/m) | log dec at 0 | log dec at Q_A | Q_0 (kN/m) | Q_0/Q_A | CSR "
            "| Level II |",
            "|---" * 8 + "|",
        ]
        for lv in res.level1:
            q0 = "> grid" if math.isinf(lv.q0) else f"{lv.q0 / 1e3:.4g}"
            ratio = "> grid" if math.isinf(lv.q0) else f"{lv.ratio:.3g}"
            lines.append(
                f"| {lv.case} | {lv.q_a / 1e3:.4g} | {lv.log_dec_0:.4f} | {lv.log_dec_a:.4f} | "
                f"{q0} | {ratio} | {lv.csr:.3f} | "
                f"{'required' if lv.screening.level2_required else 'not required'} |"
            )
    if res.ranking:
        lines += [
            "",
            "## What to change to pass: ranked sensitivities (nominal case)",
            "",
            "S = p df/dp: the change of the quantity when the parameter changes by 100 % "
            "of its value (first order; zero-valued parameters: of a reference value).",
            "",
            "| quantity | parameter | where | S |",
            "|---" * 4 + "|",
        ]
        for r in res.ranking:
            lines.append(f"| {r.quantity} | {r.parameter} | {r.where} | {r.sensitivity:+.4g} |")
    lines += ["", "## Figures", ""] + [f"![{f}]({f}.png)" for f in figs] + [""]
    return "\n".join(lines)


def _safe(name: str) -> str:
    return re.sub(r"[^\w.\- ]", "_", name)


def write_api617_report(
    res: Api617Results,
    out_dir: str | pathlib.Path,
    progress: Callable[[str], None] | None = None,
) -> pathlib.Path:
    """Write the report folder atomically (``jaxrotor.report.write_report``'s rules: the folder
    is checked first, replaced only when it holds a previous report, left as it was on an
    error)."""
    from .. import plot
    from . import api617_figures

    say = progress or (lambda msg: None)
    out = check_out_dir(out_dir)
    summary = summary_dict(res)
    say(f"writing the report to {out}/")
    return write_report_folder(
        out,
        summary,
        figures=lambda: api617_figures.figures(res),
        markdown=lambda names: markdown(res, summary, names),
        close=plot.close,
        dpi=100,
        figure_name=_safe,
    )
