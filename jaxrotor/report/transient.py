"""The transient report of a ``Model``: a run-up (or coast-down) and a torsional start-up.

``analyse_transient`` runs them (``jaxrotor.analysis.transient``); ``write_transient_report``
writes ``summary.json``, ``runup.csv`` / ``startup.csv`` (histories, at most ``CSV_ROWS`` rows:
every k-th sample), the figures (run-up Bode plot with
the gear-mesh force, waterfall, orbit evolution, start-up torques) and ``report.md`` /
``report.html`` into a folder, atomically (``jaxrotor._atomic.folder``).

The start-up's defaults, for a model file that describes no drive: an induction motor
(Kloss curve, ``InductionMotor.from_rating``) of the given rated power at the model's rated
speed, the nearest 60 Hz synchronous speed above it and a breakdown ratio of 2.5, acting at
the driver shaft's node with the largest polar inertia; a quadratic (compressor) load absorbing
the rated torque at the rated speed, at the node with the largest polar inertia of the last
shaft (of the driver shaft, the motor's node aside, for a single shaft).
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
from collections.abc import Callable
from typing import Any

import numpy as np

from .. import units
from ..analysis import transient as tr
from ..analysis.modal import torsional_frequencies
from ..model.case import Model
from .summary import NonFiniteResultError
from .write import check_report_folder, write_report_folder

_FILES = {"summary.json", "runup.csv", "startup.csv", "report.md", "report.html"}


@dataclasses.dataclass
class StartupSettings:
    """A start-up's drive: the motor and load models and where they act (SI)."""

    motor: tuple[str, int, Any]
    load: tuple[str, int, Any]
    duration: float
    rated_torque: float
    description: str


@dataclasses.dataclass
class TransientResults:
    """What ``analyse_transient`` computed: the model, the run-up and start-up results (None
    if not asked), the start-up's drive, and the torsional natural frequencies (rad/s)."""

    model: Model
    run_up: tr.RunUp | None
    profile: Any
    startup: tr.StartUp | None
    settings: StartupSettings | None
    torsional: np.ndarray


def _largest_inertia(model: Model, shaft: str, exclude: int | None = None) -> int | None:
    disks = [d for d in model.system.disks if d.shaft == shaft and d.node != exclude]
    if not disks:
        return None
    return int(max(disks, key=lambda d: float(d.Ip)).node)


def startup_settings(
    model: Model,
    *,
    power: float,
    duration: float,
    synchronous_speed: float | None = None,
    breakdown_ratio: float = 2.5,
) -> StartupSettings:
    """The default drive of a model (module docstring); ``power`` in W, speeds in rad/s."""
    if model.rated_speed is None:
        raise ValueError(f"Model {model.name!r}: a start-up needs the model's rated speed.")
    rated = float(model.rated_speed)
    if synchronous_speed is None:  # the nearest 60 Hz synchronous speed above the rated one
        p = max(1, math.floor(units.rpm_to_rad_s(3600.0) / rated / (1.0 + 1e-9)))
        synchronous_speed = units.rpm_to_rad_s(3600.0) / p
    if not synchronous_speed > rated:
        raise ValueError(
            f"start-up: the synchronous speed ({units.rad_s_to_rpm(synchronous_speed):.0f} rpm) "
            f"must exceed the rated speed ({units.rad_s_to_rpm(rated):.0f} rpm)."
        )
    motor = tr.InductionMotor.from_rating(
        rated_power=power,
        rated_speed=rated,
        synchronous_speed=synchronous_speed,
        breakdown_ratio=breakdown_ratio,
    )
    system = model.system
    driver = system.shafts[0].name
    m_node = _largest_inertia(model, driver)
    if m_node is None:
        raise ValueError(f"Model {model.name!r}: no disk on the driver shaft to put a motor at.")
    last = system.shafts[-1].name
    l_node = _largest_inertia(model, last, exclude=m_node if last == driver else None)
    if l_node is None:
        raise ValueError(f"Model {model.name!r}: no disk for the load on shaft {last!r}.")
    ratios = np.abs(np.asarray(system.speed_ratios()))
    r_load = float(ratios[system.shaft_index(last)])
    t_rated = power / rated
    load = tr.QuadraticLoad(t_rated / r_load, r_load * rated)
    text = (
        f"induction motor (Kloss curve) {power / 1e3:g} kW at {units.rad_s_to_rpm(rated):.0f} "
        f"rpm, synchronous {units.rad_s_to_rpm(synchronous_speed):.0f} rpm, breakdown "
        f"{breakdown_ratio:g} x rated ({float(motor.breakdown_torque):.0f} N m, slip "
        f"{float(motor.breakdown_slip):.3f}) at {driver} node {m_node}; quadratic load "
        f"{t_rated / r_load:.0f} N m at {units.rad_s_to_rpm(r_load * rated):.0f} rpm at {last} "
        f"node {l_node}; rated torque {t_rated:.0f} N m"
    )
    return StartupSettings((driver, m_node, motor), (last, l_node, load), duration, t_rated, text)


def analyse_transient(
    model: Model,
    *,
    run_up: tuple[float, float] | None = None,
    duration: float = 10.0,
    startup: StartupSettings | None = None,
    modes: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> TransientResults:
    """Run the run-up (``run_up = (speed0, speed1)`` rad/s over ``duration`` s, all the model's
    probes; ``modes``: a modal reduction) and the start-up (``startup``)."""
    say = progress or (lambda msg: None)
    run = profile = None
    if run_up is not None:
        profile = tr.Ramp(float(run_up[0]), float(run_up[1]), float(duration))
        if not model.probes:
            raise ValueError(f"Model {model.name!r}: a run-up report needs probes.")
        say(
            f"[run-up] {units.rad_s_to_rpm(run_up[0]):.0f} -> "
            f"{units.rad_s_to_rpm(run_up[1]):.0f} rpm in {duration:g} s"
            + (f", {modes} modes" if modes else ", full model")
        )
        run = tr.run_up(model.system, model.unbalances, profile, model.probes, modes=modes)
    st = None
    if startup is not None:
        say(f"[start-up] {startup.duration:g} s: {startup.description}")
        st = tr.start_up(
            model.system,
            startup.motor,
            [startup.load],
            startup.duration,
            rated_torque=startup.rated_torque,
        )
    w = torsional_frequencies(model.system, lateral="fixed", n_modes=3)
    return TransientResults(model, run, profile, st, startup, np.asarray(w))


def crossings(res: TransientResults) -> list[dict[str, Any]]:
    """Driver speeds (rad/s) at which each shaft's 1x line meets each torsional frequency."""
    ratios = np.abs(np.asarray(res.model.system.speed_ratios()))
    out = []
    for s, r in zip(res.model.system.shafts, ratios, strict=True):
        for w in res.torsional:
            out.append({"shaft": s.name, "frequency": float(w), "driver_speed": float(w / r)})
    return out


def _finite(tree: Any) -> Any:
    def check(x):
        if isinstance(x, float) and not math.isfinite(x):
            raise NonFiniteResultError(f"transient report: a result is not finite ({x}).")
        return x

    if isinstance(tree, dict):
        return {k: _finite(v) for k, v in tree.items()}
    if isinstance(tree, list):
        return [_finite(v) for v in tree]
    return check(tree)


def summary_dict(res: TransientResults) -> dict[str, Any]:
    """The numbers of the report (engineering units), JSON-ready."""
    rpm = units.rad_s_to_rpm
    m = res.model
    out: dict[str, Any] = {
        "kind": "transient",
        "model": m.name,
        "torsional_natural_frequencies_cpm": [float(x) for x in units.rad_s_to_rpm(res.torsional)],
    }
    run = res.run_up
    if run is not None:
        probes = {}
        for p in m.probes:
            r, s, t = run.peak(p.name)
            probes[p.name] = {
                "max_peak_to_peak_um": float(units.m_to_um(2 * r)),
                "at_driver_rpm": float(rpm(s)),
                "at_time_s": float(t),
            }
        meshes = {}
        for k, g in enumerate(m.system.gears):
            f = np.abs(np.asarray(run.mesh_forces)[:, k])
            i = int(np.argmax(f))
            meshes[f"{g.driving_shaft} -> {g.driven_shaft}"] = {
                "max_dynamic_force_N": float(f[i]),
                "at_driver_rpm": float(rpm(run.speeds[i])),
            }
        out["run_up"] = {
            "driver_rpm": [float(rpm(res.profile.speed0)), float(rpm(res.profile.speed1))],
            "duration_s": float(res.profile.duration),
            "step_s": float(run.step),
            "steps": int(np.prod(run.plan)),
            "scheme": run.scheme,
            "modes": run.n_modes,
            "reduction_error": None
            if run.reduction_error is None
            else {p.name: float(e) for p, e in zip(m.probes, run.reduction_error, strict=True)},
            "max_relative_residual": float(np.max(run.residual)),
            "probes": probes,
            "gear_meshes": meshes,
            "torsional_crossings_driver_rpm": [
                {
                    "shaft": c["shaft"],
                    "frequency_cpm": float(units.rad_s_to_rpm(c["frequency"])),
                    "driver_rpm": float(rpm(c["driver_speed"])),
                }
                for c in crossings(res)
                if res.profile.speed_bounds()[0]
                <= c["driver_speed"]
                <= res.profile.speed_bounds()[1]
            ],
        }
    st = res.startup
    if st is not None:
        ratios, mesh_ratios = st.peak_ratios()
        peaks = np.asarray(st.peak_torques())
        worst = int(np.argmax(ratios))
        w_end = float(st.motor_speed[-1])
        reach = np.flatnonzero(np.asarray(st.motor_speed) >= 0.95 * w_end)
        out["startup"] = {
            "drive": res.settings.description,
            "duration_s": float(res.settings.duration),
            "step_s": float(st.step),
            "final_motor_rpm": float(rpm(w_end)),
            "time_to_95_percent_speed_s": float(st.times[reach[0]]) if reach.size else None,
            "max_relative_residual": float(np.max(st.residual)),
            "worst_element": {
                "shaft": st.element_labels[worst][0],
                "element_from_node": st.element_labels[worst][1],
                "peak_torque_Nm": float(peaks[worst]),
                "ratio_to_rated": float(ratios[worst]),
                "torque_peaks_above_rated": st.cycles_above(worst, float(st.rated_torques[worst])),
            },
            "gear_meshes": {
                lab: {"peak_torque_Nm": float(p), "ratio_to_rated": float(q)}
                for lab, p, q in zip(
                    st.mesh_labels, st.peak_mesh_torques(), mesh_ratios, strict=True
                )
            },
            "resonance_passages": [
                {
                    **{k: v for k, v in p.items() if k != "motor_speed"},
                    "frequency_cpm": float(rpm(p["frequency"])),
                    "motor_rpm": float(rpm(p["motor_speed"])),
                }
                for p in st.passages(
                    res.torsional,
                    np.abs(np.asarray(res.model.system.speed_ratios()))
                    / abs(float(res.model.system.speed_ratios()[0])),
                    res.settings.motor[2],
                )
            ],
        }
    return _finite(out)


def check_out_dir(out_dir: str | pathlib.Path) -> pathlib.Path:
    """As ``jaxrotor.report.check_out_dir``, for the files of a transient report."""
    return check_report_folder(out_dir, _FILES)


#: Most rows of a CSV history: every k-th saved sample beyond it (the figures use them all).
CSV_ROWS = 4000


def _csv(path: pathlib.Path, cols: list[str], data: list[np.ndarray]) -> None:
    header = ",".join(f'"{c}"' for c in cols)
    arr = np.column_stack(data)
    arr = arr[:: max(1, -(-len(arr) // CSV_ROWS))]
    np.savetxt(path, arr, delimiter=",", header=header, comments="", fmt="%.10g")


def markdown(res: TransientResults, summary: dict[str, Any], figs: list[str]) -> str:
    m = res.model
    lines = [f"# jaxrotor transient report: {m.name}", "", m.description, ""]
    lines.append(
        "- torsional natural frequencies (gear centres fixed): "
        + ", ".join(f"{x:.0f} cpm" for x in summary["torsional_natural_frequencies_cpm"])
    )
    ru = summary.get("run_up")
    if ru:
        lines += ["", "## Run-up", ""]
        lines.append(
            f"- {ru['driver_rpm'][0]:.0f} -> {ru['driver_rpm'][1]:.0f} rpm (driver) in "
            f"{ru['duration_s']:g} s, constant acceleration; {ru['steps']} steps of "
            f"{ru['step_s'] * 1e6:.2f} us ({ru['scheme']}), "
            + (f"{ru['modes']} modes + static correction" if ru["modes"] else "full model")
            + f"; largest step residual {ru['max_relative_residual']:.1e}"
        )
        if ru["reduction_error"]:
            lines.append(
                "- reduction error (steady response, reduced vs full): "
                + ", ".join(f"{k} {v:.2e}" for k, v in ru["reduction_error"].items())
            )
        for c in ru["torsional_crossings_driver_rpm"]:
            lines.append(
                f"- the {c['shaft']} 1x line crosses {c['frequency_cpm']:.0f} cpm at "
                f"{c['driver_rpm']:.0f} rpm (driver)"
            )
        lines += ["", "| probe | max p-p (µm) | at driver rpm |", "|---|---|---|"]
        for name, p in ru["probes"].items():
            lines.append(f"| {name} | {p['max_peak_to_peak_um']:.4f} | {p['at_driver_rpm']:.0f} |")
        for name, g in ru["gear_meshes"].items():
            lines.append(
                f"- gear mesh {name}: largest dynamic force {g['max_dynamic_force_N']:.1f} N at "
                f"{g['at_driver_rpm']:.0f} rpm"
            )
    su = summary.get("startup")
    if su:
        w = su["worst_element"]
        lines += ["", "## Torsional start-up", "", f"- drive: {su['drive']}"]
        lines.append(
            f"- {su['duration_s']:g} s, step {su['step_s'] * 1e6:.2f} us; final motor speed "
            f"{su['final_motor_rpm']:.0f} rpm"
            + (
                f", 95 % of it after {su['time_to_95_percent_speed_s']:.3f} s"
                if su["time_to_95_percent_speed_s"] is not None
                else ""
            )
        )
        lines.append(
            f"- largest shaft torque: {w['peak_torque_Nm']:.0f} N m = {w['ratio_to_rated']:.2f} "
            f"x rated, in the {w['shaft']} element from node {w['element_from_node']}; "
            f"{w['torque_peaks_above_rated']} torque peaks (local maxima) above rated"
        )
        for name, g in su["gear_meshes"].items():
            lines.append(
                f"- gear mesh {name}: peak {g['peak_torque_Nm']:.0f} N m = "
                f"{g['ratio_to_rated']:.2f} x rated"
            )
        for p in su["resonance_passages"]:
            lines.append(
                f"- {p['line']} meets {units.rad_s_to_rpm(p['frequency']):.0f} cpm at "
                f"{p['time']:.3f} s (motor {p['motor_rpm']:.0f} rpm)"
            )
    lines += [""] + [f"![{n}]({n}.png)" for n in figs]
    return "\n".join(lines) + "\n"


def write_transient_report(
    res: TransientResults,
    out_dir: str | pathlib.Path,
    progress: Callable[[str], None] | None = None,
) -> pathlib.Path:
    """Write the report folder atomically (module docstring)."""
    from . import transient_figures

    say = progress or (lambda msg: None)
    out = check_out_dir(out_dir)
    summary = summary_dict(res)
    say(f"[report] writing to {out}/")
    return write_report_folder(
        out,
        summary,
        figures=lambda: transient_figures.figures(res),
        markdown=lambda names: markdown(res, summary, names),
        close=transient_figures.close,
        data=lambda tmp: _write_histories(res, tmp),
    )


def _write_histories(res: TransientResults, tmp: pathlib.Path) -> None:
    """``runup.csv`` and ``startup.csv`` (those computed) into the folder ``tmp``."""
    rpm = units.rad_s_to_rpm
    if res.run_up is not None:
        run = res.run_up
        cols, data = ["time [s]", "driver_rpm"], [np.asarray(run.times), rpm(run.speeds)]
        for p in res.model.probes:
            o = np.asarray(run.orbit(p.name))
            cols += [f"{p.name} u [um]", f"{p.name} v [um]"]
            data += [units.m_to_um(o[:, 0]), units.m_to_um(o[:, 1])]
        for k, g in enumerate(res.model.system.gears):
            cols.append(f"mesh {g.driving_shaft}->{g.driven_shaft} force [N]")
            data.append(np.asarray(run.mesh_forces)[:, k])
        _csv(tmp / "runup.csv", cols, data)
    if res.startup is not None:
        st = res.startup
        cols = ["time [s]", "motor_rpm", "motor torque [N m]", "load torque [N m]"]
        data = [
            np.asarray(st.times),
            rpm(st.motor_speed),
            np.asarray(st.motor_torque),
            np.asarray(st.load_torque)[:, 0],
        ]
        for j, (s, nd) in enumerate(st.element_labels):
            cols.append(f"{s} element {nd}-{nd + 1} torque [N m]")
            data.append(np.asarray(st.element_torques)[:, j])
        for j, lab in enumerate(st.mesh_labels):
            cols.append(f"mesh {lab} torque [N m]")
            data.append(np.asarray(st.mesh_torques)[:, j])
        _csv(tmp / "startup.csv", cols, data)
