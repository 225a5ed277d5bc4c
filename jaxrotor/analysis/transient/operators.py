r"""The matrices of a transient run, in the coordinates it integrates (full or modally reduced).

Equation of motion at driving speed ``Omega(t)`` (each shaft s at ``r_s Omega``; ``G`` is the
gyroscopic matrix per unit driving speed, ``sum_s r_s G_s``, of ``jaxrotor.assembly``)::

    M q'' + (C(Omega) + Omega G) q' + (K(Omega) + Omega' G) q = f(t)

The ``Omega' G q`` term is the angular-acceleration coupling. Derivation: a rigid disk (and,
with the same algebra, a shaft element's rotary inertia) tilted by small ``theta_x``,
``theta_y`` has its axis along ``n = (theta_y, -theta_x, 1)``; with spin ``Omega_s`` about that
axis its angular momentum is ``H = I_t (theta_x', theta_y', 0) + I_p Omega_s n`` to first
order, and ``dH/dt = moment`` gives::

    I_t theta_x'' + I_p Omega_s theta_y' + I_p Omega_s' theta_y = M_x
    I_t theta_y'' - I_p Omega_s theta_x' - I_p Omega_s' theta_x = M_y

i.e. ``M q'' + Omega_s G_s q' + Omega_s' G_s q`` with the disk's ``G_s = I_p [[0, 1], [-1, 0]]``
(``jaxrotor.elements.disk``). Taking the spin as the angular velocity component along the
disk's own axis makes the term skew (``Omega' G``); Euler-angle formulations that prescribe the
third Euler angle instead put it in one equation only (e.g. Lalanne & Ferraris, "Rotordynamics
Prediction in Engineering", Wiley 1998, ch. 1), which differs by a symmetric
``Omega' I_p / 2`` term at the same order: the two prescribe slightly different motions.

``C(Omega)``, ``K(Omega)``: the constant parts plus the speed-dependent element kinds (bearings
with speed tables, ...), each at its own shaft's instantaneous speed. Those kinds are evaluated
once per time step on their own DOFs only (a ``Subset`` storage of ``jaxrotor.assembly``: an
|S| x |S| matrix for the S DOFs they touch), and in a reduced model projected with the rows of
the basis at S. Kinds with a constant matrix (bearings without a table) are folded into ``K``
and ``C`` once.

Frequency-dependent kinds (seals, squeeze-film dampers with an excitation-frequency argument)
have no time-domain form here and are rejected.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from ... import assembly
from ..._pytree import pytree_dataclass
from ...elements.bearing import CoefficientKind
from ...model.system import System


class Subset:
    """Assembly storage (``zeros``/``scatter``, as ``jaxrotor.assembly`` uses) of an |S| x |S|
    matrix on the global DOFs ``dofs`` (sorted; every scattered index must be among them)."""

    def __init__(self, dofs: tuple[int, ...], n_dof: int) -> None:
        self.local = np.full(n_dof, -1, dtype=np.int64)
        self.local[list(dofs)] = np.arange(len(dofs))
        self.size = len(dofs)

    def zeros(self, dtype: Any = jnp.float64) -> jax.Array:
        return jnp.zeros((self.size, self.size), dtype=dtype)

    def scatter(self, idx: np.ndarray, blocks: jax.Array) -> jax.Array:
        loc = self.local[idx]
        if np.any(loc < 0):  # pragma: no cover - the subset is built from the same elements
            raise AssertionError("Subset: an element DOF is outside the subset")
        m = idx.shape[1]
        rows = np.repeat(loc, m, axis=1).reshape(-1)
        cols = np.tile(loc, (1, m)).reshape(-1)
        return self.zeros(blocks.dtype).at[rows, cols].add(blocks.reshape(-1))


def check_time_domain(system: System, owner: str) -> None:
    """Reject frequency-dependent element kinds (no time-domain model)."""
    found = assembly.frequency_kinds(system)
    if found:
        raise ValueError(
            f"{owner}: the system has frequency-dependent elements "
            f"({', '.join(k.label for k in found)}), whose matrices depend on the excitation "
            f"frequency and have no time-domain form here; replace them by constant or "
            f"speed-table coefficients (e.g. each at its synchronous frequency) for a transient "
            f"run."
        )


def speed_dofs(system: System) -> tuple[int, ...]:
    """The global DOFs of every speed-dependent kind's elements, sorted, if any of them changes
    with speed (a coefficient bearing without a speed table does not); ``()`` otherwise. When
    one varies all are kept on the subset, so that no constant share needs to be split off
    (which would evaluate a table at a speed it may not cover)."""
    out: set[int] = set()
    varies = False
    for kind, items in system.components():
        if not kind.speed_dependent or kind.frequency_dependent:
            continue
        for i, it in enumerate(items):
            if not (isinstance(kind, CoefficientKind) and kind.speed_table(it)[0] is None):
                varies = True
            # the element's kernel DOFs, its owned DOFs included (as the assembly scatters them)
            out.update(
                int(j) for j in np.asarray(assembly.element_dof_indices(system, kind, i, it))
            )
    return tuple(sorted(out)) if varies else ()


def _speed_matrices(system: System, speed, subset: tuple[int, ...]):
    """``(K, C)`` of the speed-dependent kinds at ``speed``: dense (n, n) if ``subset`` is
    empty (all of them, for folding in), else |S| x |S| on the subset's DOFs."""
    layout = Subset(subset, system.n_dof) if subset else None
    return assembly.bearing_matrices(system, speed, layout)


@pytree_dataclass(meta=("subset", "gyroscopic"))
class Operators:
    """``M, K, C, G`` in the integration coordinates (dense, n_s x n_s), and how to add the
    speed-dependent kinds at a speed.

    Attributes:
      M, K, C: mass, stiffness and damping (constant parts; speed-independent bearings in).
      G: gyroscopic matrix per unit driving speed (ignored if ``gyroscopic`` is False).
      restrict: (|S|, n_s) rows of the coordinates at the speed-dependent DOFs ``subset``
        (selection rows for the full model, the basis rows for a reduced one), or None.
      system: the system, for the speed-dependent kinds' kernels (differentiable).
      subset: the global DOFs of the speed-dependent kinds (static); ``()``: none vary.
      gyroscopic: whether ``G`` is non-zero (static; False for a torsional model).
    """

    M: Any
    K: Any
    C: Any
    G: Any
    restrict: Any
    system: System
    subset: tuple[int, ...] = ()
    gyroscopic: bool = True

    @property
    def size(self) -> int:
        return self.M.shape[0]

    @property
    def varying(self) -> bool:
        """Whether the effective matrices change during a run (gyroscopics or speed tables)."""
        return self.gyroscopic or bool(self.subset)

    def speed_part(self, speed: ArrayLike) -> tuple[jax.Array, jax.Array] | None:
        if not self.subset:
            return None
        return _speed_matrices(self.system, speed, self.subset)

    def apply(
        self,
        part: tuple[jax.Array, jax.Array] | None,
        speed: ArrayLike,
        accel: ArrayLike,
        xm: jax.Array | None,
        xc: jax.Array | None,
        xk: jax.Array,
    ) -> jax.Array:
        """``M xm + C(speed) xc + K(speed, accel) xk`` (``part`` = ``speed_part(speed)``;
        ``xm``/``xc`` may be None)."""
        y = self.K @ xk
        if xm is not None:
            y = y + self.M @ xm
        if xc is not None:
            y = y + self.C @ xc
        if self.gyroscopic:
            g_in = accel * xk if xc is None else speed * xc + accel * xk
            y = y + self.G @ g_in
        if part is not None:
            k_s, c_s = part
            r = self.restrict
            s_out = k_s @ (r @ xk)
            if xc is not None:
                s_out = s_out + c_s @ (r @ xc)
            y = y + r.T @ s_out
        return y

    def matrix(
        self,
        part: tuple[jax.Array, jax.Array] | None,
        speed: ArrayLike,
        accel: ArrayLike,
        m0: ArrayLike,
        c0: ArrayLike,
        k0: ArrayLike,
    ) -> jax.Array:
        """``m0 M + c0 C(speed) + k0 K(speed, accel)``, dense."""
        a = m0 * self.M + c0 * self.C + k0 * self.K
        if self.gyroscopic:
            a = a + (c0 * speed + k0 * accel) * self.G
        if part is not None:
            k_s, c_s = part
            r = self.restrict
            a = a + r.T @ ((c0 * c_s + k0 * k_s) @ r)
        return a


def full_operators(system: System) -> Operators:
    """The full model in global DOFs (traced; call inside the compiled run)."""
    const = assembly.constant_matrices(system)
    subset = speed_dofs(system)
    if subset:
        sel = np.zeros((len(subset), system.n_dof))
        sel[np.arange(len(subset)), list(subset)] = 1.0
        return Operators(const.M, const.K, const.C, const.G, jnp.asarray(sel), system, subset)
    k_b, c_b = _speed_matrices(system, jnp.zeros(()), ())  # constant coefficients: any speed
    return Operators(const.M, const.K + k_b, const.C + c_b, const.G, None, system, ())


def reduced_operators(system: System, basis: ArrayLike) -> Operators:
    """The Galerkin projection ``B^T X B`` of the full operators on ``basis`` (n_dof, N)."""
    full = full_operators(system)
    b = jnp.asarray(basis)

    def project(x):
        return b.T @ (x @ b)

    restrict = None if full.restrict is None else full.restrict @ b
    return Operators(
        project(full.M),
        project(full.K),
        project(full.C),
        project(full.G),
        restrict,
        system,
        full.subset,
        True,
    )
