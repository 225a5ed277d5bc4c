"""Figures of the gear excitations (``jaxrotor.analysis.gear_excitation``): the Campbell diagram
with the tooth-mesh lines, the dynamic factor against speed, and a waterfall of a probe; and the
report's (``jaxrotor.report.gear_results.GearResults``): the dynamic mesh force and the dynamic
factor against speed, the bearing forces, and the orbits at the rated speed with every harmonic.

Matplotlib is imported lazily (``jaxrotor.plot``). Engineering units on the axes: driver speed
in rpm, frequencies in Hz (the mesh frequencies are kHz), amplitudes in µm.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import units
from ..model.excitations import with_mesh_teeth
from ..plot import axis_margins, lazy_pyplot, orbit_panels, style_orbit_panels

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..analysis.gear_excitation import GearResponse
    from ..analysis.modal import Campbell
    from ..model.excitations import TransmissionError
    from .gear_results import GearResults


def mesh_lines(
    system: Any, transmission_errors: Sequence[TransmissionError]
) -> list[tuple[str, float]]:
    """``(label, frequency per unit driving speed)`` of the tooth-mesh harmonics ``n z_1
    |r_1|`` of each transmission error, and the 1x line of every shaft."""
    ratios = np.abs(np.asarray(system.speed_ratios()))
    out = [(f"1x {s.name}", float(r)) for s, r in zip(system.shafts, ratios, strict=True)]
    for te in transmission_errors:
        te = with_mesh_teeth(system, te)  # teeth=None: the mesh's own
        g = system.gears[te.mesh]
        r1 = ratios[system.shaft_index(g.driving_shaft)]
        for n in range(1, te.n_harmonics + 1):
            out.append((f"{n} x {te.teeth} (mesh {te.mesh})", float(n * te.teeth * r1)))
    return out


def campbell_mesh(
    camp: Campbell, system: Any, transmission_errors: Sequence[TransmissionError]
) -> Figure:
    """Damped natural frequencies (Hz) against driver speed with the shafts' 1x lines and the
    tooth-mesh lines ``n z_1 |Omega_1|``: crossings of a mesh line are the speeds where the
    transmission error excites a mode. The frequency axis ends at the highest mode of ``camp``
    (compute it with enough ``n_modes`` to reach the mesh frequencies)."""
    plt = lazy_pyplot()
    fig, ax = plt.subplots(figsize=(8, 5))
    rpm = units.rad_s_to_rpm(np.asarray(camp.speeds))
    f = np.asarray(camp.frequencies) / (2 * np.pi)
    tors = np.asarray(camp.torsional_share) > 0.5
    for j in range(f.shape[1]):
        ax.plot(rpm, f[:, j], color="0.6", lw=0.6, zorder=0)
        ax.plot(rpm[tors[:, j]], f[tors[:, j], j], "s", ms=2.5, color="C3")
        ax.plot(rpm[~tors[:, j]], f[~tors[:, j], j], "o", ms=2, color="C0")
    lines = mesh_lines(system, transmission_errors)
    s = np.asarray(camp.speeds)
    for k, (label, r) in enumerate(lines):
        ax.plot(
            rpm, r * s / (2 * np.pi), "--" if k < len(system.shafts) else "-", lw=1, label=label
        )
    ax.plot([], [], "o", color="C0", ms=3, label="lateral mode")
    ax.plot([], [], "s", color="C3", ms=3, label="torsional mode")
    # up to the highest computed mode: above it the diagram would show lines crossing nothing
    # only because those modes were not computed (campbell's n_modes)
    top = max(r for _, r in lines) * s[-1] / (2 * np.pi)
    if np.any(np.isfinite(f)):
        top = min(top, float(np.nanmax(f)))
    ax.set(
        xlabel="driver speed (rpm)",
        ylabel="frequency (Hz)",
        ylim=(0, 1.05 * top),
        title="Campbell diagram with tooth-mesh lines",
    )
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    axis_margins(fig)
    return fig


def dynamic_factor(resp: GearResponse, torque: float, mesh: int = 0) -> Figure:
    """The dynamic factor ``K_v = max_t W / W_s`` and the contact margin against driver speed."""
    plt = lazy_pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    rpm = units.rad_s_to_rpm(np.asarray(resp.speeds))
    kv = np.asarray(resp.dynamic_factor(torque, mesh, throw=False))
    margin = np.asarray(resp.contact_margin(torque, mesh))
    ax.plot(rpm, kv, "C0", label="dynamic factor K_v = max W / W_s")
    ax.plot(rpm, margin, "C1", lw=0.8, label="contact margin min W / W_s (> 0: in contact)")
    ax.axhline(1.0, color="0.5", lw=0.6)
    ax.axhline(0.0, color="C3", lw=0.6)
    ws = float(np.asarray(resp.static_mesh_force(torque, mesh)))
    ax.set(
        xlabel="driver speed (rpm)",
        ylabel="W / W_s",
        title=f"mesh {mesh}: dynamic mesh force, W_s = {ws:.4g} N ({torque:.4g} N m)",
    )
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    axis_margins(fig)
    return fig


def waterfall(resp: GearResponse, shaft: str, node: int) -> Figure:
    """Amplitude of each harmonic (µm, the larger semi-axis of its ellipse) at a node against
    driver speed and frequency: a waterfall of the steady states."""
    c = np.asarray(resp.response.coefficients(shaft, node))  # (S, H, 2, 2)
    amp = np.linalg.svd(c, compute_uv=False)[..., 0]  # (S, H)
    freq = np.asarray(resp.frequencies) / (2 * np.pi)
    rpm = units.rad_s_to_rpm(np.asarray(resp.speeds))
    return _waterfall(rpm, freq, amp, resp.labels, f"'{shaft}' node {node}")


def probe_waterfall(g: GearResults, probe: str) -> Figure:
    """The report's waterfall of ``probe``: each harmonic's amplitude (``g.harmonic_amplitude``)
    at its frequency (``|ratio| x`` driver speed) against driver speed."""
    freq = np.abs(np.asarray(g.ratios))[None, :] * g.speeds[:, None] / (2 * np.pi)
    rpm = units.rad_s_to_rpm(g.speeds)
    return _waterfall(rpm, freq, g.harmonic_amplitude[probe], g.labels, f"probe {probe}")


def _waterfall(rpm: np.ndarray, freq: np.ndarray, amp: np.ndarray, labels: Any, where: str):
    """Bars of height ``amp`` (S, H) at ``freq`` (S, H; Hz) on the rows ``rpm`` (S,): at most
    40 rows, the tallest bar three rows high; a dotted line traces each harmonic."""
    plt = lazy_pyplot()
    fig, ax = plt.subplots(figsize=(8, 5))
    top = max(float(amp.max()), 1e-30)
    rows = np.linspace(0, len(rpm) - 1, min(len(rpm), 40)).astype(int)
    step = (rpm[-1] - rpm[0]) / max(len(rows), 1) if len(rpm) > 1 else 1.0
    for i in rows[::-1]:
        y = rpm[i] + 3.0 * step * amp[i] / top
        ax.vlines(freq[i], rpm[i], y, color="C0", lw=1.2)
    for k, label in enumerate(labels):
        ax.plot(freq[:, k], rpm, ":", lw=0.6, color="0.5")
        ax.text(freq[-1, k], rpm[-1], f" {label}", fontsize=6, rotation=60)
    ax.set(
        xlabel="frequency (Hz)",
        ylabel="driver speed (rpm); bars: amplitude",
        title=f"waterfall at {where} (3 rows of bar = {units.m_to_um(top):.3g} um)",
    )
    ax.grid(True, alpha=0.3)
    axis_margins(fig, top=0.6)
    return fig


def mesh_force_curves(g: GearResults, mesh: int = 0) -> Figure:
    """The report's dynamic mesh force of ``mesh`` against driver speed: the peak ``max_t W_dyn``
    and each harmonic's amplitude ``|W_k|`` (N, log scale); with a torque, the dynamic factor
    and the contact margin below it."""
    plt = lazy_pyplot()
    two = mesh in g.dynamic_factor
    fig, axes = plt.subplots(2 if two else 1, 1, figsize=(8, 7 if two else 4.5), squeeze=False)
    rpm = units.rad_s_to_rpm(g.speeds)
    ax = axes[0, 0]
    ax.semilogy(rpm, np.maximum(g.mesh_force_peak[mesh], 1e-300), "k", lw=1.4, label="max_t W_dyn")
    harm = g.mesh_force_harmonics[mesh]
    for k, label in enumerate(g.labels):
        if np.any(harm[:, k] > 0):
            ax.semilogy(rpm, harm[:, k], lw=0.8, label=f"|W| {label}")
    ax.set(ylabel="dynamic mesh force (N)", title=f"mesh {mesh}: dynamic mesh force")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6, ncol=2)
    if two:
        ax = axes[1, 0]
        ax.plot(rpm, g.dynamic_factor[mesh], "C0", label="dynamic factor K_v = max W / W_s")
        ax.plot(rpm, g.contact_margin[mesh], "C1", lw=0.8, label="contact margin min W / W_s")
        ax.axhline(1.0, color="0.5", lw=0.6)
        ax.axhline(0.0, color="C3", lw=0.6)
        ax.set(
            ylabel="W / W_s",
            title=f"W_s = {g.static_force[mesh]:.4g} N ({g.torque:.4g} N m on the driving gear)",
        )
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    axes[-1, 0].set_xlabel("driver speed (rpm)")
    axis_margins(fig, hspace=0.5)
    return fig


def bearing_force_curves(g: GearResults) -> Figure:
    """The exact largest force ``max_t |F(t)|`` (N) of each bearing on its support against
    driver speed, every harmonic included (unbalances, runouts, transmission errors)."""
    plt = lazy_pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    rpm = units.rad_s_to_rpm(g.speeds)
    for label, f in g.bearing_force.items():
        ax.plot(rpm, f, lw=1, label=label)
    ax.set(
        xlabel="driver speed (rpm)",
        ylabel="max_t |F| (N)",
        title="dynamic bearing forces, every harmonic (static loads not included)",
    )
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    axis_margins(fig)
    return fig


def orbit_harmonics(
    g: GearResults, probes: Sequence[Any], revolutions: float = 1.0, per_period: int = 24
) -> Figure:
    """Orbits at the rated speed with every harmonic (the shafts' 1x and the tooth-mesh
    harmonics) over ``revolutions`` of the driver, sampled ``per_period`` times per period of
    the fastest harmonic, with the exact ``r_max`` circle (the phase-locked groups' worst case,
    ``GearResponse.max_radius``)."""
    fig, axes = orbit_panels(len(probes))
    top = max(float(np.max(g.ratios)), 1.0)
    n = int(np.ceil(revolutions * top * per_period))
    th = 2 * np.pi * revolutions * np.arange(n + 1) / n  # driver angle
    ang = np.linspace(0, 2 * np.pi, 200)
    for ax, p in zip(axes.flat, probes, strict=False):
        c = g.rated_coefficients[p.name]  # (n_h, 2, 2)
        t = np.outer(th, g.ratios)  # (n, n_h)
        q = np.einsum("kij,nkj->ni", c, np.stack([np.cos(t), np.sin(t)], -1))
        ax.plot(units.m_to_um(q[:, 0]), units.m_to_um(q[:, 1]), lw=0.5)
        r = units.m_to_um(0.5 * g.rated_pp[p.name])
        ax.plot(r * np.cos(ang), r * np.sin(ang), "k--", lw=0.8, label="exact r_max")
    style_orbit_panels(axes, [p.name for p in probes])
    fig.suptitle(
        f"Orbits at the rated speed with the gear excitations ({len(g.labels)} harmonics, "
        f"{revolutions:g} driver revolution(s))",
        fontsize=10,
    )
    axis_margins(fig, left=0.7, right=0.15, bottom=0.5, top=0.55, wspace=0.45, hspace=0.45)
    return fig


def report_gear_figures(res: Any) -> dict[str, Figure]:
    """The gear figures of a report (``jaxrotor.report.Results`` with ``gears``), by file name:
    the Campbell diagram with the tooth-mesh lines, the mesh force (and dynamic factor) of each
    excited mesh, the bearing forces, the orbits at the rated speed and the waterfall of the
    first probe."""
    g = res.gears
    if g is None or not g.meshes:
        return {}
    ex = res.model.gear_excitations
    figs = {}
    if ex.transmission_errors:
        tes = ex.transmission_errors
        camp = g.campbell if g.campbell is not None else res.campbell
        figs["gear_campbell"] = campbell_mesh(camp, res.model.system, tes)
    for j in g.meshes:
        figs[f"gear_mesh_force_{j}"] = mesh_force_curves(g, j)
    if g.bearing_force:
        figs["gear_bearing_forces"] = bearing_force_curves(g)
    if res.model.probes:
        figs["gear_orbits_rated"] = orbit_harmonics(g, res.model.probes)
        first = res.model.probes[0].name
        if first in g.harmonic_amplitude and g.speeds.size:
            figs["gear_waterfall"] = probe_waterfall(g, first)
    return figs
