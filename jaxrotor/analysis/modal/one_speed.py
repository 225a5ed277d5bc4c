"""Every mode at ONE speed, selected and labelled: the traced form (``_modes_jit``, for use
inside ``jax.jit``) and the host form (``Host``, ``solve_host``) that the public analyses use
(package docstring, "Selection"). Both return the same dict of roots, order and labels.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from ..._background import XLA_LOCK, check_cancelled
from ...assembly import assemble, assemble_unjitted, frequency_kinds
from ...model.system import System
from .eigen import eigen_host, eigen_traced, rigid_torsion
from .labels import energy_labels, global_forward_share

RIGID_TOL = 1e-6  # default oscillation threshold, in units of the reference frequency s


def _select(lam, s, min_frequency, n_modes: int):
    """Indices (n_modes,) of the oscillating roots (Im > tol) by ascending Im, and a validity mask.

    ``min_frequency < 0`` means the default threshold ``RIGID_TOL * s``.
    """
    tol = jnp.where(min_frequency >= 0, min_frequency, RIGID_TOL * s)
    osc = lam.imag > tol
    order = jnp.argsort(jnp.where(osc, lam.imag, jnp.inf))[:n_modes]
    return order, osc[order], tol


def _matrices(system: System, speed, damped):
    """M, K, D = G + damped C (``damped`` a traced 0/1 weight: one compile for both) and R;
    frequency-dependent elements at their synchronous frequencies."""
    mats = assemble_unjitted(system, speed)
    return mats.M, mats.K, mats.G + damped * mats.C, rigid_torsion(system)


def _modes_one(system: System, speed, min_frequency, damped):
    """Every mode at one speed, labelled (traced); n_modes is applied by the caller."""
    M, K, D, R = _matrices(system, speed, damped)
    lam, phi, s, shifted = eigen_traced(M, K, D, R, vectors=True)
    idx, valid, tol = _select(lam, s, min_frequency, M.shape[0])
    phi = phi[:, idx]
    tors, fshare, lat = energy_labels(system, M, phi)
    return dict(
        lam_all=lam,
        tol=tol,
        idx=idx,
        valid=valid,
        phi=phi,
        tors=tors,
        fshare=fshare,
        lat=lat,
        s=s,
        shifted=shifted,
        M=M,
        K=K,
        R=R,
    )


#: The traced form of the eigen-solve, for use inside ``jax.jit`` / ``jax.grad`` (every mode at
#: ONE speed, labelled; ``damped`` and ``min_frequency`` are traced, so they do not recompile).
#: The public analyses (``modal``, ``campbell``, ``critical_speeds``, ``torsional_*``) take the
#: same steps on the host instead (``solve_host``), where nothing needs a gradient: XLA's CPU
#: ``eig`` is LAPACK's ``dgeev`` as well, so compiling it bought no speed, only 1-2 s of compile
#: time per system structure, and the host form can skip the eigenvectors where only frequencies
#: are needed. The two agree to rounding (``tests/test_modal.py``).
_modes_jit = jax.jit(_modes_one)


class Host:
    """What the host eigen-solves of one system need, built once per analysis: the rigid twist
    vectors and the matrices at each speed (from the compiled ``assemble``, shared by every
    analysis and grid length)."""

    def __init__(self, system: System) -> None:
        self.system = system
        self.R = rigid_torsion(system, xp=np)
        #: the system has frequency-dependent elements (``ElementKind.frequency_dependent``)
        self.by_frequency = bool(frequency_kinds(system))

    def matrices(self, speed: float, frequency: float | None = None) -> tuple[np.ndarray, ...]:
        """M, K, C, G (numpy) at driving speed ``speed`` (rad/s), the frequency-dependent
        elements at ``frequency`` (rad/s; ``None``: each at its synchronous frequency; unused
        without such elements). Each eigen-solve starts here, so a cancelled background
        analysis (``jaxrotor._background``) stops here."""
        check_cancelled()
        with XLA_LOCK:  # never beside another thread's assembly (jaxrotor._background)
            if not self.by_frequency:
                mats = assemble(self.system, float(speed))
            else:
                w = "synchronous" if frequency is None else float(frequency)
                mats = assemble(self.system, float(speed), frequency=w)
            return tuple(np.asarray(x) for x in (mats.M, mats.K, mats.C, mats.G))


def solve_host(
    host: Host,
    speed: float,
    min_frequency: float,
    damped: bool,
    n_label: int | None,
    frequency: float | None = None,
) -> dict[str, Any]:
    """``_modes_one`` on the host, as numpy arrays: every root at ``speed``, the oscillating
    ones ordered by ascending Im (``idx``, ``valid``), and for the ``n_label`` lowest of them
    (all if None, none if 0) the mode shapes ``phi`` and their energy labels; with
    ``n_label=0`` no eigenvectors are computed (about 40 % less work per solve).
    ``frequency``: where the frequency-dependent elements are evaluated (``Host.matrices``)."""
    M, K, C, G = host.matrices(speed, frequency)
    D = G + C if damped else G
    lam, phi, s, shifted = eigen_host(M, K, D, host.R, vectors=n_label != 0)
    tol = min_frequency if min_frequency >= 0 else RIGID_TOL * s
    osc = lam.imag > tol
    idx = np.argsort(np.where(osc, lam.imag, np.inf), kind="stable")
    r = dict(lam_all=lam, tol=tol, idx=idx, valid=osc[idx], s=s, shifted=shifted, M=M, K=K)
    r["R"] = host.R
    if phi is not None:
        phi = phi[:, idx[:n_label]]
        with np.errstate(invalid="ignore", divide="ignore"):  # NaN roots: raised by the caller
            r["tors"], r["fshare"], r["lat"] = energy_labels(host.system, M, phi, xp=np)
            r["fshare_global"] = global_forward_share(host.system, M, phi, xp=np)
        r["phi"] = phi
    return r
