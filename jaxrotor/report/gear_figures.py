"""Figures of the gear excitations (``jaxrotor.analysis.gear_excitation``): the Campbell diagram
with the tooth-mesh lines, the dynamic factor against speed, and a waterfall of a probe.

Matplotlib is imported lazily (``jaxrotor.plot``). Engineering units on the axes: driver speed
in rpm, frequencies in Hz (the mesh frequencies are kHz), amplitudes in µm.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import units
from ..plot import axis_margins, lazy_pyplot

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..analysis.gear_excitation import GearResponse
    from ..analysis.modal import Campbell
    from ..model.excitations import TransmissionError


def mesh_lines(
    system: Any, transmission_errors: Sequence[TransmissionError]
) -> list[tuple[str, float]]:
    """``(label, frequency per unit driving speed)`` of the tooth-mesh harmonics ``n z_1
    |r_1|`` of each transmission error, and the 1x line of every shaft."""
    ratios = np.abs(np.asarray(system.speed_ratios()))
    out = [(f"1x {s.name}", float(r)) for s, r in zip(system.shafts, ratios, strict=True)]
    for te in transmission_errors:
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
    transmission error excites a mode."""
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
    top = max(r for _, r in lines) * s[-1] / (2 * np.pi)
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
    plt = lazy_pyplot()
    fig, ax = plt.subplots(figsize=(8, 5))
    c = np.asarray(resp.response.coefficients(shaft, node))  # (S, H, 2, 2)
    amp = np.linalg.svd(c, compute_uv=False)[..., 0]  # (S, H)
    freq = np.asarray(resp.frequencies) / (2 * np.pi)
    rpm = units.rad_s_to_rpm(np.asarray(resp.speeds))
    top = max(float(amp.max()), 1e-30)
    rows = np.linspace(0, len(rpm) - 1, min(len(rpm), 40)).astype(int)
    step = (rpm[-1] - rpm[0]) / max(len(rows), 1) if len(rpm) > 1 else 1.0
    for i in rows[::-1]:
        y = rpm[i] + 3.0 * step * amp[i] / top
        ax.vlines(freq[i], rpm[i], y, color="C0", lw=1.2)
    for k, label in enumerate(resp.labels):
        ax.plot(freq[:, k], rpm, ":", lw=0.6, color="0.5")
        ax.text(freq[-1, k], rpm[-1], f" {label}", fontsize=6, rotation=60)
    ax.set(
        xlabel="frequency (Hz)",
        ylabel="driver speed (rpm); bars: amplitude",
        title=f"waterfall at '{shaft}' node {node} (3 rows of bar = {units.m_to_um(top):.3g} um)",
    )
    ax.grid(True, alpha=0.3)
    axis_margins(fig, top=0.6)
    return fig
