"""The pages of a report: ``report.md`` (``markdown``) and the self-contained ``report.html``
made from it (``html_page``, figures embedded)."""

from __future__ import annotations

import math
import pathlib
from typing import Any

from .. import units
from .gear_results import gear_markdown
from .results import SAMPLES_PER_REV, Results


def _percent_error(value: float, reference: float) -> str:
    """``100 (value - reference) / reference`` to 4 decimals; "n/a" for a zero reference (no
    response at the probe: e.g. every unbalance zero), where no relative error exists."""
    if reference == 0 or not math.isfinite(reference):
        return "n/a"
    return f"{100 * (value - reference) / reference:.4f}"


def _table3(res: Results) -> list[list[str]]:
    rows = []
    for p in res.model.probes:
        rv = res.rated[p.name]
        if "eq26_max_radius" not in rv:
            continue
        ex, e26 = rv["exact_max_radius"], rv["eq26_max_radius"]
        row = [p.name, f"{units.m_to_um(2 * ex):.4f}", _percent_error(e26, ex)]
        for key in ("one_revolution", "full_period"):
            s = rv[f"sampled_max_radius_{key}"]
            row += [_percent_error(e26, s[str(n)]) for n in SAMPLES_PER_REV]
        rows.append(row)
    return rows


def markdown(res: Results, summary: dict[str, Any], figs: list[str]) -> str:
    m = res.model
    rpm = units.rad_s_to_rpm
    shafts = m.system.shafts
    lines = [f"# jaxrotor report: {m.name}", "", m.description, "", "## Model", ""]
    lines.append(
        f"- {len(shafts)} shafts, {m.system.n_dof} DOFs; speed ratios "
        + ", ".join(f"{s.name} {r:+.6f}" for s, r in zip(shafts, res.ratios, strict=True))
    )
    lines.append(f"- components: {m.system.component_summary()}")
    lines.append(
        f"- speed range {rpm(res.speeds[0]):.0f}-{rpm(res.speeds[-1]):.0f} rpm "
        f"(driver), {res.speeds.size} speeds; rated {summary['rated_driver_rpm']:.0f} rpm; "
        f"solver {res.solver} (`jaxrotor.analysis.harmonic.choose_solver`)"
    )
    lines.append(
        "- unbalances: "
        + "; ".join(
            f"{units.kgm_to_gmm(float(u.magnitude)):.4g} g mm at {u.shaft} node {u.node}, "
            f"{units.rad_to_deg(float(u.angle)):.1f} deg"
            for u in m.unbalances
        )
    )
    if m.assumptions:
        lines += ["", "### Assumptions", ""] + [f"- {a}" for a in m.assumptions]
    lines += ["", "## Torsional natural frequencies", ""]
    for k, v in summary["torsional_natural_frequencies_cpm"].items():
        lines.append(f"- {k.replace('_', ' ')}: " + ", ".join(f"{x:.0f} cpm" for x in v))
    lines += [
        "",
        "## Peak responses over the speed range",
        "",
        "| probe | max p-p coupled (µm) | at driver rpm | max p-p uncoupled (µm) |",
        "|---|---|---|---|",
    ]
    for name, pr in summary["probes"].items():
        lines.append(
            f"| {name} | {pr['max_peak_to_peak_um']:.4f} | {pr['at_driver_rpm']:.0f} | "
            f"{pr['max_peak_to_peak_uncoupled_um']:.4f} |"
        )
    t3 = _table3(res)
    if t3:
        n = res.period_revolutions
        lines += [
            "",
            f"## Eq. (26) against the exact maximum and time sampling at "
            f"{summary['rated_driver_rpm']:.0f} rpm (seed Table 3)",
            "",
            "Errors in percent, (Eq. 26 - reference) / reference. The sampled reference "
            "follows the real trajectory at 10/100/1000 samples per driver revolution, "
            f"over 1 revolution and over the full period of the speed ratio ({n} "
            "revolutions).",
            "",
            "| probe | exact p-p (µm) | vs exact | 1 rev: 10 | 100 | 1000 | "
            f"{n} revs: 10 | 100 | 1000 |",
            "|---" * 9 + "|",
        ]
        lines += ["| " + " | ".join(r) + " |" for r in t3]
        lines += [
            "",
            "Eq. (26) is an upper bound on the true maximum radius "
            "(= sqrt(s1(A)^2 + s1(B)^2 + 2 s1(A^T B))): its error against the exact "
            "value is never negative, and it is zero only where one harmonic dominates "
            "or both are circular. Time sampling converges to the exact value from "
            "below as samples and revolutions grow, so the paper's percentages measure "
            "the sampling deficit plus the Eq. (26) overshoot; where both harmonics are "
            "comparable the overshoot stays as a floor, as in the paper's "
            "pinion-side bearing row.",
        ]
    if res.gears is not None:
        lines += gear_markdown(res.gears)
    lines += ["", "## Figures", ""] + [f"![{f}]({f}.png)" for f in figs]
    lines.append("")
    return "\n".join(lines)


def html_page(md: str, out: pathlib.Path, figs: list[str]) -> str:
    """A self-contained HTML page from the Markdown subset written above (figures embedded)."""
    import base64
    import html

    body, in_table, in_list = [], False, False
    for line in md.splitlines():
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            if all(set(c) <= {"-"} for c in cells):
                continue
            if not in_table:
                body.append("<table>")
                in_table = True
                body.append("<tr>" + "".join(f"<th>{html.escape(c)}</th>" for c in cells) + "</tr>")
            else:
                body.append("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in cells) + "</tr>")
            continue
        if in_table:
            body.append("</table>")
            in_table = False
        if line.startswith("- "):
            if not in_list:
                body.append("<ul>")
                in_list = True
            body.append(f"<li>{html.escape(line[2:])}</li>")
            continue
        if in_list:
            body.append("</ul>")
            in_list = False
        if line.startswith("!["):
            name = line[line.index("(") + 1 : line.index(")")]
            data = base64.b64encode((out / name).read_bytes()).decode()
            body.append(
                f'<figure><img src="data:image/png;base64,{data}" alt="{name}">'
                f"<figcaption>{html.escape(name)}</figcaption></figure>"
            )
        elif line.startswith("#"):
            level = len(line) - len(line.lstrip("#"))
            body.append(f"<h{level}>{html.escape(line.lstrip('#').strip())}</h{level}>")
        elif line.strip():
            body.append(f"<p>{html.escape(line)}</p>")
    if in_table:
        body.append("</table>")
    if in_list:
        body.append("</ul>")
    style = (
        "body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4}"
        "table{border-collapse:collapse}td,th{border:1px solid #aaa;padding:2px 6px;"
        "text-align:right}img{max-width:100%}"
    )
    return (
        f"<!doctype html><html><head><meta charset='utf-8'><title>jaxrotor report</title>"
        f"<style>{style}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n"
    )
