"""A tilting-pad ``FluidFilmBearing`` in a harmonic response at a frequency other than its
shaft's speed (``ElementKind.frequency_corrected``): its K(w), C(w) are the pad tilts condensed
at the harmonic's frequency (``assembly.frequency_matrices`` adds ``K(w) - K(speed)``), equal
to ``jaxrotor.bearings.condense`` of the full matrices at that frequency; the correction is
exactly zero at the synchronous frequency (the synchronous response unchanged, bit for bit);
and a response at w = speed / 2 matches a numpy dense solve with the condensed coefficients.

Error model (``FILM_NOISE``, as in test_fluid_film_tilting): the element inside the assembly and
``coefficients`` in its own program are two computations of the same film, equal to ~1e-11
relative to the largest coefficient (the Reynolds solves' rounding amplified by the
equilibrium's cond(K) ~1e2; the condensation adds cond(Z_pp) eps ~1e-13).

One small system (one shaft element, the tilting-pad element at node 0 and a linear bearing at
node 1; the geometry of test_fluid_film_tilting, 16 x 4 intervals per pad).
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import EPS, within

import jaxrotor as jr
from jaxrotor.assembly import bearing_matrices, combine, constant_matrices, frequency_matrices
from jaxrotor.bearings import TiltingPad, coefficients, condense
from jaxrotor.solve.solvers import Dense
from jaxrotor.solve.speed import Harmonics, solve_at_speed

FILM_NOISE = 1e-11
GEOMETRY = dict(
    diameter=0.1, length=0.05, clearance=75e-6, viscosity=0.02, n_pads=4,
    pad_arc=math.radians(80), pivot_angle=math.radians(45), preload=0.3, n_theta=16, n_z=4,
    pad_inertia=2e-4,
)  # fmt: skip
LOAD = (800.0, -2000.0)
SPEED = 600.0  # rad/s
W = 0.5 * SPEED  # the non-synchronous harmonic (rad/s)


def _system() -> jr.System:
    shaft = jr.Shaft("rotor", lengths=[0.2], outer_diameters=[0.05])
    return jr.System(
        shafts=[shaft],
        bearings=[jr.Bearing("rotor", 1, kxx=1e8, kyy=1e8)],
        elements=[jr.FluidFilmBearing("rotor", 0, geometry=TiltingPad(**GEOMETRY), load=LOAD)],
    )


@jax.jit
def _program(system, force):
    """One program: the synchronous matrices, the per-harmonic parts at w and at the speed
    itself (vmapped: one equilibrium), and the response to ``force`` at w."""
    const = constant_matrices(system)
    kb, cb = bearing_matrices(system, SPEED)
    mats = combine(const, (kb, cb), SPEED)
    parts = jax.vmap(lambda w: frequency_matrices(system, SPEED, w))(jnp.array([W, SPEED]))
    h = Harmonics(jnp.array([W / SPEED]), force, jnp.zeros_like(force), jnp.zeros_like(force))
    return mats, kb, cb, parts, solve_at_speed(system, h, SPEED, Dense(), const)


@pytest.fixture(scope="module")
def solved():
    system = _system()
    n = system.n_dof
    force = np.zeros((1, n), complex)
    force[0, system.dof("rotor", 0, "u")] = 100.0  # N, a harmonic force at the journal
    out = jax.tree_util.tree_map(np.asarray, _program(system, jnp.asarray(force)))
    mats, kb, cb, both, sol = out
    parts = {k: v[0] for k, v in both.items()}
    sync = {k: v[1] for k, v in both.items()}
    r = coefficients(TiltingPad(**GEOMETRY), SPEED, LOAD)
    K_w, C_w = (np.asarray(x) for x in condense(r.K_full[0], r.C_full[0], W, 2e-4))
    return system, force, mats, kb, cb, parts, sync, sol, r, K_w, C_w


def test_element_condensed_at_the_harmonic_frequency(solved):
    """The element's K, C at w: the synchronous ones plus the correction, against ``condense``
    of ``coefficients``' full matrices at w (FILM_NOISE of the largest coefficient); at w =
    speed the correction is exactly zero; and K(w) differs from K(speed) far beyond that."""
    system, _, _, kb, cb, parts, sync, _, r, K_w, C_w = solved
    j = [system.dof("rotor", 0, "u"), system.dof("rotor", 0, "v")]
    K_el = kb[np.ix_(j, j)] + parts["K"][np.ix_(j, j)]
    C_el = cb[np.ix_(j, j)] + parts["C"][np.ix_(j, j)]
    scale_k, scale_c = np.abs(K_w).max(), np.abs(C_w).max()
    within(np.abs(K_el - K_w), FILM_NOISE * scale_k, "K(w) of the element")
    within(np.abs(C_el - C_w), FILM_NOISE * scale_c, "C(w) of the element")
    assert set(sync) == {"K", "C"} and all(not np.any(x) for x in sync.values())
    assert np.abs(r.K[0] - K_w).max() > 1e3 * FILM_NOISE * scale_k  # the test can fail
    others = np.setdiff1d(np.arange(system.n_dof), j)
    assert not np.any(parts["K"][others]) and not np.any(parts["C"][others])


def test_response_at_the_harmonic_against_numpy(solved):
    """The response to a force at w = speed / 2 against numpy's dense solve of ``D(w) Z = F``
    with the element's block replaced by ``condense``'s K(w), C(w): the two differ by the
    element's FILM_NOISE (relative to |D|) and the solves' rounding, both amplified by cond(D):
    ``|dZ| <= cond(D) (FILM_NOISE |Z_el| / |D| + n EPS) |Z|``."""
    system, force, mats, _, _, _, _, sol, r, K_w, C_w = solved
    j = [system.dof("rotor", 0, "u"), system.dof("rotor", 0, "v")]
    K, C = np.array(mats.K), np.array(mats.C)
    K[np.ix_(j, j)] += K_w - np.asarray(r.K[0])
    C[np.ix_(j, j)] += C_w - np.asarray(r.C[0])
    D = K - W**2 * np.asarray(mats.M) + 1j * W * (C + np.asarray(mats.G))
    z = np.linalg.solve(D, force[0])
    cond = np.linalg.cond(D)
    el = max(np.abs(K_w).max(), W * np.abs(C_w).max())
    bound = cond * (FILM_NOISE * el / np.abs(D).max() + system.n_dof * EPS) * np.abs(z).max()
    assert int(sol.status[0]) == 0
    within(np.abs(sol.amplitudes[0] - z).max(), bound, "response at w")
    # the synchronous condensation would give another response
    Ds = D.copy()
    Ds[np.ix_(j, j)] += (np.asarray(r.K[0]) - K_w) + 1j * W * (np.asarray(r.C[0]) - C_w)
    assert np.abs(np.linalg.solve(Ds, force[0]) - z).max() > 1e3 * bound
