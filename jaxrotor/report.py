"""The main job: analyse a ``Model`` over its speed range and write a report folder.

``analyse`` computes (numbers only); ``write_report`` writes ``summary.json``, CSV response curves,
PNG figures and a one-page ``report.html`` (figures embedded) plus ``report.md``.

What is computed, for every probe of the model:

* the coupled and uncoupled (gear meshes removed) unbalance response over the speed grid: the
  exact peak-to-peak orbit size ``2 r_max`` and each harmonic's own p-p (``2 s1`` of its
  coefficient matrix, i.e. the response to that shaft's unbalances alone — seed Fig. 8);
* at the rated speed: the exact maximum and minimum radii, the paper's Eq. (26) values and the
  paper's "full numerical approach" (time sampling along the real trajectory) at 10, 100 and 1000
  samples per driver revolution, over one driver revolution and over the full period of the speed
  ratio (seed Table 3);
* torsional natural frequencies: of the damped coupled model at the rated speed (the bearings'
  damping holds the gear centres, so this is where the response bump appears), of the undamped
  coupled model, and of the torsion-only model (gear centres fixed); the Campbell diagram and the
  undamped critical speeds in the range.
"""

from __future__ import annotations

import dataclasses
import fractions
import json
import math
import pathlib
import re
import sys
from collections.abc import Callable
from typing import Any

import numpy as np

from . import _atomic, dofs, units
from ._background import Job
from .analysis import orbits
from .analysis.harmonic import Unbalance, unbalance_response
from .analysis.modal import campbell, critical_speeds, modal, torsional_pair
from .model.case import Model

SAMPLES_PER_REV = (10, 100, 1000)


@dataclasses.dataclass
class Results:
    """Everything ``write_report`` needs (numpy arrays, SI units)."""

    model: Model
    speeds: np.ndarray  # driving speeds (rad/s)
    ratios: np.ndarray  # signed speed ratios
    pp: dict[str, np.ndarray]  # exact p-p (m), coupled
    pp_uncoupled: dict[str, np.ndarray]
    pp_harmonic: dict[str, np.ndarray]  # (n_speeds, n_h) p-p of each harmonic alone (m)
    eq26_pp: dict[str, np.ndarray]  # 2 x Eq. (26) r_max over the grid (m)
    rated: dict[str, dict[str, Any]]  # per probe, values at the rated speed
    rated_coefficients: dict[str, np.ndarray]  # (n_h, 2, 2) at the rated speed
    torsional_hz: dict[str, list[float]]
    campbell: Any
    criticals: list[Any]
    period_revolutions: int
    solver: str = "dense"  # Response.solver of the coupled sweep (see harmonic.choose_solver)


def _period(ratio: float, max_den: int = 1000) -> int:
    """Driver revolutions after which a two-harmonic orbit repeats (denominator of the ratio)."""
    return fractions.Fraction(abs(ratio)).limit_denominator(max_den).denominator


def without_meshes(system):
    """``system`` with every element of a kind dropped in the uncoupled model (gear meshes, ...)
    zeroed (``ElementKind.zeroed``: a mesh keeps its radii, its stiffness and damping are 0).

    The same model as ``harmonic.uncoupled(system)`` (each shaft keeps its geared speed ratio,
    nothing couples the shafts; the zeroed meshes add exact zeros to K and C), but with the
    coupled system's structure, so that its sweep reuses the coupled sweep's compiled code
    instead of compiling its own. The results agree with ``uncoupled`` to rounding (a different
    elimination order in the block solver).
    """
    dropped = {
        kind.name: tuple(map(kind.zeroed, items))
        for kind, items in system.components()
        if kind.uncoupled == "drop"
    }
    return system.with_items(dropped) if dropped else system


def _coefficients(z: np.ndarray, system, probe) -> np.ndarray:
    """Orbit coefficients ``[[Re U, -Im U], [Re V, -Im V]]`` per harmonic from amplitudes
    (n_speeds, n_h, n_dof): (n_speeds, n_h, 2, 2) (``Response.coefficients``, in numpy)."""
    zz = z[:, :, dofs.translational(system.dof(probe.shaft, probe.node, 0))]
    return np.stack([zz.real, -zz.imag], axis=-1)


def _forced_response(model: Model, system, unbalances, speeds, grid, say):
    """The unbalance-response half of ``analyse``: both sweeps and the orbit values."""
    n_speeds = speeds.size
    say(
        f"[1/5] coupled unbalance response, {n_speeds} speeds x {len(system.shafts)} harmonics "
        f"({system.n_dof} DOFs; the first call compiles)"
    )
    resp = unbalance_response(system, unbalances, grid)
    say("[2/5] uncoupled response (gear meshes removed)")
    resp_u = unbalance_response(without_meshes(system), unbalances, grid)
    z, z_u = np.asarray(resp.amplitudes), np.asarray(resp_u.amplitudes)
    probes = list(model.probes)
    coef = [_coefficients(z, system, p) for p in probes]
    coef_u = [_coefficients(z_u, system, p) for p in probes]
    say("[3/5] orbits: exact radii over the grid and at the rated speed, Eq. (26), time sampling")
    pp, ppu, pph, eq26 = {}, {}, {}, {}
    rated_out, rated_coef = {}, {}
    ratios = np.asarray(resp.ratios)
    n_h = len(ratios)
    period = _period(ratios[1] / ratios[0]) if n_h == 2 else 1
    if probes:
        n = grid.size
        radii = np.asarray(orbits.max_radius_multi(np.concatenate(coef + coef_u)))
        cf = (
            orbits.closed_form_radii(
                np.concatenate([c[:, 0] for c in coef]), np.concatenate([c[:, 1] for c in coef])
            )
            if n_h == 2
            else None
        )
        r_min = (
            np.asarray(
                orbits.min_radius(
                    np.stack([c[-1, 0] for c in coef]), np.stack([c[-1, 1] for c in coef])
                )
            )
            if n_h == 2
            else None
        )
        for k, p in enumerate(probes):
            r, r_u = radii[k * n : (k + 1) * n], radii[(len(probes) + k) * n :][:n]
            pp[p.name], ppu[p.name] = 2 * r[:-1], 2 * r_u[:-1]
            pph[p.name] = 2 * np.linalg.svd(coef[k][:-1], compute_uv=False)[..., 0]
            rated_coef[p.name] = c = coef[k][-1]
            out: dict[str, Any] = {"exact_max_radius": float(r[-1])}
            if n_h == 2:
                r_max26 = np.asarray(cf.r_max)[k * n : (k + 1) * n]
                eq26[p.name] = 2 * r_max26[:-1]
                real = bool(np.asarray(cf.r_min_real)[(k + 1) * n - 1])
                out["exact_min_radius"] = float(r_min[k])
                out["eq26_max_radius"] = float(r_max26[-1])
                out["eq26_min_radius"] = (
                    float(np.asarray(cf.r_min)[(k + 1) * n - 1]) if real else None
                )
                out.update(_sampled_values(c, abs(float(ratios[1] / ratios[0])), period))
            rated_out[p.name] = out
    return resp, pp, ppu, pph, eq26, rated_out, rated_coef, ratios, period


def _modal_analyses(system, rated: float, speed_range: tuple[float, float], n_campbell: int):
    """The modal half of ``analyse``: torsional frequencies, Campbell diagram, critical speeds
    (host eigen-solves only, so it can run in a background thread)."""
    lo, hi = speed_range
    damped = modal(system, rated)
    t_coupled, t_fixed = torsional_pair(system, rated)  # one undamped eigen-solve for both
    tors = {
        "damped_at_rated": (
            damped.natural_frequencies[damped.torsional_share > 0.5][:4] / (2 * np.pi)
        ).tolist(),
        "coupled": (t_coupled / (2 * np.pi)).tolist(),
        "torsion_only": (t_fixed / (2 * np.pi)).tolist(),
    }
    camp = campbell(system, np.linspace(lo, hi, n_campbell), n_modes=16)
    crit = critical_speeds(system, (lo, hi), n_grid=n_campbell, n_modes=16)
    return tors, camp, crit


def analyse(
    model: Model,
    *,
    n_speeds: int = 600,
    speed_range: tuple[float, float] | None = None,
    n_campbell: int = 41,
    progress: Callable[[str], None] | None = None,
) -> Results:
    """Run the standard analysis of ``model`` (see the module docstring).

    Compiled work is kept to one function per analysis: the rated speed rides along with the
    speed grid in both sweeps, the uncoupled sweep reuses the coupled one's code
    (``without_meshes``), the orbit radii of every probe (coupled and uncoupled) go through one
    call, and what only numpy needs (coefficients, singular values, time sampling) runs in numpy.
    The modal half (torsional frequencies, Campbell diagram, critical speeds: host eigen-solves)
    runs in a background thread beside the forced-response half; the results do not depend on
    that (the halves share no state), and an error in either stops both.
    """
    say = progress or (lambda msg: None)
    lo, hi = speed_range or model.speed_range or (0.0, 0.0)
    if not 0 <= lo < hi:
        raise ValueError(
            f"speed range: need 0 <= lo < hi (rad/s), got ({lo}, {hi}); give the model a "
            f"speed_range or pass one (CLI: --speed-range LO HI in rpm)."
        )
    if n_speeds < 2:
        raise ValueError(f"n_speeds: need at least 2 speeds, got {n_speeds}.")
    rated = model.rated_speed if model.rated_speed is not None else hi
    system = model.system
    # A model without unbalances is valid: its forced response is zero, which a zero unbalance
    # on the driver gives through the same code (the modal part of the report is what it is for).
    unbalances = model.unbalances or (Unbalance(system.shafts[0].name, 0, 0.0),)
    speeds = np.linspace(lo, hi, n_speeds)
    grid = np.append(speeds, rated)  # the rated speed rides along: row -1
    # The modal analyses (host LAPACK, GIL released) run in a background thread while this one
    # runs the compiled sweeps and orbits: on 2 cores the two halves overlap (jaxrotor._background).
    job = Job(_modal_analyses, system, rated, (lo, hi), n_campbell, name="jaxrotor-modal")
    try:
        forced = _forced_response(model, system, unbalances, speeds, grid, say)
        say("[4/5] torsional natural frequencies, Campbell diagram, critical speeds")
        tors, camp, crit = job.result()
    except BaseException:
        job.cancel()
        raise
    resp, pp, ppu, pph, eq26, rated_out, rated_coef, ratios, period = forced
    return Results(
        model,
        speeds,
        ratios,
        pp,
        ppu,
        pph,
        eq26,
        rated_out,
        rated_coef,
        tors,
        camp,
        crit,
        period,
        solver=resp.solver,
    )


def sampled_max_radius(a: np.ndarray, b: np.ndarray, ratio: float, n: int, revs: int) -> float:
    """``orbits.sampled_max_radius`` (the paper's "full numerical approach") for one pair of
    coefficient matrices, in numpy: the largest ``|a p(th1) + b p(th2)|`` over ``th1 =
    2 pi k / n``, ``k < n revs``, ``th2 = ratio th1`` (reduced mod 2 pi before the cosines, as
    there). The report needs it at six static (n, revs) pairs; compiling six kernels for that
    would cost more than the whole evaluation."""
    k = np.arange(n * revs)
    th1 = 2 * np.pi * (k % n) / n
    turns2 = ratio * (k // n + (k % n) / n)
    th2 = 2 * np.pi * (turns2 - np.floor(turns2))
    q = a @ np.stack([np.cos(th1), np.sin(th1)]) + b @ np.stack([np.cos(th2), np.sin(th2)])
    return float(np.sqrt(np.max(np.sum(q * q, axis=0))))


def _sampled_values(c: np.ndarray, ratio: float, period: int) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for revs, key in ((1, "one_revolution"), (period, "full_period")):
        out[f"sampled_max_radius_{key}"] = {
            str(n): sampled_max_radius(c[0], c[1], ratio, n, revs) for n in SAMPLES_PER_REV
        }
    out["sampled_revolutions"] = {"one_revolution": 1, "full_period": period}
    return out


# --------------------------------------------------------------------------- writing
class NonFiniteResultError(ValueError):
    """A result of the analysis is NaN or infinite (an input far outside a physical range, or
    an overflow): no report is written, the message names the quantity."""


_REPORT_FILES = {"summary.json", "response.csv", "report.md", "report.html"}
_FIGURE = re.compile(r"[\w.\- ]+\.png")


def safe_folder_name(name: str) -> str:
    """A folder name made from a model name: safe on every file system, never a path.

    Characters other than letters, digits, ``-``, ``_`` and ``.`` become ``_`` (so ``../x``,
    ``/abs`` and NUL bytes cannot leave ``--out``), leading dots are dropped (no hidden or
    ``..`` folder), and the result is at most 100 characters; an empty result is ``model``.
    """
    s = re.sub(r"[^A-Za-z0-9._-]", "_", str(name)).lstrip(".")[:100]
    return s if s.strip("_") else "model"


def check_out_dir(out_dir: str | pathlib.Path) -> pathlib.Path:
    """Check that a report can be written to ``out_dir``, before the analysis: raise
    ``ValueError`` naming the problem (a file in the way, no permission, a name too long, or a
    folder that holds other files than a previous report: a report replaces the whole folder).
    """
    out = _atomic.check_writable_folder(out_dir)
    if out.is_dir():
        entries = sorted(p.name for p in out.iterdir())
        other = [e for e in entries if e not in _REPORT_FILES and not _FIGURE.fullmatch(e)]
        if entries and (other or "summary.json" not in entries):
            example = other[0] if other else entries[0]
            raise ValueError(
                f"output folder {str(out)!r} holds files that are not a jaxrotor report (e.g. "
                f"{example!r}); writing a report replaces the whole folder. Choose a new or "
                f"empty folder (CLI: --out, or leave out --no-subfolder)."
            )
    return out


def write_report(
    res: Results, out_dir: str | pathlib.Path, progress: Callable[[str], None] | None = None
) -> pathlib.Path:
    """Write summary.json, response CSVs, PNG figures, report.md and report.html, atomically.

    Everything is written into a temporary folder beside ``out_dir``, which then replaces
    ``out_dir`` (``jaxrotor._atomic.folder``): an error or a kill during the write leaves the
    previous report as it was. ``out_dir`` may be new, empty or hold a previous report
    (``check_out_dir``). Raises ``NonFiniteResultError`` before writing anything if a reported
    number is NaN or infinite.
    """
    from . import plot  # matplotlib only here

    say = progress or (lambda msg: None)
    out = check_out_dir(out_dir)
    summary = summary_dict(res)  # checks that every reported number is finite
    _check_finite_arrays(res)
    say(f"[5/5] writing the report to {out}/")
    with _atomic.folder(out) as tmp:
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")
        _write_csv(res, tmp / "response.csv")
        figs = plot.report_figures(res)
        names = []
        try:
            for name, fig in figs.items():
                # zlib level 3 instead of 6: half the encoding time, 4 % larger files
                fig.savefig(tmp / f"{name}.png", dpi=110, pil_kwargs={"compress_level": 3})
                names.append(name)
        finally:
            for fig in figs.values():
                plot.close(fig)
        md = _markdown(res, summary, names)
        (tmp / "report.md").write_text(md, encoding="utf-8")
        (tmp / "report.html").write_text(_html(md, tmp, names), encoding="utf-8")
    return out


def _non_finite(tree: Any, where: str) -> list[str]:
    """Paths of the non-finite numbers in a JSON-like tree."""
    if isinstance(tree, dict):
        return [b for k, v in tree.items() for b in _non_finite(v, f"{where}.{k}")]
    if isinstance(tree, list | tuple):
        return [b for j, v in enumerate(tree) for b in _non_finite(v, f"{where}[{j}]")]
    if isinstance(tree, float) and not math.isfinite(tree):
        return [f"{where} = {tree}"]
    return []


def _raise_non_finite(res: Results, bad: list[str]) -> None:
    raise NonFiniteResultError(
        f"report of model {res.model.name!r}: {len(bad)} result(s) are not finite numbers: "
        + "; ".join(bad[:4])
        + ("; ..." if len(bad) > 4 else "")
        + ". The analysis overflowed or divided by zero: an input is far outside a physical "
        "range; check the magnitudes and units of the model. No report was written."
    )


def _check_finite_arrays(res: Results) -> None:
    bad = []
    for label, d in (("p-p coupled", res.pp), ("p-p uncoupled", res.pp_uncoupled)):
        for name, v in d.items():
            if not np.all(np.isfinite(v)):
                bad.append(f"{label} at probe {name!r}")
    for name, v in res.pp_harmonic.items():
        if not np.all(np.isfinite(v)):
            bad.append(f"p-p of each harmonic at probe {name!r}")
    if bad:
        _raise_non_finite(res, bad)


def summary_dict(res: Results) -> dict[str, Any]:
    um, rpm = units.m_to_um, units.rad_s_to_rpm
    m = res.model
    probes = {}
    for p in m.probes:
        i = int(np.argmax(res.pp[p.name]))
        rv = {
            k: (float(um(v)) if isinstance(v, float) else v) for k, v in res.rated[p.name].items()
        }
        for k in list(rv):
            if k.startswith("sampled_max_radius"):
                rv[k + "_um"] = {n: float(um(x)) for n, x in rv.pop(k).items()}
            elif k.endswith("radius"):
                rv[k + "_um"] = rv.pop(k)
        probes[p.name] = {
            "shaft": p.shaft,
            "node": p.node,
            "max_peak_to_peak_um": float(um(res.pp[p.name][i])),
            "at_driver_rpm": float(rpm(res.speeds[i])),
            "max_peak_to_peak_uncoupled_um": float(um(res.pp_uncoupled[p.name].max())),
            "rated": rv,
        }
    out = {
        "model": m.name,
        "description": m.description,
        "speed_range_rpm": [float(rpm(res.speeds[0])), float(rpm(res.speeds[-1]))],
        "n_speeds": int(res.speeds.size),
        "solver": res.solver,
        "rated_driver_rpm": float(
            rpm(m.rated_speed if m.rated_speed is not None else res.speeds[-1])
        ),
        "speed_ratios": res.ratios.tolist(),
        "torsional_natural_frequencies_cpm": {
            k: [units.hz_to_cpm(f) for f in v] for k, v in res.torsional_hz.items()
        },
        "critical_speeds": [
            {
                "driver_rpm": float(rpm(c.speed)),
                "shaft": c.shaft,
                "whirl": c.whirl,
                "torsional_share": c.torsional_share,
            }
            for c in res.criticals
        ],
        "probes": probes,
        "assumptions": list(m.assumptions),
    }
    bad = _non_finite(out, "summary")
    if bad:
        _raise_non_finite(res, bad)
    return out


def headline(res: Results, summary: dict[str, Any] | None = None) -> str:
    """The few numbers an engineer looks at first, as a short aligned text table (what
    ``jaxrotor run`` and ``demo`` print before the report path): the model, the first
    torsional natural frequencies, the critical speeds in the range, and per probe the peak
    p-p response with the speed where it occurs and the radii at the rated speed."""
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


def _write_csv(res: Results, path: pathlib.Path) -> None:
    names = [p.name for p in res.model.probes]
    n_h = len(res.ratios)
    shafts = [s.name for s in res.model.system.shafts]
    cols = ["driver_rpm"]
    data = [units.rad_s_to_rpm(res.speeds)]
    for n in names:
        cols += [f"{n} p-p coupled [um]", f"{n} p-p uncoupled [um]"]
        data += [units.m_to_um(res.pp[n]), units.m_to_um(res.pp_uncoupled[n])]
        for k in range(n_h):
            cols.append(f"{n} p-p {shafts[k]} harmonic [um]")
            data.append(units.m_to_um(res.pp_harmonic[n][:, k]))
    arr = np.column_stack(data)
    header = ",".join(f'"{c}"' for c in cols)
    np.savetxt(path, arr, delimiter=",", header=header, comments="", fmt="%.10g")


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


def _markdown(res: Results, summary: dict[str, Any], figs: list[str]) -> str:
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
    lines += ["", "## Figures", ""] + [f"![{f}]({f}.png)" for f in figs]
    lines.append("")
    return "\n".join(lines)


def _html(md: str, out: pathlib.Path, figs: list[str]) -> str:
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


def stderr_progress(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)
