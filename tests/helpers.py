"""Shared builders, closed-form references and small linear-algebra tools for the jaxrotor tests.

Closed forms are from ../shared/docs/physics-notes.md (relative to the project), section 5 (each
formula is written out here so a test can recompute the printed numbers). Builders are cached
(``functools.cache``) so that every test file reuses the same systems and ``jr.assemble``
compiles once per structure.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import logging
import re
from collections.abc import Callable, Iterator
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import scipy.linalg

import jaxrotor as jr

# ------------------------------------------------------------------ verification shaft (notes 5.3)
E_SS = 200e9  # Pa
NU_SS = 0.3
G_SS = E_SS / (2.0 * (1.0 + NU_SS))  # = E/2.6
RHO_SS = 7850.0  # kg/m^3
D_SS = 0.1  # m
L_SS = 1.0  # m
SS_MATERIAL = jr.Material(rho=RHO_SS, E=E_SS, G=G_SS)

#: Beam theories of the tests and the Shaft switches that select them.
THEORIES = {
    "euler_bernoulli": dict(shear=False, rotary_inertia=False),
    "rayleigh": dict(shear=False),
    "timoshenko": dict(),
}


def section(d_outer: float, d_inner: float = 0.0) -> tuple[float, float, float]:
    """Area, second moment and polar moment of a circular tube (independent numpy formulas)."""
    area = np.pi / 4.0 * (d_outer**2 - d_inner**2)
    inertia = np.pi / 64.0 * (d_outer**4 - d_inner**4)
    return area, inertia, np.pi / 32.0 * (d_outer**4 - d_inner**4)


def cowper_solid(nu: float) -> float:
    """Cowper's shear coefficient of a solid circle, 6(1+nu)/(7+6nu)."""
    return 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)


def ss_closed_form(theory: str, n: int) -> float:
    """Mode-n frequency (Hz) of the simply supported verification shaft (notes 5.3)."""
    area, inertia, _ = section(D_SS)
    k = n * np.pi / L_SS
    E, G, rho = E_SS, G_SS, RHO_SS
    if theory == "euler_bernoulli":
        w = k**2 * np.sqrt(E * inertia / (rho * area))
    elif theory == "rayleigh":
        w = np.sqrt(E * inertia * k**4 / (rho * area + rho * inertia * k**2))
    elif theory == "timoshenko":
        kappa = cowper_solid(NU_SS)
        a = rho**2 * inertia / (kappa * G)
        b = -(rho * area + rho * inertia * k**2 * (1.0 + E / (kappa * G)))
        c = E * inertia * k**4
        w2 = (-b - np.sqrt(b * b - 4.0 * a * c)) / (2.0 * a)  # the smaller root
        w = np.sqrt(w2)
    else:
        raise KeyError(theory)
    return w / (2.0 * np.pi)


def spinning_rayleigh_closed_form(n: int, spin: float) -> tuple[float, float]:
    """(forward, backward) frequencies (Hz) of the SS Rayleigh shaft spinning at ``spin`` rad/s.

    Roots w > 0 of (rho A + rho I k^2) w^2 -+ 2 rho I k^2 Omega w - E I k^4 = 0 (notes 5.4).
    """
    area, inertia, _ = section(D_SS)
    k = n * np.pi / L_SS
    a = RHO_SS * area + RHO_SS * inertia * k**2
    b = 2.0 * RHO_SS * inertia * k**2 * spin
    c = E_SS * inertia * k**4
    root = np.sqrt(b * b + 4.0 * a * c)
    return (b + root) / (2.0 * a) / (2.0 * np.pi), (-b + root) / (2.0 * a) / (2.0 * np.pi)


def free_free_torsion_closed_form(n: int) -> float:
    """f_n = (n / 2L) sqrt(G / rho) (Hz) of the verification shaft (notes 5.5)."""
    return n / (2.0 * L_SS) * np.sqrt(G_SS / RHO_SS)


def torsion_discrete_linear(n: int, n_elements: int) -> float:
    """Exact frequency (Hz) of free-free torsion mode n for ``n_elements`` equal linear elements
    with consistent mass: w^2 = (6 c^2/h^2) (1 - cos kh)/(2 + cos kh), k = n pi/L, c^2 = G/rho
    (the nodal values cos(k z_j) satisfy the FE equations, free ends included)."""
    h = L_SS / n_elements
    kh = n * np.pi / L_SS * h
    w2 = 6.0 * G_SS / RHO_SS / h**2 * (1.0 - np.cos(kh)) / (2.0 + np.cos(kh))
    return np.sqrt(w2) / (2.0 * np.pi)


def geared_two_inertia_closed_form(J1, J2, k1, k2, ratio, mesh_stiffness=None, rb1=None):
    """First torsional frequency (rad/s) of J1 -k1- gear | gear -k2- J2 (notes 5.6).

    Referred to shaft 1: J2' = n^2 J2, k2' = n^2 k2, k_e = (1/k1 + 1/(k_m r_b1^2) + 1/k2')^-1,
    w = sqrt(k_e (J1 + J2')/(J1 J2')); ``mesh_stiffness=None`` is the rigid mesh.
    """
    j2r, k2r = ratio**2 * J2, ratio**2 * k2
    flex = 0.0 if mesh_stiffness is None else 1.0 / (mesh_stiffness * rb1**2)
    ke = 1.0 / (1.0 / k1 + flex + 1.0 / k2r)
    return np.sqrt(ke * (J1 + j2r) / (J1 * j2r))


# ------------------------------------------------------------------ builders
def uniform_shaft(
    n_elements: int,
    *,
    name: str = "shaft",
    length: float = L_SS,
    diameter: float = D_SS,
    material: jr.Material = SS_MATERIAL,
    **kwargs,
) -> jr.Shaft:
    """A uniform solid shaft of ``n_elements`` equal elements."""
    return jr.Shaft(
        name,
        lengths=np.full(n_elements, length / n_elements),
        outer_diameters=np.full(n_elements, diameter),
        material=material,
        **kwargs,
    )


@functools.cache
def ss_model(theory: str, n_elements: int, speed_ratio: float | None = None):
    """(system, Matrices at zero speed) of the free verification shaft; one compile each."""
    shaft = uniform_shaft(n_elements, speed_ratio=speed_ratio, **THEORIES[theory])
    system = jr.System(shafts=[shaft])
    return system, jr.assemble(system, 0.0)


#: Data of the geared test rig (two shafts, disks, speed-table bearings, a damped spur mesh).
RIG_RATIO = 3.46345
RIG_RB1 = 0.1
RIG_RB2 = RIG_RB1 / RIG_RATIO
RIG_KM = 5e8
RIG_CM = 2e3
RIG_DRIVER_TABLE = dict(  # driver node 0, unclamped, speeds of the driver (rad/s)
    speeds=[0.0, 2000.0, 6000.0],
    kxx=[1.0e7, 2.0e7, 4.0e7],
    kxy=[1.0e6, 3.0e6, -2.0e6],
    kyx=[-1.0e6, 0.5e6, 2.5e6],
    kyy=[1.5e7, 2.5e7, 3.0e7],
    cxx=[1.0e3, 2.0e3, 3.0e3],
    cxy=[10.0, 20.0, 40.0],
    cyx=[-10.0, -5.0, 0.0],
    cyy=[1.2e3, 2.2e3, 3.2e3],
)
RIG_CLAMPED_TABLE = dict(  # driver node 4, clamp=True, table 100..200 rad/s only
    speeds=[100.0, 200.0],
    kxx=[3.0e7, 5.0e7],
    kyy=[2.0e7, 6.0e7],
    kxy=[1.0e5, 3.0e5],
    kyx=[0.0, 0.0],
    cxx=[500.0, 700.0],
    cyy=[400.0, 800.0],
    cxy=[0.0, 0.0],
    cyx=[0.0, 0.0],
)
RIG_DRIVEN_TABLE = dict(  # driven node 0, unclamped, speeds of the DRIVEN shaft (rad/s)
    speeds=[0.0, 1000.0, 3000.0, 6000.0],
    kxx=[5.0e6, 6.0e6, 8.0e6, 1.2e7],
    kxy=[0.0, 1.0e5, 2.0e5, 4.0e5],
    kyx=[0.0, -1.0e5, -3.0e5, -2.0e5],
    kyy=[4.0e6, 5.0e6, 9.0e6, 1.0e7],
    cxx=[300.0, 400.0, 500.0, 900.0],
    cxy=[0.0, 1.0, 2.0, 3.0],
    cyx=[0.0, -1.0, -2.0, -6.0],
    cyy=[200.0, 300.0, 700.0, 800.0],
)


def rig(
    *,
    driver_speed_ratio: float | None = None,
    stiffness: float = RIG_KM,
    driver_diameter: float = 0.05,
) -> jr.System:
    """Geared two-shaft rig: driver (4 elements, gear at node 3), driven (3 elements, gear at
    node 1), a disk on each shaft, tabulated bearings (one clamped) and a constant bearing."""
    steel = jr.Material(rho=7850.0, E=200e9, G=200e9 / 2.6)
    driver = jr.Shaft(
        "driver",
        lengths=[0.1] * 4,
        outer_diameters=[driver_diameter] * 4,
        material=steel,
        speed_ratio=driver_speed_ratio,
    )
    driven = jr.Shaft("driven", lengths=[0.06] * 3, outer_diameters=[0.03] * 3, material=steel)
    return jr.System(
        shafts=[driver, driven],
        disks=[
            jr.Disk("driver", 2, mass=5.0, Ip=0.02, It=0.011),
            jr.Disk("driven", 3, mass=0.8, Ip=1.5e-3, It=9e-4),
        ],
        bearings=[
            jr.Bearing("driver", 0, **RIG_DRIVER_TABLE),
            jr.Bearing("driver", 4, clamp=True, **RIG_CLAMPED_TABLE),
            jr.Bearing("driven", 0, **RIG_DRIVEN_TABLE),
            jr.Bearing(
                "driven",
                3,
                kxx=2e6,
                kyy=3e6,
                kxy=1e4,
                kyx=-2e4,
                cxx=50.0,
                cyy=60.0,
                cxy=1.0,
                cyx=2.0,
            ),
        ],
        gears=[
            jr.GearMesh(
                "driver",
                3,
                "driven",
                1,
                driving_base_radius=RIG_RB1,
                driven_base_radius=RIG_RB2,
                stiffness=stiffness,
                damping=RIG_CM,
            )
        ],
    )


@functools.cache
def cached_rig(driver_speed_ratio: float | None = None) -> jr.System:
    return rig(driver_speed_ratio=driver_speed_ratio)


# ------------------------------------------------------------------ pytree and matrix tools
def replace_leaf(tree, path: str, value):
    """Copy of ``tree`` with the leaf at key path ``path`` (e.g. '.gears[0].stiffness') replaced.

    Works on the flattened pytree, so the static structure (and so the jit cache entry) is kept;
    ``value`` may be a tracer. ``value`` may be a callable applied to the old leaf.
    """
    found = []

    def swap(p, leaf):
        if jax.tree_util.keystr(p) != path:
            return leaf
        found.append(path)
        new = value(leaf) if callable(value) else value
        return jnp.asarray(new, dtype=jnp.float64)

    out = jax.tree_util.tree_map_with_path(swap, tree)
    if not found:
        raise KeyError(f"no leaf at {path!r}")
    return out


def scale_leaves(tree, prefix: str, factor: float):
    """Copy of ``tree`` with every leaf whose key path starts with ``prefix`` times ``factor``."""
    return jax.tree_util.tree_map_with_path(
        lambda p, x: x * factor if jax.tree_util.keystr(p).startswith(prefix) else x, tree
    )


def sub(a, idx):
    """a[idx][:, idx] as a numpy array."""
    a = np.asarray(a)
    return a[np.ix_(idx, idx)]


def plane_xz_dofs(system: jr.System, shaft: str, pinned_nodes=()) -> list[int]:
    """Global indices of [u, theta_y] of every node (bending in the X-Z plane), minus pinned u."""
    n = system.shaft_nodes(shaft)
    out = []
    for node in range(n):
        if node not in pinned_nodes:
            out.append(system.dof(shaft, node, "u"))
        out.append(system.dof(shaft, node, "theta_y"))
    return out


def plane_yz_dofs(system: jr.System, shaft: str, pinned_nodes=()) -> list[int]:
    """Global indices of [v, theta_x] of every node (bending in the Y-Z plane), minus pinned v."""
    n = system.shaft_nodes(shaft)
    out = []
    for node in range(n):
        if node not in pinned_nodes:
            out.append(system.dof(shaft, node, "v"))
        out.append(system.dof(shaft, node, "theta_x"))
    return out


def frequencies_hz(K, M) -> np.ndarray:
    """Undamped natural frequencies (Hz, ascending) of K x = w^2 M x (scipy, symmetric)."""
    w2 = scipy.linalg.eigh(np.asarray(K), np.asarray(M), eigvals_only=True)
    return np.sign(w2) * np.sqrt(np.abs(w2)) / (2.0 * np.pi)


def state_space_modes(M, K, D):
    """Eigenvalues lam (Im > 0, ascending Im) and displacement eigenvectors of
    M q'' + D q' + K q = 0, from the first-order form with scipy.linalg.eig."""
    M, K, D = (np.asarray(x) for x in (M, K, D))
    n = M.shape[0]
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    lam, vec = scipy.linalg.eig(a)
    keep = lam.imag > 0
    lam, vec = lam[keep], vec[:n, keep]
    order = np.argsort(lam.imag)
    return lam[order], vec[:, order]


def rigid_body_vectors(z: np.ndarray) -> dict[str, np.ndarray]:
    """Rigid-body DOF vectors of nodes at axial positions z (5 DOFs per node, theta_y = du/dz):
    translations 'u', 'v'; rotation about Y ('rot_y': u = a z, theta_y = a); rotation about X
    ('rot_x': v = -a z, theta_x = a); twist 'twist' (theta_z = a); all with a = 1."""
    n = len(z)
    out = {k: np.zeros(5 * n) for k in ("u", "v", "rot_x", "rot_y", "twist")}
    for j, zj in enumerate(z):
        o = 5 * j
        out["u"][o] = 1.0
        out["v"][o + 1] = 1.0
        out["rot_y"][o], out["rot_y"][o + 3] = zj, 1.0
        out["rot_x"][o + 1], out["rot_x"][o + 2] = -zj, 1.0
        out["twist"][o + 4] = 1.0
    return out


def null_space(K, rtol: float = 1e-10) -> np.ndarray:
    """Orthonormal basis of the eigenvectors of symmetric K with |lambda| < rtol max|lambda|."""
    w, v = np.linalg.eigh(np.asarray(K))
    return v[:, np.abs(w) < rtol * np.abs(w).max()]


def subspace_residual(basis: np.ndarray, vectors: np.ndarray) -> float:
    """Largest relative distance of the columns of ``vectors`` from span(basis) (orthonormal)."""
    r = vectors - basis @ (basis.T @ vectors)
    return float((np.linalg.norm(r, axis=0) / np.linalg.norm(vectors, axis=0)).max())


# ------------------------------------------------------------------ tolerances (error models)
# Every tolerance in the tests comes from a stated error model, not from a margin measured on one
# machine: XLA's vectorisation (AVX-512, AVX2, SSE4.2 via XLA_FLAGS=--xla_cpu_max_isa=...) and the
# BLAS change the order of floating-point operations, so only the size of the rounding error is
# portable, never its value. The models used:
#
# * EPS = 2^-52 (twice the unit roundoff u = 2^-53): one correctly rounded operation on a value
#   of magnitude x errs by <= u |x|; a sum or dot product of n terms by <= n u sum|terms|
#   (Higham 2002, section 3.1), so a comparison of two roundings of the same n-term formula
#   allows ``n * EPS`` relative (a few EPS for a closed form of a handful of operations).
# * Linear solves: a backward-stable solve has relative forward error <~ cond(A) u; for the
#   harmonic solves the library's own statistical estimate ``Response.error_estimate`` (Kenney &
#   Laub 1994; it is reliable within a factor ~10, so bounds use SCE_FACTOR = 10 times it). It
#   covers the lateral u, v DOFs only, normwise over the nodes of one (speed, harmonic).
# * Discretisation (FE convergence h^p), stopping rules of iterations (Illinois ``xtol``,
#   optimizer tolerances) and central differences (truncation h^2 f'''/6 + rounding eps f/h)
#   are stated where they are used.

#: Machine epsilon of float64, 2^-52 (twice the unit roundoff).
EPS = float(np.finfo(np.float64).eps)
#: Statistical condition estimation is reliable within a factor ~10 (Kenney & Laub 1994).
SCE_FACTOR = 10.0
#: Relative rounding of forming a force vector or a few products after a solve (a handful of
#: operations per entry): added as a floor to the solve-error bounds.
POST_EPS = 16 * EPS

#: Largest measured/bound ratio per label seen by ``within`` in this process (read by an
#: optional measurement plugin to report margins; nothing in the tests depends on it).
MARGINS: dict[str, float] = {}


def within(measured, bound, label: str) -> None:
    """assert measured <= bound (elementwise, broadcast) and record the largest ratio."""
    measured, bound = np.broadcast_arrays(np.asarray(measured, float), np.asarray(bound, float))
    assert np.all(np.isfinite(measured)), f"{label}: non-finite values"
    ratio = float(np.max(np.where(measured == 0, 0.0, measured / np.where(bound > 0, bound, 0))))
    MARGINS[label] = max(MARGINS.get(label, 0.0), ratio)
    assert np.all(measured <= bound), f"{label}: measured/bound = {ratio:.3g} > 1"


def estimate_bound(err_a, err_b, scale, floor: float = POST_EPS):
    """``SCE_FACTOR (e_a + e_b) scale + floor scale``: how far two solutions of the same system
    may differ when each is accurate to its own error estimate (relative to ``scale``)."""
    return (SCE_FACTOR * (np.asarray(err_a) + np.asarray(err_b)) + floor) * np.asarray(scale)


def lateral_index(n_dof: int) -> np.ndarray:
    """Indices of the u, v DOFs of ``n_dof`` node DOFs (``jaxrotor.dofs``; ValueError if they
    are not whole nodes: a system with element-owned DOFs passes ``dofs=`` explicitly, e.g.
    ``np.flatnonzero(system.dof_mask("translational"))``)."""
    return np.flatnonzero(jr.dofs.mask("translational", n_dof))


def assert_close_by_estimate(a, b, err_a, err_b, label: str, dofs=None) -> None:
    """Amplitudes (..., n_dof) of two solves of the same equations agree to their estimates:
    ``max_dofs |a - b| <= SCE_FACTOR (e_a + e_b) max_dofs |b| + POST_EPS max_dofs |b|`` per
    leading index; ``err_*`` broadcast against the leading shape. ``dofs`` (default: the
    lateral u, v DOFs the estimate covers) selects the entries compared."""
    a, b = np.asarray(a), np.asarray(b)
    if dofs is None:
        dofs = lateral_index(b.shape[-1])
    a, b = a[..., dofs], b[..., dofs]
    within(np.abs(a - b).max(-1), estimate_bound(err_a, err_b, np.abs(b).max(-1)), label)


def cond_eps_bound(A, factor: float = 1.0) -> float:
    """``factor * cond_2(A) * EPS``: the relative forward error a backward-stable solve (or
    eigen-decomposition) of A may have."""
    return factor * float(np.linalg.cond(np.asarray(A))) * EPS


def componentwise_error_bound(D, D_abs, z, rhs, n_terms: int | None = None) -> np.ndarray:
    """First-order componentwise forward-error bound of the solution ``z`` of ``D z = rhs``:
    ``|D^-1| (gamma (D_abs |z| + |rhs|))`` with ``gamma = n u`` for the n-term residual rows
    (Higham 2002, Thm. 7.4 with the componentwise backward error of forming and solving the
    system, ``D_abs`` the entrywise bound of the terms that formed ``D``). Rigorous to first order
    for every DOF, rotations and twists included (unlike the lateral-only error estimate)."""
    D = np.asarray(D)
    n = D.shape[0] if n_terms is None else n_terms
    g = n * EPS / 2 * (np.asarray(D_abs) @ np.abs(z) + np.abs(rhs))
    return np.abs(np.linalg.inv(D)) @ g


def shift_invert_eig_error(w, s: float, n: int) -> np.ndarray:
    """First-order error of a frequency ``w`` (rad/s) from an eigen-solve shift-inverted about
    the reference frequency ``s`` (jaxrotor.analysis.modal): the computed ``nu = 1/(lambda - s)``
    errs by
    ``n EPS max|nu| ~ n EPS / s``, so ``lambda`` by ``n EPS |lambda - s|^2 / s <= n EPS (w^2 +
    s^2) / s``; a pair ``+-i w`` with ``w << s`` is determined through ``w^2`` (error ``n EPS
    s^2``), so ``w`` errs by ``n EPS s^2 / (2 w)`` there: the larger of the two."""
    w = np.abs(np.asarray(w, dtype=float))
    near_zero = s / (2 * np.where(w > 0, w, np.inf))
    return n * EPS * (w**2 + s**2) / s * np.maximum(1.0, near_zero)


# ------------------------------------------------------------------ small geared train (CLI tests)
def small_geared_system() -> jr.System:
    """The two-shaft geared train of the CLI and report tests (steel; driver 6 x 0.1 m, pinion
    6 x 0.05 m; one spur mesh; anisotropic damped bearings). One builder, so the tests that
    analyse it share compiled code."""
    steel = jr.Material(rho=7833.0, E=200e9, G=79.3e9)
    driver = jr.Shaft("driver", lengths=[0.1] * 6, outer_diameters=[0.08] * 6, material=steel)
    pinion = jr.Shaft("pinion", lengths=[0.05] * 6, outer_diameters=[0.05] * 6, material=steel)
    return jr.System(
        shafts=[driver, pinion],
        disks=[
            jr.Disk("driver", 5, mass=30.0, Ip=0.6, It=0.3),
            jr.Disk("pinion", 5, mass=2.0, Ip=4e-3, It=2e-3),
        ],
        bearings=[
            jr.Bearing(s, n, kxx=2e8, kyy=3e8, cxx=2e4, cyy=2e4)
            for s, n in [("driver", 0), ("driver", 4), ("pinion", 0), ("pinion", 4)]
        ],
        gears=[
            jr.GearMesh.from_pitch(
                driving_shaft="driver",
                driving_node=5,
                driven_shaft="pinion",
                driven_node=2,
                driving_pitch_radius=0.18,
                driven_pitch_radius=0.05,
                stiffness=8e8,
            )
        ],
    )


#: Tooth counts of ``small_toothed_system``'s mesh (in the ratio of its pitch radii, 0.18/0.05).
SMALL_TEETH = (72, 20)


def small_toothed_system() -> jr.System:
    """``small_geared_system`` with the tooth counts ``SMALL_TEETH`` on its mesh."""
    s = small_geared_system()
    z1, z2 = SMALL_TEETH
    mesh = dataclasses.replace(s.gears[0], driving_teeth=z1, driven_teeth=z2)
    return s.replace_components({"gear": (mesh,)})


def small_gear_excitations(teeth: int | None = None, torque: float = 1000.0) -> Any:
    """Gear excitations of ``small_toothed_system`` (the CLI and model-file tests): runouts of
    20 um (driving gear, 30 deg) and 10 um (driven), a two-harmonic transmission error (1 and
    0.3 um; ``teeth`` None: the mesh's), a mesh-stiffness variation of 10 % and ``torque``."""
    from jaxrotor.model.excitations import (
        GearExcitations,
        GearRunout,
        MeshStiffnessVariation,
        TransmissionError,
    )

    um, deg = jr.units.um_to_m, jr.units.deg_to_rad
    return GearExcitations(
        runouts=(GearRunout(0, "driving", um(20.0), deg(30.0)), GearRunout(0, "driven", um(10.0))),
        transmission_errors=(TransmissionError(0, teeth, um([1.0, 0.3]), deg([0.0, 45.0])),),
        torque=torque,
        variations=(MeshStiffnessVariation(0, None, [8e7], [0.0]),),
    )


# ------------------------------------------------------------------ geared rotor (time domain)
#: Gear base radius of its driving gear (m) and its ratio |Omega_driven / Omega_driver|
#: (non-integer): the driven gear's base radius is ``GEARED_RB1 / GEARED_RATIO``.
GEARED_RB1 = 0.08
GEARED_RATIO = 3.46


def small_geared_rotor() -> jr.System:
    """Two shafts (ratio 3.46, the driven one counter-rotating), damped anisotropic bearings
    with cross-coupling, a damped mesh: 30 DOFs. The train of the time-domain checks
    (test_time_domain, test_transient): one builder, so both check the same model."""
    steel = jr.Material(rho=7850.0, E=200e9, G=200e9 / 2.6)
    driver = jr.Shaft("driver", lengths=[0.15, 0.15], outer_diameters=[0.04, 0.04], material=steel)
    driven = jr.Shaft(
        "driven", lengths=[0.08, 0.08], outer_diameters=[0.025, 0.025], material=steel
    )
    return jr.System(
        shafts=[driver, driven],
        disks=[
            jr.Disk("driver", 1, mass=4.0, Ip=0.013, It=0.0065),
            jr.Disk("driven", 1, mass=0.6, Ip=3.6e-4, It=1.8e-4),
        ],
        bearings=[
            jr.Bearing("driver", 0, kxx=2e7, kyy=3e7, kxy=1e6, kyx=-1e6, cxx=6e3, cyy=7.2e3),
            jr.Bearing("driver", 2, kxx=2.5e7, kyy=2e7, cxx=6e3, cyy=6e3),
            jr.Bearing("driven", 0, kxx=8e6, kyy=1e7, cxx=2.5e3, cyy=2.5e3),
            jr.Bearing("driven", 2, kxx=1e7, kyy=8e6, cxx=2.5e3, cyy=2.75e3),
        ],
        gears=[
            jr.GearMesh(
                "driver",
                1,
                "driven",
                1,
                driving_base_radius=GEARED_RB1,
                driven_base_radius=GEARED_RB1 / GEARED_RATIO,
                stiffness=2e8,
                damping=1.5e4,
            )
        ],
    )


# ------------------------------------------------------------------ fluid-film Jeffcott rotor
#: Plain journal of the fluid-film tests (test_fluid_film_element, test_statics): L/D = 0.5, a
#: small Reynolds mesh (24 x 6 on the half length; both sides of every comparison use it).
FF_GEOMETRY = dict(
    diameter=jr.units.mm_to_m(50.0),
    length=jr.units.mm_to_m(25.0),
    clearance=jr.units.um_to_m(50.0),
    viscosity=0.02,
    n_theta=24,
    n_z=6,
)
#: The speed (rad/s) of its static analysis.
FF_STATIC_SPEED = 1400.0


def ff_jeffcott() -> jr.System:
    """A Jeffcott-type rotor (shaft 4 x 0.1 m, d = 50 mm; a 20 kg disk at mid-span) on two
    fluid-film bearings at its ends, their loads not yet given: one builder, so the static
    analysis of test_statics and test_fluid_film_element is one compiled program."""
    from jaxrotor.bearings import PlainJournal

    shaft = jr.Shaft("rotor", lengths=[0.1] * 4, outer_diameters=[0.05] * 4)
    return jr.System(
        shafts=[shaft],
        disks=[jr.Disk("rotor", 2, mass=20.0, Ip=0.1, It=0.05)],
        elements=[
            jr.FluidFilmBearing("rotor", n, geometry=PlainJournal(**FF_GEOMETRY)) for n in (0, 4)
        ],
    )


# ------------------------------------------------------------------ central differences
def central_difference(
    f: Callable, x, directions, h: float, *, vectorized: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Central differences ``(f(x + h d) - f(x - h d)) / (2 h)`` along each direction ``d``.

    ``x`` is an array (a float for a one-parameter function), ``directions`` an array
    ``(k, *x.shape)`` of k directions (``np.eye(n)`` for the partial derivatives of a vector,
    ``np.diag(x)`` for relative steps). Returns the k derivatives along the directions and the
    k values ``(f(x + h d) + f(x - h d)) / 2`` (= f(x) to O(h^2), the scale of the rounding),
    each ``(k, *f.shape)``. ``vectorized=True``: ``f`` maps a stack ``(k, *x.shape)`` of points
    to ``(k, ...)`` and is called twice (one stack per sign), so a ``vmap``ped or batched
    function evaluates all k perturbations in one compiled call; otherwise ``f`` is called 2k
    times on points of one shape (a jitted ``f`` compiles once).

    Error model (``central_difference_error``): for f three times differentiable the error is
    truncation ``h^2 |f3| / 6`` (f3 the third derivative along d) plus rounding
    ``eta |f| / h`` (``eta`` the relative noise of one evaluation of f: a few EPS for a closed
    form, ~cond EPS for a linear solve). If f changes on the scale ``L`` of the step parameter
    (``|f3| <= |f| / L^3``: the definition of L), the error is at most
    ``(|f| / L) ((h/L)^2 / 6 + eta L / h)``, smallest (``~ eta^(2/3) |f| / L``) at the step
    ``fd_step(L, eta) = (3 eta)^(1/3) L`` (``eps^(1/3) L`` for f evaluated to ~EPS).
    """
    x = np.asarray(x, dtype=np.float64)
    d = np.asarray(directions, dtype=np.float64).reshape((-1, *x.shape))
    if vectorized:
        up, down = np.asarray(f(x + h * d)), np.asarray(f(x - h * d))
    else:
        up = np.stack([np.asarray(f(x + h * dj)) for dj in d])
        down = np.stack([np.asarray(f(x - h * dj)) for dj in d])
    return (up - down) / (2.0 * h), (up + down) / 2.0


def fd_step(scale: float, noise: float = EPS) -> float:
    """The step ``(3 noise)^(1/3) scale`` that minimises ``central_difference_error``."""
    return (3.0 * noise) ** (1.0 / 3.0) * scale


def central_difference_error(h: float, scale: float, noise: float = EPS) -> float:
    """Error of ``central_difference`` with step ``h``, in units of ``|f| / scale``, for a
    function that changes on the scale ``scale`` of the step parameter and is evaluated with
    relative noise ``noise``: truncation ``(h / scale)^2 / 6`` + rounding ``noise scale / h``."""
    return (h / scale) ** 2 / 6.0 + noise * scale / h


def assert_matches_central_difference(
    derivative,
    f: Callable,
    x,
    directions,
    *,
    scale: float,
    noise: float,
    label: str,
    derivative_rtol: float = 0.0,
    **kw,
) -> np.ndarray:
    """Check ``derivative`` (k, *f.shape), the derivatives of f along ``directions`` (e.g. from
    jax.grad), against ``central_difference`` at the optimal step ``fd_step(scale, noise)``,
    within its error bound ``central_difference_error * |f| / scale`` (elementwise), plus
    ``derivative_rtol |derivative|`` where the derivative itself is only accurate to that (a
    stated model of the caller's). ``scale`` and ``noise`` are the caller's stated model of f
    (see central_difference); ``kw`` go to central_difference. Returns the differences."""
    h = fd_step(scale, noise)
    fd, value = central_difference(f, x, directions, h, **kw)
    derivative = np.asarray(derivative, dtype=float).reshape(fd.shape)
    bound = central_difference_error(h, scale, noise) * np.abs(value) / scale
    bound = bound + derivative_rtol * np.abs(derivative)
    within(np.abs(derivative - fd), bound, label)
    return fd


# ------------------------------------------------------------------ compilations
_COMPILING = re.compile(r"^Compiling (\S+) with global shapes")


class CompileLog(list):
    """Names (``jit(name)``) of the computations JAX compiled inside ``compile_log()``."""

    def of(self, name: str) -> int:
        """How many of the compilations are of the jitted function ``name``."""
        return sum(n == f"jit({name})" for n in self)


#: Every computation compiled in this process since ``watch_compiles()`` (conftest) ran.
COMPILED: CompileLog = CompileLog()
_PXLA_LOGGER = "jax._src.interpreters.pxla"  # where JAX logs "Compiling jit(f) ..."


class _Collect(logging.Handler):
    def __init__(self, log: CompileLog):
        super().__init__(level=logging.DEBUG)
        self.log = log

    def emit(self, record: logging.LogRecord) -> None:
        m = _COMPILING.match(record.getMessage())
        if m:
            self.log.append(m.group(1))


def _record_compile(record: logging.LogRecord) -> bool:
    """Logger filter: note each "Compiling ..." record in COMPILED; pass on only the records of
    WARNING and above (as without the watch: its DEBUG level is for this filter only)."""
    m = _COMPILING.match(record.getMessage())
    if m:
        COMPILED.append(m.group(1))
    return record.levelno >= logging.WARNING


def watch_compiles() -> None:
    """Record in ``COMPILED`` every compilation of the process (JAX's "Compiling ..." record,
    DEBUG level unless ``jax.log_compiles``), so that ``assert_no_recompile`` can tell that the
    name it watches is one that compiles at all. Called once by conftest."""
    logger = logging.getLogger(_PXLA_LOGGER)
    if _record_compile not in logger.filters:
        logger.addFilter(_record_compile)
        logger.setLevel(logging.DEBUG)


@contextlib.contextmanager
def compile_log() -> Iterator[CompileLog]:
    """Record every compilation JAX starts in the block, from the public ``jax.log_compiles()``
    log lines ("Compiling jit(f) with global shapes ..."): each is a miss of the jit cache, i.e.
    a new trace and lowering (a persistent-cache hit still counts: the program was rebuilt)."""
    log = CompileLog()
    handler = _Collect(log)
    logger = logging.getLogger(_PXLA_LOGGER)
    logger.addHandler(handler)
    try:
        with jax.log_compiles():
            yield log
    finally:
        logger.removeHandler(handler)


@contextlib.contextmanager
def assert_no_recompile(*names: str) -> Iterator[CompileLog]:
    """Fail if the block compiles any of the jitted functions ``names`` (the name JAX logs: that
    of the Python function that was jitted, e.g. ``"assemble_unjitted"`` for
    ``jaxrotor.assembly._assemble_jit``): a call with new values of seen shapes must not compile.
    Each name must have been compiled before in this process (the warm-up call before the block),
    so a misspelt or renamed function fails here instead of passing unwatched."""
    if not names:
        raise ValueError("assert_no_recompile: name the jitted functions it watches")
    unseen = [n for n in names if not COMPILED.of(n)]
    assert not unseen, f"never compiled in this process (misspelt or renamed?): {unseen}"
    with compile_log() as log:
        yield log
    hits = [n for n in log if any(n == f"jit({name})" for name in names)]
    assert not hits, f"recompiled: {hits}"


def _sqrt_diag(x: np.ndarray) -> np.ndarray:
    d = np.sqrt(np.abs(np.diag(x)))
    return np.outer(d, d)


def eigenvalue_error_bound(
    system: jr.System, speed: float, lam: np.ndarray, matrix_eps: float
) -> np.ndarray:
    """First-order relative error of each eigenvalue ``lam`` of the quadratic eigenproblem
    ``(l^2 M + l D + K) x = 0`` (``D = C + G``) when every matrix entry errs by ``eta`` of its
    terms, as the two codes' matrices and eigen-solves do: ``|dl| <= eta |y|^T (|l|^2 E_M +
    |l| E_D + E_K) |x| / |y^H (2 l M + D) x|`` (first-order perturbation of a simple
    eigenvalue; Tisseur, Linear Algebra Appl. 309 (2000) 339-361), with ``E_X = |X| +
    sqrt(X_ii X_jj)``: an entry's terms are its element contributions, bounded by the diagonal
    ones of the PSD element matrices (Cauchy-Schwarz), which add without cancellation; the
    gyroscopic terms are at most ``2 Omega_s sqrt(M_ii M_jj)`` (rotary inertia, ``Omega_s``
    the fastest shaft's speed). ``eta =
    matrix_eps + 2 n EPS`` (``matrix_eps``: the two codes' matrices' difference, relative; then
    each eigen-solve's backward error)."""
    m = jr.assemble(system, speed)
    mm, kk, cc, gg = (np.asarray(x) for x in (m.M, m.K, m.C, m.G))
    dd = cc + gg
    n = mm.shape[0]
    a = np.block(
        [[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(mm, kk), -np.linalg.solve(mm, dd)]]
    )
    w, vl, vr = scipy.linalg.eig(a, left=True)
    e_m, e_k = np.abs(mm) + _sqrt_diag(mm), np.abs(kk) + _sqrt_diag(kk)
    spin = abs(speed) * np.abs(np.asarray(system.speed_ratios())).max()  # the fastest shaft
    e_d = np.abs(dd) + _sqrt_diag(cc) + 2 * spin * _sqrt_diag(mm)
    eta = matrix_eps + 2 * 2 * n * EPS
    out = []
    for e in lam:
        i = int(np.argmin(np.abs(w - e)))
        x, y = vr[:n, i], np.linalg.solve(mm, vl[n:, i])  # QEP left vector from A's
        num = np.abs(y) @ ((abs(e) ** 2 * e_m + abs(e) * e_d + e_k) @ np.abs(x))
        out.append(eta * num / abs(y.conj() @ ((2 * e * mm + dd) @ x)) / abs(e))
    return np.array(out)
