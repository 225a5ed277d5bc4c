"""Frequency-dependent elements in the modal analyses: the rules, and the per-mode iteration.

With an element whose matrices depend on the excitation frequency w (``ElementKind.
frequency_dependent``), the eigenproblem ``(lambda^2 M(w) + lambda D(w) + K(w)) phi = 0`` is
nonlinear: the element's w is the mode's own frequency ``Im(lambda)``, unknown beforehand. The
analyses take ``frequency=`` (package docstring, "Frequency-dependent elements"):

* ``"synchronous"`` (default): every such element at its synchronous frequency, ``|r_e| Omega``
  of its own shaft (``ElementKind.synchronous_ratio``), one linear eigen-solve per speed: the
  "synchronously reduced coefficients" of bearing and seal practice, exact for the modes that
  meet the element shaft's 1x line (what a critical speed or an unbalance response sees);
* ``"mode"``: each mode at its own frequency (``solve_per_mode``): for the j-th lowest
  oscillating root ``lambda_j(w)`` of the system with the elements at w, solve
  ``w = Im(lambda_j(w))`` by the secant method (started from the synchronous root and one
  fixed-point step), one eigen-solve per iteration;
* a number (rad/s): every such element at that fixed frequency.

Stopping rule of ``"mode"``: the residual ``|Im(lambda_j(w)) - w|`` at the evaluation
frequency w is at most ``MODE_XTOL w`` plus the resolution of the eigen-solve itself,
``n_dof EPS (w^2 + s^2) / s`` (``s`` the shift, ``eigen.reference_frequency``: the first-order
error of a root of the shift-invert solve, ``tests/helpers.shift_invert_eig_error``), within
``MODE_MAX_ITER`` iterations; a mode that does not converge is still reported, with a
``RuntimeWarning`` naming it, the speed and the last residual; a mode that stops oscillating
with the elements at an iterate (no j-th oscillating root there) has no self-consistent
frequency and is left out, with a ``RuntimeWarning``. The non-oscillating roots
(``Modes.real_roots``) have no frequency: they are those of the elements at w = 0.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from .checks import raise_non_finite
from .one_speed import Host, solve_host

#: Relative stopping tolerance of the per-mode iteration (see the module docstring).
MODE_XTOL = 1e-10
#: Most eigen-solves per mode of the per-mode iteration.
MODE_MAX_ITER = 50
_EPS = float(np.finfo(np.float64).eps)


def evaluation(host: Host, rule: str | float) -> float | None:
    """``solve_host``'s ``frequency`` for the rules ``"synchronous"`` (None) and a number
    (``None`` too for ``"mode"``, whose iteration starts from the synchronous solve)."""
    if not host.by_frequency or isinstance(rule, str):
        return None
    return float(rule)


def describe(host: Host, rule: str | float) -> str | float | None:
    """The ``frequency_rule`` a result reports: ``None`` without frequency-dependent elements
    (nothing to evaluate), else the rule."""
    return rule if host.by_frequency else None


def solve_per_mode(
    host: Host,
    speed: float,
    min_frequency: float,
    damped: bool,
    n_modes: int | None,
    where: str,
    vectors: bool = True,
) -> dict[str, Any]:
    """``solve_host``'s dict for the rule ``"mode"``: the ``n_modes`` lowest oscillating modes
    (all if None), each from the eigen-solve with the frequency-dependent elements at its own
    converged frequency (``element_frequencies``, one per mode, in the returned order), and the
    non-oscillating roots of the elements at w = 0. Raises (naming ``where``) if an eigen-solve
    gives non-finite roots."""
    solves: dict[float, dict[str, Any]] = {}

    def at(w: float, n_label: int = 0) -> dict[str, Any]:
        key = (float(w), n_label)
        if key not in solves:
            r = solve_host(host, speed, min_frequency, damped, n_label, frequency=float(w))
            if not np.all(np.isfinite(r["lam_all"])):
                raise_non_finite(where, speed)
            solves[key] = r
        return solves[key]

    def root(r: dict[str, Any], j: int) -> complex:
        ok = np.flatnonzero(r["valid"])
        return complex(r["lam_all"][r["idx"][ok[j]]]) if j < ok.size else complex(np.nan)

    start = solve_host(host, speed, min_frequency, damped, 0)  # the synchronous rule
    if not np.all(np.isfinite(start["lam_all"])):
        raise_non_finite(where, speed)
    n_osc = int(np.sum(start["valid"]))
    m = n_osc if n_modes is None else min(int(n_modes), n_osc)
    n = host.system.n_dof
    freq, lams, index, unconverged, vanished = [], [], [], [], []
    for j in range(m):
        w = root(start, j).imag
        w_prev = g_prev = None
        for _ in range(MODE_MAX_ITER):
            r = at(w)
            lam = root(r, j)
            if not np.isfinite(lam.imag):  # no j-th oscillating root with the elements at w
                vanished.append((j, float(w)))
                break
            g = lam.imag - w
            if abs(g) <= MODE_XTOL * w + n * _EPS * (w * w + r["s"] ** 2) / r["s"]:
                break
            step = lam.imag  # fixed point w = Im(lambda(w)) ...
            if g_prev is not None and g != g_prev:  # ... refined by the secant on g = Im - w
                step = w - g * (w - w_prev) / (g - g_prev)
            if not np.isfinite(step) or step <= 0:
                step = lam.imag
            w_prev, g_prev, w = w, g, float(step)
        else:  # report lambda with the frequency it was evaluated at (the last iterate)
            w = w_prev
            unconverged.append((j, float(w), float(g)))
        if np.isfinite(lam.imag):
            freq.append(float(w))
            lams.append(lam)
            index.append(j)  # its root index (frequency order) in the solves at w
    if unconverged:
        warnings.warn(
            f"{where}: with frequency='mode', {len(unconverged)} mode(s) at driving speed "
            f"{speed} rad/s did not converge to w = Im(lambda) in {MODE_MAX_ITER} eigen-solves "
            f"(mode, last evaluation frequency rad/s, residual Im(lambda) - w rad/s): "
            f"{unconverged}. Their values are those at the last evaluation frequency.",
            RuntimeWarning,
            stacklevel=3,
        )
    if vanished:
        warnings.warn(
            f"{where}: with frequency='mode', {len(vanished)} mode(s) at driving speed "
            f"{speed} rad/s have no self-consistent frequency: with the frequency-dependent "
            f"elements at the iterate the mode is no longer oscillating (mode, frequency rad/s): "
            f"{vanished}. They are left out.",
            RuntimeWarning,
            stacklevel=3,
        )
    m = len(lams)
    order = np.argsort(np.array([lam.imag for lam in lams]), kind="stable")
    rest = at(0.0)
    real = rest["lam_all"][np.abs(rest["lam_all"].imag) <= rest["tol"]]
    lam_all = np.concatenate([np.array(lams, dtype=complex)[order], real])
    out = dict(
        lam_all=lam_all,
        tol=rest["tol"],
        idx=np.arange(lam_all.size),
        valid=np.arange(lam_all.size) < m,
        s=rest["s"],
        shifted=rest["shifted"],
        M=start["M"],
        K=start["K"],
        R=host.R,
        element_frequencies=np.array(freq)[order],
    )
    if vectors:
        labelled = []
        for q in order:
            j = index[q]
            r = at(freq[q], j + 1)
            labelled.append(
                (r["phi"][:, j], r["tors"][j], r["fshare"][j], r["lat"][j], r["fshare_global"][j])
            )
        out["phi"] = np.stack([x[0] for x in labelled], axis=1) if m else np.zeros((n, 0), complex)
        for k, key in enumerate(("tors", "fshare", "lat", "fshare_global"), start=1):
            out[key] = np.array([x[k] for x in labelled])
    return out
