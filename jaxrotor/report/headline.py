"""The few numbers an engineer looks at first, as a short text table (``headline``)."""

from __future__ import annotations

from typing import Any

from .gear_results import gear_headline
from .results import Results
from .summary import summary_dict


def headline(res: Results, summary: dict[str, Any] | None = None) -> str:
    """The few numbers an engineer looks at first, as a short aligned text table (what
    ``jaxrotor run`` and ``demo`` print before the report path): the model, the first
    torsional natural frequencies, the critical speeds in the range, with gear excitations one
    line per excited mesh (the largest dynamic mesh force and dynamic factor) and per
    mesh-stiffness variation (listed), and per probe the peak p-p
    response with the speed where it occurs and the radii at the rated speed."""
    summary = summary or summary_dict(res)
    m = res.model
    lo, hi = summary["speed_range_rpm"]
    lines = [
        f"{m.name}: {len(m.system.shafts)} shaft(s), {m.system.n_dof} DOFs; "
        f"{summary['n_speeds']} speeds {lo:.0f}-{hi:.0f} rpm (driver), rated "
        f"{summary['rated_driver_rpm']:.0f} rpm; solver {summary['solver']}"
    ]
    tors = summary["torsional_natural_frequencies_cpm"]
    for key, label in (("coupled", "coupled, undamped"), ("torsion_only", "torsion only")):
        vals = tors.get(key) or []
        if vals:
            lines.append(
                f"torsional natural frequencies ({label}): "
                + ", ".join(f"{v:.0f}" for v in vals[:3])
                + " cpm"
            )
    crit = summary["critical_speeds"]
    if crit:
        shown = ", ".join(
            f"{c['driver_rpm']:.0f} ({c['shaft']}, "
            f"{ {1: 'fwd', -1: 'bwd', 0: 'tors'}.get(c['whirl'], '?') })"
            for c in crit[:6]
        )
        more = f" (+{len(crit) - 6} more)" if len(crit) > 6 else ""
        lines.append(f"undamped critical speeds (driver rpm): {shown}{more}")
    else:
        lines.append("undamped critical speeds: none in the speed range")
    if res.gears is not None:
        lines += gear_headline(res.gears)
    probes = summary["probes"]
    if not probes:
        lines.append("no probes in the model: no response table")
        return "\n".join(lines)
    cols = ["probe", "max p-p [um]", "at rpm", "rated r_max [um]", "r_min [um]", "Eq.26 [um]"]
    rows = []
    for name, pr in probes.items():
        rv = pr["rated"]

        def um(key, rv=rv):
            v = rv.get(key)
            return "-" if v is None else f"{v:.4g}"

        rows.append(
            [
                name,
                f"{pr['max_peak_to_peak_um']:.4g}",
                f"{pr['at_driver_rpm']:.0f}",
                um("exact_max_radius_um"),
                um("exact_min_radius_um"),
                um("eq26_max_radius_um"),
            ]
        )
    width = [max(len(r[i]) for r in [cols, *rows]) for i in range(len(cols))]
    fmt = lambda r: "  ".join(  # noqa: E731
        (c.ljust(w) if i == 0 else c.rjust(w))
        for i, (c, w) in enumerate(zip(r, width, strict=True))
    )
    lines += ["", fmt(cols), *(fmt(r) for r in rows)]
    return "\n".join(lines)
