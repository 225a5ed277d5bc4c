"""The static analysis of a train on tilting-pad bearings (``jaxrotor.analysis.statics`` with
``FluidFilmBearing(geometry=TiltingPad(...))``: the journal position from the film force with
every pad at its tilt equilibrium, ``jaxrotor.bearings.tilting.static_film_force``).

A statically determinate shaft (4 x 0.25 m, d = 0.1 m, a 200 kg disk at node 1) on two
tilting-pad bearings at its ends (4 pads, 16 x 4 intervals per pad, as in test_bearings_tilting;
the second with an offset pivot at 30 degrees, load between pads on the first and oblique on the
second): the journal loads are the reactions of beam statics (lever rule), each bearing's
journal position and eccentricity are those of ``jaxrotor.bearings.coefficients`` under that
load, and the derivatives (forward mode through the implicit equilibria) match central
differences. One compiled program gives the values and the derivatives (``_jac``).

Error model: as in test_statics for the plain journals: Newton's stopping rule (a last step of
at most 1e-9 c, quadratic convergence) leaves the rounding of the film forces, whose relative
noise ``FILM_NOISE`` ~1e-11 (test_fluid_film_tilting) is amplified by the equilibrium's cond(K)
~1e2 into the position.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import EPS, assert_matches_central_difference, within

import jaxrotor as jr
from jaxrotor.analysis import statics
from jaxrotor.bearings import TiltingPad, coefficients
from jaxrotor.elements.fluid_film_bearing import FLUID_FILM_BEARING

FILM_NOISE = 1e-11
G0 = statics.STANDARD_GRAVITY
STEEL = jr.Material(rho=7833.0, E=200e9, G=79.3e9)
GEOMETRY = dict(
    diameter=0.1, length=0.05, clearance=75e-6, viscosity=0.02, n_pads=4,
    pad_arc=math.radians(80), pivot_angle=math.radians(45), preload=0.3, n_theta=16, n_z=4,
)  # fmt: skip
OFFSET = dict(GEOMETRY, pivot_angle=math.radians(30), offset=0.6)
SPEED = 600.0  # rad/s
MASS, AT, L = 200.0, 0.25, 1.0  # disk (kg), its distance from node 0 (m), shaft length (m)


def _system(clearance=GEOMETRY["clearance"], mass=MASS) -> jr.System:
    shaft = jr.Shaft("rotor", lengths=[0.25] * 4, outer_diameters=[0.1] * 4, material=STEEL)
    first = _copy(TiltingPad(**GEOMETRY), clearance=clearance)
    return jr.System(
        shafts=[shaft],
        disks=[_copy(jr.Disk("rotor", 1, mass=MASS, Ip=1.0, It=0.5), mass=mass)],
        elements=[
            jr.FluidFilmBearing("rotor", 0, geometry=first),
            jr.FluidFilmBearing("rotor", 4, geometry=TiltingPad(**OFFSET)),
        ],
    )


def _copy(obj, **changes):
    """A copy of a pytree dataclass with fields replaced, not re-validated (traced values)."""
    out = jax.tree_util.tree_unflatten(*reversed(jax.tree_util.tree_flatten(obj)))
    for k, v in changes.items():
        object.__setattr__(out, k, v)
    return out


def _outputs(params, speed):
    """Journal loads (N), positions (um) and eccentricities of the two bearings as functions of
    (first bearing's clearance, disk mass) at driving ``speed``; aux: them, and the statics
    (arrays) with the last Newton step."""
    st, last = statics.static_analysis_unjitted(
        _system(params[0], params[1]), speed, jnp.zeros(0), jnp.array([0.0, -G0])
    )
    out = jnp.concatenate([st.journal_load.ravel(), 1e6 * st.position.ravel(), st.eccentricity])
    return out, (out, st._replace(supports=(), kinds=()), last)


_jac = jax.jit(jax.jacfwd(_outputs, has_aux=True))
P0 = np.array([GEOMETRY["clearance"], MASS])


@pytest.fixture(scope="module")
def solved():
    jac, (value, st, _) = _jac(jnp.asarray(P0), SPEED)
    return P0, np.asarray(jac), np.asarray(value), bool(st.converged)


def test_determinate_shaft_on_tilting_pads(solved):
    """Lever rule: the journals carry the rigid shaft's reactions (``S = 0`` for two supports;
    the film balances the pinned load to Newton's residual, the film noise 1e-11 relative, as
    the plain journals in test_statics: 1e-10 |W|). Each journal sits where
    ``bearings.coefficients`` (its own Newton's method, another program) puts it under that
    load: both stop at steps <= 1e-9 c, so they differ by the film noise FILM_NOISE times the
    equilibrium's cond(K) ~1e2, below 1e-8 of the clearance (and of the eccentricity ratio)."""
    _, _, value, ok = solved
    assert ok
    shaft_mass = 7833.0 * math.pi * 0.1**2 / 4 * L
    r4 = (MASS * AT + shaft_mass * L / 2) / L  # moments about node 0
    exact = G0 * np.array([MASS + shaft_mass - r4, r4])
    loads = value[:4].reshape(2, 2)
    W = exact.max()
    within(np.abs(-loads[:, 1] - exact), 1e-10 * W, "lever rule on tilting pads")
    within(np.abs(loads[:, 0]), 1e-10 * W, "no horizontal load")
    c = GEOMETRY["clearance"]
    for j, g in enumerate((GEOMETRY, OFFSET)):
        r = coefficients(TiltingPad(**g), SPEED, loads[j])
        pos = value[4 + 2 * j : 6 + 2 * j] * 1e-6
        within(np.abs(pos - [r.x[0], r.y[0]]), 100 * FILM_NOISE * c, f"position {j}")
        within(abs(value[8 + j] - r.eccentricity[0]), 100 * FILM_NOISE, f"eccentricity {j}")
        assert r.loaded[0].sum() >= 2  # pads carrying the journal
    # the first bearing (load between its pads at 225 and 315 degrees) sits straight below;
    # the offset pivots of the second push its journal sideways
    assert abs(value[4]) < 1e-6 * abs(value[5]) and abs(value[6]) > 1e-4 * abs(value[7])


def test_gradients_through_the_tilting_pad_statics(solved):
    """d(journal loads, positions, eccentricities)/d(first clearance, disk mass), forward mode
    through the implicit equilibria (journals and pad tilts), against central differences with
    relative steps (scale 1 in ln p), noise 1e-11 (FILM_NOISE); a node of a pad's free boundary
    switching within +-h adds a kink ~1e-6 relative (as test_statics)."""
    p0, jac, _, _ = solved
    # the outputs away from zero: Wy, y of both, x of the second journal, eccentricities (the
    # horizontal loads and the first journal's x are rounding, ~1e-15 |W|, whose central
    # differences are noise relative to themselves)
    live = np.array([1, 3, 5, 6, 7, 8, 9])

    def f(p):  # the value from the same compiled program as the derivatives
        return np.asarray(_jac(jnp.asarray(p), SPEED)[1][0])[live]

    for j, name in enumerate(["clearance", "mass"]):
        d = np.zeros((1, 2))
        d[0, j] = p0[j]
        assert_matches_central_difference(
            jac[live, j] * p0[j], f, p0, d, scale=1.0, noise=FILM_NOISE,
            label=f"tilting statics d/d {name}", derivative_rtol=1e-6,
        )  # fmt: skip
    # determinate: the loads do not depend on the clearance (to rounding: 1e3 EPS of the
    # loads' derivative in the mass, n_dof EPS of the K solve with cond(K_ii) ~1e2), the
    # eccentricity does
    within(np.abs(jac[:4, 0] * p0[0]), 1e3 * EPS * np.abs(jac[:4, 1] * p0[1]).max(), "dW/dc")
    assert abs(jac[8, 0]) > 0


def test_impossible_load_names_the_bearing():
    """At 2.5 rad/s the first bearing cannot carry its share (its pads' films fall below
    min_film; ``bearings.coefficients`` says so under that load) while the second still
    carries its own (eccentricity 1.22: a load between pads moves the journal past the
    clearance circle, towards the corner of the pivots' square): the check of the public entry
    (``statics.check_converged``, on this program's result) raises naming the first bearing."""
    _, (_, st, last) = _jac(jnp.asarray(P0), 2.5)
    system = _system()
    st = jax.tree_util.tree_map(np.asarray, st)
    st = st._replace(
        supports=tuple(FLUID_FILM_BEARING.owner(b) for b in system.elements),
        kinds=(FLUID_FILM_BEARING.name,) * 2,
    )
    assert not st.converged and st.film_converged.tolist() == [False, True]
    with pytest.raises(jr.FieldError, match="no static equilibrium") as e:
        statics.check_converged(st, 2.5, float(last))
    msg = str(e.value)
    assert "the film of FluidFilmBearing(shaft='rotor', node=0) cannot carry" in msg, msg
    assert "node=4) cannot" not in msg
    assert e.value.field == "speed"
