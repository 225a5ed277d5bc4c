"""Campbell data over a grid of driving speeds, and the MAC tracking of branches between
consecutive speeds (package docstring, "Campbell tracking")."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from ..._background import shared_map
from ..._validate import speed_values
from ...assembly import check_speed_range
from ...model.system import System
from .checks import check_frequency_rule, check_min_frequency, check_n_modes, raise_non_finite
from .labels import whirl_sign
from .modes import damping_measures
from .one_speed import Host, solve_host
from .per_mode import describe, evaluation, solve_per_mode

_CHUNK = 16  # Campbell speeds solved (possibly by two threads) before their shapes are dropped


def _mac_np(M: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Mass-weighted MAC between the columns of a (n, p) and b (n, q): shape (p, q) (the host
    side of the Campbell tracking)."""
    Ma = M @ a
    cross = np.abs(np.conj(Ma).T @ b) ** 2
    ea = np.real(np.sum(np.conj(a) * Ma, axis=0))
    eb = np.real(np.sum(np.conj(b) * (M @ b), axis=0))
    return cross / (ea[:, None] * eb[None, :])


class Campbell(NamedTuple):
    """Campbell data over a grid of driving speeds.

    Arrays have shape (n_speeds, n_modes). Without tracking, column j is the j-th lowest mode at
    each speed; with ``track=True`` a column follows one branch by MAC. Entries are NaN (``whirl``
    0) where a speed has no mode for that column (fewer oscillating modes than ``n_modes``).
    ``speeds`` are driving speeds (rad/s) and ``speed_ratios`` the signed shaft ratios, so shaft s
    runs at ``|speed_ratios[s]| speeds`` (its 1x line). ``mac`` (tracked only): the MAC of each
    entry with the previous speed's entry in the same column (NaN in the first row and where a
    column holds no mode, or a mode new to the column); ``None`` without tracking.
    ``frequency_rule`` and ``element_frequencies`` (n_speeds, n_modes): how frequency-dependent
    elements were evaluated, as in ``Modes`` (``None`` without such elements).
    ``forward_share`` and ``whirl`` judge each shaft's whirl against its own spin;
    ``forward_share_global`` and ``whirl_global`` against the global +Z axis, as ROSS does (a
    counter-rotating shaft's forward whirl is backward there; ``Modes.whirl_global``,
    docs/ross.md). ``jaxrotor.plot.campbell_diagram(whirl_frame=...)`` draws either.
    """

    speeds: np.ndarray
    frequencies: np.ndarray
    damping_ratios: np.ndarray
    log_decrements: np.ndarray
    torsional_share: np.ndarray
    forward_share: np.ndarray
    whirl: np.ndarray
    speed_ratios: np.ndarray
    mac: np.ndarray | None = None
    frequency_rule: str | float | None = None
    element_frequencies: np.ndarray | None = None
    forward_share_global: np.ndarray | None = None
    whirl_global: np.ndarray | None = None


def _track(mac: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Greedy MAC assignment between consecutive speeds.

    Args:
      mac: (n_speeds, m, m) MAC of previous-speed mode k (rows) with mode j (columns), -1 where
        either is not a mode.
      valid: (n_speeds, m).

    Returns:
      ``order`` (n_speeds, m): the frequency index shown in each column; ``score`` (n_speeds, m):
      the MAC behind each entry (NaN for none).
    """
    n_s, m = valid.shape
    order = np.tile(np.arange(m), (n_s, 1))
    score = np.full((n_s, m), np.nan)
    for i in range(1, n_s):
        col_of_prev = np.empty(m, dtype=int)
        col_of_prev[order[i - 1]] = np.arange(m)
        c = mac[i]
        flat = np.argsort(-c, axis=None, kind="stable")
        used_prev, used_cur = np.zeros(m, bool), np.zeros(m, bool)
        row = np.full(m, -1)
        for f in flat:
            k, j = divmod(int(f), m)
            if c[k, j] < 0:
                break
            if used_prev[k] or used_cur[j]:
                continue
            used_prev[k] = used_cur[j] = True
            row[col_of_prev[k]] = j
            score[i, col_of_prev[k]] = c[k, j]
        free_cols = np.flatnonzero(row < 0)
        row[free_cols] = np.flatnonzero(~used_cur)  # new or vanished modes, in frequency order
        order[i] = row
    return order, score


def campbell(
    system: System,
    speeds: ArrayLike,
    *,
    n_modes: int = 12,
    damped: bool = True,
    min_frequency: float | None = None,
    track: bool = False,
    frequency: str | float = "synchronous",
) -> Campbell:
    """Modes over a grid of driving speeds (rad/s), one eigen-solve per speed.

    Args:
      system: the rotor train.
      speeds: driving speeds (rad/s, >= 0), any order (tracking follows the given order).
      n_modes: modes per speed (the n_modes lowest oscillating modes).
      damped: include C (``False``: undamped, gyroscopics kept).
      min_frequency: oscillation threshold (rad/s), as in ``modal``.
      track: reorder the columns so that each follows a branch by MAC between consecutive
        speeds (package docstring) instead of frequency order. Branches may leave or enter the
        window of the n_modes lowest modes; a column whose branch leaves hands over to the
        entering one (its ``mac`` entry shows the break).
      frequency: where frequency-dependent elements are evaluated, as in ``modal``:
        ``"synchronous"`` (default), ``"mode"`` (per mode and speed, iterated to
        ``w = Im(lambda)``; several eigen-solves per mode) or a fixed frequency (rad/s).

    Peak memory: two speeds' (2 n_dof)^2 eigenvectors, 16 speeds' ``n_dof x n_modes`` shapes
    and mass matrices (``track`` only), plus ``n_speeds x n_modes`` results and
    ``n_speeds x n_modes^2`` MAC values. The grid goes speed by speed through the host
    eigen-solve that ``modal`` and ``critical_speeds`` use too (LAPACK; the matrices from the
    compiled ``assemble``, which compiles once per system structure, whatever the grid length,
    ``n_modes``, ``damped``, ``min_frequency`` and ``track``); eigenvectors are kept for the
    ``n_modes`` lowest modes only.

    Example:
      >>> import jaxrotor as jr, numpy as np
      >>> shaft = jr.Shaft("rotor", lengths=[0.25] * 4, outer_diameters=[0.05] * 4)
      >>> sys = jr.System(shafts=[shaft], bearings=[jr.Bearing("rotor", n, kxx=1e7, kyy=1e7)
      ...                                           for n in (0, 4)])
      >>> camp = jr.campbell(sys, np.linspace(0.0, 1000.0, 5), n_modes=4)
      >>> camp.frequencies.shape, camp.speed_ratios.tolist()
      ((5, 4), [1.0])
    """
    check_n_modes(n_modes, "campbell")
    mf = check_min_frequency(min_frequency, "campbell")
    rule = check_frequency_rule(frequency, "campbell")
    speeds = np.atleast_1d(speed_values(speeds, "campbell"))
    if speeds.ndim != 1 or speeds.size == 0:
        raise ValueError("campbell: speeds must be a non-empty 1-D grid of driving speeds (rad/s).")
    check_speed_range(system, speeds)
    m = min(int(n_modes), system.n_dof)
    labels = ("tors", "fshare", "lat", "fshare_global")
    rows = {k: [] for k in ("lam", "valid", *labels, "finite", "mac", "w")}
    host = Host(system)
    per_mode = host.by_frequency and rule == "mode"
    at = evaluation(host, rule)

    def one(sp):  # what the grid keeps of one solve (shapes and M only to track)
        if per_mode:  # m' <= m modes: pad every per-mode array to m (valid False there)
            r = solve_per_mode(host, float(sp), mf, bool(damped), m, "campbell", vectors=True)
            k = int(np.sum(r["valid"]))
            lam = np.full(m, np.nan + 1j * np.nan)
            lam[:k] = r["lam_all"][:k]
            r["lam_all"], r["idx"] = lam, np.arange(m)
            r["valid"] = np.arange(m) < k
            for key in (*labels, "element_frequencies"):
                r[key] = np.pad(r[key], (0, m - k), constant_values=np.nan)
            r["phi"] = np.pad(r["phi"], ((0, 0), (0, m - k)))
            r["finite"] = True  # solve_per_mode raised otherwise
        else:
            r = solve_host(host, float(sp), mf, bool(damped), m, at)
        keep = {key: r[key][:m] for key in ("valid", *labels)}
        w = r.get("element_frequencies", np.full(m, np.nan if at is None else at))
        keep["w"] = np.pad(w, (0, m - w.size), constant_values=np.nan)
        finite = r.get("finite", np.all(np.isfinite(r["lam_all"])))
        keep.update(lam=r["lam_all"][r["idx"][:m]], finite=finite)
        return keep, ((r["phi"], r["M"]) if track else None)

    prev = None
    for start in range(0, speeds.size, _CHUNK):  # the speeds are independent; MAC in order
        for r, shapes in shared_map(one, speeds[start : start + _CHUNK]):
            for key in ("lam", "valid", *labels, "finite", "w"):
                rows[key].append(r[key])
            valid = r["valid"]
            if track and prev is not None:
                phi, M = shapes
                ok = prev[1][:, None] & valid[None, :]
                with np.errstate(invalid="ignore", divide="ignore"):
                    mac = np.nan_to_num(_mac_np(M, prev[0], phi))
                rows["mac"].append(np.where(ok, mac, -1.0))
            else:
                rows["mac"].append(np.full((m, m), -1.0))
            prev = (shapes[0], valid) if track else None
    out = {key: np.stack(v) for key, v in rows.items()}
    if not np.all(out["finite"]):
        raise_non_finite("campbell", speeds[~out["finite"]])
    valid = out["valid"]
    lam = np.where(valid, out["lam"], np.nan + 1j * np.nan)
    fields = {key: out[key] for key in (*labels, "w")}
    score = None
    if track:
        order, score = _track(out["mac"], valid)
        take = lambda a: np.take_along_axis(a, order, axis=1)  # noqa: E731
        lam, valid = take(lam), take(valid)
        fields = {key: take(v) for key, v in fields.items()}
    _, zeta, logdec = damping_measures(lam)
    whirl = np.where(valid, whirl_sign(fields["fshare"], fields["lat"]), 0)
    whirl_g = np.where(valid, whirl_sign(fields["fshare_global"], fields["lat"]), 0)
    pad = int(n_modes) - m  # more modes asked than the model has DOFs
    widen = lambda a, fill=np.nan: np.pad(  # noqa: E731
        np.where(valid, a, fill), ((0, 0), (0, pad)), constant_values=fill
    )
    return Campbell(
        speeds=speeds,
        frequencies=widen(lam.imag),
        damping_ratios=widen(zeta),
        log_decrements=widen(logdec),
        torsional_share=widen(fields["tors"]),
        forward_share=widen(fields["fshare"]),
        whirl=widen(whirl, 0),
        speed_ratios=np.asarray(system.speed_ratios()),
        mac=None if score is None else widen(score),
        frequency_rule=describe(host, rule),
        element_frequencies=None if at is None and not per_mode else widen(fields["w"]),
        forward_share_global=widen(fields["fshare_global"]),
        whirl_global=widen(whirl_g, 0),
    )
