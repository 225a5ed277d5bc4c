"""Global matrices of a system and its dynamic stiffness, assembled with static scatter indices.

For a driving speed Omega (rad/s, >= 0) each shaft s spins at ``Omega_s = r_s Omega`` (signed
ratios from ``System.speed_ratios``). The equation of motion is::

    M q'' + (C(Omega) + G(Omega)) q' + K(Omega) q = f(t)

* ``M``: shaft consistent mass + rigid disks (constant);
* ``K``: shaft bending/shear/torsion + bearings (each at its own shaft's speed |Omega_s|) +
  inter-shaft bearings + gear meshes;
* ``C``: bearing, inter-shaft bearing and mesh damping;
* ``G = sum_s Omega_s G_s``: gyroscopic (skew), each shaft at its own signed speed.

The dynamic stiffness at excitation frequency w (rad/s) is
``D = K - w^2 M + i w (C + G)``: the response to ``f = Re(F e^{i w t})`` is ``q = Re(Z e^{i w t})``
with ``D Z = F``.

Frequency-dependent element kinds (``ElementKind.frequency_dependent``: seals, squeeze-film
dampers, foundations from measured FRFs) add ``M_e(Omega, w)``, ``K_e(Omega, w)``, ... that
depend on the excitation frequency too: ``frequency_matrices`` evaluates them at one (speed,
frequency), once per (speed, harmonic) in the solves (``jaxrotor.solve.speed``). They are in
neither ``constant_matrices`` nor ``bearing_matrices``; a system without them assembles (and
traces) exactly as if the feature did not exist.

Element matrices are computed for one element and batched with ``vmap``; the global matrices are
built with ``.at[rows, cols].add`` from index arrays computed once per trace from the static
topology (numpy), so assembly is one compiled kernel with no Python loop over elements.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from . import dofs
from ._validate import is_traced, speed_values
from .elements import ElementKind
from .elements.shaft import shaft_elements
from .model.system import System

if TYPE_CHECKING:
    from .solve.blocktri import BlockLayout


class Matrices(NamedTuple):
    """Global matrices (n_dof x n_dof, SI) at one driving speed; see the module docstring."""

    M: jax.Array
    K: jax.Array
    C: jax.Array
    G: jax.Array


def _scatter(n: int, idx: np.ndarray, blocks: jax.Array) -> jax.Array:
    """Sum element blocks (b, m, m) into an n x n matrix at DOFs idx (b, m)."""
    rows = np.repeat(idx, idx.shape[1], axis=1).reshape(-1)
    cols = np.tile(idx, (1, idx.shape[1])).reshape(-1)
    return jnp.zeros((n, n), dtype=blocks.dtype).at[rows, cols].add(blocks.reshape(-1))


class _Dense:
    """Dense n x n storage (the default); ``jaxrotor.blocktri.BlockLayout`` is the other one."""

    def __init__(self, n: int) -> None:
        self.n = n

    def zeros(self, dtype: jnp.dtype = jnp.float64) -> jax.Array:
        return jnp.zeros((self.n, self.n), dtype=dtype)

    def scatter(self, idx: np.ndarray, blocks: jax.Array) -> jax.Array:
        return _scatter(self.n, idx, blocks)


def _shaft_element_dofs(system: System) -> tuple[np.ndarray, np.ndarray]:
    """(element DOF indices (n_el, 2 DOFs per node), shaft index of each element)."""
    idx, owner = [], []
    for s, (off, n_nodes) in enumerate(
        zip(system.topology.offsets, system.topology.n_nodes, strict=True)
    ):
        e = np.arange(n_nodes - 1)
        idx.append(off + dofs.first_dof(e)[:, None] + dofs.element_dofs(0, 2)[None, :])
        owner.append(np.full(n_nodes - 1, s))
    return np.concatenate(idx), np.concatenate(owner)


def _shaft_matrices(system: System, ratios, out):
    """Shaft contributions: M, K and G per unit driving speed (sum of r_s G_s)."""
    idx, owner = _shaft_element_dofs(system)
    ms, ks, gs = [], [], []
    for sh in system.shafts:  # one vmapped kernel per shaft (flags are per shaft, static)
        mat = sh.material
        m, k, g = shaft_elements(
            sh.lengths,
            sh.outer_diameters,
            sh.inner_diameters,
            mat.rho,
            mat.E,
            mat.G,
            shear=sh.shear,
            rotary_inertia=sh.rotary_inertia,
        )
        ms.append(m), ks.append(k), gs.append(g)
    m, k, g = jnp.concatenate(ms), jnp.concatenate(ks), jnp.concatenate(gs)
    g = g * ratios[owner][:, None, None]
    return out.scatter(idx, m), out.scatter(idx, k), out.scatter(idx, g)


def _frequency_call(kind: ElementKind, speed, group, frequency):
    """The per-element kernel call of a frequency-dependent kind: at ``frequency`` (rad/s), or
    at each element's synchronous frequency ``kind.synchronous_ratio(r) speed`` if ``None``."""

    def call(p, r):
        w = kind.synchronous_ratio(r) * speed if frequency is None else frequency
        return kind.kernel(p, r, speed, group, frequency=w)

    return call


def _kind_matrices(
    system: System, kind: ElementKind, ratios, speed, out, frequency=None
) -> dict[str, jax.Array]:
    """Contributions of all elements of one kind: one vmapped kernel per group, the blocks of
    all groups scattered together with static indices (numpy, in element order).
    ``frequency``: for a frequency-dependent kind (see ``frequency_matrices``)."""
    items = system.items(kind)
    topo = system.topology
    spin = dict(zip(topo.shaft_names, topo.spin, strict=True))
    groups: dict = {}
    for i, it in enumerate(items):
        groups.setdefault(kind.group(it), []).append(i)
    blocks: dict[str, list] = {}
    order: list[int] = []
    by_group: list[tuple[list[int], dict]] = []
    for group, members in groups.items():
        ps = [{**kind.params(items[i]), **kind.constants(items[i], spin)} for i in members]
        stacked = {k: jnp.stack([jnp.asarray(p[k], dtype=jnp.float64) for p in ps]) for k in ps[0]}
        owners = np.array(
            [[system.shaft_index(s) for s in kind.speed_shafts(items[i])] for i in members]
        )
        if kind.frequency_dependent:
            call = _frequency_call(kind, speed, group, frequency)
        else:
            call = lambda p, r, g=group: kind.kernel(p, r, speed, g)  # noqa: E731
        out_g = jax.vmap(call)(stacked, ratios[owners])
        for key, b in out_g.items():
            blocks.setdefault(key, []).append(b)
        order += members
        by_group.append((members, out_g))
    rows = [element_dof_indices(system, kind, i, it) for i, it in enumerate(items)]
    if len({len(r) for r in rows}) > 1:  # groups of different sizes (owned DOFs): one scatter each
        return _scatter_groups(out, rows, by_group)
    idx = np.stack(rows)
    inv = np.argsort(np.array(order))
    same = np.array_equal(inv, np.arange(len(items)))
    result = {}
    for key, bs in blocks.items():
        b = bs[0] if len(bs) == 1 else jnp.concatenate(bs)
        result[key] = out.scatter(idx, b if same else b[inv])
    return result


def element_dof_indices(system: System, kind: ElementKind, index: int, item: Any) -> np.ndarray:
    """The global DOFs of one element's kernel matrices (``ElementKind.element_dofs``), with its
    owned DOFs (``System.own_dofs``) for a kind that can own some."""
    first = tuple(system.dof(s, n, 0) for s, n in kind.node_refs(item))
    if kind.owns_dofs():
        return kind.element_dofs(first, system.own_dofs(kind, index))
    return kind.element_dofs(first)


def _scatter_groups(out, rows: list[np.ndarray], by_group: list[tuple[list[int], dict]]) -> dict:
    """Scatter each group's blocks on its own (its elements' DOF counts differ from another
    group's; ``by_group``: (member indices, kernel outputs) per group), summed."""
    result: dict = {}
    for members, out_g in by_group:
        idx = np.stack([rows[i] for i in members])
        for key, b in out_g.items():
            part = out.scatter(idx, b)
            result[key] = part if key not in result else result[key] + part
    return result


def _accumulate(acc: dict, parts: dict) -> None:
    for key, mat in parts.items():
        acc[key] = mat if acc.get(key) is None else acc[key] + mat


def constant_matrices(system: System, layout: BlockLayout | None = None) -> Matrices:
    """The speed-independent parts: ``M``, ``K`` and ``C`` of shafts and of the speed-independent
    element kinds (disks, gear meshes, ...), and
    ``G`` per unit driving speed (each shaft's ``G_s`` times its signed ratio).

    ``layout``: ``None`` for dense n x n matrices, or a ``jaxrotor.blocktri.BlockLayout`` for
    block-tridiagonal storage (n_blocks, 3, b, b) of the same matrices.
    """
    ratios = system.speed_ratios()
    out = _Dense(system.n_dof) if layout is None else layout
    m_s, k_s, g_s = _shaft_matrices(system, ratios, out)
    acc = {"M": m_s, "K": k_s, "C": None, "G": g_s}
    for kind, _ in system.components():
        if not kind.speed_dependent and not kind.frequency_dependent:
            _accumulate(acc, _kind_matrices(system, kind, ratios, None, out))
    acc = {k: out.zeros() if v is None else v for k, v in acc.items()}
    return Matrices(**acc)


def bearing_matrices(
    system: System, speed: ArrayLike, layout: BlockLayout | None = None
) -> tuple[jax.Array, jax.Array]:
    """``(K, C)`` of the speed-dependent element kinds (bearings, inter-shaft bearings, ...) at
    driving speed ``speed``."""
    speed = jnp.asarray(speed, dtype=jnp.float64)
    out = _Dense(system.n_dof) if layout is None else layout
    ratios = system.speed_ratios()
    acc: dict = {"K": None, "C": None}
    for kind, _ in system.components():
        if kind.speed_dependent and not kind.frequency_dependent:
            parts = _kind_matrices(system, kind, ratios, speed, out)
            if set(parts) - {"K", "C"}:
                raise ValueError(
                    f"element kind {kind.name!r}: a speed-dependent kind contributes K and C "
                    f"only, got {sorted(parts)}."
                )
            _accumulate(acc, parts)
    return tuple(out.zeros() if acc[k] is None else acc[k] for k in ("K", "C"))


def frequency_kinds(system: System) -> tuple[ElementKind, ...]:
    """The frequency-dependent kinds (``ElementKind.frequency_dependent``) with elements in
    ``system`` (static). Empty for most systems, whose programs then hold no trace of them."""
    return tuple(kind for kind, _ in system.components() if kind.frequency_dependent)


def corrected_kinds(system: System) -> tuple[ElementKind, ...]:
    """The speed-dependent kinds with a group of elements in ``system`` that is
    ``ElementKind.frequency_corrected`` (static): their synchronous matrices are in
    ``bearing_matrices``, their change at another excitation frequency in
    ``frequency_matrices``."""
    return tuple(
        kind
        for kind, items in system.components()
        if not kind.frequency_dependent
        and any(kind.frequency_corrected(kind.group(it)) for it in items)
    )


def harmonic_kinds(system: System) -> tuple[ElementKind, ...]:
    """The kinds ``frequency_matrices`` evaluates per harmonic (``frequency_kinds`` and
    ``corrected_kinds``; static)."""
    return frequency_kinds(system) + corrected_kinds(system)


def _correction_matrices(system: System, kind: ElementKind, ratios, speed, out, frequency):
    """``frequency_correction`` of the ``frequency_corrected`` groups of one kind, scattered."""
    items = system.items(kind)
    spin = dict(zip(system.topology.shaft_names, system.topology.spin, strict=True))
    groups: dict = {}
    for i, it in enumerate(items):
        if kind.frequency_corrected(kind.group(it)):
            groups.setdefault(kind.group(it), []).append(i)
    rows = [element_dof_indices(system, kind, i, it) for i, it in enumerate(items)]
    by_group = []
    for group, members in groups.items():
        ps = [{**kind.params(items[i]), **kind.constants(items[i], spin)} for i in members]
        stacked = {k: jnp.stack([jnp.asarray(p[k], dtype=jnp.float64) for p in ps]) for k in ps[0]}
        owners = np.array(
            [[system.shaft_index(s) for s in kind.speed_shafts(items[i])] for i in members]
        )

        def call(p, r, g=group):
            return kind.frequency_correction(p, r, speed, g, frequency=frequency)

        by_group.append((members, jax.vmap(call)(stacked, ratios[owners])))
    return _scatter_groups(out, rows, by_group)


def frequency_matrices(
    system: System,
    speed: ArrayLike,
    frequency: ArrayLike | None = None,
    layout: BlockLayout | None = None,
) -> dict[str, jax.Array]:
    """Contributions of the frequency-dependent element kinds at driving speed ``speed`` and
    excitation frequency ``frequency`` (both rad/s): a dict with the keys among ``"M"``,
    ``"K"``, ``"C"``, ``"G"`` that the kernels return (``G`` already times ``speed``), in the
    storage of ``layout`` (dense if ``None``); empty for a system without such kinds.

    ``frequency=None``: each element at its synchronous frequency
    (``ElementKind.synchronous_ratio`` times ``speed``), the modal analyses' default.

    With a ``frequency``, also the ``frequency_correction`` of the speed-dependent kinds'
    ``frequency_corrected`` elements (``corrected_kinds``: tilting-pad bearings, whose
    synchronous K and C are in ``bearing_matrices``): their change from the synchronous
    frequency to ``frequency``, exactly zero at the synchronous one.
    """
    speed = jnp.asarray(speed, dtype=jnp.float64)
    if frequency is not None:
        frequency = jnp.asarray(frequency, dtype=jnp.float64)
    out = _Dense(system.n_dof) if layout is None else layout
    ratios = system.speed_ratios()
    acc: dict = {}
    for kind in frequency_kinds(system):
        _accumulate(acc, _kind_matrices(system, kind, ratios, speed, out, frequency))
    if frequency is not None:  # at the synchronous frequencies the corrections vanish
        for kind in corrected_kinds(system):
            _accumulate(acc, _correction_matrices(system, kind, ratios, speed, out, frequency))
    if "G" in acc:
        acc["G"] = speed * acc["G"]
    return acc


def add_parts(mats: Matrices, parts: dict[str, jax.Array]) -> Matrices:
    """``mats`` plus the contributions ``parts`` (``frequency_matrices``), same storage."""
    return mats._replace(**{key: getattr(mats, key) + x for key, x in parts.items()})


def combine(const: Matrices, bearings: tuple[jax.Array, jax.Array], speed: ArrayLike) -> Matrices:
    """The matrices at ``speed`` from ``constant_matrices`` and ``bearing_matrices``."""
    k_b, c_b = bearings
    return Matrices(M=const.M, K=const.K + k_b, C=const.C + c_b, G=speed * const.G)


def assemble_unjitted(
    system: System,
    speed: ArrayLike,
    layout: BlockLayout | None = None,
    const: Matrices | None = None,
    frequency: ArrayLike | None = None,
) -> Matrices:
    """``assemble`` without the jit boundary, for use inside other traced functions.

    ``layout``: ``None`` for dense n x n matrices, or a ``jaxrotor.blocktri.BlockLayout`` for
    block-tridiagonal storage (n_blocks, 3, b, b) of the same matrices. ``const``: the
    ``constant_matrices`` of the same layout, if already computed (a sweep computes them once,
    outside its loop over speeds). ``frequency``: the excitation frequency (rad/s) of the
    frequency-dependent kinds, or ``None`` (each at its synchronous frequency; see
    ``frequency_matrices``); unused for a system without them.
    """
    speed = jnp.asarray(speed, dtype=jnp.float64)
    if const is None:
        const = constant_matrices(system, layout)
    mats = combine(const, bearing_matrices(system, speed, layout), speed)
    if frequency_kinds(system):
        mats = add_parts(mats, frequency_matrices(system, speed, frequency, layout))
    return mats


_assemble_jit = jax.jit(assemble_unjitted)


def frequency_argument(system: System, frequency: ArrayLike | str | None, owner: str) -> Any:
    """Check the ``frequency`` argument of a public entry point that assembles without a
    harmonic: ``None`` (only for a system without frequency-dependent elements),
    ``"synchronous"`` (returned as ``None``: each element at its synchronous frequency) or a
    frequency (rad/s, >= 0; returned as a float64 array)."""
    if isinstance(frequency, str):
        if frequency != "synchronous":
            raise ValueError(
                f"{owner}: frequency must be None, 'synchronous' or a frequency in rad/s, "
                f"got {frequency!r}."
            )
        return None
    if frequency is None:
        found = frequency_kinds(system)
        if found:
            raise ValueError(
                f"{owner}: the system has frequency-dependent elements "
                f"({', '.join(k.label for k in found)}), whose matrices depend on the excitation "
                f"frequency; give frequency=w (rad/s) or frequency='synchronous' (each element "
                f"at its own shaft's running frequency)."
            )
        return None
    if not is_traced(frequency):
        w = speed_values(frequency, owner, "frequency")
        if w.shape != () or not np.isfinite(w) or w < 0:
            raise ValueError(
                f"{owner}: frequency must be one finite excitation frequency >= 0 (rad/s), "
                f"got {frequency!r}."
            )
    return jnp.asarray(frequency, dtype=jnp.float64)


def assemble(
    system: System, speed: ArrayLike, frequency: ArrayLike | str | None = None
) -> Matrices:
    """Global ``M, K, C, G`` of ``system`` at driving speed ``speed`` (rad/s).

    ``G`` already includes each shaft's signed speed (``G = sum_s Omega_s G_s``). Compiled once per
    system structure; new parameter values of the same shapes reuse the compiled code. Bearing
    speed tables are checked against the speed when it is concrete (``ValueError`` otherwise).
    ``frequency``: for a system with frequency-dependent elements
    (``ElementKind.frequency_dependent``), the excitation frequency (rad/s) at which they are
    evaluated, or ``"synchronous"`` (each at its own shaft's running frequency); required for
    such a system, ignored otherwise.

    Example:
      >>> import jaxrotor as jr
      >>> shaft = jr.Shaft("rotor", lengths=[0.5, 0.5], outer_diameters=[0.05, 0.05])
      >>> mats = jr.assemble(jr.System(shafts=[shaft]), speed=0.0)
      >>> mats.M.shape
      (15, 15)
    """
    check_speed_range(system, speed)
    w = frequency_argument(system, frequency, "assemble")
    if w is None:
        return _assemble_jit(system, speed)
    return _assemble_jit(system, speed, None, None, w)


def assembly_uses_lapack(system: System, frequency: ArrayLike | str | None = None) -> bool:
    """Whether the compiled program of ``assemble(system, speed, frequency)`` calls LAPACK
    kernels (XLA custom calls ``lapack_*``: a fluid-film bearing's Newton solves, a spline
    table's moments). Two such programs running at once from two threads can deadlock XLA's
    CPU thread pool on a machine with few cores (each waits, on one of the pool's threads, for
    batch work queued behind the other; seen with jaxlib 0.10), so ``report.analyse`` keeps
    them apart (``jaxrotor._background.XLA_LOCK``). Lowers the program (traced once; the
    trace is shared with the call that follows)."""
    w = frequency_argument(system, frequency, "assemble")
    args = (system, 0.0) if w is None else (system, 0.0, None, None, w)
    return "@lapack_" in _assemble_jit.lower(*args).as_text()


def dynamic_stiffness_unjitted(system: System, speed: ArrayLike, frequency: ArrayLike) -> jax.Array:
    from .solve.stiffness import dynamic_stiffness as form  # the one place D is formed

    mats = assemble_unjitted(system, speed, frequency=frequency)  # frequency-dependent kinds at w
    return form(mats, jnp.asarray(frequency, dtype=jnp.float64))


_dynamic_stiffness_jit = jax.jit(dynamic_stiffness_unjitted)


def dynamic_stiffness(system: System, speed: ArrayLike, frequency: ArrayLike) -> jax.Array:
    """Complex dynamic stiffness ``D = K - w^2 M + i w (C + G)`` at driving speed ``speed`` and
    excitation frequency ``frequency`` = w (both rad/s); frequency-dependent elements are
    evaluated at w."""
    check_speed_range(system, speed)
    return _dynamic_stiffness_jit(system, speed, frequency)


def check_speed_range(system: System, speeds: ArrayLike) -> None:
    """Raise ``ValueError`` if a concrete driving speed is negative or outside a bearing table.

    Traced speeds are not checked here; there, out-of-table coefficients are NaN (see
    ``jaxrotor.elements.bearing``) and callers that return results check for them.
    """
    if is_traced(speeds):
        return
    sp = np.atleast_1d(speed_values(speeds, "speed"))
    if not np.all(np.isfinite(sp)):
        raise ValueError("speed: the driving speeds must be finite numbers (rad/s).")
    if np.any(sp < 0):
        raise ValueError(
            f"speed: driving speeds must be >= 0 rad/s (got min {sp.min()}); the spin direction "
            f"is set by the shafts' speed_ratio, not by the sign of the speed."
        )
    items = [
        (kind, it, kind.owner(it))
        for kind, its in system.components()
        for it in its
        if kind.speed_table(it)[0] is not None and not kind.speed_table(it)[1]
    ]
    hooks = [
        (kind, it)
        for kind, its in system.components()
        if type(kind).check_speeds is not ElementKind.check_speeds
        for it in its
    ]
    if not items and not hooks:
        return
    ratios = system.speed_ratios()
    if is_traced(ratios):
        return
    ratios = np.asarray(ratios)
    for kind, it in hooks:  # the kinds' own checks (a fluid film at zero speed, ...)
        kind.check_speeds(it, sp, ratios[[system.shaft_index(s) for s in kind.speed_shafts(it)]])
    for kind, it, owner in items:
        table = kind.speed_table(it)[0]
        if is_traced(table):
            continue
        r = kind.table_speed(ratios[[system.shaft_index(s) for s in kind.speed_shafts(it)]])
        own = r * sp
        lo, hi = float(np.asarray(table)[0]), float(np.asarray(table)[-1])
        tol = 1e-9 * max(abs(hi), 1.0)
        if own.min() < lo - tol or own.max() > hi + tol:
            raise ValueError(
                f"{owner}: its speed table covers {lo:.6g}..{hi:.6g} rad/s "
                f"({lo * 30 / np.pi:.6g}..{hi * 30 / np.pi:.6g} rpm) but the requested driving "
                f"speeds put its shaft at {own.min():.6g}..{own.max():.6g} rad/s. Extend the "
                f"table, narrow the speed range, or build the bearing with clamp=True to hold "
                f"the end values."
            )
