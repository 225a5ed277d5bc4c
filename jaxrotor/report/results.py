"""The standard analysis of a ``Model`` (``analyse``): what a report shows, as numbers.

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
  undamped critical speeds in the range;
* when the model has gear excitations (``Model.gear_excitations``): the dynamic mesh force, the
  dynamic factor, the bearing forces and the orbits with every harmonic
  (``jaxrotor.report.gear_results``).
"""

from __future__ import annotations

import contextlib
import dataclasses
import fractions
import sys
from collections.abc import Callable
from typing import Any

import numpy as np

from .. import dofs
from .._background import XLA_LOCK, Job
from ..analysis import orbits
from ..analysis.harmonic import Unbalance, unbalance_response
from ..analysis.modal import (
    Campbell,
    CriticalSpeed,
    campbell,
    critical_speeds,
    modal,
    torsional_pair,
)
from ..analysis.modal.eigen import load_host_lapack
from ..assembly import assembly_uses_lapack
from ..model.case import Model
from ..model.system import System
from .gear_results import GearResults, analyse_gears, mesh_campbell_modes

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
    campbell: Campbell
    criticals: list[CriticalSpeed]
    period_revolutions: int
    solver: str = "dense"  # Response.solver of the coupled sweep (see harmonic.choose_solver)
    gears: GearResults | None = None  # Model.gear_excitations' results (report.gear_results)


def _period(ratio: float, max_den: int = 1000) -> int:
    """Driver revolutions after which a two-harmonic orbit repeats (denominator of the ratio)."""
    return fractions.Fraction(abs(ratio)).limit_denominator(max_den).denominator


def without_meshes(system: System) -> System:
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


def _modal_analyses(
    system, rated: float, speed_range: tuple[float, float], n_campbell: int, mesh_modes: int = 0
):
    """The modal half of ``analyse``: torsional frequencies, Campbell diagram, critical speeds,
    and with ``mesh_modes`` a Campbell diagram of that many modes for the tooth-mesh lines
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
    mesh = (
        campbell(system, np.linspace(lo, hi, n_campbell), n_modes=mesh_modes)
        if mesh_modes
        else None
    )
    return tors, camp, crit, mesh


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
    # Nothing may be imported in the worker thread (an import there while this thread imports
    # can deadlock on Python's module locks): load the host LAPACK entry points here first.
    load_host_lapack()
    # Where the modal half's assembly calls LAPACK, the compiled calls of this half do not run
    # beside it (they would both wait on XLA's thread pool: jaxrotor._background.XLA_LOCK); the
    # host eigen-solves still overlap them. The check lowers the assembly, whose trace the
    # modal half's first call then reuses.
    apart = XLA_LOCK if assembly_uses_lapack(system, "synchronous") else contextlib.nullcontext()
    job = Job(
        _modal_analyses,
        system,
        rated,
        (lo, hi),
        n_campbell,
        mesh_campbell_modes(model),
        name="jaxrotor-modal",
    )
    try:
        with apart:
            forced = _forced_response(model, system, unbalances, speeds, grid, say)
            gears = None
            if model.gear_excitations is not None:
                say("[3/5] gear excitations: runout and transmission-error harmonics")
                gears = analyse_gears(model, speeds, rated)
        say("[4/5] torsional natural frequencies, Campbell diagram, critical speeds")
        tors, camp, crit, camp_mesh = job.result()
        if gears is not None:
            gears.campbell = camp_mesh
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
        gears=gears,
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


def stderr_progress(msg: str) -> None:
    """A ``progress`` callback of :func:`analyse` that prints each step to ``sys.stderr``."""
    print(msg, file=sys.stderr, flush=True)
