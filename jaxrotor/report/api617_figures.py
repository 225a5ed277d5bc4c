"""The figures of an API 617 report (matplotlib, imported only here): the UCS map with the
bearing curves and the mode shapes at the intersections, the Campbell diagram of the followed
lateral modes with the operating range and the separation margins, a Bode plot per probe with
the amplification-factor markers, and Level I (log decrement against cross-coupling with
``Q_A``, ``Q_0``; the CSR chart)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .. import units
from ..design import standards
from ..plot import axis_margins, lazy_pyplot

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..design.api617.analysis import Api617Results

RPM = units.rad_s_to_rpm


def ucs_figure(maps: dict, shaft: str, cases: tuple[str, ...]) -> Figure:
    """The UCS map of ``shaft`` (each case's bearing curves and intersections) and the mode
    shapes at the nominal case's intersections."""
    plt = lazy_pyplot()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4.6), width_ratios=(3, 2))
    m0 = maps[(shaft, cases[0])]
    for j in range(m0.frequencies.shape[1]):
        ax.loglog(
            m0.stiffness,
            RPM(m0.frequencies[:, j]),
            "k-",
            lw=1.2,
            label="critical speeds" if j == 0 else None,
        )
    styles = ["-", "--", ":", "-."]
    for ci, case in enumerate(cases):
        m = maps[(shaft, case)]
        for c in m.curves:
            ax.loglog(
                c.stiffness,
                RPM(c.speeds),
                styles[ci % 4],
                lw=1,
                label=f"{case}: bearing {c.bearing} {c.coefficient}",
            )
        for x in m.intersections:
            ax.plot(x.stiffness, RPM(x.speed), "o", ms=5, mfc="none")
    ax.set_xlabel("support stiffness (N/m)")
    ax.set_ylabel(f"{shaft} speed (rpm)")
    ax.set_title(f"Undamped critical speed map, {shaft}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    shown = set()
    for x in m0.intersections:
        if x.mode in shown:
            continue
        shown.add(x.mode)
        ax2.plot(x.positions, x.shape, label=f"mode {x.mode + 1}: {RPM(x.speed):.0f} rpm")
    for n in m0.support_nodes:
        ax2.axvline(
            m0.intersections[0].positions[n] if m0.intersections else 0, color="0.6", lw=0.8
        )
    ax2.set_xlabel("axial position (m)")
    ax2.set_ylabel("deflection (normalised)")
    ax2.set_title(f"mode shapes at the intersections ({cases[0]})")
    ax2.grid(True, alpha=0.3)
    if shown:
        ax2.legend(fontsize=7)
    axis_margins(fig, left=0.8, right=0.2, wspace=0.25)
    return fig


def campbell_figure(res: Api617Results, shaft: str) -> Figure:
    """The followed lateral modes of ``shaft`` against the driver speed, every case, with the
    shaft's 1x line, the operating range, the trip speed and each critical speed's required
    separation margin."""
    plt = lazy_pyplot()
    spec = res.spec
    tr = res.response.tracks[shaft]
    fig, ax = plt.subplots(figsize=(8, 5))
    styles = ["-", "--", ":", "-."]
    x = RPM(tr.speeds)
    for ci, case in enumerate(spec.case_names):
        for j in range(tr.frequencies.shape[1]):
            if tr.valid[ci, j]:
                ax.plot(
                    x,
                    RPM(tr.frequencies[ci, j]),
                    styles[ci % 4],
                    color=f"C{ci}",
                    lw=1,
                    label=case if j == 0 else None,
                )
    ax.plot(x, tr.ratio * x, "k-", lw=1.2, label=f"1x {shaft}")
    ax.axvspan(
        RPM(spec.min_speed), RPM(spec.max_speed), color="g", alpha=0.12, label="operating range"
    )
    ax.axvline(RPM(spec.trip_speed), color="r", lw=1, label="trip")
    for m in res.response.modes:
        if m.shaft != shaft:
            continue
        sm = [p.margin for p in m.probes if p.margin is not None]
        req = max((s.required for s in sm), default=0.0)
        nc = RPM(m.critical_speed)
        if req > 0:
            ax.axvspan(nc * (1 - req), nc * (1 + req), color="orange", alpha=0.08)
        ax.plot(nc, tr.ratio * nc, "kx")
    ax.set_xlabel("driver speed (rpm)")
    ax.set_ylabel("natural frequency (cpm)")
    ax.set_title(f"Campbell diagram, lateral modes of {shaft} (undamped)")
    ax.set_ylim(0, RPM(tr.ratio * tr.speeds[-1]) * 1.2)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    axis_margins(fig)
    return fig


def bode_figure(res: Api617Results, probe_index: int) -> Figure:
    """The p-p response at one probe to each mode's test unbalance (every case) against its
    shaft's speed, with the AF markers (peak, half-power points), the vibration limit and the
    operating range."""
    plt = lazy_pyplot()
    resp, spec = res.response, res.spec
    probe = resp.probes[probe_index]
    ratio = abs(
        float(
            np.asarray(res.model.system.speed_ratios())[res.model.system.shaft_index(probe.shaft)]
        )
    )
    fig, ax = plt.subplots(figsize=(8, 5))
    x = RPM(resp.speeds * ratio)
    styles = ["-", "--", ":", "-."]
    limit = None
    for m in resp.modes:
        if m.shaft != probe.shaft:
            continue
        k = spec.case_names.index(m.case)
        y = units.m_to_um(resp.amplitudes[k, m.set_index, :, probe_index])
        ax.plot(
            x,
            y,
            styles[k % 4],
            color=f"C{m.mode}",
            lw=1,
            label=f"{m.case}, mode {m.mode + 1} unbalance",
        )
        for p in m.probes:
            if p.probe != probe.name:
                continue
            limit = p.limit
            if p.af is not None:
                ax.plot(RPM(p.peak_speed), units.m_to_um(p.peak), "v", color=f"C{m.mode}")
                half = units.m_to_um(p.peak) / np.sqrt(2)
                ax.plot(
                    [RPM(p.lower), RPM(p.upper)], [half, half], "|-", color=f"C{m.mode}", lw=0.8
                )
                ax.annotate(
                    f"AF {p.af:.1f}",
                    (RPM(p.peak_speed), units.m_to_um(p.peak)),
                    fontsize=7,
                    xytext=(3, 3),
                    textcoords="offset points",
                )
    if limit is not None:
        ax.axhline(units.m_to_um(limit), color="r", lw=1, ls="-.", label="A_vl")
    ax.axvspan(
        RPM(spec.min_speed * ratio),
        RPM(spec.max_speed * ratio),
        color="g",
        alpha=0.12,
        label="operating range",
    )
    ax.set_xlabel(f"{probe.shaft} speed (rpm)")
    ax.set_ylabel("p-p amplitude (um)")
    ax.set_title(f"Unbalance response at {probe.name} (API test unbalance per mode)")
    if np.any(ax.get_lines()[0].get_ydata() > 0) if ax.get_lines() else False:
        ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    axis_margins(fig)
    return fig


def level1_figure(res: Api617Results) -> Figure:
    """Log decrement of the first forward mode against the applied cross-coupling (every
    case) with Q_A, Q_0 and the 0.1 limit; the CSR chart."""
    plt = lazy_pyplot()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4.6))
    for ci, lv in enumerate(res.level1):
        ax.plot(lv.q / 1e3, lv.log_dec, "-", color=f"C{ci}", label=lv.case)
        ax.plot(lv.q_a / 1e3, lv.log_dec_a, "o", color=f"C{ci}")
        if np.isfinite(lv.q0):
            ax.plot(lv.q0 / 1e3, 0.0, "s", color=f"C{ci}")
    if res.level1:
        lv = res.level1[0]
        ax.axvline(lv.q_a / 1e3, color="0.4", lw=0.8, ls="--")
        ax.annotate("Q_A", (lv.q_a / 1e3, ax.get_ylim()[1]), fontsize=8, va="top")
    ax.axhline(standards.API_LEVEL1_LOG_DEC, color="r", lw=1, ls="-.", label="0.1")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("applied cross-coupling Q (kN/m)")
    ax.set_ylabel("log decrement, first forward mode")
    ax.set_title("Level I stability (squares: Q_0)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    rho = np.linspace(0.0, 100.0, 401)
    ax2.plot(rho, standards.csr_boundary(rho), "k-", label="region A / B")
    for ci, lv in enumerate(res.level1):
        if res.spec.mean_gas_density is not None:
            ax2.plot(res.spec.mean_gas_density, lv.csr, "o", color=f"C{ci}", label=lv.case)
    ax2.set_xlabel("average gas density (kg/m^3)")
    ax2.set_ylabel("critical speed ratio MCS / N1 (rigid)")
    ax2.set_title("CSR chart")
    ax2.set_ylim(0, 4)
    ax2.grid(True, alpha=0.3)
    ax2.legend(fontsize=7)
    axis_margins(fig, wspace=0.25)
    return fig


def figures(res: Api617Results) -> dict[str, Figure]:
    """Every figure of the report, by file name (without ``.png``)."""
    out = {}
    shafts = sorted({s for s, _ in res.maps}, key=[s.name for s in res.model.system.shafts].index)
    for s in shafts:
        out[f"ucs_{s}"] = ucs_figure(res.maps, s, res.spec.case_names)
        if s in res.response.tracks:
            out[f"campbell_{s}"] = campbell_figure(res, s)
    for i, p in enumerate(res.response.probes):
        if any(m.shaft == p.shaft for m in res.response.modes):
            out[f"bode_{p.name}"] = bode_figure(res, i)
    if res.level1:
        out["level1"] = level1_figure(res)
    return out
