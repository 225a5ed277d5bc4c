"""Figures (matplotlib, imported lazily: ``import jaxrotor`` does not load matplotlib).

Engineering units on the axes: driver speed in rpm, amplitudes in µm peak-to-peak, frequencies
in cpm. Each function returns a ``matplotlib.figure.Figure``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from . import units

if TYPE_CHECKING:
    from collections.abc import Sequence
    from types import ModuleType

    from matplotlib.figure import Figure

    from .analysis.modal import Campbell, CriticalSpeed
    from .report import Results


def lazy_pyplot() -> ModuleType:
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
        try:
            matplotlib.use("Agg")
        except Exception:  # pragma: no cover - an interactive backend already in use
            pass
    import matplotlib.pyplot as plt

    return plt


def close(fig: Figure) -> None:
    """Release a figure made here (``matplotlib.pyplot.close``)."""
    lazy_pyplot().close(fig)


def axis_margins(
    fig: Figure,
    left: float = 0.85,
    right: float = 0.2,
    bottom: float = 0.6,
    top: float = 0.4,
    wspace: float | None = None,
    hspace: float | None = None,
) -> None:
    """Fixed margins (inches) around the axes, instead of ``tight_layout``: that measures every
    text's extent and leaves a layout engine on the figure, which makes ``savefig`` draw it
    twice; together about half the time of writing a report's figures."""
    w, h = fig.get_size_inches()
    fig.subplots_adjust(
        left=left / w,
        right=1 - right / w,
        bottom=bottom / h,
        top=1 - top / h,
        wspace=wspace,
        hspace=hspace,
    )


def _yscale(ax) -> str:
    """ "log" when the plotted data has positive values, else "linear" (a model whose unbalances
    are all zero has a response of exactly zero, which a log axis cannot show)."""
    ys = [np.asarray(line.get_ydata(), dtype=float) for line in ax.get_lines()]
    return "log" if any(np.any(y > 0) for y in ys) else "linear"


def response_curves(res: Results, shaft: str) -> Figure:
    """p-p response against driver speed at the probes of one shaft, coupled vs uncoupled."""
    plt = lazy_pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    rpm = units.rad_s_to_rpm(res.speeds)
    for i, p in enumerate(p for p in res.model.probes if p.shaft == shaft):
        col = f"C{i}"
        ax.plot(rpm, units.m_to_um(res.pp[p.name]), color=col, label=f"{p.name} (coupled)")
        ax.plot(
            rpm,
            units.m_to_um(res.pp_uncoupled[p.name]),
            color=col,
            ls="--",
            lw=1,
            label=f"{p.name} (uncoupled)",
        )
    ax.set(
        xlabel="driver speed (rpm)",
        ylabel="peak-to-peak (µm)",
        yscale=_yscale(ax),
        title=f"Unbalance response, shaft '{shaft}': coupled vs uncoupled",
    )
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    axis_margins(fig)
    return fig


def cross_response(res: Results) -> Figure:
    """Each probe's response to the unbalances of the OTHER shafts alone, with the torsional
    resonances marked where the other shaft's running frequency meets them (seed Fig. 8)."""
    plt = lazy_pyplot()
    shafts = [s.name for s in res.model.system.shafts]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    rpm = units.rad_s_to_rpm(res.speeds)
    i = 0
    for p in res.model.probes:
        own = shafts.index(p.shaft)
        for k, name in enumerate(shafts):
            if k == own:
                continue
            ax.plot(
                rpm,
                units.m_to_um(res.pp_harmonic[p.name][:, k]),
                color=f"C{i % 10}",
                label=f"{p.name} <- '{name}' unbalance",
            )
            i += 1
    for k, name in enumerate(shafts):
        for f in res.torsional_hz.get("damped_at_rated", [])[:2]:
            x = 60.0 * f / abs(res.ratios[k])
            if rpm[0] <= x <= rpm[-1]:
                ax.axvline(x, color="k", ls=":", lw=1)
                ax.annotate(
                    f"torsional {units.hz_to_cpm(f):.0f} cpm\n('{name}' 1x)",
                    (x, 1.0),
                    xycoords=("data", "axes fraction"),
                    va="top",
                    fontsize=7,
                )
    ax.set(
        xlabel="driver speed (rpm)",
        ylabel="peak-to-peak (µm)",
        yscale=_yscale(ax),
        title="Cross-shaft response: each probe excited by the other shafts' unbalances",
    )
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    axis_margins(fig)
    return fig


def orbit_panels(n: int) -> tuple[Figure, Any]:
    """A figure of ``n`` square orbit panels, at most 4 a row (``axes``: 2-D array)."""
    plt = lazy_pyplot()
    ncol = min(4, n)
    nrow = int(np.ceil(n / ncol))
    return plt.subplots(nrow, ncol, figsize=(3.2 * ncol, 3.2 * nrow), squeeze=False)


def style_orbit_panels(axes: Any, names: Sequence[str]) -> None:
    """Equal axes, titles ``names`` and µm labels on the first panels, the rest blank; the
    legend on the first."""
    for ax, name in zip(axes.flat, names, strict=False):
        ax.set_aspect("equal")
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("horizontal (µm)", fontsize=7)
        ax.set_ylabel("vertical (µm)", fontsize=7)
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[len(names) :]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=6)


def orbit_grid(
    res: Results, n_revolutions: int | None = None, samples_per_rev: int = 200
) -> Figure:
    """Orbits at the rated speed with the exact r_max circle and the Eq. (26) circle."""
    probes = res.model.probes
    if not probes:
        raise ValueError("orbit_grid: the model has no probes; add a probe to plot orbits.")
    fig, axes = orbit_panels(len(probes))
    ratio = abs(res.ratios[1] / res.ratios[0]) if len(res.ratios) > 1 else 1.0
    revs = n_revolutions or min(res.period_revolutions, 50)
    th1 = 2 * np.pi * np.arange(revs * samples_per_rev) / samples_per_rev
    ang = np.linspace(0, 2 * np.pi, 200)
    for ax, p in zip(axes.flat, probes, strict=False):
        c = res.rated_coefficients[p.name]
        q = np.zeros((th1.size, 2))
        for k in range(c.shape[0]):
            th = th1 * abs(res.ratios[k] / res.ratios[0])
            q += np.stack([np.cos(th), np.sin(th)], -1) @ c[k].T
        ax.plot(units.m_to_um(q[:, 0]), units.m_to_um(q[:, 1]), lw=0.6)
        r = units.m_to_um(res.rated[p.name]["exact_max_radius"])
        ax.plot(r * np.cos(ang), r * np.sin(ang), "k--", lw=0.8, label="exact r_max")
        if "eq26_max_radius" in res.rated[p.name]:
            r26 = units.m_to_um(res.rated[p.name]["eq26_max_radius"])
            ax.plot(r26 * np.cos(ang), r26 * np.sin(ang), "r:", lw=0.8, label="Eq. (26)")
    style_orbit_panels(axes, [p.name for p in probes])
    fig.suptitle(
        f"Orbits at the rated speed ({revs} driver revolutions, ratio {ratio:.5f})", fontsize=10
    )
    axis_margins(fig, left=0.7, right=0.15, bottom=0.5, top=0.55, wspace=0.45, hspace=0.45)
    return fig


def campbell_diagram(
    camp: Campbell,
    shaft_names: Sequence[str],
    criticals: Sequence[CriticalSpeed] = (),
    *,
    whirl_frame: str = "shaft",
) -> Figure:
    """Damped natural frequencies (cpm) against driver speed, whirl and torsion marked, with the
    1x running-speed line of every shaft.

    ``whirl_frame``: ``"shaft"`` (default) marks forward/backward against each shaft's own spin
    (``Campbell.whirl``); ``"global"`` against the global +Z axis (``Campbell.whirl_global``,
    ROSS's view: a counter-rotating shaft's forward whirl shows as backward)."""
    if whirl_frame not in ("shaft", "global"):
        raise ValueError(f"whirl_frame={whirl_frame!r}: choose 'shaft' or 'global'.")
    whirl = camp.whirl if whirl_frame == "shaft" else camp.whirl_global
    if whirl is None:
        raise ValueError(
            "whirl_frame='global': this Campbell has no whirl_global; compute it with "
            "jaxrotor.campbell."
        )
    plt = lazy_pyplot()
    fig, ax = plt.subplots(figsize=(8, 5))
    rpm = units.rad_s_to_rpm(camp.speeds)
    f = units.rad_s_to_rpm(camp.frequencies)  # rad/s -> cpm
    for j in range(f.shape[1]):
        share = camp.torsional_share[:, j]
        tors = share > 0.5
        lateral = ~tors & np.isfinite(f[:, j])
        ax.plot(rpm[tors], f[tors, j], "s", ms=3, color="C3")
        for sel, style in (
            (lateral & (whirl[:, j] > 0), "^"),
            (lateral & (whirl[:, j] < 0), "v"),
        ):
            ax.plot(rpm[sel], f[sel, j], style, ms=3, color="C0")
        ax.plot(rpm, f[:, j], color="0.7", lw=0.5, zorder=0)
    for k, name in enumerate(shaft_names):
        ax.plot(
            rpm,
            abs(camp.speed_ratios[k]) * rpm,
            "k--" if k == 0 else "k-.",
            lw=1,
            label=f"1x '{name}'",
        )
    for c in criticals:
        ax.plot(units.rad_s_to_rpm(c.speed), units.rad_s_to_rpm(c.shaft_speed), "ko", mfc="none")
    frame = "" if whirl_frame == "shaft" else ", about +Z"
    ax.plot([], [], "^", color="C0", label=f"forward (lateral{frame})")
    ax.plot([], [], "v", color="C0", label=f"backward (lateral{frame})")
    ax.plot([], [], "s", color="C3", label="torsional")
    top = np.nanmax(f) if np.isfinite(np.nanmax(f)) else 1.0
    ax.set(
        xlabel="driver speed (rpm)",
        ylabel="natural frequency (cpm)",
        ylim=(0, min(top, 1.2 * abs(camp.speed_ratios).max() * rpm[-1])),
        title="Campbell diagram",
    )
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    axis_margins(fig)
    return fig


def eq26_vs_exact(res: Results) -> Figure:
    """Eq. (26) p-p over the exact p-p against speed at each probe (1 = exact; always >= 1)."""
    plt = lazy_pyplot()
    fig, ax = plt.subplots(figsize=(8, 4))
    rpm = units.rad_s_to_rpm(res.speeds)
    for i, p in enumerate(res.model.probes):
        if p.name in res.eq26_pp:
            exact = np.asarray(res.pp[p.name])
            ok = exact > 0  # no overshoot is defined where there is no response (speed 0)
            over = np.full(exact.shape, np.nan)
            over[ok] = 100 * (np.asarray(res.eq26_pp[p.name])[ok] / exact[ok] - 1)
            ax.plot(rpm, over, color=f"C{i}", label=p.name)
    ax.set(
        xlabel="driver speed (rpm)",
        ylabel="Eq. (26) overshoot (%)",
        title="Closed form Eq. (26) against the exact maximum radius",
    )
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    axis_margins(fig)
    return fig


def report_figures(res: Results) -> dict[str, Figure]:
    """The figures of a report by file name (without ``.png``): the response curves of every
    shaft with probes, the cross response (several shafts), the orbits at the rated speed, the
    Campbell diagram and Eq. (26) against the exact maximum (two-harmonic models); with gear
    excitations, the gear figures (``jaxrotor.report.gear_figures.report_gear_figures``)."""
    shafts = [s.name for s in res.model.system.shafts]
    figs = {}
    for s in shafts:
        if any(p.shaft == s for p in res.model.probes):
            figs[f"response_{s}"] = response_curves(res, s)
    if len(shafts) > 1:
        figs["cross_response"] = cross_response(res)
    if res.model.probes:
        figs["orbits_rated"] = orbit_grid(res)
    figs["campbell"] = campbell_diagram(res.campbell, shafts, res.criticals)
    if res.eq26_pp:
        figs["eq26_vs_exact"] = eq26_vs_exact(res)
    if getattr(res, "gears", None) is not None:
        from .report.gear_figures import report_gear_figures

        figs.update(report_gear_figures(res))
    return figs
