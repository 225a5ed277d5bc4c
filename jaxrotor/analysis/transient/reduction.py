r"""Modal reduction of a transient run: the first N modes plus a static correction.

Basis. At a reference speed the undamped, non-gyroscopic modes of ``(K_s, M)`` with ``K_s = (K +
K^T) / 2`` (the bearings at that speed, their cross-coupling symmetrised) are computed in numpy
(``M = L L^T``, ``eigh(L^-1 K_s L^-T)``), mass-normalised; the N lowest (rigid-body modes
included: at least as many as the model has) are kept. Each load pattern ``F_j`` (a unit force
at an unbalance's ``u`` or ``v``, a unit torque at a motor or load node) adds its *static
correction*: the static response ``K^-1 F_j`` with the actual stiffness at the reference speed
(cross-coupling included; made regular along the rigid-body modes), less its M-projection on
the kept modes, M-orthonormalised (the modal-truncation-augmentation vectors of Dickens,
Nakagawa & Wittbrodt, "A critique of mode acceleration and modal truncation augmentation
methods for modal response analysis", Comput. Struct. 62 (1997) 985-998; with a symmetric K
this is the residual flexibility ``sum_{k > N} phi_k phi_k^T F_j / lambda_k``). With them the
static response to the loads is exact (at the reference speed), which a bare truncation misses
(stiff bearing and gear-mesh deflections). The run then integrates ``q = B eta`` with the Galerkin
projections ``B^T X B`` of the FULL matrices (gyroscopics, damping, cross-coupled and
speed-table bearings at each instant; ``operators.reduced_operators``): only the subspace is
an approximation. The basis is a constant of the run: derivatives are those of the reduced
model on that subspace.

Reduction error (``reduction_error``): the steady unbalance response of the reduced model
against the full one (every shaft's harmonic, dense complex solves in numpy at each speed),
``max_speeds |B z_r - z| / max_speeds |z|`` at each probe: it bounds the error of a slow
run-up, and it is reported with every reduced run.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from ... import assembly
from ...model.components import Unbalance
from ...model.system import System
from ..harmonic import force_vectors


class Reduction(NamedTuple):
    """A reduced basis ``q = basis @ eta`` (numpy).

    Attributes:
      basis: (n_dof, n_modes + n_static) M-orthonormal columns: the modes, then the static
        corrections.
      n_modes: modes kept.
      frequencies: (n_modes,) their undamped natural frequencies at ``speed`` (rad/s).
      n_static: static-correction vectors kept (<= number of load patterns).
      speed: the reference driving speed (rad/s).
    """

    basis: np.ndarray
    n_modes: int
    frequencies: np.ndarray
    n_static: int
    speed: float

    @property
    def size(self) -> int:
        return self.basis.shape[1]


def _modes(M: np.ndarray, K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """All eigenpairs of ``K_s phi = lambda M phi`` (ascending), M-orthonormal."""
    chol = np.linalg.cholesky(M)
    ks = 0.5 * (K + K.T)
    x = np.linalg.solve(chol, ks)
    a = np.linalg.solve(chol, x.T).T
    lam, y = np.linalg.eigh(0.5 * (a + a.T))
    phi = np.linalg.solve(chol.T, y)
    return lam, phi


def load_patterns(
    system: System,
    unbalances: Sequence[Unbalance] = (),
    torques: Sequence[tuple[str, int]] = (),
) -> np.ndarray:
    """(n_dof, p) unit loads: ``u`` and ``v`` at each unbalance node, theta_z at each
    ``(shaft, node)`` of ``torques``."""
    cols = []
    for u in unbalances:
        for d in ("u", "v"):
            cols.append(system.dof(u.shaft, u.node, d))
    for shaft, node in torques:
        cols.append(system.dof(shaft, node, "theta_z"))
    cols = sorted(set(cols))
    out = np.zeros((system.n_dof, len(cols)))
    out[cols, np.arange(len(cols))] = 1.0
    return out


def modal_basis(
    system: System,
    n_modes: int,
    *,
    speed: float = 0.0,
    loads: np.ndarray | None = None,
    M: np.ndarray | None = None,
    K: np.ndarray | None = None,
) -> Reduction:
    """The first ``n_modes`` undamped modes at ``speed`` plus the static correction of each
    column of ``loads`` (n_dof, p) (module docstring). ``M``, ``K``: the matrices to use
    instead of the system's at ``speed`` (a torsional model's, for instance)."""
    if isinstance(n_modes, bool) or not isinstance(n_modes, int | np.integer) or n_modes < 1:
        raise ValueError(f"modal_basis: n_modes must be a positive integer, got {n_modes!r}.")
    if M is None or K is None:
        assembly.check_speed_range(system, speed)
        mats = assembly.assemble(system, speed)
        M, K = np.asarray(mats.M), np.asarray(mats.K)
    n = M.shape[0]
    if n_modes > n:
        raise ValueError(f"modal_basis: n_modes={n_modes} exceeds the model's {n} DOFs.")
    lam, phi = _modes(M, K)
    rigid = lam < 1e-12 * np.max(np.abs(lam))
    if np.any(rigid[n_modes:]):
        raise ValueError(
            f"modal_basis: the model has {int(np.sum(rigid))} rigid-body modes; keep at least "
            f"that many (n_modes={n_modes})."
        )
    keep = phi[:, :n_modes]
    columns = [keep]
    n_static = 0
    if loads is not None and loads.shape[1] and n_modes < n:
        # K^-1 F with the actual stiffness (cross-coupled bearings: not symmetric), made
        # regular along the rigid-body modes (which no load of interest excites statically)
        mr = M @ phi[:, rigid]
        k_reg = K + np.mean(np.abs(np.diag(K))) * (mr @ mr.T)
        x = np.linalg.solve(k_reg, loads)
        x = x - keep @ (keep.T @ (M @ x))  # M-orthogonal to the kept modes
        # M-orthonormal basis of their span: x = L^-T y, y^T y = x^T M x
        chol = np.linalg.cholesky(M)
        u, sv, _ = np.linalg.svd(chol.T @ x, full_matrices=False)
        good = sv > 1e-10 * (sv[0] if sv.size else 0.0)
        n_static = int(np.sum(good))
        if n_static:
            extra = np.linalg.solve(chol.T, u[:, good])
            extra = extra - keep @ (keep.T @ (M @ extra))  # once more, for rounding
            columns.append(extra)
    w = np.sqrt(np.clip(lam[:n_modes], 0.0, None))
    return Reduction(np.hstack(columns), int(n_modes), w, n_static, float(speed))


def reduction_error(
    system: System,
    unbalances: Sequence[Unbalance],
    reduction: Reduction,
    speeds: np.ndarray,
    probes: Sequence[tuple[str, int]],
) -> np.ndarray:
    """Per probe, ``max_speeds |B z_r - z| / max_speeds |z|`` of the steady unbalance response
    (u, v of the probe, every harmonic) over ``speeds`` (rad/s): reduced against full."""
    b = reduction.basis
    f_all = np.asarray(force_vectors(system, unbalances))  # (n_h, n_dof) per unit w^2
    ratios = np.abs(np.asarray(system.speed_ratios()))
    rows = [np.array([system.dof(s, n, d) for d in ("u", "v")]) for s, n in probes]
    err = np.zeros(len(probes))
    ref = np.zeros(len(probes))
    assembly.check_speed_range(system, speeds)
    for speed in np.asarray(speeds, dtype=float):
        mats = assembly.assemble(system, speed)
        M, K, C, G = (np.asarray(x) for x in mats)
        for k, r in enumerate(ratios):
            w = r * speed
            f = f_all[k] * w**2
            if not np.any(f):
                continue
            D = K - w**2 * M + 1j * w * (C + G)
            z = np.linalg.solve(D, f)
            zr = b @ np.linalg.solve(b.T @ D @ b, b.T @ f)
            for i, rr in enumerate(rows):
                err[i] = max(err[i], float(np.max(np.abs(zr[rr] - z[rr]))))
                ref[i] = max(ref[i], float(np.max(np.abs(z[rr]))))
    return err / np.where(ref > 0, ref, 1.0)
