"""Figures of the transient report (matplotlib, imported when a report is written): the run-up
Bode plot with the gear-mesh force, the waterfall of the probe with the largest peak, the orbit
evolution of that probe, and the start-up torque histories. Engineering units: rpm, um p-p,
Hz, N m."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .. import units
from ..analysis.transient import signals

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .transient import TransientResults


def _plt():
    from ..plot import lazy_pyplot as plt

    return plt()


def close(fig: Figure) -> None:
    _plt().close(fig)


def _worst_probe(res: TransientResults) -> str:
    run = res.run_up
    return max(res.model.probes, key=lambda p: float(run.peak(p.name)[0])).name


def run_up_bode(res: TransientResults) -> Figure:
    """Envelope p-p of every probe against the driver speed, and the dynamic mesh forces with
    the speeds where the 1x lines cross the torsional natural frequencies."""
    from .transient import crossings

    plt = _plt()
    run = res.run_up
    n_mesh = len(res.model.system.gears)
    fig, axes = plt.subplots(
        1 + (n_mesh > 0), 1, figsize=(8, 4 + 2.5 * (n_mesh > 0)), squeeze=False, sharex=True
    )
    ax = axes[0, 0]
    rpm = units.rad_s_to_rpm
    for p in res.model.probes:
        s, env = run.envelope(p.name, 300)
        ax.plot(rpm(s), units.m_to_um(2 * env), label=p.name)
    if np.any([float(run.peak(p.name)[0]) > 0 for p in res.model.probes]):
        ax.set_yscale("log")
    ax.set_ylabel("envelope p-p (um)")
    ax.set_title(f"{res.model.name}: run-up Bode plot (envelope per window)")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(True, which="both", alpha=0.3)
    lo, hi = res.profile.speed_bounds()
    if n_mesh:
        ax2 = axes[1, 0]
        for k, g in enumerate(res.model.system.gears):
            s, env = np.asarray(run.speeds), np.abs(np.asarray(run.mesh_forces)[:, k])
            s, env = signals.envelope(s, env, 300)
            ax2.plot(rpm(s), env, label=f"mesh {g.driving_shaft} -> {g.driven_shaft}")
        for c in crossings(res):
            if lo <= c["driver_speed"] <= hi:
                ax2.axvline(rpm(c["driver_speed"]), color="0.5", ls="--", lw=0.8)
                ax2.text(
                    rpm(c["driver_speed"]),
                    ax2.get_ylim()[1] * 0.9,
                    f" {c['shaft']} 1x = {rpm(c['frequency']):.0f} cpm",
                    fontsize=7,
                    rotation=90,
                    va="top",
                )
        ax2.set_ylabel("dynamic mesh force (N)")
        ax2.legend(fontsize=7)
        ax2.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("driver speed (rpm)")
    fig.tight_layout()
    return fig


def waterfall(res: TransientResults) -> Figure:
    """Spectrum of the worst probe's horizontal displacement against the driver speed, with
    the shafts' 1x lines."""
    plt = _plt()
    run = res.run_up
    name = _worst_probe(res)
    n = len(run.times)
    window = int(2 ** np.clip(np.round(np.log2(max(n // 40, 16))), 5, 12))
    s, f, amp = run.waterfall(name, window=window)
    fig, ax = plt.subplots(figsize=(8, 5))
    rpm = units.rad_s_to_rpm(s)
    top = max(float(amp.max()), 1e-30)
    mesh = ax.pcolormesh(
        f,
        rpm,
        units.m_to_um(amp),
        shading="auto",
        cmap="viridis",
        vmin=0.0,
        vmax=units.m_to_um(top),
    )
    fig.colorbar(mesh, ax=ax, label="amplitude (um)")
    ratios = np.abs(np.asarray(res.model.system.speed_ratios()))
    for sh, r in zip(res.model.system.shafts, ratios, strict=True):
        ax.plot(r * s / (2 * np.pi), rpm, "w--", lw=0.8)
        ax.text(r * s[-1] / (2 * np.pi), rpm[-1], f" {sh.name} 1x", color="w", fontsize=7)
    ax.set_xlim(0, min(f[-1], 1.5 * float(ratios.max() * s.max()) / (2 * np.pi)))
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("driver speed (rpm)")
    ax.set_title(f"waterfall at '{name}' (u, Hann windows of {window} samples)")
    fig.tight_layout()
    return fig


def orbit_evolution(res: TransientResults) -> Figure:
    """The worst probe's orbit in six windows along the run, the one of its peak among them."""
    plt = _plt()
    run = res.run_up
    name = _worst_probe(res)
    orbit = units.m_to_um(np.asarray(run.orbit(name)))
    speeds = units.rad_s_to_rpm(np.asarray(run.speeds))
    n = len(orbit)
    k = int(np.argmax(np.asarray(run.radius(name))))
    width = max(n // 60, 8)
    centres = sorted({int(c) for c in np.linspace(width, n - width - 1, 5)} | {k})[:6]
    fig, axes = plt.subplots(2, 3, figsize=(9, 6))
    lim = float(np.abs(orbit).max()) or 1.0
    for ax, c in zip(axes.ravel(), centres, strict=False):
        a, b = max(0, c - width), min(n, c + width)
        ax.plot(orbit[a:b, 0], orbit[a:b, 1], lw=0.8)
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.set_title(f"{speeds[c]:.0f} rpm" + (" (peak)" if c == k else ""), fontsize=9)
        ax.tick_params(labelsize=7)
    for ax in axes.ravel()[len(centres) :]:
        ax.axis("off")
    fig.suptitle(f"orbit evolution at '{name}' (um)")
    fig.tight_layout()
    return fig


def startup_torques(res: TransientResults) -> Figure:
    """Torque histories: the most loaded element of each shaft, the gear meshes, the motor and
    load torques, with the motor speed; torques as multiples of the rated torque."""
    plt = _plt()
    st = res.startup
    t = np.asarray(st.times)
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    el = np.asarray(st.element_torques)
    rated = np.asarray(st.rated_torques)
    for shaft in res.model.system.shafts:
        cols = [j for j, (s, _) in enumerate(st.element_labels) if s == shaft.name]
        if not cols:
            continue
        j = max(cols, key=lambda c: np.abs(el[:, c]).max() / rated[c])
        node = st.element_labels[j][1]
        ax.plot(t, el[:, j] / rated[j], lw=0.8, label=f"{shaft.name} element {node}-{node + 1}")
    for j, lab in enumerate(st.mesh_labels):
        ax.plot(
            t,
            np.asarray(st.mesh_torques)[:, j] / float(st.mesh_rated[j]),
            lw=0.8,
            label=f"mesh {lab}",
        )
    ax.axhline(1.0, color="0.5", ls=":", lw=0.8)
    ax.set_ylabel("torque / rated")
    ax.set_title(f"{res.model.name}: torsional start-up")
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    ax2.plot(t, np.asarray(st.motor_torque), label="motor torque")
    ax2.plot(t, np.asarray(st.load_torque)[:, 0], label="load torque")
    ax2.set_ylabel("N m")
    ax2.set_xlabel("time (s)")
    ax2.grid(True, alpha=0.3)
    ax3 = ax2.twinx()
    ax3.plot(t, units.rad_s_to_rpm(np.asarray(st.motor_speed)), "k--", lw=0.8, label="speed")
    ax3.set_ylabel("motor speed (rpm)")
    ax2.legend(fontsize=7, loc="center right")
    fig.tight_layout()
    return fig


def figures(res: TransientResults) -> dict[str, Any]:
    out = {}
    if res.run_up is not None:
        out["runup_bode"] = run_up_bode(res)
        out["runup_waterfall"] = waterfall(res)
        out["runup_orbits"] = orbit_evolution(res)
    if res.startup is not None:
        out["startup_torques"] = startup_torques(res)
    return out
