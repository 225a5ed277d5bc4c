"""``api617(model, spec)``: the whole API 617 lateral analysis of a model, for every bearing
case, and its PASS/FAIL verdicts (the submodules hold the methods)."""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from ... import solve
from ...analysis.harmonic import force_vectors
from ...model.case import Model, Probe
from . import cases, placement, response, sensitivity, stability, ucs, unbalance
from .spec import Api617Spec


class Verdict(NamedTuple):
    """One line of a case's PASS/FAIL table."""

    check: str
    passes: bool | None  #: None: not evaluated (no data)
    detail: str


class Api617Results(NamedTuple):
    """Everything ``api617`` computes (SI; speeds are driver speeds unless named ``shaft_``)."""

    model: Model
    spec: Api617Spec
    maps: dict  #: (shaft, case name) -> ucs.UCSMap
    response: unbalance.ResponseAnalysis
    level1: tuple  #: stability.LevelI per case (empty without stages)
    gradients: tuple  #: sensitivity.Gradient (nominal case)
    ranking: tuple  #: sensitivity.Ranked rows
    notes: tuple[str, ...]

    def verdicts(self, case: str) -> list[Verdict]:
        """The PASS/FAIL table of one bearing case."""
        modes = [m for m in self.response.modes if m.case == case]
        out = []
        sm = [p for m in modes for p in m.probes if p.margin is not None]
        bad = [
            f"{p.probe} ({p.margin.actual:.1%} < {p.margin.required:.1%})"
            for p in sm
            if not p.margin.passes
        ]
        out.append(
            Verdict(
                "separation margins",
                not bad if sm or modes else None,
                "; ".join(bad) if bad else f"{len(sm)} checked",
            )
        )
        lim = [p for m in modes for p in m.probes]
        bad = [f"{p.probe}" for p in lim if not p.within_limit]
        out.append(
            Verdict(
                "vibration limit A_vl",
                not bad if lim else None,
                "; ".join(bad) if bad else f"{len(lim)} checked",
            )
        )
        cl = [c for m in modes for c in m.clearances]
        bad = [c.name for c in cl if not c.passes]
        if not self.spec.clearances:
            out.append(Verdict("close clearances (75 %)", None, "no clearances given"))
        else:
            out.append(
                Verdict(
                    "close clearances (75 %)",
                    not bad if cl else None,
                    "; ".join(bad) if bad else f"{len(cl)} checked",
                )
            )
        lv = [x for x in self.level1 if x.case == case]
        if lv:
            x = lv[0]
            out.append(
                Verdict(
                    "Level I stability",
                    not x.screening.level2_required,
                    "; ".join(x.screening.reasons)
                    or f"log dec at Q_A {x.log_dec_a:.3f}, Q0/QA {x.ratio:.3g}",
                )
            )
        else:
            out.append(Verdict("Level I stability", None, "no stages given"))
        return out


def default_probes(model: Model, spec: Api617Spec) -> tuple[Probe, ...]:
    """The model's probes, or one at each support bearing when it has none."""
    if model.probes:
        return tuple(model.probes)
    system = model.system
    out = []
    for s in system.shafts:
        if not any(b.shaft == s.name for b in system.bearings):
            continue
        for i in placement.supports_of(system, spec, s.name):
            b = system.bearings[i]
            out.append(Probe(f"{s.name} bearing node {b.node}", s.name, b.node))
    return tuple(dict.fromkeys(out))


def api617(
    model: Model,
    spec: Api617Spec,
    *,
    n_speeds: int = 400,
    n_stiffness: int = 60,
    gradients: bool = True,
    progress: Callable[[str], None] | None = None,
) -> Api617Results:
    """The API 617 lateral analysis of ``model`` (submodule docstrings): per shaft the UCS
    map, per bearing case the damped unbalance response analysis and the Level I stability
    analysis, and (``gradients=True``) the gradients of the nominal case's margins with their
    ranking."""
    say = progress or (lambda msg: None)
    system = model.system
    plain = cases.case_systems(system, spec)
    prepared = stability.prepare(plain, spec)
    systems = prepared.zero  # the cross-coupling placeholders at 0: one structure everywhere
    stacked = cases.stack_cases(systems)
    notes = []
    say(f"[1/4] undamped critical speed maps ({len(system.shafts)} shaft(s))")
    maps = {}
    top = spec.response_span * spec.trip_speed
    ratios = np.abs(np.asarray(system.speed_ratios()))
    for s in system.shafts:
        if not any(b.shaft == s.name for b in system.bearings):
            continue
        r = float(ratios[system.shaft_index(s.name)])
        try:
            for name, sys_c in zip(spec.case_names, systems, strict=True):
                maps[(s.name, name)] = ucs.ucs_map(
                    sys_c,
                    s.name,
                    stiffness=spec.ucs_stiffness,
                    n_stiffness=n_stiffness,
                    n_modes=spec.n_modes,
                    supports=placement.supports_of(sys_c, spec, s.name),
                    speed_range=(0.0, r * top),
                )
        except ValueError as err:  # e.g. a massless stub shaft: no map, the rest goes on
            notes.append(f"no undamped critical speed map of shaft {s.name!r}: {err}")
    probes = default_probes(model, spec)
    say(f"[2/4] damped unbalance response, {len(systems)} bearing case(s)")
    resp = unbalance.analyse_response(systems, stacked, spec, probes, n_speeds, 0, prepared.n_cc)
    level1 = ()
    if spec.stages:
        say("[3/4] Level I stability")
        # the tracking's batch: one compiled refinement for both (the refinement's time grows
        # less with the batch than a compile costs)
        level1 = tuple(stability.level1(plain, spec, prepared, resp.batch))
    grads, rows = (), ()
    if gradients:
        say("[4/4] gradients of the margins")
        grads = tuple(_gradients(prepared, spec, resp, level1))
        rows = tuple(sensitivity.ranked(list(grads), system))  # the model's own system
    return Api617Results(model, spec, maps, resp, level1, grads, rows, tuple(notes) + resp.notes)


def _gradients(prepared, spec, resp, level1) -> list:
    """The nominal case's margins and their gradients: the first forward mode's log decrement
    at Q_A, and per critical speed the AF and separation margin at the probe with the largest
    AF. Gradients are shaped like the model's system (the cross-coupling placeholders
    dropped)."""
    system, n_cc = prepared.zero[0], prepared.n_cc
    out = []
    if level1:
        lv = level1[0]
        sys_cc = prepared.at_qa[0]
        lam, phi = lv.pair_a
        solver = solve.choose_solver(sys_cc)
        value, _, g = sensitivity.log_dec_gradient(sys_cc, spec.max_speed, lam, phi, solver, n_cc)
        out.append(
            sensitivity.Gradient(
                "log dec at Q_A (Level I)", value, sensitivity.drop_cross_coupling(g, n_cc)
            )
        )
    ratios = np.abs(np.asarray(system.speed_ratios()))
    for m in resp.modes:
        if m.case != spec.nominal_name:
            continue
        checks = [p for p in m.probes if p.af is not None]
        if not checks:
            continue
        p = max(checks, key=lambda x: x.af)
        probe = next(x for x in resp.probes if x.name == p.probe)
        r = float(ratios[system.shaft_index(probe.shaft)])
        h = system.shaft_index(m.shaft)
        f = np.asarray(force_vectors(system, m.placement.unbalances()))[h]
        dofs = response.location_dofs(system, [(probe.shaft, probe.node)])[0]
        rh = float(ratios[h])
        pts = sensitivity.af_points(
            system,
            f,
            rh,
            dofs,
            response.solver_name(system),
            (p.peak_speed / r, p.lower / r, p.upper / r),
        )
        vals, (g_af, g_sm), _ = sensitivity.af_sm_gradients(
            system, f, rh, dofs, pts, spec.min_speed * r, spec.max_speed * r
        )
        label = f"mode {m.mode + 1} ({m.shaft}) at {p.probe}"
        out.append(
            sensitivity.Gradient(
                f"AF, {label}", float(vals[0]), sensitivity.drop_cross_coupling(g_af, n_cc)
            )
        )
        out.append(
            sensitivity.Gradient(
                f"SM margin, {label}", float(vals[1]), sensitivity.drop_cross_coupling(g_sm, n_cc)
            )
        )
    return out
