"""The gear-excitation part of the standard analysis (``analyse_gears``): what a report shows of
a model's ``gear_excitations`` (runouts, transmission errors, mesh-stiffness variations).

Over the report's speed grid (its speeds > 0: at rest nothing turns) plus the rated speed, one
``gear_response`` sweep of every harmonic (each shaft's 1x with its unbalances and runouts, each
transmission error's ``n z_1 |Omega_1|``) gives:

* per excited mesh: the peak dynamic mesh force ``max_t W_dyn`` and each harmonic's ``|W_k|``;
  with a torque, the dynamic factor ``K_v`` and the contact margin ``min_t W / W_s`` (teeth
  separating, margin <= 0, are reported, not raised: the linear mesh does not hold there);
* per bearing: the exact largest force ``max_t |F(t)|`` on its support;
* per probe: the exact peak-to-peak orbit with all harmonics (``GearResponse.peak_to_peak``) and
  its coefficients at the rated speed (the orbit figure);
* with a transmission error, a Campbell diagram of more modes (``mesh_campbell_modes``) for the
  tooth-mesh lines, computed by the modal half of ``analyse``;
* a mesh-stiffness variation (``MeshStiffnessVariation``) is listed, not analysed: its
  stability check (``mesh_variation.stability_margin``) is a QZ eigen-solve of size
  ``2 n (2P + 1)`` per speed (about 10 s for 70 DOFs at P = 2, minutes for the turbo-chiller),
  too slow for a report; ``mesh_variation.parametric_response`` gives its response and stability.

Compiled work: the sweep, per excited mesh its force and its maxima over time (two small
programs), one program for all bearing forces and one for every exact radius (probes and
bearings together).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from ..analysis.gear_excitation import GearResponse, gear_response
from ..analysis.grouped_radius import extremes, max_radius_grouped
from ..model.case import Model


@dataclasses.dataclass
class GearResults:
    """The gear-excitation numbers of a report (numpy, SI; row -1 of the speed arrays is not
    there: the rated values are separate).

    Attributes:
      speeds: (S,) driving speeds (rad/s) of the gear sweep (the report grid's speeds > 0).
      rated_speed: the rated driving speed (rad/s).
      labels, ratios: (n_h,) each harmonic's name and frequency per unit driving speed.
      torque: N m on the driving gears, or None (then no dynamic factor).
      mesh_force_peak: {mesh: (S,) max_t W_dyn (N)}; mesh_force_harmonics: {mesh: (S, n_h) |W_k|}.
      static_force: {mesh: W_s (N)}; dynamic_factor, contact_margin: {mesh: (S,)} (with a torque).
      rated_mesh: {mesh: {"peak_force": N, "dynamic_factor": -, "contact_margin": -}} at rated.
      bearing_force: {bearing label: (S,) max_t |F| (N)}; rated_bearing_force: {label: N}.
      pp: {probe: (S,) exact p-p with every harmonic (m)}; rated_coefficients: {probe: (n_h, 2,
        2)}; rated_pp: {probe: m}.
      variations: {mesh: {"amplitudes_N_per_m": [k_n], "teeth": z_1}} of the given variations
        (not analysed; module docstring).
      harmonic_amplitude: {probe: (S, n_h)} each harmonic's amplitude at the probe (m, the
        larger semi-axis of its ellipse): the report's waterfall.
      campbell: a ``Campbell`` of ``mesh_campbell_modes`` modes (set by ``analyse``, whose
        modal half computes it), or None: the modes the tooth-mesh lines cross.
    """

    speeds: np.ndarray
    rated_speed: float
    labels: tuple[str, ...]
    ratios: np.ndarray
    torque: float | None
    mesh_force_peak: dict[int, np.ndarray]
    mesh_force_harmonics: dict[int, np.ndarray]
    static_force: dict[int, float]
    dynamic_factor: dict[int, np.ndarray]
    contact_margin: dict[int, np.ndarray]
    rated_mesh: dict[int, dict[str, float]]
    bearing_force: dict[str, np.ndarray]
    rated_bearing_force: dict[str, float]
    pp: dict[str, np.ndarray]
    rated_coefficients: dict[str, np.ndarray]
    rated_pp: dict[str, float]
    variations: dict[int, dict[str, Any]]
    campbell: Any = None  # the Campbell diagram of the tooth-mesh lines (mesh_campbell_modes)
    harmonic_amplitude: dict[str, np.ndarray] = dataclasses.field(default_factory=dict)

    @property
    def meshes(self) -> tuple[int, ...]:
        """The meshes with an excitation (runout or transmission error)."""
        return tuple(self.mesh_force_peak)


#: Most modes of the tooth-mesh Campbell diagram (a host eigen-solve per speed gives them all;
#: this bounds the figure and the memory, n_speeds x n_modes^2 MAC values).
MESH_CAMPBELL_MODES = 100


def mesh_campbell_modes(model: Model) -> int:
    """How many modes the tooth-mesh Campbell diagram shows: 0 without a transmission error,
    else half the DOFs (the lower half of the spectrum: the FE model's upper modes are not
    resolved), at most ``MESH_CAMPBELL_MODES``. The report's own Campbell diagram has 16, far
    below the mesh frequency (the turbo-chiller's 16th mode is at 840 Hz, its mesh at 8 kHz)."""
    ex = model.gear_excitations
    if ex is None or not ex.transmission_errors:
        return 0
    return max(1, min(model.system.n_dof // 2, MESH_CAMPBELL_MODES))


def bearing_label(system: Any, index: int) -> str:
    """``"bearing <index> (<shaft> node <node>)"``."""
    b = system.bearings[index]
    return f"bearing {index} ({b.shaft} node {b.node})"


@jax.jit
def _all_bearing_forces(resp: GearResponse) -> jax.Array:
    """(n_bearings, S, n_h, 2) complex force of every bearing on its support (one program)."""
    return jnp.stack([resp.bearing_forces(i) for i in range(len(resp.system.bearings))])


def _force_coefficients(f: np.ndarray) -> np.ndarray:
    """(..., n_h, 2) complex -> (..., n_h, 2, 2) coefficient matrices ``[Re, -Im]``."""
    return np.stack([f.real, -f.imag], axis=-1)


def analyse_gears(model: Model, speeds: np.ndarray, rated: float) -> GearResults | None:
    """The gear-excitation results of ``model`` over ``speeds`` (rad/s; those <= 0 are dropped)
    and at ``rated`` (module docstring), or None when the model has no runout and no
    transmission error (a variation alone is only listed)."""
    ex = model.gear_excitations
    if ex is None:
        return None
    system = model.system
    variations = {
        v.mesh: {"amplitudes_N_per_m": np.asarray(v.amplitudes).tolist(), "teeth": v.teeth}
        for v in ex.variations
    }
    if not (ex.runouts or ex.transmission_errors):
        return _empty(model, rated, variations) if variations else None
    grid = np.append(np.asarray(speeds)[np.asarray(speeds) > 0], rated)
    resp = gear_response(
        system,
        grid,
        unbalances=model.unbalances,
        runouts=ex.runouts,
        transmission_errors=ex.transmission_errors,
    )
    meshes = sorted({it.mesh for it in (*ex.runouts, *ex.transmission_errors)})
    peak, harm, ws, kv, margin, rated_mesh = {}, {}, {}, {}, {}, {}
    for j in meshes:
        w = resp.mesh_force(j)
        hi, lo = (np.asarray(x) for x in extremes(w, resp.groups, resp.orders))
        peak[j], harm[j] = hi[:-1], np.abs(np.asarray(w))[:-1]
        rated_mesh[j] = {"peak_force": float(hi[-1])}
        if ex.torque is not None:
            ws[j] = float(ex.torque / system.gears[j].driving_base_radius)
            kv[j], margin[j] = 1.0 + hi[:-1] / ws[j], 1.0 - lo[:-1] / ws[j]
            rated_mesh[j]["dynamic_factor"] = float(1.0 + hi[-1] / ws[j])
            rated_mesh[j]["contact_margin"] = float(1.0 - lo[-1] / ws[j])
    coef = [np.asarray(resp.response.coefficients(p.shaft, p.node)) for p in model.probes]
    n_b = len(system.bearings)
    if n_b:
        coef += list(_force_coefficients(np.asarray(_all_bearing_forces(resp))))
    radii = (
        np.asarray(max_radius_grouped(np.stack(coef), resp.groups, resp.orders))
        if coef
        else np.zeros((0, grid.size))
    )
    n_p = len(model.probes)
    pp = {p.name: 2 * radii[k, :-1] for k, p in enumerate(model.probes)}
    rated_pp = {p.name: float(2 * radii[k, -1]) for k, p in enumerate(model.probes)}
    labels = [bearing_label(system, i) for i in range(n_b)]
    bf = {lab: radii[n_p + i, :-1] for i, lab in enumerate(labels)}
    rated_bf = {lab: float(radii[n_p + i, -1]) for i, lab in enumerate(labels)}
    return GearResults(
        speeds=grid[:-1],
        rated_speed=float(rated),
        labels=tuple(resp.labels),
        ratios=np.asarray(resp.response.ratios),
        torque=ex.torque,
        mesh_force_peak=peak,
        mesh_force_harmonics=harm,
        static_force=ws,
        dynamic_factor=kv,
        contact_margin=margin,
        rated_mesh=rated_mesh,
        bearing_force=bf,
        rated_bearing_force=rated_bf,
        pp=pp,
        rated_coefficients={p.name: coef[k][-1] for k, p in enumerate(model.probes)},
        rated_pp=rated_pp,
        variations=variations,
        harmonic_amplitude={
            p.name: np.linalg.svd(coef[k][:-1], compute_uv=False)[..., 0]
            for k, p in enumerate(model.probes)
        },
    )


def _empty(model: Model, rated: float, variations: dict) -> GearResults:
    """Results of a model whose only gear excitation is a mesh-stiffness variation."""
    return GearResults(
        speeds=np.zeros(0),
        rated_speed=float(rated),
        labels=(),
        ratios=np.zeros(0),
        torque=model.gear_excitations.torque,
        mesh_force_peak={},
        mesh_force_harmonics={},
        static_force={},
        dynamic_factor={},
        contact_margin={},
        rated_mesh={},
        bearing_force={},
        rated_bearing_force={},
        pp={},
        rated_coefficients={},
        rated_pp={},
        variations=variations,
    )


def gear_summary(g: GearResults) -> dict[str, Any]:
    """The ``summary.json`` entry of the gear results (N, µm, rpm; the dynamic factor)."""
    from .. import units

    rpm, um = units.rad_s_to_rpm, units.m_to_um
    out: dict[str, Any] = {
        "harmonics": [
            {"label": lab, "order_of_driver_speed": float(r)}
            for lab, r in zip(g.labels, g.ratios.tolist(), strict=True)
        ],
        "torque_N_m": g.torque,
        "meshes": {},
        "bearings": {},
        "probes": {},
        "mesh_stiffness_variations": {str(j): v for j, v in g.variations.items()},
    }
    for j in g.meshes:
        i = int(np.argmax(g.mesh_force_peak[j]))
        m: dict[str, Any] = {
            "max_dynamic_mesh_force_N": float(g.mesh_force_peak[j][i]),
            "at_driver_rpm": float(rpm(g.speeds[i])),
            "rated": g.rated_mesh[j],
        }
        if j in g.dynamic_factor:
            k = int(np.argmax(g.dynamic_factor[j]))
            m["static_mesh_force_N"] = g.static_force[j]
            m["max_dynamic_factor"] = float(g.dynamic_factor[j][k])
            m["max_dynamic_factor_at_driver_rpm"] = float(rpm(g.speeds[k]))
            m["min_contact_margin"] = float(g.contact_margin[j].min())
            m["speeds_with_tooth_separation"] = int(np.sum(g.contact_margin[j] <= 0))
        out["meshes"][str(j)] = m
    for lab, f in g.bearing_force.items():
        i = int(np.argmax(f))
        out["bearings"][lab] = {
            "max_force_N": float(f[i]),
            "at_driver_rpm": float(rpm(g.speeds[i])),
            "rated_force_N": g.rated_bearing_force[lab],
        }
    for name, pp in g.pp.items():
        i = int(np.argmax(pp))
        out["probes"][name] = {
            "max_peak_to_peak_um": float(um(pp[i])),
            "at_driver_rpm": float(rpm(g.speeds[i])),
            "rated_peak_to_peak_um": float(um(g.rated_pp[name])),
        }
    return out


def gear_headline(g: GearResults) -> list[str]:
    """The terminal lines of the gear results (``jaxrotor.report.headline``)."""
    from .. import units

    rpm = units.rad_s_to_rpm
    lines = []
    for j in g.meshes:
        n_te = sum("mesh" in lab and f"mesh {j} " in lab for lab in g.labels)
        i = int(np.argmax(g.mesh_force_peak[j]))
        text = (
            f"gear mesh {j} ({n_te} TE harmonic(s) + the shafts' 1x): max dynamic mesh force "
            f"{g.mesh_force_peak[j][i]:.4g} N at {rpm(g.speeds[i]):.0f} rpm"
        )
        if j in g.dynamic_factor:
            k = int(np.argmax(g.dynamic_factor[j]))
            text += (
                f"; max K_v {g.dynamic_factor[j][k]:.4g} at {rpm(g.speeds[k]):.0f} rpm "
                f"(W_s {g.static_force[j]:.4g} N), rated {g.rated_mesh[j]['dynamic_factor']:.4g}"
            )
            sep = int(np.sum(g.contact_margin[j] <= 0))
            if sep:
                text += f"; TEETH SEPARATE at {sep} speed(s) (linear mesh invalid there)"
        lines.append(text)
    for j, v in g.variations.items():
        lines.append(
            f"mesh {j} stiffness variation ({len(v['amplitudes_N_per_m'])} harmonic(s)): not "
            f"analysed here; see jaxrotor.analysis.mesh_variation.parametric_response"
        )
    return lines


def gear_markdown(g: GearResults) -> list[str]:
    """The report page's section on the gear excitations (lines of Markdown)."""
    from .. import units

    rpm, um = units.rad_s_to_rpm, units.m_to_um
    lines = ["", "## Gear excitations", ""]
    if g.labels:
        lines.append(
            "- harmonics (frequency / driver speed): "
            + "; ".join(f"{lab} {r:.6g}" for lab, r in zip(g.labels, g.ratios, strict=True))
        )
        lines.append(
            "- maxima over time: phase-locked harmonics (one transmission error) exactly over "
            "the mesh cycle, independent sources with their worst relative phase "
            "(jaxrotor.analysis.gear_excitation)."
        )
    if g.meshes:
        lines += [
            "",
            "| mesh | max dynamic mesh force (N) | at driver rpm | max K_v | at driver rpm | "
            "K_v rated | min contact margin |",
            "|---" * 7 + "|",
        ]
        for j in g.meshes:
            i = int(np.argmax(g.mesh_force_peak[j]))
            row = [str(j), f"{g.mesh_force_peak[j][i]:.4g}", f"{rpm(g.speeds[i]):.0f}"]
            if j in g.dynamic_factor:
                k = int(np.argmax(g.dynamic_factor[j]))
                row += [
                    f"{g.dynamic_factor[j][k]:.4f}",
                    f"{rpm(g.speeds[k]):.0f}",
                    f"{g.rated_mesh[j]['dynamic_factor']:.4f}",
                    f"{g.contact_margin[j].min():.4f}",
                ]
            else:
                row += ["-"] * 4
            lines.append("| " + " | ".join(row) + " |")
    if g.bearing_force:
        lines += ["", "| bearing | max force (N) | at driver rpm | rated (N) |", "|---" * 4 + "|"]
        for lab, f in g.bearing_force.items():
            i = int(np.argmax(f))
            lines.append(
                f"| {lab} | {f[i]:.4g} | {rpm(g.speeds[i]):.0f} | "
                f"{g.rated_bearing_force[lab]:.4g} |"
            )
    if g.pp:
        lines += [
            "",
            "| probe | max p-p with gear excitations (µm) | at driver rpm | rated p-p (µm) |",
            "|---|---|---|---|",
        ]
        for name, pp in g.pp.items():
            i = int(np.argmax(pp))
            lines.append(
                f"| {name} | {um(pp[i]):.4f} | {rpm(g.speeds[i]):.0f} | "
                f"{um(g.rated_pp[name]):.4f} |"
            )
    for j, v in g.variations.items():
        amps = ", ".join(f"{a:.4g}" for a in v["amplitudes_N_per_m"])
        lines.append(
            f"- mesh {j} stiffness variation k_n = {amps} N/m at n x {v['teeth']} x its driving "
            f"speed: not analysed in this report (the stability check is a large eigen-solve per "
            f"speed); use jaxrotor.analysis.mesh_variation.parametric_response."
        )
    return lines


def write_gear_csv(g: GearResults, path: Any) -> None:
    """``gear_response.csv``: per driver speed, each excited mesh's peak dynamic force (and
    dynamic factor, contact margin), each bearing's largest force, each probe's p-p."""
    from .. import units

    cols, data = ["driver_rpm"], [units.rad_s_to_rpm(g.speeds)]
    for j in g.meshes:
        cols.append(f"mesh {j} max dynamic force [N]")
        data.append(g.mesh_force_peak[j])
        if j in g.dynamic_factor:
            cols += [f"mesh {j} dynamic factor", f"mesh {j} contact margin"]
            data += [g.dynamic_factor[j], g.contact_margin[j]]
    for lab, f in g.bearing_force.items():
        cols.append(f"{lab} max force [N]")
        data.append(f)
    for name, pp in g.pp.items():
        cols.append(f"{name} p-p with gear excitations [um]")
        data.append(units.m_to_um(pp))
    header = ",".join(f'"{c}"' for c in cols)
    np.savetxt(path, np.column_stack(data), delimiter=",", header=header, comments="", fmt="%.10g")
