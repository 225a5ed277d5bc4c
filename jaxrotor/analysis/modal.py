"""Modal analysis: damped eigenvalues and mode shapes, Campbell data, critical speeds, torsion.

Equation of motion at driving speed Omega (see ``jaxrotor.assembly``)::

    M q'' + D q' + K q = 0,        D = C + G(Omega)   (D = G(Omega) when ``damped=False``)

Eigen-solve (one speed). The first-order pencil on ``z = [q, q']`` is ``A z = lambda E z`` with
``A = [[0, I], [-K, -D]]``, ``E = [[I, 0], [0, M]]``. It is solved in shift-invert form about a
real shift ``s > 0``: with ``P = K + s D + s^2 M`` (LU-factorised once),
``B = (A - s E)^-1 E`` has eigenvalues ``nu = 1 / (lambda - s)``, so ``lambda = s + 1/nu`` and the
eigenvectors are ``z = [phi, lambda phi]``. The shift is the model's reference frequency
``s = sqrt(min_i K_ii / M_ii)`` (an element-level frequency, far above the rotor modes but
below the stiff-bearing and tiny-inertia frequencies that a Cholesky state matrix
``[[0, I], [-M^-1/2 K M^-1/2, ...]]`` is scaled by): eigenvalue errors scale with s, not with
the largest eigenvalue of the model (1e-11 relative on a Jeffcott rotor whose near-massless
shaft has modes at 1e9 rad/s, where a Cholesky state matrix and the old ``1e-7 |lambda|_max``
threshold lost the rotor modes altogether). ``P`` is non-singular for a passive system
(``Re(x^H P x) >= s^2 x^H M x > 0``). The double zero root of the rigid-body twist of each
gear-connected group of shafts is moved to ``+-2 s`` beforehand (``_shift_rigid``, exact).

Selection. Roots come in conjugate pairs; a mode is reported once, with ``Im(lambda) > tol``
(the ``w_d > 0`` member). Roots with ``|Im(lambda)| <= tol`` do not oscillate: rigid-body zero
roots and the two real roots of each overdamped mode. They are not modes, but ``Modes.real_roots``
lists them so that a real positive root (divergence) is not hidden. ``tol`` is ``min_frequency``
if given, else ``1e-6 s`` (a free lateral rigid-body mode, not moved, scatters by about
``sqrt(eps) s``). The free motion of a mode is
``q(t) = Re(phi e^{lambda t})``; shapes are scaled so that the largest entry is 1 (real).

Labels, per mode (kinetic-energy shares; ``M`` is block-diagonal per shaft and has no
lateral-torsional coupling, so the shares below add up exactly):

* ``torsional_share``: share of ``Re(phi^H M phi)`` in the twist DOFs ``theta_z``; a mode is
  "torsional" when it exceeds 0.5.
* ``forward_share``: the lateral part of ``phi`` splits node by node into a forward part, whose
  translation ``(U, V)`` and slope ``(theta_y, -theta_x)`` turn from +X to +Y
  (``U_f = (U + iV)/2``, ``V_f = -i U_f``), and a backward part (the rest). For a rotor whose mass
  is axisymmetric (shaft and disk matrices are), the two parts are M-orthogonal, so
  ``E_lat = E_f + E_b`` exactly, whatever the bearings. Each shaft is judged against its OWN spin:
  on a shaft turning about -Z (a counter-rotating driven shaft, or ``speed_ratio < 0``) the
  global backward part is its forward whirl. ``forward_share = E_forward / E_lat``;
  ``whirl`` = +1 if it exceeds 0.5, -1 if not, and 0 for a mode with no lateral motion
  (lateral share below 1e-9: a pure torsional mode has no whirl direction).

Campbell tracking (``campbell(..., track=True)``): consecutive speeds are matched by the
mass-weighted modal assurance criterion ``MAC_jk = |phi_j^H M psi_k|^2 / (phi_j^H M phi_j
psi_k^H M psi_k)`` (greedy assignment of the largest MAC first); forward and backward modes of
an axisymmetric rotor are M-orthogonal, so a forward branch keeps its column through a crossing.

Reference: Friswell, Penny, Garvey & Lees, "Dynamics of Rotating Machines", CUP 2010, ch. 3 and
6 (state space, whirl, Campbell diagrams); Tisseur & Meerbergen, "The quadratic eigenvalue
problem", SIAM Review 43 (2001) 235-286 (linearisation, shift-invert).
"""

from __future__ import annotations

import warnings
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .. import dofs
from .._background import check_cancelled, shared_map
from .._geev import geev
from .._validate import float_array, speed_values
from ..assembly import assemble, assemble_unjitted, check_speed_range
from ..model.system import System

_RIGID_TOL = 1e-6  # default oscillation threshold, in units of the reference frequency s
_CHUNK = 16  # Campbell speeds solved (possibly by two threads) before their shapes are dropped
_NO_LATERAL = 1e-9  # lateral energy share below which a mode has no whirl direction


# ----------------------------------------------------------------------------- core (traced)
def _reference_frequency(M, K, xp=jnp):
    """s = sqrt(min_i K_ii / M_ii) over the DOFs with stiffness (rad/s); 1 if there are none.
    ``xp``: ``jax.numpy`` (traced) or ``numpy`` (host)."""
    kd, md = xp.abs(xp.diag(K)), xp.diag(M)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = xp.where(kd > 0, kd / md, xp.inf)
    s2 = xp.min(ratio)
    return xp.sqrt(xp.where(xp.isfinite(s2) & (s2 > 0), s2, 1.0))


def _rigid_torsion(system: System, xp=jnp):
    """Rigid-body twist vectors R (n_dof, g), one per gear-connected group of shafts.

    Turning every shaft of a group by its speed ratio (``theta_z = r_s`` on all its nodes) twists
    no shaft and compresses no mesh (``r_b1 r_1 + r_b2 r_2 = 0``), and no bearing or gyroscopic
    term acts on theta_z, so ``K R = K^T R = D R = D^T R = 0``: a double zero root per group.
    ``xp``: ``jax.numpy`` (traced speed ratios) or ``numpy`` (host; the same values).
    """
    n_shafts = len(system.shafts)
    group = list(range(n_shafts))

    def root(i):
        while group[i] != i:
            i = group[i]
        return i

    for g in system.gears:
        a, b = root(system.shaft_index(g.driving_shaft)), root(system.shaft_index(g.driven_shaft))
        group[max(a, b)] = min(a, b)
    labels = sorted({root(i) for i in range(n_shafts)})
    col = np.array([labels.index(root(i)) for i in range(n_shafts)])
    nodes = np.asarray(system.topology.n_nodes)
    owner = np.repeat(np.arange(n_shafts), nodes)  # shaft of each node
    rows = dofs.torsional_indices(system.n_dof)
    ratios = system.speed_ratios()
    if xp is np:
        out = np.zeros((system.n_dof, len(labels)))
        out[rows, col[owner]] = np.asarray(ratios)[owner]
        return out
    return jnp.zeros((system.n_dof, len(labels))).at[rows, col[owner]].set(ratios[owner])


def _shift_rigid(M, K, D, R, value, xp=jnp):
    """``K + value sum_g M r_g r_g^T M / (r_g^T M r_g)``: moves the double zero root of each
    rigid-body vector r_g to ``lambda^2 = -value`` and leaves every other root unchanged.

    Exact when ``K r = K^T r = D r = D^T r = 0`` (then ``r^T M phi = 0`` for every mode with
    ``lambda != 0``, and the added term annihilates phi). Each r_g is checked in the graph and only
    shifted where it is a null vector (to rounding), so a future component acting on theta_z
    switches the shift off instead of changing the physics. Returns (K', mask of shifted groups).
    ``xp``: ``jax.numpy`` (traced) or ``numpy`` (host).
    """
    MR = M @ R
    norm = xp.sum(R * MR, axis=0)

    def null(A):  # A r = A^T r = 0 to rounding: |A r| <= 1e-10 |A| |r| row by row
        bound = 1e-10 * (xp.abs(A) @ xp.abs(R))
        bound_t = 1e-10 * (xp.abs(A).T @ xp.abs(R))
        return xp.all(xp.abs(A @ R) <= bound, 0) & xp.all(xp.abs(A.T @ R) <= bound_t, 0)

    ok = null(K) & null(D) & (norm > 0)
    w = xp.where(ok, value / xp.where(norm > 0, norm, 1.0), 0.0)
    return K + (MR * w) @ MR.T, ok


def _eigen(M, K, D, R, vectors: bool):
    """All 2n roots of ``lambda^2 M + lambda D + K`` (shift-invert), and phi (n, 2n) if asked.

    Works in the time scale 1/s (``lambda = s mu``): ``P = K + s D + s^2 M`` and
    ``B = [[X1, X2], [I + X1, X2]]`` with ``[X1, X2] = -P^-1 [s D + s^2 M, s^2 M]``, whose
    eigenvalues are ``1/(mu - 1)``; every block of B is O(1) for the modes near s. The rigid-body
    twist of each gear group (``R``) is first moved from the defective double root 0 to the
    simple real roots ``+-2 s`` (``_shift_rigid``): a defective root scatters by the square root
    of the rounding error, and by far more than ``1e-6 s`` when a node has tiny inertia. Returns
    (lambda (2n,), phi, s, mask of shifted groups).
    """
    n = M.shape[0]
    s = _reference_frequency(M, K)
    K, shifted = _shift_rigid(M, K, D, R, -4.0 * s * s)
    m_s, d_s = s * s * M, s * D
    lu = jax.scipy.linalg.lu_factor(K + d_s + m_s)
    x = -jax.scipy.linalg.lu_solve(lu, jnp.concatenate([d_s + m_s, m_s], axis=1))
    top = jnp.concatenate([jnp.eye(n), jnp.zeros((n, n))], axis=1)
    b = jnp.concatenate([x, top + x], axis=0)
    if vectors:
        nu, vec = jnp.linalg.eig(b)
        phi = vec[:n]
    else:
        nu, phi = jnp.linalg.eigvals(b), None
    tiny = jnp.finfo(jnp.float64).tiny
    safe = jnp.where(jnp.abs(nu) > tiny, nu, tiny)
    lam = s * (1.0 + 1.0 / safe)
    return lam, phi, s, shifted


def _select(lam, s, min_frequency, n_modes: int):
    """Indices (n_modes,) of the oscillating roots (Im > tol) by ascending Im, and a validity mask.

    ``min_frequency < 0`` means the default threshold ``_RIGID_TOL * s``.
    """
    tol = jnp.where(min_frequency >= 0, min_frequency, _RIGID_TOL * s)
    osc = lam.imag > tol
    order = jnp.argsort(jnp.where(osc, lam.imag, jnp.inf))[:n_modes]
    return order, osc[order], tol


def _dof_masks(system: System):
    """(spin sign per DOF, twist mask) as numpy arrays (static topology)."""
    nodes = np.asarray(system.topology.n_nodes)
    spin = np.repeat(np.asarray(system.topology.spin, dtype=np.float64), nodes * dofs.PER_NODE)
    twist = dofs.mask("torsional", system.n_dof)
    return spin, twist


def _forward_part(phi, xp=jnp):
    """The forward-whirling part (global +Z sense) of the lateral motion of phi (n_dof, m)."""
    p = phi.reshape(-1, dofs.PER_NODE, phi.shape[-1])
    iu, iv, itx, ity = (dofs.ALIASES[n] for n in ("u", "v", "theta_x", "theta_y"))
    u, v, tx, ty = p[:, iu], p[:, iv], p[:, itx], p[:, ity]
    uf = 0.5 * (u + 1j * v)
    af = 0.5 * (ty - 1j * tx)  # slope pair (theta_y, -theta_x) turns like (u, v)
    if xp is np:
        f = np.zeros(p.shape, dtype=uf.dtype)
        f[:, iu], f[:, iv], f[:, itx], f[:, ity] = uf, -1j * uf, 1j * af, af
    else:
        f = jnp.zeros(p.shape, dtype=uf.dtype)
        f = f.at[:, iu].set(uf).at[:, iv].set(-1j * uf).at[:, itx].set(1j * af).at[:, ity].set(af)
    return f.reshape(phi.shape)


def _energy(M, phi, xp=jnp):
    """Per-DOF kinetic-energy density Re(conj(phi) * (M phi)), shape (n_dof, m)."""
    return xp.real(xp.conj(phi) * (M.astype(phi.dtype) @ phi))


def _labels(system: System, M, phi, xp=jnp):
    """(torsional share, forward share (own-shaft sense), lateral share) of each column of phi.
    ``xp``: ``jax.numpy`` (traced) or ``numpy`` (host)."""
    spin, twist = _dof_masks(system)
    e = _energy(M, phi, xp)
    total = e.sum(0)
    tors = xp.where(twist[:, None], e, 0.0).sum(0) / total
    lat_phi = xp.where(twist[:, None], 0.0, phi)
    fwd_phi = _forward_part(phi, xp)
    e_f, e_b = _energy(M, fwd_phi, xp), _energy(M, lat_phi - fwd_phi, xp)
    plus = spin[:, None] > 0
    own_f = xp.where(plus, e_f, e_b).sum(0)
    own_b = xp.where(plus, e_b, e_f).sum(0)
    lat = own_f + own_b
    fshare = xp.where(lat > 0, own_f / xp.where(lat > 0, lat, 1.0), 0.5)
    return tors, fshare, lat / total


def _matrices(system: System, speed, damped):
    """M, K, D = G + damped C (``damped`` a traced 0/1 weight: one compile for both) and R."""
    mats = assemble_unjitted(system, speed)
    return mats.M, mats.K, mats.G + damped * mats.C, _rigid_torsion(system)


def _modes_one(system: System, speed, min_frequency, damped):
    """Every mode at one speed, labelled (traced); n_modes is applied by the caller."""
    M, K, D, R = _matrices(system, speed, damped)
    lam, phi, s, shifted = _eigen(M, K, D, R, vectors=True)
    idx, valid, tol = _select(lam, s, min_frequency, M.shape[0])
    phi = phi[:, idx]
    tors, fshare, lat = _labels(system, M, phi)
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
#: same steps on the host instead (``_solve_host``), where nothing needs a gradient: XLA's CPU
#: ``eig`` is LAPACK's ``dgeev`` as well, so compiling it bought no speed, only 1-2 s of compile
#: time per system structure, and the host form can skip the eigenvectors where only frequencies
#: are needed. The two agree to rounding (``tests/test_modal.py``).
_modes_jit = jax.jit(_modes_one)


class _Host:
    """What the host eigen-solves of one system need, built once per analysis: the rigid twist
    vectors and the matrices at each speed (from the compiled ``assemble``, shared by every
    analysis and grid length)."""

    def __init__(self, system: System):
        self.system = system
        self.R = _rigid_torsion(system, xp=np)

    def matrices(self, speed: float) -> tuple[np.ndarray, ...]:
        """M, K, C, G (numpy) at driving speed ``speed`` (rad/s). Each eigen-solve starts here,
        so a cancelled background analysis (``jaxrotor._background``) stops here."""
        check_cancelled()
        mats = assemble(self.system, float(speed))
        return tuple(np.asarray(x) for x in (mats.M, mats.K, mats.C, mats.G))


def _eigen_host(M, K, D, R, vectors: bool):
    """``_eigen`` in numpy/LAPACK: the same shift-invert steps on the same matrices, so the
    roots agree with the traced solve to rounding. Non-finite matrices, a singular ``P`` or a
    QR failure give NaN roots (the callers raise, naming the speed), as the traced solve does."""
    from scipy.linalg import lapack  # imported here: ``import jaxrotor`` stays light

    n = M.shape[0]
    s = float(_reference_frequency(M, K, xp=np))
    K, shifted = _shift_rigid(M, K, D, R, -4.0 * s * s, xp=np)
    m_s, d_s = s * s * M, s * D
    lu, piv, info = lapack.dgetrf(K + d_s + m_s)
    x, info_s = lapack.dgetrs(lu, piv, np.concatenate([d_s + m_s, m_s], axis=1))
    try:
        if info != 0 or info_s != 0:
            raise np.linalg.LinAlgError("singular shift-invert matrix")
        b = np.concatenate([-x, -x], axis=0)
        b[np.arange(n, 2 * n), np.arange(n)] += 1.0  # [[X1, X2], [I + X1, X2]]
        nu, vec = geev(b, vectors)
    except np.linalg.LinAlgError:
        nan = np.full(2 * n, np.nan + 1j * np.nan)
        return nan, (np.full((n, 2 * n), np.nan + 0j) if vectors else None), s, shifted
    tiny = np.finfo(np.float64).tiny
    safe = np.where(np.abs(nu) > tiny, nu, tiny)
    lam = s * (1.0 + 1.0 / safe)
    return lam, (vec[:n] if vectors else None), s, shifted


def _solve_host(
    host: _Host, speed: float, min_frequency: float, damped: bool, n_label: int | None
) -> dict:
    """``_modes_one`` on the host, as numpy arrays: every root at ``speed``, the oscillating
    ones ordered by ascending Im (``idx``, ``valid``), and for the ``n_label`` lowest of them
    (all if None, none if 0) the mode shapes ``phi`` and their energy labels; with
    ``n_label=0`` no eigenvectors are computed (about 40 % less work per solve)."""
    M, K, C, G = host.matrices(speed)
    D = G + C if damped else G
    lam, phi, s, shifted = _eigen_host(M, K, D, host.R, vectors=n_label != 0)
    tol = min_frequency if min_frequency >= 0 else _RIGID_TOL * s
    osc = lam.imag > tol
    idx = np.argsort(np.where(osc, lam.imag, np.inf), kind="stable")
    r = dict(lam_all=lam, tol=tol, idx=idx, valid=osc[idx], s=s, shifted=shifted, M=M, K=K)
    r["R"] = host.R
    if phi is not None:
        phi = phi[:, idx[:n_label]]
        with np.errstate(invalid="ignore", divide="ignore"):  # NaN roots: raised by the caller
            r["tors"], r["fshare"], r["lat"] = _labels(host.system, M, phi, xp=np)
        r["phi"] = phi
    return r


def _frequencies(host: _Host, speeds: np.ndarray, n_modes: int) -> np.ndarray:
    """The n_modes lowest oscillating undamped frequencies ``Im(lambda)`` (NaN-padded),
    (len(speeds), n_modes), eigenvalues only; raises if an eigenvalue is non-finite."""

    def one(sp):
        r = _solve_host(host, float(sp), -1.0, False, 0)
        if not np.all(np.isfinite(r["lam_all"])):
            _raise_non_finite("critical_speeds", sp)
        idx, valid = r["idx"][:n_modes], r["valid"][:n_modes]
        return np.where(valid, r["lam_all"][idx].imag, np.nan)

    return np.array(shared_map(one, speeds)).reshape(speeds.size, n_modes)


def _mac_np(M: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Mass-weighted MAC between the columns of a (n, p) and b (n, q): shape (p, q) (the host
    side of the Campbell tracking)."""
    Ma = M @ a
    cross = np.abs(np.conj(Ma).T @ b) ** 2
    ea = np.real(np.sum(np.conj(a) * Ma, axis=0))
    eb = np.real(np.sum(np.conj(b) * (M @ b), axis=0))
    return cross / (ea[:, None] * eb[None, :])


# ----------------------------------------------------------------------------- modal
class Modes(NamedTuple):
    """Modes at one speed, ordered by damped natural frequency (ascending).

    Attributes:
      eigenvalues: complex (m,) ``lambda`` (1/s), ``Im(lambda) > 0``.
      frequencies: damped natural frequencies ``w_d = Im(lambda)`` (rad/s).
      natural_frequencies: undamped natural frequencies ``w_n = |lambda|`` (rad/s).
      damping_ratios: ``zeta = -Re(lambda)/|lambda|``.
      log_decrements: ``delta = -2 pi Re(lambda)/Im(lambda) = 2 pi zeta / sqrt(1 - zeta^2)``
        (API 684 stability measure; negative means unstable).
      shapes: complex (n_dof, m) mode shapes, columns scaled to a largest entry of 1.
      torsional_share: (m,) kinetic-energy share in the theta_z DOFs.
      forward_share: (m,) share of the lateral kinetic energy whirling forward (own-shaft sense).
      whirl: (m,) +1 forward, -1 backward, 0 no lateral motion.
      real_roots: real parts of the non-oscillating roots (``|Im| <= tol``), ascending: rigid-body
        zeros (two per rigid-body mode) and the two real roots of each overdamped mode. A value
        clearly above 0 is a divergence instability.
    """

    eigenvalues: np.ndarray
    frequencies: np.ndarray
    natural_frequencies: np.ndarray
    damping_ratios: np.ndarray
    log_decrements: np.ndarray
    shapes: np.ndarray
    torsional_share: np.ndarray
    forward_share: np.ndarray
    whirl: np.ndarray
    real_roots: np.ndarray = np.zeros(0)

    @property
    def kinds(self) -> list[str]:
        """'torsional' or 'lateral' for each mode."""
        return ["torsional" if s > 0.5 else "lateral" for s in self.torsional_share]

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.frequencies / (2 * np.pi)


def _whirl(fshare, lat) -> np.ndarray:
    w = np.where(np.asarray(fshare) > 0.5, 1, -1)
    return np.where(np.asarray(lat) < _NO_LATERAL, 0, w)


def _damping(lam):
    lam = np.asarray(lam)
    wn = np.abs(lam)
    return wn, -lam.real / wn, -2 * np.pi * lam.real / lam.imag


def _check_n_modes(n_modes, where: str) -> None:
    if isinstance(n_modes, bool) or not isinstance(n_modes, int | np.integer) or n_modes < 1:
        raise ValueError(f"{where}: n_modes must be a positive integer, got {n_modes!r}.")


def _check_min_frequency(min_frequency, where: str) -> float:
    if min_frequency is None:
        return -1.0
    mf = float(min_frequency)
    if not np.isfinite(mf) or mf < 0:
        raise ValueError(
            f"{where}: min_frequency must be a finite number >= 0 rad/s (or None for "
            f"the default rigid-body threshold), got {min_frequency!r}."
        )
    return mf


def _raise_non_finite(where: str, speeds) -> None:
    raise ValueError(
        f"{where}: the eigen-solve returned non-finite eigenvalues at driving speed(s) "
        f"{np.atleast_1d(speeds).tolist()} rad/s. The system matrices are not finite there: check "
        f"the component parameters for NaN/inf and that the mass matrix is positive definite "
        f"(every node needs mass or inertia in every DOF)."
    )


def _real_roots(lam, tol, s, shifted) -> np.ndarray:
    """Non-oscillating roots; the rigid-body roots moved to +-2s are reported as exact zeros."""
    real = lam.real[np.abs(lam.imag) <= tol]
    for _ in range(int(np.sum(shifted))):
        for target in (2 * s, -2 * s):
            real = np.delete(real, np.argmin(np.abs(real - target)))
    return np.sort(np.concatenate([real, np.zeros(2 * int(np.sum(shifted)))]))


def modal(
    system: System,
    speed=0.0,
    *,
    n_modes: int | None = None,
    damped: bool = True,
    min_frequency: float | None = None,
) -> Modes:
    """Damped (or undamped, ``damped=False``: C dropped, gyroscopics kept) modes at a speed.

    Args:
      system: the rotor train.
      speed: driving speed Omega (rad/s, >= 0).
      n_modes: keep the n_modes lowest modes (default: all).
      damped: include the damping matrix C.
      min_frequency: roots with ``Im(lambda) <= min_frequency`` (rad/s) do not count as modes
        (they go to ``Modes.real_roots`` when ``|Im| <= min_frequency``); default ``1e-6 s`` with
        ``s = sqrt(min_i K_ii / M_ii)`` the model's reference frequency (module docstring).

    Solves ``(lambda^2 M + lambda (C + G(Omega)) + K(Omega)) phi = 0`` in shift-invert state
    space; see the module docstring for the selection of one root per conjugate pair and for the
    energy labels.

    Example (a 10 kg Jeffcott rotor on k = 1e6 N/m with zeta = 0.02, physics notes 5.1):
      >>> import jaxrotor as jr
      >>> light = jr.Material(rho=1e-6, E=200e9, G=79.3e9)
      >>> shaft = jr.Shaft("j", lengths=[0.2], outer_diameters=[0.05], material=light,
      ...                  rotary_inertia=False)
      >>> c = 2 * 0.02 * (1e6 * 10) ** 0.5
      >>> sys = jr.System(shafts=[shaft],
      ...     disks=[jr.Disk("j", n, mass=5.0, Ip=0.0, It=0.0) for n in (0, 1)],
      ...     bearings=[jr.Bearing("j", n, kxx=5e5, kyy=5e5, cxx=c / 2, cyy=c / 2)
      ...               for n in (0, 1)])
      >>> m = jr.modal(sys, 0.0, n_modes=2)
      >>> [round(float(x), 3) for x in m.natural_frequencies], round(float(m.damping_ratios[0]), 4)
      ([316.228, 316.228], 0.02)
    """
    if n_modes is not None:
        _check_n_modes(n_modes, "modal")
    mf = _check_min_frequency(min_frequency, "modal")
    check_speed_range(system, speed)
    r = _solve_host(_Host(system), speed, mf, bool(damped), n_modes)
    return _modes_from(r, n_modes, "modal", speed)


def _modes_from(r: dict, n_modes: int | None, where: str, speed) -> Modes:
    """``Modes`` from one ``_solve_host`` result (the n_modes lowest; all if None)."""
    if not np.all(np.isfinite(r["lam_all"])):
        _raise_non_finite(where, speed)
    keep = np.flatnonzero(r["valid"])[:n_modes]
    lam = r["lam_all"][r["idx"][keep]]
    shapes = r["phi"][:, keep]
    if shapes.shape[1]:
        big = np.argmax(np.abs(shapes), axis=0)
        shapes = shapes / shapes[big, np.arange(shapes.shape[1])]
    wn, zeta, logdec = _damping(lam)
    real_roots = _real_roots(r["lam_all"], r["tol"], r["s"], r["shifted"])
    fs = r["fshare"][keep]
    return Modes(
        eigenvalues=lam,
        frequencies=lam.imag,
        natural_frequencies=wn,
        damping_ratios=zeta,
        log_decrements=logdec,
        shapes=shapes,
        torsional_share=r["tors"][keep],
        forward_share=fs,
        whirl=_whirl(fs, r["lat"][keep]),
        real_roots=real_roots,
    )


# ----------------------------------------------------------------------------- Campbell
class Campbell(NamedTuple):
    """Campbell data over a grid of driving speeds.

    Arrays have shape (n_speeds, n_modes). Without tracking, column j is the j-th lowest mode at
    each speed; with ``track=True`` a column follows one branch by MAC. Entries are NaN (``whirl``
    0) where a speed has no mode for that column (fewer oscillating modes than ``n_modes``).
    ``speeds`` are driving speeds (rad/s) and ``speed_ratios`` the signed shaft ratios, so shaft s
    runs at ``|speed_ratios[s]| speeds`` (its 1x line). ``mac`` (tracked only): the MAC of each
    entry with the previous speed's entry in the same column (NaN in the first row and where a
    column holds no mode, or a mode new to the column); ``None`` without tracking.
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
    speeds,
    *,
    n_modes: int = 12,
    damped: bool = True,
    min_frequency: float | None = None,
    track: bool = False,
) -> Campbell:
    """Modes over a grid of driving speeds (rad/s), one eigen-solve per speed.

    Args:
      system: the rotor train.
      speeds: driving speeds (rad/s, >= 0), any order (tracking follows the given order).
      n_modes: modes per speed (the n_modes lowest oscillating modes).
      damped: include C (``False``: undamped, gyroscopics kept).
      min_frequency: oscillation threshold (rad/s), as in ``modal``.
      track: reorder the columns so that each follows a branch by MAC between consecutive
        speeds (module docstring) instead of frequency order. Branches may leave or enter the
        window of the n_modes lowest modes; a column whose branch leaves hands over to the
        entering one (its ``mac`` entry shows the break).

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
    _check_n_modes(n_modes, "campbell")
    mf = _check_min_frequency(min_frequency, "campbell")
    speeds = np.atleast_1d(speed_values(speeds, "campbell"))
    if speeds.ndim != 1 or speeds.size == 0:
        raise ValueError("campbell: speeds must be a non-empty 1-D grid of driving speeds (rad/s).")
    check_speed_range(system, speeds)
    m = min(int(n_modes), system.n_dof)
    rows = {k: [] for k in ("lam", "valid", "tors", "fshare", "lat", "finite", "mac")}
    host = _Host(system)

    def one(sp):  # what the grid keeps of one solve (shapes and M only to track)
        r = _solve_host(host, float(sp), mf, bool(damped), m)
        keep = {key: r[key][:m] for key in ("valid", "tors", "fshare", "lat")}
        keep.update(lam=r["lam_all"][r["idx"][:m]], finite=np.all(np.isfinite(r["lam_all"])))
        return keep, ((r["phi"], r["M"]) if track else None)

    prev = None
    for start in range(0, speeds.size, _CHUNK):  # the speeds are independent; MAC in order
        for r, shapes in shared_map(one, speeds[start : start + _CHUNK]):
            for key in ("lam", "valid", "tors", "fshare", "lat", "finite"):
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
        _raise_non_finite("campbell", speeds[~out["finite"]])
    valid = out["valid"]
    lam = np.where(valid, out["lam"], np.nan + 1j * np.nan)
    fields = {"tors": out["tors"], "fshare": out["fshare"], "lat": out["lat"]}
    score = None
    if track:
        order, score = _track(out["mac"], valid)
        take = lambda a: np.take_along_axis(a, order, axis=1)  # noqa: E731
        lam, valid = take(lam), take(valid)
        fields = {key: take(v) for key, v in fields.items()}
    _, zeta, logdec = _damping(lam)
    whirl = np.where(valid, _whirl(fields["fshare"], fields["lat"]), 0)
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
    )


# ----------------------------------------------------------------------------- critical speeds
class CriticalSpeed(NamedTuple):
    """An undamped critical speed: driving speed where a natural frequency meets a 1x line."""

    speed: float  # driving speed (rad/s)
    shaft: str  # whose 1x excitation line is crossed
    shaft_speed: float  # that shaft's speed (rad/s) = natural frequency
    mode: int  # mode index (frequency order) at the crossing
    whirl: int  # +1 forward, -1 backward, 0 no lateral motion
    torsional_share: float


def _illinois(g, a, b, fa, fb, xtol: float, max_iter: int):
    """Illinois (modified regula falsi) on all brackets [a, b] at once; g maps an array of
    speeds to residuals in one batched evaluation. Returns (roots, converged)."""

    def narrow(a, b):
        return np.abs(b - a) <= xtol * np.maximum(np.abs(b), 1.0)

    done = (fb == 0) | narrow(a, b)
    for _ in range(max_iter):
        live = np.flatnonzero(~done)
        if live.size == 0:
            break
        al, bl, fal, fbl = a[live], b[live], fa[live], fb[live]
        c = np.clip(bl - fbl * (bl - al) / (fbl - fal), np.minimum(al, bl), np.maximum(al, bl))
        fc = g(c, live)
        bad = ~np.isfinite(fc)
        flip = np.sign(fc) * np.sign(fbl) < 0
        a[live] = np.where(bad, al, np.where(flip, bl, al))
        fa[live] = np.where(bad, fal, np.where(flip, fbl, 0.5 * fal))  # halve the stale end
        b[live], fb[live] = np.where(bad, bl, c), np.where(bad, fbl, fc)
        done[live] = bad | (fb[live] == 0) | narrow(a[live], b[live])
    return b, (fb == 0) | narrow(a, b)


def critical_speeds(
    system: System,
    speed_range,
    *,
    n_grid: int = 200,
    n_modes: int = 12,
    shafts: tuple[str, ...] | None = None,
    refine: int = 50,
    xtol: float = 1e-12,
) -> list[CriticalSpeed]:
    """Undamped critical speeds in ``speed_range = (lo, hi)`` (driving speed, rad/s).

    For each shaft s (default: all), the critical speeds are the driving speeds Omega at which an
    undamped natural frequency w_j(Omega) (gyroscopics and speed-dependent bearing stiffness
    included, damping dropped) equals that shaft's running frequency ``|r_s| Omega``: the
    intersections of the Campbell diagram with the shaft's 1x line, lateral and torsional
    modes alike (``torsional_share`` tells them apart). The j-th lowest frequency is continuous in
    Omega even where branches cross, so the sign changes of ``w_j(Omega) - |r_s| Omega`` on an
    ``n_grid`` grid bracket every crossing (two crossings of one branch within a grid step can be
    missed). All brackets are then refined together by the Illinois method (superlinear, never
    leaves its bracket), each iteration one batched eigenvalue-only solve, until each bracket is
    narrower than ``xtol`` (relative) or after ``refine`` iterations (a ``RuntimeWarning`` names
    any crossing left unconverged). Whirl and torsional share come from ``modal`` at the root.

    Example (a 4-element rotor with a central disk on stiff bearings; the gyroscopic stiffening
    of the disk (Ip > It) keeps the second forward mode above the 1x line):
      >>> import jaxrotor as jr
      >>> shaft = jr.Shaft("rotor", lengths=[0.25] * 4, outer_diameters=[0.05] * 4)
      >>> sys = jr.System(shafts=[shaft], disks=[jr.Disk("rotor", 2, mass=20.0, Ip=0.2, It=0.1)],
      ...                 bearings=[jr.Bearing("rotor", n, kxx=1e8, kyy=1e8) for n in (0, 4)])
      >>> [(round(c.speed, 3), c.whirl) for c in jr.critical_speeds(sys, (1.0, 2000.0))]
      [(323.526, -1), (323.788, 1), (1360.453, -1)]
    """
    lo, hi = (
        float(x) for x in float_array(speed_range, "speed_range", "critical_speeds", shape=(2,))
    )
    if not 0 <= lo < hi:
        raise ValueError(
            f"critical_speeds: speed_range must be (lo, hi) with 0 <= lo < hi, "
            f"got {speed_range}."
        )
    _check_n_modes(n_modes, "critical_speeds")
    if isinstance(n_grid, bool) or not isinstance(n_grid, int | np.integer) or n_grid < 2:
        raise ValueError(f"critical_speeds: n_grid must be an integer >= 2, got {n_grid!r}.")
    names = [s.name for s in system.shafts]
    chosen = names if shafts is None else list(shafts)
    for name in chosen:
        if name not in names:
            raise ValueError(
                f"critical_speeds: shafts holds {name!r}, which is not a shaft of "
                f"this system; the shafts are {names}."
            )
    grid = np.linspace(lo, hi, int(n_grid))
    check_speed_range(system, grid)
    m = min(int(n_modes), system.n_dof)
    host = _Host(system)
    freqs = _frequencies(host, grid, m)
    ratios = np.abs(np.asarray(system.speed_ratios()))
    brackets = []  # (a, b, fa, fb, branch, |ratio|, shaft name)
    for name in chosen:
        r = float(ratios[system.shaft_index(name)])
        g = freqs - r * grid[:, None]
        for j in range(m):
            gj = g[:, j]
            ok = np.isfinite(gj[:-1]) & np.isfinite(gj[1:])
            for i in np.flatnonzero(ok & ((gj[:-1] > 0) != (gj[1:] > 0))):
                brackets.append((grid[i], grid[i + 1], gj[i], gj[i + 1], j, r, name))
    if not brackets:
        return []
    a, b, fa, fb = (np.array([br[k] for br in brackets], dtype=np.float64) for k in range(4))
    branch = np.array([br[4] for br in brackets])
    ratio = np.array([br[5] for br in brackets])

    def residual(x, live):
        f = _frequencies(host, x, m)
        return f[np.arange(x.size), branch[live]] - ratio[live] * x

    x, conv = _illinois(residual, a, b, fa, fb, float(xtol), int(refine))
    if not np.all(conv):
        bad = [(brackets[k][6], brackets[k][4], float(x[k])) for k in np.flatnonzero(~conv)]
        warnings.warn(
            f"critical_speeds: {len(bad)} crossing(s) did not converge to xtol={xtol} in "
            f"{refine} iterations (shaft, branch, last estimate rad/s): {bad}. Raise "
            f"'refine', or refine 'n_grid' if a branch changes index there (a mode "
            f"appearing or vanishing).",
            RuntimeWarning,
            stacklevel=2,
        )

    def label(key):  # whirl and torsional share of branch j at a root: one solve with vectors
        speed, j = key
        md = _modes_from(_solve_host(host, speed, -1.0, False, j + 1), j + 1, where, speed)
        return (int(md.whirl[j]), float(md.torsional_share[j])) if j < len(md.whirl) else None

    where = "critical_speeds"
    keys = sorted({(float(x[k]), br[4]) for k, br in enumerate(brackets)})
    labels = dict(zip(keys, shared_map(label, keys), strict=True))
    found = []
    for k, br in enumerate(brackets):
        j = br[4]
        whirl, tors = labels[(float(x[k]), j)] or (0, float("nan"))
        found.append(CriticalSpeed(float(x[k]), br[6], float(br[5] * x[k]), j, whirl, tors))
    return sorted(found, key=lambda c: (c.speed, c.shaft))


# ----------------------------------------------------------------------------- torsion
def _torsion_only(system: System, M: np.ndarray, K: np.ndarray, R: np.ndarray):
    """Eigenvalues w^2 (ascending) of the theta_z-only model, by shift-invert about sigma, in
    numpy from the full matrices ``M``, ``K`` and the rigid twist vectors ``R`` at one speed.

    With ``sigma = min_i K_ii / M_ii`` and ``K + sigma M = L L^T``, ``L^-1 M L^-T`` has
    eigenvalues ``1/(w^2 + sigma)``: errors scale with sigma (the low end of the spectrum), not
    with the largest ``w^2``, and a node with tiny inertia (a massless gear) only adds a tiny
    eigenvalue. The rigid-body twist of each gear group is first moved to ``w^2 = -sigma/2``
    (``_shift_rigid``), so it cannot leak into the reported frequencies. A symmetric problem of
    one DOF per node: numpy solves it in far less time than compiling it would take.
    """
    tz = dofs.torsional_indices(system.n_dof)
    m, k = M[np.ix_(tz, tz)], K[np.ix_(tz, tz)]
    k = 0.5 * (k + k.T)
    sigma = float(_reference_frequency(m, k, xp=np)) ** 2
    k, _ = _shift_rigid(m, k, np.zeros_like(k), R[tz], -0.5 * sigma, xp=np)
    chol = np.linalg.cholesky(k + sigma * m)
    x = np.linalg.solve(chol, m)  # L^-1 M
    y = np.linalg.solve(chol, x.T).T  # L^-1 M L^-T
    mu = np.linalg.eigvalsh(0.5 * (y + y.T))[::-1]
    tiny = np.finfo(np.float64).tiny
    w2 = np.where(mu > tiny, 1.0 / np.where(mu > tiny, mu, 1.0) - sigma, np.inf)
    # mu below eps (relative to its largest value, 1/sigma) is rounding, not a frequency: the
    # shift-invert resolves w^2 up to sigma / eps only
    w2 = np.where(w2 > sigma / np.finfo(np.float64).eps, np.inf, w2)
    return w2, sigma


def _torsion_only_frequencies(system: System, M, K, R, speed) -> np.ndarray:
    """``torsional_frequencies(lateral="fixed")`` (all of them) from the matrices at ``speed``."""
    M, K, R = (np.asarray(x, dtype=np.float64) for x in (M, K, R))
    if not (np.all(np.isfinite(M)) and np.all(np.isfinite(K))):
        _raise_non_finite("torsional_frequencies", speed)
    try:
        w2, sigma = _torsion_only(system, M, K, R)
    except np.linalg.LinAlgError:
        _raise_non_finite("torsional_frequencies", speed)
    w = np.sqrt(np.clip(w2, 0.0, None))
    # w = inf: beyond resolution (w^2 > sigma / eps: a near-massless node on a stiff spring)
    return w[(w > _RIGID_TOL * np.sqrt(sigma)) & np.isfinite(w)]


def torsional_pair(system: System, speed, n_modes: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """``torsional_frequencies`` with ``lateral="coupled"`` and ``"fixed"`` from ONE undamped
    eigen-solve at ``speed`` (the torsion-only matrices come with it): what a report needs."""
    _check_n_modes(n_modes, "torsional_pair")
    check_speed_range(system, speed)
    r = _solve_host(_Host(system), speed, -1.0, False, None)
    coupled = _modes_from(r, None, "torsional_frequencies", speed)
    f = coupled.natural_frequencies[coupled.torsional_share > 0.5][:n_modes]
    return f, _torsion_only_frequencies(system, r["M"], r["K"], r["R"], speed)[:n_modes]


def torsional_frequencies(
    system: System, speed=0.0, *, n_modes: int = 4, lateral: str = "coupled"
) -> np.ndarray:
    """Torsional natural frequencies (rad/s) of the train, lowest first, rigid-body modes excluded.

    ``lateral="coupled"``: undamped modes of the full lateral-torsional model (gyroscopics at
    ``speed`` included) whose kinetic energy is mostly torsional (torsional share > 0.5); their
    natural frequencies ``|lambda|``. ``lateral="fixed"``: the pure torsional model (only the
    theta_z DOFs, gear centres held fixed), as in a classical torsional analysis
    (``K_t phi = w^2 M_t phi``, solved in shift-invert form in numpy after the compiled
    assembly, see ``_torsion_only``); frequencies
    beyond its resolution (``w^2 > sigma / eps``: a near-massless node on a stiff spring) are
    left out. ``n_modes``: how many to return (fewer if the model has fewer).

    Example (free-free steel shaft, 1 m, physics notes 5.5: (1/2L) sqrt(G/rho) = 1565 Hz; the
    20-element model is 0.1 % stiff):
      >>> import jaxrotor as jr, numpy as np
      >>> shaft = jr.Shaft("s", lengths=[0.05] * 20, outer_diameters=[0.1] * 20,
      ...                  material=jr.Material(rho=7850.0, E=200e9, G=200e9 / 2.6))
      >>> w = jr.torsional_frequencies(jr.System(shafts=[shaft]), lateral="fixed", n_modes=1)
      >>> np.round(w / (2 * np.pi), 1)
      array([1566.8])
    """
    _check_n_modes(n_modes, "torsional_frequencies")
    if lateral == "coupled":
        m = modal(system, speed, damped=False)
        f = m.natural_frequencies[m.torsional_share > 0.5]
        return f[:n_modes]
    if lateral != "fixed":
        raise ValueError(
            f"torsional_frequencies: lateral must be 'coupled' or 'fixed', got {lateral!r}."
        )
    check_speed_range(system, speed)
    host = _Host(system)
    M, K, _, _ = host.matrices(speed)  # the compiled assembly; the eigen-solve runs in numpy
    return _torsion_only_frequencies(system, M, K, host.R, speed)[:n_modes]
