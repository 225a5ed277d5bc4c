r"""Normalised sensitivities of peak responses to every model parameter, ranked and named.

For each probe's peak orbit radius ``P`` (``jaxrotor.design.objectives``) and every scalar parameter
``p`` of the model — each leaf of ``(system, unbalances)``, array leaves element by element —
the normalised (logarithmic) sensitivity is

    S = d ln P / d ln p = (p / P) dP/dp,

the % change of the peak per % change of the parameter. All of them come from
``jax.jacrev`` over the probes: one reverse pass per probe, every parameter at once
(:func:`jaxrotor.design.objectives.peak_radius_grad`).

Parameters are named by their pytree key paths, with the system prefix dropped and the element
index of array leaves appended: ``"bearings[2].kxx"``, ``"gears[0].stiffness"``,
``"shafts[0].outer_diameters[5]"``, ``"shafts[1].material.E"``, ``"unbalances[0].magnitude"``.
``Parameter.where`` says what the component is (``"Bearing driven node 1"``).

Where ``ln p`` does not make sense the entry is scaled differently; ``Parameter.kind`` says how:

* ``"log"``: ``p != 0``; ``S = p dP/dp / P`` (for ``p < 0`` this is the change per relative
  change of ``|p|``, sign kept).
* ``"angle"``: angles (unbalance, pressure and centre-line angles; names ending in ``angle``):
  ``S = dP/dtheta / P`` per radian.
* ``"reference"``: ``p = 0`` (a cross-coupled stiffness, an absent damping). The log
  sensitivity is undefined (it is 0 times a finite derivative), so the absolute derivative is
  scaled by a reference value: ``S = p_ref dP/dp / P``, the relative change of the peak if the
  parameter grew from 0 to ``p_ref``, to first order. ``p_ref`` is taken from ``reference_scales``
  (glob patterns on names) or else is the largest ``|value|`` of the same family in the same
  component: the stiffnesses ``k..`` (or dampings ``c..``) of that bearing, the same field of that
  shaft, etc.
* ``"skipped"``: ``p = 0`` with no reference (e.g. a mesh damping of 0 with no
  ``reference_scales`` entry, the bores of solid shafts): ``S = NaN``, listed separately.

Reference: Saltelli et al., *Global Sensitivity Analysis: The Primer* (Wiley 2008), ch. 1 for
the normalised local sensitivity; physics notes section 1.3 for the chiller's unknowns.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import jax
import numpy as np
from jax.typing import ArrayLike

from ..model.case import Model, Probe
from ..model.components import Unbalance
from ..model.system import System
from . import objectives

if TYPE_CHECKING:
    from matplotlib.axes import Axes

KINDS = ("log", "angle", "reference", "skipped")


class Parameter(NamedTuple):
    """One scalar model parameter: a leaf of ``(system, unbalances)`` or one of its entries."""

    name: str  #: key path, e.g. "bearings[2].kxx" or "shafts[0].lengths[3]"
    leaf: int  #: index into ``jax.tree_util.tree_leaves((system, unbalances))``
    index: tuple[int, ...]  #: entry of the leaf (``()`` for a scalar leaf)
    value: float  #: current value (SI)
    where: str  #: the component, e.g. "Bearing driven node 1"
    kind: str  #: "log", "angle", "reference" or "skipped" (see the module docstring)
    scale: float  #: p (log), 1 rad (angle), p_ref (reference), NaN (skipped)


# ----------------------------------------------------------------------------- naming
def _key_name(path) -> str:
    return jax.tree_util.keystr(path)


def _component(system: System, unbalances, head: str) -> str:
    """Human description of the component at a name head like "bearings[2]"."""
    m = re.match(r"(\w+)\[(\d+)\]", head)
    if not m:
        return head
    field, i = m.group(1), int(m.group(2))
    if field == "unbalances":
        u = unbalances[i]
        return f"Unbalance {u.shaft} node {u.node}"
    obj = getattr(system, field)[i]
    if field == "shafts":
        return f"Shaft {obj.name}"
    if field == "disks":
        return f"Disk {obj.shaft} node {obj.node}"
    if field == "bearings":
        return f"Bearing {obj.shaft} node {obj.node}"
    if field == "inter_shaft_bearings":
        return (
            f"Inter-shaft bearing {obj.shaft_a} node {obj.node_a} / {obj.shaft_b} node "
            f"{obj.node_b}"
        )
    if field == "gears":
        return (
            f"Gear mesh {obj.driving_shaft} node {obj.driving_node} -> {obj.driven_shaft} "
            f"node {obj.driven_node}"
        )
    return head


def _family(name: str) -> tuple[str, str]:
    """(component head, family) of a name: siblings whose magnitudes give a reference scale."""
    base = re.sub(r"\[\d+\]$", "", name)  # drop an element index
    head, _, field = base.rpartition(".")
    if re.fullmatch(r"[kc](xx|xy|yx|yy)", field):
        field = field[0]  # the stiffnesses (or dampings) of one bearing form a family
    return head, field


def glob_pattern(pattern: str) -> re.Pattern:
    """Glob with ``*`` and ``?`` only: brackets are literal (``bearings[*].kxx``)."""
    out = "".join(".*" if c == "*" else "." if c == "?" else re.escape(c) for c in pattern)
    return re.compile(out + r"\Z")


def _matches(patterns, name: str) -> bool:
    return any(glob_pattern(p).match(name) for p in patterns)


def parameters(
    system: System,
    unbalances: Sequence[Unbalance],
    *,
    reference_scales: Mapping[str, float] | None = None,
) -> tuple[Parameter, ...]:
    """Every scalar parameter of ``(system, unbalances)``, in leaf order, named and classified.

    ``reference_scales``: ``{glob pattern: p_ref}`` for zero-valued parameters (and to override
    the automatic reference), e.g. ``{"gears[*].damping": 2e3}``.
    """
    unbalances = tuple(unbalances)
    refs = dict(reference_scales or {})
    leaves = jax.tree_util.tree_flatten_with_path((system, unbalances))[0]
    raw = []
    for li, (path, leaf) in enumerate(leaves):
        name = _key_name(path)
        name = name[3:].lstrip(".") if name.startswith("[0]") else "unbalances" + name[3:]
        arr = np.asarray(leaf, dtype=np.float64)
        for idx in np.ndindex(arr.shape):
            full = name + "".join(f"[{i}]" for i in idx)
            raw.append((full, li, tuple(int(i) for i in idx), float(arr[idx])))
    fam_max: dict[tuple[str, str], float] = {}
    for full, *_, v in raw:
        key = _family(full)
        fam_max[key] = max(fam_max.get(key, 0.0), abs(v))
    out = []
    for full, li, idx, v in raw:
        head = full.split(".")[0]
        where = _component(system, unbalances, head)
        user = [s for p, s in refs.items() if glob_pattern(p).match(full)]
        if re.sub(r"\[\d+\]$", "", full).endswith("angle"):
            kind, scale = "angle", 1.0
        elif user:
            kind, scale = ("reference", float(user[-1])) if v == 0 else ("log", v)
        elif v != 0:
            kind, scale = "log", v
        elif fam_max[_family(full)] > 0:
            kind, scale = "reference", fam_max[_family(full)]
        else:
            kind, scale = "skipped", math.nan
        out.append(Parameter(full, li, idx, v, where, kind, scale))
    return tuple(out)


def flatten(tree: Any, params: Sequence[Parameter], *, batch_dims: int = 0) -> np.ndarray:
    """Entries of a gradient pytree (shaped like ``(system, unbalances)``, with ``batch_dims``
    leading axes on every leaf) in the order of ``params``: shape (*batch, len(params))."""
    leaves = [np.asarray(x) for x in jax.tree_util.tree_leaves(tree)]
    cols = [leaves[p.leaf][(Ellipsis, *p.index)] if p.index else leaves[p.leaf] for p in params]
    if not cols:
        return np.zeros(np.shape(leaves[0])[:batch_dims] + (0,))
    return np.stack(cols, axis=-1)


# ----------------------------------------------------------------------------- results
class Sensitivity(NamedTuple):
    """Sensitivities of several probes' peaks (arrays are (n_probes, n_params) unless noted).

    Attributes:
      probes: probe labels.
      peaks: (n_p,) peak orbit radius (m); ``peak_speeds``: (n_p,) its driving speed (rad/s).
      parameters: the ``Parameter`` of each column.
      derivatives: ``dP/dp`` (SI).
      normalised: ``S`` (see the module docstring; NaN for "skipped").
      method: the peak definition (``jaxrotor.design.objectives.METHODS``).
    """

    probes: tuple[str, ...]
    peaks: np.ndarray
    peak_speeds: np.ndarray
    parameters: tuple[Parameter, ...]
    derivatives: np.ndarray
    normalised: np.ndarray
    method: str

    def _probe_index(self, probe: int | str) -> int:
        if isinstance(probe, str):
            if probe not in self.probes:
                raise ValueError(f"probe {probe!r} is not one of {list(self.probes)}.")
            return self.probes.index(probe)
        return int(probe)

    def ranked(self, probe: int | str = 0, top: int | None = None) -> list[dict[str, Any]]:
        """Parameters ranked by ``|S|`` for one probe (skipped ones left out)."""
        i = self._probe_index(probe)
        s = self.normalised[i]
        order = [j for j in np.argsort(-np.abs(np.nan_to_num(s, nan=-1.0))) if np.isfinite(s[j])]
        rows = []
        for rank, j in enumerate(order[:top] if top else order, start=1):
            p = self.parameters[j]
            rows.append(
                {
                    "rank": rank,
                    "parameter": p.name,
                    "where": p.where,
                    "value": p.value,
                    "kind": p.kind,
                    "scale": p.scale,
                    "derivative": float(self.derivatives[i, j]),
                    "sensitivity": float(s[j]),
                }
            )
        return rows

    def skipped(self) -> list[str]:
        """Parameters without a sensitivity (zero-valued, no reference scale); runs of array
        entries are collapsed (``"shafts[0].inner_diameters[0..18]"``)."""
        return _collapse([p.name for p in self.parameters if p.kind == "skipped"])

    def table(self, probe: int | str = 0, top: int = 10) -> str:
        """Plain-text ranking for one probe."""
        i = self._probe_index(probe)
        head = (
            f"{self.probes[i]}: peak {2e6 * self.peaks[i]:.4g} um p-p at "
            f"{self.peak_speeds[i] * 30 / np.pi:.6g} rpm ({self.method})"
        )
        lines = [head, f"{'#':>3} {'S':>10}  {'kind':9} {'parameter':34} where"]
        for r in self.ranked(i, top):
            lines.append(
                f"{r['rank']:>3} {r['sensitivity']:>+10.4f}  {r['kind']:9} "
                f"{r['parameter']:34} {r['where']}"
            )
        return "\n".join(lines)


def sensitivities(
    system: System,
    unbalances: Sequence[Unbalance],
    speeds: ArrayLike,
    probes: Probe | tuple[str, int] | Sequence[Probe | tuple[str, int]],
    *,
    method: str = "refine",
    labels: Sequence[str] | None = None,
    reference_scales: Mapping[str, float] | None = None,
    include: Sequence[str] | str | Callable[[Parameter], bool] | None = None,
    temperature: float = 0.01,
    batch_size: int | None = None,
) -> Sensitivity:
    """Normalised sensitivities of each probe's peak w.r.t. all parameters (one ``jacrev``).

    Args:
      system, unbalances, speeds, probes, method, temperature, batch_size: as in
        :func:`jaxrotor.design.objectives.peak_radius`. The default ``"refine"`` is the continuous
        peak,
        whose sensitivities do not depend on where the grid points fall.
      labels: probe names (default ``"shaft:node"``).
      reference_scales: ``{glob: p_ref}`` for zero-valued parameters (see :func:`parameters`).
      include: glob patterns on names, or a predicate on ``Parameter``, to keep only some
        parameters in the result (the gradient is computed for all of them anyway).
    """
    keys, single = objectives.probe_keys(system, probes)
    unbalances = tuple(unbalances)
    g = objectives.peak_radius_grad(
        system,
        unbalances,
        speeds,
        keys,
        method=method,
        temperature=temperature,
        batch_size=batch_size,
    )
    params = parameters(system, unbalances, reference_scales=reference_scales)
    deriv = flatten((g.system, g.unbalances), params, batch_dims=1)
    keep = _selector(include)
    cols = [j for j, p in enumerate(params) if keep(p)]
    params = tuple(params[j] for j in cols)
    deriv = deriv[:, cols]
    peaks = np.asarray(g.value)
    scale = np.array([p.scale for p in params])
    with np.errstate(divide="ignore", invalid="ignore"):  # a probe that does not move: NaN
        norm = np.where(peaks[:, None] > 0, deriv * scale[None, :] / peaks[:, None], np.nan)
    if labels is None:
        labels = [f"{s}:{n}" for s, n in keys]
    if len(labels) != len(keys):
        raise ValueError(f"labels: give one label per probe ({len(keys)}), got {len(labels)}.")
    return Sensitivity(tuple(labels), peaks, np.asarray(g.speed), params, deriv, norm, method)


def _collapse(names: Sequence[str]) -> list[str]:
    """``a[0], a[1], a[2], b`` -> ``a[0..2], b`` (consecutive entries of one array leaf)."""
    out: list[str] = []
    run: tuple[str, int, int] | None = None
    for n in [*names, None]:
        m = re.fullmatch(r"(.*)\[(\d+)\]", n) if n is not None else None
        if run and m and m.group(1) == run[0] and int(m.group(2)) == run[2] + 1:
            run = (run[0], run[1], int(m.group(2)))
            continue
        if run:
            span = f"{run[1]}" if run[1] == run[2] else f"{run[1]}..{run[2]}"
            out.append(f"{run[0]}[{span}]")
            run = None
        if m:
            run = (m.group(1), int(m.group(2)), int(m.group(2)))
        elif n is not None:
            out.append(n)
    return out


def _selector(include) -> Callable[[Parameter], bool]:
    if include is None:
        return lambda p: True
    if callable(include):
        return include
    pats = [include] if isinstance(include, str) else list(include)
    return lambda p: _matches(pats, p.name)


# ----------------------------------------------------------------------------- report
def sensitivity_report(
    model: Model,
    *,
    probes: Sequence[str] | None = None,
    n_speeds: int = 200,
    speed_range: tuple[float, float] | None = None,
    method: str = "refine",
    top: int = 10,
    reference_scales: Mapping[str, float] | None = None,
    include: Sequence[str] | str | Callable[[Parameter], bool] | None = None,
) -> dict[str, Any]:
    """Ranked peak sensitivities of a ``jaxrotor.model.case.Model``, as plain (JSON-ready) data.

    Args:
      model: the model; its ``probes`` (or the named subset ``probes``) are analysed over
        ``speed_range`` (rad/s; default ``model.speed_range``) on ``n_speeds`` points.
      method, reference_scales, include: as in :func:`sensitivities`.
      top: parameters listed per probe.

    Returns ``{"model", "method", "speed_range_rpm", "n_speeds", "skipped", "probes": [{"probe",
    "shaft", "node", "peak_um_pp", "peak_speed_rpm", "top": [{"rank", "parameter", "where",
    "value", "kind", "scale", "derivative", "sensitivity"}, ...]}, ...]}``; format it with
    :func:`format_report`.
    """
    chosen = model.probes if probes is None else tuple(model.probe(p) for p in probes)
    if not chosen:
        raise ValueError(
            f"sensitivity_report: model {model.name!r} has no probes; give some "
            f"(Model(probes=...))."
        )
    rng = speed_range if speed_range is not None else model.speed_range
    if rng is None:
        raise ValueError(
            f"sensitivity_report: model {model.name!r} has no speed_range; pass "
            f"speed_range=(lo, hi) in rad/s."
        )
    if not (isinstance(n_speeds, int) and n_speeds >= 3):
        raise ValueError(f"n_speeds: must be an int >= 3, got {n_speeds!r}.")
    speeds = np.linspace(float(rng[0]), float(rng[1]), n_speeds)
    sens = sensitivities(
        model.system,
        model.unbalances,
        speeds,
        [(p.shaft, p.node) for p in chosen],
        method=method,
        labels=[p.name for p in chosen],
        reference_scales=reference_scales,
        include=include,
    )
    out = []
    for i, p in enumerate(chosen):
        out.append(
            {
                "probe": p.name,
                "shaft": p.shaft,
                "node": p.node,
                "peak_um_pp": float(2e6 * sens.peaks[i]),
                "peak_speed_rpm": float(sens.peak_speeds[i] * 30 / np.pi),
                "top": sens.ranked(i, top),
            }
        )
    return {
        "model": model.name,
        "method": method,
        "speed_range_rpm": [float(rng[0] * 30 / np.pi), float(rng[1] * 30 / np.pi)],
        "n_speeds": n_speeds,
        "skipped": sens.skipped(),
        "probes": out,
    }


def format_report(report: Mapping[str, Any]) -> str:
    """Plain-text rendering of :func:`sensitivity_report` output."""
    lo, hi = report["speed_range_rpm"]
    lines = [
        f"Peak sensitivities d ln(peak)/d ln(p), model {report['model']!r}, "
        f"{lo:.6g}-{hi:.6g} rpm, {report['n_speeds']} speeds, method {report['method']!r}"
    ]
    for pr in report["probes"]:
        lines.append("")
        lines.append(
            f"{pr['probe']} ({pr['shaft']} node {pr['node']}): peak "
            f"{pr['peak_um_pp']:.4g} um p-p at {pr['peak_speed_rpm']:.6g} rpm"
        )
        for r in pr["top"]:
            lines.append(
                f"  {r['rank']:>3} {r['sensitivity']:>+10.4f}  {r['kind']:9} "
                f"{r['parameter']:34} {r['where']}"
            )
    if report["skipped"]:
        lines.append("")
        lines.append(f"Skipped (zero value, no reference scale): {', '.join(report['skipped'])}")
    return "\n".join(lines)


def plot_sensitivities(
    sens: Sensitivity, probe: int | str = 0, *, top: int = 15, ax: Axes | None = None
) -> Axes:
    """Horizontal bar chart of the ``top`` sensitivities of one probe (matplotlib, lazy import).

    Returns the axes. Bars: ``S`` (per cent of peak per per cent of parameter; per radian for
    angles; per reference value for zero-valued parameters, hatched).
    """
    import matplotlib.pyplot as plt

    i = sens._probe_index(probe)
    rows = sens.ranked(i, top)[::-1]
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 0.3 * len(rows) + 1.2))
    vals = [r["sensitivity"] for r in rows]
    bars = ax.barh(range(len(rows)), vals, color=["tab:red" if v > 0 else "tab:blue" for v in vals])
    for b, r in zip(bars, rows, strict=True):
        if r["kind"] == "reference":
            b.set_hatch("//")
    ax.set_yticks(range(len(rows)), [f"{r['parameter']} ({r['where']})" for r in rows], fontsize=7)
    ax.axvline(0.0, color="k", lw=0.5)
    ax.set_xlabel("d ln(peak) / d ln(p)")
    ax.set_title(
        f"{sens.probes[i]}: peak {2e6 * sens.peaks[i]:.3g} um p-p at "
        f"{sens.peak_speeds[i] * 30 / np.pi:.0f} rpm",
        fontsize=9,
    )
    return ax
